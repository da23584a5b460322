<?xml version="1.0"?>
<!--
wrist_3r: the 3-R spherical wrist of chapter 6, section 6.5 (introduced in section 4.2).
Geometry (metres): three revolute joints j1, j2, j3 with axes z, y, z (each in the frame of
  the previous link; at zero angles world z, y, z), all through the origin (one point, the
  wrist centre).  K = R(t1, k) R(t2, j) R(t3, k).
  Frame `tool` is 0.2 m along the final z axis (on link3); at zero angles tool = (0, 0, 0.2).
  Angular Jacobian (world frame): J = [[0, -s1, c1 s2], [0, c1, s1 s2], [1, 0, c2]].
Limits -pi..pi.
-->
<robot name="wrist_3r">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.185" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.185" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00230833" ixy="0" ixz="0" iyy="0.00230833" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <link name="link1">
    <visual name="joint1">
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="yoke">
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><box size="0.04 0.24 0.02"/></geometry>
      <material name="blue"/>
    </visual>
    <visual name="yoke_left">
      <origin xyz="0 0.11 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.08"/></geometry>
      <material name="blue"/>
    </visual>
    <visual name="yoke_right">
      <origin xyz="0 -0.11 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.04 0.02 0.08"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00148" ixy="0" ixz="0" iyy="8e-05" iyz="0" izz="0.00148"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="20" velocity="3"/>
  </joint>
  <link name="link2">
    <visual name="joint2">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.035" length="0.2"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <mass value="0.2"/>
      <inertia ixx="0.000727917" ixy="0" ixz="0" iyy="0.000727917" iyz="0" izz="0.0001225"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="20" velocity="3"/>
  </joint>
  <link name="link3">
    <visual name="flange">
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.15"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000203125" ixy="0" ixz="0" iyy="0.000203125" iyz="0" izz="3.125e-05"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="20" velocity="3"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="red"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
  </joint>
</robot>
