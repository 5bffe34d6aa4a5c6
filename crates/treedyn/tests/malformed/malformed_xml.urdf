<!-- error: malformed_xml.urdf:4: malformed XML -->
<robot name="r">
  <link name="a">
</robot>
