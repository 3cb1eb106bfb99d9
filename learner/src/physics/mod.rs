//! PIPER's physics: the PINN Φ, the Lagrangian residual, the physics
//! penalty every algorithm adds to its actor loss, and the task constraints.
//!
//! Per learner update, on the replay batch (stored actions a_D):
//! 1. **PINN step** (own Adam, every `pinn_every` updates):
//!    `L_PINN = mean((z(s, a_D) − z_obs)²) + β mean(‖r(s, a_D)‖²) [+ w_E mean(e²)]`,
//!    z the standardised prediction ([`pinn`]), r the scaled residual
//!    ([`residual`]), e the energy residual (Push/Slide).
//! 2. **Penalty** on the policy's differentiable action `a = π(s)`:
//!    `λ(t) · [mean(‖r(s, a)‖²)/n + Σ_k w_k L_k(s, a)]` (`residual_units =
//!    "torque"`: `mean(‖S r‖²)`, N·m), with Φ evaluated on a
//!    plain copy (its parameters get no gradient; θ's gradient flows only
//!    through `a`, as `2 rᵀ S⁻¹(M ∂Φ/∂a − A) ∂π/∂θ`), `λ(t) = λ·min(1, t/T_warm)`,
//!    and the task terms `L_k` of [`tasks`]; off-policy on every
//!    `penalty_every`-th actor step with weight `penalty_every · λ(t)`.
//!
//! The cadence (`pinn_every`, `penalty_every`) defaults to [`cost::cadence`]:
//! the smallest intervals whose modelled cost is at most `cost_share` of the
//! baseline update's.
//!
//! With physics on, the penalty code always runs; at λ = 0 it adds exactly
//! 0 to the actor loss and its gradient (the PINN still trains: the
//! "PINN trained, λ = 0" ablation), which is the baseline algorithm bit for
//! bit. The ablations of the reproduction: residual only (every task weight
//! 0), task terms only (`residual_weight = 0`), both (the default), λ = 0.

pub mod cost;
pub mod data;
pub mod pinn;
pub mod residual;
pub mod tasks;

use crate::algo::{ActorPenalty, CheckpointError, Losses, adam, load_module, load_optim};
use crate::algo::{save_module, save_optim, scalar};
use crate::batch::TensorBatch;
use crate::normalize::RunningNorm;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use data::PhysicsBatch;
use pinn::{Pinn, target_scale};
use piper_protocol::transition::{DOF, Transition};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The Fetch joint effort limits (N·m, N for the finger slides,
/// [`piper_protocol::fetch::EFFORT_LIMITS`]) in f32: the default per-joint
/// torque scale of the residual.
pub const FETCH_TORQUE_SCALE: [f32; DOF] = {
    let mut s = [0.0f32; DOF];
    let mut i = 0;
    while i < DOF {
        s[i] = piper_protocol::fetch::EFFORT_LIMITS[i] as f32;
        i += 1;
    }
    s
};

/// `[physics]`: PIPER's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Add the physics penalty (and train the PINN).
    pub enabled: bool,
    /// λ_phys; `None`: 0.005 off-policy, 0.01 PPO (the paper's).
    pub lambda: Option<f32>,
    /// β of the PINN's residual term.
    pub beta: f32,
    /// PINN hidden widths (the paper: about 162k parameters).
    pub pinn_hidden: Vec<usize>,
    /// PINN Adam step size.
    pub pinn_lr: f64,
    /// Off-policy: a PINN step every this many learner updates; `None`:
    /// [`cost::cadence`]'s, which keeps PIPER's share of the update time at
    /// about `cost_share`.
    pub pinn_every: Option<u64>,
    /// Off-policy: the penalty joins every this many actor steps, weighted
    /// `penalty_every · λ` so that its sum over those steps is λ per step
    /// (to first order; Adam sees a sparser, larger gradient term); `None`:
    /// [`cost::cadence`]'s.
    pub penalty_every: Option<u64>,
    /// The share of the baseline update's time that the default cadence
    /// allows PIPER (PINN step, physics batch and penalty) to add.
    pub cost_share: f32,
    /// Off-policy: the PINN step and the penalty use the first `batch_rows`
    /// rows of each replay batch (0: all; default 256, the whole batch at
    /// the FetchReach sizes). Replay batches are independent
    /// uniform draws, so these rows are a uniform subsample and both terms
    /// stay unbiased estimates of the same expectations. PPO's rollout is
    /// sorted by episode and always uses every row.
    pub batch_rows: usize,
    /// λ ramps linearly from 0 over this many updates (0: no warm-up).
    pub warmup_updates: u64,
    /// Energy residual weight in the PINN loss; `None`: 1 for Push/Slide, 0 otherwise.
    pub energy_weight: Option<f32>,
    /// Reach constraint weight; `None`: 1 on Reach, 0 otherwise.
    pub reach_weight: Option<f32>,
    /// Push constraint weight; `None`: 1 on Push.
    pub push_weight: Option<f32>,
    /// Slide constraint weight; `None`: 1 on Slide.
    pub slide_weight: Option<f32>,
    /// Grasp constraint weight; `None`: 1 on PickAndPlace.
    pub grasp_weight: Option<f32>,
    /// Weight of the Lagrangian residual term `mean(‖r‖²)/n` in the
    /// penalty (0: the task terms alone, an ablation).
    pub residual_weight: f32,
    /// Per-joint torque scale S of the residual.
    pub torque_scale: Vec<f32>,
    /// Units of the penalty's residual term.
    pub residual_units: ResidualUnits,
}

