<!-- warning: warn_spherical_axis.urdf:5: joint 'hip' (spherical): <axis> ignored: a ball joint turns about every axis and has no position limits -->
<robot name="r">
  <link name="pelvis"><inertial><mass value="4"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="thigh"><inertial><origin xyz="0 0 -0.2"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hip" type="spherical"><parent link="pelvis"/><child link="thigh"/><axis xyz="0 0 0"/>
    <limit effort="100" velocity="8"/></joint>
</robot>
