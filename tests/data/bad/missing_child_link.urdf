<?xml version="1.0"?>
<robot name="bad">
  <link name="link1"/>
  <link name="link2"/>
  <joint name="j1" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link2"/>
    <child link="link9"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
</robot>
