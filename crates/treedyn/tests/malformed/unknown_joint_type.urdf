<!-- error: unknown_joint_type.urdf:5: joint 'shoulder': unknown joint type 'ball' (expected revolute, continuous, prismatic, fixed, floating, planar or spherical) -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="ball"><parent link="a"/><child link="b"/></joint>
</robot>
