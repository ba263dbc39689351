<!--
  The simple_arm robot of the ROS lesson: a fixed cylindrical base, two box links and a camera.
  Dimensions, masses and joint frames follow the lesson's URDF (simple_arm.urdf.xacro), colours its
  Gazebo materials (simple_arm.gazebo.xacro: base_link and link_2 Gazebo/White, link_1
  Gazebo/Orange, camera_link Gazebo/Grey). Both joints are continuous (no hard stops); the safe
  zone is the arm_mover's business.

  Actuation: per joint a position servo (ctrl = commanded angle [rad]) plus a velocity servo
  (ctrl = commanded velocity [rad/s]) acting as velocity feed-forward, with gravity compensation
  routed through the actuators, all within the lesson's 30 N·m effort limit.
-->
<mujoco model="simple_arm">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="simple_arm">
      <joint type="hinge" armature="0.005" damping="0.05" actuatorfrcrange="-30 30" actuatorgravcomp="true"/>
      <geom type="box" material="white"/>
      <default class="position_servo">
        <position kp="1000"/>
      </default>
      <default class="velocity_servo">
        <velocity kv="60"/>
      </default>
    </default>
  </default>

  <asset>
    <!-- Gazebo's materials (media/materials/scripts/gazebo.material): colour, specular, shininess
         128 (MuJoCo's shininess 1). MuJoCo has one colour per material for ambient and diffuse;
         Gazebo/White and Gazebo/Orange use the same for both. -->
    <material name="white" rgba="1 1 1 1" specular="0.1" shininess="1"/>
    <material name="orange" rgba="1 0.5088 0.0468 1" specular="0.5" shininess="1"/>
    <material name="grey" rgba="0.7 0.7 0.7 1" specular="0.01" shininess="0.01"/>
  </asset>

  <worldbody>
    <body name="base_link" childclass="simple_arm">
      <geom name="base" type="cylinder" size="0.3 0.1" pos="0 0 0.1" mass="50" material="white"/>
      <body name="link_1" pos="0 0 0.2" gravcomp="1">
        <joint name="joint_1" axis="0 0 1"/>
        <geom name="link_1" size="0.1 0.1 0.5" pos="0 0 0.5" mass="10" material="orange"/>
        <body name="link_2" pos="0 0.2 0.9" gravcomp="1">
          <joint name="joint_2" axis="0 1 0"/>
          <geom name="link_2" size="0.1 0.1 0.375" pos="0 0 0.375" mass="1" material="white"/>
          <!-- camera_link's 0.05 m sphere (its 1e-5 kg left out). Group 3 is hidden by default, so
               the camera inside it never sees it; visual only, like the numbered boxes. -->
          <geom name="camera_link" type="sphere" size="0.05" pos="0 0 0.75" mass="0" material="grey"
                group="3" contype="0" conaffinity="0"/>
          <!-- Looks along link_2 (+z of link_2); image up is -x of link_2. -->
          <camera name="rgb_camera" pos="0 0 0.75" xyaxes="0 -1 0 -1 0 0" fovy="64.55"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="joint_1_position" joint="joint_1" class="position_servo"/>
    <position name="joint_2_position" joint="joint_2" class="position_servo"/>
    <velocity name="joint_1_velocity" joint="joint_1" class="velocity_servo"/>
    <velocity name="joint_2_velocity" joint="joint_2" class="velocity_servo"/>
  </actuator>

  <sensor>
    <jointactuatorfrc name="joint_1_effort" joint="joint_1"/>
    <jointactuatorfrc name="joint_2_effort" joint="joint_2"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0" ctrl="0 0 0 0"/>
  </keyframe>
</mujoco>
