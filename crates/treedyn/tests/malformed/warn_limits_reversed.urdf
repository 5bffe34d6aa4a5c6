<!-- warning: warn_limits_reversed.urdf:7: joint 'j' (prismatic): limit lower 1 is above upper -1: read as no position limit, as pybullet does -->
<!-- as pybullet's biped2d_pybullet.urdf writes an unlimited joint; strict refuses it (limits_reversed.urdf) -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
    <limit lower="1" upper="-1" effort="1" velocity="1"/></joint>
</robot>
