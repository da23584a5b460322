<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip">
    <visual>
      <geometry>
        <box size="0.1 0.2"/>
      </geometry>
    </visual>
  </link>
  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="tip"/>
  </joint>
</robot>
