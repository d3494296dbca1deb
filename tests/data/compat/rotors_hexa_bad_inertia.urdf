<?xml version="1.0" ?>
<!-- Self-written for rotorsim: a RotorS-style hexa X whose body inertia (the numbers RotorS ships for its firefly) violates the triangle inequality; tests load it through a world override. -->
<robot name="hexa_bad_inertia">
  <link name="hexa_bad_inertia/base_link"/>
  <joint name="hexa_bad_inertia/base_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/base_link_inertia"/>
  </joint>
  <link name="hexa_bad_inertia/base_link_inertia">
    <inertial>
      <mass value="1.5"/>  <!-- [kg] -->
      <origin xyz="0 0 0"/>
      <inertia ixx="0.0347563" ixy="0.0" ixz="0.0" iyy="0.0458929" iyz="0.0" izz="0.0977"/>
    </inertial>
    <visual>
      <geometry>
        <mesh filename="package://rotors_description/meshes/hexa_bad_inertia.dae" scale="1 1 1"/>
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
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <linkName>hexa_bad_inertia/base_link</linkName>
      <rotorVelocitySlowdownSim>10</rotorVelocitySlowdownSim>
    </plugin>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_0_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.186195 0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_0"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_0">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_0_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_0_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_0</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_0">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_1_joint" type="continuous">
    <origin rpy="0 0 0" xyz="1.3165e-17 0.215 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_1"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_1">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_1_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_1_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_1</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_1">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_2_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.186195 0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_2"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_2">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_2_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_2_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_2</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_2">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_3_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-0.186195 -0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_3"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_3">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_3_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_3_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_3</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_3">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_4_joint" type="continuous">
    <origin rpy="0 0 0" xyz="-3.94949e-17 -0.215 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_4"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_4">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_4_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_4_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_4</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_4">
    <material>Gazebo/Blue</material>
  </gazebo>
  <joint name="hexa_bad_inertia/rotor_5_joint" type="continuous">
    <origin rpy="0 0 0" xyz="0.186195 -0.1075 0.037"/>
    <axis xyz="0 0 1"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/rotor_5"/>
  </joint>
  <link name="hexa_bad_inertia/rotor_5">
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
    <plugin filename="librotors_gazebo_motor_model.so" name="hexa_bad_inertia_rotor_5_motor_model">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <jointName>hexa_bad_inertia/rotor_5_joint</jointName>
      <linkName>hexa_bad_inertia/rotor_5</linkName>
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
  <gazebo reference="hexa_bad_inertia/rotor_5">
    <material>Gazebo/Blue</material>
  </gazebo>
  <link name="hexa_bad_inertia/imu_link">
    <inertial>
      <mass value="0.015"/>
      <inertia ixx="1e-05" ixy="0.0" ixz="0.0" iyy="1e-05" iyz="0.0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="hexa_bad_inertia/imu_joint" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="hexa_bad_inertia/base_link"/>
    <child link="hexa_bad_inertia/imu_link"/>
    <limit effort="0" lower="0" upper="0" velocity="0"/>
  </joint>
  <gazebo>
    <plugin filename="librotors_gazebo_imu_plugin.so" name="rotors_gazebo_imu_plugin">
      <robotNamespace>hexa_bad_inertia</robotNamespace>
      <linkName>hexa_bad_inertia/imu_link</linkName>
      <imuTopic>imu</imuTopic>
      <gyroscopeNoiseDensity>0.0003394</gyroscopeNoiseDensity>
    </plugin>
  </gazebo>
</robot>
