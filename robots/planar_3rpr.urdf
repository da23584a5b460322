<?xml version="1.0"?>
<!-- 3-RPR planar parallel manipulator (exercise 6.2); loops in planar_3rpr.loops.yaml -->
<robot name="planar_3rpr">
  <link name="base_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="leg1_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="leg1_slider"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="a1" type="revolute">
    <parent link="base_link"/>
    <child link="leg1_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <joint name="rho1" type="prismatic">
    <parent link="leg1_link"/>
    <child link="leg1_slider"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.2" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <link name="platform_b1"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="b1" type="revolute">
    <parent link="leg1_slider"/>
    <child link="platform_b1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <link name="leg2_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="leg2_slider"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="a2" type="revolute">
    <parent link="base_link"/>
    <child link="leg2_link"/>
    <origin xyz="2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <joint name="rho2" type="prismatic">
    <parent link="leg2_link"/>
    <child link="leg2_slider"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.2" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <link name="leg2_end"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="b2" type="revolute">
    <parent link="leg2_slider"/>
    <child link="leg2_end"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <link name="leg3_link"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="leg3_slider"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="a3" type="revolute">
    <parent link="base_link"/>
    <child link="leg3_link"/>
    <origin xyz="1 1.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <joint name="rho3" type="prismatic">
    <parent link="leg3_link"/>
    <child link="leg3_slider"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.2" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <link name="leg3_end"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="b3" type="revolute">
    <parent link="leg3_slider"/>
    <child link="leg3_end"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="1"/>
  </joint>
  <link name="platform"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="platform_joint" type="fixed">
    <parent link="platform_b1"/>
    <child link="platform"/>
    <origin xyz="0.3 0.2 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_b2"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="platform_b2_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_b2"/>
    <origin xyz="0.3 -0.2 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_b3"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="platform_b3_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_b3"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="tool_joint" type="fixed">
    <parent link="platform"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
