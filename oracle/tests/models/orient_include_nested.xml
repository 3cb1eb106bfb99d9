<!-- Included by orient_include.xml (inside body "slider_base"). -->
<mujoco>
  <body name="pendulum" pos="0.05 0 -0.03" axisangle="1 0 0 -25">
    <inertial pos="0 0 -0.1" mass="0.4" diaginertia="0.002 0.0021 0.0003" axisangle="0 0 1 35"/>
    <joint name="pend_ball" type="ball" range="0 60" damping="0.02" stiffness="0.3"/>
    <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.015"/>
    <site name="pend_tip" pos="0 0 -0.2" euler="0 45 0"/>
  </body>
</mujoco>
