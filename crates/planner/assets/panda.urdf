<?xml version="1.0"?>
<!--
  Franka Emika Panda, written for the taxpolicy planner from the published
  franka_description kinematics (joint origins, axes, limits). Masses and
  inertias are approximate (after the published identification values).
  Collision geometry is primitives only (capsules, boxes) enclosing each link
  with a few millimetres of margin; link1 stays above the base plane (z >= 0)
  because the simulator mounts the base on a table. No meshes.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041 0 0.05" rpy="0 0 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.00315" ixy="0" ixz="0" iyy="0.00388" iyz="0" izz="0.00429"/>
    </inertial>
    <collision>
      <origin xyz="-0.05 0 0.075" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.07" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.0039 0.0021 -0.175" rpy="0 0 0"/>
      <mass value="4.97"/>
      <inertia ixx="0.7034" ixy="0" ixz="0" iyy="0.7066" iyz="0" izz="0.0091"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.0031 -0.0287 0.0035" rpy="0 0 0"/>
      <mass value="0.647"/>
      <inertia ixx="0.0080" ixy="0" ixz="0" iyy="0.0281" iyz="0" izz="0.0260"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.0275 0.0393 -0.0665" rpy="0 0 0"/>
      <mass value="3.229"/>
      <inertia ixx="0.0372" ixy="0" ixz="0" iyy="0.0362" iyz="0" izz="0.0108"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.0532 0.1044 0.0275" rpy="0 0 0"/>
      <mass value="3.588"/>
      <inertia ixx="0.0259" ixy="0" ixz="0" iyy="0.0196" iyz="0" izz="0.0283"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.0120 0.0411 -0.0384" rpy="0 0 0"/>
      <mass value="1.226"/>
      <inertia ixx="0.0355" ixy="0" ixz="0" iyy="0.0295" iyz="0" izz="0.0086"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><capsule radius="0.065" length="0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><capsule radius="0.03" length="0.14"/></geometry>
    </collision>
  </link>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.0601 -0.0141 -0.0105" rpy="0 0 0"/>
      <mass value="1.667"/>
      <inertia ixx="0.0020" ixy="0" ixz="0" iyy="0.0044" iyz="0" izz="0.0054"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><capsule radius="0.055" length="0.08"/></geometry>
    </collision>
  </link>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.0105 -0.0043 0.0616" rpy="0 0 0"/>
      <mass value="0.736"/>
      <inertia ixx="0.0125" ixy="0" ixz="0" iyy="0.0100" iyz="0" izz="0.0048"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.14"/></geometry>
    </collision>
  </link>
  <link name="panda_link8"/>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.07 0.215 0.07"/></geometry>
    </collision>
  </link>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.01 0.02" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-6" ixy="0" ixz="0" iyy="2.375e-6" iyz="0" izz="7.5e-7"/>
    </inertial>
    <collision>
      <origin xyz="0 0.0105 0.03" rpy="0 0 0"/>
      <geometry><box size="0.024 0.023 0.055"/></geometry>
    </collision>
  </link>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 -0.01 0.02" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-6" ixy="0" ixz="0" iyy="2.375e-6" iyz="0" izz="7.5e-7"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.0105 0.03" rpy="0 0 0"/>
      <geometry><box size="0.024 0.023 0.055"/></geometry>
    </collision>
  </link>
  <link name="panda_hand_tcp"/>

  <joint name="panda_joint1" type="revolute">
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.1750"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <mimic joint="panda_finger_joint1"/>
  </joint>
</robot>
