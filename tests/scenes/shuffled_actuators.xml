<!-- The three-joint arm with its actuators declared in another order than its joints: the joints
     (and so qpos) go yaw, pitch, extend; the servos go extend, yaw, pitch. The arm's joints are
     its servos' joints in actuator order, so every tuple the arm takes and gives is
     (extend, yaw, pitch). Each joint has its own range, so a value sent to the wrong joint shows.
     implicitfast: under Euler the yaw servo (kv=40) chatters at its force limit once pitch <= -1 rad
     (tests/scenes/three_joint.xml does). -->
<mujoco model="shuffled_actuators">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="2 2 0.1"/>
    <body name="base" pos="0 0 0.1">
      <geom type="cylinder" size="0.1 0.05" mass="5" contype="0" conaffinity="0"/>
      <body name="l1" pos="0 0 0.05">
        <joint name="yaw" type="hinge" axis="0 0 1" range="-2.5 2.5" damping="0.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.04" mass="2"/>
        <body name="l2" pos="0 0 0.4">
          <joint name="pitch" type="hinge" axis="0 1 0" range="-1.2 0.9" damping="0.5"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
          <body name="l3" pos="0.3 0 0">
            <joint name="extend" type="slide" axis="1 0 0" range="-0.05 0.15" damping="1"/>
            <geom type="box" size="0.05 0.02 0.02" mass="0.3"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="extend_servo" joint="extend" kp="2000" kv="100" forcerange="-200 200"/>
    <position name="yaw_servo" joint="yaw" kp="400" kv="40" forcerange="-100 100"/>
    <position name="pitch_servo" joint="pitch" kp="400" kv="40" forcerange="-100 100"/>
  </actuator>
</mujoco>
