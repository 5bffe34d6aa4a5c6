<!-- error: inertia_overflow.urdf:4: link 'b': inertia overflows: mass 1e300 at (1e10, 0e0, 0e0) from the link origin gives a non-finite spatial inertia -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><origin xyz="1e10 0 0"/><mass value="1e300"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
</robot>
