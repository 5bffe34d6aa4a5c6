<!-- warning: warn_collision_only_link.urdf:4: link 'bumper' has <collision> geometry but no <inertial>: loaded massless -->
<robot name="r">
  <link name="chassis"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="bumper">
    <visual><geometry><box size="0.1 0.5 0.05"/></geometry></visual>
    <collision><geometry><box size="0.1 0.5 0.05"/></geometry></collision>
  </link>
  <joint name="bumper_mount" type="fixed"><parent link="chassis"/><child link="bumper"/><origin xyz="0.3 0 0"/></joint>
</robot>
