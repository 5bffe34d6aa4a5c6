<!-- warning: warn_continuous_with_bounds.urdf:6: joint 'wheel' (continuous): <limit> lower/upper ignored: a continuous joint has no position limits -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wheel" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="5" velocity="20"/></joint>
</robot>
