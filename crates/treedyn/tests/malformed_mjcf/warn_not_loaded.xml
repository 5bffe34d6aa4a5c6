<!-- warning: not loaded, as they do not change the mass matrix or the bias forces: 1 actuator -->
<!-- line: 0 -->
<mujoco><worldbody>
<body><joint name="a"/><geom size="0.1"/></body>
</worldbody>
<actuator><motor joint="a"/></actuator>
</mujoco>
