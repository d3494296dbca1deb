<?xml version="1.0"?>
<!--
  rotorsim reference quadcopter (SPEC.md §3): the vehicle of the thesis "Development of a UAV
  Trajectory Control System", X layout.

  mass 0.82 kg, inertia diag(0.045) kg m^2 (as given; large for the mass, kept for comparability),
  arm 0.15 m with rotors at ±45° / ±135°, kf = 1.48e-6 N/(rad/s)^2, km = 9.4e-8 N m/(rad/s)^2
  (momentConstant = km/kf), max 2100 rad/s, motor time constant 0.02 s, rotor inertia
  6.56e-6 kg m^2, body drag 0.1 N/(m/s), angular damping 0.003 N m/(rad/s)^2.
  No rotor drag or rolling moment (the thesis model has none).

  Motor order (motorNumber) follows PX4's quad X: 0 front-right CCW, 1 rear-left CCW,
  2 front-left CW, 3 rear-right CW. Body frame FLU; rotor links carry no mass, so the base
  link holds the whole vehicle's inertia.

  Collision: a 0.20 x 0.20 x 0.06 m body, four 0.09 m legs (the vehicle stands with its base
  link origin 0.12 m above the ground) and a thin disc per propeller (5 in props).
-->
<robot name="x_quad">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.045" ixy="0" ixz="0" iyy="0.045" iyz="0" izz="0.045"/>
    </inertial>
    <collision name="body">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.20 0.20 0.06"/></geometry>
    </collision>
    <collision name="leg_0">
      <origin xyz="0.070 0.070 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.012 0.012 0.09"/></geometry>
    </collision>
    <collision name="leg_1">
      <origin xyz="0.070 -0.070 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.012 0.012 0.09"/></geometry>
    </collision>
    <collision name="leg_2">
      <origin xyz="-0.070 0.070 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.012 0.012 0.09"/></geometry>
    </collision>
    <collision name="leg_3">
      <origin xyz="-0.070 -0.070 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.012 0.012 0.09"/></geometry>
    </collision>
  </link>

  <link name="rotor_0">
    <collision name="rotor_0_disc">
      <geometry><cylinder radius="0.0635" length="0.005"/></geometry>
    </collision>
  </link>
  <joint name="rotor_0_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_0"/>
    <origin xyz="0.106066017 -0.106066017 0.035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_1">
    <collision name="rotor_1_disc">
      <geometry><cylinder radius="0.0635" length="0.005"/></geometry>
    </collision>
  </link>
  <joint name="rotor_1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_1"/>
    <origin xyz="-0.106066017 0.106066017 0.035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_2">
    <collision name="rotor_2_disc">
      <geometry><cylinder radius="0.0635" length="0.005"/></geometry>
    </collision>
  </link>
  <joint name="rotor_2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_2"/>
    <origin xyz="0.106066017 0.106066017 0.035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_3">
    <collision name="rotor_3_disc">
      <geometry><cylinder radius="0.0635" length="0.005"/></geometry>
    </collision>
  </link>
  <joint name="rotor_3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_3"/>
    <origin xyz="-0.106066017 -0.106066017 0.035" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <gazebo>
    <plugin name="rotor_0_motor_model" filename="libgazebo_motor_model.so">
      <robotNamespace></robotNamespace>
      <jointName>rotor_0_joint</jointName>
      <linkName>rotor_0</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.02</timeConstantUp>
      <timeConstantDown>0.02</timeConstantDown>
      <maxRotVelocity>2100</maxRotVelocity>
      <motorConstant>1.48e-06</motorConstant>
      <momentConstant>0.0635135135</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>0</motorNumber>
      <rotorDragCoefficient>0</rotorDragCoefficient>
      <rollingMomentCoefficient>0</rollingMomentCoefficient>
      <motorSpeedPubTopic>/motor_speed/0</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo>
    <plugin name="rotor_1_motor_model" filename="libgazebo_motor_model.so">
      <robotNamespace></robotNamespace>
      <jointName>rotor_1_joint</jointName>
      <linkName>rotor_1</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.02</timeConstantUp>
      <timeConstantDown>0.02</timeConstantDown>
      <maxRotVelocity>2100</maxRotVelocity>
      <motorConstant>1.48e-06</motorConstant>
      <momentConstant>0.0635135135</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>1</motorNumber>
      <rotorDragCoefficient>0</rotorDragCoefficient>
      <rollingMomentCoefficient>0</rollingMomentCoefficient>
      <motorSpeedPubTopic>/motor_speed/1</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo>
    <plugin name="rotor_2_motor_model" filename="libgazebo_motor_model.so">
      <robotNamespace></robotNamespace>
      <jointName>rotor_2_joint</jointName>
      <linkName>rotor_2</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.02</timeConstantUp>
      <timeConstantDown>0.02</timeConstantDown>
      <maxRotVelocity>2100</maxRotVelocity>
      <motorConstant>1.48e-06</motorConstant>
      <momentConstant>0.0635135135</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>2</motorNumber>
      <rotorDragCoefficient>0</rotorDragCoefficient>
      <rollingMomentCoefficient>0</rollingMomentCoefficient>
      <motorSpeedPubTopic>/motor_speed/2</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo>
    <plugin name="rotor_3_motor_model" filename="libgazebo_motor_model.so">
      <robotNamespace></robotNamespace>
      <jointName>rotor_3_joint</jointName>
      <linkName>rotor_3</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.02</timeConstantUp>
      <timeConstantDown>0.02</timeConstantDown>
      <maxRotVelocity>2100</maxRotVelocity>
      <motorConstant>1.48e-06</motorConstant>
      <momentConstant>0.0635135135</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>3</motorNumber>
      <rotorDragCoefficient>0</rotorDragCoefficient>
      <rollingMomentCoefficient>0</rollingMomentCoefficient>
      <motorSpeedPubTopic>/motor_speed/3</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>

  <!-- rotorsim extension (documented in src/model/plugins.rs and docs/urdf.md) -->
  <rotorsim>
    <rotor_inertia value="6.56e-6"/>
    <body_drag linear="0.1 0.1 0.1" angular="0.003 0.003 0.003"/>
  </rotorsim>
</robot>
