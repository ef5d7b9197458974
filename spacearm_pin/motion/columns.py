"""The one column order of every motion table the commands write (``torques`` and ``simulate``, either base).

Every CSV is a subsequence of one order, each table having the groups it has::

    t, q1..qN, dq1..dqN, [ddq1..ddqN], tau1..tauN,      the joints (ddq: torque profiles)
    [kinetic, work],                                    energy [J] (simulations)
    [x, y, z, [tip_speed, power]],                      the followed frame [m] (profiles; simulations
                                                        with the satellite free), its speed [m/s] and
                                                        the joints' power [W] (profiles)
    [base_x .. base_wz]                                 the satellite (``--base floating``)

``x,y,z`` and ``tip_speed`` are in the base frame with the base fixed and in the inertial frame
with the satellite free. Readers (the viewer) take columns by name.
"""

from __future__ import annotations

#: The joint groups, in order (``ddq`` only in torque profiles).
JOINT_PREFIXES = ("q", "dq", "ddq", "tau")
#: The energy columns [J] of a simulation: kinetic energy and the work of the joint torques.
ENERGY_COLUMNS = ("kinetic", "work")
#: The followed frame's position [m].
FRAME_COLUMNS = ("x", "y", "z")
#: A torque profile's frame speed [m/s] and power [W].
PROFILE_SCALARS = ("tip_speed", "power")
#: The satellite's columns (``--base floating``): base_link's origin [m], unit quaternion
#: (scalar last), velocity [m/s] and angular velocity [rad/s], inertial frame.
BASE_COLUMNS = (
    "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw",
    "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
)  # fmt: skip


def motion_columns(
    nv: int,
    *,
    accelerations: bool = False,
    energy: bool = False,
    frame: bool = False,
    profile: bool = False,
    base: bool = False,
) -> list[str]:
    """The columns of a motion table, in the one order of :mod:`this module <.columns>`.

    Args:
        nv: number of joints.
        accelerations: with ``ddq1..ddqN``.
        energy: with ``kinetic,work``.
        frame: with ``x,y,z``.
        profile: with ``x,y,z,tip_speed,power`` (implies ``frame``).
        base: with the satellite's :data:`BASE_COLUMNS`.
    """
    prefixes = [p for p in JOINT_PREFIXES if accelerations or p != "ddq"]
    out = ["t", *(f"{p}{k + 1}" for p in prefixes for k in range(nv))]
    if energy:
        out += ENERGY_COLUMNS
    if frame or profile:
        out += FRAME_COLUMNS
    if profile:
        out += PROFILE_SCALARS
    if base:
        out += BASE_COLUMNS
    return out


def superset_order(nv: int) -> list[str]:
    """Every column any table may have, in their order (each table's columns are a subsequence)."""
    return motion_columns(nv, accelerations=True, energy=True, profile=True, base=True)
