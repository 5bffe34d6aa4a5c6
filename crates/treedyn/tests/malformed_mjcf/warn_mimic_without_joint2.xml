<!-- warning: fixes joint 'b': loaded as independent joints (without joint2: not a coupling of two joints), the constraint is ignored -->
<!-- line: 8 -->
<!-- options: mimic -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1" contype="0" conaffinity="0"/></body>
<body><joint name="b"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<equality><joint joint1="b" polycoef="0.3 0 0 0 0"/></equality>
</mujoco>
