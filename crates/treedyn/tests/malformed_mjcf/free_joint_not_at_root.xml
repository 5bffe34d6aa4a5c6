<!-- error: a free joint must be the only joint of a body whose parent is the world -->
<!-- line: 5 -->
<mujoco><worldbody>
<body><joint/><geom size="0.1"/>
<body><freejoint name="f"/><geom size="0.1"/></body></body>
</worldbody></mujoco>
