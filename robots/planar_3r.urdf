<?xml version="1.0"?>
<!--
planar_3r: planar 3R manipulator of chapter 6, sections 6.1-6.3 (fig. 6.1)
(also the planar Jacobian by instantaneous centres in 6.4).
Geometry (metres): l1 = 2, l2 = 1, l3 = 1.  Joints j1, j2, j3 revolute about +z.
  j1 at the origin, j2 at (l1,0,0) from j1, j3 at (l2,0,0) from j2,
  tool (the end point) at (l3,0,0) from j3.  All angles zero: arm along +x, tool = (4,0,0).
  x = l1 cos t1 + l2 cos(t1+t2) + l3 cos(t1+t2+t3)
  y = l1 sin t1 + l2 sin(t1+t2) + l3 sin(t1+t2+t3),   Phi = t1+t2+t3.
Limits -pi..pi.  Frame `tool` sits on link3.
-->
<robot name="planar_3r">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.4 0.4 0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0283333" ixy="0" ixz="0" iyy="0.0283333" iyz="0" izz="0.0533333"/>
    </inertial>
  </link>
  <link name="link1">
    <visual name="joint1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link1">
      <origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="2"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="2"/>
      <inertia ixx="0.667467" ixy="0" ixz="0" iyy="0.667467" iyz="0" izz="0.0016"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="50" velocity="2"/>
  </joint>
  <link name="link2">
    <visual name="joint2">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link2">
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1"/>
      <inertia ixx="0.0837333" ixy="0" ixz="0" iyy="0.0837333" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="50" velocity="2"/>
  </joint>
  <link name="link3">
    <visual name="joint3">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link3">
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1"/>
      <inertia ixx="0.0837333" ixy="0" ixz="0" iyy="0.0837333" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="50" velocity="2"/>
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
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
