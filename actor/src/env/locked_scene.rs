//! The scene as the environment drives it, in the oracle model's layout.
//!
//! Block-gripper tasks (Reach, Push, Slide) hold the fingers at 0. The
//! oracle model keeps the finger dofs (the record keeps their slots, zeroed,
//! with `free_dofs` = 7), while the rapier scene is built with the
//! fingers locked at 0 — a 7-dof multibody instead of 9, which is exact for
//! blocked fingers and makes each physics step cheaper. This bridge maps
//! states and torques between the two layouts.

use super::scene::{ContactReport, Scene, SceneError, SceneOptions};
use piper_oracle::Model;
use piper_oracle::lock::{Locked, lock_joints};

/// A [`Scene`] addressed in the oracle model's qpos/qvel/dof layout.
pub struct LockedScene {
    scene: Scene,
    /// The scene model's coordinates in the oracle model (None: identical).
    map: Option<Locked>,
    /// For each scene robot dof, its index among the oracle robot dofs.
    robot: Vec<usize>,
    /// Held torques on the oracle robot dofs (locked ones: 0).
    tau: Vec<f64>,
    qpos_s: Vec<f64>,
    qvel_s: Vec<f64>,
    tau_s: Vec<f64>,
}

impl LockedScene {
    /// Builds the scene of `model` with the joints `locked` (indices into
    /// `model.joints`) fixed at `model.qpos0`. `robot_dofs` are the oracle
    /// model's robot dofs (the torque vector's layout).
    pub fn build(
        model: &Model,
        locked: &[usize],
        robot_dofs: &[usize],
    ) -> Result<LockedScene, SceneError> {
        let map = if locked.is_empty() {
            None
        } else {
            Some(lock_joints(model, locked, &model.qpos0)?)
        };
        let scene_model = map.as_ref().map_or(model, |m| &m.model);
        let scene = Scene::build(scene_model, &SceneOptions::default())?;
        let robot = scene
            .robot_dofs()
            .iter()
            .map(|&sd| {
                let od = map.as_ref().map_or(sd, |m| m.dof_index[sd]);
                robot_dofs.iter().position(|&d| d == od).ok_or_else(|| {
                    SceneError::Unsupported(format!(
                        "scene dof {sd} is not a robot dof of the model"
                    ))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LockedScene {
            qpos_s: vec![0.0; scene.nq()],
            qvel_s: vec![0.0; scene.nv()],
            tau_s: vec![0.0; robot.len()],
            tau: vec![0.0; robot_dofs.len()],
            robot,
            map,
            scene,
        })
    }

    /// Sets the state from oracle-layout `qpos`/`qvel` (locked coordinates are ignored).
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SceneError> {
        self.tau.fill(0.0);
        match &self.map {
            None => self.scene.set_state(qpos, qvel),
            Some(m) => {
                for (s, &o) in self.qpos_s.iter_mut().zip(&m.qpos_index) {
                    *s = qpos[o];
                }
                for (s, &o) in self.qvel_s.iter_mut().zip(&m.dof_index) {
                    *s = qvel[o];
                }
                self.scene.set_state(&self.qpos_s, &self.qvel_s)
            }
        }
    }

    /// Writes the state into oracle-layout `qpos`/`qvel`; locked coordinates
    /// are left as they are (the caller keeps them at their locked values).
    pub fn state(&mut self, qpos: &mut [f64], qvel: &mut [f64]) -> Result<(), SceneError> {
        match &self.map {
            None => self.scene.state(qpos, qvel),
            Some(m) => {
                self.scene.state(&mut self.qpos_s, &mut self.qvel_s)?;
                for (s, &o) in self.qpos_s.iter().zip(&m.qpos_index) {
                    qpos[o] = *s;
                }
                for (s, &o) in self.qvel_s.iter().zip(&m.dof_index) {
                    qvel[o] = *s;
                }
                Ok(())
            }
        }
    }

    /// Holds `tau` (oracle robot dofs) for the following steps; entries of
    /// locked dofs must be 0 (nothing can apply them).
    pub fn apply_joint_torques(&mut self, tau: &[f64]) -> Result<(), SceneError> {
        if tau.len() != self.tau.len() {
            return Err(SceneError::Dimension {
                field: "tau",
                expected: self.tau.len(),
                got: tau.len(),
            });
        }
        for (s, &o) in self.tau_s.iter_mut().zip(&self.robot) {
            *s = tau[o];
        }
        self.tau.copy_from_slice(tau);
        self.scene.apply_joint_torques(&self.tau_s)
    }

    /// The held torques (oracle robot dofs).
    pub fn joint_torques(&self) -> &[f64] {
        &self.tau
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.scene.step();
    }

    /// Contacts of the last physics step (bodies are the oracle model's:
    /// locking keeps body indices).
    pub fn contacts(&self) -> &ContactReport {
        self.scene.contacts()
    }

    /// Physics step length (s).
    pub fn dt(&self) -> f64 {
        self.scene.dt()
    }
}
