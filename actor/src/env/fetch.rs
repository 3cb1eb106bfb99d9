//! One Fetch environment: Gymnasium-Robotics Fetch*-v4 semantics on the
//! rapier scene, with every transition annotated by the oracle.
//!
//! The task's MJCF (`assets/fetch/<task>.xml`) is parsed once by the oracle;
//! the base slides, torso lift and head joints are locked at the task's reset
//! values (they barely move in MuJoCo: damping 1e11/1e7), leaving the 7 arm
//! joints, the two fingers and the object's free joint. The same reduced model
//! builds the rapier scene and is evaluated by the oracle at every step.
//!
//! A control step (0.04 s): the action is clipped to [−1, 1]; 20 physics
//! steps of 2 ms follow, each with the controller's torque for the substep's
//! state (Cartesian: the weld-like law of [`super::control`]; torque mode:
//! A a + c held); the fingers of block-gripper tasks are locked at 0 (see
//! [`super::locked_scene`]). Then the observation, reward and annotation of
//! s_{t+1}: the step-mean torque τ̄ = A a + c + remainder, and b over the
//! step so that `M(q_t) q̈_obs + b = τ̄` is the step's dynamics (see
//! [`Annotation::bias`]); rows of locked fingers are zero. Differences from
//! MuJoCo, by design: resets restore Gymnasium's stored post-warm-up state
//! instead of re-running the mocap warm-up; the arm is driven by joint
//! torques that emulate the mocap weld; PickAndPlace observations are not
//! one substep stale.

use super::annotate::{Annotation, ContactQuantities};
use super::control::{
    self, ARM, Affine, Cartesian, CartesianGains, ControlMode, FingerActuator, GripPose, N,
    RobotState, VecN,
};
use super::locked_scene::LockedScene;
use super::obs::{ObsLayout, ObsScratch, observe};
use super::reward::{is_success, reward_single};
use super::scene::{ContactRole, SceneError};
use super::task::{TaskId, TaskKind, TaskParams, sample_reset, task_rng};
use nalgebra::{Matrix3xX, SMatrix, SVector, Vector3};
use piper_oracle::lock::{Locked, lock_joints};
use piper_oracle::{Data, Model, OracleError, jacobian};
use std::path::PathBuf;
use std::str::FromStr;

/// Physical parameter presets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Preset {
    /// Gymnasium-Robotics' values: 2 kg object, sliding friction 1 (Slide: 0.1).
    #[default]
    Gymnasium,
    /// The seed paper's: 0.1 kg object, object and table friction 0.5
    /// (the fingers keep 1, so grasps hold).
    Paper,
}

impl FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "gymnasium" => Ok(Preset::Gymnasium),
            "paper" => Ok(Preset::Paper),
            other => Err(format!("unknown preset '{other}' (gymnasium, paper)")),
        }
    }
}

/// What to build.
#[derive(Clone, Debug)]
pub struct EnvConfig {
    /// Task and reward type.
    pub task: TaskId,
    /// Low-level control mode.
    pub control: ControlMode,
    /// Physical parameters.
    pub preset: Preset,
}

/// Optional replacements of a reset's random draws, to replay a case.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResetOverrides {
    /// The goal.
    pub goal: Option<[f64; 3]>,
    /// The object's x/y (object tasks only).
    pub object: Option<[f64; 2]>,
    /// Start with the object held: placed at the grip site of the reset
    /// pose, the fingers closed onto it ([`FetchEnv::reset`]). The training
    /// aid of Andrychowicz et al. 2017 (HER: half of the pick-and-place
    /// training episodes start from a grasped state); a task with an object
    /// and a working gripper only (PickAndPlace).
    pub grasped: bool,
}

/// The observation dict.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observation {
    /// 10 (Reach) or 25 values.
    pub observation: Vec<f64>,
    /// Grip position (Reach) or object position.
    pub achieved_goal: [f64; 3],
    /// The goal.
    pub desired_goal: [f64; 3],
}

/// The result of a step.
#[derive(Clone, Debug)]
pub struct StepOutcome {
    /// Observation after the step.
    pub obs: Observation,
    /// Sparse (−1 / −0) or dense (−d) reward.
    pub reward: f64,
    /// Always false (the tasks never terminate).
    pub terminated: bool,
    /// True at the 50th step.
    pub truncated: bool,
    /// d(achieved, desired) < 0.05.
    pub is_success: bool,
}

