<?xml version="1.0"?>
<!--
  two_link_planar: the lecture's 2-link planar arm (both joints about +z,
  motion in the x-y plane; at q = 0 the arm lies along +x).
    root "base" (fixed, massless)
    joint1: revolute about z at the base origin
    link1 : L1 = 1.0 m, m1 = 1.0 kg, COM (0.5, 0, 0) i.e. lc1 = 0.5 m,
            thin-rod inertia about COM: izz = iyy = m1 L1^2 / 12 = 1/12
            = 0.083333333333333333, ixx = 1e-6 (tiny, keeps the tensor PD)
    joint2: revolute about z at xyz (1.0, 0, 0) in link1
    link2 : L2 = 0.8 m, m2 = 0.7 kg, COM (0.4, 0, 0) i.e. lc2 = 0.4 m,
            izz = iyy = m2 L2^2 / 12 = 0.448 / 12 = 0.037333333333333333,
            ixx = 1e-6
  Total mass 1.7 kg.  No joint damping or friction.  Textbook mass matrix:
    M11 = I1 + I2 + m1 lc1^2 + m2 (L1^2 + lc2^2 + 2 L1 lc2 cos q2)
    M12 = I2 + m2 (lc2^2 + L1 lc2 cos q2),   M22 = I2 + m2 lc2^2
  (I1, I2 = the izz values above).  With gravity along -z the arm moves in a
  horizontal plane and gravity does no work; point gravity along -y for the
  vertical-plane version.  Joint limits are +-pi only because URDF requires
  them for revolute joints.  SI units.  Hand-authored for treedyn.
-->
<robot name="two_link_planar">

  <link name="base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.04"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.083333333333333333" iyz="0" izz="0.083333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.037333333333333333" iyz="0" izz="0.037333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.4 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
    </collision>
  </link>

</robot>
