<?xml version="1.0"?>
<!-- SCORBOT-ER 4pc, written by models/generate_urdf.py; edit that, not this. -->
<robot name="scorbot" xmlns:drake="http://drake.mit.edu">
  <!-- fixed base: cylinder r 0.11, h 0.10; 4.3 kg -->
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="4.3"/>
      <inertia ixx="0.016590833333333332" ixy="0" ixz="0" iyy="0.016590833333333332" iyz="0" izz="0.026014999999999996"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.10"/></geometry>
    </visual>
  </link>
  <!-- link 1: column r 0.07 from z 0.10 to 0.349; 2.6 kg -->
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.2245"/>
      <mass value="2.6"/>
      <inertia ixx="0.016618550000000003" ixy="0" ixz="0" iyy="0.016618550000000003" iyz="0" izz="0.0063700000000000015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2245" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.249"/></geometry>
    </visual>
  </link>
  <joint name="base" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.705260340591211" upper="2.705260340591211" effort="67.628" velocity="0.3490658503988659"/>
  </joint>
  <transmission name="base_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="base"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="base_motor">
      <drake:rotor_inertia value="2e-06"/>
      <drake:gear_ratio value="638.0"/>
    </actuator>
  </transmission>
  <!-- link 2: box 0.221 x 0.06 x 0.09; 1.6 kg -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.1105 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.0015599999999999998" ixy="0" ixz="0" iyy="0.007592133333333334" iyz="0" izz="0.006992133333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.1105 0 0" rpy="0 0 0"/>
      <geometry><box size="0.221 0.06 0.09"/></geometry>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0.016 0 0.349" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6108652381980153" upper="2.2689280275926285" effort="54.166" velocity="0.4537856055185257"/>
  </joint>
  <transmission name="shoulder_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_motor">
      <drake:rotor_inertia value="2e-06"/>
      <drake:gear_ratio value="511.0"/>
    </actuator>
  </transmission>
  <!-- link 3: box 0.221 x 0.05 x 0.07; 1.3 kg -->
  <link name="forearm">
    <inertial>
      <origin xyz="0.1105 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0008016666666666668" ixy="0" ixz="0" iyy="0.005821941666666667" iyz="0" izz="0.005561941666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.1105 0 0" rpy="0 0 0"/>
      <geometry><box size="0.221 0.05 0.07"/></geometry>
    </visual>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.221 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2689280275926285" upper="2.2689280275926285" effort="54.166" velocity="0.4537856055185257"/>
  </joint>
  <transmission name="elbow_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="elbow_motor">
      <drake:rotor_inertia value="2e-06"/>
      <drake:gear_ratio value="511.0"/>
    </actuator>
  </transmission>
  <!-- link 4: cylinder r 0.03, 0.06 long on the roll axis (-y here); 0.5 kg -->
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 -0.03 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002625" ixy="0" ixz="0" iyy="0.000225" iyz="0" izz="0.0002625"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.03 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </visual>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0.221 0 0" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2689280275926285" upper="2.2689280275926285" effort="13.356" velocity="1.4486232791552935"/>
  </joint>
  <transmission name="wrist_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_pitch_motor">
      <drake:rotor_inertia value="2e-06"/>
      <drake:gear_ratio value="126.0"/>
    </actuator>
  </transmission>
  <!-- link 5 above the sensor: cylinder r 0.03 from z 0.06 to 0.125; 0.45 kg -->
  <link name="roll_flange">
    <inertial>
      <origin xyz="0 0 0.0925"/>
      <mass value="0.45"/>
      <inertia ixx="0.0002596875" ixy="0" ixz="0" iyy="0.0002596875" iyz="0" izz="0.0002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.065"/></geometry>
    </visual>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="roll_flange"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-9.948376736367678" upper="9.948376736367678" effort="13.356" velocity="1.8500490071139892"/>
  </joint>
  <transmission name="wrist_roll_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_roll_motor">
      <drake:rotor_inertia value="2e-06"/>
      <drake:gear_ratio value="126.0"/>
    </actuator>
  </transmission>
  <!-- pad holder beyond the sensor: cylinder r 0.01, h 0.02; 0.05 kg -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.05"/>
      <inertia ixx="2.916666666666667e-06" ixy="0" ixz="0" iyy="2.916666666666667e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.02"/></geometry>
    </visual>
    <!-- The tip: a 20 x 20 mm flat pad whose side walls are undercut (20 x 20 mm bottom,
         14 x 14 mm top, 3 mm high), rigid hydroelastic. Its bottom face holds point D.
         Proximity properties here are the defaults; the world replaces them from the scenario. -->
    <visual name="tip_pad_visual">
      <origin xyz="0 0 0.01849999999999999"/>
      <geometry><box size="0.02 0.02 0.003"/></geometry>
    </visual>
    <collision name="tip_pad">
      <origin xyz="0 0 0.01999999999999999" rpy="3.141592653589793 0 0"/>
      <geometry><mesh filename="tip_pad.obj"/></geometry>
      <drake:proximity_properties>
        <drake:rigid_hydroelastic/>
        <drake:mu_dynamic value="0.2"/>
        <drake:mu_static value="0.2"/>
        <drake:hunt_crossley_dissipation value="10.0"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <!-- The force/torque sensor: its reaction wrench is the measured wrench. -->
  <joint name="ft_sensor_weld" type="fixed">
    <parent link="roll_flange"/>
    <child link="tool"/>
    <origin xyz="0 0 0.125"/>
  </joint>
  <!-- Point D, the tool tip: DH frame 5 (z out of the tool). -->
  <frame name="tool_tip" link="tool" xyz="0 0 0.01999999999999999" rpy="0 0 0"/>
</robot>