/// A body's world pose at the environment's current state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose<'a> {
    /// The body's name in the task's model (e.g. `robot0:elbow_flex_link`).
    pub name: &'a str,
    /// Index in [`FetchEnv::model`]'s bodies.
    pub index: usize,
    /// Position of the body frame (m, world).
    pub pos: [f64; 3],
    /// Orientation of the body frame, quaternion `[w, x, y, z]` (world).
    pub quat: [f64; 4],
}

/// Errors of building or driving an environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The task model could not be read or reduced.
    #[error(transparent)]
    Oracle(#[from] OracleError),
    /// The scene could not be built or fed.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A malformed request (wrong length, NaN, step before reset, …).
    #[error("{0}")]
    Input(String),
    /// A valid step drove the simulation to a non-finite state (a physics
    /// blow-up). The environment must be rebuilt and reset before it is used
    /// again; [`super::vec_env::VecEnv`] does so.
    #[error("the simulation diverged: {0}")]
    Diverged(String),
}

/// The Fetch joints the environments lock at their reset values (base
/// slides, torso lift, head).
pub const LOCKED_JOINTS: [&str; 6] = [
    "robot0:slide0",
    "robot0:slide1",
    "robot0:slide2",
    "robot0:torso_lift_joint",
    "robot0:head_pan_joint",
    "robot0:head_tilt_joint",
];

/// Where the task models live: `$PIPER_ASSETS`, else the repository's `assets/`.
pub fn assets_dir() -> PathBuf {
    std::env::var_os("PIPER_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets")))
}

/// A Fetch environment.
pub struct FetchEnv {
    config: EnvConfig,
    params: TaskParams,
    control: ControlMode,
    locked: Locked,
    data: Data,
    scene: LockedScene,
    layout: ObsLayout,
    scratch: ObsScratch,
    gripper_body: usize,
    cartesian: Cartesian,
    torque: Affine,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    goal: [f64; 3],
    /// Steps taken in this episode; `None` before the first reset.
    t: Option<usize>,
    obs: Observation,
    annotation: Annotation,
    qfrc_contact: Vec<f64>,
    /// Scratch grip-site Jacobians (3 × nv).
    jacp: Matrix3xX<f64>,
    jacr: Matrix3xX<f64>,
    object_mass: f64,
    friction: f64,
    success: bool,
    /// τ̄ of the last step.
    applied: VecN,
    /// The oracle at the physics substeps (`data` stays at s_t for the
    /// step's annotation and the next observation).
    sub_data: Data,
    /// Range of each robot dof (±∞ when unlimited; locked fingers never
    /// reach theirs, they are not simulated).
    limits: [(f64, f64); N],
    /// Robot dofs that move (the leading ones): 7 with blocked fingers, else 9.
    free_dofs: usize,
    /// Whether steps compute their annotation ([`FetchEnv::set_annotate`]).
    annotate: bool,
    /// The object's free joint (object tasks).
    object_joint: Option<usize>,
}

