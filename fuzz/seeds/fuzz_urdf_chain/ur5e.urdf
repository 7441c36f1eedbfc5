<?xml version="1.0"?>
<!--
  UR5e (Universal Robots), 6 DOF, written for gpcomp from the manufacturer's published
  parameters; not copied from any other URDF. See datasets/urdf/README.md for the sources, what
  is approximated, and the licence (this file: same terms as gpcomp).

  Kinematics: the standard Denavit-Hartenberg table Universal Robots publishes for the UR5e,
      i   d [m]    a [m]     alpha [rad]
      1   0.1625   0         pi/2
      2   0       -0.425     0
      3   0       -0.3922    0
      4   0.1333   0         pi/2
      5   0.0997   0        -pi/2
      6   0.0996   0         0
  with T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i). Each link frame here is DH frame i-1 turned
  by Rz(q_i); the next joint's <origin> is then Tz(d_i) Tx(a_i) Rx(alpha_i): xyz = "a_i 0 d_i",
  rpy = "alpha_i 0 0". Joint axes are z. q = 0 is UR's DH zero pose (arm stretched horizontally).

  Dynamics: masses and centres of mass from the same published table (centres of mass in DH
  frame i; here moved into the link frame, the <inertial> frame keeping DH frame i's axes):
      i   mass [kg]   centre of mass in DH frame i [m]
      1   3.761       (0, -0.02561, 0.00193)
      2   8.058       (0.2125, 0, 0.11336)
      3   2.846       (0.15, 0, 0.0265)
      4   1.37        (0, -0.0018, 0.01634)
      5   1.3         (0, 0.0018, 0.01634)
      6   0.365       (0, 0, -0.001159)
  Inertia tensors are NOT published: they are solid-cylinder approximations about the centre of
  mass (I_axis = m r^2 / 2, I_perp = m (3 r^2 + L^2) / 12) with axis / radius / length
      1: y 0.060 0.150   2: x 0.054 0.425   3: x 0.040 0.392
      4: z 0.045 0.120   5: z 0.045 0.120   6: z 0.0375 0.030   (DH frame i axes, metres)
  Limits: +-2 pi on every joint but the elbow (+-pi); efforts 150 / 150 / 150 / 28 / 28 / 28 N m;
  speeds pi rad/s.
-->
<robot name="ur5e">
  <link name="base_link"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 0.13689" rpy="1.5707963267948966 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.0104368" ixy="0" ixz="0" iyy="0.0067698" iyz="0" izz="0.0104368"/>
    </inertial>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0117486" ixy="0" ixz="0" iyy="0.127164" iyz="0" izz="0.127164"/>
    </inertial>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.0022768" ixy="0" ixz="0" iyy="0.0375824" iyz="0" izz="0.0375824"/>
    </inertial>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 0.1315" rpy="1.5707963267948966 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.00233756" ixy="0" ixz="0" iyy="0.00233756" iyz="0" izz="0.00138713"/>
    </inertial>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 0.0979" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00221813" ixy="0" ixz="0" iyy="0.00221813" iyz="0" izz="0.00131625"/>
    </inertial>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.098441" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.000155695" ixy="0" ixz="0" iyy="0.000155695" iyz="0" izz="0.000256641"/>
    </inertial>
  </link>

  <!-- The tool flange: DH frame 6. -->
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
