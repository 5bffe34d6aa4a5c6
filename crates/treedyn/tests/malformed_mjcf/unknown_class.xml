<!-- error: class 'leg' is not a default class -->
<!-- line: 4 -->
<mujoco><worldbody>
<body><joint class="leg"/><geom size="0.1"/></body>
</worldbody></mujoco>
