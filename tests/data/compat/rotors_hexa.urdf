<?xml version="1.0" ?>
<!-- Self-written for rotorsim: a RotorS-style hexa X (firefly-sized numbers, izz physically valid), as xacro expands RotorS macros. -->
<robot name="rotors_hexa">
  <link name="rotors_hexa/base_link"/>
  <joint name="rotors_hexa/base_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/base_link_inertia"/>
  </joint>
  <link name="rotors_hexa/base_link_inertia">
    <inertial>
      <mass value="1.5"/>  <!-- [kg] -->
      <origin xyz="0 0 0"/>
      <inertia ixx="0.0347563" ixy="0.0" ixz="0.0" iyy="0.0458929" iyz="0.0" izz="0.0806"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/rotors_hexa.dae" scale="1 1 1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.1 0.1 0.12"/>  <!-- [m] [m] [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_multirotor_base_plugin.so" name="multirotor_base_plugin">
      <robotNamespace>rotors_hexa</robotNamespace>
      <linkName>rotors_hexa/base_link</linkName>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <joint name="rotors_hexa/rotor_0_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.186195 0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_0"/>
  </joint>
  <link name="rotors_hexa/rotor_0">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_0_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_0_joint</jointName>
      <linkName>rotors_hexa/rotor_0</linkName>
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
  <gazebo reference="rotors_hexa/rotor_0">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="rotors_hexa/rotor_1_joint" type="continuous">
    <origin rpy="0 0 0" xyz="1.3165e-17 0.215 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_1"/>
  </joint>
  <link name="rotors_hexa/rotor_1">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_1_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_1_joint</jointName>
      <linkName>rotors_hexa/rotor_1</linkName>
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
  <gazebo reference="rotors_hexa/rotor_1">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="rotors_hexa/rotor_2_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.186195 0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_2"/>
  </joint>
  <link name="rotors_hexa/rotor_2">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_2_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_2_joint</jointName>
      <linkName>rotors_hexa/rotor_2</linkName>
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
  <gazebo reference="rotors_hexa/rotor_2">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="rotors_hexa/rotor_3_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.186195 -0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_3"/>
  </joint>
  <link name="rotors_hexa/rotor_3">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_3_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_3_joint</jointName>
      <linkName>rotors_hexa/rotor_3</linkName>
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
  <gazebo reference="rotors_hexa/rotor_3">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="rotors_hexa/rotor_4_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-3.94949e-17 -0.215 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_4"/>
  </joint>
  <link name="rotors_hexa/rotor_4">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_ccw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_4_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_4_joint</jointName>
      <linkName>rotors_hexa/rotor_4</linkName>
      <turningDirection>ccw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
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
  <gazebo reference="rotors_hexa/rotor_4">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="rotors_hexa/rotor_5_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.186195 -0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/rotor_5"/>
  </joint>
  <link name="rotors_hexa/rotor_5">
    <inertial>
      <mass value="0.005"/>  <!-- [kg] -->
      <inertia ixx="9.75e-07" ixy="0.0" ixz="0.0" iyy="0.0001667041667" iyz="0.0" izz="0.0001676791667"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/propeller_cw.dae" scale="0.1 0.1 0.1"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <cylinder length="0.005" radius="0.1"/>  <!-- [m] -->
      </geometry>
    </collision>
  </link>
  <gazebo>
    <plugin filename="librotors_gazebo_motor_model.so" name="rotors_hexa_rotor_5_motor_model">
      <robotNamespace>rotors_hexa</robotNamespace>
      <jointName>rotors_hexa/rotor_5_joint</jointName>
      <linkName>rotors_hexa/rotor_5</linkName>
      <turningDirection>cw</turningDirection>
      <timeConstantUp>0.0125</timeConstantUp>
      <timeConstantDown>0.025</timeConstantDown>
      <maxRotVelocity>838</maxRotVelocity>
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
  <gazebo reference="rotors_hexa/rotor_5">
    <material>Gazebo/Blue</material>
  </gazebo>
  <link name="rotors_hexa/imu_link">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="1e-05" ixy="0.0" ixz="0.0" iyy="1e-05" iyz="0.0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="rotors_hexa/imu_joint" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="rotors_hexa/base_link"/>
    <child link="rotors_hexa/imu_link"/>
    <limit effort="0" lower="0" upper="0" velocity="0"/>
  </joint>
  <gazebo>
    <plugin filename="librotors_gazebo_imu_plugin.so" name="rotors_gazebo_imu_plugin">
      <robotNamespace>rotors_hexa</robotNamespace>
      <linkName>rotors_hexa/imu_link</linkName>
      <imuTopic>imu</imuTopic>
      <gyroscopeNoiseDensity>0.0003394</gyroscopeNoiseDensity>
    </plugin>
  </gazebo>
</robot>
