<?xml version="1.0"?>
<!-- three-roll wrist (Cincinnati T3 style, exercise 6.4): three concurrent axes, successive axes inclined at 60 degrees -->
<robot name="t3_wrist">
  <link name="base_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="roll1"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="roll2"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="roll3"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="tool"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="theta1" type="continuous">
    <parent link="base_link"/>
    <child link="roll1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="theta2" type="continuous">
    <parent link="roll1"/>
    <child link="roll2"/>
    <origin xyz="0 0 0" rpy="1.0471975511965976 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="theta3" type="continuous">
    <parent link="roll2"/>
    <child link="roll3"/>
    <origin xyz="0 0 0" rpy="1.0471975511965976 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="roll3"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>
