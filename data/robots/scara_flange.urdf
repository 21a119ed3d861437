<?xml version="1.0"?>
<!--
  paper_scara.urdf with a tool flange: a fixed link at the end of link 2 (0.25 m from the elbow,
  0.05 m below), its z axis pointing down (rpy pi about x), for payloads. The flange is an
  aluminium disc of 0.1 kg, radius 0.03 m, thickness 0.01 m (Izz = m r^2 / 2,
  Ixx = Iyy = m (3 r^2 + h^2) / 12), its COM 5 mm along its own z. tool0, the tool point, is a
  frame without mass 0.02 m beyond it. The reader merges both into link 2, so M and C differ
  from paper_scara.urdf's by the flange's mass and inertia only. Everything else as in paper_scara.urdf.
-->
<robot name="paper_scara_flange">
  <link name="base_link"/>

  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.09 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0034" iyz="0" izz="0.00356"/>
    </inertial>
  </link>

  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.02505 0.021125 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0282" iyz="0" izz="0.028695739125"/>
    </inertial>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="link2"/>
    <child link="flange"/>
    <origin xyz="0.25 0 -0.05" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.3333333333333e-05" ixy="0" ixz="0" iyy="2.3333333333333e-05" iyz="0" izz="4.5e-05"/>
    </inertial>
  </link>

  <joint name="tool0_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
  </joint>

  <link name="tool0"/>
</robot>
