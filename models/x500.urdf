<?xml version="1.0"?>
<!--
  PX4's x500 (Holybro X500 V2), transcribed from PX4-Autopilot Tools/simulation/gz/models/
  x500_base/model.sdf and x500/model.sdf (gz-sim MulticopterMotorModel parameters) into URDF,
  with the Gazebo motor-model plugin blocks that PX4's and RotorS' URDF models use.

  base link 2.0 kg, inertia diag(0.02167, 0.02167, 0.04) kg m^2; 4 rotor links of 0.01608 kg
  at (±0.174, ±0.174, 0.06) m; motorConstant 8.54858e-06, momentConstant 0.016,
  timeConstantUp/Down 0.0125/0.025 s, maxRotVelocity 1000 rad/s,
  rotorDragCoefficient 8.06428e-05, rollingMomentCoefficient 1e-06.
  Rotor inertia: the rotor links' izz, 2.65e-5 kg m^2, given explicitly below. It is the 13-inch
  propeller's own inertia (not scaled up RotorS style); gz-sim spins that link at
  omega / rotorVelocitySlowdownSim and so simulates a tenth of it, which is what rotorsim reads
  from PX4's SDF. No body drag (PX4's model has none).
  Collision boxes as in the SDF (body plate, two slanted legs, two skids, prop boxes);
  the base link origin stands 0.227 m above the ground.
-->
<robot name="x500">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02166666666666667" ixy="0" ixz="0" iyy="0.02166666666666667" iyz="0" izz="0.04000000000000001"/>
    </inertial>
    <collision name="base_link_collision_0">
      <origin xyz="0 0 0.007" rpy="0 0 0"/>
      <geometry><box size="0.35355339059327373 0.35355339059327373 0.05"/></geometry>
    </collision>
    <collision name="base_link_collision_1">
      <origin xyz="0 -0.098 -0.123" rpy="-0.35 0 0"/>
      <geometry><box size="0.015 0.015 0.21"/></geometry>
    </collision>
    <collision name="base_link_collision_2">
      <origin xyz="0 0.098 -0.123" rpy="0.35 0 0"/>
      <geometry><box size="0.015 0.015 0.21"/></geometry>
    </collision>
    <collision name="base_link_collision_3">
      <origin xyz="0 -0.132 -0.2195" rpy="0 0 0"/>
      <geometry><box size="0.25 0.015 0.015"/></geometry>
    </collision>
    <collision name="base_link_collision_4">
      <origin xyz="0 0.132 -0.2195" rpy="0 0 0"/>
      <geometry><box size="0.25 0.015 0.015"/></geometry>
    </collision>
  </link>

  <link name="rotor_0">
    <inertial>
      <mass value="0.016076923076923075"/>
      <inertia ixx="3.8464910483993325e-07" ixy="0" ixz="0" iyy="2.6115851691700804e-05" iyz="0" izz="2.649858234714004e-05"/>
    </inertial>
    <collision name="rotor_0_collision">
      <geometry><box size="0.2792307692307692 0.016923076923076923 0.0008461538461538462"/></geometry>
    </collision>
  </link>
  <joint name="rotor_0_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_0"/>
    <origin xyz="0.174 -0.174 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_1">
    <inertial>
      <mass value="0.016076923076923075"/>
      <inertia ixx="3.8464910483993325e-07" ixy="0" ixz="0" iyy="2.6115851691700804e-05" iyz="0" izz="2.649858234714004e-05"/>
    </inertial>
    <collision name="rotor_1_collision">
      <geometry><box size="0.2792307692307692 0.016923076923076923 0.0008461538461538462"/></geometry>
    </collision>
  </link>
  <joint name="rotor_1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_1"/>
    <origin xyz="-0.174 0.174 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_2">
    <inertial>
      <mass value="0.016076923076923075"/>
      <inertia ixx="3.8464910483993325e-07" ixy="0" ixz="0" iyy="2.6115851691700804e-05" iyz="0" izz="2.649858234714004e-05"/>
    </inertial>
    <collision name="rotor_2_collision">
      <geometry><box size="0.2792307692307692 0.016923076923076923 0.0008461538461538462"/></geometry>
    </collision>
  </link>
  <joint name="rotor_2_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_2"/>
    <origin xyz="0.174 0.174 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="rotor_3">
    <inertial>
      <mass value="0.016076923076923075"/>
      <inertia ixx="3.8464910483993325e-07" ixy="0" ixz="0" iyy="2.6115851691700804e-05" iyz="0" izz="2.649858234714004e-05"/>
    </inertial>
    <collision name="rotor_3_collision">
      <geometry><box size="0.2792307692307692 0.016923076923076923 0.0008461538461538462"/></geometry>
    </collision>
  </link>
  <joint name="rotor_3_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor_3"/>
    <origin xyz="-0.174 -0.174 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <gazebo>
    <plugin name="rotor_0_motor_model" filename="libgazebo_motor_model.so">
      <robotNamespace></robotNamespace>
      <jointName>rotor_0_joint</jointName>
      <linkName>rotor_0</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000.0</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>0</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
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
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000.0</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>1</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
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
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000.0</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>2</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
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
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000.0</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>/gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>3</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>/motor_speed/3</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <rotorsim>
    <!-- The propeller's own inertia about its axis (see the header). -->
    <rotor_inertia value="2.649858234714004e-05"/>
  </rotorsim>
</robot>
