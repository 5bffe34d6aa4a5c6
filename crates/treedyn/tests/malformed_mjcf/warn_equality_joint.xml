<!-- warning: loaded as independent joints -->
<!-- line: 7 -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="a" joint2="b" polycoef="0 2 0 0 0"/></equality>
</mujoco>
