<?xml version="1.0"?>
<!--
  Franka Emika Panda, 7 DOF, written for gpcomp from published parameters; not copied from any
  other URDF (in particular not from franka_description). See datasets/urdf/README.md for the
  sources, what is approximated, and the licence (this file: same terms as gpcomp).

  Kinematics: the Craig (modified) Denavit-Hartenberg table Franka Emika publishes for the Panda
  (frankaemika.github.io, "Robot and interface specifications"),
      joint   a_{i-1} [m]   d_i [m]   alpha_{i-1} [rad]
      1        0            0.333      0
      2        0            0         -pi/2
      3        0            0.316      pi/2
      4        0.0825       0          pi/2
      5       -0.0825       0.384     -pi/2
      6        0            0          pi/2
      7        0.088        0          pi/2
      flange   0            0.107      0
  with T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i). Each link frame here is Craig
  frame i; joint i's <origin> is Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i):
  xyz = "a_{i-1}  -d_i sin(alpha_{i-1})  d_i cos(alpha_{i-1})", rpy = "alpha_{i-1} 0 0", then the
  rotation q_i about z. q = 0 is Franka's zero pose (arm stretched upwards, joint 4 at 0, which
  is outside joint 4's range of -3.0718 .. -0.0698 rad; the model is defined there all the same).

  Dynamics: the feasible parameters identified by C. Gaz, M. Cognetti, A. Oliva, P. Robuffo
  Giordano, A. De Luca, "Dynamic identification of the Franka Emika Panda robot with retrieval of
  feasible parameters using penalty-based optimization", IEEE RA-L 4(4), 2019 (Tables VIII and IX
  of its supplementary material, as listed in the authors' repository
  marcocognetti/FrankaEmikaPandaDynModel, matlab/ConvertDynPars2VREP/DynPars2VREP.m): per link
  the mass, the centre of mass in Craig frame i, and the inertia tensor about the centre of mass
  with frame i's axes (the <inertial> frame is frame i's axes at the centre of mass):
      link   mass [kg]   centre of mass [m]
      1      4.970684    ( 0.003875,  0.002081,  0)
      2      0.646926    (-0.003141, -0.02872,   0.003495)
      3      3.228604    ( 0.027518,  0.039252, -0.066502)
      4      3.587895    (-0.05317,   0.104419,  0.027454)
      5      1.225946    (-0.011953,  0.041065, -0.038437)
      6      1.666555    ( 0.060149, -0.014117, -0.010517)
      7      0.735522    ( 0.010517, -0.004252,  0.061597)
      link   Ixx        Ixy         Ixz         Iyy        Iyz         Izz   [kg m^2]
      1      0.70337   -0.000139    0.006772    0.70661    0.019169    0.009117
      2      0.007962  -0.003925    0.010254    0.02811    0.000704    0.025995
      3      0.037242  -0.004761   -0.011396    0.036155  -0.012805    0.01083
      4      0.025853   0.007796   -0.001332    0.019552   0.008641    0.028323
      5      0.035549  -0.002117   -0.004037    0.029474   0.000229    0.008627
      6      0.001964   0.000109   -0.001158    0.004354   0.000341    0.005433
      7      0.012516  -0.000428   -0.001196    0.010027  -0.000741    0.004815
  Link 1's centre of mass is at z = 0 in frame 1 as in the authors' file; other descriptions that
  cite the paper (franka_ros, MuJoCo Menagerie) put it at z = -0.04762. No joint torque depends on
  it (link 1 only turns about the vertical joint-1 axis, through its own z).
  The off-diagonal values are the tensor's elements (as URDF's ixy, ixz, iyz), not products of
  inertia with the opposite sign. Link 7 carries no hand or load. Nothing is approximated, but the
  parameters are one feasible solution of an identification, not a measurement of each link: only
  their combinations that the joint torques depend on are determined (see README.md).
  Limits: positions, velocities and torques from Franka's "Robot and interface specifications".
-->
<robot name="panda">
  <link name="panda_link0"/>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
  </link>

  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
  </link>

  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
  </link>

  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
  </link>

  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
  </link>

  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
  </link>

  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
  </link>

  <!-- The flange: Franka's frame 8, 0.107 m along z of frame 7. -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_link8"/>
</robot>
