<?xml version="1.0"?>
<!--
continuous_2r: TEST FIXTURE (not a book robot).
Chain: base_link -c1-> link1 -r2-> link2 -c3-> link3 -p4-> link4 -fixed-> tool
  c1 continuous about z at the origin
  r2 revolute   about y at (0,0,0.3) from c1, limits -pi/2..pi/2
  c3 continuous about z at (0.3,0,0) from r2
  p4 prismatic  along x at (0.1,0,0) from c3, limits 0..0.2 m
  tool at (0.1,0,0) from p4 (on link4).  Home tool = (0.5, 0, 0.3).
Continuous joints have <limit effort velocity/> only.  In pinocchio the continuous joints
are RUBZ joints (nq 2 each): nq = 6, nv = 4.
-->
<robot name="continuous_2r">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="yellow"><color rgba="0.9 0.8 0.1 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00354167" ixy="0" ixz="0" iyy="0.00354167" iyz="0" izz="0.00666667"/>
    </inertial>
  </link>
  <link name="link1">
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0038625" ixy="0" ixz="0" iyy="0.0038625" iyz="0" izz="0.000225"/>
    </inertial>
  </link>
  <joint name="c1" type="continuous">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="10" velocity="3"/>
  </joint>
  <link name="link2">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.3"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0030625" ixy="0" ixz="0" iyy="0.0030625" iyz="0" izz="0.000125"/>
    </inertial>
  </link>
  <joint name="r2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267949" upper="1.5707963267949" effort="10" velocity="3"/>
  </joint>
  <link name="link3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.1"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000186667" ixy="0" ixz="0" iyy="0.000186667" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="c3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="5" velocity="3"/>
  </joint>
  <link name="link4">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.03 0.03"/></geometry>
      <material name="yellow"/>
    </visual>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="1.5e-05" ixy="0" ixz="0" iyy="9.08333e-05" iyz="0" izz="9.08333e-05"/>
    </inertial>
  </link>
  <joint name="p4" type="prismatic">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="20" velocity="0.5"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="red"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link4"/>
    <child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
