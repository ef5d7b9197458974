"""The arm on a free-floating satellite (issue 12, library core), against independent references.

References: momentum summed body by body from Pinocchio's body velocities (and Pinocchio's
centroidal momentum), the simulated motion itself (solve_ivp on free-flyer ABA), CRBA blocks,
finite differences of the simulated tool pose, the fixed-base robot for a huge satellite, and
a hand-written formulation by momentum conservation and Routh reduction
(``floating_reference.py``, no Pinocchio).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from spacearm_pin.exceptions import InertiaWarning, SpacearmError, UrdfError
from spacearm_pin.model.floating import (
    DEFAULT_SATELLITE_COM,
    DEFAULT_SATELLITE_INERTIA,
    DEFAULT_SATELLITE_MASS,
    SatelliteParamsError,
    load_floating_robot,
)
from spacearm_pin.model.floating_dynamics import (
    base_velocity,
    generalized_inertia,
    generalized_jacobian,
    momentum,
    system_com,
    zero_momentum_velocity,
)
from spacearm_pin.model.floating_inverse import ReducedInverseDynamics, reduced_inverse_dynamics
from spacearm_pin.model.floating_state import (
    arm_coordinates,
    configuration_rate,
    full_configuration,
    full_velocity,
    split_state,
    state_derivative,
    twist_world_to_local,
)
from spacearm_pin.model.robot import load_robot
from spacearm_pin.model.robots import find_robot_urdf

from .cases import PAPER, SEED, rng
from .floating_reference import Satellite, reduced_torques
from .floating_reference import generalized_inertia as reference_inertia

#: Momentum drift allowed along a simulation, relative to the sum of the bodies' momenta.
MOMENTUM_RTOL = 1e-9
#: solve_ivp tolerances of the reference simulations.
SIM_RTOL, SIM_ATOL = 1e-12, 1e-13
#: Agreement of two computations of the same quantity, relative to its scale.
EXACT_RTOL = 1e-9
#: Generalized Jacobian vs central differences of the simulated tool pose (step FD_STEP).
FD_RTOL, FD_STEP = 1e-6, 1e-4
#: Huge satellite: mass [kg], moments [kg m^2], and the agreement with the fixed base.
HUGE_MASS, HUGE_INERTIA, FIXED_BASE_RTOL = 1e9, 1e9, 1e-5
#: A satellite for the hand-derived comparison: off-centre CoM, unequal moments, tilted axes.
HAND_SATELLITE = {"mass": 800.0, "com": (-0.4, 0.2, -0.7), "moments": (300.0, 500.0, 400.0), "rpy": (0.3, -0.2, 0.5)}


def random_arm_states(robot, count, offset=0, scale=1.0):
    """Seeded (q, qd, qdd), each (count, n): angles within +-1.5 rad."""
    gen = rng(offset)
    n = robot.n
    return gen.uniform(-1.5, 1.5, (count, n)), scale * gen.normal(size=(count, n)), scale * gen.normal(size=(count, n))


def random_pose(gen):
    """A random base pose (7,): position in a 2 m cube, uniformly random attitude."""
    return np.concatenate([gen.uniform(-1, 1, 3), Rotation.random(random_state=gen).as_quat()])


def body_momenta(model, q_full, v_full):
    """Sum of the bodies' momenta [P, L about the origin] (inertial axes), and the sums of
    their magnitudes (linear, angular), from Pinocchio's body velocities one body at a time."""
    data = model.createData()
    pin.forwardKinematics(model, data, q_full, v_full)
    total = np.zeros(6)
    scale = np.zeros(2)
    for i in range(1, model.njoints):
        body = data.oMi[i].act(model.inertias[i] * data.v[i]).vector  # world axes, about the origin
        total += body
        scale += [np.linalg.norm(body[:3]), np.linalg.norm(body[3:])]
    return total, scale


def simulate_floating(robot, torque, duration, q0=None):
    """solve_ivp (DOP853) of ``state_derivative`` from rest at the identity pose."""
    q0 = np.zeros(robot.n) if q0 is None else q0
    y0 = np.concatenate([full_configuration(robot, q0), np.zeros(robot.model.nv)])
    return solve_ivp(
        lambda t, y: state_derivative(robot, y, torque(t)),
        (0.0, duration),
        y0,
        method="DOP853",
        rtol=SIM_RTOL,
        atol=SIM_ATOL,
        dense_output=True,
    )


