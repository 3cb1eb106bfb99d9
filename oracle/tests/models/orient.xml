<!--
  orient.xml : PIPER dynamics-oracle test model (angles in DEGREES, eulerseq="zyx").
  Exercises:
    * compiler angle="degree" (explicit) and eulerseq="zyx" (intrinsic, lowercase)
    * every orientation form on bodies, geoms, sites, inertials and frames:
      quat, axisangle, euler, xyaxes, zaxis
    * nested <default> classes, `class` on elements, `childclass` on bodies and frames,
      joint defaults inherited and overridden
    * hinge range / ref / springref in degrees (slide ranges are NOT converted)
    * <frame> elements (pos + orientation, nested, containing bodies, sites, geoms, a joint)
    * bodies WITHOUT <inertial>: inertia from geoms (inertiafromgeom="auto"):
      default density 1000, class density, geom `density`, geom `mass`,
      sphere / box / capsule / cylinder / ellipsoid, fromto capsule / cylinder
    * <include> of orient_include.xml, which itself includes orient_include_nested.xml
-->
<mujoco model="orient">
  <compiler angle="degree" eulerseq="zyx" inertiafromgeom="auto" autolimits="true"/>
  <option timestep="0.005" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.01"/>
    <geom contype="0" conaffinity="0"/>
    <site size="0.01"/>
    <default class="arm">
      <joint axis="0 1 0" range="-90 90" damping="0.2"/>
      <geom type="capsule" size="0.03"/>
      <default class="wrist">
        <joint axis="1 0 0" range="-45 30" stiffness="0.5" springref="10"/>
        <geom type="box" size="0.02 0.025 0.04" density="300"/>
        <site type="box" size="0.01 0.01 0.01"/>
      </default>
    </default>
    <default class="slider">
      <joint type="slide" axis="1 0 0" range="-0.1 0.2" damping="3" armature="0.05"/>
    </default>
  </default>

  <worldbody>
    <site name="w_site_euler" pos="0.3 0 0.1" euler="30 0 45"/>
    <frame name="wf" pos="0.1 -0.05 0.6" euler="10 20 30">
      <site name="wf_site" pos="0 0 0.05" quat="0.7 0.7 0 0"/>

      <!-- root: no inertial; sphere (default density 1000) + box with euler -->
      <body name="root" pos="0 0 0.1" quat="0.95 0.1 -0.2 0.22">
        <joint name="root_yaw" range="-120 120" ref="15"/>
        <joint name="root_pitch" axis="0 1 0" ref="-10" stiffness="2" springref="5"/>
        <geom name="root_sphere" type="sphere" size="0.06" pos="0 0 0.02"/>
        <geom name="root_box" type="box" size="0.05 0.03 0.02" pos="0.05 0.02 -0.03" euler="20 -15 40"/>
        <site name="root_site_axisangle" pos="0.02 0.02 0.02" axisangle="1 1 1 120"/>

        <!-- upper: childclass arm; fromto capsule (density 1000) + fromto cylinder with mass -->
        <body name="upper" childclass="arm" pos="0.05 0 0.05" axisangle="0 1 0 30">
          <joint name="upper_j1"/>
          <joint name="upper_j2" axis="0 0 1" range="-30 150" damping="0.4" ref="20"/>
          <geom name="upper_capsule" fromto="0 0 0 0.25 0 0"/>
          <geom name="upper_cyl" type="cylinder" fromto="0.05 -0.04 0 0.05 0.04 0.01" size="0.02" mass="0.5"/>

          <frame name="upper_f1" pos="0.25 0 0" axisangle="0 0 1 -20">
            <site name="upper_f1_site_xyaxes" pos="0 0.03 0" xyaxes="0 1 0 -1 0 1"/>
            <frame name="upper_f2" pos="0.01 0 0" xyaxes="1 0.2 0 -0.2 1 0.1">
              <!-- fore: ellipsoid with density, cylinder with zaxis -->
              <body name="fore" pos="0.02 0 0" xyaxes="0.8 0.6 0 -0.6 0.8 0">
                <joint name="fore_j" range="-100 10" springref="-30" stiffness="1"/>
                <geom name="fore_ell" type="ellipsoid" size="0.03 0.04 0.1" pos="0.1 0 0" zaxis="1 0 0.1"
                      density="2000"/>
                <geom name="fore_cyl" type="cylinder" size="0.025 0.05" pos="0.2 0 0" zaxis="1 1 0"/>
                <site name="fore_site_zaxis" pos="0.25 0 0" zaxis="0 1 1"/>

                <!-- hand: childclass wrist, explicit inertial with xyaxes -->
                <body name="hand" childclass="wrist" pos="0.25 0 0" euler="5 10 15">
                  <inertial pos="0.03 0 0.01" mass="0.2" diaginertia="0.0004 0.0003 0.0002"
                            xyaxes="0 1 0 0 0 1"/>
                  <joint name="hand_roll"/>
                  <joint name="hand_pitch" class="arm" range="-60 60" ref="-5"/>
                  <geom name="hand_box" pos="0.03 0 0" quat="0.9 0 0.3 0.1"/>
                  <site name="hand_site_quat" pos="0.07 0 0" quat="0.8 0.2 0.4 0.4"/>
                  <site name="hand_site_default" class="arm" pos="0.06 0.01 0"/>
                </body>
              </body>
            </frame>
          </frame>
        </body>

        <!-- aux: inertial with zaxis; joint declared inside a frame -->
        <body name="aux" pos="-0.05 0.05 0" zaxis="0 -1 1">
          <inertial pos="0 0 0.04" mass="0.3" diaginertia="0.0005 0.0004 0.0002" zaxis="1 0 1"/>
          <frame pos="0 0 0.01" euler="0 90 0">
            <joint name="aux_j_in_frame" axis="0 0 1" range="-45 45"/>
          </frame>
          <geom type="box" size="0.02 0.02 0.04" pos="0 0 0.04"/>
          <site name="aux_site" pos="0 0 0.08"/>
          <body name="aux2" pos="0 0 0.08" euler="90 0 0">
            <inertial pos="0.01 0 0" mass="0.1" diaginertia="0.0001 0.00012 0.00008" quat="0.6 0 0 0.8"/>
            <joint name="aux2_j" class="arm"/>
            <geom class="arm" fromto="0 0 0 0.05 0 0" size="0.01"/>
          </body>
        </body>
      </body>
    </frame>

    <include file="orient_include.xml"/>
  </worldbody>
</mujoco>
