"""``spacearm reproduce``: the report folder, its figures, the HTML page and the output rules.

Two reproductions run once for the module, side by side: ``--out rep`` under umask 022 (the
folder, as the quick start makes it) and ``--html page.html`` alone under umask 077 (only
the page). The page's verdicts are checked against the folder's ``report.json``; the
figures' annotations (written into each PNG by ``reproduce/figures.py``) against the numbers
of ``report.json``.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import stat
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from spacearm_pin.model.urdf_file import default_urdf_path
from spacearm_pin.reproduce.figures import read_annotations

from .hostile import assert_no_temporaries, assert_one_line_error, run_cli, snapshot, start_cli
from .test_viewer import needs_chromium

#: Seconds a reproduction may take here (about 20 s alone, 30 s side by side on 2 idle cores).
RUN_TIMEOUT = 600
#: Largest acceptable page [bytes] (measured: about 6.8 MB with the eight scenes).
MAX_PAGE_BYTES = 8_000_000
#: PNG signature.
PNG = b"\x89PNG\r\n\x1a\n"
VERDICTS = {"confirmed", "refuted", "confirmed with caveats"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The folder run (umask 022) and the page-only run (umask 077), side by side."""
    folder_cwd, page_cwd = tmp_path_factory.mktemp("folder_run"), tmp_path_factory.mktemp("page_run")
    tmp = tmp_path_factory.mktemp("page_tmpdir")  # the page-only run's private work folder goes here
    procs = {
        "folder": start_cli(["reproduce", "--out", "rep"], cwd=folder_cwd, umask=0o022),
        # one process (--jobs 1) against the folder run's pool: the same report (test_serial_and_parallel_...)
        "page": start_cli(
            ["reproduce", "--html", "page.html", "--jobs", "1"], cwd=page_cwd, umask=0o077, env={"TMPDIR": str(tmp)}
        ),
    }
    done = {}
    for name, proc in procs.items():
        try:
            out, err = proc.communicate(timeout=RUN_TIMEOUT)
        except subprocess.TimeoutExpired:
            for p in procs.values():
                p.kill()
            raise
        done[name] = (proc.returncode, out, err)
    return {"folder": folder_cwd, "page": page_cwd, "tmpdir": tmp, "results": done}


@pytest.fixture(scope="module")
def report(runs):
    return json.loads((runs["folder"] / "rep" / "report.json").read_text())


def _claim(report, claim_id):
    return next(c for c in report["claims"] if c["id"] == claim_id)


def test_runs_succeed_and_say_what_they_wrote(runs):
    for name, (code, _out, err) in runs["results"].items():
        assert code == 0 and err == "", (name, code, err)
    assert "reproduction written to rep/" in runs["results"]["folder"][1]
    assert "report page written to page.html" in runs["results"]["page"][1]


def test_verdicts_and_numbers(report):
    verdicts = {c["id"]: c["verdict"] for c in report["claims"]}
    assert set(verdicts.values()) <= VERDICTS
    assert verdicts["eq7"] == "refuted" and verdicts["eq6"] == "confirmed with caveats"
    assert verdicts["table2-inertia"] == "refuted" and verdicts["3.3-linear"] == "confirmed"
    assert verdicts["ours-smooth"] == "confirmed" and verdicts["table1-totals"] == "confirmed"
    fixed = _claim(report, "fixed-base")
    assert fixed["verdict"] == "refuted" and "fixed_base_sweep.png" in fixed["figures"]
    default = fixed["numbers"]["default"]["sec. 2.2 quintic"]
    assert default["fixed_base_miss_m"] < 1e-9 < 0.05 < default["miss_m"]  # the plan is exact, the satellite moves
    assert all(m is None or m > 2500.0 for m in fixed["numbers"]["smallest_mass_kg"].values())
    misses = np.array(fixed["numbers"]["sweep"]["sec. 2.2 quintic"])
    assert np.all(np.diff(misses) < 0)  # a heavier satellite moves less
    assert fixed["numbers"]["tracked_inertial"]["miss_m"] < 1e-6  # tracked in the inertial frame, it captures
    inverse = _claim(report, "2.2")["numbers"]["quintic"]
    assert inverse["final_error_m_rnea_torques"] < 1e-4 and 0.5 < inverse["final_error_m_paper_torques"] < 1.0
    spin = _claim(report, "2.1.2")["numbers"]
    assert spin["qd1_relative_change_spinning"] > 0.05 and spin["momentum_relative_change_spinning"] < 1e-6


