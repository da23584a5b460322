<?xml version="1.0"?>
<!DOCTYPE robot [
  <!ENTITY arm_length "0.5">
]>
<robot name="arm">
  <link name="base"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="tip"/>
    <origin xyz="&arm_length; 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
