<!--
  Franka Emika Panda on a linear rail with a simplified Franka Hand.
  Written from scratch for this project; all numbers and where they come from are listed in README.md.

  Kinematic convention: the arm bodies follow Franka's documented *modified* (Craig) DH table.
  Body linkI is DH frame I and carries joint I about its local z. With T_I = Rx(alpha_{I-1}) Tx(a_{I-1})
  Rz(theta_I) Tz(d_I), body linkI sits at pos = (a_{I-1}, -sin(alpha_{I-1}) d_I, cos(alpha_{I-1}) d_I)
  with quat = Rx(alpha_{I-1}) relative to its parent. Zero angles are the DH zero (arm straight up).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="panda">
      <!-- The servo's damping is the actuator's (kv), not the joint's: a force-limited actuator then need not
           overcome it to move fast, and with velocity feed-forward it damps the tracking error only. -->
      <joint axis="0 0 1" armature="0.1" damping="1"/>
      <geom contype="1" conaffinity="1" condim="3" group="0"/>
      <site group="4" size="0.006" rgba="1 0.2 0.2 1"/>
      <position forcerange="-87 87" kv="14"/>
      <default class="panda_large">
        <position kp="4500" kv="149"/>
      </default>
      <default class="panda_medium">
        <position kp="3500"/>
      </default>
      <default class="panda_small">
        <position kp="2000"/>
      </default>
      <!-- White links, dark joints, white hand with dark fingers. -->
      <default class="panda_link">
        <geom type="capsule" rgba="0.95 0.95 0.95 1"/>
      </default>
      <default class="panda_drum">
        <geom type="capsule" rgba="0.2 0.2 0.22 1"/>
      </default>
      <default class="panda_ring">
        <geom type="cylinder" rgba="0.2 0.2 0.22 1"/>
      </default>
      <default class="panda_finger_geom">
        <geom type="box" rgba="0.25 0.25 0.27 1" friction="1 0.005 0.0001"/>
      </default>
      <default class="panda_finger">
        <joint type="slide" armature="0.01" damping="2" range="0 0.04"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Rail carriage. Its pedestal box is visual only so it never touches the table beside it. -->
    <body name="mount" childclass="panda" gravcomp="1">
      <joint name="rail" type="slide" axis="1 0 0" range="-1.5 1.3" damping="1500" armature="1"/>
      <geom name="pedestal" type="box" size="0.15 0.12 0.03" pos="-0.05 0 -0.03" mass="10"
            contype="0" conaffinity="0" rgba="0.32 0.33 0.36 1"/>

      <!-- DH frame 0 (link0), not rotated. -->
      <body name="base" gravcomp="1">
        <geom name="link0" class="panda_link" type="cylinder" fromto="0 0 0 0 0 0.14" size="0.07" mass="1.8"/>
        <geom class="panda_link" type="box" pos="-0.075 0 0.04" size="0.075 0.07 0.04" mass="1.12"/>

        <!-- Frame 1: d1 = 0.333. -->
        <body name="link1" pos="0 0 0.333" gravcomp="1">
          <joint name="joint1" class="panda_large" range="-2.9 2.9"/>
          <geom class="panda_ring" fromto="0 0 -0.193 0 0 -0.183" size="0.062" mass="0.2"/>
          <geom class="panda_link" fromto="0 0 -0.15 0 0 -0.06" size="0.06" mass="4.770684"/>

          <!-- Frame 2: alpha1 = -pi/2. -->
          <body name="link2" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
            <joint name="joint2" class="panda_large" range="-1.7628 1.7628"/>
            <geom class="panda_drum" fromto="0 0 -0.06 0 0 0.06" size="0.06" mass="0.3"/>
            <geom class="panda_link" fromto="0 -0.06 0 0 -0.19 0" size="0.06" mass="0.346926"/>

            <!-- Frame 3: alpha2 = pi/2, d3 = 0.316. -->
            <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
              <joint name="joint3" class="panda_medium" range="-2.9 2.9"/>
              <geom class="panda_ring" fromto="0 0 -0.12 0 0 -0.11" size="0.062" mass="0.2"/>
              <geom class="panda_link" fromto="0 0 -0.1 0 0 -0.02" size="0.06" mass="2.028604"/>
              <geom class="panda_link" fromto="0 0 0 0.0825 0 0" size="0.055" mass="1"/>

              <!-- Frame 4: alpha3 = pi/2, a3 = 0.0825. -->
              <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                <joint name="joint4" class="panda_medium" range="-2.4 -0.0698"/>
                <geom class="panda_drum" fromto="0 0 -0.055 0 0 0.055" size="0.06" mass="1.5"/>
                <geom class="panda_link" fromto="0 0 0 -0.0825 0.1 0" size="0.055" mass="2.087895"/>

                <!-- Frame 5: alpha4 = -pi/2, a4 = -0.0825, d5 = 0.384. -->
                <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                  <joint name="joint5" class="panda_small" range="-2.9 2.9"/>
                  <geom class="panda_ring" fromto="0 0 -0.29 0 0 -0.28" size="0.062" mass="0.1"/>
                  <geom class="panda_link" fromto="0 0 -0.26 0 0 -0.13" size="0.06" mass="0.925946"/>
                  <geom class="panda_link" fromto="0 0 -0.13 0 0 -0.06" size="0.045" mass="0.2"/>

                  <!-- Frame 6: alpha5 = pi/2. -->
                  <body name="link6" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                    <joint name="joint6" class="panda_small" range="-0.0175 3.7525"/>
                    <geom class="panda_drum" fromto="0 0 -0.05 0 0 0.05" size="0.06" mass="0.8"/>
                    <geom class="panda_link" fromto="0 0 0 0.088 0 0" size="0.05" mass="0.866555"/>

                    <!-- Frame 7: alpha6 = pi/2, a6 = 0.088. -->
                    <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                      <joint name="joint7" class="panda_small" range="-2.9 2.9"/>
                      <geom class="panda_link" type="cylinder" fromto="0 0 0.03 0 0 0.085" size="0.04"
                            mass="0.6"/>
                      <geom class="panda_ring" fromto="0 0 0.085 0 0 0.107" size="0.035" mass="0.135522"/>
                      <!-- Flange frame F: frame 7 translated by d = 0.107 along z. -->
                      <site name="flange" pos="0 0 0.107"/>

                      <!-- Franka Hand, mounted at the flange rotated -45 deg about the flange z.
                           Hand coordinates: z = approach, y = finger opening direction. -->
                      <body name="hand" pos="0 0 0.107" quat="0.92387953 0 0 -0.38268343" gravcomp="1">
                        <geom class="panda_link" type="cylinder" fromto="0 0 0 0 0 0.012" size="0.04" mass="0.08"/>
                        <geom name="hand" class="panda_link" type="box" pos="0 0 0.036" size="0.03 0.1 0.024"
                              mass="0.65"/>

                        <!-- Fingers: slide joints, q = opening of each finger (0 = closed, 40 mm each). -->
                        <body name="left_finger" pos="0 0 0.0584" gravcomp="1">
                          <joint name="left_finger" class="panda_finger" axis="0 1 0"/>
                          <geom class="panda_finger_geom" pos="0 0.0115 0.0283" size="0.011 0.0105 0.0283"
                                mass="0.015"/>
                        </body>
                        <body name="right_finger" pos="0 0 0.0584" gravcomp="1">
                          <joint name="right_finger" class="panda_finger" axis="0 -1 0"/>
                          <geom class="panda_finger_geom" pos="0 -0.0115 0.0283" size="0.011 0.0105 0.0283"
                                mass="0.015"/>
                        </body>

                        <!-- TCP, centre between the fingers, 0.1034 m beyond the flange. ee: z back toward
                             the wrist (= -hand z), x = finger opening direction (= hand y). -->
                        <body name="tcp" pos="0 0 0.1034" quat="0 0.70710678 0.70710678 0" gravcomp="1">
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
  </worldbody>

  <contact>
    <!-- Closed fingers are 2 mm apart; never let the two fingers collide with each other. -->
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>

  <equality>
    <!-- The right finger mirrors the left one, so one actuator drives both. -->
    <joint name="finger_coupling" joint1="right_finger" joint2="left_finger" polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <position name="rail" joint="rail" kp="20000" ctrlrange="-1.5 1.3"/>
    <position name="joint1" joint="joint1" class="panda_large" ctrlrange="-2.9 2.9"/>
    <position name="joint2" joint="joint2" class="panda_large" ctrlrange="-1.7628 1.7628"/>
    <position name="joint3" joint="joint3" class="panda_medium" ctrlrange="-2.9 2.9"/>
    <position name="joint4" joint="joint4" class="panda_medium" ctrlrange="-2.4 -0.0698"/>
    <position name="joint5" joint="joint5" class="panda_small" ctrlrange="-2.9 2.9"/>
    <position name="joint6" joint="joint6" class="panda_small" ctrlrange="-0.0175 3.7525"/>
    <position name="joint7" joint="joint7" class="panda_small" ctrlrange="-2.9 2.9"/>
    <!-- ctrl 0 = open, 1 = closed: force = 200 * (0.04 * (1 - ctrl) - q) on the left finger. -->
    <general name="gripper" joint="left_finger" ctrlrange="0 1" forcerange="-20 20"
             gaintype="fixed" gainprm="-8" biastype="affine" biasprm="8 -200 0"/>
  </actuator>
</mujoco>
