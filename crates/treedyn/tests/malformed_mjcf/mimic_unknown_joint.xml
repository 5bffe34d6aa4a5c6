<!-- error: joint2 'c' is not a joint of the model -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" joint2="c" polycoef="0 2 0 0 0"/></equality>
</mujoco>
