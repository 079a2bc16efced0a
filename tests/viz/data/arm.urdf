<?xml version="1.0"?>
<!-- The paper scene's robot (scenes/paper_robot.toml) as URDF, with <visual> geometry of
     every kind (kept clear of the cable, which runs along the arm's axis) cable_sim.visuals reads: a cylinder and a sphere on the base, a box and two
     meshes on the arm (package:// and relative), and one mesh that does not exist. -->
<robot name="paper_arm">
  <material name="steel"><color rgba="0.6 0.62 0.66 1"/></material>
  <link name="base">
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry>
      <material name="steel"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
  </link>
  <link name="arm">
    <visual>
      <origin xyz="0.3 0 -0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><box size="0.05 0.06 0.6"/></geometry>
      <material name="orange"><color rgba="1 0.5 0 0.8"/></material>
    </visual>
    <visual>
      <origin xyz="0.6 0 0" rpy="0.1 0.2 0.3"/>
      <geometry><mesh filename="package://cable_viz_test/meshes/tool.stl" scale="0.5 0.5 0.5"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.45 0 -0.14"/>
      <geometry><mesh filename="../meshes/tool.stl"/></geometry>
    </visual>
    <visual>
      <geometry><mesh filename="package://cable_viz_test/meshes/missing.stl"/></geometry>
    </visual>
    <visual>
      <geometry><capsule radius="0.1" length="0.2"/></geometry>
    </visual>
  </link>
  <link name="tool"/>
  <joint name="joint_1" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="100" velocity="3.0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="arm"/><child link="tool"/>
    <origin xyz="0.6 0 0"/>
  </joint>
</robot>