def arm_torque(t):
    """Joint torques [N m] of the reference motion: smooth, all joints, well inside the limits."""
    return np.array([300.0 * np.sin(2.0 * t), 500.0 * np.sin(3.0 * t + 0.5), 200.0 * np.cos(2.5 * t)])


@pytest.fixture(scope="module")
def arm():
    return load_floating_robot(with_visuals=False)


@pytest.fixture(scope="module")
def arm_motion(arm):
    sol = simulate_floating(arm, arm_torque, 2.0)
    assert sol.success, sol.message
    times = np.linspace(0.0, 2.0, 41)[1:]
    return sol, times


# --- loading -------------------------------------------------------------------------------


def test_default_satellite_and_the_arm_on_it(arm):
    sat = arm.satellite
    assert sat.mass == DEFAULT_SATELLITE_MASS
    np.testing.assert_allclose(sat.com, DEFAULT_SATELLITE_COM)
    np.testing.assert_allclose(sat.inertia, np.diag(DEFAULT_SATELLITE_INERTIA))
    assert arm.root_link == "base_link" and arm.tool_frame == "tool" and arm.n == 3
    assert arm.model.nq == 10 and arm.model.nv == 9
    total = sum(arm.model.inertias[i].mass for i in range(1, arm.model.njoints))
    assert total == pytest.approx(DEFAULT_SATELLITE_MASS + PAPER.total_mass, rel=1e-14)
    assert np.all(arm.model.gravity.vector == 0.0)


def test_satellite_arguments_replace_the_root_link_own_inertial_only(write_urdf):
    """A root link with its own <inertial> and a link fixed to it: only the root's is replaced."""
    text = (
        '<?xml version="1.0"?><robot name="r">'
        '<link name="sat"><inertial><origin xyz="0.5 0 0"/><mass value="7"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>'
        '<link name="panel"><inertial><origin xyz="0 0.1 0"/><mass value="2"/>'
        '<inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/></inertial></link>'
        '<link name="arm"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
        '<joint name="fix" type="fixed"><parent link="sat"/><child link="panel"/><origin xyz="0 2 0"/></joint>'
        '<joint name="j" type="revolute"><parent link="sat"/><child link="arm"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    path = write_urdf(text)
    panel = pin.Inertia(2.0, np.array([0.0, 2.1, 0.0]), 0.5 * np.eye(3))  # in the sat frame, by hand
    from_urdf = load_floating_robot(path, with_visuals=False)
    assert from_urdf.satellite.source == {"mass": "urdf", "com": "urdf", "inertia": "urdf"}
    expected = pin.Inertia(7.0, np.array([0.5, 0.0, 0.0]), np.diag([1.0, 2.0, 3.0])).matrix() + panel.matrix()
    np.testing.assert_allclose(from_urdf.model.inertias[1].matrix(), expected, atol=1e-12)
    given = load_floating_robot(
        path, base_mass=100.0, base_inertia=(10, 20, 30), base_com=(0, 0, -1), with_visuals=False
    )
    expected = pin.Inertia(100.0, np.array([0.0, 0.0, -1.0]), np.diag([10.0, 20.0, 30.0])).matrix() + panel.matrix()
    np.testing.assert_allclose(given.model.inertias[1].matrix(), expected, atol=1e-12)
    assert given.satellite.source == {"mass": "argument", "com": "argument", "inertia": "argument"}


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"base_mass": -1.0}, "base_mass"),
        ({"base_mass": 0.0}, "base_mass"),
        ({"base_mass": float("nan")}, "base_mass"),
        ({"base_inertia": (1.0, 2.0)}, "base_inertia"),
        ({"base_inertia": (0.0, 1.0, 1.0)}, "base_inertia"),
        ({"base_com": ("a", 0, 0)}, "base_com"),
        ({"base_com": (0.0, float("inf"), 0.0)}, "base_com"),
    ],
)
def test_bad_satellite_parameters_are_one_line_errors(kwargs, name):
    with pytest.raises(SatelliteParamsError) as info:
        load_floating_robot(with_visuals=False, **kwargs)
    assert isinstance(info.value, SpacearmError) and info.value.name == name
    assert "\n" not in str(info.value) and name in str(info.value) and "expected" in str(info.value)


