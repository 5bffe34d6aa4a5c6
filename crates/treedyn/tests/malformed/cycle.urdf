<!-- error: cycle.urdf:4: link 'b': is not reachable from the root link: the joints form a cycle -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="bc" type="continuous"><parent link="b"/><child link="c"/></joint>
  <joint name="cb" type="continuous"><parent link="c"/><child link="b"/></joint>
</robot>
