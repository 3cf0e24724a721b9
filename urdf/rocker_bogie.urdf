<?xml version="1.0"?>
<!--
  smac_gym rocker-bogie rover (research scale, like the ETH "Crabli").

  Frames: x forward, y left, z up; every joint axis is +y (a positive angle
  pitches the child's front end down, right-hand rule).  This file is the one
  source of truth for the geometry: smac_gym.geometry.RoverGeometry reads the
  joint origins, the wheel radius, the wheel motor limits (<limit effort> N·m,
  <limit velocity> rad/s) and the passive-joint friction (<dynamics friction>
  N·m) from it.

  Per side: the rocker pivots on the body above the middle wheel, carries the
  rear wheel at its back end and the bogie pivot at its front end; the bogie
  carries the middle and front wheels.  The pivot placement gives each wheel a
  third of the side's load on flat ground.

  The differential that couples the two rockers (equal and opposite angles
  relative to the body) is not expressible in URDF: the <smac_gym> element
  below names the coupled joints and the environment creates a PyBullet
  JOINT_GEAR constraint between them.  Wheels collide as spheres (see below).

  Masses: body 9 kg, rockers 0.8 kg, bogies 0.5 kg, wheels 0.6 kg: 15.2 kg.
-->
<robot name="rocker_bogie">
  <!-- Read by smac_gym (PyBullet ignores it): the joints the environment couples
       with a differential, as a JOINT_GEAR constraint (equal and opposite angles). -->
  <smac_gym>
    <differential joints="left_rocker_joint right_rocker_joint"/>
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

  <material name="body"><color rgba="0.85 0.85 0.80 1"/></material>
  <material name="link"><color rgba="0.30 0.30 0.35 1"/></material>
  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="hub"><color rgba="0.90 0.55 0.10 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.075" ixy="0" ixz="0" iyy="0.195" iyz="0" izz="0.255"/>
    </inertial>
    <visual><geometry><box size="0.50 0.30 0.10"/></geometry><material name="body"/></visual>
    <collision><geometry><box size="0.50 0.30 0.10"/></geometry></collision>
  </link>

  <!-- ===================== left side ===================== -->
  <joint name="left_rocker_joint" type="revolute">
    <parent link="body"/><child link="left_rocker"/>
    <origin xyz="0.0 0.20 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="left_rocker">
    <inertial>
      <origin xyz="-0.06 0 -0.08"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.0167" iyz="0" izz="0.0167"/>
    </inertial>
    <visual><origin xyz="-0.15 0 -0.075" rpy="0 -0.464 0"/><geometry><box size="0.335 0.03 0.03"/></geometry><material name="link"/></visual>
    <visual><origin xyz="0.075 0 -0.04" rpy="0 0.489 0"/><geometry><box size="0.17 0.03 0.03"/></geometry><material name="link"/></visual>
  </link>
  <joint name="left_bogie_joint" type="revolute">
    <parent link="left_rocker"/><child link="left_bogie"/>
    <origin xyz="0.15 0.0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="left_bogie">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.00375" iyz="0" izz="0.00375"/>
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
  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="left_rocker"/><child link="rear_left_wheel"/>
    <origin xyz="-0.30 0.07 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.0" velocity="4.0"/>
  </joint>

  <!-- ===================== right side ===================== -->
  <joint name="right_rocker_joint" type="revolute">
    <parent link="body"/><child link="right_rocker"/>
    <origin xyz="0.0 -0.20 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="right_rocker">
    <inertial>
      <origin xyz="-0.06 0 -0.08"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.0167" iyz="0" izz="0.0167"/>
    </inertial>
    <visual><origin xyz="-0.15 0 -0.075" rpy="0 -0.464 0"/><geometry><box size="0.335 0.03 0.03"/></geometry><material name="link"/></visual>
    <visual><origin xyz="0.075 0 -0.04" rpy="0 0.489 0"/><geometry><box size="0.17 0.03 0.03"/></geometry><material name="link"/></visual>
  </link>
  <joint name="right_bogie_joint" type="revolute">
    <parent link="right_rocker"/><child link="right_bogie"/>
    <origin xyz="0.15 0.0 -0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="0"/>
    <dynamics damping="0.0" friction="0.2"/>
  </joint>
  <link name="right_bogie">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.00375" iyz="0" izz="0.00375"/>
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
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="right_rocker"/><child link="rear_right_wheel"/>
    <origin xyz="-0.30 -0.07 -0.15" rpy="0 0 0"/>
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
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
    <!-- collision: a sphere of the wheel radius; on the extruded terrain it touches
         where the tyre's mid-plane would, at a third of the cost of a cylinder -->
    <collision><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
</robot>
