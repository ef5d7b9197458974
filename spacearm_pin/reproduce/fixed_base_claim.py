"""The fixed-base claim of the reproduction: the paper's plans flown with the satellite free.

Three parts of :func:`~spacearm_pin.reproduce.run.run_claims` (the satellite-mass sweep in two
halves, the inertial tracking of the sec. 2.2 goal with the sec. 2.2 plan's rows) and the claim
built from them (:mod:`.fixed_base` computes the motions and misses).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..model.floating import DEFAULT_SATELLITE_MASS, load_floating_robot
from ..model.limits import CAPTURE_TOLERANCE
from ..plots import plot_mass_sweep
from .fixed_base import (
    SWEEP_MASSES,
    default_satellite_misses,
    fixed_base_summary,
    floating_rows,
    paper_motions,
    sweep_misses,
    tracked_miss,
)
from .run import COMPARE_GOAL, COMPARE_START, CONFIRMED, INVERSE_DURATION, INVERSE_TARGET, REFUTED, Claim


def fixed_base_sweep(robot, half: int) -> tuple[dict[str, Any] | None, dict[str, list[float]], dict[str, list]]:
    """The fixed-base plans with the satellite free: every other swept mass from ``half`` (0 or 1), a part each.

    The first half also flies them on the default satellite, and keeps per motion its times [s] and
    the default satellite's rotation [rad] over them (for the spared claim). :func:`sweep_merged`
    puts the two halves together.
    """
    kept: dict[str, list] = {}
    motions = paper_motions(robot, INVERSE_TARGET, INVERSE_DURATION, COMPARE_START, COMPARE_GOAL)
    default = default_satellite_misses(motions, kept) if half == 0 else None
    return default, sweep_misses(motions, SWEEP_MASSES[half::2]), kept


def sweep_merged(halves: list[tuple[dict[str, Any] | None, dict[str, list[float]], dict[str, list]]]):
    """The two parts of :func:`fixed_base_sweep` as ``fixed_base_check`` gives them in one, and the rotations kept."""
    (default, even, kept), (_, odd, _) = halves
    misses = {name: [float("nan")] * len(SWEEP_MASSES) for name in even}
    for name in even:
        misses[name][0::2], misses[name][1::2] = even[name], odd[name]
    assert default is not None
    return fixed_base_summary(default, SWEEP_MASSES, misses), kept


def fixed_base_tracking(robot) -> dict[str, Any]:
    """The sec. 2.2 goal tracked in the inertial frame, and the sec. 2.2 plan's rows with the satellite free."""
    motions = paper_motions(robot, INVERSE_TARGET, INVERSE_DURATION, COMPARE_START, COMPARE_GOAL)
    floating = load_floating_robot(with_visuals=False)
    t, q, base = floating_rows(floating, *motions[FIXED_BASE_SHOWN][:2])
    return {
        "tracked_inertial": tracked_miss(floating, np.zeros(3), INVERSE_TARGET, INVERSE_DURATION),
        "rows": (t, q, base),
    }


#: The motion of the fixed-base check shown in 3-D.
FIXED_BASE_SHOWN = "sec. 2.2 quintic"


def fixed_base_claim(
    claims: list[Claim],
    folder: Path,
    shown: list[dict[str, Any]],
    found: dict[str, Any],
    tracking: dict[str, Any],
) -> dict[str, Any]:
    """The fixed-base claim, its figure in ``folder`` and its motion appended to ``shown``."""
    found["tracked_inertial"] = tracking["tracked_inertial"]
    sweep = found["sweep"]
    plot_mass_sweep(
        np.array(sweep["masses_kg"]), {name: sweep[name] for name in found["default"]},
        folder / "fixed_base_sweep.png", "the fixed-base plans on a free satellite", tolerance=CAPTURE_TOLERANCE,
        default=DEFAULT_SATELLITE_MASS,
    )  # fmt: skip
    default = found["default"]
    name = FIXED_BASE_SHOWN
    t, q, base = tracking["rows"]
    shown.append({
        "claim": "fixed-base", "title": f"{name} plan with the {DEFAULT_SATELLITE_MASS:g} kg satellite free: it turns "
        f"{np.degrees(default[name]['max_rotation_rad']):.3g} deg, the tool misses the target by "
        f"{default[name]['miss_m']:.3g} m", "t": t, "q": q, "target": INVERSE_TARGET, "base_pose": base,
    })  # fmt: skip
    holds = all(r["miss_m"] <= CAPTURE_TOLERANCE for r in default.values())
    worst = max(default, key=lambda name: default[name]["miss_m"])
    parts = "; ".join(
        f"{name}: satellite turns {np.degrees(r['max_rotation_rad']):.3g} deg, tool misses by "
        f"{r['miss_m'] * 1e3:.3g} mm (fixed base {r['fixed_base_miss_m'] * 1e3:.2g} mm)"
        for name, r in default.items()
    )
    smallest = found["smallest_mass_kg"]
    needed = ", ".join(
        f"{name} {'>' + format(max(sweep['masses_kg']), 'g') if m is None else format(m, '.3g')} kg"
        for name, m in smallest.items()
    )
    claims.append(
        Claim(
            "fixed-base", "1, 2", "the fixed-base assumption holds for the paper's motions (the satellite does not "
            "move)", CONFIRMED if holds else REFUTED,
            f"with the default satellite ({DEFAULT_SATELLITE_MASS:g} kg, a 2 m cube; the paper gives none) free, the "
            f"joints following the fixed-base plans: {parts}. Worst: {worst}. Smallest satellite mass for which the "
            f"fixed-base plan still captures within +-{CAPTURE_TOLERANCE * 1e3:g} mm (swept 10 kg to 100 t): {needed}. "
            "The sec. 2.2 goal reached on a straight line in the inertial frame instead (--track inertial, "
            f"generalized Jacobian, {INVERSE_DURATION:g} s): the satellite turns "
            f"{np.degrees(found['tracked_inertial']['max_rotation_rad']):.3g} deg and the tool misses by "
            f"{found['tracked_inertial']['miss_m'] * 1e3:.2g} mm",
            figures=["fixed_base_sweep.png"], numbers=found,
        )
    )  # fmt: skip
    return found
