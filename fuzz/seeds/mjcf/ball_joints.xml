<!-- ball joints in MJCF: a free torso with a ball neck and two arms whose shoulders are balls
     (one behind a hinge in the parent body, one with pos), an elbow hinge after a ball, and a
     fixed-base ball pendulum as a second tree; checked against MuJoCo by tests/test_mjcf.py -->
<mujoco model="ball_joints">
  <compiler angle="degree"/>
  <default>
    <joint armature="0.01" damping="0.1"/>
    <geom type="capsule" size="0.04" contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 1.2">
      <freejoint name="root"/>
      <geom type="box" size="0.1 0.15 0.25"/>
      <body name="head" pos="0 0 0.3">
        <joint name="neck" type="ball" pos="0 0 -0.05"/>
        <geom type="sphere" size="0.09" pos="0 0 0.05"/>
      </body>
      <body name="left_upper_arm" pos="0 0.2 0.2" euler="10 0 20">
        <joint name="left_shoulder" type="ball"/>
        <geom fromto="0 0 0 0 0 -0.3"/>
        <body name="left_lower_arm" pos="0 0 -0.3">
          <joint name="left_elbow" axis="0 1 0" ref="15"/>
          <geom fromto="0 0 0 0.02 0 -0.25" size="0.03"/>
          <site name="left_hand" pos="0.02 0 -0.25"/>
        </body>
      </body>
      <body name="right_upper_arm" pos="0 -0.2 0.2" quat="0.9 0.1 0 0.2">
        <joint name="right_shoulder" type="ball" pos="0 0 0.02"/>
        <geom fromto="0 0 0 0 0 -0.3"/>
      </body>
    </body>
    <body name="bob" pos="1 0 2">
      <joint name="pivot" type="ball"/>
      <geom type="sphere" size="0.05" pos="0.3 0.1 -0.6"/>
      <geom fromto="0 0 0 0.3 0.1 -0.6" size="0.01"/>
    </body>
  </worldbody>
</mujoco>
