<?xml version="1.0"?>
<!--
mimic_gripper: TEST FIXTURE (not a book robot).
Chain: base_link -j1-> link1 -j2-> link2 -j3-> link3 -fixed-> tool
                                              link3 -finger_left->  left_finger
                                              link3 -finger_right-> right_finger
  j1 revolute about z at the origin
  j2 revolute about y at (0,0,0.3) from j1
  j3 revolute about y at (0.3,0,0) from j2, MIMIC of j1: q_j3 = 0.5 q_j1 + 0.1
  tool at (0.2,0,0) from j3 (on link3).
  finger_left  prismatic along y at (0.15,0,0) on link3, 0..0.04 m
  finger_right prismatic along y at (0.15,0,0) on link3, MIMIC of finger_left,
               multiplier -1, offset 0 (so it moves to -y; limits -0.04..0).
Independent joints: j1, j2, finger_left.  Revolute limits -pi..pi.
-->
<robot name="mimic_gripper">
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
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="10" velocity="3"/>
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
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="10" velocity="3"/>
  </joint>
  <link name="link3">
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 1.5707963267948966"/>
      <geometry><cylinder radius="0.035" length="0.07"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.15"/></geometry>
      <material name="green"/>
    </visual>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.12 0.02"/></geometry>
      <material name="green"/>
    </visual>
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000395" ixy="0" ixz="0" iyy="0.000395" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159265358979" upper="3.14159265358979" effort="10" velocity="3"/>
    <mimic joint="j1" multiplier="0.5" offset="0.1"/>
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
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_finger">
    <visual>
      <origin xyz="0.03 0.01 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.01 0.02"/></geometry>
      <material name="yellow"/>
    </visual>
    <inertial>
      <origin xyz="0.03 0.01 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0" ixz="0" iyy="6.66667e-06" iyz="0" izz="6.16667e-06"/>
    </inertial>
  </link>
  <joint name="finger_left" type="prismatic">
    <parent link="link3"/>
    <child link="left_finger"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="5" velocity="0.1"/>
  </joint>
  <link name="right_finger">
    <visual>
      <origin xyz="0.03 -0.01 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.01 0.02"/></geometry>
      <material name="yellow"/>
    </visual>
    <inertial>
      <origin xyz="0.03 -0.01 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0" ixz="0" iyy="6.66667e-06" iyz="0" izz="6.16667e-06"/>
    </inertial>
  </link>
  <joint name="finger_right" type="prismatic">
    <parent link="link3"/>
    <child link="right_finger"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="5" velocity="0.1"/>
    <mimic joint="finger_left" multiplier="-1" offset="0"/>
  </joint>
</robot>
