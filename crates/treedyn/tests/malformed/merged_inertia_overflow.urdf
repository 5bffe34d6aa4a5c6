<!-- error: merged_inertia_overflow.urdf:4: body 'b': merged inertia overflows -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1.5e308"/></inertial></link>
  <link name="c"><inertial><mass value="1.5e308"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
  <joint name="weld" type="fixed"><parent link="b"/><child link="c"/></joint>
</robot>
