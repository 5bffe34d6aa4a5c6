<!-- warning: springdamper ignored -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint springdamper="0.1 1"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