impl FetchEnv {
    /// Builds the environment of `config` from `assets_dir()/fetch/<task>.xml`.
    pub fn new(config: &EnvConfig) -> Result<FetchEnv, EnvError> {
        let params = config.task.params();
        let path = assets_dir().join("fetch").join(params.model_file);
        let full = piper_oracle::mjcf::load(&path)?;
        let locked_ids = LOCKED_JOINTS
            .iter()
            .map(|n| {
                full.joint(n)
                    .ok_or_else(|| EnvError::Input(format!("{}: no joint {n}", path.display())))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut locked = lock_joints(&full, &locked_ids, &params.initial_qpos)?;
        let (object_mass, friction) = apply_preset(&mut locked.model, &params, config.preset);
        let model = &locked.model;
        // Blocked fingers are locked in the scene (see `physics`).
        let fingers: Vec<usize> = if params.block_gripper {
            (0..model.joints.len())
                .filter(|&j| model.joints[j].name.as_deref().is_some_and(is_finger))
                .collect()
        } else {
            Vec::new()
        };
        if model.nv < N
            || model.dofs[..N].iter().any(|d| {
                model.joints[d.joint].kind != piper_oracle::JointKind::Hinge
                    && model.joints[d.joint].kind != piper_oracle::JointKind::Slide
            })
        {
            return Err(EnvError::Input(format!(
                "{}: expected the 9 robot dofs first",
                path.display()
            )));
        }
        let scene = LockedScene::build(model, &fingers, &(0..N).collect::<Vec<_>>())?;
        let find_site = |n: &str| {
            model
                .site(n)
                .ok_or_else(|| EnvError::Input(format!("{}: no site {n}", path.display())))
        };
        let find_joint = |n: &str| {
            model
                .joint(n)
                .map(|j| model.joints[j].qpos_adr)
                .ok_or_else(|| EnvError::Input(format!("{}: no joint {n}", path.display())))
        };
        let layout = ObsLayout {
            grip_site: find_site("robot0:grip")?,
            object_site: if params.has_object {
                Some(find_site("object0")?)
            } else {
                None
            },
            fingers: [
                find_joint("robot0:r_gripper_finger_joint")?,
                find_joint("robot0:l_gripper_finger_joint")?,
            ],
            dt: params.dt(),
        };
        let gripper_body = model.body("robot0:gripper_link").ok_or_else(|| {
            EnvError::Input(format!("{}: no body robot0:gripper_link", path.display()))
        })?;
        let mut data = Data::new(model);
        let q0 = locked.qpos_from(&params.initial_qpos);
        piper_oracle::kinematics::forward(model, &mut data, &q0)?;
        // The fingers' position actuators (PickAndPlace), right then left.
        let fingers = if params.block_gripper {
            None
        } else {
            let actuator = |n: &str| {
                let joint = model.joint(n);
                match model.actuators.iter().find(|a| Some(a.joint) == joint) {
                    Some(a) if a.gear == 1.0 => Ok(FingerActuator {
                        gain: a.gain,
                        bias: a.bias,
                        ctrlrange: a.ctrlrange.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]),
                    }),
                    Some(a) => Err(EnvError::Input(format!(
                        "{}: the actuator of {n} has gear {} (only 1 is supported)",
                        path.display(),
                        a.gear
                    ))),
                    None => Err(EnvError::Input(format!(
                        "{}: no actuator drives {n}",
                        path.display()
                    ))),
                }
            };
            Some([
                actuator("robot0:r_gripper_finger_joint")?,
                actuator("robot0:l_gripper_finger_joint")?,
            ])
        };
        let cartesian = Cartesian {
            gains: CartesianGains::default(),
            fingers,
            q_rest: SVector::<f64, ARM>::from_column_slice(&q0[..ARM]),
            blocked_gripper: params.block_gripper,
            damping: VecN::from_iterator(model.dofs.iter().take(N).map(|d| {
                if model.opt.damper_enabled {
                    d.damping
                } else {
                    0.0
                }
            })),
        };
        let nv = model.nv;
        Ok(FetchEnv {
            config: config.clone(),
            control: config.control,
            scratch: ObsScratch::new(nv),
            torque: control::torque_affine(&control::EFFORT_LIMITS),
            annotation: Annotation::zeros(config.control.action_dim()),
            qpos: q0,
            qvel: vec![0.0; nv],
            qfrc_contact: vec![0.0; nv],
            jacp: Matrix3xX::zeros(nv),
            jacr: Matrix3xX::zeros(nv),
            goal: [0.0; 3],
            t: None,
            obs: Observation::default(),
            success: false,
            applied: VecN::zeros(),
            limits: std::array::from_fn(|i| {
                let j = &model.joints[model.dofs[i].joint];
                if j.limited && (i < ARM || !params.block_gripper) {
                    (j.range[0], j.range[1])
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                }
            }),
            sub_data: Data::new(model),
            free_dofs: params.free_dofs(),
            annotate: true,
            object_joint: model.joint("object0:joint"),
            data,
            scene,
            layout,
            gripper_body,
            cartesian,
            object_mass,
            friction,
            locked,
            params,
        })
    }

    /// Builds this environment anew from its configuration (after
    /// [`EnvError::Diverged`]: the physics engine's state may hold NaNs);
    /// reset it before stepping.
    pub fn rebuild(&mut self) -> Result<(), EnvError> {
        let annotate = self.annotate;
        *self = FetchEnv::new(&self.config)?;
        self.set_annotate(annotate);
        Ok(())
    }

