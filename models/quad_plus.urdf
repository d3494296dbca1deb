<?xml version="1.0" ?>
<!-- rotorsim model: quad "+" (rotor 0 forward, counter-clockwise numbering), RotorS-style URDF as xacro expands it. Self-written. -->
<robot name="quad_plus">
  <link name="quad_plus/base_link"/>
  <joint name="quad_plus/base_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/base_link_inertia"/>
  </joint>
  <link name="quad_plus/base_link_inertia">
    <inertial>
      <mass value="0.9"/>  <!-- [kg] -->
      <origin xyz="0 0 0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.018"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/quad_plus.dae" scale="1 1 1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.12 0.12 0.1"/>  <!-- [m] [m] [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_multirotor_base_plugin.so" name="multirotor_base_plugin">
      <robotNamespace>quad_plus</robotNamespace>
      <linkName>quad_plus/base_link</linkName>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <joint name="quad_plus/rotor_0_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.2 0 0.04"/>
    <axis xyz="0 0 1"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/rotor_0"/>
  </joint>
  <link name="quad_plus/rotor_0">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0004034083333" iyz="0.0" izz="0.0004053583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.11 0.11 0.11"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.11"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="quad_plus_rotor_0_motor_model">
      <robotNamespace>quad_plus</robotNamespace>
      <jointName>quad_plus/rotor_0_joint</jointName>
      <linkName>quad_plus/rotor_0</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>0</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/0</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="quad_plus/rotor_0">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="quad_plus/rotor_1_joint" type="continuous">
    <origin rpy="0 0 0" xyz="1.22465e-17 0.2 0.04"/>
    <axis xyz="0 0 1"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/rotor_1"/>
  </joint>
  <link name="quad_plus/rotor_1">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0004034083333" iyz="0.0" izz="0.0004053583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.11 0.11 0.11"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.11"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="quad_plus_rotor_1_motor_model">
      <robotNamespace>quad_plus</robotNamespace>
      <jointName>quad_plus/rotor_1_joint</jointName>
      <linkName>quad_plus/rotor_1</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>1</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/1</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="quad_plus/rotor_1">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="quad_plus/rotor_2_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.2 2.44929e-17 0.04"/>
    <axis xyz="0 0 1"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/rotor_2"/>
  </joint>
  <link name="quad_plus/rotor_2">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0004034083333" iyz="0.0" izz="0.0004053583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.11 0.11 0.11"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.11"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="quad_plus_rotor_2_motor_model">
      <robotNamespace>quad_plus</robotNamespace>
      <jointName>quad_plus/rotor_2_joint</jointName>
      <linkName>quad_plus/rotor_2</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>2</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/2</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="quad_plus/rotor_2">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="quad_plus/rotor_3_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-3.67394e-17 -0.2 0.04"/>
    <axis xyz="0 0 1"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/rotor_3"/>
  </joint>
  <link name="quad_plus/rotor_3">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0004034083333" iyz="0.0" izz="0.0004053583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.11 0.11 0.11"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.11"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="quad_plus_rotor_3_motor_model">
      <robotNamespace>quad_plus</robotNamespace>
      <jointName>quad_plus/rotor_3_joint</jointName>
      <linkName>quad_plus/rotor_3</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>3</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/3</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="quad_plus/rotor_3">
    <material>Gazebo/Blue</material>
  </gazebo>
  <link name="quad_plus/imu_link">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="1e-05" ixy="0.0" ixz="0.0" iyy="1e-05" iyz="0.0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="quad_plus/imu_joint" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="quad_plus/base_link"/>
    <child link="quad_plus/imu_link"/>
    <limit effort="0" lower="0" upper="0" velocity="0"/>
  </joint>
  <gazebo>
    <plugin filename="librotors_gazebo_imu_plugin.so" name="rotors_gazebo_imu_plugin">
      <robotNamespace>quad_plus</robotNamespace>
      <linkName>quad_plus/imu_link</linkName>
      <imuTopic>imu</imuTopic>
      <gyroscopeNoiseDensity>0.0003394</gyroscopeNoiseDensity>
    </plugin>
  </gazebo>
</robot>
