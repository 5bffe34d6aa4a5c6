<mujoco model="seed">
  <compiler angle="radian" eulerseq="zyx" inertiafromgeom="true" boundmass="0.01" balanceinertia="true"/>
  <option gravity="0 0 -9.81"><flag gravity="enable"/></option>
  <default>
    <joint damping="0.1" armature="0.01"/>
    <default class="limb"><joint range="-1 1" limited="true"/><geom type="capsule" size="0.02" density="500"/></default>
  </default>
  <worldbody>
    <frame pos="0 0 1" euler="0 0 0.5">
      <body name="base" childclass="limb">
        <joint name="slide" type="slide" axis="1 0 0" ref="0.1"/>
        <joint name="turn" axis="0 0 1" pos="0.1 0 0"/>
        <geom type="box" size="0.1 0.05 0.02" shellinertia="true"/>
        <replicate count="3" euler="0 0 2.0944" sep="-">
          <body name="leg" pos="0.1 0 0" xyaxes="0 1 0 -1 0 0">
            <joint name="hip" axis="0 1 0" stiffness="3" springref="0.2"/>
            <geom fromto="0 0 0 0.2 0 -0.2"/>
            <site name="foot" pos="0.2 0 -0.2" zaxis="1 0 -1"/>
          </body>
        </replicate>
      </body>
    </frame>
    <body name="loose" pos="1 0 0.5" axisangle="1 1 0 0.3">
      <freejoint/>
      <inertial pos="0 0 0.01" mass="2" fullinertia="0.1 0.2 0.25 0.01 0 0"/>
      <geom type="ellipsoid" size="0.1 0.2 0.3"/>
    </body>
  </worldbody>
  <equality><joint joint1="hip-0" joint2="hip-1"/></equality>
  <actuator><motor joint="turn" gear="5" armature="0.001"/></actuator>
</mujoco>
