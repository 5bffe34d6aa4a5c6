<!-- warning: damping has non-linear terms -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint damping="1 0.5"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
