<!-- error: mimic_spherical_joint.urdf:8: joint 'wrist': is a spherical joint with 3 coordinates: only one-coordinate joints -->
<!-- options: mimic -->
<robot name="arm">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="elbow" type="continuous"><parent link="base"/><child link="a"/></joint>
  <joint name="wrist" type="spherical"><parent link="a"/><child link="b"/><mimic joint="elbow"/></joint>
</robot>
