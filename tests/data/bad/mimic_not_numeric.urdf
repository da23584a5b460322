<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <joint name="ja" type="revolute">
    <parent link="base"/>
    <child link="a"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="jb" type="revolute">
    <parent link="a"/>
    <child link="b"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
    <mimic joint="ja" multiplier="two"/>
  </joint>
</robot>