/// The units the penalty measures the residual in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResidualUnits {
    /// `mean_b ‖S⁻¹ r‖² / n`: each joint's residual as a share of its
    /// effort limit, averaged over the n free joints (dimensionless; the
    /// default).
    #[default]
    Scaled,
    /// `mean_b ‖r‖²` in N²·m² (N² for the finger slides), summed over the
    /// joints: the paper's form. With the Fetch effort limits (33.8 … 100)
    /// the same λ weighs the residual about 10³–10⁴ × more than `scaled`.
    Torque,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            enabled: false,
            lambda: None,
            beta: 0.1,
            pinn_hidden: vec![384, 384],
            pinn_lr: 1e-3,
            pinn_every: None,
            penalty_every: None,
            cost_share: 0.1,
            batch_rows: 256,
            warmup_updates: 0,
            energy_weight: None,
            reach_weight: None,
            push_weight: None,
            slide_weight: None,
            grasp_weight: None,
            residual_weight: 1.0,
            torque_scale: FETCH_TORQUE_SCALE.to_vec(),
            residual_units: ResidualUnits::Scaled,
        }
    }
}

/// Which Fetch task (decides the default weights and the PINN's outputs).
pub use piper_protocol::fetch::TaskKind;

/// The resolved weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// λ.
    pub lambda: f32,
    /// β.
    pub beta: f32,
    /// Energy residual in the PINN loss.
    pub energy: f32,
    /// Reach term.
    pub reach: f32,
    /// Push term.
    pub push: f32,
    /// Slide term.
    pub slide: f32,
    /// Grasp term.
    pub grasp: f32,
    /// Residual term.
    pub residual: f32,
}

impl Weights {
    /// Defaults of `cfg` for `family` (`on_policy`: PPO's λ).
    pub fn resolve(cfg: &PhysicsConfig, family: TaskKind, on_policy: bool) -> Weights {
        let on = |w: Option<f32>, f: TaskKind| w.unwrap_or(if family == f { 1.0 } else { 0.0 });
        let energy =
            cfg.energy_weight
                .unwrap_or(if matches!(family, TaskKind::Push | TaskKind::Slide) {
                    1.0
                } else {
                    0.0
                });
        Weights {
            lambda: cfg.lambda.unwrap_or(if on_policy { 0.01 } else { 0.005 }),
            beta: cfg.beta,
            energy,
            reach: on(cfg.reach_weight, TaskKind::Reach),
            push: on(cfg.push_weight, TaskKind::Push),
            slide: on(cfg.slide_weight, TaskKind::Slide),
            grasp: on(cfg.grasp_weight, TaskKind::PickAndPlace),
            residual: cfg.residual_weight,
        }
    }
}

/// The PINN, its optimizer and statistics, and the penalty it defines.
pub struct Physics {
    cfg: PhysicsConfig,
    weights: Weights,
    family: TaskKind,
    obs_dim: usize,
    /// Robot dofs that move (the leading `n` of the record's [`DOF`]).
    n: usize,
    /// Φ (autodiff) and its plain copy for the penalty.
    pinn: Pinn,
    pinn_plain: Pinn,
    opt: ModuleOptimizer,
    /// Running statistics of the PINN targets (q̈_obs, object acceleration).
    targets: RunningNorm,
    inv_scale: Tensor<2>,
    scale: Tensor<2>,
    /// Learner updates seen (warm-up, PINN cadence).
    updates: u64,
    /// Actor steps seen (penalty cadence).
    actor_steps: u64,
    /// The resolved `(pinn_every, penalty_every)`.
    cadence: (u64, u64),
    /// The weight of this update's penalty relative to λ(t) (0: not due).
    penalty_scale: f32,
    raw: Vec<f32>,
}