def test_every_figure_is_a_png_in_the_folder_and_in_report_md(runs, report):
    folder = runs["folder"] / "rep"
    markdown = (folder / "report.md").read_text()
    for claim in report["claims"]:
        if claim["verdict"] == "refuted":
            assert claim["figures"], f"refuted claim {claim['id']} has no figure"
        for fig in claim["figures"]:
            data = (folder / fig).read_bytes()
            assert data.startswith(PNG) and len(data) > 10_000 and fig in report["files"]
            assert f"]({fig})" in markdown or f"`{fig}`" in markdown
    expected = {
        "2.1-validates-model": "fig2_4_paper_vs_aba.png", "2.2": "fig5_miss_at_target.png",
        "2.1.2": "fig3_qd1_spinning.png", "3.3-bisection-better": "planner_limits.png",
        "ours-smooth": "planner_limits.png", "fixed-base": "fixed_base_sweep.png",
        "table2-inertia": "table2_eq5_eq7.png", "eq5": "table2_eq5_eq7.png", "eq7": "table2_eq5_eq7.png",
        "spared": "spared_rotation.png",
    }  # fmt: skip
    for claim_id, fig in expected.items():
        assert fig in _claim(report, claim_id)["figures"]
    assert sorted(os.listdir(folder)) == sorted(report["files"])


def _number(texts: list[str], pattern: str) -> list[float]:
    found = [float(m.group(1)) for t in texts for m in [re.search(pattern, t)] if m]
    assert found, (pattern, texts)
    return found


def _same(shown: float, value: float, digits: int = 3) -> bool:
    """``shown`` (printed with ``digits`` significant digits) is ``value`` of report.json (rounded to 6 there)."""
    half_unit = 0.5 * 10 ** (math.floor(math.log10(abs(value))) - digits + 1)
    return abs(shown - value) <= half_unit * (1 + 1e-9) + 1e-6 * abs(value)


def test_annotated_numbers_are_those_of_report_json(runs, report):
    folder = runs["folder"] / "rep"
    inverse = _claim(report, "2.2")["numbers"]["quintic"]
    texts = read_annotations(folder / "fig5_miss_at_target.png")
    misses = _number(texts, r"miss ([0-9.e+-]+) m")
    paper, rnea = max(misses), min(misses)
    assert _same(paper, inverse["final_error_m_paper_torques"]) and _same(rnea, inverse["final_error_m_rnea_torques"])
    differences = _claim(report, "2.1-validates-model")["numbers"]
    shown = _number(read_annotations(folder / "fig2_4_paper_vs_aba.png"), r"max \|diff\| ([0-9.e+-]+) rad")
    assert len(shown) == len(differences) == 6
    assert _same(max(shown), max(differences.values())) and max(shown) > 0.1  # the ~0.2 rad
    spin = _claim(report, "2.1.2")["numbers"]["qd1_relative_change_spinning"]
    assert _same(_number(read_annotations(folder / "fig3_qd1_spinning.png"), r"up to ([0-9.]+) %")[0], 100 * spin)
    rows = {r["label"]: r for r in _claim(report, "3.3-bisection-better")["numbers"]["comparison"]}
    limits = read_annotations(folder / "planner_limits.png")
    breach = _number(limits, r"1 s/point: peak ([0-9.]+) m/s")[0]
    assert _same(breach, rows["bisection, 1 s/point"]["peak_tip_speed_m_s"]) and breach > 0.3
    over = _claim(report, "3.3-bisection-better")["numbers"]["over_effort_limits"]
    drawn = sorted(_number(limits, r"^([0-9.]+) > "))
    expected = sorted(peak for found in over.values() for _, peak, _ in found)
    assert len(drawn) == len(expected) >= 1 and all(_same(a, b, 4) for a, b in zip(drawn, expected, strict=True))
    model = read_annotations(folder / "table2_eq5_eq7.png")
    energy = _claim(report, "eq5")["numbers"]["max_rel_error"]
    assert _same(_number(model, r"up to ([0-9.]+) % off")[0], 100 * energy)
    pairs = _claim(report, "eq7")["numbers"]["velocity_pairs_max_abs_Nm"]
    values = _number(model, r"^([0-9.e+]+)$")
    for term in ("qd1*qd1", "qd2*qd3", "qd3*qd3"):  # the faults of eq. (7) (README): 805, 296, 394 N m
        assert any(_same(v, pairs[term], 4) for v in values), (term, values)
    assert "link1: 0.132 + 0.132 = 0.264 < 0.7654 kg m^2" in model  # table 2 as printed


