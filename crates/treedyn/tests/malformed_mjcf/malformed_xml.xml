<!-- error: malformed XML -->
<!-- line: 4 -->
<mujoco><worldbody>
<body></worldbody></mujoco>
