"""The reactionless planner's joint-range centring on the Panda, with and without it (the README's figures).

Usage: ``python tools/reactionless_limits.py``. The case of ``tests/test_reactionless_limits.py``:
the Panda on a 200 kg satellite, joint 7 0.19 rad from its lower end, a goal 16 cm away. Prints,
for the least-norm motion (``centring_gain=0``) and the default centring, how far each motion
takes joint 7 past its end (negative: its least distance inside), the planner's largest attitude
and its miss, and the planning time; then the null space of ``[J*_p; K]`` at the start (one
direction on the Panda: how much of it is joint 7, the wrist roll). Last, the case of
``tests/test_reactionless_clearance.py`` (link 5 into the right finger): the least clearance over
the rows without and with the collision model's push, and the planning times.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from spacearm_pin.model.floating import load_floating_robot
from spacearm_pin.model.floating_dynamics import generalized_jacobian
from spacearm_pin.model.floating_state import full_configuration
from spacearm_pin.model.robots import find_robot_urdf
from spacearm_pin.motion.reactionless import CENTRING_GAIN, reaction_coupling, reactionless_motion

#: Start joints [rad] (fingers [m]) and the goal's offset [m] from the start's tool position.
Q0 = np.array([-0.031, -0.011, 0.041, -1.534, -0.025, 1.547, -2.704, 0.02, 0.02])
OFFSET = np.array([-0.155, -0.044, 0.007])
#: The same for the clearance case.
Q0_CONTACT = np.array([-0.51, -0.647, 1.268, -2.481, -1.511, 0.734, -1.679, 0.02, 0.02])
OFFSET_CONTACT = np.array([-0.134, 0.099, 0.089])


def main() -> None:
    """Print one line per motion."""
    robot = load_floating_robot(
        find_robot_urdf("panda"), base_mass=200.0, base_inertia=(20, 20, 20), base_com=(0, 0, -0.5), with_visuals=False
    )
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, Q0))
    goal = robot.data.oMf[robot.frame_id()].translation + OFFSET
    lower, upper, _ = robot.joint_ranges()
    for gain in (0.0, CENTRING_GAIN):
        begun = time.perf_counter()
        motion = reactionless_motion(robot, Q0, goal, 1.0, rate=100, joints=np.arange(7), centring_gain=gain)
        seconds = time.perf_counter() - begun
        excess = np.max(np.maximum(motion.q[:, :7] - upper[:7], lower[:7] - motion.q[:, :7]), axis=0)
        print(
            f"centring gain {gain:g} rad^2/s: joint 7 {excess[6]:+.4f} rad past its end (worst joint "
            f"{int(np.argmax(excess)) + 1}: {excess.max():+.4f}), attitude {motion.attitude_rad.max():.2g} rad, "
            f"miss {motion.miss_m:.2g} m, {seconds:.2f} s"
        )
    task = np.vstack([generalized_jacobian(robot, Q0)[:3, :7], reaction_coupling(robot, Q0)[:, :7]])
    direction = np.linalg.svd(task)[2][-1]
    print(f"null space of [J*_p; K] at the start: {np.round(direction * np.sign(direction[6]), 3).tolist()}")
    from spacearm_pin import load_robot
    from spacearm_pin.model.collision import load_collision_model

    fixed = load_robot(find_robot_urdf("panda"), with_visuals=False)
    collision = load_collision_model(fixed.path, fixed.model)
    pin.framesForwardKinematics(robot.model, robot.data, full_configuration(robot, Q0_CONTACT))
    goal = robot.data.oMf[robot.frame_id()].translation + OFFSET_CONTACT
    for given in (None, collision):
        begun = time.perf_counter()
        motion = reactionless_motion(robot, Q0_CONTACT, goal, 1.0, rate=100, joints=np.arange(7), collision=given)
        seconds = time.perf_counter() - begun
        assert collision is not None
        clearance = min(float(collision.distances(q).min()) for q in motion.q)
        print(
            f"collision push {'on ' if given is not None else 'off'}: least clearance {clearance * 1e3:+.2f} mm, "
            f"attitude {motion.attitude_rad.max():.2g} rad, miss {motion.miss_m:.2g} m, {seconds:.2f} s"
        )


if __name__ == "__main__":
    main()
