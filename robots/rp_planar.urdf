<?xml version="1.0"?>
<!--
rp_planar: planar RP manipulator of chapter 6, exercise 6.3(ii).
Geometry (metres): revolute joint `theta` about z at the origin; then prismatic joint `d`
  sliding along the x axis of link1 (world x at home), also at the origin;
  point Q = frame `tool` at (1,0,0) on link2 at home.  Q = ((1+d) cos theta, (1+d) sin theta).
Limits: theta -pi..pi; d -0.5..1.5 m.
-->
<robot name="rp_planar">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.3 0.3 0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0166667" ixy="0" ixz="0" iyy="0.0166667" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="link1">
    <visual name="joint_theta">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="guide">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="2.2 0.08 0.04"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.6052" iyz="0" izz="0.6058"/>
    </inertial>
  </link>
  <joint name="theta" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="50" velocity="2"/>
  </joint>
  <link name="link2">
    <visual name="slider">
      <origin xyz="0.5 0 0.05" rpy="0 0 0"/>
      <geometry><box size="1 0.05 0.05"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0.5 0 0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000208333" ixy="0" ixz="0" iyy="0.0417708" iyz="0" izz="0.0417708"/>
    </inertial>
  </link>
  <joint name="d" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.5" effort="100" velocity="0.5"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="red"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
