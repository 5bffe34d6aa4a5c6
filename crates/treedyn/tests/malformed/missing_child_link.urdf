<!-- error: missing_child_link.urdf:6: joint 'elbow': child link 'forearm' does not exist -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="elbow" type="continuous"><parent link="a"/>
    <child link="forearm"/></joint>
</robot>
