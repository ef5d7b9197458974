"""Findings of the second hostile-input pass over URDFs (``info``, ``derive``, the parsers' cross-check).

A box, sphere or cylinder of negative size was accepted (``info`` printed "0 pairs checked",
coal got a negative box); a link of mass 1e-300 kg made ``info`` report that the two parsers
DISAGREE (exit 1) on its CoM, a false alarm: below the machine epsilon Pinocchio's sum of
inertias divides the first moment by epsilon, not by the mass, and the CoM of a body of no mass
is immaterial; a mesh that coal cannot read (not an STL) printed Pinocchio's six-line message
inside ``info``'s collision line. A ``--collision-pairs`` file that is a FIFO blocked the command
for ever, and ``/dev/zero`` (size 0, so under the size limit) was read until the memory ran out.
"""

from __future__ import annotations

import json
import os

import pytest

from spacearm_pin.cli import main
from spacearm_pin.model.crosscheck import crosscheck_parsers

from .hostile import assert_one_line_error, run_cli
from .test_hostile_urdfs import joint, link, robot


def _link_with(name: str, extra: str, mass: str = "1") -> str:
    return link(name, mass=mass).replace("</link>", f"{extra}</link>")


@pytest.mark.parametrize(
    "geometry", ['<box size="-1 1 1"/>', '<sphere radius="-0.1"/>', '<cylinder radius="0.1" length="-1"/>']
)
def test_a_negative_shape_size_is_one_line_naming_the_link(tmp_path, capsys, geometry):
    path = tmp_path / "r.urdf"
    path.write_text(robot(link("a"), _link_with("b", f"<collision><geometry>{geometry}</geometry></collision>"),
                          joint("j1", "a", "b")))  # fmt: skip
    capsys.readouterr()
    assert main(["info", "--urdf", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1, (out, err)
    assert "link 'b': <collision>" in err and "negative size" in err and "expected sizes >= 0" in err, err


def test_a_mirrored_mesh_scale_stays_accepted(tmp_path):
    """A mesh's negative scale mirrors it (used by real robots): not a negative size."""
    from spacearm_pin.model.urdf_file import check_urdf_file

    path = tmp_path / "r.urdf"
    mesh = '<visual><geometry><mesh filename="m.stl" scale="1 -1 1"/></geometry></visual>'
    path.write_text(robot(link("a"), _link_with("b", mesh), joint("j1", "a", "b")))
    check_urdf_file(path)


def test_a_link_of_negligible_mass_is_no_parser_disagreement(tmp_path):
    """mass 1e-300 kg: Pinocchio's CoM is 1e-300 / eps times the URDF's; the report said DISAGREE."""
    path = tmp_path / "r.urdf"
    text = robot(link("a"), link("b", mass="1e-300"), joint("j1", "a", "b"))
    path.write_text(text)
    report = crosscheck_parsers(path)
    assert report.passed, [str(m) for m in report.mismatches]
    path.write_text(text.replace('"1e-300"', '"1e-3"'))
    small = crosscheck_parsers(path)
    assert small.passed and small.compared == report.compared + 3  # a small mass: its CoM is still compared


def test_an_unreadable_mesh_is_one_collision_line_in_info(tmp_path, capsys):
    (tmp_path / "m.stl").write_text("this is not an STL\n")
    path = tmp_path / "r.urdf"
    mesh = '<collision><geometry><mesh filename="m.stl"/></geometry></collision>'
    path.write_text(robot(link("a"), _link_with("b", mesh), joint("j1", "a", "b")))
    capsys.readouterr()
    assert main(["info", "--urdf", str(path)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    collision = [line for line in lines if line.startswith("collisions:")]
    assert len(collision) == 1 and "Hint: the mesh directory may be wrong." in collision[0], out
    assert not any(line.startswith(("Hint:", "message:", "at line:", ")")) for line in lines), out


def test_a_collision_pairs_file_that_is_a_fifo_or_folder_is_one_line_not_a_hang(tmp_path):
    path = tmp_path / "r.urdf"
    sphere = '<collision><geometry><sphere radius="0.1"/></geometry></collision>'
    path.write_text(robot(link("a"), _link_with("b", sphere), joint("j1", "a", "b")))
    os.mkfifo(tmp_path / "pairs.srdf")
    for pairs, fragment in ((tmp_path / "pairs.srdf", "is not a regular file (a FIFO)"), (tmp_path, "is a folder")):
        proc = run_cli(["simulate", "--urdf", path, "--torque", "0", "--duration", "0.01", "--collision-pairs", pairs],
                       timeout=60)  # fmt: skip
        assert_one_line_error(proc, 2, [str(pairs), fragment, "expected an SRDF file"])


def test_a_mimic_joint_is_named_in_info_not_silently_independent(tmp_path, capsys):
    """Pinocchio ignores <mimic>: info said "2 degrees of freedom" and nothing of the coupling."""
    path = tmp_path / "r.urdf"
    mimic = joint("j2", "b", "c").replace("</joint>", '<mimic joint="j1" multiplier="2" offset="0.1"/></joint>')
    path.write_text(robot(link("a"), link("b"), link("c"), joint("j1", "a", "b"), mimic))
    capsys.readouterr()
    assert main(["info", "--urdf", str(path)]) == 0
    out = capsys.readouterr().out
    assert "mimic        j2 = 2 * j1 + 0.1 in the URDF; Pinocchio ignores <mimic>" in out, out
    assert main(["info", "--urdf", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["mimic_joints"] == [{"joint": "j2", "mimics": "j1", "multiplier": 2.0, "offset": 0.1}]
