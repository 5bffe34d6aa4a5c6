<!-- warning: warn_triangle_inequality.urdf:7: link 'b': inertia tensor violates the triangle inequality: principal moments 1e-1 + 1e-1 < 2.1e-1 (by 4.76 %); loaded as it is, as Pinocchio and urdfdom do -->
<!-- the default accepts a tensor that breaks the triangle inequality but is positive definite,
     as pybullet's mini_cheetah.urdf has (4 %); strict refuses it (triangle_inequality.urdf) -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.21" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
</robot>
