"""Figures (matplotlib, imported lazily, Agg backend). Every figure is written atomically."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .atomic import write_atomic

#: A limit line further than this many times the curves' peak from zero is left out (it would flatten them).
LIMIT_VIEW_FACTOR = 5.0


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_tight_png(fig: Any, target: str | Path, dpi: float, metadata: dict[str, str] | None = None) -> None:
    """``fig.savefig(target, format="png", dpi=dpi, bbox_inches="tight")`` with one draw instead of two.

    Matplotlib draws a figure once to find its tight box and again to save it (a third of the
    time of the reproduction's figures, measured on 8 of them). Here it is drawn once at ``dpi``
    and the image cropped to the box padded by ``savefig.pad_inches`` (the padding beyond the
    canvas in the figure's background colour): the same picture but for sub-pixel antialiasing
    and a pixel more or less at the edges. A box that leaves the canvas (an artist outside it)
    goes through ``savefig``.

    Args:
        fig: the figure (Agg canvas).
        target: the PNG file.
        dpi: resolution [dots per inch].
        metadata: PNG ``tEXt`` entries (matplotlib adds its ``Software`` entry, as ``savefig``).
    """
    import math

    import matplotlib
    import matplotlib.colors
    import matplotlib.image

    fig.set_dpi(dpi)
    fig.canvas.draw()
    box = fig.get_tightbbox(fig.canvas.get_renderer())
    width, height = fig.get_size_inches()
    if box.x0 < 0 or box.y0 < 0 or box.x1 > width or box.y1 > height:  # an artist outside the canvas: savefig's way
        fig.savefig(target, format="png", dpi=dpi, bbox_inches="tight", metadata=metadata)
        return
    image = np.asarray(fig.canvas.buffer_rgba())
    rows, cols = image.shape[:2]
    pad = float(matplotlib.rcParams["savefig.pad_inches"]) * dpi
    top, bottom = math.floor(rows - box.y1 * dpi - pad), math.ceil(rows - box.y0 * dpi + pad)
    left, right = math.floor(box.x0 * dpi - pad), math.ceil(box.x1 * dpi + pad)
    # the padding beyond the canvas is the figure's background, as savefig draws it there
    out = np.empty((bottom - top, right - left, 4), dtype=np.uint8)
    out[:] = np.round(np.array(matplotlib.colors.to_rgba(fig.get_facecolor())) * 255).astype(np.uint8)
    r0, c0 = max(top, 0), max(left, 0)
    r1, c1 = min(bottom, rows), min(right, cols)
    out[r0 - top : r1 - top, c0 - left : c1 - left] = image[r0:r1, c0:c1]
    matplotlib.image.imsave(target, out, format="png", dpi=dpi, metadata=metadata)


def _save(fig: Any, path: str | Path) -> Path:
    plt = _pyplot()
    try:
        return write_atomic(path, lambda tmp: write_tight_png(fig, tmp, 110))
    finally:
        plt.close(fig)


def plot_joint_motion(
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    path: str | Path,
    title: str,
    tau: np.ndarray | None = None,
    *,
    units: list[str] | None = None,
    limits: dict[str, Any] | None = None,
    marks: np.ndarray | None = None,
    tip_speed: np.ndarray | None = None,
    power: np.ndarray | None = None,
    joint_names: list[str] | None = None,
    satellite: tuple[np.ndarray, np.ndarray] | None = None,
) -> Path:
    """Angles, velocities (and torques, tip speed, power) against time, one curve per joint.

    Args:
        t: times [s], shape (N,).
        q: joint positions [rad or m], shape (N, n).
        qd: joint velocities [rad/s or m/s], shape (N, n).
        path: PNG file.
        title: figure title.
        tau: torques [N m or N], shape (N, n), optional.
        units: per joint ``rad`` or ``m`` (prismatic); default all ``rad``.
        limits: optional limit lines, drawn dashed in each joint's colour (``None`` or
            non-finite entries are left out): ``lower``, ``upper`` (positions, (n,)),
            ``velocity``, ``effort`` (per joint, (n,), drawn at +-), ``tip_speed`` [m/s],
            ``power`` [W].
        marks: times [s] to mark with vertical lines (the waypoints), shape (K,).
        tip_speed: the followed frame's speed [m/s], shape (N,): its own panel.
        power: sum of absolute joint powers [W], shape (N,): its own panel.
        joint_names: the legend's names of the joints (the URDF's), shape (n,); default
            ``joint 1..n``.
        satellite: with the satellite free, its rotation angle [rad] from its start attitude
            and its displacement [m] from its start position, each shape (N,): a last panel
            (rotation in degrees on the left axis, displacement in mm on the right).

    Returns:
        The path written.
    """
    plt = _pyplot()
    n = q.shape[1]
    units = units or ["rad"] * n
    limits = limits or {}
    one_unit = len(set(units)) == 1
    position_unit = units[0] if one_unit else "rad or m"
    rate_unit = f"{units[0]}/s" if one_unit else "rad/s or m/s"
    torque_unit = ("N m" if units[0] == "rad" else "N") if one_unit else "N m or N"
    series: list[tuple[np.ndarray, str, str | None]] = [
        (q, f"position [{position_unit}]", "range"),
        (qd, f"velocity [{rate_unit}]", "velocity"),
    ]
    if tau is not None:
        series.append((tau, f"torque [{torque_unit}]", "effort"))
    if tip_speed is not None:
        speed_label = "tip speed, inertial [m/s]" if satellite is not None else "tip speed [m/s]"
        series.append((np.asarray(tip_speed)[:, None], speed_label, "tip_speed"))
    if power is not None:
        series.append((np.asarray(power)[:, None], "power [W]", "power"))
    names = list(joint_names) if joint_names is not None else [f"joint {j + 1}" for j in range(n)]
    panels = len(series) + (satellite is not None)
    fig, axes = plt.subplots(panels, 1, figsize=(7, 2.2 * panels), sharex=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (values, label, kind) in zip(np.atleast_1d(axes), series, strict=False):
        extent = float(np.max(np.abs(values))) if values.size else 0.0
        hidden = False
        for j in range(values.shape[1]):
            colour = colours[j % len(colours)] if values.shape[1] > 1 else "k"
            ax.plot(t, values[:, j], color=colour, label=names[j] if values.shape[1] > 1 else None)
            for bound in _limit_lines(limits, kind, j):
                if abs(bound) > LIMIT_VIEW_FACTOR * extent:  # far off the curves: it would flatten them
                    hidden = True
                    continue
                ax.axhline(bound, color=colour, linestyle="--", linewidth=0.8, alpha=0.7)
        if hidden:  # a second line of the y label ran into the next panel: above the panel, right (the first
            # panel's top has the figure's title: there, inside the panel on a light box)
            note = f"limits > {LIMIT_VIEW_FACTOR:g}x the peak not drawn"
            if ax is np.atleast_1d(axes)[0]:
                ax.text(0.99, 0.96, note, transform=ax.transAxes, ha="right", va="top", fontsize=7, color="grey",
                        bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1})  # fmt: skip
            else:
                ax.set_title(note, loc="right", fontsize=7, color="grey", pad=2)
        for mark in [] if marks is None else marks:
            ax.axvline(mark, color="grey", linestyle=":", linewidth=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if satellite is not None:
        _satellite_panel(np.atleast_1d(axes)[-1], t, satellite, marks)
    first = np.atleast_1d(axes)[0]
    if n > 1:
        first.legend(loc="best", fontsize=8)
    first.set_title(title + ("" if not limits else "\n(dashed: limits; dotted: waypoints)"), fontsize=10)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    return _save(fig, path)


def _satellite_panel(ax: Any, t: np.ndarray, satellite: tuple[np.ndarray, np.ndarray], marks: Any) -> None:
    """The satellite's rotation angle [deg] (left axis) and displacement [mm] (right axis) against time."""
    angle, displacement = (np.asarray(x, dtype=float) for x in satellite)
    ax.plot(t, np.degrees(angle), color="k", label="rotation")
    ax.set_ylabel("satellite rotation [deg]")
    ax.grid(alpha=0.3)
    right = ax.twinx()
    right.plot(t, displacement * 1e3, color="tab:brown", linestyle="-.", label="displacement")
    right.set_ylabel("displacement [mm]", color="tab:brown")
    right.tick_params(axis="y", colors="tab:brown")
    for mark in [] if marks is None else marks:
        ax.axvline(mark, color="grey", linestyle=":", linewidth=0.8)
    lines = ax.get_lines()[:1] + right.get_lines()[:1]
    ax.legend(lines, [line.get_label() for line in lines], loc="upper left", fontsize=8)


