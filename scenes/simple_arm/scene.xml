<!--
  The simple_arm world of the ROS lesson: the arm under a uniform grey sky (rgb 0.7 0.7 0.7), a
  ground plane, a sun, and the three numbered boards "1", "2", "3" that the camera sees at
  q = (1.57, 1.57). The boards are visual only: they never collide with anything.
-->
<mujoco model="simple_arm scene">
  <include file="simple_arm.xml"/>

  <statistic center="0 1 1" extent="4"/>

  <visual>
    <!-- Fast on a CPU renderer: no shadow map, no multisampling; room for a 1280x960 camera. -->
    <global offwidth="1280" offheight="960" azimuth="-120" elevation="-20"/>
    <quality shadowsize="0" offsamples="0"/>
    <rgba haze="0.7 0.7 0.7 1"/>
  </visual>

  <default>
    <default class="number">
      <geom type="box" contype="0" conaffinity="0" group="1" mass="0"/>
      <default class="board">
        <geom size="0.3 0.02 0.4" rgba="0.95 0.95 0.95 1"/>
      </default>
      <default class="stroke_h">
        <geom size="0.18 0.02 0.035" rgba="0.05 0.05 0.05 1"/>
      </default>
      <default class="stroke_v">
        <geom size="0.035 0.02 0.16" rgba="0.05 0.05 0.05 1"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="flat" rgb1="0.7 0.7 0.7" rgb2="0.7 0.7 0.7" width="16" height="16"/>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.35 0.4 0.35" rgb2="0.3 0.35 0.3" width="300" height="300"/>
    <material name="ground" texture="ground" texrepeat="8 8" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" type="directional" pos="0 0 10" dir="0.3 0.5 -1" castshadow="false" diffuse="0.8 0.8 0.8"/>
    <geom name="ground" type="plane" size="20 20 0.1" material="ground"/>
    <body name="number_1" pos="-1 3.34 1.115">
      <geom name="board_1" class="board"/>
      <geom name="digit_1_b" class="stroke_v" pos="0.15 -0.04 0.125"/>
      <geom name="digit_1_c" class="stroke_v" pos="0.15 -0.04 -0.125"/>
    </body>
    <body name="number_2" pos="0 3.34 1.115">
      <geom name="board_2" class="board"/>
      <geom name="digit_2_a" class="stroke_h" pos="0 -0.04 0.25"/>
      <geom name="digit_2_b" class="stroke_v" pos="0.15 -0.04 0.125"/>
      <geom name="digit_2_g" class="stroke_h" pos="0 -0.04 0"/>
      <geom name="digit_2_e" class="stroke_v" pos="-0.15 -0.04 -0.125"/>
      <geom name="digit_2_d" class="stroke_h" pos="0 -0.04 -0.25"/>
    </body>
    <body name="number_3" pos="1 3.34 1.115">
      <geom name="board_3" class="board"/>
      <geom name="digit_3_a" class="stroke_h" pos="0 -0.04 0.25"/>
      <geom name="digit_3_b" class="stroke_v" pos="0.15 -0.04 0.125"/>
      <geom name="digit_3_g" class="stroke_h" pos="0 -0.04 0"/>
      <geom name="digit_3_c" class="stroke_v" pos="0.15 -0.04 -0.125"/>
      <geom name="digit_3_d" class="stroke_h" pos="0 -0.04 -0.25"/>
    </body>
  </worldbody>
</mujoco>
