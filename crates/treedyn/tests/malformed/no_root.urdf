<!-- error: no_root.urdf: robot 'loop': has no root link: every link has a parent, so the joints form a cycle -->
<robot name="loop">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="ab" type="continuous"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="continuous"><parent link="b"/><child link="a"/></joint>
</robot>