def test_folder_and_files_get_ordinary_modes_under_umask_022(runs, report):
    folder = runs["folder"] / "rep"
    assert stat.S_IMODE(os.stat(folder).st_mode) == 0o755
    assert {stat.S_IMODE(os.stat(folder / n).st_mode) for n in report["files"]} == {0o644}


def test_page_only_run_writes_only_the_page_mode_0600_under_umask_077(runs):
    assert os.listdir(runs["page"]) == ["page.html"]  # no reproduction/ folder, no temporary
    assert os.listdir(runs["tmpdir"]) == []  # the private work folder is gone
    assert stat.S_IMODE(os.stat(runs["page"] / "page.html").st_mode) == 0o600


class _Page(HTMLParser):
    """Every tag with its attributes, the text of table cells and of ``<script>`` elements."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.rows: list[list[str]] = []
        self.scripts: list[tuple[dict[str, str | None], str]] = []
        self._cell: list[str] | None = None
        self._script: dict[str, str | None] | None = None

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tr":
            self.rows.append([])
        elif tag == "td":
            self._cell = []
        elif tag == "script":
            self._script = dict(attrs)
            self.scripts.append((self._script, ""))

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self.rows[-1].append("".join(self._cell).strip())
            self._cell = None
        elif tag == "script":
            self._script = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._script is not None:
            attrs, text = self.scripts[-1]
            self.scripts[-1] = (attrs, text + data)


def _parse(text: str) -> _Page:
    page = _Page()
    page.feed(text)
    page.close()
    return page


def _outside_references(page: _Page, where: str) -> list[str]:
    """``src``/``href``/``action`` values that leave the document (anything but ``#...`` and ``data:``)."""
    bad = []
    for tag, attrs in page.tags:
        for key in ("src", "href", "action", "poster", "data"):
            value = (attrs.get(key) or "").strip()
            if value and not value.startswith(("#", "data:")):
                bad.append(f"{where}: <{tag} {key}={value[:60]!r}>")
    return bad


@pytest.fixture(scope="module")
def page(runs):
    return (runs["page"] / "page.html").read_text(encoding="utf-8")


def test_page_holds_every_verdict_figure_and_scene_and_nothing_from_outside(page, report):
    parsed = _parse(page)
    table = {row[0]: row[2] for row in parsed.rows if len(row) == 3}
    assert {c["claim"]: c["verdict"] for c in report["claims"]} == table  # the folder run's report.json
    images = [attrs["src"] for tag, attrs in parsed.tags if tag == "img"]
    figures = {f for c in report["claims"] for f in c["figures"]}
    assert len(images) == len(figures)
    for src in images:
        assert src.startswith("data:image/png;base64,") and base64.b64decode(src.split(",", 1)[1]).startswith(PNG)
    frames = [attrs for tag, attrs in parsed.tags if tag == "iframe"]
    titles = " | ".join(str(a.get("title")) for a in frames)
    assert len(frames) == SCENES and titles.count("sec. 2.2, quintic plan,") == 2, titles  # RNEA and eqs. (6)-(8)
    assert titles.count("our min-rotation plan with the satellite free") == 1, titles
    assert titles.count("planner ") == 4 and "smooth (ours)" in titles and "satellite free" in titles, titles
    bad = _outside_references(parsed, "page")
    for k, attrs in enumerate(frames):
        inner = attrs["srcdoc"] or ""
        assert "MeshCat.Viewer" in inner and "handle_command_bytearray" in inner  # a meshcat scene each
        bad += _outside_references(_parse(inner), f"scene {k}")
        assert not re.search(r"""fetch\(\s*["'](?!data:)""", inner)
    assert bad == []
    assert not re.search(r"(?i)url\(\s*['\"]?(https?:|//)", page) and "<link" not in page
    library = [text for attrs, text in parsed.scripts if attrs.get("id") == "meshcat-library"]
    assert len(library) == 1 and "MeshCat" in library[0]
    embedded = [text for attrs, text in parsed.scripts if attrs.get("id") == "report-json"]
    claims = json.loads(embedded[0].replace("<\\/", "</"))["claims"]
    assert [(c["id"], c["verdict"]) for c in claims] == [(c["id"], c["verdict"]) for c in report["claims"]]
    assert len(page.encode("utf-8")) < MAX_PAGE_BYTES


def test_serial_and_parallel_runs_write_the_same_report(page, report):
    """The page-only run checked every claim in one process, the folder run in a pool: the same numbers."""
    parsed = _parse(page)
    embedded = [text for attrs, text in parsed.scripts if attrs.get("id") == "report-json"]
    serial = json.loads(embedded[0].replace("<\\/", "</"))
    assert serial["claims"] == report["claims"]
    assert _timeless(serial["results"]) == _timeless(report["results"])
    assert _timeless(serial["results"]) != {}


def _timeless(x):
    """``x`` without the keys that hold a run's durations (``verify_seconds``)."""
    if isinstance(x, dict):
        return {k: _timeless(v) for k, v in x.items() if not k.endswith("seconds")}
    return [_timeless(v) for v in x] if isinstance(x, list) else x


#: Scenes the page embeds (its 3-D motions).
SCENES = 8


@needs_chromium
def test_every_scene_of_the_page_plays_in_a_browser(runs, tmp_path):
    """In headless Chromium, from file://: each iframe loads the page's one meshcat library and plays its motion."""
    from .test_viewer_page import Browser

    browser = Browser((runs["page"] / "page.html").as_uri(), tmp_path / "profile")
    try:
        browser.wait_for(f"document.querySelectorAll('iframe').length === {SCENES}")
        frames = "[...document.querySelectorAll('iframe')].map(f => f.contentWindow)"
        browser.wait_for(f"{frames}.every(w => w.viewer && w.viewer.animator && w.viewer.animator.duration > 0)")
        scenes = browser.js(
            f"{frames}.map(w => [w.viewer.animator.duration, w.document.querySelectorAll('canvas').length])"
        )
    finally:
        browser.close()
    assert len(scenes) == SCENES and all(duration > 1.0 and canvases >= 1 for duration, canvases in scenes), scenes


def test_page_states_the_miss_of_report_json(page, report):
    miss = _claim(report, "2.2")["numbers"]["quintic"]["final_error_m_paper_torques"]
    assert f"tool ends {miss:.3g} m from the target" in page


# --- bad --html paths: one line, exit 2, nothing left, before any work --------------------------


@pytest.fixture
def work(tmp_path):
    (tmp_path / "folder").mkdir()
    return tmp_path


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--html", ""], "empty name"),
        (["--html", "missing/page.html"], "does not exist"),
        (["--html", "folder"], "is a folder"),
        (["--html", "folder/"], "expected a file name"),
        (["--out", "rep", "--html", "rep/page.html"], "does not exist"),
        (["--out", "rep", "--html", "rep"], "is the --out folder"),
        (["--out", "folder", "--html", "folder/sub.html"], "inside it"),
        (["--html", str(default_urdf_path())], "input file"),
    ],
)
def test_bad_html_paths_exit_2_and_leave_nothing(work, argv, fragment):
    before = snapshot(work)
    urdf = default_urdf_path().read_bytes()
    assert_one_line_error(run_cli(["reproduce", *argv], cwd=work), 2, fragment)
    assert snapshot(work) == before and default_urdf_path().read_bytes() == urdf
    assert_no_temporaries(work)


