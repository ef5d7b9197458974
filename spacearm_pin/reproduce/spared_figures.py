"""The figures of the claim "the satellite can be spared" (:mod:`~spacearm_pin.reproduce.spared`).

As the other figures of the reproduction (:mod:`~spacearm_pin.reproduce.figures`), each draws the
series its claim was computed from and annotates the numbers the claim states, written into
the PNG's ``tEXt`` chunk too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .figures import _pyplot, annotate, save_figure

#: Grid points per joint of the disturbance map (``plan --plot`` draws 31: fewer here, for the time budget).
MAP_POINTS = 25
#: The map's colours are clipped at this percentile (it grows without bound near a singular J*).
MAP_CLIP_PERCENTILE = 95


def plot_spared_rotation(
    paper: dict[str, tuple[np.ndarray, np.ndarray]],
    paper_numbers: dict[str, dict[str, Any]],
    ours: tuple[np.ndarray, np.ndarray],
    ours_numbers: dict[str, Any],
    bound_deg: float,
    path: str | Path,
) -> Path:
    """The satellite's rotation over normalised time, the paper's plans and ours, with their reported figures.

    Args:
        paper: plan name -> times [s] (N,) and the satellite's rotation [rad] (N,).
        paper_numbers: plan name -> ``largest_rotation_deg``, ``miss_m`` (as reported).
        ours: our plan's times [s] (M,) and rotation [rad] (M,).
        ours_numbers: ``largest_rotation_deg``, ``final_rotation_deg``, ``miss_m``, ``duration_s`` (as reported).
        bound_deg: the claim's bound [deg] on our largest rotation.
        path: PNG file.
    """
    plt = _pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 4.6))
    t, angle = ours
    for k, (name, (tp, ap)) in enumerate(paper.items()):
        ax.plot(tp / tp[-1], np.degrees(ap), color=f"C{k}", label=f"{name} ({tp[-1]:.3g} s)")
        i = int(np.argmax(ap))
        p = paper_numbers[name]
        annotate(ax, f"{name}: {p['largest_rotation_deg']:.3g} deg, miss {p['miss_m'] * 1e3:.3g} mm",
                 (tp[i] / tp[-1], np.degrees(ap[i])), (-300, 10 - 28 * k), color=f"C{k}")  # fmt: skip
    ax.plot(t / t[-1], np.degrees(angle), color="k", label=f"ours, min-rotation ({ours_numbers['duration_s']:.4g} s)")
    ax.axhline(bound_deg, color="k", ls=":", lw=1, label=f"a tenth of the sec. 2.2 motion's: {bound_deg:.3g} deg")
    ax.set(xlabel="normalised time t / T [-]", ylabel="satellite rotation from its start [deg]",
           title="the paper's plans and ours, the default satellite free")  # fmt: skip
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right", bbox_to_anchor=(1.0, 0.1))  # above our curve and the bound
    bx.plot(t / t[-1], np.degrees(angle), color="k", lw=0.6, label="ours")
    bx.axhline(bound_deg, color="red", ls="--", lw=1, label=f"bound {bound_deg:.3g} deg")
    i = int(np.argmax(angle))
    annotate(bx, f"largest {ours_numbers['largest_rotation_deg']:.3g} deg", (t[i] / t[-1], np.degrees(angle[i])),
             (-160, 12))  # fmt: skip
    annotate(bx, f"final {ours_numbers['final_rotation_deg']:.3g} deg, miss {ours_numbers['miss_m'] * 1e3:.3g} mm",
             (1.0, np.degrees(angle[-1])), (-230, -30))  # fmt: skip
    high = bx.get_ylim()[1]
    bx.set_ylim(0.0, max(high, 1.25 * bound_deg))
    bx.set(xlabel="normalised time t / T [-]", ylabel="satellite rotation [deg]",
           title="ours alone: the gait's loops turn the satellite and turn it back")  # fmt: skip
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7, loc="lower right")
    fig.suptitle("the satellite can be spared: its rotation during the paper's plans and during ours")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_disturbance_map(robot, q: np.ndarray, path: str | Path, frame: str | None = None) -> Path:
    """The disturbance map (Dubowsky and Torres) for vertical tool motion over (θ2, θ3), θ1 = 0, with our path.

    Args:
        robot: the 3-joint arm on its satellite.
        q: our path's joint angles [rad], shape (N, 3).
        path: PNG file.
        frame: the tool frame (default the robot's).
    """
    from ..motion.min_rotation_map import disturbance_map

    plt = _pyplot()
    lower, upper, _ = robot.joint_ranges()
    theta2, theta3 = (np.linspace(lower[k], upper[k], MAP_POINTS) for k in (1, 2))
    grid = np.degrees(disturbance_map(robot, theta2, theta3, np.array([0.0, 0.0, 1.0]), frame))
    fig, ax = plt.subplots(figsize=(7.5, 5.6))
    finite = grid[np.isfinite(grid)]
    top = float(np.percentile(finite, MAP_CLIP_PERCENTILE)) if finite.size else 1.0
    shown = ax.pcolormesh(theta3, theta2, np.minimum(grid, top), shading="auto")
    fig.colorbar(shown, ax=ax, label=f"deg per m of vertical tool motion (clipped at the {MAP_CLIP_PERCENTILE}th "
                 "percentile)")  # fmt: skip
    ax.plot(q[:, 2], q[:, 1], "w-", lw=0.5, label="our path (θ1 varies along it)")
    ax.plot(q[0, 2], q[0, 1], "ws", ms=5, label="start")
    ax.plot(q[-1, 2], q[-1, 1], "w*", ms=9, label="end")
    ax.set(xlabel="θ3 [rad]", ylabel="θ2 [rad]",
           title="disturbance map (Dubowsky-Torres), θ1 = 0: satellite rotation per metre of tool motion")  # fmt: skip
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return save_figure(fig, path)
