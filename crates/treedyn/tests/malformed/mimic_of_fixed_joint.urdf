<!-- error: mimic_of_fixed_joint.urdf:8: joint 'right': mimics joint 'weld', a fixed joint -->
<!-- options: mimic -->
<robot name="gripper">
  <link name="palm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="palm"/><child link="left"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="right"/><limit lower="0" upper="0.04"/><mimic joint="weld"/></joint>
</robot>
