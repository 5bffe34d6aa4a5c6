<!-- error: joint1 'c' is coupled twice: to joint 'a' and to joint 'b' -->
<!-- line: 10 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="c" type="slide"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="c" joint2="a"/>
<joint joint1="c" joint2="b" polycoef="0 -1 0 0 0"/></equality>
</mujoco>
