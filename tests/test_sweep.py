"""``spacearm sweep``: rows equal to the normal commands, seeded draws, resume, failing samples, bad specs.

These tests run the sweep in process (the engine's :class:`InProcess` executor in place of the
local Dask cluster: the same chunks, the same part files); ``test_sweep_dask.py`` runs real
Dask clusters. The reference rows come from the normal commands (``spacearm torques ... --json``,
``simulate``, ``verify``) run one by one through :func:`spacearm_pin.cli.main`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from spacearm_pin.cli import main
from spacearm_pin.cli import sweep as cli_sweep
from spacearm_pin.sweep.engine import InProcess

WAYPOINTS = "x,y,z\n2.0,0.5,1.0\n1.8,-0.4,1.2\n2.2,0.3,0.6\n"


@pytest.fixture
def in_process(monkeypatch):
    """Run ``spacearm sweep`` on the in-process executor (no cluster start-up)."""
    monkeypatch.setattr(cli_sweep, "_executor", lambda args, todo: InProcess())


def _write(folder: Path, text: str, name: str = "spec.toml") -> Path:
    (folder / "wp.csv").write_text(WAYPOINTS)
    path = folder / name
    path.write_text(text)
    return path


def _rows(path: Path) -> list[dict]:
    return pq.read_table(path).to_pylist()


def _same(a: list[dict], b: list[dict]) -> bool:
    """Rows equal bit for bit (NaN equal to NaN)."""

    def key(rows):
        return [{k: "nan" if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()} for r in rows]

    return key(a) == key(b)


def _json(capsys, argv: list[str]) -> dict:
    capsys.readouterr()
    assert main(argv) == 0
    captured = capsys.readouterr()
    if argv[0] == "sweep":
        assert captured.err == ""  # no progress with --json (nor off a terminal)
    return json.loads(captured.out)


FLOATING_SPEC = """
command = "torques"
draws = 1
[options]
waypoints = "wp.csv"
base = "floating"
rate = 20
[parameters]
"satellite.mass" = {values = [400, 3000]}
"payload" = {normal = [10, 2], seed = 7}
"satellite.com" = {uniform = [[-0.1, -0.1, -1.1], [0.1, 0.1, -0.9]], seed = 3}
"""


def test_torques_rows_equal_the_normal_command(tmp_path, capsys, in_process, monkeypatch):
    spec = _write(tmp_path, FLOATING_SPEC)
    monkeypatch.chdir(tmp_path)
    summary = _json(capsys, ["sweep", str(spec), "--out", "r.parquet", "--json"])
    rows = _rows(tmp_path / "r.parquet")
    assert [r["sample"] for r in rows] == [0, 1]
    assert [r["satellite.mass"] for r in rows] == [400.0, 3000.0]
    assert rows[0]["payload"] == rows[1]["payload"]  # the same draws at each grid point
    for r in rows:
        com = f"{r['satellite.com_x']!r},{r['satellite.com_y']!r},{r['satellite.com_z']!r}"
        argv = ["torques", "wp.csv", "--base", "floating", "--rate", "20", "--base-mass", repr(r["satellite.mass"]),
                "--payload", repr(r["payload"]), "--base-com", com, "--jobs", "1", "--json"]  # fmt: skip
        ref = _json(capsys, argv)
        assert r["error"] is None
        assert [r[f"peak_torque_j{k}"] for k in (1, 2, 3)] == ref["peak_torque_Nm"]  # bit for bit
        assert r["peak_power"] == ref["peak_power_W"] and r["peak_tip_speed"] == ref["peak_tip_speed_m_s"]
        assert r["miss"] == ref["max_waypoint_miss_inertial_m"] and r["base_rotation"] == ref["max_base_rotation_rad"]
        assert r["within_limits"] is ref["within_all_limits"]
        effort = ref["effort_limit_Nm"]
        assert r["torque_margin_j2"] == pytest.approx(1 - ref["peak_torque_Nm"][1] / effort[1], rel=1e-15)
        assert r["miss_margin"] == pytest.approx(1 - ref["max_waypoint_miss_inertial_m"] / 0.05, rel=1e-15)
    # the summary: percentiles by numpy of the rows, the worst sample = the smallest margin, its command line
    misses = [r["miss"] for r in rows]
    assert summary["outputs"]["miss"]["p50"] == float(np.percentile(misses, 50))
    assert summary["outputs"]["miss_margin"]["share_past_limit"] == 1.0  # the fixed-base plan misses by > 50 mm
    margins = [min(v for k, v in r.items() if "margin" in k and v is not None) for r in rows]
    assert summary["worst"]["sample"] == int(np.argmin(margins))
    rerun = summary["worst"]["command"].split()[1:]
    worst = rows[summary["worst"]["sample"]]
    assert _json(capsys, [*rerun, "--json"])["peak_torque_Nm"][0] == worst["peak_torque_j1"]
    csv = (tmp_path / "r.csv").read_text().splitlines()
    assert csv[0].split(",")[:3] == ["sample", "satellite.mass", "payload"]
    assert float(csv[1].split(",")[3]) == rows[0]["satellite.com_x"]  # shortest exact form
    assert not (tmp_path / "r.parquet.parts").exists()


def test_simulate_and_verify_rows_equal_the_normal_commands(tmp_path, capsys, in_process):
    sim = _write(tmp_path, """
