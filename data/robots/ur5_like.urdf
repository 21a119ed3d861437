<?xml version="1.0"?>
<!--
  A six-axis arm laid out like a Universal Robots UR5, for the framework's tests and benches; not
  UR's model of the UR5.

  Taken from Universal Robots' published DH parameters of the UR5 (standard DH, metres, rad):
    d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823,
    alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), and the link masses
    m = (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879) kg.
  Each URDF link frame is DH frame i-1 turned by theta_i, so joint i+1's origin in link i is
  xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0), and every axis is z.

  Approximated (not published numbers): centres of mass and inertias. Each link is a solid
  cylinder, Ixx = Iyy = m (3 r^2 + h^2) / 12, Izz = m r^2 / 2 in the cylinder's frame:
    shoulder   r 0.06,   h 0.15,    along z, COM (0, 0, 0.065)
    upper arm  r 0.054,  h 0.425,   along x (inertial rpy 0 pi/2 0), COM mid-link, 0.12 m along
               the joint axis (the real arm's tube runs beside the joints; DH's d4 hides it)
    forearm    r 0.04,   h 0.39225, along x, COM mid-link, 0.02 m along the joint axis
    wrist 1    r 0.04,   h 0.12,    along y (rpy pi/2 0 0, the next axis), COM (0, 0, 0.1)
    wrist 2    r 0.04,   h 0.12,    along y, COM (0, 0, 0.085)
    wrist 3    r 0.0375, h 0.0345,  along z, COM (0, 0, 0.07)
  Limits are of the order of the UR5's datasheet (not used by the dynamics). tool0 is the flange
  frame, without mass.
-->
<robot name="ur5_like">
  <link name="base_link"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0.065" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.0102675" iyz="0" izz="0.00666"/>
    </inertial>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.12" rpy="0 1.5707963267948966 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.132451" ixy="0" ixz="0" iyy="0.132451" iyz="0" izz="0.012237"/>
    </inertial>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.15"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.196125 0 0.02" rpy="0 1.5707963267948966 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.0300793" ixy="0" ixz="0" iyy="0.0300793" iyz="0" izz="0.00182"/>
    </inertial>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/>
    </inertial>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.085" rpy="1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0019504" ixy="0" ixz="0" iyy="0.0019504" iyz="0" izz="0.0009752"/>
    </inertial>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.46959e-05" ixy="0" ixz="0" iyy="8.46959e-05" iyz="0" izz="0.000132117"/>
    </inertial>
  </link>

  <joint name="tool0_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>

  <link name="tool0"/>
</robot>
