<!-- PIPER Fetch model: FetchReach scene (reach.xml)
     Numbers: Gymnasium-Robotics 1.4.2 envs/assets/fetch/*.xml as compiled by MuJoCo 3.11.0
     (full-precision values of the project's compiled-model spec, fetch_v4_model.json).
     Robot-link collision meshes are replaced by boxes (the mesh geom's bounding box in its own frame);
     all inertial, joint and contact parameters are unchanged. Check: assets/fetch/verify_fetch_models.py -->
<mujoco model="FetchReach">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <include file="shared.xml"/>
  <worldbody>
    <geom name="floor0" type="plane" size="0.85 0.7 1" pos="0.8 0.75 0" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0"/>
    <body name="floor0" pos="0.8 0.75 0">
      <site name="target0" pos="0 0 0.5" size="0.02 0.02 0.02" rgba="1 0 0 1" type="sphere"/>
    </body>
    <body name="robot0:mocap" pos="0 0 0" mocap="true">
      <geom type="box" size="0.005 0.005 0.005" friction="1 0.005 0.0001" condim="3" contype="0" conaffinity="0" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0" rgba="0 0.5 0 0.7"/>
      <geom type="box" size="1 0.005 0.005" friction="1 0.005 0.0001" condim="3" contype="0" conaffinity="0" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0" rgba="0 0.5 0 0"/>
      <geom type="box" size="0.005 1 0.001" friction="1 0.005 0.0001" condim="3" contype="0" conaffinity="0" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0" rgba="0 0.5 0 0"/>
      <geom type="box" size="0.005 0.005 1" friction="1 0.005 0.0001" condim="3" contype="0" conaffinity="0" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0" rgba="0 0.5 0 0"/>
    </body>
    <include file="robot.xml"/>
    <body name="table0" pos="1.3 0.75 0.2">
      <geom type="box" size="0.25 0.35 0.2" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.02 1" solimp="0.9 0.95 0.001" margin="0" mass="2000"/>
    </body>
  </worldbody>
  <equality>
    <weld body1="robot0:mocap" body2="robot0:gripper_link" solref="0.02 1" solimp="0.9 0.95 0.001"/>
  </equality>
  <contact>
    <exclude body1="robot0:r_gripper_finger_link" body2="robot0:l_gripper_finger_link"/>
    <exclude body1="robot0:torso_lift_link" body2="robot0:torso_fixed_link"/>
    <exclude body1="robot0:torso_lift_link" body2="robot0:shoulder_pan_link"/>
  </contact>
  <actuator/>
</mujoco>
