<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="tip">
    <visual>
      <geometry>
        <mesh filename="package://no_such_package/meshes/tip.stl"/>
      </geometry>
    </visual>
  </link>
  <joint name="j1" type="fixed">
    <parent link="base"/>
    <child link="tip"/>
  </joint>
</robot>
