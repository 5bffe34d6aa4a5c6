<!-- error: range 10 -10 is empty -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint range="10 -10" limited="true"/><geom size="0.1"/></body>
</worldbody></mujoco>
