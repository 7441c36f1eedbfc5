<robot name="slide">
  <link name="base"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="cart"/><origin xyz="0 0 0.1" rpy="0 0 0.5"/>
    <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
  <link name="cart"><inertial><origin xyz="0 0 0" rpy="0.1 0.2 0.3"/><mass value="2"/>
    <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.1" iyz="0" izz="0.15"/></inertial></link>
</robot>
