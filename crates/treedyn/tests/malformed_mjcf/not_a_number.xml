<!-- error: pos 'x' is not a number -->
<!-- line: 4 -->
<mujoco><worldbody>
<body pos="0 x 1"><joint/><geom size="0.1"/></body>
</worldbody></mujoco>
