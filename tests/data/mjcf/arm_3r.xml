<!-- An open tree: a spatial 3R arm (z, y, y axes; links 0.3 and 0.25, tool site 0.1 beyond)
     and, as a second body directly under the worldbody, a slide (a conveyor) with a site.
     Pinocchio 4.1 alone would drop the conveyor and its joint. Ranges in degrees (MuJoCo's
     default). -->
<mujoco model="arm_3r">
  <worldbody>
    <body name="link1" pos="0 0 0.2">
      <joint name="j1" type="hinge" axis="0 0 1" range="-170 170"/>
      <geom type="cylinder" size="0.03 0.05"/>
      <body name="link2" pos="0 0 0.1">
        <joint name="j2" type="hinge" axis="0 1 0" range="-120 120"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <body name="link3" pos="0.3 0 0" euler="0 0 30">
          <joint name="j3" type="hinge" axis="0 1 0" range="-150 150"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.02"/>
          <site name="tool" pos="0.35 0 0.02"/>
        </body>
      </body>
    </body>
    <body name="conveyor" pos="0.5 0 0">
      <joint name="belt" type="slide" axis="1 0 0" range="-0.5 0.5"/>
      <geom type="box" size="0.1 0.1 0.01"/>
      <site name="belt_mark" pos="0.05 0 0.01"/>
    </body>
  </worldbody>
</mujoco>
