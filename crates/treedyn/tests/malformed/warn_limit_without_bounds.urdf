<!-- warning: warn_limit_without_bounds.urdf:6: joint 'lift' (prismatic): <limit> has no 'lower': taken as 0 (the URDF default), so the position range is [0, 0.5] -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="lift" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit upper="0.5" effort="100" velocity="0.2"/></joint>
</robot>
