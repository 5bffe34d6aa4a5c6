<!-- warning: warn_stray_dot.urdf:7: joint 'j': limit lower '-1.57.' read as -1.57 (a stray '.' at its end) -->
<!-- as pybullet's biped2d_pybullet.urdf writes it; a number with anything else after it is refused (limit_not_a_number.urdf: '-90deg'), and strict refuses this one (stray_dot.urdf) -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-1.57." upper="1.57" effort="1" velocity="1"/></joint>
</robot>
