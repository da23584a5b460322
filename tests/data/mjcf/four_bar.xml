<!-- A planar four-bar linkage: crank (actuated, 0.1 m), coupler (0.3 m), rocker; the loop
     closes where the coupler's end meets the rocker (an equality connect). Two bodies sit
     directly under <worldbody>: Pinocchio 4.1 alone would drop the rocker. -->
<mujoco model="four_bar">
  <worldbody>
    <body name="crank" pos="0 0 0">
      <joint name="crank_joint" type="hinge" axis="0 0 1" range="-170 170"/>
      <geom type="capsule" fromto="0 0 0 0 0.1 0" size="0.01"/>
      <body name="coupler" pos="0 0.1 0">
        <joint name="coupler_joint" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.01"/>
        <site name="tool" pos="0.15 0.05 0"/>
      </body>
    </body>
    <body name="rocker" pos="0.35 0 0">
      <joint name="rocker_joint" type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 -0.05 0.1 0" size="0.01"/>
    </body>
  </worldbody>
  <equality>
    <connect name="coupler_rocker" body1="coupler" body2="rocker" anchor="0.3 0 0"/>
  </equality>
  <actuator>
    <motor name="crank_motor" joint="crank_joint"/>
  </actuator>
</mujoco>
