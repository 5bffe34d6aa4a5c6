<!-- error: missing_parent_link.urdf:5: joint 'j': parent link 'upper_arm' does not exist -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="continuous"><parent link="upper_arm"/><child link="b"/></joint>
</robot>
