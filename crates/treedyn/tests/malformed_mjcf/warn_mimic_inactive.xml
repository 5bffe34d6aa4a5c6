<!-- warning: couples joint 'b' to joint 'a' (polycoef 0 2 0 0 0): loaded as independent joints (inactive, active="false"), the constraint is ignored -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" joint2="a" polycoef="0 2 0 0 0" active="false"/></equality>
</mujoco>
