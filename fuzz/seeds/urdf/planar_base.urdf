<?xml version="1.0"?>
<!--
  planar_base: a cart on a planar joint carrying a one-link arm.
    root "ground" (fixed, massless)
    base_planar: planar joint, axis 0 0 1 -> the cart translates in the
                 ground x-y plane and yaws about z (3 coordinates x, y, theta;
                 3 velocities).  The joint has no <origin> element on purpose
                 (URDF default: identity).
    cart : solid box 0.4 x 0.3 x 0.1 m, m = 3.0 kg, COM (0, 0, 0.05)
           ixx = 3 (0.3^2 + 0.1^2) / 12 = 0.025
           iyy = 3 (0.4^2 + 0.1^2) / 12 = 0.0425
           izz = 3 (0.4^2 + 0.3^2) / 12 = 0.0625
    arm_joint: revolute about z at xyz (0.2, 0, 0.1) in the cart (top of its
               front edge)
    arm  : thin rod along +x, length 0.5 m, m = 1.0 kg, COM (0.25, 0, 0)
           iyy = izz = m L^2 / 12 = 1/48 = 0.020833333333333333, ixx = 1e-6
  Total mass 4.0 kg; fixed-base nq = nv = 4.  SI units.  Hand-authored for treedyn.
-->
<robot name="planar_base">

  <link name="ground">
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="2.0 2.0 0.01"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
  </link>

  <joint name="base_planar" type="planar">
    <parent link="ground"/>
    <child link="cart"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="cart">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0425" iyz="0" izz="0.0625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.4 0.3 0.1"/></geometry>
      <material name="blue"><color rgba="0.15 0.35 0.75 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.4 0.3 0.1"/></geometry>
    </collision>
  </link>

  <joint name="arm_joint" type="revolute">
    <parent link="cart"/>
    <child link="arm"/>
    <origin xyz="0.2 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="5"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>

  <link name="arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.020833333333333333" iyz="0" izz="0.020833333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.5"/></geometry>
      <material name="orange"><color rgba="0.95 0.55 0.1 1"/></material>
    </visual>
  </link>

</robot>