command = "simulate"
[options]
torque = [1, 0.5, 0.2]
duration = 1
[parameters]
gravity = {values = [[0, 0, 0], [0, 0, -1.62]]}
"link.link3.mass_scale" = {values = [1.0, 1.2]}
""", "sim.toml")  # fmt: skip
    out = tmp_path / "sim.parquet"
    summary = _json(capsys, ["sweep", str(sim), "--out", str(out), "--json"])
    rows = _rows(out)
    worst = rows[summary["worst"]["sample"]]  # the largest final q1, rerun as the summary says
    rerun = _json(capsys, [*summary["worst"]["command"].split()[1:], "--json"])
    assert rerun["q_final_rad"] == [worst[f"final_q_j{k}"] for k in (1, 2, 3)]
    assert len(rows) == 4
    for r in rows[0::2]:  # scale 1.0: the URDF as it is
        g = f"{r['gravity_x']!r},{r['gravity_y']!r},{r['gravity_z']!r}"
        ref = _json(capsys, ["simulate", "--torque", "1,0.5,0.2", "--duration", "1", "--gravity", g, "--json"])
        assert [r[f"final_q_j{k}"] for k in (1, 2, 3)] == ref["q_final_rad"]
        assert r["energy_error"] == ref["energy"]["balance_error_J"]
    # the heavier link 3 (mass x 1.2) by the worst-sample URDF the sweep writes, through the normal command
    assert rows[1]["final_q_j3"] != rows[0]["final_q_j3"]
    worst_urdf = tmp_path / "sim.worst.urdf"
    assert worst_urdf.exists()
    plan = _write(tmp_path, """
command = "plan"
[options]
method = "smooth"
start = [2.0, 0.5, 1.0]
goal = [1.8, -0.4, 1.2]
[parameters]
speed = {linspace = [0.1, 0.3, 3]}
""", "plan.toml")  # fmt: skip
    _json(capsys, ["sweep", str(plan), "--out", str(tmp_path / "plan.parquet"), "--json"])
    for r in _rows(tmp_path / "plan.parquet"):
        ref = _json(capsys, ["plan", "--method", "smooth", "--start", "2.0,0.5,1.0", "--goal", "1.8,-0.4,1.2",
                             "--speed", repr(r["speed"]), "--json"])  # fmt: skip
        assert (r["points"], r["miss"], r["duration"]) == (ref["count"], ref["final_error"], ref["times_s"][-1])
    ver = _write(tmp_path, """
