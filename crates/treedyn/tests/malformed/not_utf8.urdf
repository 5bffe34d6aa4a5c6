<!-- error: not_utf8.urdf:3: file: is not UTF-8 text (byte 0xe9) -->
<robot name="r">
  <!-- résumé -->
  <link name="a"/>
</robot>
