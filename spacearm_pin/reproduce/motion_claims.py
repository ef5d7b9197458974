"""The motion claims of the reproduction: the simulations of sec. 2.1 and the inverse problem of sec. 2.2.

Two parts of :func:`~spacearm_pin.reproduce.run.run_claims`, each into claims and motions of its
own: the paper's one-joint simulations with eqs. (6)-(8) and with Pinocchio's ABA (at the zero
pose and a non-zero one, and with joint 1 spinning), and the sec. 2.2 point-to-point motion with
its torques and the miss at the target.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..dynamics import paper_inverse_dynamics
from ..model.arm import ArmParams
from ..model.batch import BatchRnea
from ..model.limits import CAPTURE_TOLERANCE
from ..motion.kinematics import ArmKinematics
from ..motion.simulate import sampled_torques, simulate
from ..motion.trajectory import point_to_point, sample_times
from ..verify.builtin import builtin_model
from .run import (
    CAVEATS,
    CONFIRMED,
    INVERSE_DURATION,
    INVERSE_TARGET,
    MISS_FIGURE,
    MODEL_ANGLE_TOL,
    NONZERO_POSE,
    PAPER_SIM_FIGURE,
    REFUTED,
    SIM_TORQUES,
    SPIN_FIGURE,
    SPIN_RATE,
    STILL_TOL,
    UNIFORM_TOL,
    Claim,
)


def sim_claims(claims: list[Claim], robot, folder: Path, kept: dict | None = None) -> dict[str, Any]:
    """The claims of sec. 2.1 (appended to ``claims``), their figures in ``folder``; ``kept``: the runs' motions."""
    from ..plots import plot_joint_motion
    from .figures import plot_paper_vs_aba, plot_spin

    model = robot.model
    paper_model = builtin_model("paper", robot)
    runs: dict[str, Any] = {}
    series: dict[str, dict[str, Any]] = {}
    for k, torque in enumerate(SIM_TORQUES):
        tau = np.zeros(3)
        tau[k] = torque
        for pose_name, q0 in (("zero", np.zeros(3)), ("nonzero", NONZERO_POSE)):
            res = simulate(model, tau, q0=q0, duration=5.0, dt=0.1)
            paper_res = simulate(model, tau, q0=q0, duration=5.0, dt=0.1, hand_model=paper_model)
            key = f"tau{k + 1}_{pose_name}"
            fig = f"fig{k + 2}_{pose_name}_pose.png"
            plot_joint_motion(
                res.t,
                res.q,
                res.qd,
                folder / fig,
                f"sec. 2.1.{k + 1}: tau{k + 1} = {torque:g} N m, q0 = {q0.tolist()}",
                joint_names=robot.joint_names,
            )
            dq = res.q[-1] - res.q[0]
            series[key] = {
                "t": res.t, "q": res.q, "q_paper": paper_res.q,
                "title": f"sec. 2.1.{k + 1}: tau{k + 1} = {torque:g} N m, q0 = {q0.tolist()} rad",
            }  # fmt: skip
            line = np.polyfit(res.t, res.qd[:, 0], 1)
            dev = float(np.max(np.abs(np.polyval(line, res.t) - res.qd[:, 0])) / max(np.ptp(res.qd[:, 0]), 1e-300))
            runs[key] = {
                "torque_Nm": tau.tolist(), "q0_rad": q0.tolist(), "delta_q_rad": dq.tolist(),
                "qd1_linearity_deviation": dev, "events": [[e.t, e.joint, e.bound] for e in res.events],
                "energy_balance_error_J": res.energy_error, "figure": fig,
                "paper_model_delta_q_rad": (paper_res.q[-1] - paper_res.q[0]).tolist(),
                "paper_model_max_angle_difference_rad": float(np.max(np.abs(paper_res.q - res.q))),
            }  # fmt: skip
    z, nz = runs["tau1_zero"], runs["tau1_nonzero"]

    def uncoupled(run: dict[str, Any]) -> bool:
        """qd1 grows uniformly and theta2, theta3 stay put."""
        still = all(abs(d) < STILL_TOL for d in run["delta_q_rad"][1:])
        return run["qd1_linearity_deviation"] <= UNIFORM_TOL and still

    verdict = (CONFIRMED if uncoupled(nz) else CAVEATS) if uncoupled(z) else REFUTED
    claims.append(
        Claim(
            "2.1.1", "2.1.1", "torque on joint 1 only: qd1 grows uniformly and theta2, theta3 do not move (no dynamic "
            "coupling, the planes being orthogonal)", verdict,
            f"from the zero pose yes: qd1 is linear in t (deviation {z['qd1_linearity_deviation']:.1g}), "
            "theta2, theta3 "
            f"stay at 0 (an equilibrium of the centrifugal terms). From q0 = {NONZERO_POSE.tolist()} the coupling is "
            f"there: theta2, theta3 move by {nz['delta_q_rad'][1]:.3g}, {nz['delta_q_rad'][2]:.3g} rad in 5 s "
            "and qd1 is "
            f"no longer linear (deviation {nz['qd1_linearity_deviation']:.2g}); the planes' orthogonality removes the "
            "inertial coupling (M12 = M13 = 0), not the centrifugal one",
            figures=[z["figure"], nz["figure"]], numbers={"zero": z, "nonzero": nz},
        )
    )  # fmt: skip
    z, nz = runs["tau2_zero"], runs["tau2_nonzero"]
    still1 = abs(z["delta_q_rad"][0]) < STILL_TOL and abs(nz["delta_q_rad"][0]) < STILL_TOL
    ratio = abs(z["delta_q_rad"][2]) / abs(z["delta_q_rad"][1])
    spinning = simulate(model, np.array([0.0, SIM_TORQUES[1], 0.0]), v0=np.array([SPIN_RATE, 0.0, 0.0]))
    spin_change = float(np.max(np.abs(spinning.qd[:, 0] - SPIN_RATE)) / SPIN_RATE)
    data = model.createData()
    momentum = np.array([pin.crba(model, data, q)[0] @ v for q, v in zip(spinning.q, spinning.qd, strict=True)])
    momentum_change = float(np.max(np.abs(momentum - momentum[0])) / abs(momentum[0]))
    plot_spin(
        spinning.t, spinning.qd[:, 0], SPIN_RATE, spin_change, momentum, folder / SPIN_FIGURE,
        f"sec. 2.1.2 caveat: tau2 = {SIM_TORQUES[1]:g} N m from q = 0 with qd1 = {SPIN_RATE:g} rad/s:\nqd1 is not "
        "constant (as claimed), the angular momentum about z is",
    )  # fmt: skip
    claims.append(
        Claim(
            "2.1.2", "2.1.2", "torque on joint 2 only: qd1 stays constant, theta2 and theta3 both move and affect "
            "each other, and torque 2 strongly drives link 3",
            CAVEATS if still1 and ratio > 1 else REFUTED,
            f"from rest theta1 stays at 0 (M12 = M13 = 0); theta2 moves {z['delta_q_rad'][1]:.3g} rad and theta3 "
            f"{z['delta_q_rad'][2]:.3g} rad, {ratio:.2f} times as much and the other way (a reaction through M23). "
            f"Caveat: qd1 stays constant only at qd1 = 0. Started at qd1 = {SPIN_RATE:g} rad/s, qd1 changes by "
            f"{100 * spin_change:.3g} % in 5 s as M11 changes: the angular momentum about the vertical axis is "
            f"conserved, not qd1 (M11 qd1 stays within {momentum_change:.1g} of its start, relative)",
            figures=[z["figure"], nz["figure"], SPIN_FIGURE],
            numbers={
                "zero": z,
                "nonzero": nz,
                "ratio_theta3_theta2": ratio,
                "qd1_relative_change_spinning": spin_change,
                "momentum_relative_change_spinning": momentum_change,
            },
        )
    )  # fmt: skip
    z, nz = runs["tau3_zero"], runs["tau3_nonzero"]
    order = abs(z["delta_q_rad"][2]) > abs(z["delta_q_rad"][1]) > STILL_TOL
    claims.append(
        Claim(
            "2.1.3", "2.1.3", "torque on joint 3 only: theta1 unchanged, link 3 moves most, link 2 somewhat",
            CONFIRMED if order and abs(z["delta_q_rad"][0]) < STILL_TOL else REFUTED,
            f"theta1 stays at 0; theta3 moves {z['delta_q_rad'][2]:.3g} rad, theta2 {z['delta_q_rad'][1]:.3g} rad",
            figures=[z["figure"], nz["figure"]], numbers={"zero": z, "nonzero": nz},
        )
    )  # fmt: skip
    worst = max(runs.values(), key=lambda r: r["paper_model_max_angle_difference_rad"])
    differences = {k: r["paper_model_max_angle_difference_rad"] for k, r in runs.items()}
    plot_paper_vs_aba(series, differences, folder / PAPER_SIM_FIGURE)
    claims.append(
        Claim(
            "2.1-validates-model", "2", "the simulations of sec. 2.1 verify the accuracy of the dynamic model",
            REFUTED if worst["paper_model_max_angle_difference_rad"] > MODEL_ANGLE_TOL else CONFIRMED,
            "the qualitative behaviour the paper reads from its figures is the same with eqs. (6)-(8) and with the "
            "correct dynamics, so it cannot tell them apart; yet simulated with eqs. (6)-(8) the angles differ from "
            f"Pinocchio's by up to {worst['paper_model_max_angle_difference_rad']:.3g} rad in 5 s",
            figures=[PAPER_SIM_FIGURE], numbers=differences,
        )
    )  # fmt: skip
    if kept is not None:  # the runs' motions, for the contact check
        kept.update({series[key]["title"]: (series[key]["t"], series[key]["q"]) for key in series})
    return runs


