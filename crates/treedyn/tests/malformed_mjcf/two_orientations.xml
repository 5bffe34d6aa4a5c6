<!-- error: has several orientations (quat, euler) -->
<!-- line: 4 -->
<mujoco><worldbody>
<body quat="1 0 0 0" euler="0 0 1"><joint/><geom size="0.1"/></body>
</worldbody></mujoco>