/// What PIPER does in one learner update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// A PINN step.
    pub pinn: bool,
    /// The actor penalty.
    pub penalty: bool,
}

impl Plan {
    /// Whether the update needs the physics batch.
    pub fn any(self) -> bool {
        self.pinn || self.penalty
    }
}

/// Counters the checkpoint keeps.
#[derive(Serialize, Deserialize)]
struct PhysicsState {
    targets: RunningNorm,
    updates: u64,
    #[serde(default)]
    actor_steps: u64,
}

impl Physics {
    /// PIPER for a task of `obs_dim` observations, `action_dim` actions and
    /// `free_dofs` moving robot dofs (the residual, the PINN's joint outputs
    /// and the telemetry cover those only; clamped to 1..=[`DOF`]). An unset
    /// `pinn_every` / `penalty_every` means every update here; the learner
    /// fills them from [`cost::cadence`] first.
    pub fn new(
        cfg: &PhysicsConfig,
        family: TaskKind,
        on_policy: bool,
        dims: (usize, usize, usize),
        device: &Device,
    ) -> Physics {
        let (obs_dim, action_dim, free_dofs) = dims;
        let n = free_dofs.clamp(1, DOF);
        let out = n + if family.has_object() { 3 } else { 0 };
        let ad = device.clone().autodiff();
        // Φ's input: the observation, q and q̇ of the free joints, the action.
        let pinn = Pinn::new(obs_dim + 2 * n, action_dim, &cfg.pinn_hidden, out, &ad);
        crate::nets::params::flat_params(&pinn);
        let scale: Vec<f32> = (0..n)
            .map(|j| cfg.torque_scale.get(j).copied().unwrap_or(1.0).max(1e-6))
            .collect();
        let inv: Vec<f32> = scale.iter().map(|s| 1.0 / s).collect();
        Physics {
            weights: Weights::resolve(cfg, family, on_policy),
            pinn_plain: pinn.valid(),
            pinn,
            opt: adam(),
            targets: RunningNorm::new(out, f64::MAX),
            inv_scale: Tensor::<2>::from_data(TensorData::new(inv, [1, n]), device),
            scale: Tensor::<2>::from_data(TensorData::new(scale, [1, n]), device),
            updates: 0,
            actor_steps: 0,
            cadence: (
                cfg.pinn_every.unwrap_or(1).max(1),
                cfg.penalty_every.unwrap_or(1).max(1),
            ),
            penalty_scale: 1.0,
            raw: Vec::new(),
            cfg: cfg.clone(),
            family,
            obs_dim,
            n,
        }
    }

    /// The robot dofs the residual covers.
    pub fn free_dofs(&self) -> usize {
        self.n
    }

    /// The resolved weights.
    pub fn weights(&self) -> Weights {
        self.weights
    }

    /// PINN parameters.
    pub fn pinn_params(&self) -> usize {
        self.pinn.num_params()
    }

    /// The PINN (autodiff copy).
    pub fn pinn(&self) -> &Pinn {
        &self.pinn
    }

    /// Adds an accepted transition's targets to the running statistics.
    pub fn observe(&mut self, t: &Transition) {
        self.raw.clear();
        self.raw.extend_from_slice(&t.qdd_obs[..self.n]);
        if self.family.has_object() {
            let v = piper_protocol::fetch::object_velocity(&t.obs);
            let v2 = piper_protocol::fetch::object_velocity(&t.next_obs);
            for k in 0..3 {
                self.raw.push((v2[k] - v[k]) / data::DT);
            }
        }
        self.targets.update(&self.raw);
    }

    /// The task's object flag (for building physics batches).
    pub fn has_object(&self) -> bool {
        self.family.has_object()
    }

    /// Φ's state input for the rows `p` describes: the observation part of
    /// the batch's first rows, then q and q̇ of the free joints.
    fn state(&self, batch: &TensorBatch, p: &PhysicsBatch) -> Tensor<2> {
        let rows = p.rows();
        let obs = batch.x.clone().slice(s![0..rows, 0..self.obs_dim]);
        Tensor::cat(vec![obs, p.q.clone(), p.qd.clone()], 1)
    }

