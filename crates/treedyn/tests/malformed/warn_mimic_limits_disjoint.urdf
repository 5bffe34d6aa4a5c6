<!-- warning: warn_mimic_limits_disjoint.urdf:9: joint 'right': its position limits [0, 0.04] allow no position of joint 'left' within [0, 0.04] (right = 1 · left + 0.1): only the limits of 'left' are kept -->
<!-- options: mimic -->
<robot name="gripper">
  <link name="palm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="left"/><limit lower="0" upper="0.04"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="right"/><limit lower="0" upper="0.04"/>
    <mimic joint="left" multiplier="1" offset="0.1"/></joint>
</robot>
