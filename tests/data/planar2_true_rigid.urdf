<?xml version="1.0"?>
<!--
  The rigid-body part of true_planar2() (src/sim/planar2.cpp) as a URDF: m = (2, 1.5) kg,
  l = (0.5, 0.4) m, a 0.3 kg point payload on a fixed joint at the tip; no friction (URDF has none
  that KDL uses).
  The arm moves in the vertical x-z plane; the joints turn about -y, so a positive angle lifts the
  link from the +x axis towards +z, and gravity is the default (0, 0, -9.81): q1 is link 1's angle
  from the horizontal, q2 link 2's relative to link 1, as in include/gpcomp/sim/planar2.hpp.
  Uniform links: centre of mass at l/2, inertia m l^2 / 12 about it (iyy; a thin rod, so ixx = 0).
-->
<robot name="planar2_true_rigid">
  <link name="base_link"/>
  <joint name="joint1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.041666666666666664" iyz="0" izz="0.041666666666666664"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.020000000000000004" iyz="0" izz="0.020000000000000004"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <!-- The point payload at the tip of link 2. -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
