"""``simulate --base floating``'s table and summary: the fixed base's columns and figures, and the satellite's.

The table follows the one column order of :mod:`.columns` (``t, q, dq, tau, kinetic, work, x, y,
z`` then the base's); the summary has the fixed-base simulation's final state and energy balance
(:meth:`~spacearm_pin.motion.simulate.SimulationResult.summary`) with the satellite's figures.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.floating import FloatingRobot
from .columns import motion_columns
from .floating_motion import FloatingMotion


def floating_simulation_table(motion: FloatingMotion) -> tuple[list[str], np.ndarray]:
    """The columns (:func:`~.columns.motion_columns` with energy, frame and base) and the rows, (N, 3 n + 19)."""
    columns = motion_columns(motion.q.shape[1], energy=True, frame=True, base=True)
    table = np.column_stack(
        [motion.t, motion.q, motion.qd, motion.tau, motion.kinetic, motion.work, motion.p_frame,
         motion.base_pose, motion.base_twist]
    )  # fmt: skip
    return columns, table


def energy_balance(motion: FloatingMotion) -> dict[str, float]:
    """The work of the joint torques [J] against the change of the system's kinetic energy (zero gravity).

    Returns:
        ``work_J`` and ``delta_kinetic_J`` at the last row, ``balance_error_J`` the largest
        ``|W(t) - (T(t) - T(0))|`` over the rows (the integration's error).
    """
    change = motion.kinetic - motion.kinetic[0]
    return {
        "work_J": float(motion.work[-1]),
        "delta_kinetic_J": float(change[-1]),
        "balance_error_J": float(np.max(np.abs(motion.work - change))),
    }


def floating_simulation_summary(robot: FloatingRobot, motion: FloatingMotion, torque: np.ndarray) -> dict[str, Any]:
    """JSON-ready figures: the final state [rad, rad/s], the energy balance [J], the satellite and its reaction."""
    return {
        "torque_Nm": np.asarray(torque, dtype=float).tolist(),
        "rows": len(motion.t),
        "t_end_s": float(motion.t[-1]),
        "q_final_rad": motion.q[-1].tolist(),
        "v_final_rad_s": motion.qd[-1].tolist(),
        "energy": energy_balance(motion),
        "satellite": robot.satellite.to_dict(),
        **motion.summary(),
    }
