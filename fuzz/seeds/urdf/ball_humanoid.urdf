<?xml version="1.0"?>
<!--
  ball_humanoid: a small humanoid-like tree on ball (spherical) joints, in
  pybullet's URDF extension type="spherical" (q = [qw, qx, qy, qz] and
  v = ω in the child frame per ball joint).
    pelvis (root; load with floating_base=True for a free base)
    |- waist           spherical ........... torso
    |    |- neck       spherical ........... head
    |    |- left_shoulder  spherical (rolled +0.25 rad) ... left_upper_arm
    |    |    `- left_elbow revolute, axis y ............. left_forearm
    |    |         `- left_wrist fixed ................... left_hand
    |    `- right_shoulder spherical (rolled -0.25 rad) ... right_upper_arm
    |         `- right_elbow revolute, axis y ............ right_forearm
    |              `- right_wrist fixed .................. right_hand
    |- left_hip        spherical ........... left_thigh
    |    `- left_knee  revolute, axis y .... left_shin
    |         `- left_ankle spherical ...... left_foot
    `- right_hip       spherical ........... right_thigh
         `- right_knee revolute, axis y .... right_shin
              `- right_ankle spherical ..... right_foot
  Ball joints below revolute ones (ankles), revolute below ball ones (elbows,
  knees) and ball below ball (neck under waist); fixed hands merged into the
  forearms; the torso's inertia pitched by 0.1 rad (products of inertia).
  Ball joints have effort and velocity limits (per coordinate) but no position
  limits; waist and hips have viscous damping.
  Masses: pelvis 8.0, torso 12.0, head 4.0, upper arms 2 x 2.0, forearms
  2 x 1.2, hands 2 x 0.4, thighs 2 x 5.0, shins 2 x 3.0, feet 2 x 1.0
  ->  total 49.2 kg.
  Fixed base: 8 ball + 4 revolute joints, nq = 36, nv = 28 (floating base:
  nq = 43, nv = 34).  All inertias are solid boxes / cylinders / a sphere about
  their own COM.  SI units.  Hand-authored for treedyn.