command = "verify"
[options]
model = "closed-form"
samples = 50
no_structure = true
[parameters]
"link.link2.inertia_scale" = {values = [1.0, 1.5]}
""", "ver.toml")  # fmt: skip
    summary = _json(capsys, ["sweep", str(ver), "--out", str(tmp_path / "ver.parquet"), "--json"])
    rows = _rows(tmp_path / "ver.parquet")
    ref = _json(capsys, ["verify", "--model", "closed-form", "--samples", "50", "--no-structure", "--json"])
    assert rows[0]["verdict"] is ref["pass"] is True
    assert rows[0]["worst_error"] == max(j["total_max_abs"] for j in ref["per_joint"])
    assert rows[1]["verdict"] is True  # the closed form reads the sample's URDF: it follows link 2's inertia
    assert rows[1]["worst_error"] != rows[0]["worst_error"]
    assert summary["outputs"]["verdict"]["share_false"] == 0.0


def test_contact_outputs_equal_the_normal_commands_contact_check(tmp_path, capsys, in_process):
    # at rest in zero gravity nothing moves; under 9.81 m/s^2 the arm falls and link 2 meets the satellite
    sim = _write(tmp_path, """
command = "simulate"
outputs = ["contact", "contact_depth", "final_q"]
[options]
torque = [0, 0, 0]
duration = 1.5
[parameters]
gravity = {values = [[0, 0, 0], [0, 0, -9.81]]}
""", "contact.toml")  # fmt: skip
    out = tmp_path / "contact.parquet"
    _json(capsys, ["sweep", str(sim), "--out", str(out), "--json"])
    rows = _rows(out)
    for r in rows:
        g = f"{r['gravity_x']!r},{r['gravity_y']!r},{r['gravity_z']!r}"
        ref = _json(capsys, ["simulate", "--torque", "0,0,0", "--duration", "1.5", "--gravity", g, "--json"])
        first = ref["contacts"]["first_contact"]
        assert r["contact"] is (first is not None)
        assert r["contact_depth"] == (0.0 if first is None else first["depth_m"])
    assert [r["contact"] for r in rows] == [False, True] and rows[1]["contact_depth"] > 0


def test_seeded_draws_are_reproducible_and_physical(tmp_path):
    from spacearm_pin.sweep.draws import sample_values
    from spacearm_pin.sweep.links import inertia_problem, link_tensor
    from spacearm_pin.sweep.spec import read_spec

    spec = read_spec(_write(tmp_path, """