    /// The task's parameters.
    pub fn params(&self) -> &TaskParams {
        &self.params
    }

    /// Action length (4 cartesian, 9 torque).
    pub fn action_dim(&self) -> usize {
        self.control.action_dim()
    }

    /// The reduced model (arm, fingers, object) the scene and the oracle share.
    pub fn model(&self) -> &Model {
        &self.locked.model
    }

    /// The annotation of the last step (zeros while annotation is off).
    pub fn annotation(&self) -> &Annotation {
        &self.annotation
    }

    /// Turns the steps' annotation on (the default) or off. Off, a step
    /// skips what only the annotation needs — the oracle's bias forces and
    /// (unless the controller relinearises) mass matrix at the physics
    /// substeps, the contact and joint-limit torques — and
    /// [`FetchEnv::annotation`] gives zeros; the simulation, observations,
    /// rewards and applied torques are the same bit for bit. For consumers
    /// that never read the annotation (the Python vector environment).
    pub fn set_annotate(&mut self, on: bool) {
        self.annotate = on;
        if !on {
            self.annotation = Annotation::zeros(self.action_dim());
        }
    }

    /// The mean generalized force the last step applied on the robot dofs,
    /// τ̄ = A a + c + remainder.
    pub fn applied_torques(&self) -> &[f64] {
        self.applied.as_slice()
    }

