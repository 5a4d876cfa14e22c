<!-- armada's tabletop: a 6-joint arm with a parallel gripper at the edge of
     a 1 m table, a side camera and a wrist camera. The world's origin is the
     table top's centre, z up; the arm works over x in [-0.35, 0.35],
     y in [-0.25, 0.25]. armada adds each episode's objects (puck, block, bin,
     goal, drawer, distractors) where the comment below stands, and randomises
     sizes, masses, friction, colours and lights per episode; this file alone
     opens in MuJoCo's viewer as the empty scene. -->
<mujoco model="armada_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit" cone="elliptic" impratio="10"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>
  <default>
    <joint damping="0.5" armature="0.05"/>
    <geom solref="0.004 1" solimp="0.95 0.99 0.001" friction="1 0.005 0.0001"/>
    <default class="arm">
      <geom type="capsule" rgba="0.75 0.76 0.78 1" contype="0" conaffinity="0" group="1"/>
    </default>
    <default class="finger">
      <geom type="box" rgba="0.15 0.15 0.16 1" friction="1.5 0.02 0.002" condim="6" priority="1"/>
      <joint type="slide" axis="1 0 0" range="0 0.045" damping="5" armature="0.01"/>
    </default>
  </default>
  <asset>
    <texture name="table_texture" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.55 0.42 0.3" rgb2="0.5 0.38 0.27"/>
    <material name="table" texture="table_texture" texrepeat="6 6"/>
    <texture name="floor_texture" type="2d" builtin="flat" width="16" height="16" rgb1="0.3 0.3 0.32"/>
    <material name="floor" texture="floor_texture"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.4 -0.6 1.6" dir="-0.25 0.4 -1" diffuse="0.7 0.7 0.7" castshadow="false"/>
    <light name="fill" pos="-0.6 0.4 1.2" dir="0.4 -0.3 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="2 2 0.1" material="floor"/>
    <geom name="table" type="box" pos="0 0 -0.025" size="0.5 0.5 0.025" material="table"/>
    <camera name="side" pos="0.6 -0.1 0.3" xyaxes="0.164 0.986 0 -0.375 0.062 0.924" fovy="60"/>

    <body name="base" pos="0 -0.6 0">
      <geom type="cylinder" size="0.08 0.05" pos="0 0 0.05" rgba="0.3 0.3 0.32 1" contype="0" conaffinity="0"/>
      <geom type="box" size="0.09 0.09 0.375" pos="0 0 -0.375" rgba="0.3 0.3 0.32 1" contype="0" conaffinity="0"/>
      <body name="shoulder" pos="0 0 0.1">
        <joint name="j1" type="hinge" axis="0 0 1" range="-2.5 2.5"/>
        <geom class="arm" fromto="0 0 0 0 0 0.12" size="0.05"/>
        <inertial pos="0 0 0.06" mass="2" diaginertia="0.01 0.01 0.01"/>
        <body name="upper_arm" pos="0 0 0.12">
          <joint name="j2" type="hinge" axis="1 0 0" range="-2.2 2.2"/>
          <geom class="arm" fromto="0 0 0 0 0 0.5" size="0.04"/>
          <inertial pos="0 0 0.25" mass="1.5" diaginertia="0.025 0.025 0.002"/>
          <body name="forearm" pos="0 0 0.5">
            <joint name="j3" type="hinge" axis="1 0 0" range="-2.8 2.8"/>
            <geom class="arm" fromto="0 0 0 0 0 0.45" size="0.035"/>
            <inertial pos="0 0 0.22" mass="1" diaginertia="0.013 0.013 0.001"/>
            <body name="wrist_pitch" pos="0 0 0.45">
              <joint name="j4" type="hinge" axis="1 0 0" range="-2.8 2.8"/>
              <geom class="arm" fromto="0 0 0 0 0 0.05" size="0.03"/>
              <inertial pos="0 0 0.03" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
              <body name="wrist_yaw" pos="0 0 0.05">
                <joint name="j5" type="hinge" axis="0 1 0" range="-2.8 2.8"/>
                <geom class="arm" fromto="0 0 0 0 0 0.04" size="0.03"/>
                <inertial pos="0 0 0.02" mass="0.3" diaginertia="0.0004 0.0004 0.0004"/>
                <body name="hand" pos="0 0 0.04">
                  <joint name="j6" type="hinge" axis="0 0 1" range="-3.1 3.1"/>
                  <geom type="box" size="0.06 0.02 0.015" pos="0 0 0.015" rgba="0.2 0.2 0.22 1"/>
                  <inertial pos="0 0 0.02" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
                  <camera name="wrist" pos="0 -0.06 0.02" xyaxes="-1 0 0 0 0.94 -0.34" fovy="75"/>
                  <site name="tcp" pos="0 0 0.155" size="0.005" rgba="1 0 0 0" group="4"/>
                  <body name="left_finger" pos="0 0 0.03">
                    <joint name="left_finger" class="finger" axis="1 0 0"/>
                    <geom class="finger" name="left_pad" size="0.008 0.012 0.05" pos="0.008 0 0.08"/>
                    <inertial pos="0.008 0 0.06" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                  </body>
                  <body name="right_finger" pos="0 0 0.03">
                    <joint name="right_finger" class="finger" axis="-1 0 0"/>
                    <geom class="finger" name="right_pad" size="0.008 0.012 0.05" pos="-0.008 0 0.08"/>
                    <inertial pos="-0.008 0 0.06" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- armada:objects -->
  </worldbody>
  <actuator>
    <!-- PD servos with velocity feed-forward: armada sets each joint's target
         and its rate of change, so the arm tracks moving targets without lag. -->
    <position name="j1" joint="j1" kp="2000" forcerange="-300 300"/>
    <position name="j2" joint="j2" kp="2000" forcerange="-300 300"/>
    <position name="j3" joint="j3" kp="1500" forcerange="-200 200"/>
    <position name="j4" joint="j4" kp="300" forcerange="-60 60"/>
    <position name="j5" joint="j5" kp="300" forcerange="-60 60"/>
    <position name="j6" joint="j6" kp="100" forcerange="-30 30"/>
    <velocity name="j1_rate" joint="j1" kv="80"/>
    <velocity name="j2_rate" joint="j2" kv="80"/>
    <velocity name="j3_rate" joint="j3" kv="50"/>
    <velocity name="j4_rate" joint="j4" kv="4"/>
    <velocity name="j5_rate" joint="j5" kv="4"/>
    <velocity name="j6_rate" joint="j6" kv="1"/>
    <!-- Each finger has its own servo, so off-centre the fingers still both
         close on what is between them (a rigid arm cannot centre itself). -->
    <position name="left_finger" joint="left_finger" kp="300" ctrlrange="0 0.045" forcerange="-25 25"/>
    <position name="right_finger" joint="right_finger" kp="300" ctrlrange="0 0.045" forcerange="-25 25"/>
  </actuator>
</mujoco>
