<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="tip"/>
  <joint name="elbow" type="revolute">
    <parent link="base"/>
    <child link="tip"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <safety_controller k_position="100" soft_lower_limit="-0.9" soft_upper_limit="0.9"/>
  </joint>
</robot>
