<?xml version="1.0"?>
<!-- A three-finger hand whose fingers point along +z of its root link, as many robot hands are
     described (the palm faces up, link frames have z along the link).  Used by
     programs/urdf_upright_hand.dex, which mounts it upside down in the hand frame.

     palm_link: the root; a disc of radius 45 mm and 25 mm thickness, its top face at z = 25 mm.
     Finger F (index, middle, thumb at azimuth 90, 210, 330 deg about z) has its base on a
     circle of radius 35 mm on the palm's top face; its base frame has x tangential, y radially
     outward, z up (yaw = azimuth - 90 deg).  Joints: F_abduction about y (radial), then
     F_proximal and F_distal about x (tangential; positive flexion curls the finger toward the
     palm axis), 10 mm and 50 mm apart along z.  F_distal_link has no tip link: the fingertip
     hemisphere (radius 8 mm) is centred 40 mm along its z axis. -->
<robot name="upright_hand">
  <material name="steel"><color rgba="0.55 0.58 0.62 1"/></material>
  <material name="rubber"><color rgba="0.15 0.15 0.15 1"/></material>
  <link name="palm_link">
    <inertial>
      <origin xyz="0 0 0.0125" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000195417" ixy="0" ixz="0" iyy="0.000195417" iyz="0" izz="0.000354375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.025"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.025"/></geometry>
    </collision>
  </link>
  <joint name="index_abduction" type="revolute">
    <parent link="palm_link"/>
    <child link="index_base_link"/>
    <origin xyz="0 0.035 0.025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4" upper="0.4" effort="1.5" velocity="3"/>
  </joint>
  <link name="index_base_link">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.05833e-07" ixy="0" ixz="0" iyy="2.05833e-07" iyz="0" izz="2.45e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="index_proximal" type="revolute">
    <parent link="index_base_link"/>
    <child link="index_proximal_link"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="1.6" effort="1.5" velocity="3"/>
  </joint>
  <link name="index_proximal_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="6.73e-06" ixy="0" ixz="0" iyy="6.73e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="index_distal" type="revolute">
    <parent link="index_proximal_link"/>
    <child link="index_distal_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.8" effort="1" velocity="3"/>
  </joint>
  <link name="index_distal_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="3.73333e-06" ixy="0" ixz="0" iyy="3.73333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="middle_abduction" type="revolute">
    <parent link="palm_link"/>
    <child link="middle_base_link"/>
    <origin xyz="-0.030310889 -0.0175 0.025" rpy="0 0 2.094395102"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4" upper="0.4" effort="1.5" velocity="3"/>
  </joint>
  <link name="middle_base_link">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.05833e-07" ixy="0" ixz="0" iyy="2.05833e-07" iyz="0" izz="2.45e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="middle_proximal" type="revolute">
    <parent link="middle_base_link"/>
    <child link="middle_proximal_link"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="1.6" effort="1.5" velocity="3"/>
  </joint>
  <link name="middle_proximal_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="6.73e-06" ixy="0" ixz="0" iyy="6.73e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="middle_distal" type="revolute">
    <parent link="middle_proximal_link"/>
    <child link="middle_distal_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.8" effort="1" velocity="3"/>
  </joint>
  <link name="middle_distal_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="3.73333e-06" ixy="0" ixz="0" iyy="3.73333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
  <joint name="thumb_abduction" type="revolute">
    <parent link="palm_link"/>
    <child link="thumb_base_link"/>
    <origin xyz="0.030310889 -0.0175 0.025" rpy="0 0 -2.094395102"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4" upper="0.4" effort="1.5" velocity="3"/>
  </joint>
  <link name="thumb_base_link">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.05833e-07" ixy="0" ixz="0" iyy="2.05833e-07" iyz="0" izz="2.45e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="thumb_proximal" type="revolute">
    <parent link="thumb_base_link"/>
    <child link="thumb_proximal_link"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="1.6" effort="1.5" velocity="3"/>
  </joint>
  <link name="thumb_proximal_link">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="6.73e-06" ixy="0" ixz="0" iyy="6.73e-06" iyz="0" izz="9.6e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="thumb_distal" type="revolute">
    <parent link="thumb_proximal_link"/>
    <child link="thumb_distal_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.8" effort="1" velocity="3"/>
  </joint>
  <link name="thumb_distal_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="3.73333e-06" ixy="0" ixz="0" iyy="3.73333e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
    </collision>
  </link>
</robot>
