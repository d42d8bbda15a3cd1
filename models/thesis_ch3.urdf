<?xml version="1.0"?>
<!--
  The thesis's chapter-3 simulation model (DIGEST §5, Fig. 3.3(b)), with the joint
  structure and loop-closure convention of models/sp100d.urdf (see its header).

  From Fig. 3.3(b): base radius R = 0.5 m, top radius r = 0.3 m, home Pz = 0.5 m with
  the plate level; top plate 1 kg with inertia 1 kg·m²; each actuator rod 1 kg; each
  active revolute axis 1 kg·m²; g = 9.81 m/s².
  Not in the thesis, chosen so that they do not matter: yoke and housing masses 1 g
  (the thesis's model has no such bodies), the rod's inertia (that of a slender 0.5 m
  rod), the yoke's inertia about the two axes other than the revolute axis (0.6 kg·m²,
  the least that keeps the tensor physical), and generous limits.
-->
<robot name="thesis_ch3" xmlns:twin="urn:twin:urdf">
  <material name="aluminium"><color rgba="0.75 0.77 0.80 1"/></material>
  <material name="steel"><color rgba="0.45 0.47 0.50 1"/></material>
  <material name="motor"><color rgba="0.15 0.15 0.18 1"/></material>
  <material name="plate"><color rgba="0.20 0.45 0.75 1"/></material>
  <!-- Interference: only touching counts (the thesis's model has no shapes to speak of). -->
  <twin:interference clearance_m="0"/>

  <!-- Fixed base; its mass never enters the dynamics. -->
  <link name="base_link">
    <inertial><origin xyz="0 0 -0.05"/><mass value="10"/><inertia ixx="0.756583333" ixy="0" ixz="0" iyy="0.756583333" iyz="0" izz="1.5125"/></inertial>
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="0.55" length="0.02"/></geometry><material name="aluminium"/></visual>
  </link>

  <!-- Leg 1: B1 at +120° about Z on the base-joint circle (R = 0.5 m). -->
  <link name="leg1_yoke">
    <!-- Revolute-axis inertia 1 kg·m² about the active axis (x), Fig. 3.3(b); mass 1 g (not in the thesis). -->
    <inertial><mass value="0.001"/><inertia ixx="1" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.6"/></inertial>
    <visual><geometry><box size="0.05 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg1_housing">
    <!-- Not in the thesis's model: 1 g. -->
    <inertial><origin xyz="0 0 0.05"/><mass value="0.001"/><inertia ixx="0.000000933" ixy="0" ixz="0" iyy="0.000000933" iyz="0" izz="0.0000002"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <link name="leg1_rod">
    <!-- Actuator rod 1 kg (Fig. 3.3(b)); inertia of a slender 0.5 m rod (assumed). Frame at the spherical joint T1; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.25"/><mass value="1"/><inertia ixx="0.020858333" ixy="0" ixz="0" iyy="0.020858333" iyz="0" izz="0.00005"/></inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry></collision>
    <visual><geometry><sphere radius="0.02"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg1_active" type="revolute">
    <!-- Active revolute (actuator #1): turns about the outward radial direction through B1. -->
    <origin xyz="-0.25 0.433012702 0" rpy="0 0 2.094395102"/>
    <parent link="base_link"/><child link="leg1_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="100" velocity="10"/>
  </joint>
  <joint name="leg1_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 21.801409° so that its z axis points along the leg B1 -> T1. -->
    <origin xyz="0 0 0" rpy="0 -0.380506377 0"/>
    <parent link="leg1_yoke"/><child link="leg1_housing"/><axis xyz="0 1 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="0" velocity="10"/>
  </joint>
  <joint name="leg1_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #2) along the leg; home length sqrt((R - r)^2 + h^2) = 538.516481 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.538516481"/>
    <parent link="leg1_housing"/><child link="leg1_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="5"/>
  </joint>
  <!-- Loop closure: leg 1's spherical joint. -->
  <twin:ball_constraint name="leg1_ball">
    <twin:body_a link="leg1_rod" xyz="0 0 0"/>
    <twin:body_b link="top_plate" xyz="-0.15 0.259807621 0"/>
  </twin:ball_constraint>

  <!-- Leg 2: B2 at +0° about Z on the base-joint circle (R = 0.5 m). -->
  <link name="leg2_yoke">
    <!-- Revolute-axis inertia 1 kg·m² about the active axis (x), Fig. 3.3(b); mass 1 g (not in the thesis). -->
    <inertial><mass value="0.001"/><inertia ixx="1" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.6"/></inertial>
    <visual><geometry><box size="0.05 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg2_housing">
    <!-- Not in the thesis's model: 1 g. -->
    <inertial><origin xyz="0 0 0.05"/><mass value="0.001"/><inertia ixx="0.000000933" ixy="0" ixz="0" iyy="0.000000933" iyz="0" izz="0.0000002"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <link name="leg2_rod">
    <!-- Actuator rod 1 kg (Fig. 3.3(b)); inertia of a slender 0.5 m rod (assumed). Frame at the spherical joint T2; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.25"/><mass value="1"/><inertia ixx="0.020858333" ixy="0" ixz="0" iyy="0.020858333" iyz="0" izz="0.00005"/></inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry></collision>
    <visual><geometry><sphere radius="0.02"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg2_active" type="revolute">
    <!-- Active revolute (actuator #3): turns about the outward radial direction through B2. -->
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <parent link="base_link"/><child link="leg2_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="100" velocity="10"/>
  </joint>
  <joint name="leg2_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 21.801409° so that its z axis points along the leg B2 -> T2. -->
    <origin xyz="0 0 0" rpy="0 -0.380506377 0"/>
    <parent link="leg2_yoke"/><child link="leg2_housing"/><axis xyz="0 1 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="0" velocity="10"/>
  </joint>
  <joint name="leg2_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #4) along the leg; home length sqrt((R - r)^2 + h^2) = 538.516481 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.538516481"/>
    <parent link="leg2_housing"/><child link="leg2_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="5"/>
  </joint>

  <!-- Leg 2's spherical joint carries the plate in the tree: three revolutes whose axes meet
       at T2 (rod axis, tangential, plate radial), with massless links between them. -->
  <link name="leg2_ball_a"/>
  <link name="leg2_ball_b"/>
  <joint name="leg2_ball_twist" type="revolute">
    <origin xyz="0 0 0"/><parent link="leg2_rod"/><child link="leg2_ball_a"/><axis xyz="0 0 1"/>
    <limit lower="-1.396263402" upper="1.396263402" effort="0" velocity="20"/>
  </joint>
  <joint name="leg2_ball_tilt" type="revolute">
    <origin xyz="0 0 0"/><parent link="leg2_ball_a"/><child link="leg2_ball_b"/><axis xyz="0 1 0"/>
    <limit lower="-1.396263402" upper="1.396263402" effort="0" velocity="20"/>
  </joint>
  <joint name="leg2_ball_roll" type="revolute">
    <!-- The plate frame sits at the plate centre, r = 0.3 m from T2 along the plate's x axis,
         so the roll axis (plate x) passes through T2. -->
    <origin xyz="-0.278543007 0 0.111417203" rpy="0 0.380506377 0"/>
    <parent link="leg2_ball_b"/><child link="top_plate"/><axis xyz="1 0 0"/>
    <limit lower="-1.396263402" upper="1.396263402" effort="0" velocity="20"/>
  </joint>

  <!-- Leg 3: B3 at -120° about Z on the base-joint circle (R = 0.5 m). -->
  <link name="leg3_yoke">
    <!-- Revolute-axis inertia 1 kg·m² about the active axis (x), Fig. 3.3(b); mass 1 g (not in the thesis). -->
    <inertial><mass value="0.001"/><inertia ixx="1" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.6"/></inertial>
    <visual><geometry><box size="0.05 0.05 0.05"/></geometry><material name="steel"/></visual>
  </link>
  <link name="leg3_housing">
    <!-- Not in the thesis's model: 1 g. -->
    <inertial><origin xyz="0 0 0.05"/><mass value="0.001"/><inertia ixx="0.000000933" ixy="0" ixz="0" iyy="0.000000933" iyz="0" izz="0.0000002"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry><material name="motor"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <link name="leg3_rod">
    <!-- Actuator rod 1 kg (Fig. 3.3(b)); inertia of a slender 0.5 m rod (assumed). Frame at the spherical joint T3; the rod hangs below it. -->
    <inertial><origin xyz="0 0 -0.25"/><mass value="1"/><inertia ixx="0.020858333" ixy="0" ixz="0" iyy="0.020858333" iyz="0" izz="0.00005"/></inertial>
    <visual><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 -0.25"/><geometry><cylinder radius="0.01" length="0.5"/></geometry></collision>
    <visual><geometry><sphere radius="0.02"/></geometry><material name="steel"/></visual>
  </link>
  <joint name="leg3_active" type="revolute">
    <!-- Active revolute (actuator #5): turns about the outward radial direction through B3. -->
    <origin xyz="-0.25 -0.433012702 0" rpy="0 0 -2.094395102"/>
    <parent link="base_link"/><child link="leg3_yoke"/><axis xyz="1 0 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="100" velocity="10"/>
  </joint>
  <joint name="leg3_passive" type="revolute">
    <!-- Passive revolute: perpendicular to the active axis (tangential at home); frame tilted by
         atan2(R - r, h) = 21.801409° so that its z axis points along the leg B3 -> T3. -->
    <origin xyz="0 0 0" rpy="0 -0.380506377 0"/>
    <parent link="leg3_yoke"/><child link="leg3_housing"/><axis xyz="0 1 0"/>
    <limit lower="-1.047197551" upper="1.047197551" effort="0" velocity="10"/>
  </joint>
  <joint name="leg3_prismatic" type="prismatic">
    <!-- Active prismatic (actuator #6) along the leg; home length sqrt((R - r)^2 + h^2) = 538.516481 mm.
         Its position is the leg-length change from home. -->
    <origin xyz="0 0 0.538516481"/>
    <parent link="leg3_housing"/><child link="leg3_rod"/><axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="5"/>
  </joint>
  <!-- Loop closure: leg 3's spherical joint. -->
  <twin:ball_constraint name="leg3_ball">
    <twin:body_a link="leg3_rod" xyz="0 0 0"/>
    <twin:body_b link="top_plate" xyz="-0.15 -0.259807621 0"/>
  </twin:ball_constraint>

  <link name="top_plate">
    <!-- Top plate 1 kg, inertia 1 kg·m² about each axis (Fig. 3.3(b)). Frame at the centre of the T-joint circle (r = 0.3 m), x toward T2. -->
    <inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.3" length="0.01"/></geometry><material name="plate"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.3" length="0.01"/></geometry></collision>
  </link>
</robot>
