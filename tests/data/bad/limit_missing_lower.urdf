<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip"/>
  <joint name="slider" type="prismatic">
    <parent link="base"/>
    <child link="tip"/>
    <limit upper="0.5" effort="10" velocity="2"/>
  </joint>
</robot>
