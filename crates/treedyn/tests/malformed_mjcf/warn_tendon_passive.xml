<!-- warning: tendon stiffness ignored -->
<!-- warning: not loaded, as they do not change the mass matrix or the bias forces: 1 tendon -->
<!-- line: 7 -->
<mujoco><worldbody>
<body><joint name="j"/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody>
<tendon><fixed stiffness="3"><joint joint="j" coef="1"/></fixed></tendon>
</mujoco>
