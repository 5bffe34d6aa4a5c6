


<?xml version="1.0"?>
<!-- warning: warn_declaration_after_blank_lines.urdf:4: the XML declaration comes after blank lines -->
<!-- as pybullet's biped2d_pybullet.urdf starts; urdfdom reads past it -->
<robot name="r">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
</robot>
