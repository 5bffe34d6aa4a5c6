<!-- error: placement_overflow.urdf:7: joint 'f2': origin places link 'c' at a non-finite position in body 'a' (the chain of fixed-joint origins overflows) -->
<robot name="r">
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"/>
  <link name="c"/>
  <joint name="f1" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1.7e308 0 0"/></joint>
  <joint name="f2" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1.7e308 0 0"/></joint>
</robot>
