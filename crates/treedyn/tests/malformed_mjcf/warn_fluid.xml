<!-- warning: density ignored: fluid forces -->
<!-- line: 3 -->
<mujoco><option density="1.2"/><worldbody>
<body><joint/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
