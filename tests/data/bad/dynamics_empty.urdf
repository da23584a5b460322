<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="tip"/>
  <joint name="elbow" type="revolute">
    <parent link="base"/>
    <child link="tip"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <dynamics/>
  </joint>
</robot>