def test_html_into_a_fifo_nobody_reads_is_refused(work):
    os.mkfifo(work / "fifo")
    before = snapshot(work)
    assert_one_line_error(run_cli(["reproduce", "--html", "fifo"], cwd=work, timeout=120), 2, "nobody reads")
    assert snapshot(work) == before


def test_help_says_how_html_and_out_relate():
    out = run_cli(["reproduce", "--help"]).stdout
    assert "--html" in out and "without --out, only" in " ".join(out.split())


def test_read_annotations_of_another_png_is_empty(tmp_path):
    path = Path(tmp_path / "x.png")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    fig.savefig(path)
    plt.close(fig)
    assert read_annotations(path) == []


def test_a_page_on_standard_output_sends_the_verdicts_to_stderr(tmp_path, monkeypatch):
    """Found by review: --html /dev/stdout mixed the verdict summary into the page."""
    import sys

    from spacearm_pin.cli.reproduce import is_stdout

    target, other = tmp_path / "page.html", tmp_path / "other.html"
    other.write_text("")
    with open(target, "w") as redirected:
        monkeypatch.setattr(sys, "stdout", redirected)
        assert is_stdout(str(target)) and not is_stdout(str(other)) and not is_stdout(str(tmp_path / "none"))


#: The README's claim table, verdict by verdict (18 claims).
README_VERDICTS = {
    "table1-totals": "confirmed",
    "table2-inertia": "refuted",
    "eq5": "refuted",
    "eq6": "confirmed with caveats",
    "eq8": "confirmed with caveats",
    "eq7": "refuted",
    "2.1.1": "confirmed with caveats",
    "2.1.2": "confirmed with caveats",
    "2.1.3": "confirmed",
    "2.1-validates-model": "refuted",
    "2.2": "refuted",
    "3.3-linear": "confirmed",
    "3.3-bisection": "confirmed",
    "3.3-bisection-better": "confirmed with caveats",
    "ours-smooth": "confirmed",
    "fixed-base": "refuted",
    "contacts": "confirmed",
    "spared": "confirmed",
}


