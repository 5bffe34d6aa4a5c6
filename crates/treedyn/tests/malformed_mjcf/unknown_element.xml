<!-- error: unknown element <bodyy> in a body -->
<!-- line: 4 -->
<mujoco><worldbody>
<bodyy/>
</worldbody></mujoco>
