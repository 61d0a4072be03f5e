<!--
  The bipedal character: geometry, masses and show-function parts.

  Joint ranges, armature, the torque motors of the 14 actuated joints and the
  physics rate are NOT written here: puppet.model.load_model() applies them
  from the robot description (puppet/robot.py), the one source of truth.

  Nominal pose (keyframe "nominal"): torso centre 0.34 m above ground, hips
  0.28 m (nominal leg length; 0.34 m fully extended), head top 0.66 m.
  Masses: torso 5.8 kg, neck and head 2.4 kg, each leg 3.6 kg.

  Collision bits: the floor has contype 1; robot geoms that touch the floor
  have conaffinity 1; the head has contype 2 and the torso conaffinity 2, so
  head-torso self-collision is detected. Nothing else in the robot collides.
-->
<mujoco model="puppet-biped">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast" cone="pyramidal" iterations="8" ls_iterations="8">
    <flag eulerdamp="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.5 0.5 0.5"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.80" rgb2="0.70 0.70 0.68"
             width="512" height="512"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.95 0.95 1.0"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="shell" rgba="0.93 0.90 0.84 1"/>
    <material name="accent" rgba="0.85 0.42 0.18 1"/>
    <material name="joint" rgba="0.25 0.25 0.28 1"/>
    <material name="sole" rgba="0.15 0.15 0.15 1"/>
    <material name="lamp" rgba="1 0.95 0.8 1" emission="0"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" friction="1.0 0.02 0.002" solref="0.01 1"/>
    <joint damping="0" frictionloss="0"/>
    <default class="visual">
      <geom density="0" group="1"/>
    </default>
    <default class="floor_contact">
      <geom conaffinity="1" group="2"/>
    </default>
    <default class="sole">
      <geom type="capsule" size="0.02" conaffinity="1" material="sole" density="0"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0.5 -1 3" dir="-0.2 0.3 -1" directional="true" castshadow="true"
           diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="0"/>
    <camera name="follow" mode="targetbody" target="torso" pos="1.1 -1.3 0.75"/>

    <body name="torso" pos="0 0 0.34">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="0.10 0.09 0.08" mass="5.8" material="shell"
            conaffinity="3" group="2"/>
      <geom class="visual" type="box" size="0.101 0.091 0.012" pos="0 0 0.03" material="accent"/>
      <site name="imu" pos="0 0 0"/>

      <!-- Left leg: hip yaw, roll and pitch axes meet at one point. -->
      <body name="left_hip_yaw_link" pos="0 0.08 -0.06">
        <joint name="left_hip_yaw" axis="0 0 1"/>
        <geom type="cylinder" size="0.035 0.025" mass="1.0" material="joint"/>
        <body name="left_hip_roll_link">
          <joint name="left_hip_roll" axis="1 0 0"/>
          <geom type="sphere" size="0.03" mass="0.3" material="joint"/>
          <body name="left_thigh">
            <joint name="left_hip_pitch" axis="0 1 0"/>
            <geom name="left_thigh" class="floor_contact" type="capsule" fromto="0 0 0 0 0 -0.15"
                  size="0.035" mass="1.2" material="shell"/>
            <body name="left_shin" pos="0 0 -0.15">
              <joint name="left_knee" axis="0 1 0"/>
              <geom name="left_shin" class="floor_contact" type="capsule" fromto="0 0 0 0 0 -0.15"
                    size="0.025" mass="0.5" material="shell"/>
              <body name="left_foot" pos="0 0 -0.15">
                <joint name="left_ankle" axis="0 1 0"/>
                <geom type="box" size="0.05 0.035 0.012" pos="0.01 0 -0.012" mass="0.6"
                      material="joint"/>
                <geom name="left_sole_in" class="sole" fromto="-0.04 -0.017 -0.02 0.06 -0.017 -0.02"/>
                <site name="left_sole" type="box" size="0.075 0.045 0.015" pos="0.01 0 -0.03" rgba="0 0 0 0"/>
                <geom name="left_sole_out" class="sole" fromto="-0.04 0.017 -0.02 0.06 0.017 -0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Right leg: the mirror image. -->
      <body name="right_hip_yaw_link" pos="0 -0.08 -0.06">
        <joint name="right_hip_yaw" axis="0 0 1"/>
        <geom type="cylinder" size="0.035 0.025" mass="1.0" material="joint"/>
        <body name="right_hip_roll_link">
          <joint name="right_hip_roll" axis="1 0 0"/>
          <geom type="sphere" size="0.03" mass="0.3" material="joint"/>
          <body name="right_thigh">
            <joint name="right_hip_pitch" axis="0 1 0"/>
            <geom name="right_thigh" class="floor_contact" type="capsule" fromto="0 0 0 0 0 -0.15"
                  size="0.035" mass="1.2" material="shell"/>
            <body name="right_shin" pos="0 0 -0.15">
              <joint name="right_knee" axis="0 1 0"/>
              <geom name="right_shin" class="floor_contact" type="capsule" fromto="0 0 0 0 0 -0.15"
                    size="0.025" mass="0.5" material="shell"/>
              <body name="right_foot" pos="0 0 -0.15">
                <joint name="right_ankle" axis="0 1 0"/>
                <geom type="box" size="0.05 0.035 0.012" pos="0.01 0 -0.012" mass="0.6"
                      material="joint"/>
                <geom name="right_sole_in" class="sole" fromto="-0.04 0.017 -0.02 0.06 0.017 -0.02"/>
                <site name="right_sole" type="box" size="0.075 0.045 0.015" pos="0.01 0 -0.03" rgba="0 0 0 0"/>
                <geom name="right_sole_out" class="sole" fromto="-0.04 -0.017 -0.02 0.06 -0.017 -0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Neck and head: lower neck pitch at the torso, then pitch, yaw, roll in the head. -->
      <body name="neck" pos="0.05 0 0.07">
        <joint name="neck_forward" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.10" size="0.025" mass="0.7" material="joint"/>
        <body name="head_pitch_link" pos="0 0 0.10">
          <joint name="neck_pitch" axis="0 1 0"/>
          <geom type="sphere" size="0.02" mass="0.1" material="joint"/>
          <body name="head_yaw_link">
            <joint name="neck_yaw" axis="0 0 1"/>
            <geom type="sphere" size="0.02" mass="0.1" material="joint"/>
            <body name="head">
              <joint name="neck_roll" axis="1 0 0"/>
              <geom name="head" type="box" size="0.10 0.08 0.075" pos="0.03 0 0.075" mass="1.49"
                    material="shell" contype="2" conaffinity="1" group="2"/>
              <geom class="visual" type="box" size="0.004 0.07 0.03" pos="0.128 0 0.085"
                    rgba="0.08 0.08 0.1 1"/>
              <!-- Eyes: colour (geom rgba) and radius (geom size) are set at runtime. -->
              <geom name="left_eye" class="visual" type="cylinder" size="0.022 0.003"
                    pos="0.133 0.035 0.085" zaxis="1 0 0" rgba="0.3 0.8 1 1"/>
              <geom name="right_eye" class="visual" type="cylinder" size="0.022 0.003"
                    pos="0.133 -0.035 0.085" zaxis="1 0 0" rgba="0.3 0.8 1 1"/>
              <!-- Head lamp: a spot light plus an emissive lens whose glow follows brightness. -->
              <geom name="head_lamp_lens" class="visual" type="cylinder" size="0.012 0.003"
                    pos="0.131 0 0.135" zaxis="1 0 0" material="lamp"/>
              <light name="head_lamp" pos="0.14 0 0.135" dir="1 0 -0.35" cutoff="35" exponent="8"
                     diffuse="0 0 0" specular="0 0 0" castshadow="false"/>
              <!-- Antennas: position-driven show functions, negligible mass. -->
              <body name="left_antenna_link" pos="-0.03 0.05 0.15">
                <joint name="left_antenna" axis="0 1 0" range="-1.5 1.0" armature="0.0005"
                       damping="0.002"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.09" size="0.005" mass="0.005"
                      material="accent"/>
              </body>
              <body name="right_antenna_link" pos="-0.03 -0.05 0.15">
                <joint name="right_antenna" axis="0 1 0" range="-1.5 1.0" armature="0.0005"
                       damping="0.002"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.09" size="0.005" mass="0.005"
                      material="accent"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <sensor>
    <!-- Foot contact, body-ground contact and head-torso self-collision, read by training
         (through rollout sensordata) and by the twin's fall detection. -->
    <touch name="left_foot_touch" site="left_sole"/>
    <touch name="right_foot_touch" site="right_sole"/>
    <contact name="torso_ground" body1="torso" geom2="floor" data="found" reduce="netforce"/>
    <contact name="head_ground" body1="head" geom2="floor" data="found" reduce="netforce"/>
    <contact name="head_torso" body1="head" body2="torso" data="found" reduce="netforce"/>
    <!-- Foot and head poses for the path frame and termination checks. -->
    <framepos name="left_foot_pos" objtype="body" objname="left_foot"/>
    <framepos name="right_foot_pos" objtype="body" objname="right_foot"/>
    <framequat name="left_foot_quat" objtype="body" objname="left_foot"/>
    <framequat name="right_foot_quat" objtype="body" objname="right_foot"/>
    <framepos name="head_pos" objtype="body" objname="head"/>
  </sensor>

  <actuator>
    <position name="left_antenna" joint="left_antenna" kp="0.05" kv="0.002"/>
    <position name="right_antenna" joint="right_antenna" kp="0.05" kv="0.002"/>
  </actuator>
</mujoco>
