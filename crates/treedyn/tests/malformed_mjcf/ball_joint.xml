<!-- error: ball joints are not supported yet -->
<!-- line: 4 -->
<mujoco><worldbody><body name="b">
<joint name="shoulder" type="ball"/><geom size="0.1"/>
</body></worldbody></mujoco>
