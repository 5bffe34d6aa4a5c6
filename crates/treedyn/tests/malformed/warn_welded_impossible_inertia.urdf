<!-- warning: warn_welded_impossible_inertia.urdf:4: link 'base': inertia tensor violates the triangle inequality -->
<!-- warning: accepted because body 'base', which it is part of, has a physically valid inertia -->
<robot name="r">
  <link name="base"><inertial><mass value="1e-6"/><inertia ixx="1e-6" ixy="1e-6" ixz="1e-6" iyy="1e-6" iyz="1e-6" izz="1e-6"/></inertial></link>
  <link name="trunk"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="base"/><child link="trunk"/></joint>
</robot>
