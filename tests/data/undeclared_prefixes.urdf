<?xml version="1.0"?>
<!-- A Fetch-like head as published in robot-asset collections: Gazebo and xacro leftovers
     whose namespace prefixes are never declared (no xmlns:sensor, xmlns:xacro, xmlns:foo).
     urdfdom ignores what they mark; so must robojac. -->
<robot name="fetch_head">
  <xacro:property name="head_pan_limit" value="1.57"/>
  <link name="torso_lift_link">
    <inertial>
      <mass value="10"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="head_pan_link" foo:bar="1">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="head_tilt_link">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="head_camera_rgb_optical_frame"/>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0.053125 0 0.603001" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="0.32" velocity="1.57"/>
  </joint>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.14253 0 0.057999" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.76" upper="1.45" effort="0.68" velocity="1.57"/>
  </joint>
  <joint name="head_camera_rgb_optical_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_camera_rgb_optical_frame"/>
    <origin xyz="0.055 0 0.0225" rpy="-1.5708 0 -1.5708"/>
  </joint>
  <gazebo reference="head_camera_rgb_optical_frame">
    <sensor:camera name="head_camera_rgb">
      <sensor:image_size>640 480</sensor:image_size>
    </sensor:camera>
  </gazebo>
</robot>
