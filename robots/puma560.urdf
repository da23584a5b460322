<?xml version="1.0"?>
<!--
puma560: Puma-like 6R arm (chapter 6, section 6.1: the wrist centre map K of a Puma;
  section 6.6: six-joint Jacobian).  Standard Denavit-Hartenberg table of Corke's
  Robotics Toolbox Puma560 (metres / degrees), no theta offsets:
      i   d        a       alpha
      1   0.6718   0       90
      2   0        0.4318   0
      3   0.15005  0.0203  -90
      4   0.4318   0        90
      5   0        0       -90
      6   0        0        0
  T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); joint i rotates about z of DH frame i-1.
  URDF layout: joint ji (revolute about its local z) is placed at DH frame i-1, i.e. its
  origin is the fixed part Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) of the previous DH row
  (j1: identity at the base origin).  So the frame of link i is DH frame i-1 times Rz(theta_i).
  Frames:  tool         on link6, identity = origin of DH frame 6 (Tz(d6)Tx(a6)Rx(alpha6) = I);
           wrist_centre on link3, at xyz (a3, d4, d3) = (0.0203, 0.4318, 0.15005) =
                        origin of DH frame 4 (= frames 5, 6): the common point of axes 4, 5, 6.
  All-zero angles = DH zero pose; tool there = (0.4521, -0.15005, 1.1036).
Joint limits: RTB Puma560 qlim (deg) +-160, +-110, +-135, +-266, +-100, +-266.
Link masses are loosely those of RTB (link 1 given a nominal mass).
-->
<robot name="puma560">
  <material name="dark"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
  <material name="red"><color rgba="0.8 0.15 0.15 1"/></material>
  <material name="yellow"><color rgba="0.9 0.8 0.1 1"/></material>

  <link name="base_link">
    <visual name="pedestal">
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.4"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0.338667" ixy="0" ixz="0" iyy="0.338667" iyz="0" izz="0.144"/>
    </inertial>
  </link>
  <link name="link1">
    <visual name="joint1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.104" length="0.176"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link1_seg0">
      <origin xyz="0 0 0.3359" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.6718"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.3359" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.196048" ixy="0" ixz="0" iyy="0.196048" iyz="0" izz="0.016"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" effort="100" velocity="2"/>
  </joint>
  <link name="link2">
    <visual name="joint2">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.091" length="0.154"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link2_seg0">
      <origin xyz="0.2159 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.4318"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0.2159 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.291669" ixy="0" ixz="0" iyy="0.291669" iyz="0" izz="0.04263"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.6718" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9198621771937625" upper="1.9198621771937625" effort="100" velocity="2"/>
  </joint>
  <link name="link3">
    <visual name="joint3">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.11"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link3_seg0">
      <origin xyz="0 0 0.075025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.15005"/></geometry>
      <material name="green"/>
    </visual>
    <visual name="link3_seg1">
      <origin xyz="0.01015 0 0.15005" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.0203"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.075025" rpy="0 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.012006" ixy="0" ixz="0" iyy="0.012006" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" effort="100" velocity="2"/>
  </joint>
  <link name="link4">
    <visual name="joint4">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.052" length="0.088"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="link4_seg0">
      <origin xyz="0 0 0.2159" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4318"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.2159" rpy="0 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0130688" ixy="0" ixz="0" iyy="0.0130688" iyz="0" izz="0.000656"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" effort="20" velocity="4"/>
  </joint>
  <link name="link5">
    <visual name="joint5">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0455" length="0.077"/></geometry>
      <material name="grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.000242958" ixy="0" ixz="0" iyy="0.000242958" iyz="0" izz="0.00020825"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" effort="20" velocity="4"/>
  </joint>
  <link name="link6">
    <visual name="flange">
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.05"/></geometry>
      <material name="green"/>
    </visual>
    <visual name="joint6">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.039" length="0.066"/></geometry>
      <material name="grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="4.725e-05" ixy="0" ixz="0" iyy="4.725e-05" iyz="0" izz="4.05e-05"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" effort="20" velocity="4"/>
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
    <parent link="link6"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="wrist_centre">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="yellow"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/>
    </inertial>
  </link>
  <joint name="wrist_centre_joint" type="fixed">
    <parent link="link3"/>
    <child link="wrist_centre"/>
    <origin xyz="0.0203 0.4318 0.15005" rpy="0 0 0"/>
  </joint>
</robot>
