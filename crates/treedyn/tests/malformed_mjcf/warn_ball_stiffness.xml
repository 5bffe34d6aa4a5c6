<!-- warning: stiffness of a ball joint not applied -->
<!-- line: 4 -->
<mujoco><worldbody>
<body name="b"><joint name="shoulder" type="ball" stiffness="2"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
