<?xml version="1.0"?>
<!--
  urdf_arm.urdf : PIPER dynamics-oracle test model (URDF, loaded directly by MuJoCo 3.11).
  revolute / continuous / prismatic / fixed joints, joint origin xyz+rpy, non-unit axis,
  limits, dynamics damping + friction, inertial origin xyz+rpy with full inertia
  (off-diagonals), a link without <inertial> (inertia from its collision geom),
  a massless fixed "frame" link. See oracle/tests/fixtures/PROVENANCE.md for what
  MuJoCo 3.11 does with it (fixed joints, fusestatic, inertial rpy).
-->
<robot name="urdf_arm">
  <mujoco>
    <compiler discardvisual="true" fusestatic="false"/>
  </mujoco>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.08"/>
    </inertial>
    <visual><geometry><cylinder radius="0.1" length="0.1"/></geometry></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.1" length="0.1"/></geometry></collision>
  </link>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.01 -0.005 0.06" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.012" ixy="0.0004" ixz="-0.0006" iyy="0.011" iyz="0.0003" izz="0.006"/>
    </inertial>
    <collision><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><box size="0.08 0.08 0.12"/></geometry></collision>
  </link>

  <link name="upper_link">
    <inertial>
      <origin xyz="0.15 0.0 0.01" rpy="0.1 -0.2 0.3"/>
      <mass value="1.5"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0.0002" iyy="0.015" iyz="-0.0001" izz="0.014"/>
    </inertial>
    <collision><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.03" length="0.3"/></geometry></collision>
  </link>

  <link name="slider_link">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0008" ixy="0.00005" ixz="0" iyy="0.0012" iyz="0.00002" izz="0.0011"/>
    </inertial>
    <collision><origin xyz="0.05 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.04 0.04"/></geometry></collision>
  </link>

  <!-- attached to slider_link by a FIXED joint -->
  <link name="mount_link">
    <inertial>
      <origin xyz="0.02 0.01 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="-0.00001" ixz="0.00002" iyy="0.00025" iyz="0" izz="0.00022"/>
    </inertial>
  </link>

  <link name="wrist_link">
    <inertial>
      <origin xyz="0.0 0.0 0.04" rpy="0.5 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0006" ixy="0.00003" ixz="-0.00002" iyy="0.0005" iyz="0.00004" izz="0.0002"/>
    </inertial>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>

  <!-- no <inertial>: MuJoCo infers mass/inertia from the collision box (density 1000) -->
  <link name="tool_link">
    <collision><origin xyz="0 0 0.02" rpy="0 0 0.3"/><geometry><box size="0.04 0.02 0.04"/></geometry></collision>
  </link>

  <!-- massless frame link (no inertial, no geometry), fixed to base_link -->
  <link name="camera_frame"/>

  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="2"/>
    <dynamics damping="0.8" friction="0.1"/>
  </joint>

  <joint name="shoulder_lift" type="continuous">
    <parent link="shoulder_link"/><child link="upper_link"/>
    <origin xyz="0.0 0.02 0.12" rpy="0.1 0.2 -0.1"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.5"/>
  </joint>

  <joint name="extend" type="prismatic">
    <parent link="upper_link"/><child link="slider_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.15" effort="100" velocity="0.5"/>
    <dynamics damping="3.0"/>
  </joint>

  <joint name="mount_fixed" type="fixed">
    <parent link="slider_link"/><child link="mount_link"/>
    <origin xyz="0.1 0 0" rpy="0 0.3 0"/>
  </joint>

  <joint name="wrist" type="revolute">
    <parent link="mount_link"/><child link="wrist_link"/>
    <origin xyz="0.04 0 0" rpy="-0.2 0 0.5"/>
    <axis xyz="1 1 0"/>
    <limit lower="-1.0" upper="1.5" effort="10" velocity="3"/>
    <dynamics damping="0.1"/>
  </joint>

  <joint name="tool_fixed" type="fixed">
    <parent link="wrist_link"/><child link="tool_link"/>
    <origin xyz="0 0 0.07" rpy="0.3 0.2 0.1"/>
  </joint>

  <joint name="camera_fixed" type="fixed">
    <parent link="base_link"/><child link="camera_frame"/>
    <origin xyz="0.1 0 0.2" rpy="0 0.5 0"/>
  </joint>
</robot>
