<!-- error: joint1 'a' is part of a cycle of mimic joints ('a' mimics 'b' mimics 'a') -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="a" joint2="b"/><joint joint1="b" joint2="a" polycoef="0 0.5 0 0 0"/></equality>
</mujoco>
