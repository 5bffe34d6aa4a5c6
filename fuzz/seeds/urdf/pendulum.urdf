<?xml version="1.0"?>
<!--
  pendulum: analytic single-DoF test case for treedyn.
  Fixed root link "base" (no mass), one continuous joint "hinge" about +y at the
  base origin, and a near-point-mass "bob": m = 1.0 kg at COM (0, 0, -1) in the
  bob frame, i.e. a length l = 1.0 m pendulum hanging straight down at q = 0.
  Rotational inertia about the COM is 1e-6 kg m^2 on each axis (effectively a
  point mass), so the inertia about the hinge is I = m l^2 + 1e-6 = 1.000001.
  With gravity g along -z:  I qdd = -m g l sin(q)  (no damping, no friction);
  the bob position is (-l sin q, 0, -l cos q).  No <limit> element: the joint
  is continuous and unbounded.  SI units.  Hand-authored for treedyn.
-->
<robot name="pendulum">

  <link name="base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.02"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>

  <joint name="hinge" type="continuous">
    <parent link="base"/>
    <child link="bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="bob">
    <inertial>
      <origin xyz="0 0 -1" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
    <!-- massless rod, drawn only -->
    <visual>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.005" length="1.0"/></geometry>
      <material name="steel"><color rgba="0.7 0.7 0.75 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 -1" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 -1" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

</robot>
