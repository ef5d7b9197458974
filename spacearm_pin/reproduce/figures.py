"""The reproduction's figures of its refutations (matplotlib, imported lazily, Agg backend).

Each figure draws the series the report's claim was computed from and annotates the numbers
the claim states: the values ``report.json`` holds (rounded there to 6 digits), formatted as the
claim's evidence formats them. The
annotations drawn are also written into the PNG as a ``tEXt`` chunk
(:data:`ANNOTATIONS_KEY`: a JSON list of the texts), so a reader or a test can compare them
with ``report.json`` without reading pixels. Every file is written atomically.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_atomic
from ..plots import write_tight_png

#: PNG ``tEXt`` key holding the figure's annotations (a JSON list of strings).
ANNOTATIONS_KEY = "spacearm annotations"
#: ``gid`` of the text artists that carry a reported number.
ANNOTATION_GID = "spacearm-annotation"
#: Resolution [dots per inch] of the PNGs (as :mod:`spacearm_pin.plots`).
DPI = 110
#: Room left above the curves for a panel's note, as a share of the curves' range.
HEADROOM = 0.35
#: Terms of eq. (7)'s velocity part with an error above this [N m] get their value written on the figure.
NAMED_PAIR_FLOOR = 100.0
#: A motion lasting more than this many times the median of the compared ones is cut off in the tip-speed panel.
LONG_MOTION = 3.0


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def annotate(ax: Any, text: str, xy: tuple[float, float], xytext: tuple[float, float] | None = None, **kw: Any) -> None:
    """Write ``text`` at ``xy`` (data coordinates; with ``xytext`` [points] an arrow from there), as an annotation."""
    style = {"fontsize": 8, "bbox": {"boxstyle": "round", "fc": "white", "alpha": 0.85}}
    if xytext is not None:
        style.update(textcoords="offset points", arrowprops={"arrowstyle": "->", "lw": 0.8})
    ax.annotate(text, xy=xy, xytext=xytext, gid=ANNOTATION_GID, **{**style, **kw})


def save_figure(fig: Any, path: str | Path) -> Path:
    """Write ``fig`` as PNG to ``path`` (atomically) with its annotations in a ``tEXt`` chunk; close it."""
    plt = _pyplot()
    from matplotlib.text import Text

    texts = [t.get_text() for t in fig.findobj(Text) if t.get_gid() == ANNOTATION_GID]
    metadata = {ANNOTATIONS_KEY: json.dumps(texts)}
    try:
        return write_atomic(path, lambda tmp: write_tight_png(fig, tmp, DPI, metadata))
    finally:
        plt.close(fig)


def read_annotations(path: str | Path) -> list[str]:
    """The annotations written into a figure of this module (``[]`` for another PNG)."""
    from PIL import Image

    with Image.open(path) as image:
        return json.loads(image.info.get(ANNOTATIONS_KEY, "[]"))


def plot_paper_vs_aba(series: dict[str, dict[str, Any]], differences: dict[str, float], path: str | Path) -> Path:
    """Joint angles simulated with eqs. (6)-(8) against Pinocchio's ABA, one panel per sec. 2.1 run.

    Args:
        series: run key (``tau1_zero``, ...) -> ``t`` [s] (N,), ``q`` and ``q_paper`` [rad] (N, 3),
            ``title``.
        differences: run key -> the reported largest angle difference [rad].
        path: PNG file.
    """
    plt = _pyplot()
    keys = list(series)
    columns = (len(keys) + 1) // 2
    fig, axes = plt.subplots(2, columns, figsize=(4.2 * columns, 6.4), sharex=True, squeeze=False)
    for ax, key in zip(axes.T.ravel(), keys, strict=False):
        run = series[key]
        t, q, qp = run["t"], run["q"], run["q_paper"]
        for j in range(q.shape[1]):
            ax.plot(t, q[:, j], color=f"C{j}", label=f"theta{j + 1} ABA")
            ax.plot(t, qp[:, j], color=f"C{j}", ls="--", label=f"theta{j + 1} eqs. (6)-(8)")
        row, joint = np.unravel_index(int(np.argmax(np.abs(qp - q))), q.shape)
        ax.plot([t[row]] * 2, [q[row, joint], qp[row, joint]], color="red", lw=2)
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + HEADROOM * (high - low))  # room for the note above the curves
        annotate(
            ax, f"max |diff| {differences[key]:.3g} rad (theta{joint + 1}, t = {t[row]:.3g} s)",
            (t[row], qp[row, joint]), (0.03, 0.95), textcoords="axes fraction", va="top",
        )  # fmt: skip
        ax.set_title(run["title"], fontsize=8)
        ax.set_ylabel("joint angle [rad]")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=7)
    fig.suptitle(
        "sec. 2.1: joint angles simulated with the paper's eqs. (6)-(8) (dashed) and with Pinocchio's ABA (solid); "
        "red: the largest difference"
    )
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save_figure(fig, path)


def plot_inverse_miss(
    t: np.ndarray,
    tool: dict[str, np.ndarray],
    misses: dict[str, float],
    target: np.ndarray,
    tolerance: float,
    path: str | Path,
) -> Path:
    """The sec. 2.2 tool paths under the RNEA torques and those of eqs. (6)-(8), open loop, and the miss.

    Args:
        t: times [s], shape (N,).
        tool: label -> tool positions [m] in the base frame, shape (N, 3).
        misses: label -> the reported distance [m] from the target at the end.
        target: the target [m], shape (3,).
        tolerance: the capture tolerance [m] (radius of the circle drawn around the target).
        path: PNG file.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    views = (("x [m]", "y [m]", 0, 1, "top view (x-y, base frame)"), ("x [m]", "z [m]", 0, 2, "side view (x-z)"))
    for ax, (xl, yl, a, b, name) in zip(axes[:2], views, strict=True):
        for k, (label, p) in enumerate(tool.items()):
            ax.plot(p[:, a], p[:, b], color=f"C{k}", label=label)
            ax.plot(p[-1, a], p[-1, b], "o", color=f"C{k}", ms=4)
        ax.plot(*tool[next(iter(tool))][0, [a, b]], "ks", ms=4, label="start")
        label = f"±{tolerance * 1e3:g} mm"
        ax.add_patch(plt.Circle((target[a], target[b]), tolerance, color="C2", alpha=0.35, label=label))
        ax.plot(target[a], target[b], "k*", ms=9, label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel=xl, ylabel=yl, title=name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    ax = axes[2]
    for k, (label, p) in enumerate(tool.items()):
        dist = np.linalg.norm(p - target, axis=1)
        ax.semilogy(t, dist, color=f"C{k}", label=label)
        annotate(ax, f"miss {misses[label]:.3g} m", (t[-1], dist[-1]), (-120, -30 if k else 25), color=f"C{k}")
    ax.axhline(tolerance, color="C2", ls="--", label=f"capture tolerance {tolerance * 1e3:g} mm")
    ax.set(xlabel="t [s]", ylabel="tool distance to the target [m]", title="distance to the target")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"sec. 2.2: the quintic plan to {target.tolist()} m driven open loop by its torques (Pinocchio RNEA "
        "or the paper's eqs. (6)-(8))"
    )
    fig.tight_layout()
    return save_figure(fig, path)


