<!-- error: unknown attribute 'axsi' of <joint> -->
<!-- line: 4 -->
<mujoco><worldbody><body>
<joint axsi="0 1 0"/><geom size="0.1"/>
</body></worldbody></mujoco>
