<?xml version="1.0"?>
<!--
  tree: small branched mechanism for testing tree topology and every URDF
  joint type treedyn handles (continuous, revolute, prismatic, fixed).
    torso (root)
    |- left_shoulder  continuous, axis x ........ left_upper
    |    `- left_elbow revolute, axis "1 2 2" ... left_lower
    |         `- marker_joint fixed ............. marker (NO <inertial>)
    |- right_slide    prismatic, axis z ......... right_slider
    |    `- right_sensor_mount fixed (yawed) .... right_sensor (0.2 kg, offset COM)
    |         `- right_wrist revolute, axis y ... right_tip
    `- head           fixed ..................... head
  Deliberate quirks:
    * left_elbow's axis "1 2 2" is NOT normalised (unit axis = (1/3, 2/3, 2/3)).
    * the joint into "head" is also named "head" (joint and link names live in
      separate namespaces in URDF).
    * marker has no <inertial> (massless frame); left_shoulder has a <limit>
      with only effort/velocity; several <origin> elements give xyz only
      (rpy defaults to 0).
    * right_sensor_mount has a non-zero yaw, so right_wrist's y axis is rotated
      relative to the torso.
  Masses: torso 8.0, left_upper 1.5, left_lower 1.0, right_slider 0.8,
  right_sensor 0.2, right_tip 0.3, head 2.0, marker 0  ->  total 13.8 kg.
  Fixed-base nq = nv = 4.  All inertias are solid boxes / cylinders / a sphere
  about their own COM.  SI units.  Hand-authored for treedyn.
-->
<robot name="tree">

  <!-- torso: solid box 0.3 x 0.2 x 0.5, 8 kg -->
  <link name="torso">
    <inertial>
      <origin xyz="0.01 0 0.25"/>
      <mass value="8.0"/>
      <inertia ixx="0.19333333333333333" ixy="0" ixz="0" iyy="0.22666666666666667" iyz="0" izz="0.086666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.25"/>
      <geometry><box size="0.3 0.2 0.5"/></geometry>
      <material name="grey"><color rgba="0.55 0.55 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.25"/>
      <geometry><box size="0.3 0.2 0.5"/></geometry>
    </collision>
  </link>

  <!-- ===== left branch ===== -->
  <joint name="left_shoulder" type="continuous">
    <parent link="torso"/>
    <child link="left_upper"/>
    <origin xyz="0 0.14 0.45"/>
    <axis xyz="1 0 0"/>
    <limit effort="60" velocity="4"/>
    <dynamics damping="0.3" friction="0.1"/>
  </joint>

  <!-- left_upper: solid cylinder r 0.04, length 0.30 hanging along -z, 1.5 kg -->
  <link name="left_upper">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01185" ixy="0" ixz="0" iyy="0.01185" iyz="0" izz="0.0012"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.30"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.75 1"/></material>
    </visual>
  </link>

  <joint name="left_elbow" type="revolute">
    <parent link="left_upper"/>
    <child link="left_lower"/>
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="1 2 2"/>
    <limit lower="-2.0" upper="2.0" effort="30" velocity="3"/>
    <dynamics damping="0.2" friction="0.05"/>
  </joint>

  <!-- left_lower: solid cylinder r 0.035, length 0.28 along -z, 1.0 kg -->
  <link name="left_lower">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0068395833333333333" ixy="0" ixz="0" iyy="0.0068395833333333333" iyz="0" izz="0.0006125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.28"/></geometry>
      <material name="light_blue"><color rgba="0.4 0.6 0.9 1"/></material>
    </visual>
  </link>

  <joint name="marker_joint" type="fixed">
    <parent link="left_lower"/>
    <child link="marker"/>
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
  </joint>

  <!-- marker: massless frame at the end of the left branch (no inertial on purpose) -->
  <link name="marker">
    <visual>
      <origin xyz="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="yellow"><color rgba="0.95 0.85 0.1 1"/></material>
    </visual>
  </link>

  <!-- ===== right branch ===== -->
  <joint name="right_slide" type="prismatic">
    <parent link="torso"/>
    <child link="right_slider"/>
    <origin xyz="0 -0.13 0.30" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.10" upper="0.15" effort="200" velocity="0.5"/>
    <dynamics damping="10" friction="1"/>
  </joint>

  <!-- right_slider: solid box 0.06 x 0.06 x 0.12, 0.8 kg -->
  <link name="right_slider">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.00048"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.12"/></geometry>
      <material name="red"><color rgba="0.8 0.2 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.12"/></geometry>
    </collision>
  </link>

  <joint name="right_sensor_mount" type="fixed">
    <parent link="right_slider"/>
    <child link="right_sensor"/>
    <origin xyz="0 -0.04 0" rpy="0 0 0.5"/>
  </joint>

  <!-- right_sensor: solid box 0.04 x 0.04 x 0.03, 0.2 kg, COM offset from its frame -->
  <link name="right_sensor">
    <inertial>
      <origin xyz="0.01 -0.02 0.015" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="4.1666666666666667e-05" ixy="0" ixz="0" iyy="4.1666666666666667e-05" iyz="0" izz="5.3333333333333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.01 -0.02 0.015" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.03"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
  </link>

  <joint name="right_wrist" type="revolute">
    <parent link="right_sensor"/>
    <child link="right_tip"/>
    <origin xyz="0.01 -0.045 0.015" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="5" velocity="4"/>
    <dynamics damping="0.01" friction="0.01"/>
  </joint>

  <!-- right_tip: solid cylinder r 0.015, length 0.12 pointing along -y, 0.3 kg;
       inertia stated in a frame rolled by +pi/2 (its z axis = link -y axis) -->
  <link name="right_tip">
    <inertial>
      <origin xyz="0 -0.06 0" rpy="1.5707963267948966 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000376875" ixy="0" ixz="0" iyy="0.000376875" iyz="0" izz="3.375e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.06 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.015" length="0.12"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.1 1"/></material>
    </visual>
  </link>

  <!-- ===== head (joint deliberately shares the link's name) ===== -->
  <joint name="head" type="fixed">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.5"/>
  </joint>

  <!-- head: solid sphere r 0.1, 2.0 kg, centre 0.1 above the neck and 1 cm forward -->
  <link name="head">
    <inertial>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="skin"><color rgba="0.9 0.75 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
  </link>

</robot>
