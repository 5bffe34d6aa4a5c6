<?xml version="1.0"?>
<!--
  floating_body: one free rigid box, no joints.  Load with floating_base=True
  (nq = 7 with a unit quaternion, nv = 6); fixed-base it has nq = nv = 0.
    link "body": solid box 0.4 x 0.2 x 0.1 m (x, y, z), m = 2.0 kg,
    COM at (0.01, -0.02, 0.03) in the body frame, box axes aligned with it.
    Exact box inertia about the COM, m (b^2 + c^2) / 12 etc.:
      ixx = 2 (0.2^2 + 0.1^2) / 12 = 0.1 / 12  = 0.0083333333333333333
      iyy = 2 (0.4^2 + 0.1^2) / 12 = 0.34 / 12 = 0.028333333333333333
      izz = 2 (0.4^2 + 0.2^2) / 12 = 0.4 / 12  = 0.033333333333333333
  The body frame is deliberately not at the COM so that the spatial inertia
  has the m [c]x coupling terms.  SI units.  Hand-authored for treedyn.
-->
<robot name="floating_body">

  <link name="body">
    <inertial>
      <origin xyz="0.01 -0.02 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0083333333333333333" ixy="0" ixz="0" iyy="0.028333333333333333" iyz="0" izz="0.033333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.01 -0.02 0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.2 0.1"/></geometry>
      <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.01 -0.02 0.03" rpy="0 0 0"/>
      <geometry><box size="0.4 0.2 0.1"/></geometry>
    </collision>
  </link>

</robot>
