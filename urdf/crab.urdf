<?xml version="1.0"?>
<!--
  smac_gym CRAB-style parallel-bogie rover (after the ETH "Crabli" of the SMAC paper), at the
  scale of urdf/rocker_bogie.urdf: wheel centres 0.30 m apart, wheel radius 0.08 m.

  Frames: x forward, y left, z up.  Per side a front bogie pivots on the body (joint about
  +y, a positive angle pitches its front down) and carries the front and middle wheels; the
  two rear wheels sit on a transverse rear bogie that rolls about the body's long axis
  (joint about +x), so in side view each rear wheel is fixed to the body except for the
  ±(w/2)·sin θ height change the roll gives it.  The pivots put a sixth of the weight on
  each wheel on flat ground.  No differential: the rear bogie's roll lets the sides differ.
  This file is the one source of truth for the geometry (smac_gym.geometry reads it).

  Masses: body 10 kg, bogies 0.6 kg, rear bogie 0.8 kg, wheels 0.6 kg: 15.6 kg.
-->
<robot name="crab">
  <smac_gym>
  <!-- Each wheel's drive (read by smac_gym; PyBullet ignores it).
       reflected_inertia: the motor's rotor seen through the gearhead, J_rotor·N² in
       kg·m², added to the wheel's inertia about its spin axis.  An estimate: a
       20 W-class DC motor of about 1e-6 kg·m² through a gearhead of about 135:1,
       which the wheels' 8 N·m and 4 rad/s limits suggest; a geared wheel's inertia
       is mostly this.
       speed_gain: the speed servo's stiffness K in τ = K·(ω* − ω), N·m per rad/s,
       clipped to the joint's effort: a speed loop of 50 Hz bandwidth on the drive's
       inertia (0.02 kg·m² · 2π · 50 Hz).  A finite stiffness is what makes the
       wheels' fight converge in the simulator (docs/environment.md). -->
    <drive reflected_inertia="0.018" speed_gain="6.3"/>
  </smac_gym>

  <material name="body"><color rgba="0.80 0.85 0.90 1"/></material>
  <material name="link"><color rgba="0.30 0.30 0.35 1"/></material>
  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="hub"><color rgba="0.10 0.55 0.90 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0.217" iyz="0" izz="0.283"/>
    </inertial>
    <visual><geometry><box size="0.50 0.30 0.10"/></geometry><material name="body"/></visual>
    <collision><geometry><box size="0.50 0.30 0.10"/></geometry></collision>
  </link>

  <joint name="left_bogie_joint" type="revolute">
    <parent link="body"/><child link="left_bogie"/>
    <origin xyz="0.15 0.20 -0.10" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="left_bogie">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0045"/>
    </inertial>
    <visual><origin xyz="-0.075 0 -0.035" rpy="0 -0.437 0"/><geometry><box size="0.166 0.03 0.03"/></geometry><material name="link"/></visual>
    <visual><origin xyz="0.075 0 -0.035" rpy="0 0.437 0"/><geometry><box size="0.166 0.03 0.03"/></geometry><material name="link"/></visual>
  </link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="left_bogie"/><child link="front_left_wheel"/>
    <origin xyz="0.15 0.07 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>
  <joint name="middle_left_wheel_joint" type="continuous">
    <parent link="left_bogie"/><child link="middle_left_wheel"/>
    <origin xyz="-0.15 0.07 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>

  <joint name="right_bogie_joint" type="revolute">
    <parent link="body"/><child link="right_bogie"/>
    <origin xyz="0.15 -0.20 -0.10" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="right_bogie">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0045"/>
    </inertial>
    <visual><origin xyz="-0.075 0 -0.035" rpy="0 -0.437 0"/><geometry><box size="0.166 0.03 0.03"/></geometry><material name="link"/></visual>
    <visual><origin xyz="0.075 0 -0.035" rpy="0 0.437 0"/><geometry><box size="0.166 0.03 0.03"/></geometry><material name="link"/></visual>
  </link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="right_bogie"/><child link="front_right_wheel"/>
    <origin xyz="0.15 -0.07 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>
  <joint name="middle_right_wheel_joint" type="continuous">
    <parent link="right_bogie"/><child link="middle_right_wheel"/>
    <origin xyz="-0.15 -0.07 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>

  <joint name="rear_bogie_joint" type="revolute">
    <parent link="body"/><child link="rear_bogie"/>
    <origin xyz="-0.30 0 -0.10" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="rear_bogie">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.8"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/>
    </inertial>
    <visual><origin xyz="0 0 -0.035"/><geometry><box size="0.04 0.54 0.03"/></geometry><material name="link"/></visual>
  </link>
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="rear_bogie"/><child link="rear_left_wheel"/>
    <origin xyz="0 0.27 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="rear_bogie"/><child link="rear_right_wheel"/>
    <origin xyz="0 -0.27 -0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>

  <!-- ===================== wheels (radius 0.08 m, width 0.06 m) ===================== -->
  <link name="front_left_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="middle_left_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="rear_left_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="front_right_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="middle_right_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="rear_right_wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00114" ixy="0" ixz="0" iyy="0.00192" iyz="0" izz="0.00114"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.08" length="0.06"/></geometry><material name="wheel"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><box size="0.12 0.02 0.062"/></geometry><material name="hub"/></visual>
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
</robot>
