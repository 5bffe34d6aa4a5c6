<!-- error: polycoef '0 1 0.5 0 0' is not linear (c2 = 0.5): only q1 = c0 + c1 q2 is a mimic coupling -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" joint2="a" polycoef="0 1 0.5 0 0"/></equality>
</mujoco>
