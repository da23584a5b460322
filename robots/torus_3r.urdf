<?xml version="1.0"?>
<!--
torus_3r: the three-joint arm of chapter 6, exercise 6.1 (fig. 6.2).
Geometry (metres): l1 = 3, l2 = 1.5, l3 = 1.
  j1 revolute about the vertical world z axis at the origin;
  link1 radial, along +x at home, from the j1 axis to j2 at (l1,0,0);
  j2 axis horizontal and tangent to the circle j2 moves on (along +y at home);
  j3 parallel to j2, at (l2,0,0) from j2 (arm stretched horizontally at home);
  P = frame `tool` at (l3,0,0) beyond j3 (on link3).  Home (all zero): P = (5.5, 0, 0).
  P = ((l1 + l2 c2 + l3 c23) c1, (l1 + l2 c2 + l3 c23) s1, -(l2 s2 + l3 s23))
  (rotation about +y turns +x towards -z).  Singular configurations lie on the tori
  (sqrt(x^2+y^2) - l1)^2 + z^2 = (l2 +- l3)^2 (t3 = 0 or pi; sqrt taken with the sign of
  l1 + l2 c2 + l3 c23 when P is beyond the j1 axis), and on the j1 axis.
  Here l1 > l2 + l3 (exercise 6.1(iii)): the singular tori are hollow.
Limits -pi..pi.
-->
<robot name="torus_3r">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual name="pedestal">
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.4"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.144792" ixy="0" ixz="0" iyy="0.144792" iyz="0" izz="0.15625"/>
    </inertial>
  </link>
  <link name="link1">
    <visual name="joint1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.2" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link1">
      <origin xyz="1.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.1" length="3"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="1.5 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="3"/>
      <inertia ixx="2.2575" ixy="0" ixz="0" iyy="2.2575" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="100" velocity="2"/>
  </joint>
  <link name="link2">
    <visual name="joint2">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.15" length="0.35"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link2">
      <origin xyz="0.75 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.08" length="1.5"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0.75 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.28365" ixy="0" ixz="0" iyy="0.28365" iyz="0" izz="0.0048"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="100" velocity="2"/>
  </joint>
  <link name="link3">
    <visual name="joint3">
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.12" length="0.3"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link3">
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="1"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1"/>
      <inertia ixx="0.0842333" ixy="0" ixz="0" iyy="0.0842333" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="50" velocity="2"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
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
