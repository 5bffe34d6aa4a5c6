<!-- warning: joint1 'b': its position limits [0, 0.5] allow no position of joint 'a' within [0, 0.5] (b = 1 · a + 1): only the limits of 'a' are kept -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><compiler angle="radian"/><worldbody>
<body><joint name="a" range="0 0.5"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b" range="0 0.5"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" joint2="a" polycoef="1 1 0 0 0"/></equality>
</mujoco>