def _printed(value: float, shown: str) -> bool:
    """``value`` rounds to ``shown`` at the precision ``shown`` is printed with (``1.8e3``, ``0.025``, ``805``)."""
    mantissa, _, exponent = shown.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return round(value / 10.0 ** int(exponent or 0), decimals) == float(mantissa)


def test_every_verdict_and_number_of_the_readme_claim_table(report):
    """Each row of the README's table: its verdict, and its numbers at the precision printed there."""
    from .cases import PAPER
    from .paper_equations import kinetic_energy_eq5

    claims = {c["id"]: c for c in report["claims"]}
    assert {k: c["verdict"] for k, c in claims.items()} == README_VERDICTS

    def numbers(claim_id):
        return claims[claim_id]["numbers"]

    # table 1 against table 2 (typed from the paper): 237.5 kg, 3000 mm
    assert numbers("table1-totals")["arm_mass_kg"] == pytest.approx(sum(PAPER.masses))
    assert round(1000 * numbers("table1-totals")["total_length_m"]) == round(1000 * sum(PAPER.lengths)) == 3000
    (violation,) = numbers("table2-inertia")["violations"]
    assert "link1" in violation and "0.132 + 0.132 = 0.264 < 0.7654" in violation
    # eq. (5): up to 45 % off (the figure: 44.9 %), against eq. (5) re-typed and Pinocchio on the same states
    import pinocchio as pin

    from spacearm_pin import load_robot

    arm = load_robot(with_visuals=False).model
    data = arm.createData()
    gen = np.random.default_rng(0)
    q = gen.uniform(-np.pi / 2, np.pi / 2, size=(500, 3))
    v = gen.uniform(-2, 2, size=(500, 3))
    kinetic = np.array([pin.computeKineticEnergy(arm, data, q[i], v[i]) for i in range(len(q))])
    independent = float(np.max(np.abs(kinetic_energy_eq5(q, v) - kinetic) / kinetic))
    assert numbers("eq5")["max_rel_error"] == pytest.approx(independent, rel=1e-5)
    assert _printed(100 * independent, "45") and _printed(100 * independent, "44.9")
    # eqs. (6), (8): right up to the scalar I (<= 0.018 N m); eq. (7): 1.8e3 N m, pairs 805, 296, 394
    assert _printed(numbers("eq6")["velocity_max_abs_Nm"], "0.018") and numbers("eq8")["velocity_max_abs_Nm"] < 0.018
    eq7 = numbers("eq7")
    assert _printed(eq7["velocity_max_abs_Nm"], "1.8e3") and _printed(eq7["inertial_max_abs_Nm"] + 1, "1")
    pairs = eq7["velocity_pairs_max_abs_Nm"]
    assert [_printed(pairs[p], s) for p, s in (("qd1*qd1", "805"), ("qd2*qd3", "296"), ("qd3*qd3", "394"))] == [
        True
    ] * 3
    # 2.1.1: from the zero pose theta2, theta3 stay; from (0, 0.5, -0.6) they move by -0.025, 0.071 rad
    one = numbers("2.1.1")
    assert one["zero"]["delta_q_rad"][1:] == [0.0, 0.0] and one["nonzero"]["q0_rad"] == [0.0, 0.5, -0.6]
    assert _printed(one["nonzero"]["delta_q_rad"][1], "-0.025") and _printed(one["nonzero"]["delta_q_rad"][2], "0.071")
    # 2.1.2: theta3 2.9 times as far as theta2, the other way; qd1 from 0.05 rad/s changes by 13 %
    two = numbers("2.1.2")
    dq = two["zero"]["delta_q_rad"]
    assert (
        dq[0] == 0.0
        and dq[2] < 0 < dq[1]
        and _printed(-dq[2] / dq[1], "2.9")
        and _printed(two["ratio_theta3_theta2"], "2.9")
    )
    assert _printed(100 * two["qd1_relative_change_spinning"], "13")
    # 2.1.3: link 3 0.80 rad against link 2 -0.23 rad, theta1 unchanged
    three = numbers("2.1.3")["zero"]["delta_q_rad"]
    assert three[0] == 0.0 and _printed(three[2], "0.80") and _printed(three[1], "-0.23")
    # sec. 2.1 with eq. (7): the angles differ by up to 0.2 rad
    assert _printed(max(numbers("2.1-validates-model").values()), "0.2")
    # 2.2: within 5 µm under the RNEA torques, 0.78 m off under eqs. (6)-(8)
    quintic = numbers("2.2")["quintic"]
    assert _printed(1e6 * quintic["final_error_m_rnea_torques"], "5") and _printed(
        quintic["final_error_m_paper_torques"], "0.78"
    )
    # 3.3, the paper's example (0,0,0) -> (10,10,10): the line's last of 100 points L/101 from the goal, bisection's
    # halvings reach xi = 0.1 after 8 points at L/2^8; the goal is 14.4 m beyond the shoulder's reach
    length = float(np.linalg.norm([10.0, 10.0, 10.0]))
    assert numbers("3.3-linear")["count"] == 100 and numbers("3.3-linear")["final_error"] == pytest.approx(
        length / 101, rel=1e-5
    )
    assert _printed(numbers("3.3-linear")["final_error"], "0.1715") and _printed(
        numbers("3.3-linear")["final_error"], "0.17"
    )
    halvings = next(n for n in range(1, 64) if length / 2**n <= 0.1)
    assert numbers("3.3-bisection")["count"] == halvings == 8
    assert numbers("3.3-bisection")["final_error"] == pytest.approx(length / 2**8, rel=1e-5)
    assert _printed(numbers("3.3-bisection")["final_error"], "0.0677")
    l1, l2, l3 = PAPER.lengths
    beyond = float(np.hypot(np.hypot(10.0, 10.0) - l1, 10.0)) - (l2 + l3)
    assert _printed(beyond, "14.4") and "14.4 m beyond" in claims["3.3-bisection-better"]["evidence"]
    rows = {r["label"]: r for r in numbers("3.3-bisection-better")["comparison"]}
    line, bisection, smooth = rows["linear, 0.3 m/s"], rows["bisection, 0.3 m/s"], rows["smooth (ours)"]
    assert _printed(rows["bisection, 1 s/point"]["peak_tip_speed_m_s"], "1.1") and PAPER.tip_speed_max == 0.3
    assert _printed(bisection["capture_time_s"], "7.03") and _printed(line["capture_time_s"], "6.84")
    over = numbers("3.3-bisection-better")["over_effort_limits"]
    assert [[j, round(p), lim] for j, p, lim in over["linear, 0.3 m/s"]] == [[2, 2991, 2700.0]]
    assert sorted([j, round(p), lim] for j, p, lim in over["bisection, 0.3 m/s"]) == [
        [1, 3593, 3000.0],
        [2, 2951, 2700.0],
    ]
    # ours: capture 5.04 s, peak torque 150 N m, peak power 40 W (line 1027, bisection 189)
    assert _printed(smooth["capture_time_s"], "5.04") and _printed(smooth["peak_torque_Nm"], "150")
    assert _printed(smooth["peak_power_W"], "40") and _printed(line["peak_power_W"], "1027")
    assert _printed(bisection["peak_power_W"], "189") and smooth["peak_tip_speed_m_s"] <= 0.3
    assert smooth["capture_time_s"] < min(line["capture_time_s"], bisection["capture_time_s"])
    # the fixed base: the satellite turns 6.6 to 9.5 deg, the tool misses by 0.36 to 0.52 m; capture within
    # +-50 mm needs 28 t (sec. 2.2) to 59 t (line) or more; tracked in the inertial frame: 2e-11 m
    fixed = numbers("fixed-base")
    turns = [math.degrees(m["max_rotation_rad"]) for m in fixed["default"].values()]
    misses = [m["miss_m"] for m in fixed["default"].values()]
    assert _printed(min(turns), "6.6") and _printed(max(turns), "9.5")
    assert _printed(min(misses), "0.36") and _printed(max(misses), "0.52")
    smallest = fixed["smallest_mass_kg"]
    assert math.ceil(smallest["sec. 2.2 quintic"] / 1000) == 28 and math.ceil(smallest["linear, 0.3 m/s"] / 1000) == 59
    assert (
        min(smallest.values()) == smallest["sec. 2.2 quintic"] and max(smallest.values()) == smallest["linear, 0.3 m/s"]
    )
    assert _printed(fixed["tracked_inertial"]["miss_m"], "2e-11")
    # spared: at most 0.572 deg (bound 0.656 deg = a tenth of the sec. 2.2 motion's 6.56), final 0.108 deg, miss
    # 0.392 mm, no contact, 863 s; the paper's plans 6.56 to 9.53 deg and 360 to 519 mm; peak torques 4.21, 11.7,
    # 6.98 N m against the sec. 2.2 plan's 15.6, 5.01, 2.96 (its RNEA torques, as the 2.2 claim has them) and 3593
    spared = numbers("spared")
    ours, paper = spared["ours"], spared["paper"]
    sec22 = math.degrees(fixed["default"]["sec. 2.2 quintic"]["max_rotation_rad"])
    assert spared["bound_deg"] == pytest.approx(sec22 / 10, rel=1e-5) and _printed(spared["bound_deg"], "0.656")
    assert _printed(ours["largest_rotation_deg"], "0.572") and _printed(ours["final_rotation_deg"], "0.108")
    assert _printed(1e3 * ours["miss_m"], "0.392") and ours["contact"] is None and round(ours["duration_s"]) == 863
    assert [_printed(x, s) for x, s in zip(ours["peak_torques"], ("4.21", "11.7", "6.98"), strict=True)] == [True] * 3
    turns = [p["largest_rotation_deg"] for p in paper.values()]
    assert _printed(min(turns), "6.56") and _printed(max(turns), "9.53")
    assert _printed(1e3 * min(p["miss_m"] for p in paper.values()), "360")
    assert _printed(1e3 * max(p["miss_m"] for p in paper.values()), "519")
    assert paper["sec. 2.2 quintic"]["peak_torques"] == numbers("2.2")["quintic"]["peak_torque_Nm"]
    assert [_printed(x, s) for x, s in zip(paper["sec. 2.2 quintic"]["peak_torques"], ("15.6", "5.01", "2.96"),
                                            strict=True)] == [True] * 3  # fmt: skip
    assert round(max(max(p["peak_torques"]) for p in paper.values())) == 3593


