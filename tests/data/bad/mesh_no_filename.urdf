<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip">
    <visual>
      <geometry>
        <mesh scale="1 1 1"/>
      </geometry>
    </visual>
  </link>
  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="tip"/>
  </joint>
</robot>
