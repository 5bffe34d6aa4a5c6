<!-- error: root element is <robot>, expected <mujoco> -->
<!-- line: 3 -->
<robot name="r"><link name="a"/></robot>
