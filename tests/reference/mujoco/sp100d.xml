<mujoco model="sp100d">
  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>
  <option timestep="5e-05" integrator="RK4" gravity="0 0 -9.8100000000000005" solver="Newton" tolerance="1e-15" iterations="100" ls_iterations="50" jacobian="dense">
    <flag contact="disable"/>
  </option>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="base_link" pos="0 0 0" quat="1 0 0 0">
      <inertial pos="0 0 -0.050000000000000003" mass="20.359999999999999" fullinertia="0.81478174999999997 0.81478174999999997 1.6288 0 0 0"/>
      <body name="leg1_yoke" pos="-0.17499999999999999 0.30310889099999999 0" quat="0.50000000017025859 0 0 0.86602540368613978">
        <inertial pos="0 0 0" mass="0.80000000000000004" fullinertia="0.000333333 0.00040666699999999999 0.00040666699999999999 0 0 0"/>
        <joint name="leg1_active" type="hinge" pos="0 0 0" axis="1 0 0" damping="0" armature="0"/>
        <body name="leg1_housing" pos="0 0 0" quat="0.99406587449140926 0 -0.10877976453196524 0">
          <inertial pos="0 0 0.10000000000000001" mass="2.5" fullinertia="0.019515625000000002 0.019515625000000002 0.0015312500000000001 0 0 0"/>
          <joint name="leg1_passive" type="hinge" pos="0 0 0" axis="0 1 0" damping="0" armature="0"/>
          <body name="leg1_rod" pos="0 0 0.47158045799999998" quat="1 0 0 0">
            <inertial pos="0 0 -0.14999999999999999" mass="0.59999999999999998" fullinertia="0.0045337499999999996 0.0045337499999999996 6.7500000000000001e-05 0 0 0"/>
            <joint name="leg1_prismatic" type="slide" pos="0 0 0" axis="0 0 1" damping="0" armature="0"/>
          </body>
        </body>
      </body>
      <body name="leg2_yoke" pos="0.34999999999999998 0 0" quat="1 0 0 0">
        <inertial pos="0 0 0" mass="0.80000000000000004" fullinertia="0.000333333 0.00040666699999999999 0.00040666699999999999 0 0 0"/>
        <joint name="leg2_active" type="hinge" pos="0 0 0" axis="1 0 0" damping="0" armature="0"/>
        <body name="leg2_housing" pos="0 0 0" quat="0.99406587449140926 0 -0.10877976453196524 0">
          <inertial pos="0 0 0.10000000000000001" mass="2.5" fullinertia="0.019515625000000002 0.019515625000000002 0.0015312500000000001 0 0 0"/>
          <joint name="leg2_passive" type="hinge" pos="0 0 0" axis="0 1 0" damping="0" armature="0"/>
          <body name="leg2_rod" pos="0 0 0.47158045799999998" quat="1 0 0 0">
            <inertial pos="0 0 -0.14999999999999999" mass="0.59999999999999998" fullinertia="0.0045337499999999996 0.0045337499999999996 6.7500000000000001e-05 0 0 0"/>
            <joint name="leg2_prismatic" type="slide" pos="0 0 0" axis="0 0 1" damping="0" armature="0"/>
            <body name="top_plate" pos="-0.24214252999999999 0 0.053637183999999997" quat="0.99406587449140926 0 0.10877976453196524 0">
              <inertial pos="0 0 0.02" mass="7.9800000000000004" fullinertia="0.15650375999999999 0.15650375999999999 0.31281599999999998 0 0 0"/>
              <joint name="leg2_ball" type="ball" pos="0.24801200039967977 0 1.8402859054158848e-10" damping="0" armature="0"/>
              <site name="imu" pos="0.080000000000000002 0.050000000000000003 0.029999999999999999"/>
            </body>
          </body>
        </body>
      </body>
      <body name="leg3_yoke" pos="-0.17499999999999999 -0.30310889099999999 0" quat="0.50000000017025859 0 0 -0.86602540368613978">
        <inertial pos="0 0 0" mass="0.80000000000000004" fullinertia="0.000333333 0.00040666699999999999 0.00040666699999999999 0 0 0"/>
        <joint name="leg3_active" type="hinge" pos="0 0 0" axis="1 0 0" damping="0" armature="0"/>
        <body name="leg3_housing" pos="0 0 0" quat="0.99406587449140926 0 -0.10877976453196524 0">
          <inertial pos="0 0 0.10000000000000001" mass="2.5" fullinertia="0.019515625000000002 0.019515625000000002 0.0015312500000000001 0 0 0"/>
          <joint name="leg3_passive" type="hinge" pos="0 0 0" axis="0 1 0" damping="0" armature="0"/>
          <body name="leg3_rod" pos="0 0 0.47158045799999998" quat="1 0 0 0">
            <inertial pos="0 0 -0.14999999999999999" mass="0.59999999999999998" fullinertia="0.0045337499999999996 0.0045337499999999996 6.7500000000000001e-05 0 0 0"/>
            <joint name="leg3_prismatic" type="slide" pos="0 0 0" axis="0 0 1" damping="0" armature="0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="leg1_ball" body1="leg1_rod" body2="top_plate" anchor="0 0 0" solref="0.0005 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
    <connect name="leg3_ball" body1="leg3_rod" body2="top_plate" anchor="0 0 0" solref="0.0005 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>
</mujoco>
