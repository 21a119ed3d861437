<?xml version="1.0"?>
<!--
  The paper's 2-DOF SCARA (Chi, Yu, Yu, "Hybrid Tracking Control of 2-DOF SCARA Robot via
  Port-Controlled Hamiltonian and Backstepping", IEEE Access) as a physical arm whose M(q) and
  C(q, dq) dq are the printed M and the "consistent" Coriolis terms (Christoffel symbols of that M).
  Both axes are vertical, so gravity (0, 0, -9.81) exerts no joint torque.

  With l1 the first link's length, m1, lc1, I1 the first link's mass, centre of mass on its x axis
  and inertia about its COM (z), m2, c2 = (c2x, c2y), I2 the second link's, the printed
  coefficients are
    0.065    = I1 + m1 lc1^2 + m2 l1^2 + I2 + m2 |c2|^2   (M11 constant)
    0.003006 = m2 l1 c2x      (M11 has 2 x 0.003006 cos q2, M12 0.003006 cos q2)
    0.002535 = m2 l1 c2y      (M11 has -2 x 0.002535 sin q2, M12 -0.002535 sin q2)
    0.02934  = I2 + m2 |c2|^2 (M22, and the constant of M12)
  Chosen: l1 = 0.2 m, m1 = 1.0 kg, lc1 = 0.09 m, m2 = 0.6 kg. Then
    c2x = 0.003006 / 0.12 = 0.02505 m,   c2y = 0.002535 / 0.12 = 0.021125 m,
    I2  = 0.02934 - 0.6 (0.02505^2 + 0.021125^2) = 0.028695739125 kg m^2,
    I1  = 0.065 - 0.02934 - 0.6 x 0.2^2 - 1.0 x 0.09^2 = 0.00356 kg m^2.
  Every number is a short decimal, so M is the printed M to round-off. Ixx and Iyy (irrelevant
  about vertical axes) are chosen to satisfy the triangle inequality. The paper gives no joint
  limits: the joints are continuous.
-->
<robot name="paper_scara">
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
</robot>
