<?xml version="1.0"?>
<!--
  SP-100D 3-RRPS motion rig of the 2013 NCTU thesis (DIGEST §2), as `twin` models it.

  Frames (DIGEST §3): base frame at the centre of the base-joint circle, X toward B2,
  Z up; B1 at +120° and B3 at -120° about Z. Plate frame at the centre of the T-joint
  circle, x toward T2. Each leg from the base up: active revolute about the outward
  radial axis through B_i, passive revolute perpendicular to it, active prismatic
  along the leg, spherical joint at T_i.

  Geometry. The thesis does not give the SP-100D's dimensions.
  - R = 0.35 m, the base-joint radius, is an ASSUMPTION: translation commands do not
    determine it, and every rotation command depends on it.
  - R - r = 0.101988 m and h = 0.460420 m (home height of the T-joint plane above the
    B-joint plane) are what `twin calibrate assets/thesis/ik_cases.toml` recovers from
    the thesis's Fig. 2.5(b), (c) IK cases; so r = 0.248012 m. Every other number
    below follows from R, R - r and h.

  Loop closures (the `twin` convention). URDF is a tree: the plate hangs from leg 2's
  rod through that leg's spherical joint, written as three standard revolutes whose axes
  meet at T2. The spherical joints of legs 1 and 3 are <twin:ball_constraint> elements
  (namespace urn:twin:urdf, after Drake's <drake:ball_constraint>): a point on the rod
  and a point on the plate that coincide. A tool that ignores the extension (ROS,
  rerun's URDF importer) sees an open chain base -> leg 2 -> plate, and legs 1 and 3
  hanging from the base at their home pose.

  Masses, inertias and limits are not in the thesis: each is a plausible value for a rig
  of this size, with its reasoning beside it.
  Limits: active revolute ±30° (the 100 mm cases swing θ by at most 12.3°), 80 N·m,
  3 rad/s; passive revolute ±30°, 3 rad/s; prismatic ±125 mm of stroke (the thesis's
  Pz = ±100 mm case needs ±98 mm), 600 N (ball-screw servo), 0.5 m/s (3000 rpm × 10 mm
  lead); spherical joints ±45° per axis.
-->
<robot name="sp100d" xmlns:twin="urn:twin:urdf">
  <material name="aluminium"><color rgba="0.75 0.77 0.80 1"/></material>
  <material name="steel"><color rgba="0.45 0.47 0.50 1"/></material>
  <material name="motor"><color rgba="0.15 0.15 0.18 1"/></material>
  <material name="plate"><color rgba="0.20 0.45 0.75 1"/></material>
  <!-- Interference: the housings, rods and plate (their <collision> shapes) of different legs, and a leg's housing and the plate, must stay 5 mm apart; the shapes leave out flanges and cable glands. -->
  <twin:interference clearance_m="0.005"/>

  <!-- Aluminium base plate Ø800 × 15 mm (2700 kg/m³: 20.36 kg), 50 mm below the joint plane on brackets. -->
  <link name="base_link">
    <inertial><origin xyz="0 0 -0.05"/><mass value="20.36"/><inertia ixx="0.81478175" ixy="0" ixz="0" iyy="0.81478175" iyz="0" izz="1.6288"/></inertial>
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.4" length="0.015"/></geometry><material name="aluminium"/></visual>
  </link>

  <!-- Leg 1: B1 at +120° about Z on the base-joint circle (R = 0.35 m). -->
  <link name="leg1_yoke">
    <!-- Steel clevis carrying the passive axis, about 60 × 50 × 50 mm: 0.8 kg, inertia of a solid box. -->
    <inertial><mass value="0.8"/><inertia ixx="0.000333333" ixy="0" ixz="0" iyy="0.000406667" iyz="0" izz="0.000406667"/></inertial>
    <visual><geometry><box size="0.06 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg1_housing">
    <!-- Servo motor and ball-screw housing: 2.5 kg, Ø70 × 300 mm along the leg, centre of mass 100 mm up (the motor end); inertia of a uniform cylinder. -->
    <inertial><origin xyz="0 0 0.1"/><mass value="2.5"/><inertia ixx="0.019515625" ixy="0" ixz="0" iyy="0.019515625" iyz="0" izz="0.00153125"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry></collision>
  </link>
  <link name="leg1_rod">
    <!-- Steel actuator rod Ø30 × 300 mm: 0.6 kg, inertia of a uniform cylinder. Frame at the spherical joint T1; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.6"/><inertia ixx="0.00453375" ixy="0" ixz="0" iyy="0.00453375" iyz="0" izz="0.0000675"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry></collision>
    <visual><geometry><sphere radius="0.03"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg1_active" type="revolute">
    <!-- Active revolute (actuator #1): turns about the outward radial direction through B1. -->
    <origin xyz="-0.175 0.303108891 0" rpy="0 0 2.094395102"/>
    <parent link="base_link"/><child link="leg1_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="80" velocity="3"/>
    <dynamics damping="3" friction="0.15"/>
  </joint>
  <joint name="leg1_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 12.489958° so that its z axis points along the leg B1 -> T1. -->
    <origin xyz="0 0 0" rpy="0 -0.217990895 0"/>
    <parent link="leg1_yoke"/><child link="leg1_housing"/><axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="0" velocity="3"/>
  </joint>
  <joint name="leg1_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #2) along the leg; home length sqrt((R - r)^2 + h^2) = 471.580458 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.471580458"/>
    <parent link="leg1_housing"/><child link="leg1_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.125" upper="0.125" effort="600" velocity="0.5"/>
    <dynamics damping="10" friction="1.5"/>
  </joint>
  <!-- Loop closure: leg 1's spherical joint. -->
  <twin:ball_constraint name="leg1_ball">
    <twin:body_a link="leg1_rod" xyz="0 0 0"/>
    <twin:body_b link="top_plate" xyz="-0.124006 0.214784692 0"/>
  </twin:ball_constraint>

  <!-- Leg 2: B2 at +0° about Z on the base-joint circle (R = 0.35 m). -->
  <link name="leg2_yoke">
    <!-- Steel clevis carrying the passive axis, about 60 × 50 × 50 mm: 0.8 kg, inertia of a solid box. -->
    <inertial><mass value="0.8"/><inertia ixx="0.000333333" ixy="0" ixz="0" iyy="0.000406667" iyz="0" izz="0.000406667"/></inertial>
    <visual><geometry><box size="0.06 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg2_housing">
    <!-- Servo motor and ball-screw housing: 2.5 kg, Ø70 × 300 mm along the leg, centre of mass 100 mm up (the motor end); inertia of a uniform cylinder. -->
    <inertial><origin xyz="0 0 0.1"/><mass value="2.5"/><inertia ixx="0.019515625" ixy="0" ixz="0" iyy="0.019515625" iyz="0" izz="0.00153125"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry></collision>
  </link>
  <link name="leg2_rod">
    <!-- Steel actuator rod Ø30 × 300 mm: 0.6 kg, inertia of a uniform cylinder. Frame at the spherical joint T2; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.6"/><inertia ixx="0.00453375" ixy="0" ixz="0" iyy="0.00453375" iyz="0" izz="0.0000675"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry></collision>
    <visual><geometry><sphere radius="0.03"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg2_active" type="revolute">
    <!-- Active revolute (actuator #3): turns about the outward radial direction through B2. -->
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <parent link="base_link"/><child link="leg2_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="80" velocity="3"/>
    <dynamics damping="3" friction="0.15"/>
  </joint>
  <joint name="leg2_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 12.489958° so that its z axis points along the leg B2 -> T2. -->
    <origin xyz="0 0 0" rpy="0 -0.217990895 0"/>
    <parent link="leg2_yoke"/><child link="leg2_housing"/><axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="0" velocity="3"/>
  </joint>
  <joint name="leg2_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #4) along the leg; home length sqrt((R - r)^2 + h^2) = 471.580458 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.471580458"/>
    <parent link="leg2_housing"/><child link="leg2_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.125" upper="0.125" effort="600" velocity="0.5"/>
    <dynamics damping="10" friction="1.5"/>
  </joint>

  <!-- Leg 2's spherical joint carries the plate in the tree: three revolutes whose axes meet
       at T2 (rod axis, tangential, plate radial), with massless links between them. -->
  <link name="leg2_ball_a"/>
  <link name="leg2_ball_b"/>
  <joint name="leg2_ball_twist" type="revolute">
    <origin xyz="0 0 0"/><parent link="leg2_rod"/><child link="leg2_ball_a"/><axis xyz="0 0 1"/>
    <limit lower="-0.785398163" upper="0.785398163" effort="0" velocity="6"/>
  </joint>
  <joint name="leg2_ball_tilt" type="revolute">
    <origin xyz="0 0 0"/><parent link="leg2_ball_a"/><child link="leg2_ball_b"/><axis xyz="0 1 0"/>
    <limit lower="-0.785398163" upper="0.785398163" effort="0" velocity="6"/>
  </joint>
  <joint name="leg2_ball_roll" type="revolute">
    <!-- The plate frame sits at the plate centre, r = 0.248012 m from T2 along the plate's x axis,
         so the roll axis (plate x) passes through T2. -->
    <origin xyz="-0.24214253 0 0.053637184" rpy="0 0.217990895 0"/>
    <parent link="leg2_ball_b"/><child link="top_plate"/><axis xyz="1 0 0"/>
    <limit lower="-0.785398163" upper="0.785398163" effort="0" velocity="6"/>
  </joint>

  <!-- Leg 3: B3 at -120° about Z on the base-joint circle (R = 0.35 m). -->
  <link name="leg3_yoke">
    <!-- Steel clevis carrying the passive axis, about 60 × 50 × 50 mm: 0.8 kg, inertia of a solid box. -->
    <inertial><mass value="0.8"/><inertia ixx="0.000333333" ixy="0" ixz="0" iyy="0.000406667" iyz="0" izz="0.000406667"/></inertial>
    <visual><geometry><box size="0.06 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg3_housing">
    <!-- Servo motor and ball-screw housing: 2.5 kg, Ø70 × 300 mm along the leg, centre of mass 100 mm up (the motor end); inertia of a uniform cylinder. -->
    <inertial><origin xyz="0 0 0.1"/><mass value="2.5"/><inertia ixx="0.019515625" ixy="0" ixz="0" iyy="0.019515625" iyz="0" izz="0.00153125"/></inertial>
    <visual><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="0.035" length="0.3"/></geometry></collision>
  </link>
  <link name="leg3_rod">
    <!-- Steel actuator rod Ø30 × 300 mm: 0.6 kg, inertia of a uniform cylinder. Frame at the spherical joint T3; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.6"/><inertia ixx="0.00453375" ixy="0" ixz="0" iyy="0.00453375" iyz="0" izz="0.0000675"/></inertial>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.015" length="0.3"/></geometry></collision>
    <visual><geometry><sphere radius="0.03"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg3_active" type="revolute">
    <!-- Active revolute (actuator #5): turns about the outward radial direction through B3. -->
    <origin xyz="-0.175 -0.303108891 0" rpy="0 0 -2.094395102"/>
    <parent link="base_link"/><child link="leg3_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="80" velocity="3"/>
    <dynamics damping="3" friction="0.15"/>
  </joint>
  <joint name="leg3_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 12.489958° so that its z axis points along the leg B3 -> T3. -->
    <origin xyz="0 0 0" rpy="0 -0.217990895 0"/>
    <parent link="leg3_yoke"/><child link="leg3_housing"/><axis xyz="0 1 0"/>
    <limit lower="-0.523598776" upper="0.523598776" effort="0" velocity="3"/>
  </joint>
  <joint name="leg3_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #6) along the leg; home length sqrt((R - r)^2 + h^2) = 471.580458 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.471580458"/>
    <parent link="leg3_housing"/><child link="leg3_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.125" upper="0.125" effort="600" velocity="0.5"/>
    <dynamics damping="10" friction="1.5"/>
  </joint>
  <!-- Loop closure: leg 3's spherical joint. -->
  <twin:ball_constraint name="leg3_ball">
    <twin:body_a link="leg3_rod" xyz="0 0 0"/>
    <twin:body_b link="top_plate" xyz="-0.124006 -0.214784692 0"/>
  </twin:ball_constraint>

  <link name="top_plate">
    <!-- Aluminium top plate Ø560 × 12 mm (7.98 kg) resting 20 mm above the T-joint plane. Frame at the centre of the T-joint circle (r = 0.248012 m), x toward T2. -->
    <inertial><origin xyz="0 0 0.02"/><mass value="7.98"/><inertia ixx="0.15650376" ixy="0" ixz="0" iyy="0.15650376" iyz="0" izz="0.312816"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.28" length="0.012"/></geometry><material name="plate"/></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.28" length="0.012"/></geometry></collision>
  </link>
</robot>
