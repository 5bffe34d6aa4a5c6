<!-- treedyn's bundled MJCF: a small humanoid tree (free torso, two 3-joint hips, knees, two
     2-joint shoulders, elbows): a free joint and 14 hinges, nq 21 / nv 20, 33.11 kg. Inertia from capsule and sphere geoms
     of density 1000 (MuJoCo's default); angles in degrees; joint damping, armature (the
     actuators' gear² adds to it) and springs; a site at each hand and foot. SI units. -->
<mujoco model="treedyn_humanoid">
  <compiler angle="degree" inertiafromgeom="auto"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.5" armature="0.01" limited="true"/>
    <geom type="capsule" contype="0" conaffinity="0"/>
    <default class="leg">
      <joint range="-120 45" stiffness="2"/>
      <geom size="0.05"/>
    </default>
    <default class="arm">
      <joint range="-90 90"/>
      <geom size="0.035"/>
    </default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 1.1">
      <freejoint name="root"/>
      <geom name="torso" fromto="0 -0.08 0 0 0.08 0" size="0.09"/>
      <geom name="head" type="sphere" pos="0 0 0.22" size="0.1"/>
      <geom name="pelvis" fromto="0 -0.07 -0.3 0 0.07 -0.3" size="0.08"/>
      <body name="left_thigh" pos="0 0.1 -0.35" childclass="leg">
        <joint name="left_hip_x" axis="1 0 0" range="-30 30"/>
        <joint name="left_hip_z" axis="0 0 1" range="-40 40"/>
        <joint name="left_hip_y" axis="0 1 0" pos="0 0 0.02"/>
        <geom name="left_thigh" fromto="0 0 0 0 0.01 -0.4"/>
        <body name="left_shin" pos="0 0.01 -0.43">
          <joint name="left_knee" axis="0 -1 0" range="-160 2" ref="-5"/>
          <geom name="left_shin" fromto="0 0 0 0 0 -0.4" size="0.04"/>
          <site name="left_foot" pos="0 0 -0.45"/>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.1 -0.35" childclass="leg">
        <joint name="right_hip_x" axis="-1 0 0" range="-30 30"/>
        <joint name="right_hip_z" axis="0 0 -1" range="-40 40"/>
        <joint name="right_hip_y" axis="0 1 0" pos="0 0 0.02"/>
        <geom name="right_thigh" fromto="0 0 0 0 -0.01 -0.4"/>
        <body name="right_shin" pos="0 -0.01 -0.43">
          <joint name="right_knee" axis="0 -1 0" range="-160 2" ref="-5"/>
          <geom name="right_shin" fromto="0 0 0 0 0 -0.4" size="0.04"/>
          <site name="right_foot" pos="0 0 -0.45"/>
        </body>
      </body>
      <body name="left_upper_arm" pos="0 0.17 0.06" euler="0 0 10" childclass="arm">
        <joint name="left_shoulder_1" axis="2 1 1"/>
        <joint name="left_shoulder_2" axis="0 -1 1"/>
        <geom name="left_upper_arm" fromto="0 0 0 0.16 0.16 -0.16"/>
        <body name="left_lower_arm" pos="0.18 0.18 -0.18">
          <joint name="left_elbow" axis="0 -1 1" range="-90 50"/>
          <geom name="left_lower_arm" fromto="0.01 0.01 0.01 0.17 0.17 0.17" size="0.031"/>
          <geom name="left_hand" type="sphere" pos="0.18 0.18 0.18" size="0.04"/>
          <site name="left_hand" pos="0.18 0.18 0.18"/>
        </body>
      </body>
      <body name="right_upper_arm" pos="0 -0.17 0.06" euler="0 0 -10" childclass="arm">
        <joint name="right_shoulder_1" axis="2 -1 1"/>
        <joint name="right_shoulder_2" axis="0 1 1"/>
        <geom name="right_upper_arm" fromto="0 0 0 0.16 -0.16 -0.16"/>
        <body name="right_lower_arm" pos="0.18 -0.18 -0.18">
          <joint name="right_elbow" axis="0 -1 -1" range="-90 50"/>
          <geom name="right_lower_arm" fromto="0.01 -0.01 0.01 0.17 -0.17 0.17" size="0.031"/>
          <geom name="right_hand" type="sphere" pos="0.18 -0.18 0.18" size="0.04"/>
          <site name="right_hand" pos="0.18 -0.18 0.18"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="left_knee" gear="40" armature="0.0001"/>
    <motor joint="right_knee" gear="40" armature="0.0001"/>
  </actuator>
</mujoco>
