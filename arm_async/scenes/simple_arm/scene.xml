<!--
  The simple_arm world of the ROS lesson, after its Gazebo world file (worlds/willow_garage.world of
  udacity/simple_arm): a uniform grey sky (background 0.7 0.7 0.7), ambient light 0.4, the sun
  (directional, diffuse 0.8, specular 0.2, direction -0.5 0.1 -0.9, casting shadows), gravity
  9.8 m/s^2, and the three numbered boxes "1", "2", "3": 0.4 m cubes (number.dae at scale 0.5)
  posed as the world file's saved state, each with its digit on the face the camera sees at
  q = (1.57, 1.57). The boxes are visual only: they never collide with anything.
  Not modelled: the Willow Garage building around the arm (a checker ground plane stands in).
-->
<mujoco model="simple_arm scene">
  <include file="simple_arm.xml"/>

  <option gravity="0 0 -9.8"/>

  <!-- extent sets the length unit of <map>: the camera's clip planes 0.02 m and 300 m (the
       rgb_camera's <clip>) are znear = 0.02 / 4 and zfar = 300 / 4. -->
  <statistic center="0 1 1" extent="4"/>

  <visual>
    <!-- Gazebo's scene ambient 0.4 is a global term, lit from no direction: the headlight's
         ambient. Gazebo has no light attached to the camera, so the headlight's diffuse and
         specular are off. -->
    <headlight ambient="0.4 0.4 0.4" diffuse="0 0 0" specular="0 0 0"/>
    <map znear="0.005" zfar="75"/>
    <!-- Fast on a CPU renderer: no shadow map (CameraConfig(shadows=True) sizes one), no
         multisampling; room for a 1280x960 camera. -->
    <global offwidth="1280" offheight="960" azimuth="-120" elevation="-20"/>
    <quality shadowsize="0" offsamples="0"/>
    <rgba haze="0.7 0.7 0.7 1"/>
  </visual>

  <default>
    <default class="number">
      <geom type="box" contype="0" conaffinity="0" group="1" mass="0"/>
      <!-- The numbers' material: a white box, the digit printed in black. -->
      <default class="box">
        <geom size="0.2 0.2 0.2" rgba="1 1 1 1"/>
      </default>
      <!-- Seven-segment strokes printed on the box's -y face (the face the camera sees). -->
      <default class="stroke_h">
        <geom size="0.1 0.002 0.025" rgba="0.02 0.02 0.02 1"/>
      </default>
      <default class="stroke_v">
        <geom size="0.025 0.002 0.09" rgba="0.02 0.02 0.02 1"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="flat" rgb1="0.7 0.7 0.7" rgb2="0.7 0.7 0.7" width="16" height="16"/>
    <texture name="ground" type="2d" builtin="checker" rgb1="0.35 0.4 0.35" rgb2="0.3 0.35 0.3" width="300" height="300"/>
    <material name="ground" texture="ground" texrepeat="8 8" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" type="directional" pos="0 0 10" dir="-0.5 0.1 -0.9" castshadow="true"
           diffuse="0.8 0.8 0.8" specular="0.2 0.2 0.2"/>
    <geom name="ground" type="plane" size="20 20 0.1" material="ground"/>
    <body name="number_1" pos="-1 3.34 1.115" childclass="number">
      <geom name="box_1" class="box"/>
      <geom name="digit_1_b" class="stroke_v" pos="0 -0.202 0.075"/>
      <geom name="digit_1_c" class="stroke_v" pos="0 -0.202 -0.075"/>
    </body>
    <body name="number_2" pos="0 3.34 1.11504" childclass="number">
      <geom name="box_2" class="box"/>
      <geom name="digit_2_a" class="stroke_h" pos="0 -0.202 0.15"/>
      <geom name="digit_2_b" class="stroke_v" pos="0.1 -0.202 0.075"/>
      <geom name="digit_2_g" class="stroke_h" pos="0 -0.202 0"/>
      <geom name="digit_2_e" class="stroke_v" pos="-0.1 -0.202 -0.075"/>
      <geom name="digit_2_d" class="stroke_h" pos="0 -0.202 -0.15"/>
    </body>
    <body name="number_3" pos="1 3.34 1.115" childclass="number">
      <geom name="box_3" class="box"/>
      <geom name="digit_3_a" class="stroke_h" pos="0 -0.202 0.15"/>
      <geom name="digit_3_b" class="stroke_v" pos="0.1 -0.202 0.075"/>
      <geom name="digit_3_g" class="stroke_h" pos="0 -0.202 0"/>
      <geom name="digit_3_c" class="stroke_v" pos="0.1 -0.202 -0.075"/>
      <geom name="digit_3_d" class="stroke_h" pos="0 -0.202 -0.15"/>
    </body>
  </worldbody>
</mujoco>