    /// The current observation.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// The world poses of the model's named bodies (robot links, table,
    /// object; not the world body) at the current state: after a reset, s_0;
    /// after a step, the state it reached. The oracle's forward kinematics
    /// of the reduced model, the same that gives the observation.
    pub fn body_poses(&self) -> impl Iterator<Item = BodyPose<'_>> {
        let model = &self.locked.model;
        model
            .bodies
            .iter()
            .enumerate()
            .skip(1)
            .filter_map(move |(i, b)| {
                let name = b.name.as_deref()?;
                let p = &self.data.xpos[i];
                let q = &self.data.xquat[i];
                Some(BodyPose {
                    name,
                    index: i,
                    pos: [p.x, p.y, p.z],
                    quat: [q.w, q.i, q.j, q.k],
                })
            })
    }

    /// Whether the current state is a success.
    pub fn is_success(&self) -> bool {
        self.success
    }

    /// The state in the reduced model's MuJoCo layout.
    pub fn state(&self) -> (&[f64], &[f64]) {
        (&self.qpos, &self.qvel)
    }

    /// Starts an episode: the stored post-warm-up state with the object and
    /// goal drawn from `seed` (or given by `overrides`).
    pub fn reset(
        &mut self,
        seed: u64,
        overrides: &ResetOverrides,
    ) -> Result<Observation, EnvError> {
        let mut rng = task_rng(seed);
        let mut sample = sample_reset(&self.params, &mut rng);
        if let Some(g) = overrides.goal {
            finite("goal", &g)?;
            sample.goal = g;
        }
        if let Some(o) = overrides.object {
            finite("object", &o)?;
            if !self.params.has_object {
                return Err(EnvError::Input(format!(
                    "{} has no object to place",
                    self.params.id
                )));
            }
            sample.object_xy = Some(o);
        }
        let qpos_full = self.params.reset_qpos(&sample);
        self.qpos = self.locked.qpos_from(&qpos_full);
        self.qvel = self.locked.qvel_from(&self.params.initial_qvel);
        if self.params.block_gripper {
            // Locked at 0 in the scene (Gymnasium zeroes them after each step).
            for &f in &self.layout.fingers {
                self.qpos[f] = 0.0;
                self.qvel[f] = 0.0;
            }
        }
        if overrides.grasped {
            self.place_in_gripper()?;
        }
        self.scene.set_state(&self.qpos, &self.qvel)?;
        self.goal = sample.goal;
        self.t = Some(0);
        self.annotation = Annotation::zeros(self.action_dim());
        self.evaluate()?;
        Ok(self.obs.clone())
    }

    /// One control step with `action` (clipped to [−1, 1]).
    pub fn step(&mut self, action: &[f64]) -> Result<StepOutcome, EnvError> {
        let Some(t) = self.t else {
            return Err(EnvError::Input("step before reset".into()));
        };
        if t >= self.params.max_episode_steps {
            return Err(EnvError::Input(format!(
                "the episode ended after {t} steps: reset first"
            )));
        }
        if action.len() != self.action_dim() {
            return Err(EnvError::Input(format!(
                "action: expected {} values ({} control), got {}",
                self.action_dim(),
                self.control.name(),
                action.len()
            )));
        }
        finite("action", action)?;
        // From here the request is valid: what fails is the simulation.
        self.advance(t, action).map_err(|e| {
            self.t = None;
            match e {
                EnvError::Diverged(_) => e,
                other => EnvError::Diverged(other.to_string()),
            }
        })
    }

    /// One validated step of [`FetchEnv::step`], the episode's step `t`.
    fn advance(&mut self, t: usize, action: &[f64]) -> Result<StepOutcome, EnvError> {
        let mut clipped = [0.0; N];
        for (c, x) in clipped.iter_mut().zip(action) {
            *c = x.clamp(-1.0, 1.0);
        }
        let a = &clipped[..action.len()];
        let state = self.robot_state()?;
        let n = self.params.n_substeps;
        let h = self.scene.dt();
        let mut plan = match self.control {
            ControlMode::Cartesian => Some(self.cartesian.plan(
                &state,
                &[clipped[0], clipped[1], clipped[2], clipped[3]],
                n,
                h,
            )),
            ControlMode::Torque => None,
        };
        let affine = plan.as_ref().map_or(&self.torque, |p| p.affine());
        let held = affine.apply(a);
        let annotate = self.annotate;
        if annotate {
            let ann = &mut self.annotation;
            ann.q = state.q;
            ann.qd = state.qd;
            // The grip site's Jacobian (the controller's is the weld point's).
            jacobian::site(
                &self.locked.model,
                &self.data,
                self.layout.grip_site,
                &mut self.jacp,
                &mut self.jacr,
            )?;
            ann.grip_jac = SMatrix::<f64, 3, N>::from_fn(|r, c| self.jacp[(r, c)]);
            ann.mass = state.mass;
            ann.gravity = VecN::from_iterator(self.data.qfrc_gravity.iter().take(N).copied());
            ann.a = affine.a;
            ann.c = affine.c;
            ann.action_dim = affine.action_dim;
            ann.free_dofs = self.free_dofs;
        }
        let mut contact = ContactQuantities {
            object_mass: self.object_mass,
            friction: self.friction,
            ..ContactQuantities::default()
        };
        let mut sums = StepSums::default();
        let Self {
            locked,
            scene,
            data,
            sub_data,
            jacp,
            jacr,
            qpos,
            qvel,
            qfrc_contact,
            gripper_body,
            cartesian,
            limits,
            ..
        } = self;
        let model = &locked.model;
        let (mut q_k, mut qd_k) = (state.q, state.qd);
        for k in 0..n {
            // The oracle at the substep's state (s_t's is `data`). Without
            // the annotation, the controller alone reads it: the frames, and
            // the mass matrix when it relinearises (computed then).
            if k > 0 {
                piper_oracle::kinematics::forward(model, sub_data, qpos)?;
                if annotate {
                    piper_oracle::crba::mass_matrix(model, sub_data);
                    piper_oracle::rnea::bias(model, sub_data, qvel)?;
                }
            }
            let tau = match &mut plan {
                Some(p) => {
                    let d_k: &mut Data = if k == 0 { data } else { sub_data };
                    let grip = weld_pose(model, d_k, *gripper_body, (jacp, jacr), &qd_k)?;
                    p.torque(k, &q_k, &qd_k, &grip, || {
                        if k > 0 && !annotate {
                            piper_oracle::crba::mass_matrix(model, d_k);
                        }
                        d_k.mass_matrix.fixed_view::<N, N>(0, 0).into_owned()
                    })
                }
                None => held,
            };
            scene.apply_joint_torques(tau.as_slice())?;
            scene.step();
            if !annotate {
                scene.state(qpos, qvel)?;
                sums.tau += tau;
                q_k = VecN::from_column_slice(&qpos[..N]);
                qd_k = VecN::from_column_slice(&qvel[..N]);
                continue;
            }
            let d_k = if k == 0 { &*data } else { &*sub_data };
            let report = scene.contacts();
            // Contact forces act at the substep's configuration.
            qfrc_contact.fill(0.0);
            for c in &report.robot {
                if c.other == ContactRole::Environment {
                    contact.robot_static_normal += c.normal_force;
                }
                jacobian::apply_force(
                    model,
                    d_k,
                    c.body,
                    &c.point,
                    &c.force,
                    &Vector3::zeros(),
                    qfrc_contact,
                )?;
            }
            contact.object_table_normal += report.object_table_normal;
            for k in 0..3 {
                contact.robot_object_impulse[k] += report.robot_on_object[k] * h;
            }
            for (acc, f) in contact
                .finger_grip_normal
                .iter_mut()
                .zip(&report.finger_object_normal)
            {
                *acc += f;
            }
            scene.state(qpos, qvel)?;
            let qd_next = VecN::from_column_slice(&qvel[..N]);
            let m_k = d_k.mass_matrix.fixed_view::<N, N>(0, 0);
            sums.tau += tau;
            sums.qd_next += qd_next;
            sums.coriolis_gravity += VecN::from_fn(|i, _| d_k.qfrc_bias[i]);
            sums.contact += VecN::from_fn(|i, _| qfrc_contact[i]);
            sums.inertia_change += (m_k - state.mass) * (qd_next - qd_k) / h;
            let qdd = (qd_next - qd_k) / h;
            q_k = VecN::from_column_slice(&qpos[..N]);
            // Joint-limit forces (rapier does not report them): on a dof at
            // a limit, the substep's imbalance M_k q̈_k + C q̇ + G + D q̇_{k+1}
            // − τ_k − τ_contact is the force the limit applied.
            for (i, &(lo, hi)) in limits.iter().enumerate() {
                let tol = 0.1 * (hi - lo).min(0.1);
                if q_k[i] <= lo + tol || q_k[i] >= hi - tol {
                    sums.limit[i] += (m_k.row(i) * qdd)[0]
                        + d_k.qfrc_bias[i]
                        + cartesian.damping[i] * qd_next[i]
                        - tau[i]
                        - qfrc_contact[i];
                }
            }
            qd_k = qd_next;
        }
        let nf = n as f64;
        // Torque mode held A a + c itself (a mean of 20 copies would round).
        let tau_mean = if plan.is_some() { sums.tau / nf } else { held };
        if !annotate {
            self.applied = tau_mean;
            self.evaluate()?;
            return self.outcome(t);
        }
        let limit_torque = sums.limit / nf;
        contact.object_table_normal /= nf;
        contact.robot_static_normal /= nf;
        for f in &mut contact.finger_grip_normal {
            *f /= nf;
        }
        let contact_torque = sums.contact / nf;
        // b over the step, so that M(q_t) q̈_obs + b = τ̄ is the step's
        // dynamics: the substeps' mean C q̇ + G, rapier's implicit damping
        // D q̇_{k+1} (springs at s_t), the contact torques as applied, and
        // the change of M along the path, mean (M_k − M_t) q̈_k.
        let springs = state.bias
            - VecN::from_fn(|i, _| data.qfrc_bias[i])
            - cartesian.damping.component_mul(&state.qd);
        let bias_mean = sums.coriolis_gravity / nf
            + cartesian.damping.component_mul(&(sums.qd_next / nf))
            + springs
            + sums.inertia_change / nf
            - contact_torque
            - limit_torque;
        let dt = self.params.dt();
        self.applied = tau_mean;
        let ann = &mut self.annotation;
        ann.tau = tau_mean;
        ann.tau_rest = tau_mean - held;
        ann.contact_torque = contact_torque;
        ann.limit_torque = limit_torque;
        ann.bias = bias_mean;
        ann.qdd_obs = (qd_k - state.qd) / dt;
        ann.contact = contact;
        self.evaluate()?;
        if self.params.block_gripper {
            self.annotation.clear_locked();
        }
        self.outcome(t)
    }

    /// The outcome of the episode's step `t` once it is simulated and
    /// evaluated: an error if the observation is not finite.
    fn outcome(&mut self, t: usize) -> Result<StepOutcome, EnvError> {
        if let Some(i) = self.obs.observation.iter().position(|x| !x.is_finite()) {
            return Err(EnvError::Diverged(format!(
                "observation[{i}] is {}",
                self.obs.observation[i]
            )));
        }
        let t = t + 1;
        self.t = Some(t);
        Ok(StepOutcome {
            obs: self.obs.clone(),
            reward: f64::from(reward_single(
                &self.obs.achieved_goal,
                &self.goal,
                self.params.reward_type,
                self.params.distance_threshold,
            )),
            terminated: false,
            truncated: t >= self.params.max_episode_steps,
            is_success: self.success,
        })
    }

    /// Oracle at the current state; observation and success.
    fn evaluate(&mut self) -> Result<(), EnvError> {
        let model = &self.locked.model;
        piper_oracle::evaluate(model, &mut self.data, &self.qpos, &self.qvel)?;
        let (grip, object) = observe(
            model,
            &self.data,
            &self.layout,
            &self.qpos,
            &self.qvel,
            &mut self.scratch,
            &mut self.obs.observation,
        );
        let achieved = object.unwrap_or(grip);
        self.obs.achieved_goal = [achieved.x, achieved.y, achieved.z];
        self.obs.desired_goal = self.goal;
        self.success = is_success(
            &self.obs.achieved_goal,
            &self.goal,
            self.params.distance_threshold,
        );
        Ok(())
    }

    /// Moves the object into the gripper of the reset pose in `self.qpos`:
    /// its centre onto the grip site, at rest, and each finger slid until
    /// its inner face touches the object's face (box geoms; the gap along
    /// each finger's axis from the oracle's forward kinematics). The
    /// fingers' actuators then squeeze it from the first step unless the
    /// action opens them.
    fn place_in_gripper(&mut self) -> Result<(), EnvError> {
        let id = self.params.id;
        let (Some(object), true) = (self.object_joint, self.kind().can_start_grasped()) else {
            return Err(EnvError::Input(format!(
                "{id}: a grasped start needs an object and a gripper that opens (PickAndPlace)"
            )));
        };
        let model = &self.locked.model;
        piper_oracle::kinematics::forward(model, &mut self.data, &self.qpos)?;
        let grip = self.data.site_xpos[self.layout.grip_site];
        let joint = &model.joints[object];
        self.qpos[joint.qpos_adr..joint.qpos_adr + 3].copy_from_slice(grip.as_slice());
        self.qvel[joint.dof_adr..joint.dof_adr + 6].fill(0.0);
        let at = joint.qpos_adr + 3;
        let object_rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.qpos[at],
            self.qpos[at + 1],
            self.qpos[at + 2],
            self.qpos[at + 3],
        ));
        // Half extent of a box geom along the world direction `u`.
        let extent = |g: usize, rot: nalgebra::UnitQuaternion<f64>, u: &Vector3<f64>| {
            let local = (rot * model.geoms[g].quat).inverse() * u;
            (0..3)
                .map(|i| local[i].abs() * model.geoms[g].size[i])
                .sum::<f64>()
        };
        let boxes = |body: usize| {
            (0..model.geoms.len()).filter(move |&g| {
                model.geoms[g].body == body
                    && model.geoms[g].shape == piper_oracle::model::GeomShape::Box
                    && (model.geoms[g].contype != 0 || model.geoms[g].conaffinity != 0)
            })
        };
        let Some(object_geom) = boxes(joint.body).next() else {
            return Err(EnvError::Input(format!(
                "{id}: a grasped start needs a box geom on the object"
            )));
        };
        for &adr in &self.layout.fingers {
            let Some(j) = model.joints.iter().position(|j| j.qpos_adr == adr) else {
                continue;
            };
            let fj = &model.joints[j];
            let u = self.data.xaxis[j];
            let body = fj.body;
            let Some(g) = boxes(body).next() else {
                return Err(EnvError::Input(format!(
                    "{id}: a grasped start needs a box geom on finger body {body}"
                )));
            };
            let rot = self.data.xquat[body];
            let centre = self.data.xpos[body] + rot * model.geoms[g].pos;
            // Inner face of the finger along its opening axis, from the grip site.
            let face = (centre - grip).dot(&u) - extent(g, rot, &u);
            let q = self.qpos[adr] + extent(object_geom, object_rot, &u) - face;
            if fj.limited && !(fj.range[0]..=fj.range[1]).contains(&q) {
                return Err(EnvError::Input(format!(
                    "{id}: the object does not fit between the fingers (finger at {q:.4}, range {:?})",
                    fj.range
                )));
            }
            self.qpos[adr] = q;
            self.qvel[fj.dof_adr] = 0.0;
        }
        Ok(())
    }

    /// The controller's view of the current state (robot dofs 0..9).
    fn robot_state(&mut self) -> Result<RobotState, EnvError> {
        let model = &self.locked.model;
        let d = &self.data;
        let qd = VecN::from_column_slice(&self.qvel[..N]);
        let grip = weld_pose(
            model,
            d,
            self.gripper_body,
            (&mut self.jacp, &mut self.jacr),
            &qd,
        )?;
        let p = grip.x;
        let (lin, ang) =
            jacobian::point_bias_acceleration(model, d, self.gripper_body, &p, &self.qvel)?;
        let mut jdot_qd = SVector::<f64, 6>::zeros();
        jdot_qd.fixed_rows_mut::<3>(0).copy_from(&lin);
        jdot_qd.fixed_rows_mut::<3>(3).copy_from(&ang);
        Ok(RobotState {
            q: VecN::from_column_slice(&self.qpos[..N]),
            qd,
            mass: d.mass_matrix.fixed_view::<N, N>(0, 0).into_owned(),
            bias: VecN::from_fn(|i, _| d.qfrc_bias[i] - d.qfrc_passive[i]),
            jac: grip.jac,
            jdot_qd,
            grip_quat: grip.rot,
            weld_pos: p,
        })
    }

    /// The Cartesian controller's gains.
    pub fn cartesian_gains(&self) -> CartesianGains {
        self.cartesian.gains
    }

    /// Replaces the Cartesian controller's gains (calibration).
    pub fn set_cartesian_gains(&mut self, gains: CartesianGains) {
        self.cartesian.gains = gains;
    }

    /// The task kind.
    pub fn kind(&self) -> TaskKind {
        self.params.id.kind
    }
}