def sim_claims_kept(claims: list[Claim], robot, folder: Path) -> tuple[dict[str, Any], dict]:
    """:func:`sim_claims`, and the runs' motions (title -> (t, q)) for the contact check."""
    kept: dict = {}
    return sim_claims(claims, robot, folder, kept), kept


def inverse_claim(claims: list[Claim], robot, folder: Path, motions: list[dict[str, Any]]) -> dict[str, Any]:
    """The claim of sec. 2.2 (appended to ``claims``), its figures in ``folder``, its motions added to ``motions``."""
    from ..plots import plot_joint_motion
    from .figures import plot_inverse_miss

    model = robot.model
    kin = ArmKinematics.from_model(model)
    q_goal = kin.inverse(INVERSE_TARGET, np.zeros(3))
    out: dict[str, Any] = {"target_m": INVERSE_TARGET.tolist(), "q_goal_rad": q_goal.tolist()}
    params = ArmParams.from_model(model)
    figures = []
    kept: dict[str, dict[str, Any]] = {}
    for kind in ("cubic", "quintic"):
        t = sample_times(INVERSE_DURATION, 100.0)
        traj = point_to_point(np.zeros(3), q_goal, INVERSE_DURATION, t, kind)
        tau = BatchRnea(model)(traj.q, traj.qd, traj.qdd)
        tau_paper = paper_inverse_dynamics(params, traj.q, traj.qd, traj.qdd)
        fig = f"fig5_{kind}.png"
        plot_joint_motion(
            t,
            traj.q,
            traj.qd,
            folder / fig,
            f"sec. 2.2 ({kind}): target {INVERSE_TARGET.tolist()} m",
            tau,
            joint_names=robot.joint_names,
        )
        figures.append(fig)
        results, sims = {}, {}
        for name, profile in (("pinocchio", tau), ("paper", tau_paper)):
            feed = sampled_torques(t, profile)
            sim = simulate(model, feed, duration=INVERSE_DURATION, dt=0.1, rtol=1e-10, atol=1e-12)
            results[name] = float(np.linalg.norm(kin.tool_position(sim.q[-1]) - INVERSE_TARGET))
            sims[name] = sim
        kept[kind] = sims
        out[kind] = {
            "peak_torque_Nm": np.max(np.abs(tau), axis=0).tolist(),
            "final_error_m_rnea_torques": results["pinocchio"],
            "final_error_m_paper_torques": results["paper"],
            "max_torque_difference_paper_Nm": float(np.max(np.abs(tau_paper - tau))),
            "figure": fig,
        }
    labels = {"pinocchio": "RNEA torques", "paper": "eqs. (6)-(8) torques"}
    shown, sims = out["quintic"], kept["quintic"]
    plot_inverse_miss(
        sims["pinocchio"].t, {labels[n]: kin.tool_position(sims[n].q) for n in labels},
        {labels["pinocchio"]: shown["final_error_m_rnea_torques"],
         labels["paper"]: shown["final_error_m_paper_torques"]},
        INVERSE_TARGET, CAPTURE_TOLERANCE, folder / MISS_FIGURE,
    )  # fmt: skip
    figures.append(MISS_FIGURE)
    for name, miss in (("pinocchio", "final_error_m_rnea_torques"), ("paper", "final_error_m_paper_torques")):
        motions.append({
            "claim": "2.2", "title": f"sec. 2.2, quintic plan, {labels[name]} open loop: tool ends "
            f"{shown[miss]:.3g} m from the target", "t": sims[name].t, "q": sims[name].q, "target": INVERSE_TARGET,
        })  # fmt: skip
    ok = out["quintic"]["final_error_m_rnea_torques"] <= CAPTURE_TOLERANCE
    paper_ok = out["quintic"]["final_error_m_paper_torques"] <= CAPTURE_TOLERANCE
    claims.append(
        Claim(
            "2.2", "2.2", "IK -> joint interpolation with zero boundary velocity -> torques from eqs. (6)-(8) drive "
            "the arm smoothly to the target", CONFIRMED if ok and paper_ok else REFUTED,
            "the procedure is right but eqs. (6)-(8) are not: open loop, the RNEA torques of the quintic profile "
            "bring the "
            f"tool within {out['quintic']['final_error_m_rnea_torques']:.2g} m of {INVERSE_TARGET.tolist()} m in "
            f"{INVERSE_DURATION:g} s. With the torques of eqs. (6)-(8) the tool ends "
            f"{out['quintic']['final_error_m_paper_torques']:.3g} m away "
            f"({'inside' if paper_ok else 'outside'} the +-50 mm capture tolerance); they differ from the right ones "
            f"by up to {out['quintic']['max_torque_difference_paper_Nm']:.3g} N m",
            figures=figures, numbers=out,
        )
    )  # fmt: skip
    return out