#: Agreement [rad, m] of the claim's rotation and miss with the test's own re-flight of the stored plan.
SPARED_ROTATION_TOL, SPARED_MISS_TOL = 1e-5, 1e-6


def test_the_spared_claim_is_the_stored_plan_reflown_independently(report):
    """The claim's rotation and miss against the stored path rebuilt and re-flown by the test (centroidal map)."""
    from spacearm_pin.reproduce.spared_plan import PLAN_FILE

    from .test_reproduce_spared import BOUND_DEG, reflown

    claim = _claim(report, "spared")
    ours = claim["numbers"]["ours"]
    found = reflown(json.loads(PLAN_FILE.read_text()))
    assert abs(math.radians(ours["largest_rotation_deg"]) - found["largest_rad"]) <= SPARED_ROTATION_TOL, found
    assert abs(math.radians(ours["final_rotation_deg"]) - found["final_rad"]) <= SPARED_ROTATION_TOL, found
    assert abs(ours["miss_m"] - found["miss_m"]) <= SPARED_MISS_TOL, found
    assert claim["verdict"] == "confirmed" and math.degrees(found["largest_rad"]) <= BOUND_DEG
    assert found["miss_m"] <= 0.050 and ours["within_joint_ranges"] and ours["largest_joint_rate_share"] <= 1.0
    assert ours["peak_tip_speed_m_s"] <= 0.3 and ours["rows"] == math.ceil(ours["duration_s"] * ours["rate_hz"]) + 1


