<?xml version="1.0"?>
<!--
  The set-up that Yamamura & Maru's eq. 4-5 imply ("Positioning control of the leg of the
  humanoid robot by linear visual servoing", section 2.3; docs/model.md derives it and compares
  it with Table 1). Lengths in m. In the paper's head frame H (x to the right along the
  baseline, y forward, z up, origin midway between the cameras):
    cameras at x = +-E, E = 0.085 (half baseline), Helmholtz: a common tilt alpha_D about the
      baseline, then each camera pans (alpha_L, alpha_R) about its own tilted vertical axis;
    the chain's first joint at S = (0.365, 0.125, -0.180): right of, in front of and below the
      camera midpoint;
    tip = S + Rx(-j0) Rz(j1) Rx(-j3) [L1 ex + Rz(j2) L2 ex], L1 = 0.450, L2 = 0.710:
      j0 about an axis parallel to the baseline through S (j0 > 0 tilts the chain's plane down),
      j1 about the head's vertical through S (j1 = 0: the first link points straight to the
      right, j1 > 0 swings it forward), j3 about the first link's own axis (right-handed about the
      direction from the first link's end back to S: j3 > 0 turns the second link down out of
      the chain's plane, toward Table 2's region below S; eq. 4-5 hold at j3 = 0 and do not fix
      this axis), j2 parallel to j1 at the end of the first link
      (j2 = 0: straight, j2 > 0 bends further forward), the tip marker L2 beyond j2.
  REP 103 here: base_link = H at zero neck angles with x forward (H's y), y left (H's -x), z up;
  the first joint's frame is H's orientation again (yaw -90 deg), so its axes are H's.
  Camera optical frames REP 103 optical (z forward, x right, y down).
  Angle signs as the paper's eq. 1-2 take them: pan joints turn the view to the right for
  positive angles (axis -z), tilt joints (camera_tilt = alpha_D, neck_tilt) turn it UP for
  positive angles (axis -y), so a point below the eyes has delta < 0.
  Joint names are the project's interface (lvs_ros/core/kinematics.py), kept from the leg
  presets although here j0 tilts and j1 swings: j0_hip_yaw = j0, j1_hip_pitch = j1,
  j3_hip_rotation = j3, j2_knee_pitch = j2. The limits contain the region of eq. 3 and Table 2's
  region scaled to this chain (docs/model.md). Every angle of the fit is unchanged when all
  lengths are scaled together (E = 0.050 with every length x 50/85 gives the same R and C).
  The neck pans and tilts about the camera midpoint (held at 0 for the fits).
  This file is the one source of this preset's geometry for the kinematics, the offline fit
  and the simulation.
-->
<robot name="lvs_leg_eye_paper">
  <material name="grey"><color rgba="0.55 0.55 0.6 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.25 1"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>
  <material name="yellow"><color rgba="1.0 0.9 0.0 1"/></material>

  <!-- base_link: the camera midpoint at zero neck angles; the body below and behind it -->
  <link name="base_link">
    <visual>
      <origin xyz="-0.12 0 -0.50" rpy="0 0 0"/>
      <geometry><box size="0.2 0.5 0.6"/></geometry>
      <material name="grey"/>
    </visual>
    <inertial>
      <origin xyz="-0.12 0 -0.50" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="1.5" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="0.7"/>
    </inertial>
  </link>

  <!-- ===== the chain: j0 (tilt about the baseline's direction), j1 (about the vertical),
       j3 (about the first link), j2 (parallel to j1 at the end of the first link) ===== -->
  <joint name="j0_hip_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="hip_yaw_link"/>
    <origin xyz="0.125 -0.365 -0.180" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.0" upper="1.6" effort="100" velocity="3.0"/>
  </joint>
  <link name="hip_yaw_link">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <joint name="j1_hip_pitch" type="revolute">
    <parent link="hip_yaw_link"/>
    <child link="hip_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="2.2" effort="100" velocity="3.0"/>
  </joint>
  <link name="hip_pitch_link">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <joint name="j3_hip_rotation" type="revolute">
    <parent link="hip_pitch_link"/>
    <child link="thigh_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.3" upper="1.6" effort="100" velocity="3.0"/>
  </joint>
  <link name="thigh_link">
    <visual>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.450"/></geometry>
      <material name="white"/>
    </visual>
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>

  <joint name="j2_knee_pitch" type="revolute">
    <parent link="thigh_link"/>
    <child link="shank_link"/>
    <origin xyz="0.450 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="2.6" effort="100" velocity="3.0"/>
  </joint>
  <link name="shank_link">
    <visual>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.22 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.44"/></geometry>
      <material name="blue"/>
    </visual>
    <inertial>
      <origin xyz="0.355 0 0" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.15"/>
    </inertial>
  </link>

  <!-- the yellow marker at the end tip: its origin is the servoed point. The second link's
       visual stops three marker radii short of it and the marker is wider than the link, so
       the link does not hide the marker from the head cameras. -->
  <joint name="tip_marker_joint" type="fixed">
    <parent link="shank_link"/>
    <child link="tip_marker"/>
    <origin xyz="0.710 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip_marker">
    <visual>
      <geometry><sphere radius="0.09"/></geometry>
      <material name="yellow"/>
    </visual>
  </link>

  <!-- ===== head: neck pan and tilt about the camera midpoint, then a camera bar that tilts both
       cameras about the baseline (alpha_D, positive up) and two cameras at +-E on it, each
       panning about the bar's (tilted) vertical (alpha_L, alpha_R, positive right) with its
       optical centre on its pan axis: a Helmholtz head ===== -->
  <joint name="neck_pan" type="revolute">
    <parent link="base_link"/>
    <child link="neck_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="2.0"/>
  </joint>
  <link name="neck_link">
    <inertial><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <joint name="neck_tilt" type="revolute">
    <parent link="neck_link"/>
    <child link="head_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="0.6" effort="10" velocity="2.0"/>
  </joint>
  <link name="head_link">
    <visual>
      <origin xyz="-0.08 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.08 0.24 0.10"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <joint name="camera_tilt" type="revolute">
    <parent link="head_link"/>
    <child link="camera_bar_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5" upper="0.8" effort="5" velocity="2.0"/>
  </joint>
  <link name="camera_bar_link">
    <visual>
      <origin xyz="-0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.20 0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial><mass value="0.2"/><inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
  </link>

  <joint name="left_camera_pan" type="revolute">
    <parent link="camera_bar_link"/>
    <child link="left_camera_link"/>
    <origin xyz="0 0.085 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="5" velocity="2.0"/>
  </joint>
  <link name="left_camera_link">
    <inertial><mass value="0.05"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="left_camera_optical_joint" type="fixed">
    <parent link="left_camera_link"/>
    <child link="left_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="left_camera_optical_frame"/>

  <joint name="right_camera_pan" type="revolute">
    <parent link="camera_bar_link"/>
    <child link="right_camera_link"/>
    <origin xyz="0 -0.085 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.2" upper="1.2" effort="5" velocity="2.0"/>
  </joint>
  <link name="right_camera_link">
    <inertial><mass value="0.05"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="right_camera_optical_joint" type="fixed">
    <parent link="right_camera_link"/>
    <child link="right_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="right_camera_optical_frame"/>
</robot>
