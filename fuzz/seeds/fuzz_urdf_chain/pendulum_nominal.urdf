<?xml version="1.0"?>
<!--
  nominal_pendulum() (src/sim/pendulum.cpp) as a URDF: a 0.9 kg point mass 0.45 m from the joint,
  massless rod; q = 0 hangs straight down (the mass at z = -0.45), gravity (0, 0, -9.81).
  tau = m l^2 ddq + m g l sin(q).
-->
<robot name="pendulum_nominal">
  <link name="world"/>
  <joint name="hinge" type="continuous">
    <parent link="world"/>
    <child link="bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="bob">
    <inertial>
      <origin xyz="0 0 -0.45" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