-->
<robot name="ball_humanoid">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>

  <!-- pelvis: solid box 0.20 x 0.30 x 0.15, 8.0 kg -->
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.075" ixy="0" ixz="0" iyy="0.0416666666667" iyz="0" izz="0.0866666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3 0.15"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="waist" type="spherical">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.1"/>
    <limit effort="300" velocity="6"/>
    <dynamics damping="1.0"/>
  </joint>
  <!-- torso: solid box 0.20 x 0.34 x 0.40 pitched 0.1 rad forward, 12.0 kg -->
  <link name="torso">
    <inertial>
      <origin xyz="0.01 0 0.2" rpy="0 0.1 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.2756" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.1556"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.2" rpy="0 0.1 0"/>
      <geometry><box size="0.2 0.34 0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="neck" type="spherical">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.42"/>
    <limit effort="40" velocity="6"/>
  </joint>
  <!-- head: solid sphere r 0.10, 4.0 kg -->
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.016" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ===== left arm ===== -->
  <joint name="left_shoulder" type="spherical">
    <parent link="torso"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0.21 0.36" rpy="0.25 0 0"/>
    <limit effort="80" velocity="8"/>
  </joint>
  <!-- left_upper_arm: solid cylinder r 0.04, length 0.28 along -z, 2.0 kg -->
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0138666666667" ixy="0" ixz="0" iyy="0.0138666666667" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.28"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0 0 -0.28"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0" effort="50" velocity="8"/>
  </joint>
  <!-- left_forearm: solid cylinder r 0.035, length 0.25 along -z, 1.2 kg -->
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0066175" ixy="0" ixz="0" iyy="0.0066175" iyz="0" izz="0.000735"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_wrist" type="fixed">
    <parent link="left_forearm"/>
    <child link="left_hand"/>
    <origin xyz="0 0 -0.25"/>
  </joint>
  <!-- left_hand: solid box 0.08 x 0.04 x 0.10, 0.4 kg -->
  <link name="left_hand">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000386666666667" ixy="0" ixz="0" iyy="0.000546666666667" iyz="0" izz="0.000266666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.08 0.04 0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ===== right arm ===== -->
  <joint name="right_shoulder" type="spherical">
    <parent link="torso"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 -0.21 0.36" rpy="-0.25 0 0"/>
    <limit effort="80" velocity="8"/>
  </joint>
  <!-- right_upper_arm: solid cylinder r 0.04, length 0.28 along -z, 2.0 kg -->
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0138666666667" ixy="0" ixz="0" iyy="0.0138666666667" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.14" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.28"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0 0 -0.28"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="0" effort="50" velocity="8"/>
  </joint>
  <!-- right_forearm: solid cylinder r 0.035, length 0.25 along -z, 1.2 kg -->
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0066175" ixy="0" ixz="0" iyy="0.0066175" iyz="0" izz="0.000735"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_wrist" type="fixed">
    <parent link="right_forearm"/>
    <child link="right_hand"/>
    <origin xyz="0 0 -0.25"/>
  </joint>
  <!-- right_hand: solid box 0.08 x 0.04 x 0.10, 0.4 kg -->
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000386666666667" ixy="0" ixz="0" iyy="0.000546666666667" iyz="0" izz="0.000266666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.08 0.04 0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ===== left leg ===== -->
  <joint name="left_hip" type="spherical">
    <parent link="pelvis"/>
    <child link="left_thigh"/>
    <origin xyz="0 0.1 -0.08"/>
    <limit effort="200" velocity="8"/>
    <dynamics damping="0.5"/>
  </joint>
  <!-- left_thigh: solid cylinder r 0.06, length 0.40 along -z, 5.0 kg -->
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0711666666667" ixy="0" ixz="0" iyy="0.0711666666667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shin"/>
    <origin xyz="0 0 -0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.5" effort="150" velocity="10"/>
  </joint>
  <!-- left_shin: solid cylinder r 0.05, length 0.40 along -z, 3.0 kg -->
  <link name="left_shin">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.041875" ixy="0" ixz="0" iyy="0.041875" iyz="0" izz="0.00375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="left_ankle" type="spherical">
    <parent link="left_shin"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.4"/>
    <limit effort="100" velocity="8"/>
  </joint>
  <!-- left_foot: solid box 0.22 x 0.10 x 0.06, 1.0 kg -->
  <link name="left_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00113333333333" ixy="0" ixz="0" iyy="0.00433333333333" iyz="0" izz="0.00486666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.22 0.1 0.06"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- ===== right leg ===== -->
  <joint name="right_hip" type="spherical">
    <parent link="pelvis"/>
    <child link="right_thigh"/>
    <origin xyz="0 -0.1 -0.08"/>
    <limit effort="200" velocity="8"/>
    <dynamics damping="0.5"/>
  </joint>
  <!-- right_thigh: solid cylinder r 0.06, length 0.40 along -z, 5.0 kg -->
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0711666666667" ixy="0" ixz="0" iyy="0.0711666666667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shin"/>
    <origin xyz="0 0 -0.4"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.5" effort="150" velocity="10"/>
  </joint>
  <!-- right_shin: solid cylinder r 0.05, length 0.40 along -z, 3.0 kg -->
  <link name="right_shin">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.041875" ixy="0" ixz="0" iyy="0.041875" iyz="0" izz="0.00375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="right_ankle" type="spherical">
    <parent link="right_shin"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.4"/>
    <limit effort="100" velocity="8"/>
  </joint>
  <!-- right_foot: solid box 0.22 x 0.10 x 0.06, 1.0 kg -->
  <link name="right_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00113333333333" ixy="0" ixz="0" iyy="0.00433333333333" iyz="0" izz="0.00486666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.22 0.1 0.06"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
</robot>
