<!-- error: size[0] of a sphere must be positive -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint/><geom size="-0.1"/></body>
</worldbody></mujoco>
