<?xml version="1.0" ?>
<!-- rotorsim model: hexa "+" (rotor 0 forward, counter-clockwise numbering, alternating spins), RotorS-style URDF as xacro expands it. Self-written. -->
<robot name="hexa_plus">
  <link name="hexa_plus/base_link"/>
  <joint name="hexa_plus/base_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/base_link_inertia"/>
  </joint>
  <link name="hexa_plus/base_link_inertia">
    <inertial>
      <mass value="1.6"/>  <!-- [kg] -->
      <origin xyz="0 0 0"/>
      <inertia ixx="0.03" ixy="0.0" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.055"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/hexa_plus.dae" scale="1 1 1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.25 0.25 0.08"/>  <!-- [m] [m] [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_multirotor_base_plugin.so" name="multirotor_base_plugin">
      <robotNamespace>hexa_plus</robotNamespace>
      <linkName>hexa_plus/base_link</linkName>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <joint name="hexa_plus/rotor_0_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.25 0 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_0"/>
  </joint>
  <link name="hexa_plus/rotor_0">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_0_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_0_joint</jointName>
      <linkName>hexa_plus/rotor_0</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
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
  <gazebo reference="hexa_plus/rotor_0">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_plus/rotor_1_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.125 0.216506 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_1"/>
  </joint>
  <link name="hexa_plus/rotor_1">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_1_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_1_joint</jointName>
      <linkName>hexa_plus/rotor_1</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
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
  <gazebo reference="hexa_plus/rotor_1">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_plus/rotor_2_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.125 0.216506 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_2"/>
  </joint>
  <link name="hexa_plus/rotor_2">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_2_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_2_joint</jointName>
      <linkName>hexa_plus/rotor_2</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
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
  <gazebo reference="hexa_plus/rotor_2">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_plus/rotor_3_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.25 3.06162e-17 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_3"/>
  </joint>
  <link name="hexa_plus/rotor_3">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_3_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_3_joint</jointName>
      <linkName>hexa_plus/rotor_3</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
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
  <gazebo reference="hexa_plus/rotor_3">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_plus/rotor_4_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.125 -0.216506 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_4"/>
  </joint>
  <link name="hexa_plus/rotor_4">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_4_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_4_joint</jointName>
      <linkName>hexa_plus/rotor_4</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>4</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/4</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="hexa_plus/rotor_4">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_plus/rotor_5_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.125 -0.216506 0.05"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/rotor_5"/>
  </joint>
  <link name="hexa_plus/rotor_5">
    <inertial>
      <mass value="0.01"/>  <!-- [kg] -->
      <inertia ixx="1.95e-06" ixy="0.0" ixz="0.0" iyy="0.000480075" iyz="0.0" izz="0.000482025"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.12 0.12 0.12"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.12"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_plus_rotor_5_motor_model">
      <robotNamespace>hexa_plus</robotNamespace>
      <jointName>hexa_plus/rotor_5_joint</jointName>
      <linkName>hexa_plus/rotor_5</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>1000</maxRotVelocity>
      <motorConstant>8.54858e-06</motorConstant>
      <momentConstant>0.016</momentConstant>
      <commandSubTopic>gazebo/command/motor_speed</commandSubTopic>
      <motorNumber>5</motorNumber>
      <rotorDragCoefficient>8.06428e-05</rotorDragCoefficient>
      <rollingMomentCoefficient>1e-06</rollingMomentCoefficient>
      <motorSpeedPubTopic>motor_speed/5</motorSpeedPubTopic>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <gazebo reference="hexa_plus/rotor_5">
    <material>Gazebo/Blue</material>
  </gazebo>
  <link name="hexa_plus/imu_link">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="1e-05" ixy="0.0" ixz="0.0" iyy="1e-05" iyz="0.0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="hexa_plus/imu_joint" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="hexa_plus/base_link"/>
    <child link="hexa_plus/imu_link"/>
    <limit effort="0" lower="0" upper="0" velocity="0"/>
  </joint>
  <gazebo>
    <plugin filename="librotors_gazebo_imu_plugin.so" name="rotors_gazebo_imu_plugin">
      <robotNamespace>hexa_plus</robotNamespace>
      <linkName>hexa_plus/imu_link</linkName>
      <imuTopic>imu</imuTopic>
      <gyroscopeNoiseDensity>0.0003394</gyroscopeNoiseDensity>
    </plugin>
  </gazebo>
</robot>
