<!-- error: joint name 'j' is used twice -->
<!-- line: 5 -->
<mujoco><worldbody>
<body><joint name="j"/><geom size="0.1"/></body>
<body><joint name="j"/><geom size="0.1"/></body>
</worldbody></mujoco>