command = "torques"
draws = 300
[options]
waypoints = "wp.csv"
base = "floating"
[parameters]
"satellite.inertia" = {normal = [[1666, 1666, 1666], [500, 500, 500]], seed = 11}
"link.link2.inertia" = {normal = [[40, 200, 200], [12, 60, 60]], seed = 12}
"satellite.mass" = {lognormal = [2500, 0.3], seed = 13}
"""))  # fmt: skip
    from spacearm_pin.model.urdf_file import default_urdf_path

    text = default_urdf_path().read_text()
    a = sample_values(spec, inertia_problem(text))
    b = sample_values(spec, inertia_problem(text))
    assert a == b and len(a) == 300
    rng = np.random.default_rng(13)  # the mass: its own generator, never redrawn (always > 0)
    assert [s["satellite.mass"] for s in a] == [float(np.exp(rng.normal(np.log(2500), 0.3, 1))[0]) for _ in a]
    products = link_tensor(text, "link2")
    for s in a:
        sat = np.sort([s["satellite.inertia_xx"], s["satellite.inertia_yy"], s["satellite.inertia_zz"]])
        assert sat[0] > 0 and sat[0] + sat[1] >= sat[2]
        tensor = products.copy()
        tensor[np.diag_indices(3)] = [
            s["link.link2.inertia_xx"],
            s["link.link2.inertia_yy"],
            s["link.link2.inertia_zz"],
        ]
        m = np.sort(np.linalg.eigvalsh(tensor))
        assert m[0] > 0 and m[0] + m[1] >= m[2] * (1 - 1e-12)
    # some draws were redrawn: a plain normal at that spread breaks the inequality often
    raw = np.random.default_rng(11).normal([1666] * 3, [500] * 3, (300, 3))
    raw.sort(axis=1)
    assert np.mean(raw[:, 0] + raw[:, 1] < raw[:, 2]) > 0.01


FIXED_SPEC = """
command = "torques"
draws = 3
chunk = 1
[options]
waypoints = "wp.csv"
rate = 50
[parameters]
"speed" = {values = [0.2, 0.3]}
"payload" = {lognormal = [10, 0.5], seed = 5}
"link.link2.com" = {normal = [[1.5, 0, 0], [0.05, 0.05, 0.05]], seed = 6}
"""


def test_resume_after_an_interrupt_equals_an_uninterrupted_sweep(tmp_path, capsys, in_process, monkeypatch):
    from spacearm_pin.sweep import results

    spec = _write(tmp_path, FIXED_SPEC)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "whole.parquet"), "--json"]) == 0
    whole = pq.read_table(tmp_path / "whole.parquet")
    written = []
    original = results.PartStore.write

    def dies(self, rows):
        if len(written) == 2:
            raise KeyboardInterrupt  # Ctrl-C after two finished chunks
        written.append(original(self, rows))

    monkeypatch.setattr(results.PartStore, "write", dies)
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "part.parquet")]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted by SIGINT; 2 of 6 samples kept" in err and "--resume" in err
    assert len(list((tmp_path / "part.parquet.parts").glob("chunk-*.parquet"))) == 2
    assert not (tmp_path / "part.parquet").exists()
    monkeypatch.setattr(results.PartStore, "write", original)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "part.parquet")]) == 2  # parts there: --resume needed
    computed = []
    monkeypatch.setattr(results.PartStore, "write", lambda self, rows: computed.extend(rows) or original(self, rows))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "part.parquet"), "--resume", "--json"]) == 0
    assert sorted(r["sample"] for r in computed) == [2, 3, 4, 5]  # only the missing ones
    assert _same(pq.read_table(tmp_path / "part.parquet").to_pylist(), whole.to_pylist())
    assert (tmp_path / "part.csv").read_text() == (tmp_path / "whole.csv").read_text()
    assert not (tmp_path / "part.parquet.parts").exists()


def test_a_failing_sample_is_a_row_with_its_error(tmp_path, capsys, in_process):
    spec = _write(tmp_path, """
