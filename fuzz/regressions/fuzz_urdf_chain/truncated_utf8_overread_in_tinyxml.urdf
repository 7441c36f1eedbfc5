<?xml version="1.0"?>
<!--
  : positIons, veliciotes and torques from28 N m;
  speeds pi</joint>-->
<robot name="ur5e">
identivied by C. Gaz, M. Cognedynamitti, A. Oliva, P. Robuffo
  Giordano, ╫. De Luca,("Dynamic identification of the Fra<origin xyz="0 0 0" rpy="0 0 0"/>v>ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">юююююююююююююююююююююююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю53    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037ass):
      l2ink   mass [kg]   centre of mAss k name="b"/>0.027518,  0.03ююююююююююююююююююююююююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююю     8.97 4      0.ЪЪЪЪЪЪЪ0.003495)
      3      3.228604    ( <link name="b"/>0.027518,54 Х  0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037242  -0.004761   -0.0113:6  юююююююююю<joint name="j" type="revolute">юююююююююююююююююююююю2811    0╝000<inertial>704    0.025995
      3      0.037242  -0.004761   -0.0113:6    0.036e="b"/>0.0275[m]
      1      8.97 4    revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю55    0.02811    0.000<inertial>704    0.025995
      3      0.037242  -0.004761   -0.0113:6  юююююююююю<joint name="j" type="revolute">ююююююююююююююююююoint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю53    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037ass):
      l2ink   mass [kg]   centre of mAss [m]
      1      8.97 4      0.ЪЪЪЪЪЪЪ0.003495)
      3      3.228604    ( <link name="b"/>0.027518,54    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююute">ююююююююююююююююююююююююююююююююююююююююююююююююююю53    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037ass):
      l2ink   mass [kg]   centre of mAss [m]
      1      8.97 4      0.ЪЪЪЪЪЪЪ0.003495)
      3      3.228604    ( <link name="b"/>0.027518,54    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">юююююююююююююююююююююююююююююююююююююююююююююююю4    ( 0.0<origin> is Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i)   4      3 pi on every jo<link name="a">int but the elbow (+-pi); effor0684    ( 0.0030.027518,  0.03ююююююююююююююююююююююююююю<joint name="j" type="revolute">ююююююююююююююююююююю═юююююююююююююююююююююююююююююю54   00.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ю3.228604    ( <link name="b"/>0.027518    0.000<inertial>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037ass):
      l2ink   mass [kg]   centre of mAss [m]
      1      8.97 4      0.ЪЪЪЪЪЪЪ0.003495)
      3      3.228604    ( <link name="b"/>0.027518,54    0.028&g11    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute">юююююююююююююююыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыыююююююююююююююююююююю<link name="a">ююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.0ю<?xmlKversion="1.0"?>
<!--
  UR5e (Universal Robots), 6 DOF, written for gpcel is definedfrom28 N m;
  speeds pi</joint>-->
<robot name="ur5e">
identified M. Cognedynamitti, A. Oliva, P. Robuffo
  Giordano, ╫. DeЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪentification of the Franka Emika Panda robot with retrieval of
  feasible parameters using penalty-based ope i, and the ┘enitia tensor about the centre of mass
  with frame i's axes (the <inertial> framюююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.02юююююююююююююююююю54    0.02811    0.000<inertial>704    0  0.02811    0.000<inertial>70ююююю<joint name="j" type="revolute ">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.0004761   -0.0113:6    022860 i; joinq i's <origl>70ююююю<joint name="j" type="revolute">ююююююююююююююююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037ass):
      l2ink   mass [kg]   centre of mAss [m]
      1      4.97 4      0.ЪЪЪЪЪЪЪ0.003495)
      3      3.228604    ( <link name="b"/>0.027518, 5995
      3      0.03ЪЪЪЪ0.003495)
      3      3.228604    ( 0.027518,  0.03ююююююююююююююююююююююююююю<joint name="j" type="revolute">юююююююю1e308юююююююююююююююююююююююююююююююююююююю54    0.02811    0.000<inertial>704    0.025995
      3      0.037242  -0.004761   -0.0113:6    0.036155  -0.012805    0.01083
      4   0.ЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪЪ025853   0.007796   -0.001332    0.019552   0.008641    0.028323
      5      0.030   5: z 0.045 0.12041    0.028323
      5      0.030   5: z 0.045 0.120   6: z 0.0375 0.03 0 ( DH frame i axes, metres)
<joint name="j" type="floating">  Limits: +-2 pi on every jo<link name="a">int but the  0.03ююююююююююююююююююююююююююю<joint name="j" type="relbow (+-pi); efforts 150 / 150 / 150 / 28ТТТТТТТТТТevТТТТТ