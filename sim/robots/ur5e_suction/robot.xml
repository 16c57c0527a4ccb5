<!--
  UR5e on a linear rail with a simplified suction cup end effector.
  Written from scratch for this project; all numbers and where they come from are listed in README.md.

  Kinematic convention: the arm bodies follow Universal Robots' published *standard* DH table.
  Body i (shoulder_link ... wrist_3_link) sits at DH frame i-1 and carries joint i about its local z,
  so a child body is placed at pos = (a_i, 0, d_i) with quat = Rx(alpha_i) relative to its parent.
  Zero joint angles are the DH zero; positive angles are the DH positive direction.
-->
<mujoco model="ur5e_suction">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="ur5e_suction">
      <joint axis="0 0 1" armature="0.1"/>
      <geom contype="1" conaffinity="1" condim="3" group="0"/>
      <site group="4" size="0.006" rgba="1 0.2 0.2 1"/>
      <!-- The servo's damping is the actuator's (kv), not the joint's: a force-limited actuator then need not
           overcome it to move fast, and with velocity feed-forward it damps the tracking error only. -->
      <default class="ur5e_suction_large">
        <joint damping="2"/>
        <position kp="3500" kv="198" forcerange="-150 150"/>
      </default>
      <default class="ur5e_suction_small">
        <joint damping="1"/>
        <position kp="3000" kv="14" forcerange="-28 28"/>
      </default>
      <!-- Light grey tubes, blue-grey base, dark joint drums, dark grey suction tool. -->
      <default class="ur5e_suction_link">
        <geom type="capsule" rgba="0.82 0.84 0.86 1"/>
      </default>
      <default class="ur5e_suction_drum">
        <geom type="capsule" rgba="0.24 0.28 0.34 1"/>
      </default>
      <default class="ur5e_suction_cover">
        <geom type="cylinder" rgba="0.55 0.63 0.72 1"/>
      </default>
      <default class="ur5e_suction_tool">
        <geom type="cylinder" rgba="0.22 0.22 0.23 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Rail carriage. Its pedestal box is visual only so it never touches the table beside it. -->
    <body name="mount" childclass="ur5e_suction" gravcomp="1">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.5 1.3" damping="1500" armature="1"/>
      <geom name="pedestal" type="box" size="0.11 0.11 0.03" pos="0 0 -0.03" mass="10"
            contype="0" conaffinity="0" rgba="0.32 0.33 0.36 1"/>

      <!-- DH frame 0. Rotated -90 deg about z: the facts' +90 deg is the physical base_link frame, which is
           DH frame 0 turned by 180 deg about z (see README, "Home pose"). -->
      <body name="base" quat="0.70710678 0 0 -0.70710678" gravcomp="1">
        <geom name="base" class="ur5e_suction_cover" fromto="0 0 0 0 0 0.086" size="0.075" mass="4"/>

        <body name="shoulder_link" gravcomp="1">
          <joint name="shoulder_pan" class="ur5e_suction_large" range="-6.2831853 6.2831853"/>
          <geom class="ur5e_suction_cover" fromto="0 0 0.086 0 0 0.13" size="0.06" mass="1.5"/>
          <geom class="ur5e_suction_drum" fromto="0 0.035 0.1625 0 -0.06 0.1625" size="0.06" mass="2.261"/>

          <!-- DH frame 1: a1 = 0, d1 = 0.1625, alpha1 = pi/2. -->
          <body name="upper_arm_link" pos="0 0 0.1625" quat="0.70710678 0.70710678 0 0" gravcomp="1">
            <joint name="shoulder_lift" class="ur5e_suction_large" range="-6.2831853 6.2831853"/>
            <geom class="ur5e_suction_drum" fromto="0 0 0.1 0 0 0.16" size="0.06" mass="2"/>
            <geom class="ur5e_suction_link" fromto="-0.05 0 0.138 -0.375 0 0.138" size="0.05" mass="4.058"/>
            <geom class="ur5e_suction_drum" fromto="-0.425 0 0.1 -0.425 0 0.16" size="0.055" mass="2"/>

            <!-- DH frame 2: a2 = -0.425. -->
            <body name="forearm_link" pos="-0.425 0 0" gravcomp="1">
              <joint name="elbow" class="ur5e_suction_large" range="-3.1415 2.1415"/>
              <geom class="ur5e_suction_drum" fromto="0 0 0 0 0 0.06" size="0.055" mass="1"/>
              <geom class="ur5e_suction_link" fromto="-0.05 0 0.007 -0.34 0 0.007" size="0.038" mass="1.846"/>

              <!-- DH frame 3: a3 = -0.3922. -->
              <body name="wrist_1_link" pos="-0.3922 0 0" gravcomp="1">
                <joint name="wrist_1" class="ur5e_suction_small" range="-6.2831853 6.2831853"/>
                <geom class="ur5e_suction_drum" fromto="0 0 0 0 0 0.075" size="0.04" mass="1.37"/>

                <!-- DH frame 4: d4 = 0.1333, alpha4 = pi/2. -->
                <body name="wrist_2_link" pos="0 0 0.1333" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                  <joint name="wrist_2" class="ur5e_suction_small" range="-6.2831853 6.2831853"/>
                  <geom class="ur5e_suction_drum" fromto="0 0 -0.04 0 0 0.05" size="0.04" mass="0.7"/>
                  <geom class="ur5e_suction_drum" fromto="0 -0.03 0.0997 0 0.05 0.0997" size="0.04" mass="0.6"/>

                  <!-- DH frame 5: d5 = 0.0997, alpha5 = -pi/2. -->
                  <body name="wrist_3_link" pos="0 0 0.0997" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                    <joint name="wrist_3" class="ur5e_suction_small" range="-6.2831853 6.2831853"/>
                    <geom class="ur5e_suction_cover" fromto="0 0 0.07 0 0 0.0996" size="0.04"
                          rgba="0.75 0.77 0.8 1" mass="0.365"/>
                    <!-- DH frame 6 = tool flange: d6 = 0.0996. -->
                    <site name="flange" pos="0 0 0.0996"/>

                    <!-- Suction tool, in flange coordinates (z = approach): coupling, body, bellows, disk. -->
                    <body name="suction_cup" pos="0 0 0.0996" gravcomp="1">
                      <geom class="ur5e_suction_tool" fromto="0 0 0 0 0 0.015" size="0.035" mass="0.08"/>
                      <geom class="ur5e_suction_tool" fromto="0 0 0.015 0 0 0.1" size="0.022" mass="0.12"/>
                      <geom class="ur5e_suction_tool" fromto="0 0 0.1 0 0 0.135" size="0.016"
                            rgba="0.35 0.35 0.36 1" mass="0.02"/>
                      <geom name="suction_disk" class="ur5e_suction_tool" fromto="0 0 0.135 0 0 0.15" size="0.02"
                            rgba="0.06 0.06 0.06 1" mass="0.01"/>

                      <!-- TCP on the face of the suction disk, 0.15 m beyond the flange. ee: z back toward
                           the wrist (= -flange z); x fixed (= flange y, same as the two-finger robot). -->
                      <body name="tcp" pos="0 0 0.15" quat="0 0.70710678 0.70710678 0" gravcomp="1">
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
  </worldbody>

  <actuator>
    <position name="rail" joint="rail" kp="20000" ctrlrange="-2.0 1.3"/>
    <position name="shoulder_pan" joint="shoulder_pan" class="ur5e_suction_large" ctrlrange="-6.2831853 6.2831853"/>
    <position name="shoulder_lift" joint="shoulder_lift" class="ur5e_suction_large" ctrlrange="-6.2831853 6.2831853"/>
    <position name="elbow" joint="elbow" class="ur5e_suction_large" ctrlrange="-3.1415 2.1415"/>
    <position name="wrist_1" joint="wrist_1" class="ur5e_suction_small" ctrlrange="-6.2831853 6.2831853"/>
    <position name="wrist_2" joint="wrist_2" class="ur5e_suction_small" ctrlrange="-6.2831853 6.2831853"/>
    <position name="wrist_3" joint="wrist_3" class="ur5e_suction_small" ctrlrange="-6.2831853 6.2831853"/>
  </actuator>
</mujoco>
