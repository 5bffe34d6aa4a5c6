<!-- error: undeclared_prefix.urdf:4: malformed XML: an unknown namespace prefix 'xacro' -->
<robot name="r">
  <link name="a"/>
  <xacro:property name="pi" value="3.14159"/>
</robot>
