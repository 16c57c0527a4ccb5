<!--
  A humanoid's upper body on a linear rail: a fixed torso (pelvis, trunk, shoulders, neck, head, a rigid left
  arm) and an actuated 7-DoF right arm ending in a palm that grasps by weld. Written from scratch for this
  project (primitives only); every number and where it comes from is in README.md.

  The robot faces -y (the table, from the back side) with its right arm on the -x side. The arm is an S-R-S
  chain (spherical shoulder, elbow, spherical wrist) built from its own standard DH table: body i (link1 ...
  link7) sits at DH frame i-1 and carries joint i about its local z, so a child body is placed at
  pos = (a_i, 0, d_i) with quat = Rx(alpha_i) relative to its parent.
-->
<mujoco model="humanoid_arm">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="humanoid_arm">
      <joint axis="0 0 1" armature="0.05"/>
      <geom contype="1" conaffinity="1" condim="3" group="0"/>
      <site group="4" size="0.006" rgba="1 0.2 0.2 1"/>
      <default class="humanoid_arm_large">
        <joint damping="2"/>
        <position kp="1500" kv="90" forcerange="-150 150"/>
      </default>
      <default class="humanoid_arm_small">
        <joint damping="1"/>
        <position kp="500" kv="12" forcerange="-40 40"/>
      </default>
      <default class="humanoid_arm_skin">
        <geom type="capsule" rgba="0.86 0.72 0.60 1"/>
      </default>
      <default class="humanoid_arm_shirt">
        <geom type="capsule" rgba="0.25 0.42 0.62 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Rail carriage; its plinth is visual only (it never touches the table beside it). -->
    <body name="mount" childclass="humanoid_arm" gravcomp="1">
      <joint name="rail" type="slide" axis="1 0 0" range="-1.5 0.1" damping="1500" armature="1"/>
      <geom name="plinth" type="box" size="0.14 0.12 0.03" pos="0 0 -0.03" mass="10"
            contype="0" conaffinity="0" rgba="0.32 0.33 0.36 1"/>

      <!-- The fixed torso (no joints): in mount coordinates, front = -y, right = -x. -->
      <body name="torso" gravcomp="1">
        <geom name="pelvis" class="humanoid_arm_shirt" fromto="-0.09 0 0.06 0.09 0 0.06" size="0.08" mass="6"/>
        <geom name="trunk" class="humanoid_arm_shirt" fromto="0 0 0.08 0 0 0.30" size="0.11" mass="12"/>
        <geom name="shoulders" class="humanoid_arm_shirt" fromto="-0.12 0 0.36 0.12 0 0.36" size="0.065" mass="3"/>
        <geom name="neck" class="humanoid_arm_skin" fromto="0 0 0.42 0 0 0.48" size="0.04" mass="0.5"/>
        <geom name="head" type="sphere" pos="0 -0.01 0.59" size="0.11" rgba="0.86 0.72 0.60 1" mass="4"/>
        <!-- The left arm hangs rigidly at the torso's side (the facts' passive left arm, frozen). -->
        <geom name="left_upper_arm" class="humanoid_arm_shirt" fromto="0.23 0 0.36 0.25 0 0.12" size="0.045" mass="2"/>
        <geom name="left_forearm" class="humanoid_arm_skin" fromto="0.25 0 0.10 0.25 -0.08 -0.05" size="0.038"
              mass="1.5"/>

        <!-- DH frame 0 at the right shoulder's centre: z0 down (the arm hangs at q = 0), x0 forward (-y). -->
        <body name="base" pos="-0.23 -0.03 0.40" quat="0 0.70710678 -0.70710678 0" gravcomp="1">
          <body name="link1" gravcomp="1">
            <joint name="shoulder_yaw" class="humanoid_arm_large" range="-3.1416 3.1416"/>
            <geom name="shoulder_ball" type="sphere" size="0.055" rgba="0.25 0.42 0.62 1" mass="1"/>
            <!-- DH 1: d 0, a 0, alpha -pi/2. -->
            <body name="link2" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
              <inertial pos="0 0 0" mass="0.3" diaginertia="3e-4 3e-4 3e-4"/>
              <joint name="shoulder_pitch" class="humanoid_arm_large" range="-2.2 2.2"/>
              <!-- DH 2: d 0, a 0, alpha +pi/2. -->
              <body name="link3" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                <joint name="shoulder_roll" class="humanoid_arm_large" range="-3.1416 3.1416"/>
                <geom name="upper_arm" class="humanoid_arm_shirt" fromto="0 0 0.125 0 0 0.32" size="0.045" mass="2"/>
                <!-- DH 3: d 0.40 (upper arm), a 0, alpha +pi/2. -->
                <body name="link4" pos="0 0 0.40" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                  <joint name="elbow" class="humanoid_arm_large" range="-2.6 0.0"/>
                  <geom name="elbow_ball" type="sphere" size="0.045" rgba="0.86 0.72 0.60 1" mass="0.5"/>
                  <!-- DH 4: d 0, a 0, alpha -pi/2. -->
                  <body name="link5" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                    <joint name="forearm_roll" class="humanoid_arm_small" range="-3.1416 3.1416"/>
                    <geom name="forearm" class="humanoid_arm_skin" fromto="0 0 0.11 0 0 0.30" size="0.038" mass="1.5"/>
                    <!-- DH 5: d 0.40 (forearm), a 0, alpha -pi/2. -->
                    <body name="link6" pos="0 0 0.40" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                      <inertial pos="0 0 0" mass="0.1" diaginertia="5e-5 5e-5 5e-5"/>
                      <joint name="wrist_pitch" class="humanoid_arm_small" range="-2.0 2.0"/>
                      <!-- DH 6: d 0, a 0, alpha +pi/2. -->
                      <body name="link7" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                        <joint name="wrist_roll" class="humanoid_arm_small" range="-3.1416 3.1416"/>
                        <geom name="wrist" class="humanoid_arm_skin" fromto="0 0 0 0 0 0.04" size="0.032"
                              mass="0.3"/>
                        <!-- DH 7 = wrist plate (flange): d 0.06, alpha 0. -->
                        <site name="flange" pos="0 0 0.06"/>
                        <!-- The hand, in flange coordinates (z = approach): the back of the hand, then the palm
                             pad whose face is the TCP, 0.09 m beyond the flange. -->
                        <body name="hand" pos="0 0 0.06" gravcomp="1">
                          <geom name="hand_back" type="box" pos="0 0 0.035" size="0.04 0.022 0.035"
                                rgba="0.86 0.72 0.60 1" mass="0.35"/>
                          <geom name="palm" type="box" pos="0 0 0.08" size="0.05 0.04 0.01"
                                rgba="0.78 0.62 0.50 1" mass="0.1"/>
                          <!-- TCP on the palm's face. ee: z back toward the wrist (= -flange z), x = flange y. -->
                          <body name="tcp" pos="0 0 0.09" quat="0 0.70710678 0.70710678 0" gravcomp="1">
                            <site name="ee"/>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="rail" joint="rail" kp="20000" ctrlrange="-1.5 0.1"/>
    <position name="shoulder_yaw" joint="shoulder_yaw" class="humanoid_arm_large" ctrlrange="-3.1416 3.1416"/>
    <position name="shoulder_pitch" joint="shoulder_pitch" class="humanoid_arm_large" ctrlrange="-2.2 2.2"/>
    <position name="shoulder_roll" joint="shoulder_roll" class="humanoid_arm_large" ctrlrange="-3.1416 3.1416"/>
    <position name="elbow" joint="elbow" class="humanoid_arm_large" ctrlrange="-2.6 0.0"/>
    <position name="forearm_roll" joint="forearm_roll" class="humanoid_arm_small" ctrlrange="-3.1416 3.1416"/>
    <position name="wrist_pitch" joint="wrist_pitch" class="humanoid_arm_small" ctrlrange="-2.0 2.0"/>
    <position name="wrist_roll" joint="wrist_roll" class="humanoid_arm_small" ctrlrange="-3.1416 3.1416"/>
  </actuator>
</mujoco>