command = "torques"
[options]
waypoints = "wp.csv"
[parameters]
rate = {values = [10, 1e12]}
""")  # fmt: skip
    summary = _json(capsys, ["sweep", str(spec), "--out", str(tmp_path / "r.parquet"), "--json"])
    ok, bad = _rows(tmp_path / "r.parquet")
    assert ok["error"] is None and math.isfinite(ok["peak_torque_j1"])
    assert "MAX_PROFILE_ROWS" in bad["error"] and bad["peak_torque_j1"] is None and bad["within_limits"] is None
    assert summary["failed"] == 1 and summary["first_errors"][0]["sample"] == 1


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('"satelite.mass" = {values = [1]}', 'parameters."satelite.mass": unknown parameter'),
        ('"payload" = {normal = [5, 1]}', 'parameters."payload": normal draws need a seed'),
        ('"satellite.mass" = {linspace = [-100, 3000, 5]}', 'parameters."satellite.mass".linspace: -100 would make'),
        ('"link.link2.mass" = {uniform = [-1, 5], seed = 1}', 'parameters."link.link2.mass".uniform: -1 would make'),
        ('"link.link9.mass" = {values = [1]}', "no link 'link9'"),
        ('"link.link2.inertia" = {normal = [[40, 200, 200], [1, 1, 400]], seed = 1}', "within 3 standard deviations"),
        ('"link.link2.inertia" = {uniform = [[1, 1, 100], [2, 2, 200]], seed = 1}', "not physical after 1000 tries"),
        ('"gravity" = {values = [[0, 0, -9.81]]}', "the free satellite is in orbit"),
    ],
)
def test_bad_specs_are_one_line_naming_the_key(tmp_path, capsys, body, key):
    head = 'command = "torques"\ndraws = 2\n' if "seed" in body or "normal" in body else 'command = "torques"\n'
    spec = _write(tmp_path, f'{head}[options]\nwaypoints = "wp.csv"\nbase = "floating"\n[parameters]\n{body}\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spacearm: error: ") and key in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml", "wp.csv"]  # nothing written


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (
            'command = "torques"\noutputs = ["peak_torque", "tork"]\n[options]\nwaypoints = "wp.csv"\n',
            "'tork' is not an",
        ),
        (
            'command = "plan"\noutputs = ["contact"]\n[options]\nmethod = "smooth"\n'
            "start = [2, 0.5, 1]\ngoal = [2, 0, 1]\n",
            "'contact' is not an output of plan",
        ),
        ('command = "torques"\nseeds = 3\n[options]\nwaypoints = "wp.csv"\n', "seeds: unknown key"),
        ('command = "fly"\n', "command: 'fly'"),
        ('command = "torques"\n[options]\nwaypoints = "wp.csv"\nout = "x.csv"\n', "options.out: a sweep writes"),
        ('command = "torques"\n[options]\nwaypoints = "wp.csv"\nbase = "floting"\n', "options: torques:"),
    ],
)
def test_bad_spec_keys(tmp_path, capsys, text, key):
    spec = _write(tmp_path, text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.parquet")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and key in err, err


def test_reproduction_mass_sweep_runs_through_the_engine_bit_for_bit(monkeypatch):
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.reproduce import fixed_base
    from spacearm_pin.reproduce.run import COMPARE_GOAL, COMPARE_START, INVERSE_DURATION, INVERSE_TARGET
    from spacearm_pin.sweep import run as sweep_run

    used = []
    monkeypatch.setattr(fixed_base, "SWEEP_MASSES", np.array([300.0, 30000.0]))
    original = sweep_run.map_samples
    monkeypatch.setattr(
        sweep_run, "map_samples", lambda f, items, *a, **k: used.append(len(items)) or original(f, items)
    )
    robot = load_robot(with_visuals=False)
    motions = fixed_base.paper_motions(robot, INVERSE_TARGET, INVERSE_DURATION, COMPARE_START, COMPARE_GOAL)
    motions = {name: motions[name] for name in list(motions)[:1]}
    found = fixed_base.fixed_base_check(robot, motions)
    assert used == [2]
    for name, (motion, duration, goal, _) in motions.items():  # the loop the engine replaced
        loop = [fixed_base.inertial_miss(fixed_base.satellite_of_mass(m), motion, duration, goal)["miss_m"]
                for m in (300.0, 30000.0)]  # fmt: skip
        assert found["sweep"][name] == loop


def test_the_readme_example_spec_is_valid(tmp_path):
    from spacearm_pin.cli.sweep import prepare

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    text = readme.split("## Sweeps", 1)[1].split("```toml", 1)[1].split("```", 1)[0]
    (tmp_path / "waypoints.csv").write_text(WAYPOINTS)
    (tmp_path / "capture.toml").write_text(text)
    spec, _, job, samples, _ = prepare(tmp_path / "capture.toml")
    assert spec.command == "torques" and len(samples) == 8 * 500
    assert job.output_columns[:3] == ["peak_torque_j1", "peak_torque_j2", "peak_torque_j3"]
    assert [s["satellite.mass"] for s in samples[::500]] == np.linspace(2500, 1800, 8).tolist()


def test_the_local_cluster_never_has_more_workers_than_cores_unless_asked():
    import argparse

    from spacearm_pin.sweep.engine import chunk_samples, cpu_count

    def workers(todo: int, asked: int | None = None) -> int:
        args = argparse.Namespace(scheduler=None, workers=asked)
        return cli_sweep._executor(args, todo).workers  # not entered: no cluster started

    assert workers(10_000) == cpu_count()
    assert workers(1) == 1  # no idle worker for a one-sample sweep
    assert workers(10_000, asked=3 * cpu_count()) == 3 * cpu_count()
    chunks = chunk_samples(list(range(1000)), 2)
    assert [len(c) for c in chunks[:2]] == [63, 63] and sum(map(len, chunks)) == 1000  # 8 chunks per worker
    assert max(map(len, chunk_samples(list(range(100_000)), 2))) == 64
