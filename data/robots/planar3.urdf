<?xml version="1.0"?>
<!--
  A planar three-link arm moving in a vertical plane (x-z), so gravity (0, 0, -9.81) acts on every
  joint. Made up for the framework's tests and studies, not a product. The joint axes are -y, so
  that a positive angle raises the arm; at q = 0 it lies along +x, 0.5 m above the base.
  Links are solid aluminium-like cylinders along their x axes (inertial rpy pitch pi/2 turns the
  cylinder's z axis into x): lengths 0.40, 0.35, 0.25 m, radii 0.025, 0.02, 0.015 m, masses 2.0,
  1.5, 0.8 kg, COM at mid-length; Ixx = Iyy = m (3 r^2 + L^2) / 12 about the transverse axes and
  Izz = m r^2 / 2 about the cylinder's axis, in the cylinder's frame.
-->
<robot name="planar3">
  <link name="base_link"/>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="upper_link"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="60" velocity="3"/>
  </joint>

  <link name="upper_link">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0269791666666667" ixy="0" ixz="0" iyy="0.0269791666666667" iyz="0" izz="0.000625"/>
    </inertial>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_link"/>
    <child link="middle_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="30" velocity="3"/>
  </joint>

  <link name="middle_link">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0154625" ixy="0" ixz="0" iyy="0.0154625" iyz="0" izz="0.0003"/>
    </inertial>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="middle_link"/>
    <child link="end_link"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.8" upper="2.8" effort="10" velocity="4"/>
  </joint>

  <link name="end_link">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00421166666666667" ixy="0" ixz="0" iyy="0.00421166666666667" iyz="0" izz="0.00009"/>
    </inertial>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="end_link"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool"/>
</robot>
