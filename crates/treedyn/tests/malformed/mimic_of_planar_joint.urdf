<!-- error: mimic_of_planar_joint.urdf:8: joint 'elbow': mimics joint 'slider', a planar joint: only a one-coordinate joint -->
<!-- options: mimic -->
<robot name="arm">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slider" type="planar"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="continuous"><parent link="a"/><child link="b"/><mimic joint="slider"/></joint>
</robot>
