<?xml version="1.0"?>
<!-- A 3-joint arm for the forward-kinematics test (revolute z, revolute y, prismatic x). -->
<robot name="three_joint">
  <link name="base"/>
  <link name="turret">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.2 0 0"/><mass value="3"/><inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="slider">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="turret"/><child link="arm"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="2.0"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="arm"/><child link="slider"/>
    <origin xyz="0.4 0 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
</robot>
