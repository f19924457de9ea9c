<!-- Partially coupled arena: two Cartesian arms hold one bar by friction alone.
     Each arm's hand is a sphere on three slide joints (x, y, z) driven by position servos;
     the bar is a free capsule along y squeezed between the two hands. The only contacts are
     the two explicit hand-bar pairs (every geom has contype = conaffinity = 0); the floor,
     the arm posts and the target markers are decoration for the renderer.
     timestep and solver settings are overwritten from the arena configuration. -->
<mujoco model="bimanual">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="2" ls_iterations="4" solver="Newton" cone="pyramidal">
    <flag eulerdamp="disable"/>
  </option>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".74 .76 .78"
             width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="6 6"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint damping="30" armature="0.01"/>
    <position kp="1500"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse=".9 .9 .9"/>
    <camera name="overview" pos="0.9 -0.9 0.75" xyaxes="0.707 0.707 0 -0.35 0.35 0.87"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.1" material="grid"/>
    <geom name="target0" type="cylinder" pos="0.1556 0.1556 0.001" size="0.07 0.001" rgba=".3 .5 .9 .35"/>
    <geom name="target1" type="cylinder" pos="-0.1556 0.1556 0.001" size="0.07 0.001" rgba=".3 .5 .9 .35"/>
    <geom name="target2" type="cylinder" pos="-0.1556 -0.1556 0.001" size="0.07 0.001" rgba=".3 .5 .9 .35"/>
    <geom name="target3" type="cylinder" pos="0.1556 -0.1556 0.001" size="0.07 0.001" rgba=".3 .5 .9 .35"/>
    <body name="goal" mocap="true" pos="0.1556 0.1556 0.16">
      <geom name="goal" type="sphere" size="0.012" rgba=".95 .75 .1 .8"/>
    </body>
    <body name="bar" pos="0 0 0.06">
      <freejoint name="bar"/>
      <geom name="bar" type="cylinder" size="0.025 0.275" euler="1.5708 0 0" mass="0.4"
            rgba=".85 .55 .2 1"/>
    </body>
    <body name="hand_l" pos="0 -0.305 0.06" gravcomp="1">
      <joint name="hand_l_x" type="slide" axis="1 0 0"/>
      <joint name="hand_l_y" type="slide" axis="0 1 0"/>
      <joint name="hand_l_z" type="slide" axis="0 0 1"/>
      <geom name="hand_l" type="sphere" size="0.03" mass="0.3" rgba=".25 .35 .8 1"/>
      <geom type="capsule" fromto="0 -0.02 0.02 0 -0.12 0.45" size="0.018" mass="0" rgba=".55 .6 .7 1"/>
    </body>
    <body name="hand_r" pos="0 0.305 0.06" gravcomp="1">
      <joint name="hand_r_x" type="slide" axis="1 0 0"/>
      <joint name="hand_r_y" type="slide" axis="0 1 0"/>
      <joint name="hand_r_z" type="slide" axis="0 0 1"/>
      <geom name="hand_r" type="sphere" size="0.03" mass="0.3" rgba=".8 .3 .3 1"/>
      <geom type="capsule" fromto="0 0.02 0.02 0 0.12 0.45" size="0.018" mass="0" rgba=".55 .6 .7 1"/>
    </body>
  </worldbody>
  <contact>
    <pair geom1="hand_l" geom2="bar" condim="3" friction="1.5 1.5" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    <pair geom1="hand_r" geom2="bar" condim="3" friction="1.5 1.5" solref="0.01 1" solimp="0.95 0.99 0.001"/>
  </contact>
  <actuator>
    <position name="hand_l_x" joint="hand_l_x"/>
    <position name="hand_l_y" joint="hand_l_y"/>
    <position name="hand_l_z" joint="hand_l_z"/>
    <position name="hand_r_x" joint="hand_r_x"/>
    <position name="hand_r_y" joint="hand_r_y"/>
    <position name="hand_r_z" joint="hand_r_z"/>
  </actuator>
</mujoco>
