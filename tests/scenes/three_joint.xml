<!-- A hand-written 3-joint arm: two hinges and a slide, MuJoCo <position> servos with damping (no
     velocity servos: the feed-forward goes through the setpoint), no gravity compensation, no
     keyframe (it starts at zeros), and a named camera at the tool. -->
<mujoco model="three_joint">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="2 2 0.1"/>
    <body name="base" pos="0 0 0.1">
      <geom type="cylinder" size="0.1 0.05" mass="5" contype="0" conaffinity="0"/>
      <body name="l1" pos="0 0 0.05">
        <joint name="yaw" type="hinge" axis="0 0 1" range="-2.5 2.5" damping="0.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.04" mass="2"/>
        <body name="l2" pos="0 0 0.4">
          <joint name="pitch" type="hinge" axis="0 1 0" damping="0.5"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
          <body name="l3" pos="0.3 0 0">
            <joint name="extend" type="slide" axis="1 0 0" range="-0.05 0.15" damping="1"/>
            <geom type="box" size="0.05 0.02 0.02" mass="0.3"/>
            <camera name="tool" pos="0.06 0 0" xyaxes="0 1 0 0 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="yaw" joint="yaw" kp="400" kv="40" forcerange="-100 100"/>
    <position name="pitch" joint="pitch" kp="400" kv="40" forcerange="-100 100"/>
    <position name="extend" joint="extend" kp="2000" kv="100" forcerange="-200 200"/>
  </actuator>
</mujoco>
