<!--
  geom_inertia.xml : PIPER dynamics-oracle test model.
  compiler inertiafromgeom="true": bodies have BOTH an <inertial> and geoms; the geoms
  override the inertial completely (mass, com, inertia). inertiagrouprange="0 2": a geom
  in group 3 is excluded from the inertia computation. A massless (mass="0") geom adds
  nothing. Geoms at offsets / rotated, so the body inertia is a parallel-axis sum
  diagonalised to principal axes (body_iquat).
-->
<mujoco model="geom_inertia">
  <compiler angle="radian" inertiafromgeom="true" inertiagrouprange="0 2"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="g1" pos="0 0 0.5">
      <inertial pos="0.5 0.5 0.5" mass="100" diaginertia="1 1 1"/>
      <joint name="g1_h" type="hinge" axis="0 0 1" damping="0.1"/>
      <geom type="box" size="0.1 0.05 0.02" pos="0.05 0 0" euler="0.2 0.3 0.4"/>
      <geom type="sphere" size="0.04" pos="-0.05 0.03 0.02" density="3000"/>
      <geom type="cylinder" size="0.02 0.06" pos="0 -0.05 0" quat="0.7 0.7 0 0" mass="0.3"/>
      <geom type="box" size="0.3 0.3 0.3" group="3"/>
      <geom type="sphere" size="0.1" pos="0.2 0 0" mass="0"/>
      <body name="g2" pos="0.1 0 0">
        <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
        <joint name="g2_h" type="hinge" axis="0 1 0" damping="0.1"/>
        <geom type="capsule" fromto="0 0 0 0.15 0.05 -0.1" size="0.02"/>
        <geom type="ellipsoid" size="0.02 0.03 0.05" pos="0.15 0.05 -0.1" axisangle="1 1 0 0.5" density="1500"/>
        <site name="g2_tip" pos="0.15 0.05 -0.12"/>
        <body name="g3" pos="0.15 0.05 -0.1">
          <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <joint name="g3_s" type="slide" axis="0 0 1" damping="0.5" range="-0.05 0.05"/>
          <geom type="cylinder" fromto="0 0 0 0 0 -0.08" size="0.015" density="7800"/>
          <site name="g3_tip" pos="0 0 -0.08"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