def _limit_lines(limits: dict[str, Any], kind: str | None, joint: int) -> list[float]:
    """The finite limit values [SI] to draw for one joint on one panel."""

    def at(name: str) -> float | None:
        value = limits.get(name)
        if value is None:
            return None
        value = np.atleast_1d(np.asarray(value, dtype=float))
        entry = float(value[joint] if len(value) > joint else value[0])
        return entry if np.isfinite(entry) else None

    if kind == "range":
        return [x for x in (at("lower"), at("upper")) if x is not None]
    if kind in ("velocity", "effort"):
        bound = at(kind)
        return [] if bound is None else [-bound, bound]
    if kind in ("tip_speed", "power"):
        bound = at(kind)
        return [] if bound is None else [bound]
    return []


def plot_plans(plans: list[Any], path: str | Path, title: str) -> Path:
    """Planner points in 3-D and their distance to the goal against the point index."""
    plt = _pyplot()
    fig = plt.figure(figsize=(10, 4))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    for plan in plans:
        pts = np.vstack([plan.start, plan.points])
        ax3.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=6, label=f"{plan.method} ({plan.count} points)")
        dist = np.linalg.norm(plan.points - plan.goal, axis=1)
        ax2.semilogy(np.arange(1, plan.count + 1), dist, ".-", label=plan.method)
    goal = plans[0].goal
    ax3.scatter(*goal, marker="*", s=80, color="k", label="goal")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(fontsize=7)
    ax2.set_xlabel("point index i")
    ax2.set_ylabel("distance to goal [m]")
    ax2.grid(alpha=0.3, which="both")
    ax2.legend(fontsize=8)
    fig.suptitle(title)
    fig.subplots_adjust(wspace=0.4)
    return _save(fig, path)


