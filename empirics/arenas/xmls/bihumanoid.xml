<!-- Rigidly coupled arena: two simplified humanoids carry one box through fixed handles.
     Each humanoid has four actuated degrees of freedom: a planar base drive (slide x, y;
     velocity servos, standing in for gait), a leg extension (slide z; position servo) and a
     shoulder (hinge about x; position servo). A passive wrist (hinge about x) ends in a grip
     welded to the box's handle, so the two bodies are constrained to each other at all times.
     There are no contacts at all (every geom has contype = conaffinity = 0): the floor, the
     bodies' limbs and the target markers are decoration for the renderer. The welds take
     their relative pose from this reference configuration.
     timestep and solver settings are overwritten from the arena configuration. -->
<mujoco model="bihumanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="2" ls_iterations="4" solver="Newton">
    <flag contact="disable" eulerdamp="disable"/>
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
    <joint damping="40" armature="0.05"/>
    <default class="limb">
      <geom type="capsule" size="0.05" mass="0"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" diffuse=".9 .9 .9"/>
    <camera name="overview" pos="2.6 -2.2 2.0" xyaxes="0.646 0.763 0 -0.33 0.28 0.9"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="grid"/>
    <geom name="target0" type="cylinder" pos="0.6718 0.6718 0.001" size="0.3 0.001" rgba=".3 .5 .9 .3"/>
    <geom name="target1" type="cylinder" pos="-0.6718 0.6718 0.001" size="0.3 0.001" rgba=".3 .5 .9 .3"/>
    <geom name="target2" type="cylinder" pos="-0.6718 -0.6718 0.001" size="0.3 0.001" rgba=".3 .5 .9 .3"/>
    <geom name="target3" type="cylinder" pos="0.6718 -0.6718 0.001" size="0.3 0.001" rgba=".3 .5 .9 .3"/>
    <body name="goal" mocap="true" pos="0.6718 0.6718 0.002">
      <geom name="goal" type="cylinder" size="0.3 0.002" rgba=".95 .75 .1 .6"/>
    </body>

    <body name="box" pos="0 0 0.87">
      <freejoint name="box"/>
      <geom name="box" type="box" size="0.18 0.3 0.1" mass="3" rgba=".75 .55 .3 1"/>
      <geom name="handle_a" type="capsule" fromto="-0.1 -0.36 0.08 0.1 -0.36 0.08" size="0.015" mass="0" rgba=".3 .3 .3 1"/>
      <geom name="handle_b" type="capsule" fromto="-0.1 0.36 0.08 0.1 0.36 0.08" size="0.015" mass="0" rgba=".3 .3 .3 1"/>
      <geom type="capsule" fromto="0 -0.3 0.08 0 -0.36 0.08" size="0.012" mass="0" rgba=".3 .3 .3 1"/>
      <geom type="capsule" fromto="0 0.3 0.08 0 0.36 0.08" size="0.012" mass="0" rgba=".3 .3 .3 1"/>
    </body>

    <!-- humanoid a (agent 0) at y = -0.75 facing +y -->
    <body name="a_base" pos="0 -0.75 0" gravcomp="1">
      <joint name="a_x" type="slide" axis="1 0 0"/>
      <joint name="a_y" type="slide" axis="0 1 0"/>
      <joint name="a_z" type="slide" axis="0 0 1"/>
      <geom name="a_torso" type="capsule" fromto="0 0 0.85 0 0 1.3" size="0.13" mass="6" rgba=".25 .35 .8 1"/>
      <geom name="a_head" type="sphere" pos="0 0 1.52" size="0.1" mass="1" rgba=".9 .8 .7 1"/>
      <geom class="limb" fromto="0.09 0 0.85 0.1 0 0.05" rgba=".2 .25 .5 1"/>
      <geom class="limb" fromto="-0.09 0 0.85 -0.1 0 0.05" rgba=".2 .25 .5 1"/>
      <geom class="limb" fromto="-0.2 0.08 1.25 -0.12 0.36 0.95" size="0.035" rgba=".25 .35 .8 1"/>
      <body name="a_arm" pos="0.16 0.1 1.25" gravcomp="1">
        <joint name="a_shoulder" type="hinge" axis="1 0 0"/>
        <geom name="a_arm" type="capsule" fromto="0 0 0 -0.06 0.29 -0.3" size="0.035" mass="1" rgba=".25 .35 .8 1"/>
        <body name="a_grip" pos="-0.16 0.29 -0.3" gravcomp="1">
          <joint name="a_wrist" type="hinge" axis="1 0 0" damping="2"/>
          <geom name="a_grip" type="sphere" size="0.04" mass="0.2" rgba=".9 .8 .7 1"/>
        </body>
      </body>
    </body>

    <!-- humanoid b (agent 1) at y = +0.75 facing -y -->
    <body name="b_base" pos="0 0.75 0" gravcomp="1">
      <joint name="b_x" type="slide" axis="1 0 0"/>
      <joint name="b_y" type="slide" axis="0 1 0"/>
      <joint name="b_z" type="slide" axis="0 0 1"/>
      <geom name="b_torso" type="capsule" fromto="0 0 0.85 0 0 1.3" size="0.13" mass="6" rgba=".8 .3 .3 1"/>
      <geom name="b_head" type="sphere" pos="0 0 1.52" size="0.1" mass="1" rgba=".9 .8 .7 1"/>
      <geom class="limb" fromto="0.09 0 0.85 0.1 0 0.05" rgba=".5 .2 .2 1"/>
      <geom class="limb" fromto="-0.09 0 0.85 -0.1 0 0.05" rgba=".5 .2 .2 1"/>
      <geom class="limb" fromto="0.2 -0.08 1.25 0.12 -0.36 0.95" size="0.035" rgba=".8 .3 .3 1"/>
      <body name="b_arm" pos="-0.16 -0.1 1.25" gravcomp="1">
        <joint name="b_shoulder" type="hinge" axis="-1 0 0"/>
        <geom name="b_arm" type="capsule" fromto="0 0 0 0.06 -0.29 -0.3" size="0.035" mass="1" rgba=".8 .3 .3 1"/>
        <body name="b_grip" pos="0.16 -0.29 -0.3" gravcomp="1">
          <joint name="b_wrist" type="hinge" axis="-1 0 0" damping="2"/>
          <geom name="b_grip" type="sphere" size="0.04" mass="0.2" rgba=".9 .8 .7 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="grip_a" body1="a_grip" body2="box" solref="0.01 1"/>
    <weld name="grip_b" body1="b_grip" body2="box" solref="0.01 1"/>
  </equality>
  <actuator>
    <velocity name="a_vx" joint="a_x" kv="400"/>
    <velocity name="a_vy" joint="a_y" kv="400"/>
    <position name="a_legs" joint="a_z" kp="3000"/>
    <position name="a_shoulder" joint="a_shoulder" kp="300"/>
    <velocity name="b_vx" joint="b_x" kv="400"/>
    <velocity name="b_vy" joint="b_y" kv="400"/>
    <position name="b_legs" joint="b_z" kp="3000"/>
    <position name="b_shoulder" joint="b_shoulder" kp="300"/>
  </actuator>
</mujoco>
