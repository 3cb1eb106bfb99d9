<!--
  euler_extrinsic.xml : PIPER dynamics-oracle test model.
  eulerseq="XYZ" (uppercase = extrinsic / fixed axes: each rotation PRE-multiplies),
  angle="radian". Euler angles on bodies, geoms, inertials, sites and a frame.
-->
<mujoco model="euler_extrinsic">
  <compiler angle="radian" eulerseq="XYZ"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <frame pos="0 0 0.3" euler="0.1 0.2 0.3">
      <body name="e1" pos="0.1 0 0.2" euler="0.5 -0.4 1.1">
        <inertial pos="0.05 0.01 0" mass="0.8" diaginertia="0.004 0.003 0.002" euler="0.3 0.2 -0.6"/>
        <joint name="e1_h" type="hinge" axis="1 0 0" damping="0.1"/>
        <geom type="box" size="0.05 0.03 0.02" euler="0.2 0.7 -0.3"/>
        <body name="e2" pos="0.1 0 0" euler="-1.2 0.3 0.9">
          <joint name="e2_h" type="hinge" axis="0 1 0" range="-1 1" damping="0.1"/>
          <geom type="capsule" size="0.02 0.05" pos="0.05 0 0" euler="0 1.5707963267948966 0"/>
          <site name="e2_tip" pos="0.1 0 0" euler="0.4 0.5 0.6"/>
        </body>
      </body>
    </frame>
  </worldbody>
</mujoco>
