<!-- error: violate the triangle inequality -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 5"/></body>
</worldbody></mujoco>
