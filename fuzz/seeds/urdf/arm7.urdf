<?xml version="1.0"?>
<!--
  treedyn_arm7: the 7-DoF serial manipulator bundled with treedyn.
  A generic collaborative-arm layout (about 0.87 m from the shoulder joint2 to
  the flange, 0.98 m to the gripper fingertips), 17.3 kg in total
  (3.0 kg base_link + 14.3 kg moving).  Root link is base_link, which is
  fixed to the world (there is no separate "world" link).
  Joint axes alternate z / y / z / -y / z / y / z in each joint frame; all joint
  origins have rpy = 0 so the zero configuration points the arm straight up.
  Every inertial was computed from the solid primitives (cylinders / boxes)
  shown in <visual>, combined about the link centre of mass with the parallel
  axis theorem, so mass, COM and inertia are mutually consistent.
  link5 states its inertia in principal axes (rotated <origin rpy>), link6 in a
  frame rolled by +pi/2, the others in the link frame (base_link and
  link1..link4, link7 have non-zero products of inertia).  SI units (m, kg, kg m^2, rad, N m, rad/s).
  Hand-authored for treedyn.
-->
<robot name="treedyn_arm7">

  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>
  <material name="blue"><color rgba="0.15 0.35 0.75 1"/></material>
  <material name="dark_grey"><color rgba="0.25 0.25 0.27 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="silver"><color rgba="0.7 0.7 0.72 1"/></material>

  <!-- base_link: mounting flange / base housing (fixed to the world) -->
  <link name="base_link">
    <inertial>
      <origin xyz="-0.00566666667 0 0.0486666667" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.00643216667" ixy="0" ixz="-0.000317333333" iyy="0.0077475" iyz="0" izz="0.00931033333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.085 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.04 0.06 0.04"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- link1: shoulder: vertical housing of joint1 plus the joint2 actuator (axis y) -->
  <link name="link1">
    <inertial>
      <origin xyz="0 -0.00333333333 0.113333333" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0185" ixy="0" ixz="0" iyy="0.0181333333" iyz="0.000866666667" izz="0.00576666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.01 0.2" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>

  <!-- link2: shoulder yoke around joint2 plus the lower upper-arm tube and its drive electronics -->
  <link name="link2">
    <inertial>
      <origin xyz="0.00482142857 0.00535714286 0.0717857143" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.0136646726" ixy="7.23214286e-05" ixz="-0.000650892857" iyy="0.0138328571" iyz="0.00107678571" izz="0.0048228869"/>
    </inertial>
    <visual>
      <origin xyz="0 0.015 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.11"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.14"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0.045 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.06"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.14"/></geometry>
    </collision>
  </link>

  <!-- link3: upper-arm tube plus the joint4 (elbow) actuator housing -->
  <link name="link3">
    <inertial>
      <origin xyz="0 -0.0032 0.1248" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0165726333" ixy="0" ixz="0" iyy="0.0163515667" iyz="0.0007616" izz="0.00334606667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.16"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 -0.01 0.22" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.16"/></geometry>
    </collision>
  </link>

  <!-- link4: elbow housing, forearm tube and an offset drive-electronics box -->
  <link name="link4">
    <inertial>
      <origin xyz="-0.00545454545 0.00381818182 0.0790909091" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.0109977424" ixy="-4.58181818e-05" ixz="0.000250909091" iyy="0.0111752273" iyz="0.000664363636" izz="0.00282160606"/>
    </inertial>
    <visual>
      <origin xyz="0 0.012 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.16"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="-0.04 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.04 0.05 0.08"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.16"/></geometry>
    </collision>
  </link>

  <!-- link5: forearm end, wrist actuator (joint6, axis y) and a cable box; inertia given in principal axes -->
  <link name="link5">
    <inertial>
      <origin xyz="0.004375 0.0025 0.0725" rpy="-0.00901818945844 -0.0481745074464 0.725578639203"/>
      <mass value="1.6"/>
      <inertia ixx="0.00372073303" ixy="0" ixz="0" iyy="0.00396316735" iyz="0" izz="0.00166984962"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.12" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0.035 0.02 0.06" rpy="0 0 0"/>
      <geometry><box size="0.03 0.04 0.05"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.08"/></geometry>
    </collision>
  </link>

  <!-- link6: wrist housing (axis y) plus the short neck up to joint7; inertia given in a rotated frame -->
  <link name="link6">
    <inertial>
      <origin xyz="0 -0.0045 0.0125" rpy="1.5707963267948966 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001756875" ixy="0" ixz="0" iyy="0.00119625" iyz="6.75e-05" izz="0.001538175"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.006 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.042" length="0.09"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.042" length="0.09"/></geometry>
    </collision>
  </link>

  <!-- link7: final roll link with a locating dowel block -->
  <link name="link7">
    <inertial>
      <origin xyz="0.005 0 0.0241666667" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000266041667" ixy="0" ixz="1.25e-05" iyy="0.000339583333" iyz="0" izz="0.000386458333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0.03 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.015 0.02 0.02"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
    </collision>
  </link>

  <!-- flange: ISO-style tool flange disc (fixed) -->
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="3.14583333e-05" ixy="0" ixz="0" iyy="3.14583333e-05" iyz="0" izz="6.125e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.01"/></geometry>
      <material name="silver"/>
    </visual>
  </link>

  <!-- tool: small parallel gripper (fixed), about 0.3 kg -->
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000252" ixy="0" ixz="0" iyy="0.0004165" iyz="0" izz="0.0002685"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.06"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <visual>
      <origin xyz="0.03 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.04"/></geometry>
      <material name="silver"/>
    </visual>
    <visual>
      <origin xyz="-0.03 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.01 0.02 0.04"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.06"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.90" upper="2.90" effort="90" velocity="2"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.00" upper="2.00" effort="90" velocity="2"/>
    <dynamics damping="0.5" friction="0.3"/>
  </joint>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.90" upper="2.90" effort="50" velocity="2.3"/>
    <dynamics damping="0.3" friction="0.2"/>
  </joint>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.22" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.80" upper="0.20" effort="50" velocity="2.3"/>
    <dynamics damping="0.3" friction="0.2"/>
  </joint>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.90" upper="2.90" effort="25" velocity="2.6"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.00" upper="2.00" effort="25" velocity="2.6"/>
    <dynamics damping="0.1" friction="0.1"/>
  </joint>

  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="12" velocity="3"/>
    <dynamics damping="0.05" friction="0.05"/>
  </joint>

  <joint name="flange_joint" type="fixed">
    <parent link="link7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>

  <joint name="tool_joint" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0 0 0.01" rpy="0 0 -0.7853981633974483"/>
  </joint>

</robot>