def test_the_bounds_the_messages_name_are_accepted():
    """Found by fuzzing: --base-mass 1e-6 was refused by a message saying "from 1e-06"."""
    from spacearm_pin.model.floating import MAX_SATELLITE_MASS, MAX_SATELLITE_MOMENT

    for kwargs in ({"base_mass": 1e-6}, {"base_mass": MAX_SATELLITE_MASS}, {"base_inertia": (1e-3, 1e-3, 1e-3)},
                   {"base_inertia": (MAX_SATELLITE_MOMENT,) * 3}):  # fmt: skip
        load_floating_robot(with_visuals=False, **kwargs)
    with pytest.raises(SatelliteParamsError):
        load_floating_robot(with_visuals=False, base_mass=0.99e-6)


def test_unknown_frame_and_impossible_satellite_inertia(arm):
    with pytest.raises(SpacearmError, match="no frame 'nope'"):
        generalized_jacobian(arm, np.zeros(3), frame="nope")
    with pytest.raises(SpacearmError, match="expected 'origin' or 'com'"):
        momentum(arm, full_configuration(arm, np.zeros(3)), np.zeros(9), about="tool")
    with pytest.warns(InertiaWarning, match="triangle inequality"):
        load_floating_robot(base_inertia=(1.0, 1.0, 3.0), with_visuals=False)


