<!-- Uncoupled arena with a balanced context (uav_ugv_balanced): the uncoupled arena's scene
     (uav_ugv.xml, unchanged) plus one decoration, the UGV's compass mark, a mocap body the
     arena places on the start pad along the episode's heading (the context).
     Uncoupled arena: an aerial observer (UAV) and a ground vehicle (UGV) that never touch.
     Both bodies ride on slide joints driven by velocity servos; contacts and gravity are
     disabled (the UAV is an idealised hovering platform), so the scene has no constraint rows
     at all. Geoms other than the bodies are decoration for the renderer (contype 0).
     timestep and solver settings are overwritten from the arena configuration. -->
<mujoco model="uav_ugv_balanced">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" gravity="0 0 0" iterations="1" ls_iterations="1">
    <flag contact="disable" constraint="disable"/>
  </option>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86" rgb2=".74 .76 .78"
             width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" diffuse=".9 .9 .9"/>
    <camera name="overview" pos="0 -5.2 5.0" xyaxes="1 0 0 0 0.69 0.72"/>
    <geom name="floor" type="plane" size="4 4 0.1" material="grid"/>
    <!-- the four sector centres on the 1.9 m ring (decoration) -->
    <geom name="sector0" type="cylinder" pos="1.3435 1.3435 0.001" size="0.45 0.001" rgba=".3 .5 .9 .25"/>
    <geom name="sector1" type="cylinder" pos="-1.3435 1.3435 0.001" size="0.45 0.001" rgba=".3 .5 .9 .25"/>
    <geom name="sector2" type="cylinder" pos="-1.3435 -1.3435 0.001" size="0.45 0.001" rgba=".3 .5 .9 .25"/>
    <geom name="sector3" type="cylinder" pos="1.3435 -1.3435 0.001" size="0.45 0.001" rgba=".3 .5 .9 .25"/>
    <body name="goal" mocap="true" pos="1.3435 1.3435 0">
      <geom name="goal" type="cylinder" size="0.35 0.003" rgba=".95 .75 .1 .6"/>
    </body>
    <!-- the UGV's heading this episode: a mark on the start pad, placed by the arena at
         heading_mark metres from the origin along the heading (decoration, mocap 1) -->
    <body name="heading" mocap="true" pos="0.5 0 0.004">
      <geom name="heading" type="cylinder" size="0.09 0.003" rgba=".9 .1 .5 .9"/>
    </body>
    <body name="ugv" pos="0 0 0.12">
      <joint name="ugv_x" type="slide" axis="1 0 0"/>
      <joint name="ugv_y" type="slide" axis="0 1 0"/>
      <geom name="ugv_chassis" type="box" size="0.22 0.15 0.06" mass="2" rgba=".2 .6 .3 1"/>
      <geom type="cylinder" pos="0.15 0.17 -0.05" euler="1.5708 0 0" size="0.07 0.025" rgba=".1 .1 .1 1" mass="0"/>
      <geom type="cylinder" pos="-0.15 0.17 -0.05" euler="1.5708 0 0" size="0.07 0.025" rgba=".1 .1 .1 1" mass="0"/>
      <geom type="cylinder" pos="0.15 -0.17 -0.05" euler="1.5708 0 0" size="0.07 0.025" rgba=".1 .1 .1 1" mass="0"/>
      <geom type="cylinder" pos="-0.15 -0.17 -0.05" euler="1.5708 0 0" size="0.07 0.025" rgba=".1 .1 .1 1" mass="0"/>
      <!-- sensing radius (decoration) -->
      <geom name="ugv_sense" type="cylinder" pos="0 0 -0.115" size="0.7 0.002" rgba=".2 .6 .3 .15" mass="0"/>
    </body>
    <body name="uav" pos="0 0 1.5">
      <joint name="uav_x" type="slide" axis="1 0 0"/>
      <joint name="uav_y" type="slide" axis="0 1 0"/>
      <joint name="uav_z" type="slide" axis="0 0 1"/>
      <geom name="uav_frame" type="box" size="0.12 0.12 0.025" mass="1" rgba=".8 .2 .2 1"/>
      <geom type="cylinder" pos="0.16 0.16 0.03" size="0.08 0.005" rgba=".2 .2 .2 .8" mass="0"/>
      <geom type="cylinder" pos="-0.16 0.16 0.03" size="0.08 0.005" rgba=".2 .2 .2 .8" mass="0"/>
      <geom type="cylinder" pos="0.16 -0.16 0.03" size="0.08 0.005" rgba=".2 .2 .2 .8" mass="0"/>
      <geom type="cylinder" pos="-0.16 -0.16 0.03" size="0.08 0.005" rgba=".2 .2 .2 .8" mass="0"/>
    </body>
  </worldbody>
  <actuator>
    <!-- velocity servos: force = kv (ctrl - qvel); ctrl is the commanded velocity in m/s -->
    <velocity name="ugv_vx" joint="ugv_x" kv="200"/>
    <velocity name="ugv_vy" joint="ugv_y" kv="200"/>
    <velocity name="uav_vx" joint="uav_x" kv="100"/>
    <velocity name="uav_vy" joint="uav_y" kv="100"/>
    <velocity name="uav_vz" joint="uav_z" kv="100"/>
  </actuator>
</mujoco>