/// The weld point (the gripper body's origin, where Gymnasium's mocap weld
/// acts), the gripper's orientation, J and `J q̇` from `d` (the oracle at
/// some state) and robot velocities `qd`; `jacp`, `jacr` are scratch.
fn weld_pose(
    model: &Model,
    d: &Data,
    body: usize,
    (jacp, jacr): (&mut Matrix3xX<f64>, &mut Matrix3xX<f64>),
    qd: &VecN,
) -> Result<GripPose, EnvError> {
    let px = d.xpos[body];
    jacobian::point(model, d, body, &px, jacp, jacr)?;
    let mut jac = SMatrix::<f64, 6, N>::zeros();
    for c in 0..N {
        for r in 0..3 {
            jac[(r, c)] = jacp[(r, c)];
            jac[(r + 3, c)] = jacr[(r, c)];
        }
    }
    Ok(GripPose {
        x: px,
        rot: d.xquat[body],
        vel: jac * qd,
        jac,
    })
}

/// Sums over a step's substeps.
#[derive(Default)]
struct StepSums {
    tau: VecN,
    qd_next: VecN,
    coriolis_gravity: VecN,
    contact: VecN,
    inertia_change: VecN,
    limit: VecN,
}

fn is_finger(name: &str) -> bool {
    name == "robot0:r_gripper_finger_joint" || name == "robot0:l_gripper_finger_joint"
}

fn finite(field: &str, v: &[f64]) -> Result<(), EnvError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(EnvError::Input(format!(
            "{field}[{i}] is not finite ({})",
            v[i]
        ))),
        None => Ok(()),
    }
}

/// Applies `preset` to the object (and table) of `model`; returns the object's
/// mass and sliding friction.
fn apply_preset(model: &mut Model, params: &TaskParams, preset: Preset) -> (f64, f64) {
    let Some(obj) = params.has_object.then(|| model.body("object0")).flatten() else {
        return (0.0, 0.0);
    };
    if preset == Preset::Paper {
        let b = &mut model.bodies[obj];
        let scale = 0.1 / b.mass;
        b.mass = 0.1;
        b.inertia *= scale;
        let table = model.body("table0");
        for g in model
            .geoms
            .iter_mut()
            .filter(|g| g.body == obj || Some(g.body) == table)
        {
            g.friction[0] = 0.5;
        }
    }
    let mu = model
        .geoms
        .iter()
        .filter(|g| g.body == obj)
        .map(|g| g.friction[0])
        .fold(0.0, f64::max);
    (model.bodies[obj].mass, mu)
}