    /// Φ's prediction `(q̈̂ [B, n], â [B, 3] or None)` of `pinn` on `a`.
    fn predict(
        &self,
        pinn: &Pinn,
        batch: &TensorBatch,
        p: &PhysicsBatch,
        action: Tensor<2>,
    ) -> (Tensor<2>, Option<Tensor<2>>) {
        let device = batch.x.device();
        let (mu, sd) = target_scale(&self.targets, &device);
        let phi = pinn.forward(self.state(batch, p), action) * sd + mu;
        let n = self.n;
        let qdd = phi.clone().slice(s![.., 0..n]);
        let acc = self
            .family
            .has_object()
            .then(|| phi.slice(s![.., n..n + 3]));
        (qdd, acc)
    }

    /// The resolved `(pinn_every, penalty_every)`.
    pub fn cadence(&self) -> (u64, u64) {
        self.cadence
    }

    /// Plans an off-policy learner update whose algorithm steps the actor
    /// (`actor_step`) or not, advancing the cadence counters.
    pub fn plan(&mut self, actor_step: bool) -> Plan {
        let (pinn_every, penalty_every) = self.cadence;
        let pinn = self.updates.is_multiple_of(pinn_every);
        self.updates += 1;
        let penalty = actor_step && self.actor_steps.is_multiple_of(penalty_every);
        if actor_step {
            self.actor_steps += 1;
        }
        self.penalty_scale = if penalty { penalty_every as f32 } else { 0.0 };
        Plan { pinn, penalty }
    }

    /// Plans an on-policy (PPO) rollout update of `pinn_steps` PINN steps:
    /// the penalty joins every minibatch at weight λ(t).
    pub fn plan_rollout(&mut self, pinn_steps: usize) -> Plan {
        self.updates += pinn_steps as u64;
        self.penalty_scale = 1.0;
        Plan {
            pinn: pinn_steps > 0,
            penalty: true,
        }
    }

    /// One PINN step on the batch's stored actions; its losses go into
    /// `out`. `p` describes the batch's first `p.rows()` rows.
    pub fn train_pinn(&mut self, batch: &TensorBatch, p: &PhysicsBatch, out: &mut Losses) {
        let device = batch.x.device();
        let (mu, sd) = target_scale(&self.targets, &device);
        let rows = p.rows();
        let action = head(&batch.action, rows);
        let z = self.pinn.forward(self.state(batch, p), action.clone());
        let mut target = p.qdd_obs.clone();
        if let Some(o) = &p.object {
            target = Tensor::cat(vec![target, o.acc_obs.clone()], 1);
        }
        let z_obs = (target - mu.clone()) / sd.clone();
        let data = (z.clone() - z_obs).square().mean();
        let phi = z * sd + mu;
        let qdd = phi.slice(s![.., 0..self.n]);
        let r = residual::residual(p, qdd, action, &self.inv_scale);
        let res = r.clone().square().mean();
        let mut loss = data.clone() + res.clone().mul_scalar(self.weights.beta);
        if self.weights.energy != 0.0 {
            let e = residual::energy_residual(p, r, &self.scale).square().mean();
            out.push("pinn_energy", scalar(e.clone().inner()));
            loss = loss + e.mul_scalar(self.weights.energy);
        }
        out.push("pinn_data", scalar(data.inner()));
        out.push("pinn_residual", scalar(res.inner()));
        out.push("pinn_loss", scalar(loss.clone().inner()));
        let g = GradientsParams::from_grads(loss.backward(), &self.pinn);
        self.pinn = self.opt.step(self.cfg.pinn_lr, self.pinn.clone(), g);
        self.pinn_plain = self.pinn.valid();
    }

    /// Sets the PINN's learning rate (a schedule, e.g. for offline training).
    pub fn set_pinn_lr(&mut self, lr: f64) {
        self.cfg.pinn_lr = lr;
    }

    /// λ(t).
    pub fn lambda_now(&self) -> f32 {
        let w = self.cfg.warmup_updates;
        let ramp = if w == 0 {
            1.0
        } else {
            (self.updates as f32 / w as f32).min(1.0)
        };
        self.weights.lambda * ramp
    }

