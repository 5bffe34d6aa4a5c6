<!-- error: no_links.urdf: robot 'empty': has no links -->
<robot name="empty">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
</robot>
