<!-- A hand-written 7-joint arm in Menagerie's style: <general> servos with an affine bias, joint
     ranges, and a home keyframe; a velocity limit on nothing (the documented defaults apply). -->
<mujoco model="seven_joint">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <default class="arm">
      <joint type="hinge" armature="0.1" damping="1" range="-2.9 2.9"/>
      <general gaintype="fixed" biastype="affine" gainprm="1500" biasprm="0 -1500 -150" forcerange="-200 200"/>
      <geom type="capsule" size="0.04"/>
    </default>
  </default>
  <worldbody>
    <body name="link0" childclass="arm">
      <geom type="cylinder" size="0.08 0.05" mass="4" contype="0" conaffinity="0"/>
      <body name="link1" pos="0 0 0.05"><joint name="j1" axis="0 0 1"/><geom fromto="0 0 0 0 0 0.3" mass="3"/>
      <body name="link2" pos="0 0 0.3"><joint name="j2" axis="0 1 0"/><geom fromto="0 0 0 0 0 0.3" mass="3"/>
      <body name="link3" pos="0 0 0.3"><joint name="j3" axis="0 0 1"/><geom fromto="0 0 0 0 0 0.25" mass="2"/>
      <body name="link4" pos="0 0 0.25"><joint name="j4" axis="0 1 0" range="-3.0 0.1"/><geom fromto="0 0 0 0 0 0.25" mass="2"/>
      <body name="link5" pos="0 0 0.25"><joint name="j5" axis="0 0 1"/><geom fromto="0 0 0 0 0 0.2" mass="1"/>
      <body name="link6" pos="0 0 0.2"><joint name="j6" axis="0 1 0"/><geom fromto="0 0 0 0 0 0.1" mass="1"/>
      <body name="link7" pos="0 0 0.1"><joint name="j7" axis="0 0 1"/><geom fromto="0 0 0 0 0 0.05" mass="0.5"/>
      </body></body></body></body></body></body></body>
    </body>
  </worldbody>
  <actuator>
    <general class="arm" name="a1" joint="j1"/>
    <general class="arm" name="a2" joint="j2"/>
    <general class="arm" name="a3" joint="j3"/>
    <general class="arm" name="a4" joint="j4"/>
    <general class="arm" name="a5" joint="j5" gainprm="500" biasprm="0 -500 -50"/>
    <general class="arm" name="a6" joint="j6" gainprm="500" biasprm="0 -500 -50"/>
    <general class="arm" name="a7" joint="j7" gainprm="500" biasprm="0 -500 -50"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 -0.5 0 -2.0 0 1.5 0.7" ctrl="0 -0.5 0 -2.0 0 1.5 0.7"/>
  </keyframe>
</mujoco>