    /// Saves the PINN, its optimizer and statistics.
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        save_module(&self.pinn, dir, "pinn")?;
        save_optim(&self.opt, dir, "pinn")?;
        let path = dir.join("physics.json");
        let s = PhysicsState {
            targets: self.targets.clone(),
            updates: self.updates,
            actor_steps: self.actor_steps,
        };
        let text = serde_json::to_string(&s).map_err(|e| CheckpointError::new(&path, e))?;
        std::fs::write(&path, text).map_err(|e| CheckpointError::new(&path, e))
    }

    /// Loads what [`Physics::save`] wrote.
    pub fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.pinn = load_module(self.pinn.clone(), dir, "pinn")?;
        self.pinn_plain = self.pinn.valid();
        self.opt = load_optim(dir, "pinn")?;
        let path = dir.join("physics.json");
        let text = std::fs::read_to_string(&path).map_err(|e| CheckpointError::new(&path, e))?;
        let s: PhysicsState =
            serde_json::from_str(&text).map_err(|e| CheckpointError::new(&path, e))?;
        self.targets = s.targets;
        self.updates = s.updates;
        self.actor_steps = s.actor_steps;
        Ok(())
    }
}

impl ActorPenalty for Physics {
    fn penalty(
        &self,
        batch: &TensorBatch,
        action: Tensor<2>,
        out: &mut Losses,
    ) -> Option<Tensor<1>> {
        let p = batch.physics.as_ref()?;
        if self.penalty_scale == 0.0 {
            return None;
        }
        let lambda = self.lambda_now();
        // The terms are estimated on the rows the physics batch describes.
        let action = head(&action, p.rows());
        let (qdd, acc) = self.predict(&self.pinn_plain, batch, p, action.clone());
        let r = residual::residual(p, qdd.clone(), action.clone(), &self.inv_scale);
        // Telemetry: per-joint RMS residual and the total.
        let per_joint = r.clone().inner().square().mean_dim(0).sqrt();
        for (j, v) in per_joint.into_data().iter::<f32>().enumerate() {
            out.push(JOINT_NAMES[j.min(DOF - 1)], v);
        }
        let l_phys = match self.cfg.residual_units {
            ResidualUnits::Scaled => r.square().sum_dim(1).mean().div_scalar(self.n as f64),
            ResidualUnits::Torque => (r * self.scale.clone()).square().sum_dim(1).mean(),
        };
        let lp = scalar(l_phys.clone().inner());
        out.push("r_norm", lp.sqrt());
        out.push("l_phys", lp);
        let w = self.weights;
        let mut total = l_phys.mul_scalar(w.residual);
        if w.reach != 0.0
            && let Some(g) = &p.grip
        {
            let t = tasks::reach(g, qdd);
            out.push("task_reach", scalar(t.clone().inner()));
            total = total + t.mul_scalar(w.reach);
        }
        if let (Some(o), Some(acc)) = (&p.object, acc) {
            if w.push != 0.0 {
                let t = tasks::push(o, acc.clone());
                out.push("task_push", scalar(t.clone().inner()));
                total = total + t.mul_scalar(w.push);
            }
            if w.slide != 0.0 {
                let t = tasks::slide(o, acc.clone());
                out.push("task_slide", scalar(t.clone().inner()));
                total = total + t.mul_scalar(w.slide);
            }
            if w.grasp != 0.0 && self.n == DOF {
                let tau = residual::torque(p, action).slice(s![.., 7..9]);
                let t = tasks::grasp(o, acc, tau);
                out.push("task_grasp", scalar(t.clone().inner()));
                total = total + t.mul_scalar(w.grasp);
            }
        }
        // Telemetry per actor step (λ·L); the loss carries the cadence's k.
        let weighted = total.mul_scalar(lambda);
        out.push("lambda", lambda);
        out.push("lambda_l_phys", scalar(weighted.clone().inner()));
        Some(weighted.mul_scalar(self.penalty_scale))
    }
}

/// The first `rows` rows of `t` (`t` itself when it has no more).
fn head(t: &Tensor<2>, rows: usize) -> Tensor<2> {
    if t.dims()[0] > rows {
        t.clone().slice(s![0..rows, ..])
    } else {
        t.clone()
    }
}

/// Telemetry names of the per-joint residuals.
pub const JOINT_NAMES: [&str; DOF] = [
    "r_shoulder_pan",
    "r_shoulder_lift",
    "r_upperarm_roll",
    "r_elbow_flex",
    "r_forearm_roll",
    "r_wrist_flex",
    "r_wrist_roll",
    "r_finger_r",
    "r_finger_l",
];
