<!-- error: limit_not_a_number.urdf:6: joint 'knee': limit lower '-90deg' is not a number -->
<robot name="r">
  <link name="thigh"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="shin"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="knee" type="revolute"><parent link="thigh"/><child link="shin"/>
    <limit lower="-90deg" upper="1.57" effort="30" velocity="3"/></joint>
</robot>
