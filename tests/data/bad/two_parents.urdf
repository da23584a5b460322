<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="left"/>
  <link name="right"/>
  <link name="tool"/>
  <joint name="jl" type="revolute">
    <parent link="base"/>
    <child link="left"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="jr" type="revolute">
    <parent link="base"/>
    <child link="right"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="left_tool" type="revolute">
    <parent link="left"/>
    <child link="tool"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="right_tool" type="revolute">
    <parent link="right"/>
    <child link="tool"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
</robot>
