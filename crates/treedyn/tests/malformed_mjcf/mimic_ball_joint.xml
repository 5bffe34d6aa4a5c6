<!-- error: joint1 'b' is a ball joint with 3 coordinates: only one-coordinate joints -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b" type="ball"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" joint2="a"/></equality>
</mujoco>
