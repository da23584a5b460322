<!-- A planar four-bar made of two 2R chains welded together: pivots at (0, 0) and (0.3, 0),
     crank 0.2 m, rocker 0.25 m; the weld makes bodies a2 and b2 one rigid coupler (a 6-D
     closure of a planar loop: 3 of its 6 rows are redundant). Actuated: the crank. -->
<mujoco model="weld_linkage">
  <worldbody>
    <body name="a1" pos="0 0 0">
      <joint name="crank" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0 0.2 0" size="0.01"/>
      <body name="a2" pos="0 0.2 0">
        <joint name="a_elbow" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0.05 0" size="0.01"/>
        <site name="tool" pos="0.15 0.1 0"/>
      </body>
    </body>
    <body name="b1" pos="0.3 0 0">
      <joint name="rocker" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0 0.25 0" size="0.01"/>
      <body name="b2" pos="0 0.25 0">
        <joint name="b_elbow" type="hinge" axis="0 0 1"/>
        <geom type="sphere" size="0.01"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="coupler" body1="a2" body2="b2"/>
  </equality>
  <actuator>
    <position name="crank_servo" joint="crank"/>
  </actuator>
</mujoco>
