<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip"/>
  <joint type="fixed">
    <parent link="base"/>
    <child link="tip"/>
  </joint>
</robot>
