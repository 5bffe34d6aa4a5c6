<!-- error: overflowing_number.urdf:3: link 'a': mass value '1e400' is not a finite number -->
<robot name="r">
  <link name="a"><inertial><mass value="1e400"/></inertial></link>
</robot>
