<!-- warning: gravcomp 1 ignored -->
<!-- line: 4 -->
<mujoco><worldbody>
<body gravcomp="1"><joint/><geom size="0.1" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>
