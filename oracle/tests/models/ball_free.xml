<!--
  ball_free.xml : PIPER dynamics-oracle test model.
  * "base": child of world with a free joint (written as <joint type="free">, with
    stiffness and damping; its `pos` attribute is deliberately set and MuJoCo ignores
    it: free-joint anchors are forced to the body origin) carrying a chain below it.
  * "mix_hsb": one body with hinge, slide, ball joints in that order.
  * "mix_bs" : one body with ball first, then a slide. (MuJoCo 3.11 rejects a ball
    followed by a hinge or ball in the same body: "ball followed by rotation in body".)
  * "ball_only": a ball joint alone (with stiffness).
  * "puck": a second free body, written with the <freejoint/> element.
  Damping on every joint. Angles in radians.
-->
<mujoco model="ball_free">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>

  <default>
    <joint damping="0.1"/>
    <geom contype="0" conaffinity="0" density="800"/>
  </default>

  <worldbody>
    <light pos="0 0 3"/>
    <body name="base" pos="0.1 -0.2 0.8" quat="0.9 0.1 0.3 -0.2">
      <joint name="base_free" type="free" pos="0.05 0.02 0.0" stiffness="5.0" damping="0.4" armature="0.01"/>
      <inertial pos="0.02 0.01 -0.03" mass="3.0" fullinertia="0.05 0.04 0.03 0.004 -0.003 0.002"/>
      <geom type="box" size="0.12 0.1 0.05"/>
      <site name="base_site" pos="0.1 0 0.05"/>

      <body name="mix_hsb" pos="0 0 -0.1" euler="0.2 -0.1 0.4">
        <inertial pos="0.01 0 -0.1" mass="1.0" fullinertia="0.01 0.011 0.004 0.0006 -0.0004 0.0005"/>
        <joint name="hsb_hinge" type="hinge" pos="0 0 0.01" axis="1 0 0" range="-1 1" damping="0.2"
               stiffness="2" armature="0.01"/>
        <joint name="hsb_slide" type="slide" pos="0 0 0" axis="0 0.6 0.8" range="-0.05 0.05" damping="1.5"/>
        <joint name="hsb_ball" type="ball" pos="0.01 -0.02 0.0" damping="0.05" armature="0.003"/>
        <geom type="capsule" fromto="0 0 0 0.02 0 -0.2" size="0.03"/>

        <body name="mix_bs" pos="0.02 0 -0.2" quat="0.6 0.0 0.8 0.0">
          <inertial pos="0 0.01 -0.08" mass="0.6" fullinertia="0.005 0.0055 0.002 -0.0003 0.0002 0.0004"/>
          <joint name="bs_ball" type="ball" pos="0 0 0.005" damping="0.07" stiffness="0.8"/>
          <joint name="bs_slide" type="slide" pos="0.01 0 -0.02" axis="0 1 0.2" damping="0.15" range="-0.04 0.06"/>
          <geom type="capsule" fromto="0 0 0 0 0.01 -0.16" size="0.025"/>

          <body name="ball_only" pos="0 0.01 -0.16" axisangle="0.3 0.2 1 0.8">
            <inertial pos="0.0 0.0 -0.05" mass="0.3" diaginertia="0.0009 0.0008 0.0004" quat="0.9 0.2 0.1 0.3"/>
            <joint name="ball_alone" type="ball" stiffness="1.2" damping="0.03" armature="0.002"/>
            <geom type="sphere" size="0.04" pos="0 0 -0.05"/>
            <site name="ball_tip" pos="0.0 0.02 -0.09" euler="0.1 0.2 0.3"/>

            <body name="tail" pos="0 0 -0.1">
              <inertial pos="0.04 0 0" mass="0.15" diaginertia="0.0002 0.0003 0.0003"/>
              <joint name="tail_hinge" type="hinge" axis="0 0 1" damping="0.01" springref="0.5" stiffness="0.3"/>
              <geom type="capsule" fromto="0 0 0 0.08 0 0" size="0.015"/>
              <site name="tail_tip" pos="0.08 0 0"/>
            </body>
          </body>
        </body>
      </body>

      <body name="side" pos="0.1 0.12 0" zaxis="0 1 0.3">
        <inertial pos="0 0 0.05" mass="0.4" diaginertia="0.0011 0.001 0.0003"/>
        <joint name="side_hinge" type="hinge" axis="1 0 0" damping="0.05" ref="0.25"/>
        <geom type="cylinder" fromto="0 0 0 0 0 0.1" size="0.02"/>
        <site name="side_tip" pos="0 0 0.1"/>
      </body>
    </body>

    <body name="puck" pos="0.6 0.4 0.2" euler="0 0 0.7">
      <freejoint name="puck_free"/>
      <geom type="cylinder" size="0.05 0.02"/>
      <site name="puck_site" pos="0.03 0.0 0.02"/>
    </body>
  </worldbody>
</mujoco>
