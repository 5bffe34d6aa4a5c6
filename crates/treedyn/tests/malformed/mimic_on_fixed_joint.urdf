<!-- error: mimic_on_fixed_joint.urdf:8: joint 'weld': is a fixed joint with a <mimic> of joint 'left' -->
<!-- options: mimic -->
<robot name="gripper">
  <link name="palm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="left"/><limit lower="0" upper="0.04"/></joint>
  <joint name="weld" type="fixed"><parent link="palm"/><child link="right"/><mimic joint="left"/></joint>
</robot>
