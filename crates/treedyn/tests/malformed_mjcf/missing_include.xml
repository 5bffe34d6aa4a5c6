<!-- error: included file 'nowhere.xml' not found -->
<!-- line: 4 -->
<mujoco>
<include file="nowhere.xml"/>
</mujoco>
