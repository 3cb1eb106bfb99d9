<!-- PIPER Fetch model: Fetch robot body tree (included inside <worldbody> of each task file)
     Numbers: Gymnasium-Robotics 1.4.2 envs/assets/fetch/*.xml as compiled by MuJoCo 3.11.0
     (full-precision values of the project's compiled-model spec, fetch_v4_model.json).
     Robot-link collision meshes are replaced by boxes (the mesh geom's bounding box in its own frame);
     all inertial, joint and contact parameters are unchanged. Check: assets/fetch/verify_fetch_models.py -->
<mujoco>
  <body name="robot0:base_link" pos="0.2869 0.2641 0" childclass="robot0:fetch">
    <inertial pos="-0.0036 0 0.0014" quat="0.7605360654753575 -0.01330063073086424 -0.006100289282576833 0.6491307825115773" mass="70.1294" diaginertia="1.2869 1.2236 0.9868"/>
    <joint name="robot0:slide0" type="slide" pos="0 0 0" axis="1 0 0" limited="false" springref="0" stiffness="0" damping="100000000000" armature="0.0001" frictionloss="0"/>
    <joint name="robot0:slide1" type="slide" pos="0 0 0" axis="0 1 0" limited="false" springref="0" stiffness="0" damping="100000000000" armature="0.0001" frictionloss="0"/>
    <joint name="robot0:slide2" type="slide" pos="0 0 0" axis="0 0 1" limited="false" springref="0" stiffness="0" damping="100000000000" armature="0.0001" frictionloss="0"/>
    <geom name="robot0:base_link" type="box" size="0.18955070042858863 0.2641602204391841 0.2915959386482839" pos="0.0018631683539166277 -3.4200686169059375e-05 0.1817736242887317" quat="0.00019790481478793032 0.6897944940170986 8.132654072595669e-05 0.7240051866135888" class="robot0:grey" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
    <body name="robot0:torso_lift_link" pos="-0.0869 0 0.3774">
      <inertial pos="-0.0013 -0.0009 0.2935" quat="0.9992639971667614 -0.0005999783831682746 0.03359878945742338 0.018499333481021802" mass="10.7796" diaginertia="0.3365 0.3354 0.0943"/>
      <joint name="robot0:torso_lift_joint" type="slide" pos="0 0 0" axis="0 0 1" limited="true" range="0.0386 0.3861" springref="0" stiffness="0" damping="10000000" armature="1" frictionloss="0"/>
      <geom name="robot0:torso_lift_link" type="box" size="0.18447814200152024 0.17111086611821635 0.29410643554154503" pos="-0.007788860236760398 -8.039392847765034e-05 0.31495149600117633" quat="0.9997412974351403 0.0006051640854639067 0.022724770809632616 -0.0007461707457055997" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
      <body name="robot0:head_pan_link" pos="0.0531 0 0.603">
        <inertial pos="0.0321 0.0161 0.039" quat="0.5148063476013992 0.5451067212073091 -0.4530055855933058 0.4823059468689876" mass="2.2556" diaginertia="0.0185 0.0128 0.0095"/>
        <joint name="robot0:head_pan_joint" type="hinge" pos="0 0 0" axis="0 0 1" limited="true" range="-1.57 1.57" springref="0" stiffness="0" damping="50" armature="1" frictionloss="0"/>
        <geom name="robot0:head_pan_link" type="box" size="0.05898592928371582 0.14301563956625277 0.16207411418616502" pos="0.03544534388802997 -1.273596675096637e-05 0.05280508717184789" quat="-6.365520010592762e-05 0.6759903964121319 7.241712359479235e-05 0.736910425128013" class="robot0:grey" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
        <body name="robot0:head_tilt_link" pos="0.1425 0 0.058">
          <inertial pos="0.0081 0.0025 0.0113" quat="0.6457868099391092 0.6599865199129948 -0.2739944037214554 0.268894507885764" mass="0.9087" diaginertia="0.0063 0.0059 0.0014"/>
          <joint name="robot0:head_tilt_joint" type="hinge" pos="0 0 0" axis="0 1 0" limited="true" range="-0.76 1.45" ref="0.06" springref="0" stiffness="0" damping="1000" armature="1" frictionloss="0"/>
          <geom name="robot0:head_tilt_link" type="box" size="0.054994545273965606 0.06460143471235573 0.10500029539945976" pos="0.0067062121230856975 1.198844253572993e-07 0.006863796732753823" quat="0.6544192030004571 0.6544165910421841 0.267846492182035 -0.2678295889903766" class="robot0:blue" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
          <body name="robot0:head_camera_link" pos="0.055 0 0.0225">
            <inertial pos="0.055 0 0.0225" mass="0" diaginertia="0 0 0"/>
            <body name="robot0:head_camera_rgb_frame" pos="0 0.02 0">
              <inertial pos="0 0.02 0" mass="0" diaginertia="0 0 0"/>
              <body name="robot0:head_camera_rgb_optical_frame" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
                <inertial pos="0 0 0" quat="0.5 -0.5 0.5 -0.5" mass="0" diaginertia="0 0 0"/>
              </body>
            </body>
            <body name="robot0:head_camera_depth_frame" pos="0 0.045 0">
              <inertial pos="0 0.045 0" mass="0" diaginertia="0 0 0"/>
              <body name="robot0:head_camera_depth_optical_frame" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
                <inertial pos="0 0 0" quat="0.5 -0.5 0.5 -0.5" mass="0" diaginertia="0 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="robot0:shoulder_pan_link" pos="0.1195 0 0.3486">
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
                      <body name="robot0:gripper_camera_link" pos="0.055 0 0.0225">
                        <body name="robot0:gripper_camera_rgb_frame" pos="0 0.02 0">
                          <body name="robot0:gripper_camera_rgb_optical_frame" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
                          </body>
                        </body>
                        <body name="robot0:gripper_camera_depth_frame" pos="0 0.045 0">
                          <body name="robot0:gripper_camera_depth_optical_frame" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
                          </body>
                        </body>
                      </body>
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
    </body>
    <body name="robot0:estop_link" pos="-0.1246 0.2389 0.3113" quat="0.7071067811865476 0.7071067811865476 0 0">
      <inertial pos="0.0024 -0.0033 0.0067" quat="0.3773795729965555 -0.18139018161519654 0.13749255772926972 0.8976514114441121" mass="0.002" diaginertia="0 0 0"/>
      <geom name="robot0:estop_link" type="box" size="0.015986632144831113 0.015991874150914014 0.021796471911244935" pos="0.00405413663656858 -0.005273131262021396 0.010481790760292197" quat="0.7822078518328773 0.27667615931012235 0.007362137874749236 0.5581639349924984" rgba="0.8 0 0 1" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
    </body>
    <body name="robot0:laser_link" pos="0.235 0 0.2878" quat="0 1 0 0">
      <inertial pos="-0.0306 0.0007 0.0552" quat="0.5878150570755329 0.5378137762763212 -0.4578117269975825 0.3945101055057805" mass="0.0083" diaginertia="0 0 0"/>
      <geom name="robot0:laser_link" type="box" size="0.018812778115815092 0.03694294383940896 0.019558330265042535" pos="-0.01025016252391468 0.00147366363880889 0.04766589437755197" quat="0.43210241318586695 0.48165227757458623 -0.5076929107640628 0.568811477016841" rgba="0.7922 0.8196 0.9333 1" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
    </body>
    <body name="robot0:torso_fixed_link" pos="-0.0869 0 0.3774">
      <inertial pos="-0.0722 0.0057 0.2656" quat="0.9994727397527797 0.024899320880284355 0.017699517252250326 0.010999699987274214" mass="13.2775" diaginertia="0.3865 0.3394 0.1009"/>
      <geom name="robot0:torso_fixed_link" type="box" size="0.06811129674315453 0.155349999666214 0.23093754891306162" pos="-0.10017641261219978 -6.940543508843812e-18 0.2123682713136077" quat="1 0 0 0" class="robot0:blue" friction="1 0.005 0.0001" condim="3" contype="1" conaffinity="1" solref="0.01 1" solimp="0.99 0.99 0.01" margin="0.001"/>
    </body>
    <body name="robot0:external_camera_body_0" pos="0 0 0">
    </body>
  </body>
</mujoco>
