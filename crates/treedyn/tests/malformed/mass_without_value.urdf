<!-- error: mass_without_value.urdf:4: link 'a': mass has no 'value' -->
<robot name="r">
  <link name="a"><inertial>
    <mass kg="1"/></inertial></link>
</robot>
