<!-- error: mimic_cycle.urdf:9: joint 'b': is part of a cycle of mimic joints ('b' mimics 'c' mimics 'b'): one joint of a coupling must be independent -->
<!-- options: mimic -->
<robot name="r">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="a" type="continuous"><parent link="base"/><child link="l1"/></joint>
  <joint name="b" type="continuous"><parent link="base"/><child link="l2"/><mimic joint="c" multiplier="2"/></joint>
  <joint name="c" type="continuous"><parent link="base"/><child link="l3"/><mimic joint="b" multiplier="0.5"/></joint>
</robot>
