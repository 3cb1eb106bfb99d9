<!-- PIPER Fetch model: default classes (shared by all task files and arm.xml)
     Numbers: Gymnasium-Robotics 1.4.2 envs/assets/fetch/*.xml as compiled by MuJoCo 3.11.0
     (full-precision values of the project's compiled-model spec, fetch_v4_model.json).
     Robot-link collision meshes are replaced by boxes (the mesh geom's bounding box in its own frame);
     all inertial, joint and contact parameters are unchanged. Check: assets/fetch/verify_fetch_models.py -->
<mujoco>
  <default>
    <default class="robot0:fetch">
      <geom type="box" margin="0.001" solimp="0.99 0.99 0.01" solref="0.01 1" rgba="1 1 1 1"/>
      <joint armature="1" damping="50" frictionloss="0" stiffness="0"/>
      <default class="robot0:fetchGripper">
        <geom type="box" condim="4" margin="0.001" rgba="0.356 0.361 0.376 1"/>
        <joint type="slide" armature="100" damping="1000" limited="true" solimplimit="0.99 0.999 0.01" solreflimit="0.01 1"/>
      </default>
      <default class="robot0:grey">
        <geom rgba="0.356 0.361 0.376 1"/>
      </default>
      <default class="robot0:blue">
        <geom rgba="0.086 0.506 0.767 1"/>
      </default>
    </default>
  </default>
</mujoco>
