<?xml version="1.0"?>
<!--
  spacearm: the 3-DOF space manipulator of Wang Yiquan et al., "Numerical simulation of
  trajectory planning for space manipulator", Spacecraft Environment Engineering 36(1):40-46,
  2019 (DOI 10.12126/see.2019.01.007).

  Conventions (SI units, radians):
  * base_link is the satellite (fixed, as in the paper, unless the base is freed; its inertial is
    the toolkit's default satellite, see below). Its frame: z up (the vertical axis of joint 1), x along
    the stretched arm at zero angles.
  * joint1 turns link 1 about the vertical +z. Link 1 sticks out horizontally, l1 = 0.300 m.
  * joint2 and joint3 turn links 2 and 3 in the vertical plane, about -y of their parent frame,
    so that positive theta2 and theta3 LIFT the arm: the CoM of link 2 sits at height
    +l2c*sin(theta2), as in the paper's eq. (4). l2 = l3 = 1.350 m.
  * tool is the tip of link 3: (3.0, 0, 0) m in the base frame at zero angles.
  * Masses and inertia tensors are table 2's, taken at each link's centre of mass in a link
    frame whose x axis runs along the link (z up at zero angles). The paper names the CoM
    distances l_ic but never gives them: here l_ic = l_i / 2 (uniform links), an assumption.
  * Link 1's tensor (Ixx = Izz = 0.1320, Iyy = 0.7654) breaks the triangle inequality
    Ixx + Izz >= Iyy: no rigid body has it. It is kept as printed; the toolkit warns about it.
  * Ranges: table 2 gives 180 degrees per joint, read as +-90 degrees about the zero pose.
  * Effort limits: the tip load of table 1 (up to 1000 N) held statically at full reach, so the
    lever arm from each joint axis to the tip at zero angles: joint1 3.0 m -> 3000 N*m,
    joint2 2.7 m -> 2700 N*m, joint3 1.35 m -> 1350 N*m.
  * Velocity limits: table 1's tip angular speed, 202 deg/s as printed (3.5256 rad/s). Any one
    joint turning alone turns the tip frame at its own rate, so no joint may exceed it.
    (The tip linear speed limit, 0.3 m/s, depends on the pose and is checked by the planners.)
  * Gravity: the paper is in micro-gravity; the loader gives zero gravity unless asked.
  * Mounting (an assumption: the paper gives none): joint 1 sits on a pedestal 0.5 m high
    (radius 0.12 m) at the centre of the satellite's top face, so the top face is 0.5 m below
    base_link's origin. Without it link 2 would lie on the top face at the zero pose and enter
    the satellite as soon as theta2 < 0. With it the arm is free over its whole range of theta1
    and theta3 at the others' zero pose, and theta2 may go down to -31.5 deg (spacearm info).
    The kinematics are the paper's (joint origins, axes, lengths unchanged).
  * Collision geometry (<collision>, for Pinocchio's GeometryModel with coal): the satellite box
    and the pedestal, each link as its visual cylinder (the joint housings are left out), the
    tool as its visual sphere.
-->
<robot name="spacearm">
  <material name="satellite_gold"><color rgba="0.85 0.68 0.25 1.0"/></material>
  <material name="joint_grey"><color rgba="0.35 0.35 0.40 1.0"/></material>
  <material name="link1_blue"><color rgba="0.20 0.40 0.85 1.0"/></material>
  <material name="link2_orange"><color rgba="0.95 0.50 0.15 1.0"/></material>
  <material name="link3_green"><color rgba="0.25 0.70 0.30 1.0"/></material>
  <material name="tool_red"><color rgba="0.85 0.15 0.15 1.0"/></material>

  <link name="base_link">
    <!-- The satellite body. With the base fixed (the paper's assumption) its mass does not enter
         the arm's dynamics; with the base free (spacearm's floating-base option) it is the satellite.
         The paper gives no satellite: these are the toolkit's defaults (an assumption, not data),
         overridden by the base-mass, base-inertia and base-com options.
         Mass 2500 kg: ETS-VII's chaser satellite (NASDA, 1997; 2,540 kg with its 2 m arm), rounded:
         the free-floating space-robot experiment of the paper's literature (Yoshida; Nenchev and
         Umetani), whose arm is about a tenth of the satellite's mass, as the paper's 237.5 kg arm is.
         Shape: a cube 2 m on a side whose CoM is 1 m below base_link's origin (joint 1) and whose
         principal moments are those of a uniform cube, m a^2 / 6 = 1666.667 kg m^2. The box itself
         hangs 0.5 m lower, below the pedestal (see Mounting above): the satellite's mass is taken
         as not uniform, its CoM 0.5 m above the box's centre, toward the arm (an assumption that
         keeps the satellite's dynamics as they were before the pedestal). -->
    <inertial>
      <origin xyz="0 0 -1.0" rpy="0 0 0"/>
      <mass value="2500"/>
      <inertia ixx="1666.6666666666667" ixy="0" ixz="0" iyy="1666.6666666666667" iyz="0" izz="1666.6666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -1.5" rpy="0 0 0"/>
      <geometry><box size="2.0 2.0 2.0"/></geometry>
      <material name="satellite_gold"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.5"/></geometry>
      <material name="joint_grey"/>
    </visual>
    <collision name="satellite_box">
      <origin xyz="0 0 -1.5" rpy="0 0 0"/>
      <geometry><box size="2.0 2.0 2.0"/></geometry>
    </collision>
    <collision name="pedestal">
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.5"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="3000" velocity="3.5255650890285457"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="12.5"/>
      <inertia ixx="0.1320" ixy="0" ixz="0" iyy="0.7654" iyz="0" izz="0.1320"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.30"/></geometry>
      <material name="link1_blue"/>
    </visual>
    <collision name="link1">
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.30"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.12"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="2700" velocity="3.5255650890285457"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.675 0 0" rpy="0 0 0"/>
      <mass value="112.5"/>
      <inertia ixx="0.6889" ixy="0" ixz="0" iyy="0.6869" iyz="0" izz="0.6869"/>
    </inertial>
    <visual>
      <origin xyz="0.675 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="1.35"/></geometry>
      <material name="link2_orange"/>
    </visual>
    <collision name="link2">
      <origin xyz="0.675 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="1.35"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.09" length="0.16"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1350" velocity="3.5255650890285457"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.675 0 0" rpy="0 0 0"/>
      <mass value="112.5"/>
      <inertia ixx="0.6889" ixy="0" ixz="0" iyy="0.6869" iyz="0" izz="0.6869"/>
    </inertial>
    <visual>
      <origin xyz="0.675 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="1.35"/></geometry>
      <material name="link3_green"/>
    </visual>
    <collision name="link3">
      <origin xyz="0.675 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="1.35"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.14"/></geometry>
      <material name="joint_grey"/>
    </visual>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="1.35 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="tool">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
</robot>
