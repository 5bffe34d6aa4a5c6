<!-- error: axis 0 0 0 is (nearly) zero -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint axis="0 0 0"/><geom size="0.1"/></body>
</worldbody></mujoco>
