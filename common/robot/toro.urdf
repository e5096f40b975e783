<?xml version="1.0"?>
<!--
  toro.urdf: a TORO-like torque-controlled humanoid for toro-standup.

  Authored by hand for this project from the parameter sheet
  shared/robot/toro_reference_data.md (numbers only; no third-party URDF text).
  Every deviation from the sheet is listed, with its reason, in README.md next to this file.

  Units: m, rad, kg, kg m^2, N m, rad/s.  Frames at q = 0: x forward, y left, z up.
  Root: pelvis (floating base).  27 revolute joints, written in the project's joint order:
    right leg 6, left leg 6, waist 1, right arm 6, left arm 6, neck 2.
  Fixed joints (hands, soles, contact points, imu) come after the 27 revolute joints.
  Massless frame links have no <inertial> element.
-->
<robot name="toro">

  <!-- ===================================================================== links: trunk -->

  <link name="pelvis">
    <inertial>
      <origin xyz="-0.02538 -0.00035 -0.10772" rpy="0 0 0"/>
      <mass value="5.61746"/>
      <inertia ixx="0.05667416" iyy="0.01410099" izz="0.05191846"
               ixy="-0.0000604001" ixz="-0.001093337" iyz="-0.0000343105"/>
    </inertial>
    <!-- seat block: reaches down to just above the thighs so the robot sits on pelvis + thighs -->
    <visual>
      <origin xyz="-0.05 0 -0.16" rpy="0 0 0"/>
      <geometry><box size="0.20 0.18 0.28"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.05 0 -0.16" rpy="0 0 0"/>
      <geometry><box size="0.20 0.18 0.28"/></geometry>
    </collision>
  </link>

  <link name="torso">
    <inertial>
      <origin xyz="-0.07723 -0.00643 0.19452" rpy="0 0 0"/>
      <mass value="18.97943"/>
      <inertia ixx="0.3855858" iyy="0.3964879" izz="0.1987808"
               ixy="-0.008114826" ixz="0.03658901" iyz="0.01534332"/>
    </inertial>
    <visual>
      <origin xyz="-0.06 0 0.19" rpy="0 0 0"/>
      <geometry><box size="0.26 0.34 0.34"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.06 0 0.19" rpy="0 0 0"/>
      <geometry><box size="0.26 0.34 0.34"/></geometry>
    </collision>
  </link>

  <link name="neck">
    <inertial>
      <origin xyz="-0.01293 -0.00034 0.07212" rpy="0 0 0"/>
      <mass value="0.33644"/>
      <inertia ixx="0.0002923376" iyy="0.0003986288" izz="0.0002180134"
               ixy="-0.0000038209" ixz="0.0001039658" iyz="0.0000013502"/>
    </inertial>
  </link>

  <link name="head">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="2.45229"/>
      <inertia ixx="0.0048135662" iyy="0.0059177034" izz="0.0067590509"
               ixy="-0.0000203783" ixz="-0.0006221121" iyz="0.0000996016"/>
    </inertial>
    <!-- top of the sphere at head-frame z = 0.178, i.e. pelvis z = 0.5786 (sheet: 0.578 +- 0.02) -->
    <visual>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><sphere radius="0.10"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.078" rpy="0 0 0"/>
      <geometry><sphere radius="0.10"/></geometry>
    </collision>
  </link>

  <!-- ===================================================================== links: right leg -->

  <link name="r_hip_roll_link">
    <inertial>
      <origin xyz="0.01402 -0.00039 -0.08077" rpy="0 0 0"/>
      <mass value="2.77522"/>
      <inertia ixx="0.01322412" iyy="0.01282264" izz="0.00556608"
               ixy="-0.0002500743" ixz="-0.002233346" iyz="-0.0004034797"/>
    </inertial>
  </link>

  <link name="r_hip_pitch_link">
    <inertial>
      <origin xyz="-0.00044 -0.01348 -0.11811" rpy="0 0 0"/>
      <mass value="2.24505"/>
      <inertia ixx="0.01867677" iyy="0.01828768" izz="0.004139116"
               ixy="0.0000149158" ixz="-0.0000216283" iyz="0.002908895"/>
    </inertial>
  </link>

  <link name="r_thigh">
    <!-- CoM z corrected from +0.04757 (above the hip) to mid-segment -0.19995; see README -->
    <inertial>
      <origin xyz="-0.00018 0.01978 -0.19995" rpy="0 0 0"/>
      <mass value="2.62745"/>
      <inertia ixx="0.01818534" iyy="0.01779575" izz="0.004645829"
               ixy="0.0000220452" ixz="-0.0000193978" iyz="0.001847459"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.28"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.28"/></geometry>
    </collision>
  </link>

  <link name="r_shank">
    <inertial>
      <origin xyz="-0.00137 -0.00749 -0.16979" rpy="0 0 0"/>
      <mass value="5.70354"/>
      <inertia ixx="0.09048211" iyy="0.08919277" izz="0.01391873"
               ixy="0.0002627257" ixz="0.0006447136" iyz="0.009835946"/>
    </inertial>
    <visual>
      <origin xyz="0 0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.30"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.30"/></geometry>
    </collision>
  </link>

  <link name="r_ankle_roll_link">
    <inertial>
      <origin xyz="0.01428 0.0001 -0.00006" rpy="0 0 0"/>
      <mass value="0.39067"/>
      <inertia ixx="0.0005022947" iyy="0.0004818338" izz="0.0007966313"
               ixy="-0.0000013421" ixz="0.0000010653" iyz="0.0000001977"/>
    </inertial>
  </link>

  <link name="r_foot">
    <inertial>
      <origin xyz="0.02 0 -0.045" rpy="0 0 0"/>
      <mass value="1.4241951"/>
      <inertia ixx="0.0039254437" iyy="0.0056384521" izz="0.0049198016"
               ixy="-0.0000052044" ixz="0.0014223826" iyz="0.0000040064"/>
    </inertial>
    <!-- sole: 0.19 x 0.10 x 0.02, centred 0.04 ahead of the ankle, bottom face 0.100 below this frame -->
    <visual>
      <origin xyz="0.04 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.19 0.10 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.04 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.19 0.10 0.02"/></geometry>
    </collision>
  </link>

  <!-- ===================================================================== links: left leg -->

  <link name="l_hip_roll_link">
    <inertial>
      <origin xyz="0.01402 0.0004 -0.08039" rpy="0 0 0"/>
      <mass value="2.77522"/>
      <inertia ixx="0.01314185" iyy="0.0127404" izz="0.005566058"
               ixy="0.0002490634" ixz="-0.002216861" iyz="0.00038746"/>
    </inertial>
  </link>

  <link name="l_hip_pitch_link">
    <inertial>
      <origin xyz="0.00044 0.01348 -0.11811" rpy="0 0 0"/>
      <mass value="2.24505"/>
      <inertia ixx="0.01867677" iyy="0.01828768" izz="0.004139116"
               ixy="0.0000149158" ixz="0.0000216283" iyz="-0.002908895"/>
    </inertial>
  </link>

  <link name="l_thigh">
    <!-- CoM z corrected from +0.04757 (above the hip) to mid-segment -0.19995; see README -->
    <inertial>
      <origin xyz="0.00018 -0.01978 -0.19995" rpy="0 0 0"/>
      <mass value="2.62745"/>
      <inertia ixx="0.01818534" iyy="0.01779575" izz="0.004645829"
               ixy="0.0000220452" ixz="0.0000193978" iyz="-0.001847459"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.28"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.28"/></geometry>
    </collision>
  </link>

  <link name="l_shank">
    <inertial>
      <origin xyz="-0.00172 0.00752 -0.16973" rpy="0 0 0"/>
      <mass value="5.70354"/>
      <inertia ixx="0.09044663" iyy="0.08915879" izz="0.01390489"
               ixy="-0.0001614719" ixz="0.0007332664" iyz="-0.009818525"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.30"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.011 -0.20" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.30"/></geometry>
    </collision>
  </link>

  <link name="l_ankle_roll_link">
    <inertial>
      <origin xyz="0.01428 0.0001 -0.00006" rpy="0 0 0"/>
      <mass value="0.39067"/>
      <inertia ixx="0.0005022947" iyy="0.0004818338" izz="0.0007966313"
               ixy="-0.0000013421" ixz="0.0000010653" iyz="0.0000001977"/>
    </inertial>
  </link>

  <link name="l_foot">
    <inertial>
      <origin xyz="0.02 0 -0.045" rpy="0 0 0"/>
      <mass value="1.4241951"/>
      <inertia ixx="0.0039235265" iyy="0.0056313673" izz="0.0049161089"
               ixy="0.0000049045" ixz="0.0014182543" iyz="-0.0000046132"/>
    </inertial>
    <visual>
      <origin xyz="0.04 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.19 0.10 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.04 0 -0.09" rpy="0 0 0"/>
      <geometry><box size="0.19 0.10 0.02"/></geometry>
    </collision>
  </link>

  <!-- ===================================================================== links: right arm -->
  <!-- Right-arm frames as on the sheet: r_upper_arm .. r_wrist_flange have z pointing distally. -->

  <link name="r_shoulder_pitch_link">
    <inertial>
      <origin xyz="-0.01831 -0.0004571088 -0.0550082644" rpy="0 0 0"/>
      <mass value="2.23961"/>
      <inertia ixx="0.01634478" iyy="0.0168339022" izz="0.0042262898"
               ixy="-0.0000450521" ixz="0.0016914376" iyz="0.0000513506"/>
    </inertial>
  </link>

  <link name="r_shoulder_roll_link">
    <inertial>
      <origin xyz="-0.0171459632 0.01577 -0.0099223205" rpy="0 0 0"/>
      <mass value="1.09938"/>
      <inertia ixx="0.001948569" iyy="0.003212363" izz="0.002429879"
               ixy="-0.0002409816" ixz="-0.0004213554" iyz="-0.0001401085"/>
    </inertial>
  </link>

  <link name="r_upper_arm">
    <inertial>
      <origin xyz="-0.00241 -0.01018 0.201" rpy="0 0 0"/>
      <mass value="2.36291"/>
      <inertia ixx="0.0188188" iyy="0.01852735" izz="0.003504202"
               ixy="-0.0001558288" ixz="0.0007985828" iyz="0.002010361"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.20"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.20"/></geometry>
    </collision>
  </link>

  <link name="r_elbow_link">
    <inertial>
      <origin xyz="-0.01849 0.0167 0.02927" rpy="0 0 0"/>
      <mass value="0.7187"/>
      <inertia ixx="0.001366428" iyy="0.001383057" izz="0.001047353"
               ixy="-0.0001050223" ixz="-0.0001630621" iyz="-0.000300393"/>
    </inertial>
  </link>

  <link name="r_forearm">
    <inertial>
      <origin xyz="0.00052 0.0004 -0.11684" rpy="0 0 0"/>
      <mass value="2.27862"/>
      <inertia ixx="0.01797116" iyy="0.01830941" izz="0.002992619"
               ixy="-0.0000199261" ixz="0.0000759583" iyz="0.0006364064"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.20"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.20"/></geometry>
    </collision>
  </link>

  <link name="r_wrist_flange">
    <inertial>
      <origin xyz="0.0000334374 -0.00224402 -0.0512098" rpy="0 0 0"/>
      <mass value="0.28637472"/>
      <inertia ixx="0.0021686577" iyy="0.0032369857" izz="0.0015915745"
               ixy="-0.0000000609" ixz="-0.00000017" iyz="-0.0000011072"/>
    </inertial>
  </link>

  <!-- ===================================================================== links: left arm -->
  <!-- Left-arm frames as on the sheet: l_shoulder_roll_link .. l_wrist_flange have -y pointing distally. -->

  <link name="l_shoulder_pitch_link">
    <inertial>
      <origin xyz="-0.01831 0.0004570513 0.0550116361" rpy="0 0 0"/>
      <mass value="2.23961"/>
      <inertia ixx="0.01634394" iyy="0.0168330402" izz="0.0042263208"
               ixy="0.0000450567" ixz="-0.0016915732" iyz="0.0000513268"/>
    </inertial>
  </link>

  <link name="l_shoulder_roll_link">
    <inertial>
      <origin xyz="-0.01577 -0.01981 -0.00002" rpy="0 0 0"/>
      <mass value="1.09938"/>
      <inertia ixx="0.003212363" iyy="0.001703992" izz="0.002674456"
               ixy="0.0002787504" ixz="0.0000008467" iyz="-0.0000022644"/>
    </inertial>
  </link>

  <link name="l_upper_arm">
    <inertial>
      <origin xyz="0.01018 -0.20202 0.00219" rpy="0 0 0"/>
      <mass value="2.36291"/>
      <inertia ixx="0.01853119" iyy="0.003505793" izz="0.01881585"
               ixy="0.002005925" ixz="-0.0001209208" iyz="0.0007827924"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.16 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.05" length="0.20"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.16 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.05" length="0.20"/></geometry>
    </collision>
  </link>

  <link name="l_elbow_link">
    <inertial>
      <origin xyz="-0.01687 -0.02916 0.01849" rpy="0 0 0"/>
      <mass value="0.7187"/>
      <inertia ixx="0.001388076" iyy="0.001047851" izz="0.001372046"
               ixy="-0.0003019505" ixz="-0.0001053814" iyz="-0.0001648003"/>
    </inertial>
  </link>

  <link name="l_forearm">
    <inertial>
      <origin xyz="-0.0004 0.11684 0.00052" rpy="0 0 0"/>
      <mass value="2.27862"/>
      <inertia ixx="0.01830941" iyy="0.002992619" izz="0.01797116"
               ixy="0.0006364064" ixz="0.0000199261" iyz="-0.0000759583"/>
    </inertial>
    <visual>
      <origin xyz="0 0.15 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.045" length="0.20"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.15 0" rpy="1.5707963268 0 0"/>
      <geometry><cylinder radius="0.045" length="0.20"/></geometry>
    </collision>
  </link>

  <link name="l_wrist_flange">
    <inertial>
      <origin xyz="0.00224402 0.0512098 -0.0000334374" rpy="0 0 0"/>
      <mass value="0.28637472"/>
      <inertia ixx="0.0032369857" iyy="0.0015915745" izz="0.0021686577"
               ixy="-0.0000011072" ixz="0.0000000609" iyz="0.00000017"/>
    </inertial>
  </link>

  <!-- ===================================================================== revolute joints -->
  <!-- Left hip roll, hip yaw and ankle roll axes are sign-flipped w.r.t. the sheet so that the same +q
       gives mirrored motion on both legs (see README). -->

  <joint name="r_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="r_hip_roll_link"/>
    <origin xyz="0 -0.1 -0.125478968" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5708" upper="0.7854" effort="176" velocity="1.9199"/>
  </joint>

  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip_roll_link"/>
    <child link="r_hip_pitch_link"/>
    <origin xyz="0 -0.035 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="1.5708" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="r_hip_yaw" type="revolute">
    <parent link="r_hip_pitch_link"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.399900088" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.8326" effort="165" velocity="3.0718"/>
  </joint>

  <joint name="r_ankle_roll" type="revolute">
    <parent link="r_shank"/>
    <child link="r_ankle_roll_link"/>
    <origin xyz="0 0.02205 -0.4" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3403" upper="0.3403" effort="50" velocity="2.0944"/>
  </joint>

  <joint name="r_ankle_pitch" type="revolute">
    <parent link="r_ankle_roll_link"/>
    <child link="r_foot"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="165" velocity="3.0718"/>
  </joint>

  <joint name="l_hip_roll" type="revolute">
    <parent link="pelvis"/>
    <child link="l_hip_roll_link"/>
    <origin xyz="0 0.1 -0.125478968" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.5708" upper="0.7854" effort="176" velocity="1.9199"/>
  </joint>

  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip_roll_link"/>
    <child link="l_hip_pitch_link"/>
    <origin xyz="0 0.035 -0.12" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="1.5708" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="l_hip_yaw" type="revolute">
    <parent link="l_hip_pitch_link"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.399900088" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.8326" effort="165" velocity="3.0718"/>
  </joint>

  <joint name="l_ankle_roll" type="revolute">
    <parent link="l_shank"/>
    <child link="l_ankle_roll_link"/>
    <origin xyz="0 -0.02205 -0.4" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.3403" upper="0.3403" effort="50" velocity="2.0944"/>
  </joint>

  <joint name="l_ankle_pitch" type="revolute">
    <parent link="l_ankle_roll_link"/>
    <child link="l_foot"/>
    <origin xyz="0 0 -0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="0.7854" effort="165" velocity="3.0718"/>
  </joint>

  <joint name="waist_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="0 -0.259056355 0.355225022" rpy="1.0471975512 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0.05395 0 0" rpy="0 0 1.5707963268"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2618" upper="3.1416" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_upper_arm"/>
    <!-- rpy (-pi, -pi/3, -pi) on the sheet; written as the equivalent Ry(-2pi/3) -->
    <origin xyz="0 0 0" rpy="0 -2.0943951024 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8326" upper="1.8326" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm"/>
    <child link="r_elbow_link"/>
    <origin xyz="0 -0.03 0.3129" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="2.5831" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="r_wrist_yaw" type="revolute">
    <parent link="r_elbow_link"/>
    <child link="r_forearm"/>
    <origin xyz="-0.0115 0.03 0.3059" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5307" upper="2.0595" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="r_wrist_roll" type="revolute">
    <parent link="r_forearm"/>
    <child link="r_wrist_flange"/>
    <origin xyz="0 -0.014 0.056" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- effort 35 on both sides: the lower of the sheet's 35 (R) / 40 (L); see README -->
    <limit lower="-1.8326" upper="1.8326" effort="35" velocity="2.0944"/>
  </joint>

  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="l_shoulder_pitch_link"/>
    <origin xyz="0 0.259056355 0.355225022" rpy="2.0943951024 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_pitch_link"/>
    <child link="l_shoulder_roll_link"/>
    <origin xyz="0.05395 0 0" rpy="-0.5235987756 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2618" upper="3.1416" effort="100" velocity="2.7402"/>
  </joint>

  <joint name="l_shoulder_yaw" type="revolute">
    <parent link="l_shoulder_roll_link"/>
    <child link="l_upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8326" upper="1.8326" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm"/>
    <child link="l_elbow_link"/>
    <origin xyz="0.03 -0.3128 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="2.5831" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="l_wrist_yaw" type="revolute">
    <parent link="l_elbow_link"/>
    <child link="l_forearm"/>
    <origin xyz="-0.03 -0.3058 0.0115" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5307" upper="2.0595" effort="40" velocity="2.0944"/>
  </joint>

  <joint name="l_wrist_roll" type="revolute">
    <parent link="l_forearm"/>
    <child link="l_wrist_flange"/>
    <origin xyz="0.014 -0.056 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.8326" upper="1.8326" effort="35" velocity="2.0944"/>
  </joint>

  <joint name="neck_yaw" type="revolute">
    <parent link="torso"/>
    <child link="neck"/>
    <origin xyz="0.0548813 0 0.350559" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="8.4" velocity="4.7124"/>
  </joint>

  <joint name="neck_pitch" type="revolute">
    <parent link="neck"/>
    <child link="head"/>
    <origin xyz="-0.035 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.5708" effort="8.4" velocity="4.7124"/>
  </joint>

  <!-- ===================================================================== hands (fixed) -->
  <!-- Hand frames are pelvis-aligned at q = 0 on both sides (x forward, y left, z up); the hand hangs
       along -z.  1.75547018 kg each brings the total to 79.2 kg. Inertia: solid box 0.09 x 0.05 x 0.14. -->

  <link name="r_hand">
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="1.75547018"/>
      <inertia ixx="0.00323299" iyy="0.00405221" izz="0.00155067" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.14"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>

  <joint name="r_hand_mount" type="fixed">
    <parent link="r_wrist_flange"/>
    <child link="r_hand"/>
    <!-- inverse of the flange orientation [[0,-1,0],[-1,0,0],[0,0,-1]] -->
    <origin xyz="0 0 0" rpy="3.1415926536 0 -1.5707963268"/>
  </joint>

  <link name="l_hand">
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="1.75547018"/>
      <inertia ixx="0.00323299" iyy="0.00405221" izz="0.00155067" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.14"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.10" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>

  <joint name="l_hand_mount" type="fixed">
    <parent link="l_wrist_flange"/>
    <child link="l_hand"/>
    <!-- inverse of the flange orientation Rx(90 deg) -->
    <origin xyz="0 0 0" rpy="-1.5707963268 0 0"/>
  </joint>

  <!-- ===================================================================== named frames (massless) -->

  <link name="r_hand_contact"/>
  <joint name="r_hand_contact_joint" type="fixed">
    <parent link="r_hand"/>
    <child link="r_hand_contact"/>
    <origin xyz="0 0 -0.10" rpy="0 0 0"/>
  </joint>

  <link name="l_hand_contact"/>
  <joint name="l_hand_contact_joint" type="fixed">
    <parent link="l_hand"/>
    <child link="l_hand_contact"/>
    <origin xyz="0 0 -0.10" rpy="0 0 0"/>
  </joint>

  <link name="r_sole"/>
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0.04 0 -0.10" rpy="0 0 0"/>
  </joint>

  <link name="l_sole"/>
  <joint name="l_sole_joint" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0.04 0 -0.10" rpy="0 0 0"/>
  </joint>

  <link name="imu"/>
  <joint name="imu_joint" type="fixed">
    <parent link="pelvis"/>
    <child link="imu"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

</robot>