def plot_spin(
    t: np.ndarray, qd1: np.ndarray, rate: float, change: float, momentum: np.ndarray, path: str | Path, title: str
) -> Path:
    """The 2.1.2 caveat: qd1(t) against the claimed constant, and the conserved angular momentum.

    Args:
        t: times [s], shape (N,).
        qd1: joint-1 rate [rad/s], shape (N,).
        rate: the initial (claimed constant) rate [rad/s].
        change: the reported largest relative change of qd1.
        momentum: angular momentum about the vertical axis [kg m^2/s], shape (N,).
        path: PNG file.
        title: figure title.
    """
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True)
    ax.plot(t, qd1, label="qd1 (Pinocchio ABA)")
    ax.axhline(rate, color="k", ls="--", label=f"claimed constant {rate:g} rad/s")
    k = int(np.argmax(np.abs(qd1 - rate)))
    annotate(ax, f"qd1 changes by up to {100 * change:.3g} %", (t[k], qd1[k]), (-190, -25))
    ax.set_ylabel("joint-1 rate qd1 [rad/s]")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    bx.plot(t, momentum, color="C1", label="M11(q) qd1")
    bx.set_ylabel("angular momentum\nabout z [kg m^2/s]")
    bx.set_xlabel("t [s]")
    span = max(float(np.max(np.abs(momentum))), 1e-300)
    bx.set_ylim(momentum[0] - 0.5 * span, momentum[0] + 0.5 * span)
    bx.legend(fontsize=8, loc="best")
    bx.grid(alpha=0.3)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_planner_limits(
    profiles: dict[str, dict[str, np.ndarray]],
    rows: dict[str, dict[str, Any]],
    effort: np.ndarray,
    tip_limit: float,
    path: str | Path,
) -> Path:
    """The compared planners against table 1's tip speed and the URDF's effort limits.

    Args:
        profiles: label -> ``t`` [s] (N,) and ``tip_speed`` [m/s] (N,) of the motion.
        rows: label -> the reported row (``peak_tip_speed_m_s``, ``tip_speed_ok``,
            ``peak_torque_per_joint_Nm``, ``duration_s``).
        effort: the URDF's effort limits [N m], shape (3,) (``inf``: none).
        tip_limit: table 1's tip speed limit [m/s].
        path: PNG file.
    """
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 4.6), gridspec_kw={"width_ratios": [1.3, 1]})
    durations = np.array([float(r["duration_s"]) for r in rows.values()])
    shown = 1.05 * float(np.max(durations[durations <= LONG_MOTION * np.median(durations)]))
    for k, (label, p) in enumerate(profiles.items()):
        row = rows[label]
        cut = f" (to {row['duration_s']:.3g} s)" if row["duration_s"] > shown else ""
        ax.plot(p["t"], p["tip_speed"], color=f"C{k}", label=label + cut)
        over = p["tip_speed"] > tip_limit
        if not row["tip_speed_ok"]:
            ax.fill_between(p["t"], tip_limit, p["tip_speed"], where=over, color="red", alpha=0.3)
            i = int(np.argmax(p["tip_speed"]))
            annotate(
                ax, f"{label}: peak {row['peak_tip_speed_m_s']:.3g} m/s > {tip_limit:g} m/s",
                (p["t"][i], p["tip_speed"][i]), (25, -5), color="darkred",
            )  # fmt: skip
    ax.axhline(tip_limit, color="k", ls="--", label=f"table 1 tip speed limit {tip_limit:g} m/s")
    ax.set_xlim(0, shown)
    ax.set(xlabel="t [s]", ylabel="tool speed [m/s]", title="tip speed (red: over the limit)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    labels = list(rows)
    width = 0.8 / len(effort)
    for j in range(len(effort)):
        peaks = [rows[label]["peak_torque_per_joint_Nm"][j] for label in labels]
        x = np.arange(len(labels)) + (j - (len(effort) - 1) / 2) * width
        bx.bar(x, peaks, width, color=f"C{j}", label=f"joint {j + 1}")
        if np.isfinite(effort[j]):  # inf: no limit in the URDF
            bx.axhline(effort[j], color=f"C{j}", ls="--", lw=1, label=f"joint {j + 1} effort limit {effort[j]:g} N m")
        for xk, peak in zip(x, peaks, strict=True):
            if peak > effort[j]:  # over the URDF limit: outlined in red and annotated
                bx.bar(xk, peak, width, fill=False, edgecolor="red", lw=2)
                annotate(bx, f"{peak:.4g} > {effort[j]:g}", (xk, peak), (-70 + 45 * j, 16 + 16 * j), color="darkred")
    bx.set_yscale("log")
    bx.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
    bx.set(ylabel="peak |joint torque| [N m]", title="peak torque per joint (red: over the URDF effort limit)")
    low, high = bx.get_ylim()
    bx.set_ylim(low, high * 4)  # room for the notes
    bx.grid(alpha=0.3, axis="y", which="both")
    bx.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle("the planners driving the real arm: table 1's tip speed and the URDF effort limits")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_model_claims(
    inertias: dict[str, np.ndarray],
    energy: tuple[np.ndarray, np.ndarray],
    energy_max_rel: float,
    pairs: dict[str, float],
    path: str | Path,
) -> Path:
    """Table 2's tensors, eq. (5) and eq. (7) against Pinocchio: the refutations by numbers, drawn.

    Args:
        inertias: link name -> rotational inertia [kg m^2] at the CoM, shape (3, 3).
        energy: kinetic energy [J] of eq. (5) and of Pinocchio on the same states, each shape (S,).
        energy_max_rel: the reported largest relative error of eq. (5).
        pairs: term of tau2's velocity part (``qd1*qd1``, ..., and the fourth-order one) -> the
            reported largest error [N m].
        path: PNG file.
    """
    plt = _pyplot()
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 4.4))
    names = list(inertias)
    ratios = []
    for k, name in enumerate(names):
        moments = np.sort(np.linalg.eigvalsh(inertias[name]))
        ratios.append((moments[0] + moments[1]) / moments[2])
        if ratios[-1] < 1.0:
            annotate(
                ax, f"{name}: {moments[0]:.4g} + {moments[1]:.4g} = {moments[0] + moments[1]:.4g} < {moments[2]:.4g} "
                "kg m^2", (k, ratios[-1]), (10, 40), color="darkred",
            )  # fmt: skip
    ax.bar(range(len(names)), ratios, color=["red" if r < 1.0 else "C0" for r in ratios])
    ax.axhline(1.0, color="k", ls="--", label="triangle inequality: a rigid body needs >= 1")
    ax.set_xticks(range(len(names)), names)
    ax.set(ylabel="(I_a + I_b) / I_c  [-] (two smallest over largest)", title="table 2: principal moments")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3, axis="y")
    paper, reference = energy
    bx.plot(reference, paper, ".", ms=3, label="eq. (5) as printed")
    top = float(max(np.max(reference), np.max(paper)))
    bx.plot([0, top], [0, top], "k--", lw=1, label="= Pinocchio")
    k = int(np.argmax(np.abs(paper - reference) / np.maximum(reference, 1e-12)))
    annotate(bx, f"up to {100 * energy_max_rel:.3g} % off", (reference[k], paper[k]), (30, -30))
    bx.set(xlabel="kinetic energy, Pinocchio [J]", ylabel="kinetic energy, eq. (5) [J]",
           title=f"eq. (5) on {len(reference)} seeded states")  # fmt: skip
    bx.legend(fontsize=7, loc="upper left")
    bx.grid(alpha=0.3)
    labels = list(pairs)
    values = [pairs[label] for label in labels]
    cx.bar(range(len(labels)), values, color="C3")
    for i, value in enumerate(values):
        if value >= NAMED_PAIR_FLOOR:
            annotate(cx, f"{value:.4g}", (i, value), (-12, 8))
    cx.set_yscale("log")
    cx.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
    cx.set(ylabel="largest error of the term [N m]", title="eq. (7): tau2's velocity terms - Pinocchio's")
    cx.grid(alpha=0.3, axis="y", which="both")
    fig.suptitle("the refutations by numbers: table 2's tensors, eq. (5) and eq. (7) against Pinocchio")
    fig.tight_layout()
    return save_figure(fig, path)