def test_the_spared_figure_states_the_numbers_of_report_json(runs, report):
    numbers = _claim(report, "spared")["numbers"]
    texts = read_annotations(runs["folder"] / "rep" / "spared_rotation.png")
    assert _same(_number(texts, r"^largest ([0-9.]+) deg")[0], numbers["ours"]["largest_rotation_deg"])
    assert _same(_number(texts, r"^final ([0-9.]+) deg")[0], numbers["ours"]["final_rotation_deg"])
    assert _same(_number(texts, r"^final [0-9.]+ deg, miss ([0-9.]+) mm$")[0] / 1e3, numbers["ours"]["miss_m"])
    for name, plan in numbers["paper"].items():
        shown = _number(texts, rf"^{re.escape(name)}: ([0-9.]+) deg")[0]
        assert _same(shown, plan["largest_rotation_deg"]), (name, shown)


def test_readme_lists_every_figure_and_marks_the_annotated_ones(runs, report):
    """The README's figure table names every PNG of the folder; * marks exactly those with annotations."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    table = readme.split("Every figure it writes:")[1].split("| claim (section) |")[0]
    folder = runs["folder"] / "rep"
    pngs = sorted(f for f in report["files"] if f.endswith(".png"))
    assert f"{len(pngs)} PNGs" in table and len(pngs) == len({f for c in report["claims"] for f in c["figures"]})
    for png in pngs:
        assert f"`{png}`" in table, png
        assert (f"`{png}`*" in table) is bool(read_annotations(folder / png)), png
