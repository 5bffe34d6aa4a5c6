<!-- error: xacro_expression.urdf:6: joint 'knee': origin rpy '${pi/2}' is not a number (an unexpanded xacro expression: run xacro on the file first) -->
<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="thigh"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="shin"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="knee" type="continuous"><parent link="thigh"/><child link="shin"/>
    <origin xyz="0 0 -0.4" rpy="0 0 ${pi/2}"/></joint>
</robot>
