<!-- Included by orient.xml (inside <worldbody>); includes orient_include_nested.xml. -->
<mujoco>
  <body name="slider_base" pos="-0.3 0.2 0.4" euler="0 0 60">
    <inertial pos="0.02 0 0" mass="1.5" diaginertia="0.01 0.008 0.006" euler="10 20 30"/>
    <joint name="slider_x" class="slider"/>
    <joint name="slider_y" class="slider" axis="0 1 0" range="-0.05 0.05"/>
    <geom type="box" size="0.1 0.05 0.03"/>
    <site name="slider_site" pos="0 0 0.03"/>
    <include file="orient_include_nested.xml"/>
  </body>
</mujoco>
