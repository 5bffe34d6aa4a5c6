<!-- warning: range of a ball joint (a cone limit) not loaded -->
<!-- line: 4 -->
<mujoco><compiler autolimits="true"/><worldbody>
<body name="b"><joint name="shoulder" type="ball" range="0 60"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
