<!-- warning: stiffness of a free joint not applied -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint type="free" stiffness="1"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
