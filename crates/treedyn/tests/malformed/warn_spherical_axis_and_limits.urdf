<!-- warning: warn_spherical_axis_and_limits.urdf:5: joint 'neck' (spherical): <axis> and <limit> lower/upper/twist ignored: a ball joint turns about every axis and has no position limits -->
<robot name="r">
  <link name="chest"><inertial><mass value="4"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="neck"><inertial><origin xyz="0 0 0.3"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="neck" type="spherical"><parent link="chest"/><child link="neck"/>
    <limit effort="1000.0" lower="0.2" upper=".8" twist=".3"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/></joint>
</robot>