def test_an_arm_joint_with_several_dof_is_refused(write_urdf):
    text = (
        '<?xml version="1.0"?><robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<joint name="loose" type="floating"><parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(UrdfError, match="joint loose has 6 DOF, expected 1"):
        load_floating_robot(write_urdf(text), with_visuals=False)


# --- state conventions ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["spacearm", "double_pendulum_continuous"])
def test_state_conversions_against_pinocchio(name):
    """Base twist in inertial axes vs Pinocchio's frame velocity; dq/dt vs pin.integrate."""
    robot = load_floating_robot(None if name == "spacearm" else find_robot_urdf(name), with_visuals=False)
    model, data = robot.model, robot.model.createData()
    base = model.getFrameId(robot.root_link)
    gen = rng(11)
    for _ in range(10):
        q = gen.uniform(-3, 3, robot.n)
        q_full = full_configuration(robot, q, random_pose(gen))
        v_full = gen.normal(size=model.nv)
        np.testing.assert_allclose(arm_coordinates(robot, q_full), q, atol=1e-12)
        pin.forwardKinematics(model, data, q_full, v_full)
        expected = pin.getFrameVelocity(model, data, base, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
        state = split_state(robot, q_full, v_full)
        np.testing.assert_allclose(state.base_twist, expected, atol=1e-12)
        np.testing.assert_allclose(twist_world_to_local(state.base_pose, state.base_twist), v_full[:6], atol=1e-12)
        np.testing.assert_allclose(
            full_velocity(robot, state.base_pose, state.base_twist, state.qd), v_full, atol=1e-12
        )
        h = 1e-6
        fd = (pin.integrate(model, q_full, v_full * h) - pin.integrate(model, q_full, -v_full * h)) / (2 * h)
        np.testing.assert_allclose(configuration_rate(robot, q_full, v_full), fd, atol=1e-8)
        # ABA sees the unit quaternion even when the integrated one has drifted from unit norm
        tau = gen.normal(size=robot.n)
        accel = pin.aba(model, data, q_full, v_full, np.concatenate([np.zeros(6), tau]))
        drifted = q_full.copy()
        drifted[3:7] *= 1.01
        rate = state_derivative(robot, np.concatenate([drifted, v_full]), tau)
        np.testing.assert_allclose(rate[model.nq :], accel, atol=1e-9 * np.abs(accel).max())


# --- momentum, base velocity and generalized Jacobian along a simulated motion -------------


def test_simulated_motion_conserves_momentum_and_centre_of_mass(arm, arm_motion):
    sol, times = arm_motion
    nq = arm.model.nq
    com0 = pin.centerOfMass(arm.model, arm.model.createData(), sol.y[:nq, 0]).copy()
    worst = (0.0, None)
    for t in times:
        y = sol.sol(t)
        total, scale = body_momenta(arm.model, y[:nq], y[nq:])
        rel = max(np.linalg.norm(total[:3]) / scale[0], np.linalg.norm(total[3:]) / scale[1])
        worst = max(worst, (rel, t), key=lambda w: w[0])
        centroidal = pin.computeCentroidalMomentum(arm.model, arm.model.createData(), y[:nq], y[nq:]).vector
        assert np.linalg.norm(centroidal) <= MOMENTUM_RTOL * scale.sum(), f"t={t}: centroidal {centroidal}"
        drift = np.linalg.norm(system_com(arm, y[:nq]) - com0)
        assert drift <= MOMENTUM_RTOL * PAPER.total_length, f"t={t}: CoM drifted {drift} m"
    assert worst[0] <= MOMENTUM_RTOL, f"momentum drift {worst[0]:.2e} (relative) at t={worst[1]} s"
    # not vacuous: the satellite really moved
    final = split_state(arm, sol.y[:nq, -1], sol.y[nq:, -1])
    assert np.linalg.norm(Rotation.from_quat(final.base_pose[3:]).as_rotvec()) > 0.01


def test_momentum_function_matches_body_sums_at_nonzero_momentum(arm):
    """At random states (non-zero momentum) both reference points, and base_velocity(momentum=)."""
    gen = rng(12)
    for _ in range(10):
        q = gen.uniform(-1.5, 1.5, 3)
        pose = random_pose(gen)
        q_full, v_full = full_configuration(arm, q, pose), gen.normal(size=9)
        total, scale = body_momenta(arm.model, q_full, v_full)
        np.testing.assert_allclose(momentum(arm, q_full, v_full), total, atol=EXACT_RTOL * scale.max())
        com = pin.centerOfMass(arm.model, arm.model.createData(), q_full)
        about_com = total[3:] - np.cross(com, total[:3])
        np.testing.assert_allclose(
            momentum(arm, q_full, v_full, about="com")[3:], about_com, atol=EXACT_RTOL * scale.max()
        )
        # the base twist for a prescribed momentum reproduces that momentum
        qd = gen.normal(size=3)
        twist = base_velocity(arm, q, qd, base_pose=pose, momentum=total)
        v = np.concatenate([twist_world_to_local(pose, twist), qd])
        np.testing.assert_allclose(body_momenta(arm.model, q_full, v)[0], total, atol=EXACT_RTOL * scale.max())


def test_base_velocity_matches_the_simulation_and_crba_blocks(arm, arm_motion):
    sol, times = arm_motion
    nq = arm.model.nq
    data = arm.model.createData()
    for t in times:
        y = sol.sol(t)
        state = split_state(arm, y[:nq], y[nq:])
        ours = base_velocity(arm, state.q, state.qd, base_pose=state.base_pose)
        mass = pin.crba(arm.model, data, y[:nq])
        local = -np.linalg.solve(mass[:6, :6], mass[:6, 6:] @ state.qd)
        rot = pin.XYZQUATToSE3(state.base_pose).rotation
        from_blocks = np.concatenate([rot @ local[:3], rot @ local[3:]])
        scale = np.linalg.norm(state.base_twist)
        assert scale > 1e-4, "the satellite should be moving"
        np.testing.assert_allclose(ours, state.base_twist, atol=EXACT_RTOL * scale, err_msg=f"t={t}")
        np.testing.assert_allclose(from_blocks, state.base_twist, atol=EXACT_RTOL * scale, err_msg=f"t={t}")
        np.testing.assert_allclose(
            zero_momentum_velocity(arm, state.q, state.qd, state.base_pose), y[nq:], atol=EXACT_RTOL * scale
        )


def test_generalized_jacobian_matches_the_simulated_tool_motion(arm, arm_motion):
    sol, times = arm_motion
    nq, model = arm.model.nq, arm.model
    data = model.createData()
    tool = model.getFrameId("tool")

    def tool_pose(t):
        q_full = sol.sol(t)[:nq]
        q_full[3:7] /= np.linalg.norm(q_full[3:7])
        pin.forwardKinematics(model, data, q_full)
        return pin.updateFramePlacement(model, data, tool).copy()

    worst = (0.0, None)
    for t in times[:-1]:
        plus, minus = tool_pose(t + FD_STEP), tool_pose(t - FD_STEP)
        linear = (plus.translation - minus.translation) / (2 * FD_STEP)
        angular = pin.log3(plus.rotation @ minus.rotation.T) / (2 * FD_STEP)
        state = split_state(arm, sol.sol(t)[:nq], sol.sol(t)[nq:])
        predicted = generalized_jacobian(arm, state.q, base_pose=state.base_pose) @ state.qd
        measured = np.concatenate([linear, angular])
        err = np.linalg.norm(predicted - measured) / np.linalg.norm(measured)
        worst = max(worst, (err, t), key=lambda w: w[0])
    assert worst[0] <= FD_RTOL, f"J* qd vs d/dt tool pose: {worst[0]:.2e} (relative) at t={worst[1]} s"


# --- independent formulations --------------------------------------------------------------


@pytest.fixture(scope="module")
def hand_satellite_arm(tmp_path_factory):
    """The arm's URDF with a satellite <inertial> in base_link (tilted, with products)."""
    from spacearm_pin.model.urdf_file import default_urdf_path

    s = HAND_SATELLITE
    rot = Rotation.from_euler("xyz", s["rpy"]).as_matrix()  # URDF rpy: fixed axes x, y, z
    inertial = (
        f'<inertial><origin xyz="{" ".join(map(str, s["com"]))}" rpy="{" ".join(map(str, s["rpy"]))}"/>'
        f'<mass value="{s["mass"]}"/><inertia ixx="{s["moments"][0]}" ixy="0" ixz="0" iyy="{s["moments"][1]}" '
        f'iyz="0" izz="{s["moments"][2]}"/></inertial>'
    )
    text = default_urdf_path().read_text().replace('<link name="base_link">', f'<link name="base_link">{inertial}', 1)
    path = tmp_path_factory.mktemp("hand") / "arm_on_satellite.urdf"
    path.write_text(text)
    sat = Satellite(s["mass"], np.array(s["com"]), rot @ np.diag(s["moments"]) @ rot.T)
    return load_floating_robot(path, with_visuals=False), sat


def test_generalized_inertia_and_torques_match_a_hand_derivation(hand_satellite_arm):
    """H* and the reduced inverse dynamics vs Routh reduction of the hand-written kinematics."""
    robot, sat = hand_satellite_arm
    assert robot.satellite.source["inertia"] == "urdf"
    q, qd, qdd = random_arm_states(robot, 60, offset=13)
    ours = ReducedInverseDynamics(robot)(q, qd, qdd)
    h_star = generalized_inertia(robot, q)
    worst = (0.0, None)
    for i in range(len(q)):
        ref_h = reference_inertia(q[i], sat).real
        np.testing.assert_allclose(
            h_star[i], ref_h, atol=EXACT_RTOL * np.abs(ref_h).max(), err_msg=f"seed {SEED}, q={q[i]}"
        )
        ref = reduced_torques(q[i], qd[i], qdd[i], sat)
        err = np.max(np.abs(ours[i] - ref)) / np.max(np.abs(ref))
        worst = max(worst, (err, i), key=lambda w: w[0])
    i = worst[1]
    assert worst[0] <= EXACT_RTOL, f"seed {SEED}: worst state q={q[i]}, qd={qd[i]}, qdd={qdd[i]}: rel {worst[0]:.2e}"
    assert np.all(np.linalg.eigvalsh(h_star) > 0)


@pytest.mark.parametrize("name", ["spacearm", "double_pendulum_continuous"])
def test_reduced_torques_are_full_system_rnea_with_a_free_base(name):
    """At a random base pose, Pinocchio's RNEA at our base twist and acceleration leaves zero
    wrench on the base, the right joint torques and zero momentum (a per-state computation)."""
    robot = load_floating_robot(None if name == "spacearm" else find_robot_urdf(name), with_visuals=False)
    model, data = robot.model, robot.model.createData()
    q, qd, qdd = random_arm_states(robot, 30, offset=14)
    result = ReducedInverseDynamics(robot).solve(q, qd, qdd)
    gen = rng(15)
    for i in range(len(q)):
        pose = random_pose(gen)
        q_full = full_configuration(robot, q[i], pose)
        v_full = zero_momentum_velocity(robot, q[i], qd[i], pose)
        mass = pin.crba(model, data, q_full)
        bias = pin.rnea(model, data, q_full, v_full, np.concatenate([np.zeros(6), qdd[i]]))
        a_base = -np.linalg.solve(mass[:6, :6], bias[:6])
        full = pin.rnea(model, data, q_full, v_full, np.concatenate([a_base, qdd[i]]))
        scale = np.abs(full).max()
        np.testing.assert_allclose(full[:6], 0.0, atol=EXACT_RTOL * scale)
        np.testing.assert_allclose(result.tau[i], full[6:], atol=EXACT_RTOL * scale, err_msg=f"seed {SEED}, state {i}")
        # the base twist in base_link axes does not depend on the base pose
        np.testing.assert_allclose(v_full[:6], result.base_twist[i], atol=EXACT_RTOL * np.abs(v_full).max())
        assert np.abs(momentum(robot, q_full, v_full)).max() <= EXACT_RTOL * scale
    one = reduced_inverse_dynamics(robot, q[0], qd[0], qdd[0])
    assert one.shape == (robot.n,)
    np.testing.assert_allclose(one, result.tau[0], rtol=1e-12)


def test_a_huge_satellite_recovers_the_fixed_base(arm):
    heavy = load_floating_robot(base_mass=HUGE_MASS, base_inertia=(HUGE_INERTIA,) * 3, with_visuals=False)
    fixed = load_robot(with_visuals=False)
    q, qd, qdd = random_arm_states(heavy, 200, offset=16)
    tau_fixed = np.array([pin.rnea(fixed.model, fixed.data, *s) for s in zip(q, qd, qdd, strict=True)])
    scale = np.abs(tau_fixed).max(axis=0)
    err = np.abs(reduced_inverse_dynamics(heavy, q, qd, qdd) - tau_fixed) / scale
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= FIXED_BASE_RTOL, f"seed {SEED}: joint {worst[1] + 1}, state q={q[worst[0]]}: {err.max():.2e}"
    # the default satellite is not a fixed base: the same comparison fails clearly
    assert (np.abs(reduced_inverse_dynamics(arm, q, qd, qdd) - tau_fixed) / scale).max() > 1e3 * FIXED_BASE_RTOL
    # and the motion: fixed-base ABA vs the floating simulation with the huge satellite
    sol = simulate_floating(heavy, arm_torque, 1.0)
    ref = solve_ivp(
        lambda t, y: np.concatenate([y[3:], pin.aba(fixed.model, fixed.data, y[:3], y[3:], arm_torque(t))]),
        (0.0, 1.0),
        np.zeros(6),
        method="DOP853",
        rtol=SIM_RTOL,
        atol=SIM_ATOL,
        dense_output=True,
    )
    nq = heavy.model.nq
    for t in np.linspace(0.1, 1.0, 10):
        np.testing.assert_allclose(sol.sol(t)[7:nq], ref.sol(t)[:3], atol=FIXED_BASE_RTOL, err_msg=f"t={t}")


# --- another robot -------------------------------------------------------------------------


def test_ur5_on_a_satellite():
    robot = load_floating_robot(find_robot_urdf("ur5"), with_visuals=False)
    assert robot.root_link == "world" and robot.satellite.source["mass"] == "default" and robot.n == 6
    assert robot.tool_frame == "tool0"
    # ur5's base_link (4 kg, fixed to the massless root) stays on the satellite
    assert robot.model.inertias[1].mass == pytest.approx(DEFAULT_SATELLITE_MASS + 4.0, rel=1e-14)
    q, qd, qdd = random_arm_states(robot, 5, offset=17)
    assert generalized_inertia(robot, q[0]).shape == (6, 6)
    assert generalized_inertia(robot, q).shape == (5, 6, 6)
    assert generalized_jacobian(robot, q[0]).shape == (6, 6)
    assert base_velocity(robot, q[0], qd[0]).shape == (6,)
    assert reduced_inverse_dynamics(robot, q, qd, qdd).shape == (5, 6)
    torque = lambda t: 20.0 * np.sin(np.arange(1, 7) * t)  # noqa: E731
    sol = simulate_floating(robot, torque, 0.5, q0=q[0])
    assert sol.success, sol.message
    nq = robot.model.nq
    for t in np.linspace(0.05, 0.5, 10):
        total, scale = body_momenta(robot.model, sol.sol(t)[:nq], sol.sol(t)[nq:])
        rel = max(np.linalg.norm(total[:3]) / scale[0], np.linalg.norm(total[3:]) / scale[1])
        assert rel <= MOMENTUM_RTOL, f"t={t}: momentum drift {rel:.2e}"
