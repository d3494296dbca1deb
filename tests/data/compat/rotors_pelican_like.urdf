<?xml version="1.0" ?>
<!-- Self-written for rotorsim: a RotorS-style quad "+" (pelican-sized numbers) as xacro expands RotorS macros: the rotor links' inertia is scaled up by rotorVelocitySlowdownSim (10), base_link empty, base_link_inertia holds the body. -->
<robot name="pelican_like">
  <link name="pelican_like/base_link"/>
  <joint name="pelican_like/base_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/base_link_inertia"/>
  </joint>
  <link name="pelican_like/base_link_inertia">
    <inertial>
      <mass value="1.0"/>  <!-- [kg] -->
      <origin xyz="0 0 0"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.02"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/pelican_like.dae" scale="1 1 1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.1 0.2"/>  <!-- [m] [m] [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_multirotor_base_plugin.so" name="multirotor_base_plugin">
      <robotNamespace>pelican_like</robotNamespace>
      <linkName>pelican_like/base_link</linkName>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <joint name="pelican_like/rotor_0_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.21 0 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/rotor_0"/>
  </joint>
  <link name="pelican_like/rotor_0">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0005462083333" iyz="0.0" izz="0.0005481583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.128 0.128 0.128"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.128"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="pelican_like_rotor_0_motor_model">
      <robotNamespace>pelican_like</robotNamespace>
      <jointName>pelican_like/rotor_0_joint</jointName>
      <linkName>pelican_like/rotor_0</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>9.9865e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>0</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/0</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="pelican_like/rotor_0">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="pelican_like/rotor_1_joint" type="continuous">
    <origin rpy="0 0 0" xyz="1.28588e-17 0.21 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/rotor_1"/>
  </joint>
  <link name="pelican_like/rotor_1">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0005462083333" iyz="0.0" izz="0.0005481583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.128 0.128 0.128"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.128"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="pelican_like_rotor_1_motor_model">
      <robotNamespace>pelican_like</robotNamespace>
      <jointName>pelican_like/rotor_1_joint</jointName>
      <linkName>pelican_like/rotor_1</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>9.9865e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>1</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/1</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="pelican_like/rotor_1">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="pelican_like/rotor_2_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.21 2.57176e-17 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/rotor_2"/>
  </joint>
  <link name="pelican_like/rotor_2">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0005462083333" iyz="0.0" izz="0.0005481583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.128 0.128 0.128"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.128"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="pelican_like_rotor_2_motor_model">
      <robotNamespace>pelican_like</robotNamespace>
      <jointName>pelican_like/rotor_2_joint</jointName>
      <linkName>pelican_like/rotor_2</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>9.9865e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>2</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/2</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="pelican_like/rotor_2">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="pelican_like/rotor_3_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-3.85764e-17 -0.21 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/rotor_3"/>
  </joint>
  <link name="pelican_like/rotor_3">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.0005462083333" iyz="0.0" izz="0.0005481583333"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.128 0.128 0.128"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.128"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="pelican_like_rotor_3_motor_model">
      <robotNamespace>pelican_like</robotNamespace>
      <jointName>pelican_like/rotor_3_joint</jointName>
      <linkName>pelican_like/rotor_3</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
      <motorConstant>9.9865e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>3</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/3</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="pelican_like/rotor_3">
    <material>Gazebo/Blue</material>
  </gazebo>
  <link name="pelican_like/imu_link">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="1e-05" ixy="0.0" ixz="0.0" iyy="1e-05" iyz="0.0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="pelican_like/imu_joint" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="pelican_like/base_link"/>
    <child link="pelican_like/imu_link"/>
    <limit effort="0" lower="0" upper="0" velocity="0"/>
  </joint>
  <gazebo>
    <plugin filename="librotors_gazebo_imu_plugin.so" name="rotors_gazebo_imu_plugin">
      <robotNamespace>pelican_like</robotNamespace>
      <linkName>pelican_like/imu_link</linkName>
      <imuTopic>imu</imuTopic>
      <gyroscopeNoiseDensity>0.0003394</gyroscopeNoiseDensity>
    </plugin>
  </gazebo>
</robot>
