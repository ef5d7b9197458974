"""The paper's claims, each checked, with a verdict and the figures it rests on.

Runs the model checks, the dynamics verification of eqs. (5)-(8), the simulations of sec. 2.1
(at the paper's zero initial pose and at a non-zero one), the inverse problem of sec. 2.2,
the planners of sec. 3, the comparison on the real arm and the fixed-base check; draws the
figures into a folder and collects the motions to show in 3-D. Verdicts: ``confirmed``,
``refuted`` or ``confirmed with caveats``. :mod:`~spacearm_pin.reproduce.output` writes the
report.

The paper prints no torque magnitudes for sec. 2.1; the ones used here (10, 2 and 0.5 N m)
keep the motions of 5 s within the joint ranges or close to them, and are stated in the report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .. import progress
from ..dynamics import paper_kinetic_energy
from ..model.arm import ArmParams
from ..model.inertia import check_inertias
from ..model.limits import urdf_limit
from ..model.params import read_urdf_params
from ..verify.builtin import builtin_model
from ..verify.harness import verify_dynamics

CONFIRMED, REFUTED, CAVEATS = "confirmed", "refuted", "confirmed with caveats"
#: Torques [N m] of the one-joint simulations of sec. 2.1 (not printed in the paper).
SIM_TORQUES = (10.0, 2.0, 0.5)
#: The non-zero initial pose [rad] at which the coupling claims are checked again.
NONZERO_POSE = np.array([0.0, 0.5, -0.6])
#: Initial joint-1 rate [rad/s] at which "qd1 stays constant" under torque 2 is checked again.
SPIN_RATE = 0.05
#: A joint "does not move" when it moves less than this [rad] in 5 s.
STILL_TOL = 1e-9
#: "Grows uniformly": largest deviation of qd1 from a straight line, relative to its range.
UNIFORM_TOL = 1e-6
#: Angles [rad] within which a simulation of eqs. (6)-(8) would count as the correct motion.
MODEL_ANGLE_TOL = 1e-6
#: Sec. 2.2 target [m] (the paper prints none), start at rest at the zero pose, duration [s].
INVERSE_TARGET, INVERSE_DURATION = np.array([2.0, 0.8, 0.9]), 10.0
#: Samples of the dynamics verification.
VERIFY_SAMPLES = 2000
#: Start configuration [rad] and goal [m] of the planner comparison on the real arm.
COMPARE_START, COMPARE_GOAL = np.array([0.0, 0.3, -0.4]), np.array([2.0, 0.9, 0.8])
#: Figures of the refutations (reproduce/figures.py).
PAPER_SIM_FIGURE, SPIN_FIGURE = "fig2_4_paper_vs_aba.png", "fig3_qd1_spinning.png"
MISS_FIGURE, LIMITS_FIGURE = "fig5_miss_at_target.png", "planner_limits.png"
MODEL_FIGURE = "table2_eq5_eq7.png"
#: Eq. (7) printed, corrected and their difference, drawn with mathtext (reproduce/eq7_correction.py).
EQ7_FIGURE = "eq7_corrected.png"
#: The links of table 2 (the satellite's base_link is not one of them).
MODEL_LINKS = ("link1", "link2", "link3")


@dataclass
class Claim:
    """One claim of the paper and what the toolkit found."""

    id: str
    section: str
    claim: str
    verdict: str
    evidence: str
    figures: list[str] = field(default_factory=list)
    numbers: dict[str, Any] = field(default_factory=dict)


def rounded(x: Any) -> Any:
    """``x`` with every float rounded to 6 significant digits (as written to ``report.json``)."""
    if isinstance(x, float):
        return float(f"{x:.6g}")
    if isinstance(x, dict):
        return {k: rounded(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [rounded(v) for v in x]
    return x


def model_claims(claims: list[Claim]) -> None:
    """Check table 1's totals and table 2's tensors (from the URDF alone, read by yourdfpy).

    :func:`run_claims` runs it here while the parts run in the workers: they come first in the report.
    """
    params = read_urdf_params()
    claims.append(
        Claim(
            "table1-totals", "table 1/2", "total length 3000 mm and total mass 237.5 kg (table 1) agree with table 2",
            CONFIRMED if abs(params.moving_mass - 237.5) < 1e-9 and abs(params.total_length - 3.0) < 1e-12 else REFUTED,
            f"sum of table 2 (the links, without the satellite base_link): {params.moving_mass:g} kg, "
            f"{params.total_length * 1000:g} mm",
            numbers={"arm_mass_kg": params.moving_mass, "total_length_m": params.total_length},
        )
    )  # fmt: skip
    issues = check_inertias(params, warn=False)
    claims.append(
        Claim(
            "table2-inertia", "table 2", "the inertia tensors of table 2 belong to rigid links",
            REFUTED if issues else CONFIRMED,
            "; ".join(str(i) for i in issues) + ". Link 1 turns only about z, so its impossible Iyy never "
            "enters a motion. Links 2-3 pass, but a uniform 1.35 m, 112.5 kg rod would have Iyy = Izz = 17.09 kg m^2, "
            "25x the printed 0.6869.",
            numbers={"violations": [str(i) for i in issues]},
        )
    )  # fmt: skip


def _dynamics_claims(claims: list[Claim], robot, folder: Path) -> dict[str, Any]:
    from .figures import plot_model_claims

    report = verify_dynamics(builtin_model("paper", robot), robot, samples=VERIFY_SAMPLES, seed=0)
    j1, j2, j3 = report.joints
    out: dict[str, Any] = {}
    for jr, eq in ((j1, "6"), (j2, "7"), (j3, "8")):
        worst = jr.parts[jr.worst_part]
        out[f"eq{eq}"] = {
            "inertial_max_abs_Nm": jr.parts["inertial"].max_abs,
            "velocity_max_abs_Nm": jr.parts["velocity"].max_abs,
            "max_rel": worst.max_rel,
            "nonquadratic_max_abs_Nm": jr.nonquadratic_max_abs,
            "diagnosis": [str(t) for t in jr.diagnosis],
        }
    small = [jr for jr in (j1, j3) if jr.parts[jr.worst_part].max_rel < 1e-4]
    for jr, eq in ((j1, "6"), (j3, "8")):
        claims.append(
            Claim(
                f"eq{eq}", "1.4", f"eq. ({eq}) gives tau{jr.joint}",
                CAVEATS if jr in small else REFUTED,
                f"right up to reading table 2's tensor as one scalar I_i: largest error "
                f"{jr.parts[jr.worst_part].max_abs:.3g} N m ({jr.parts[jr.worst_part].max_rel:.2g} of the torque scale "
                f"{jr.scale:.4g} N m); hint {', '.join(str(t) for t in jr.diagnosis[:2])}",
                numbers=out[f"eq{eq}"],
            )
        )  # fmt: skip
    claims.append(
        Claim(
            "eq7", "1.4", "eq. (7) gives tau2", REFUTED if not j2.ok else CONFIRMED,
            f"inertial part exact, velocity part off by up to {j2.parts['velocity'].max_abs:.4g} N m "
            f"({j2.parts['velocity'].max_rel:.2g} of the scale): qd1^2 term {j2.pairs[(1, 1)]:.4g} N m, qd2*qd3 "
            f"{j2.pairs[(2, 3)]:.4g} N m, qd3^2 {j2.pairs[(3, 3)]:.4g} N m, and a term of fourth order in the "
            f"velocities (up to {j2.nonquadratic_max_abs:.4g} N m); hint {' '.join(str(t) for t in j2.diagnosis[:3])}",
            numbers=out["eq7"],
        )
    )  # fmt: skip
    params = ArmParams.from_model(robot.model)
    gen = np.random.default_rng(0)
    q = gen.uniform(-np.pi / 2, np.pi / 2, size=(500, 3))
    v = gen.uniform(-2, 2, size=(500, 3))
    data = robot.model.createData()
    reference = np.array([pin.computeKineticEnergy(robot.model, data, q[i], v[i]) for i in range(len(q))])
    energy = paper_kinetic_energy(params, q, v)
    rel = float(np.max(np.abs(energy - reference) / np.maximum(reference, 1e-12)))
    out["eq7"]["velocity_pairs_max_abs_Nm"] = {f"qd{i}*qd{j}": e for (i, j), e in sorted(j2.pairs.items())}
    terms = {**out["eq7"]["velocity_pairs_max_abs_Nm"], "4th order": j2.nonquadratic_max_abs}
    links = read_urdf_params().links
    inertias = {name: links[name].inertia for name in MODEL_LINKS if name in links}
    plot_model_claims(inertias, (energy, reference), rel, terms, folder / MODEL_FIGURE)
    for claim in claims:
        if claim.id == "eq7":  # and table2-inertia, made before this part (see run_claims)
            claim.figures.append(MODEL_FIGURE)
    claims.append(
        Claim(
            "eq5", "1.4", "eq. (5) is the arm's kinetic energy", REFUTED if rel > 1e-3 else CAVEATS,
            f"as printed (l2c in the link-3 radius, where eqs. (6) and (8) have l2) it differs from Pinocchio's "
            f"kinetic energy by up to {100 * rel:.3g} % on 500 seeded states",
            figures=[MODEL_FIGURE], numbers={"max_rel_error": rel},
        )
    )  # fmt: skip
    structural = {c.name: c.passed for c in report.structural}
    out["structural"] = structural
    out["verify_seconds"] = report.seconds
    return out


def _eq7_corrected(robot, folder: Path) -> dict[str, Any]:
    """Eq. (7) printed, corrected and their difference (LaTeX), checked, and drawn as a mathtext PNG.

    A part of its own (its LaTeX read-back is most of the dynamics' CPU time); :func:`run_claims`
    hands the result to eq. (7)'s claim.
    """
    from .eq7_correction import eq7_correction, render_png

    found = eq7_correction(robot)
    render_png(found, folder / EQ7_FIGURE)
    return found


def _planner_claims(claims: list[Claim], robot, folder: Path, motions: list[dict[str, Any]]) -> dict[str, Any]:
    from ..model.limits import TIP_SPEED_LIMIT
    from ..motion.planners import bisection_plan, linear_plan
    from ..plots import plot_comparison, plot_plans
    from .comparison import compare_planners
    from .figures import plot_planner_limits

    start, goal = np.zeros(3), np.array([10.0, 10.0, 10.0])
    lin, bis = linear_plan(start, goal, 100), bisection_plan(start, goal, 0.1)
    plot_plans([lin, bis], folder / "fig6_7_planners.png", "sec. 3.3: (0,0,0) -> (10,10,10)")
    claims.append(
        Claim(
            "3.3-linear", "3.3", "equal-spacing line, 100 points: precision 0.17",
            CONFIRMED if abs(lin.final_error - 0.17) < 0.005 else REFUTED,
            f"last point {lin.final_error:.4f} from the goal (= L/101 with L = {np.linalg.norm(goal):.4f}); reading "
            "eq. (11) literally (x_i = x_0 + dx for every i) would put all 100 points at P_1",
            figures=["fig6_7_planners.png"], numbers={"count": lin.count, "final_error": lin.final_error},
        )
    )  # fmt: skip
    claims.append(
        Claim(
            "3.3-bisection", "3.3", "bisection with xi = 0.1 needs only 8 points and reaches 0.067",
            CONFIRMED if bis.count == 8 and abs(bis.final_error - 0.067) < 0.001 else REFUTED,
            f"{bis.count} points, last {bis.final_error:.5f} from the goal (the paper truncates to 0.067)",
            figures=["fig6_7_planners.png"], numbers={"count": bis.count, "final_error": bis.final_error},
        )
    )  # fmt: skip
    series: dict[str, dict[str, Any]] = {}
    table = compare_planners(robot, COMPARE_START, COMPARE_GOAL, keep=series)
    plot_comparison(table, folder / "planner_comparison.png", "planners driving the real arm")
    by = {r["label"]: r for r in table}
    effort = urdf_limit(robot.model.effortLimit)  # a zero or missing limit is no limit
    plot_planner_limits(series, by, effort, TIP_SPEED_LIMIT, folder / LIMITS_FIGURE)
    over = {
        label: [
            [j + 1, peak, float(effort[j])]
            for j, peak in enumerate(row["peak_torque_per_joint_Nm"])
            if peak > effort[j]
        ]
        for label, row in by.items()
    }
    over_text = "; ".join(
        f"{label}: " + ", ".join(f"joint {j} {peak:.4g} > {limit:g} N m" for j, peak, limit in found)
        for label, found in over.items()
        if found
    )
    for label in ("bisection, 1 s/point", "linear, 0.3 m/s", "bisection, 0.3 m/s", "smooth (ours)"):
        row, s = by[label], series[label]
        motions.append({
            "claim": "ours-smooth" if label == "smooth (ours)" else "3.3-bisection-better",
            "title": f"planner {label}: peak tip speed {row['peak_tip_speed_m_s']:.3g} m/s, peak torque "
            f"{row['peak_torque_Nm']:.4g} N m", "t": s["t"], "q": s["q"], "target": s["goal"],
            "points": s["points"] if label != "smooth (ours)" else None,
        })  # fmt: skip
    ours = by["smooth (ours)"]
    bis_paper, bis_speed, lin_speed = by["bisection, 1 s/point"], by["bisection, 0.3 m/s"], by["linear, 0.3 m/s"]
    claims.append(
        Claim(
            "3.3-bisection-better", "3.3", "bisection is more efficient and more precise than the equal-spacing line",
            (CAVEATS if not bis_paper["tip_speed_ok"] or bis_speed["capture_time_s"] > lin_speed["capture_time_s"]
             else CONFIRMED) if bis.count < lin.count and bis.final_error < lin.final_error else REFUTED,
            "as point sequences, yes (fewer points, nearer the goal). On the real arm: at 1 s per point its first "
            f"step drives the tip at {bis_paper['peak_tip_speed_m_s']:.3g} m/s, over table 1's 0.3 m/s; timed to "
            f"respect 0.3 m/s it captures at {bis_speed['capture_time_s']:.3g} s against the line's "
            f"{lin_speed['capture_time_s']:.3g} s, with peak torques of {bis_speed['peak_torque_Nm']:.4g} and "
            f"{lin_speed['peak_torque_Nm']:.4g} N m (both start and stop abruptly); "
            f"{'over the URDF effort limits: ' + over_text if over_text else 'all within the URDF effort limits'}. "
            "The paper's own example, "
            "(0,0,0) -> (10,10,10), is 14.4 m beyond the 3 m arm's reach",
            figures=["planner_comparison.png", LIMITS_FIGURE],
            numbers={"comparison": table, "over_effort_limits": {k: v for k, v in over.items() if v}},
        )
    )  # fmt: skip
    same_speed = [lin_speed, bis_speed]
    compliant = [r for r in table if r["tip_speed_ok"] and r is not ours]
    beats = all(ours[k] < r[k] for r in same_speed for k in ("peak_torque_Nm", "peak_power_W", "capture_time_s"))
    beats = beats and all(ours["capture_time_s"] < r["capture_time_s"] for r in compliant)
    claims.append(
        Claim(
            "ours-smooth", "toolkit", "a straight line with smooth speed ramps, cruising at 0.3 m/s, beats both "
            "planners: sooner inside the capture tolerance than any of them within table 1's tip speed, and with "
            "lower peak torque and power than both timed to that speed",
            CONFIRMED if beats and ours["tip_speed_ok"] else REFUTED,
            f"peak tip speed {ours['peak_tip_speed_m_s']:.4g} m/s, peak torque {ours['peak_torque_Nm']:.4g} N m "
            f"(line {lin_speed['peak_torque_Nm']:.4g}, bisection {bis_speed['peak_torque_Nm']:.4g}), peak power "
            f"{ours['peak_power_W']:.4g} W (line {lin_speed['peak_power_W']:.4g}, bisection "
            f"{bis_speed['peak_power_W']:.4g}), capture at {ours['capture_time_s']:.3g} s (line "
            f"{lin_speed['capture_time_s']:.3g} s, bisection {bis_speed['capture_time_s']:.3g} s; the line at 1 s per "
            f"point {by['linear, 1 s/point']['capture_time_s']:.3g} s), final error {ours['final_error_m']:.2g} m",
            figures=["planner_comparison.png", LIMITS_FIGURE], numbers=ours,
        )
    )  # fmt: skip
    return {"comparison": table}


def _import_what_the_parts_share() -> None:
    """Import the libraries every part uses (matplotlib's Agg backend, scipy's integrators) in this process."""
    import scipy.integrate  # noqa: F401

    from ..plots import _pyplot

    _pyplot()


def run_claims(
    work: Path, robot, claims: list[Claim], motions: list[dict[str, Any]], jobs: int | None = None
) -> dict[str, Any]:
    """Check every claim: the model's (tables 1 and 2) in this process while the parts run, then the rest.

    The parts are independent: they run in up to ``jobs`` processes
    (:func:`~spacearm_pin.reproduce.parallel.run_tasks`), each into lists of its own, merged here
    in the serial order, so that the report does not depend on ``jobs``.

    Args:
        work: the folder the figures are written into.
        robot: the arm (fixed base, zero gravity).
        claims: appended to, one :class:`Claim` per claim.
        motions: appended to, the motions to show in 3-D
            (see :func:`~spacearm_pin.reproduce.scenes.build_scenes`).
        jobs: worker processes (default one per core; 1 runs every part here).

    Returns:
        The results, JSON-ready, by part.
    """
    from .contacts import contact_claim
    from .fixed_base_claim import fixed_base_claim, fixed_base_sweep, fixed_base_tracking, sweep_merged
    from .motion_claims import inverse_claim, sim_claims_kept
    from .parallel import run_tasks
    from .spared import spared_claim, spared_flight
    from .spared_plan import stored_plan

    plan, document = stored_plan()  # a bad file fails here, before any part runs

    def part(function, with_motions: bool = False):
        def task() -> tuple[Any, list[Claim], list[dict[str, Any]]]:
            found: list[Claim] = []
            shown: list[dict[str, Any]] = []
            result = function(found, robot, work, shown) if with_motions else function(found, robot, work)
            return result, found, shown

        return task

    # the longest first (CPU seconds in one process, loaded: 3.3, 3.2, 3.2, 2.1, 1.9, 1.7, 1.6, 1.3, 1.1;
    # python tools/reproduce_parts.py): the workers take them in this order
    tasks = {
        "eq7": ("the correction of eq. (7)", lambda: _eq7_corrected(robot, work)),
        "tracking": ("the inertial tracking of the sec. 2.2 goal", lambda: fixed_base_tracking(robot)),
        "sims": ("the simulations of sec. 2.1", part(sim_claims_kept)),
        "inverse": ("the inverse problem of sec. 2.2", part(inverse_claim, with_motions=True)),
        "flight": ("our plan that spares the satellite", lambda: spared_flight(plan, work)),
        "planners": ("the planners of sec. 3", part(_planner_claims, with_motions=True)),
        "even": ("the satellite-mass sweep of the fixed-base plans (half)", lambda: fixed_base_sweep(robot, 0)),
        "odd": ("the satellite-mass sweep of the fixed-base plans (other half)", lambda: fixed_base_sweep(robot, 1)),
        "dynamics": ("the dynamics verification of eqs. (5)-(8)", part(_dynamics_claims)),
    }
    _import_what_the_parts_share()  # once, before the workers fork, rather than once in each
    meanwhile = ("reading the URDF with yourdfpy and checking tables 1 and 2", lambda: model_claims(claims))
    keys = list(tasks)
    later: dict[str, Any] = {}  # the claims after the parts' (fixed base, contacts, spared), built in `after`

    def after(found: dict[int, Any]) -> None:
        """Everything but the dynamics and eq. (7) is in: the last claims and their figures, while those run."""
        done = {keys[i]: result for i, result in found.items()}
        later["claims"], later["motions"], later["results"] = [], [], {}
        sweep, rotations = sweep_merged([done["even"], done["odd"]])
        shown = [m for key in ("sims", "inverse", "planners") for m in done[key][2]]
        progress.stage("the fixed-base claim")
        fixed = fixed_base_claim(later["claims"], work, later["motions"], sweep, done["tracking"])
        progress.stage("the contacts of every motion")
        contacts = contact_claim(later["claims"], robot, shown + later["motions"], done["sims"][0][1])
        progress.stage("the claim that the satellite can be spared")
        rows = {r["label"]: r["peak_torque_per_joint_Nm"] for r in done["planners"][0]["comparison"]}
        torques = {"sec. 2.2 quintic": done["inverse"][0]["quintic"]["peak_torque_Nm"], **rows}
        spared = spared_claim(
            later["claims"], later["motions"], work, done["flight"], fixed, rotations, torques, document["generator"]
        )
        later["results"] = {"fixed_base": fixed, "contacts": contacts, "spared": spared}

    needed = {keys.index(key) for key in keys if key not in ("eq7", "dynamics")}
    done = dict(zip(keys, run_tasks(list(tasks.values()), jobs, meanwhile, then=(needed, after)), strict=True))
    eq7 = done["eq7"]
    (sim_runs, _), sim_found, sim_shown = done["sims"]
    results: dict[str, Any] = {}
    for key, (result, found, shown) in (
        ("dynamics", done["dynamics"]), ("simulations", (sim_runs, sim_found, sim_shown)),
        ("inverse_problem", done["inverse"]), ("planners", done["planners"]),
    ):  # fmt: skip
        results[key] = result
        claims.extend(found)
        motions.extend(shown)
    for claim in claims:
        if claim.id == "table2-inertia":  # the model claims' figure comes from the dynamics part
            claim.figures.append(MODEL_FIGURE)
        if claim.id == "eq7":  # eq. (7) printed, corrected and their difference
            claim.figures.append(EQ7_FIGURE)
            claim.numbers["equations_latex"] = eq7
    claims.extend(later["claims"])
    motions.extend(later["motions"])
    results.update(later["results"])
    return results
