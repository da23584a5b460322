<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip"/>
  <joint name="mount" type="fixed">
    <parent link="base"/>
    <child link="tip"/>
    <limit effort="10" velocity="-2"/>
  </joint>
</robot>
