<!-- error: a moving body needs mass and inertia of at least 1e-15 -->
<!-- line: 4 -->
<mujoco><worldbody>
<body name="b"><joint/><geom size="0.1" mass="0"/></body>
</worldbody></mujoco>