def plot_comparison(rows: list[dict[str, Any]], path: str | Path, title: str) -> Path:
    """Bar charts of the planner comparison figures against table 1's limits."""
    plt = _pyplot()
    keys = [
        ("peak_tip_speed_m_s", "peak tip speed [m/s]", 0.3),
        ("peak_torque_Nm", "peak joint torque [N m]", None),
        ("peak_power_W", "peak power [W]", 2000.0),
        ("capture_time_s", "time to capture [s]", None),
    ]
    fig, axes = plt.subplots(1, len(keys), figsize=(13, 3.6))
    labels = [r["label"] for r in rows]
    for ax, (key, name, limit) in zip(axes, keys, strict=True):
        values = [r[key] if r[key] is not None else np.nan for r in rows]
        ax.bar(range(len(rows)), values, color=[f"C{i}" for i in range(len(rows))])
        if limit is not None:
            ax.axhline(limit, color="k", ls="--", lw=1, label="table 1 limit")
            ax.legend(fontsize=7)
        ax.set_xticks(range(len(rows)), labels, rotation=40, ha="right", fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(title)
    return _save(fig, path)


def plot_mass_sweep(
    masses: np.ndarray,
    misses: dict[str, list[float]],
    path: str | Path,
    title: str,
    *,
    tolerance: float,
    default: float,
) -> Path:
    """The tool's miss [m] in the inertial frame against the satellite's mass [kg], one curve per motion.

    Args:
        masses: satellite masses [kg], shape (M,).
        misses: motion name -> miss [m] at each mass.
        path: PNG file.
        title: figure title.
        tolerance: the capture tolerance [m], drawn as a line.
        default: the default satellite mass [kg], marked.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, values in misses.items():
        ax.loglog(masses, values, marker="o", markersize=3, label=name)
    ax.axhline(tolerance, color="k", linestyle="--", linewidth=1, label=f"capture tolerance {tolerance * 1e3:g} mm")
    ax.axvline(default, color="grey", linestyle=":", linewidth=1, label=f"default satellite {default:g} kg")
    ax.set_xlabel("satellite mass [kg]")
    ax.set_ylabel("tool miss in the inertial frame [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)
