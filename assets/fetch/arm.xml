<!-- PIPER Fetch model: benchmark arm: 7 arm joints + 2 fingers (9 dofs); shoulder_pan_link fixed to the world at its pose
     in the FetchPush reset state (qpos of fetch_v4_dynamics.json configs[0])
     Numbers: Gymnasium-Robotics 1.4.2 envs/assets/fetch/*.xml as compiled by MuJoCo 3.11.0
     (full-precision values of the project's compiled-model spec, fetch_v4_model.json).
     Robot-link collision meshes are replaced by boxes (the mesh geom's bounding box in its own frame);
     all inertial, joint and contact parameters are unchanged. Check: assets/fetch/verify_fetch_models.py -->
<mujoco model="FetchArm">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <include file="shared.xml"/>
  <worldbody>
    <body name="robot0:shoulder_pan_link" pos="0.7244998915932943 0.7441000000264699 0.7272600593168959" childclass="robot0:fetch">
      <inertial pos="0.0927 -0.0056 0.0564" quat="-0.1363982159230035 0.7623900280036501 -0.15619795694408467 0.6129919821173104" mass="2.5587" diaginertia="0.009 0.0086 0.0041"/>
      <joint name="robot0:shoulder_pan_joint" type="hinge" pos="0 0 0" axis="0 0 1" limited="true" range="-1.6056 1.6056" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
      <geom name="robot0:shoulder_pan_link" type="box" size="0.05716258341325832 0.07654248036307192 0.1340435095483753" pos="0.052375119305407065 -0.016558448971875417 0.038046193755603565" quat="0.6322212972195009 0.44079636119694054 0.28706927955161377 0.5688462252976175" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
      <body name="robot0:shoulder_lift_link" pos="0.117 0 0.06">
        <inertial pos="0.1432 0.0072 -0.0001" quat="0.43818061531835795 0.43818061531835795 0.5549754484292302 0.5549754484292302" mass="2.6615" diaginertia="0.0116 0.0112 0.0023"/>
        <joint name="robot0:shoulder_lift_joint" type="hinge" pos="0 0 0" axis="0 1 0" limited="true" range="-1.221 1.518" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
        <geom name="robot0:shoulder_lift_link" type="box" size="0.056210073454529316 0.05967131257057206 0.1241963703450007" pos="0.058447769524043326 0.017262963252423127 9.874638458300984e-18" quat="0.5476444544383352 0.5476444544383352 0.44730923478387924 0.44730923478387924" class="robot0:blue" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
        <body name="robot0:upperarm_roll_link" pos="0.219 0 0">
          <inertial pos="0.1165 0.0014 0" quat="-0.013599538167525613 0.706975991502986 0.013599538167525613 0.706975991502986" mass="2.3311" diaginertia="0.0047 0.0045 0.0019"/>
          <joint name="robot0:upperarm_roll_joint" type="hinge" pos="0 0 0" axis="1 0 0" limited="false" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
          <geom name="robot0:upperarm_roll_link" type="box" size="0.05592924500432976 0.05200000107288376 0.12498457036126667" pos="0.06560920365269358 -0.017549779245189395 -1.2510550094575078e-17" quat="0.5465514892574179 0.5465514892574179 0.44864403438639416 0.44864403438639416" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
          <body name="robot0:elbow_flex_link" pos="0.133 0 0">
            <inertial pos="0.1279 0.0073 0" quat="0.4331863765026851 0.4331863765026851 0.5588824234241706 0.5588824234241706" mass="2.1299" diaginertia="0.0086 0.0084 0.002"/>
            <joint name="robot0:elbow_flex_joint" type="hinge" pos="0 0 0" axis="0 1 0" limited="true" range="-2.251 2.251" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
            <geom name="robot0:elbow_flex_link" type="box" size="0.05683657277998391 0.052000001072883745 0.1182371143331921" pos="0.06002519658259613 0.017740150414619377 1.4664234767042296e-17" quat="0.5538083357494082 0.5538083357494082 0.43965478190788737 0.43965478190788737" class="robot0:blue" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
            <body name="robot0:forearm_roll_link" pos="0.197 0 0">
              <inertial pos="0.1097 -0.0266 0" quat="-0.07149824831437418 0.7034827648833879 0.07149824831437418 0.7034827648833879" mass="1.6563" diaginertia="0.0035 0.0031 0.0015"/>
              <joint name="robot0:forearm_roll_joint" type="hinge" pos="0 0 0" axis="1 0 0" limited="false" springref="0" stiffness="10" damping="3.5247" armature="2.7538" frictionloss="0"/>
              <geom name="robot0:forearm_roll_link" type="box" size="0.05495818161629697 0.05200016545276617 0.12140731423950997" pos="0.060847524999969246 -0.03537312736938914 -1.500454084011253e-07" quat="0.5979650890394685 0.5979718712042377 0.37739751533819543 0.37741026609656825" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
              <body name="robot0:wrist_flex_link" pos="0.1245 0 0">
                <inertial pos="0.0882 0.0009 -0.0001" quat="0.4894920017660362 0.4894920017660362 0.5102916619023662 0.5102916619023662" mass="1.725" diaginertia="0.0042 0.0042 0.0018"/>
                <joint name="robot0:wrist_flex_joint" type="hinge" pos="0 0 0" axis="0 1 0" limited="true" range="-2.16 2.16" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
                <geom name="robot0:wrist_flex_link" type="box" size="0.052004581244275996 0.06415301673617603 0.08803602626962034" pos="0.032421636153515045 0.0036123757252236243 -2.7763787562447695e-06" quat="0.029005314234029744 0.7064831930930194 -0.028851019871073413 0.7065463949916381" class="robot0:blue" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
                <body name="robot0:wrist_roll_link" pos="0.1385 0 0">
                  <inertial pos="0.0095 0.0004 -0.0002" mass="0.1354" diaginertia="0.0001 0.0001 0.0001"/>
                  <joint name="robot0:wrist_roll_joint" type="hinge" pos="0 0 0" axis="1 0 0" limited="false" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
                  <geom name="robot0:wrist_roll_link" type="box" size="0.021250000223517418 0.05194687098264694 0.05196351185441017" pos="-0.0017499998211860648 3.3659146050394815e-19 -6.34788457832541e-19" quat="1 0 0 0" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
                  <body name="robot0:gripper_link" pos="0.1664 0 0">
                    <inertial pos="-0.09 -0.0001 -0.0017" quat="0 0.7071067811865476 0 0.7071067811865476" mass="1.5175" diaginertia="0.0024 0.0019 0.0013"/>
                    <geom name="robot0:gripper_link" type="box" size="0.039825089620656985 0.060998374731211585 0.06305951555810056" pos="-0.09303487443496822 4.6508966189590323e-07 0.0012640551855701084" quat="0.4929422049567141 0.4931723310455886 -0.5067234470415233 0.5069717770071944" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
                    <site name="robot0:grip" pos="0.02 0 0" size="0.02 0.02 0.02" rgba="0 0 0 0"/>
                    <body name="robot0:r_gripper_finger_link" pos="0 0.0159 0" childclass="robot0:fetchGripper">
                      <inertial pos="-0.01 0 0" mass="4" diaginertia="0.1 0.1 0.1"/>
                      <joint name="robot0:r_gripper_finger_joint" type="slide" pos="0 0 0" axis="0 1 0" limited="true" range="0 0.05" springref="0" stiffness="0" damping="1000" armature="100" frictionloss="0" solreflimit="0.01 1" solimplimit="0.99 0.999 0.01"/>
                      <geom name="robot0:r_gripper_finger_link" type="box" size="0.0385 0.007 0.0135" pos="0 -0.008 0" friction="1 0.05 0.01" condim="4" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
                    </body>
                    <body name="robot0:l_gripper_finger_link" pos="0 -0.0159 0" childclass="robot0:fetchGripper">
                      <inertial pos="-0.01 0 0" mass="4" diaginertia="0.1 0.1 0.1"/>
                      <joint name="robot0:l_gripper_finger_joint" type="slide" pos="0 0 0" axis="0 -1 0" limited="true" range="0 0.05" springref="0" stiffness="0" damping="1000" armature="100" frictionloss="0" solreflimit="0.01 1" solimplimit="0.99 0.999 0.01"/>
                      <geom name="robot0:l_gripper_finger_link" type="box" size="0.0385 0.007 0.0135" pos="0 0.008 0" friction="1 0.05 0.01" condim="4" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="robot0:r_gripper_finger_link" body2="robot0:l_gripper_finger_link"/>
  </contact>
</mujoco>
