<?xml version="1.0"?>
<!--
  nominal_planar2() (src/sim/planar2.cpp) as a URDF: m = (1.8, 1.275) kg, l = (0.48, 0.42) m, no payload.
  The nominal model of gp-sim --urdf and of the gp-residual pipeline in the README.
  The arm moves in the vertical x-z plane; the joints turn about -y, so a positive angle lifts the
  link from the +x axis towards +z, and gravity is the default (0, 0, -9.81): q1 is link 1's angle
  from the horizontal, q2 link 2's relative to link 1, as in include/gpcomp/sim/planar2.hpp.
  Uniform links: centre of mass at l/2, inertia m l^2 / 12 about it (iyy; a thin rod, so ixx = 0).
-->
<robot name="planar2_nominal">
  <link name="base_link"/>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.24 0 0" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.03456" iyz="0" izz="0.03456"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.48 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.21 0 0" rpy="0 0 0"/>
      <mass value="1.275"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.018742499999999995" iyz="0" izz="0.018742499999999995"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.42 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
