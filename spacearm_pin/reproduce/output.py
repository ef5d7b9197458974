"""``spacearm reproduce``: the report folder (``report.md``, ``report.json``, figures) and the HTML page.

The claims are checked by :mod:`~spacearm_pin.reproduce.run`; this module writes what they
found: the folder, built aside and swapped in (:mod:`~spacearm_pin.reproduce.folder`), and the
self-contained page (:mod:`~spacearm_pin.reproduce.html_report`).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

from .. import progress
from ..atomic import OutputError, at_once
from ..interrupts import raise_if_interrupted
from ..model.robot import load_robot
from ..text import quote
from .folder import (
    FILES_KEY,
    MARK_KEY,
    MARK_VALUE,
    REPORT_NAME,
    create_work_folder,
    resolve_target,
    swap_into_place,
    work_folder_name,
)
from .run import NONZERO_POSE, SIM_TORQUES, Claim, rounded, run_claims

#: The report folder when neither --out nor --html is given.
DEFAULT_OUT = "reproduction"


def reproduce(
    out_dir: str | Path | None = DEFAULT_OUT, html: str | Path | None = None, *, jobs: int | None = None
) -> dict[str, Any]:
    """Reproduce the paper into ``out_dir`` (``report.md``, ``report.json``, figures) and/or the page ``html``.

    The folder is built in a temporary folder beside it and renamed into place at the end, so
    an interrupted run leaves no half-written report. An existing ``out_dir`` is replaced only
    when it is empty or an earlier reproduction holding nothing else; see
    :mod:`spacearm_pin.reproduce.folder`. With ``out_dir=None`` only the page is written (the
    figures are drawn in a private temporary folder, removed at the end).

    Args:
        out_dir: the report folder, or ``None`` for none (then ``html`` is required).
        html: the self-contained HTML page (:mod:`~spacearm_pin.reproduce.html_report`), written
            atomically (inside :func:`~spacearm_pin.atomic.all_or_nothing` its rename waits for the
            end of the block), or ``None`` for none.
        jobs: processes for the independent claims (default one per core; 1 runs them all in this
            process; the report is the same either way).

    Returns:
        The JSON report (``claims``, ``figures`` and every number), with ``out_dir`` and ``html``.

    Raises:
        OutputError: ``out_dir`` or ``html`` cannot be used or written (checked before any work),
            or ``html`` lies inside ``out_dir`` (the folder is replaced as a whole).
    """
    import tempfile

    from ..atomic import check_output

    if out_dir is None and html is None:
        raise ValueError("reproduce() needs out_dir or html")
    start = time.perf_counter()
    target = resolve_target(out_dir) if out_dir is not None else None
    if html is not None:
        check_output(html, inputs=[robot_urdf()])
        _check_reader(html)
        page = Path(os.path.realpath(html))
        if target is not None and (page == target or target in page.parents):
            raise OutputError(html, f"is the --out folder or inside it ({quote(os.fspath(target))}), which is "
                              "replaced as a whole; write the page elsewhere")  # fmt: skip
    # what reads the URDF comes before anything is created: a URDF error leaves nothing
    progress.stage("reading the arm's URDF")
    robot = load_robot(with_visuals=False)
    claims: list[Claim] = []  # the model's claims first (run_claims, while the parts run)
    work = work_folder_name(target) if target is not None else None
    try:
        if work is None:
            work = Path(tempfile.mkdtemp(prefix="spacearm-reproduce-"))
        else:
            create_work_folder(work)
        motions: list[dict[str, Any]] = []
        with at_once():  # the figures go straight into the work folder, which is swapped in as a whole
            report = _build(work, robot, claims, out_dir, start, motions, write_files=target is not None, jobs=jobs)
        if html is not None:
            progress.stage("the HTML page (figures and 3-D motions)")
            _write_page(html, report, work, motions)
        raise_if_interrupted()  # a signal whose interrupt a library swallowed: no swap
        if target is not None and out_dir is not None:
            swap_into_place(work, out_dir)
    except OutputError as exc:  # a figure that could not be written: name the folder asked for
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
        if out_dir is None or exc.path in (os.fspath(out_dir), "" if html is None else os.fspath(html)):
            raise
        raise OutputError(out_dir, exc.reason) from None
    except BaseException:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
        raise
    if target is None:
        shutil.rmtree(work, ignore_errors=True)
    report["out_dir"] = None if out_dir is None else str(out_dir)
    report["html"] = None if html is None else str(html)
    return report


def _check_reader(path: str | Path) -> None:
    """Refuse a FIFO that nobody reads now, before the work (writing to it would fail at the end)."""
    import errno
    import stat

    try:
        if not stat.S_ISFIFO(os.stat(path).st_mode):
            return
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OutputError(path, "is a FIFO that nobody reads") from None


def robot_urdf() -> Path:
    """The arm's URDF (the reproduction's one input file)."""
    from ..model.urdf_file import default_urdf_path

    return Path(default_urdf_path())


def _write_page(html: str | Path, report: dict[str, Any], folder: Path, motions: list[dict[str, Any]]) -> None:
    """Render the HTML report (figures from ``folder``, the motions as 3-D scenes) and write it atomically."""
    from ..atomic import write_text_atomic
    from .html_report import render_page
    from .scenes import build_scenes, share_library

    began = time.perf_counter()
    library, scenes = share_library(build_scenes(motions))
    page = render_page(report, folder, scenes, library, _torques_note())
    write_text_atomic(html, page)
    report["html_seconds"] = time.perf_counter() - began
    report["html_bytes"] = len(page.encode("utf-8"))


def _build(
    work: Path,
    robot,
    claims: list[Claim],
    out_dir: str | Path | None,
    start: float,
    motions: list[dict[str, Any]],
    *,
    write_files: bool = True,
    jobs: int | None = None,
) -> dict[str, Any]:
    """Run the other checks and write the figures, ``report.md`` and (last) ``report.json`` into ``work``.

    ``motions`` is filled with the motions to show in 3-D (see :func:`~spacearm_pin.reproduce.scenes.build_scenes`);
    without ``write_files`` only the figures are written (the page is the report).
    """
    results = run_claims(work, robot, claims, motions, jobs)
    report = {
        MARK_KEY: MARK_VALUE,
        "paper": "Wang Yiquan et al., Numerical simulation of trajectory planning for space manipulator, "
        "Spacecraft Environment Engineering 36(1):40-46, 2019",
        "claims": [rounded(c.__dict__) for c in claims],
        "results": rounded(results),
        "seconds": time.perf_counter() - start,
    }
    if not write_files:
        return report
    progress.stage("writing report.md and report.json")
    try:
        (work / "report.md").write_text(_markdown(claims, report), encoding="utf-8")
        report[FILES_KEY] = sorted({*os.listdir(work), REPORT_NAME})
        (work / REPORT_NAME).write_text(json.dumps(report, indent=2), encoding="utf-8")  # last: the mark
    except OSError as exc:
        raise OutputError(out_dir or work, (exc.strerror or str(exc)).lower()) from None
    return report


def _torques_note() -> str:
    return (
        "Sec. 2.1 torques (not printed in the paper): "
        + ", ".join(f"tau{k + 1} = {t:g} N m" for k, t in enumerate(SIM_TORQUES))
        + f"; second initial pose q0 = {NONZERO_POSE.tolist()} rad."
    )


def _markdown(claims: list[Claim], report: dict[str, Any]) -> str:
    lines = [
        "# Reproduction of Wang et al. (2019), *Numerical simulation of trajectory planning for space manipulator*",
        "",
        f"Generated by `spacearm reproduce` in {report['seconds']:.1f} s. Arm: `urdf/spacearm.urdf` (table 2, "
        "l_ic = l_i/2 assumed), zero gravity. Every number is in `report.json`.",
        "",
        "| claim | section | verdict |",
        "|---|---|---|",
    ]
    lines += [f"| {c.claim} | {c.section} | **{c.verdict}** |" for c in claims]
    shown: set[str] = set()
    for c in claims:
        lines += ["", f"## {c.section}: {c.claim}", "", f"**{c.verdict}.** {c.evidence.rstrip('.')}."]
        if "equations_latex" in c.numbers:  # eq. (7): printed, corrected, difference
            from .eq7_correction import markdown

            lines += markdown(c.numbers["equations_latex"])
        for fig in dict.fromkeys(c.figures):
            lines.append(f"\n(figure `{fig}` above)" if fig in shown else f"\n![{fig}]({fig})")
            shown.add(fig)
    lines += ["", _torques_note(), ""]
    return "\n".join(lines)


def format_verdicts(report: dict[str, Any]) -> str:
    """Short terminal summary: one line per claim."""
    width = max(len(c["verdict"]) for c in report["claims"])
    lines = []
    if report.get("out_dir") is not None:
        lines.append(f"reproduction written to {report['out_dir']}/ (report.md, report.json, figures)")
    if report.get("html") is not None:
        lines.append(f"report page written to {report['html']} ({report['html_bytes'] / 1e6:.1f} MB, self-contained)")
    lines += [f"  {c['verdict']:<{width}}  {c['section']:<9} {c['claim']}" for c in report["claims"]]
    return "\n".join(lines)
