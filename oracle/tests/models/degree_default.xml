<!--
  degree_default.xml : PIPER dynamics-oracle test model.
  NO compiler angle attribute: MuJoCo's default is angle="degree", eulerseq="xyz".
  Hinge range / ref / springref, axisangle, euler and ball range are all in degrees;
  slide ranges are lengths (never converted).
-->
<mujoco model="degree_default">
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="b1" pos="0 0 0.5" axisangle="0 0 1 90">
      <joint name="h1" type="hinge" axis="0 1 0" range="-45 90" ref="30" damping="0.1" stiffness="1" springref="60"/>
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
      <body name="b2" pos="0.2 0 0" euler="30 45 60">
        <joint name="s2" type="slide" axis="1 0 0" range="-0.1 0.1" ref="0.02" damping="1"/>
        <joint name="h2" type="hinge" axis="0 0 1" damping="0.05"/>
        <geom type="box" size="0.05 0.02 0.01" pos="0.05 0 0" axisangle="1 0 0 45"/>
        <body name="b3" pos="0.1 0 0">
          <joint name="ball3" type="ball" range="0 75" damping="0.01"/>
          <geom type="sphere" size="0.03" pos="0 0 -0.05"/>
          <site name="tip" pos="0 0 -0.08" euler="90 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
