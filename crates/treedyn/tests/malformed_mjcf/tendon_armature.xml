<!-- error: tendon armature adds a configuration-dependent term -->
<!-- line: 6 -->
<mujoco><worldbody>
<body><joint name="j"/><geom size="0.1"/></body>
</worldbody>
<tendon><fixed armature="0.1"><joint joint="j" coef="1"/></fixed></tendon>
</mujoco>
