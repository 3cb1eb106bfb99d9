<!--
  branched.xml : PIPER dynamics-oracle test model.
  A branched kinematic tree in radians: a torso with two joints (slide + hinge),
  three branches of 3-4 links built from hinge / slide joints, several bodies with
  more than one joint, non-unit / non-trivial body quats, off-diagonal inertias
  (fullinertia), armature, damping, stiffness + springref, and `ref` on joints.
  Non-default gravity vector so the gravity direction matters.
-->
<mujoco model="branched">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" gravity="0.3 -0.2 -9.7"/>

  <default>
    <joint damping="0.05" armature="0.002"/>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.8 1"/>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <site name="world_site" pos="0.1 0.2 0.3" quat="0.9 0.1 -0.2 0.3"/>

    <body name="torso" pos="0 0 1.0" quat="0.98 0.05 0.1 -0.15">
      <inertial pos="0.01 -0.02 0.05" mass="4.0" fullinertia="0.12 0.10 0.08 0.01 -0.005 0.003"/>
      <joint name="torso_slide" type="slide" axis="0 0 1" damping="2.0" stiffness="50" springref="0.05"
             armature="0.1" range="-0.2 0.2"/>
      <joint name="torso_yaw" type="hinge" pos="0 0 -0.05" axis="0.1 0.2 1" damping="0.3" ref="0.2"/>
      <geom type="box" size="0.1 0.08 0.15"/>
      <site name="torso_site" pos="0.05 0.05 0.1" euler="0.1 0.2 0.3"/>

      <!-- branch A : 4 links, the second link has two hinges -->
      <body name="a1" pos="0.15 0.05 0.1" quat="2 0 0 1">
        <inertial pos="0.1 0 0" mass="1.2" fullinertia="0.010 0.020 0.018 0.001 0.002 -0.0015"/>
        <joint name="a1_hinge" type="hinge" axis="0 1 0" range="-1.5 1.2" stiffness="3" springref="0.3"
               armature="0.02"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.03"/>
        <body name="a2" pos="0.2 0 0" axisangle="1 1 0 0.7">
          <inertial pos="0.08 0.01 -0.01" mass="0.9" diaginertia="0.008 0.006 0.004" quat="0.8 0.3 0.2 0.1"/>
          <joint name="a2_hinge_z" type="hinge" axis="0 0 1" range="-2 2" ref="0.4" damping="0.12"/>
          <joint name="a2_hinge_x" type="hinge" pos="0.02 0 0" axis="1 0 0" stiffness="1.5" springref="-0.2"
                 armature="0.01"/>
          <geom type="capsule" fromto="0 0 0 0.16 0 0" size="0.025"/>
          <body name="a3" pos="0.16 0 0" euler="0.3 -0.2 0.5">
            <inertial pos="0.05 0 0" mass="0.6" fullinertia="0.003 0.004 0.0035 0.0004 -0.0003 0.0002"/>
            <joint name="a3_slide" type="slide" axis="1 0 0" range="-0.05 0.1" damping="1.0" stiffness="20"
                   springref="0.02" ref="0.01"/>
            <geom type="box" size="0.05 0.02 0.02" pos="0.05 0 0"/>
            <body name="a4" pos="0.1 0 0" xyaxes="0 1 0 -1 0 0.2">
              <inertial pos="0.03 0.0 0.01" mass="0.3" fullinertia="0.001 0.0012 0.0008 0.0001 0.00005 -0.00007"/>
              <joint name="a4_hinge" type="hinge" axis="0 1 1" damping="0.02"/>
              <geom type="sphere" size="0.03" pos="0.03 0 0"/>
              <site name="a_tip" pos="0.06 0.01 0.0" zaxis="1 0 1"/>
            </body>
          </body>
        </body>
      </body>

      <!-- branch B : 3 links; the first link has a hinge and a slide -->
      <body name="b1" pos="-0.15 0.05 0.1" quat="0.7 0 0.7 0.1">
        <inertial pos="0 0 0.08" mass="1.0" fullinertia="0.009 0.0085 0.004 -0.0008 0.0006 0.0011"/>
        <joint name="b1_hinge" type="hinge" axis="1 0 0" ref="-0.3" stiffness="2" springref="0.1"/>
        <joint name="b1_slide" type="slide" pos="0 0 0.02" axis="0 1 0" range="-0.1 0.1" armature="0.05"/>
        <geom type="cylinder" fromto="0 0 0 0 0 0.16" size="0.03"/>
        <body name="b2" pos="0 0 0.16" quat="0.9 -0.2 0.3 0.1">
          <inertial pos="0 0.02 0.06" mass="0.7" fullinertia="0.004 0.005 0.002 0.0003 -0.0002 0.0004"/>
          <joint name="b2_hinge" type="hinge" axis="0 1 0" range="-2.5 0.5" damping="0.2"/>
          <geom type="capsule" fromto="0 0 0 0 0.02 0.12" size="0.02"/>
          <body name="b3" pos="0 0.02 0.12">
            <inertial pos="0.01 0 0.03" mass="0.25" diaginertia="0.0006 0.0005 0.0003"/>
            <joint name="b3_hinge" type="hinge" pos="0 0 0.01" axis="1 0 0" damping="0.03" armature="0.005"/>
            <joint name="b3_slide" type="slide" axis="0 0 1" stiffness="10" springref="-0.01"/>
            <geom type="box" size="0.02 0.02 0.03" pos="0 0 0.03"/>
            <site name="b_tip" pos="0 0 0.06"/>
          </body>
        </body>
      </body>

      <!-- branch C : 3 hinges hanging down -->
      <body name="c1" pos="0 -0.1 -0.15" euler="3.1 0.1 0">
        <inertial pos="0 0 0.1" mass="1.5" fullinertia="0.02 0.021 0.005 0.001 0.0007 -0.0009"/>
        <joint name="c1_hinge" type="hinge" axis="1 0 0" range="-0.8 0.8" stiffness="4" armature="0.03"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.035"/>
        <body name="c2" pos="0 0 0.2" quat="0.95 0 0 0.31">
          <inertial pos="0 0 0.09" mass="1.0" fullinertia="0.012 0.011 0.003 -0.0005 0.0004 0.0003"/>
          <joint name="c2_hinge" type="hinge" axis="0 1 0" range="-1.0 2.0" ref="0.5" springref="0.6" stiffness="1"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.18" size="0.03"/>
          <body name="c3" pos="0 0 0.18" axisangle="0 0 1 -1.2">
            <inertial pos="0.02 0.01 0.05" mass="0.4" fullinertia="0.0015 0.0014 0.0007 0.0001 -0.0002 0.00015"/>
            <joint name="c3_hinge" type="hinge" axis="1 0.5 0" damping="0.1"/>
            <geom type="ellipsoid" size="0.03 0.04 0.06" pos="0.02 0.01 0.05"/>
            <site name="c_tip" pos="0.02 0.01 0.11" quat="0.5 0.5 0.5 0.5"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="torso" body2="a1"/>
  </contact>

  <equality>
    <weld name="unused_weld" body1="a4" body2="b3" active="false"/>
  </equality>

  <actuator>
    <motor name="m_torso_yaw" joint="torso_yaw" gear="10" ctrlrange="-1 1"/>
    <position name="p_a1" joint="a1_hinge" kp="20" ctrlrange="-1.5 1.2"/>
  </actuator>

  <sensor>
    <jointpos name="s_a1" joint="a1_hinge"/>
    <framepos name="s_a_tip" objtype="site" objname="a_tip"/>
  </sensor>
</mujoco>
