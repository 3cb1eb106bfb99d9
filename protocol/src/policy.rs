//! The policy network as a flat `f32` vector: what the learner broadcasts and
//! what an actor evaluates, without burn on the actor side.
//!
//! Input: `x = [observation, desired_goal]` (`input_dim = obs_dim + 3`), or
//! with [`PolicySpec::goal_error`] `x = [observation, desired_goal,
//! achieved_goal − desired_goal]` (`obs_dim + 6`): the goal error as its own
//! feature, so that a network resolves the 5 cm success radius without first
//! learning to subtract two inputs; normalised as `clip((x − μ) · s, −clip, clip)` with `s = 1/√(σ² + ε)`.
//! Network: `Linear → ReLU → … → Linear`; each `Linear` is stored as its
//! weight `[d_in, d_out]` row-major followed by its bias `[d_out]` (burn's
//! default `Row` layout and traversal order). The head reads the output:
//!
//! | kind | MLP output | deterministic action | exploration |
//! |---|---|---|---|
//! | `SquashedGaussian` (SAC, TQC) | `[μ, log σ]` (2A) | `tanh μ` | `tanh(μ + σ ε)` |
//! | `Deterministic` (TD3, DDPG) | `u` (A) | `tanh u` | `clip(tanh u + N(0, σ_expl²))` |
//! | `Gaussian` (PPO) | `μ` (A), plus a state-independent `log σ` (A) | `μ` | `μ + σ ε` |
//!
//! Flat order: `[μ_x (input_dim), s_x (input_dim), MLP layers…, log σ (Gaussian only)]`.

use crate::transition::GOAL;

/// `log σ` is clamped to this range (SB3's SAC: −20, 2).
pub const LOG_STD_MIN: f32 = -20.0;
/// Upper clamp of `log σ`.
pub const LOG_STD_MAX: f32 = 2.0;

/// How the MLP output becomes an action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum PolicyKind {
    /// tanh-squashed Gaussian with state-dependent σ (SAC, TQC).
    SquashedGaussian = 1,
    /// tanh of a deterministic output (TD3, DDPG).
    Deterministic = 2,
    /// Unsquashed Gaussian with a state-independent σ (PPO).
    Gaussian = 3,
}

impl PolicyKind {
    /// From the wire code.
    pub fn from_code(code: u32) -> Option<PolicyKind> {
        match code {
            1 => Some(PolicyKind::SquashedGaussian),
            2 => Some(PolicyKind::Deterministic),
            3 => Some(PolicyKind::Gaussian),
            _ => None,
        }
    }
}

/// Shape of a policy.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicySpec {
    /// Head kind.
    pub kind: PolicyKind,
    /// Network input width ([`input_dim`] of the observation width).
    pub input_dim: usize,
    /// The input appends `achieved_goal − desired_goal` ([`policy_input`]).
    pub goal_error: bool,
    /// Hidden widths.
    pub hidden: Vec<usize>,
    /// Action width.
    pub action_dim: usize,
    /// Normalised inputs are clipped to ±this.
    pub obs_clip: f32,
}

/// Why a flat vector does not fit a spec.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PolicyError {
    /// Wrong length.
    #[error("policy weights have {got} values, the spec needs {expected}")]
    Length {
        /// Needed.
        expected: usize,
        /// Given.
        got: usize,
    },
    /// A NaN or infinite weight.
    #[error("policy weight {index} is not finite")]
    NonFinite {
        /// Its index.
        index: usize,
    },
    /// Input of the wrong width.
    #[error("policy input has {got} values, expected {expected}")]
    Input {
        /// Needed.
        expected: usize,
        /// Given.
        got: usize,
    },
}

impl PolicySpec {
    /// Width of the MLP output.
    pub fn mlp_out(&self) -> usize {
        match self.kind {
            PolicyKind::SquashedGaussian => 2 * self.action_dim,
            _ => self.action_dim,
        }
    }

    /// Layer widths `[input, hidden…, out]`.
    pub fn dims(&self) -> Vec<usize> {
        let mut d = vec![self.input_dim];
        d.extend(&self.hidden);
        d.push(self.mlp_out());
        d
    }

    /// Parameters of the MLP (and `log σ`), the part burn owns.
    pub fn net_params(&self) -> usize {
        let mlp: usize = self.dims().windows(2).map(|w| w[0] * w[1] + w[1]).sum();
        mlp + if self.kind == PolicyKind::Gaussian {
            self.action_dim
        } else {
            0
        }
    }

    /// Length of the flat vector (normaliser + network).
    pub fn flat_len(&self) -> usize {
        2 * self.input_dim + self.net_params()
    }
}

/// Width of the network input for an observation of `obs_dim` values:
/// `obs_dim + 3`, or `obs_dim + 6` with the goal error.
pub fn input_dim(obs_dim: usize, goal_error: bool) -> usize {
    obs_dim + if goal_error { 2 * GOAL } else { GOAL }
}

/// Builds the network input into `out`: `[observation, desired_goal]`, and
/// with `goal_error` also `achieved_goal − desired_goal`.
pub fn policy_input(
    observation: &[f32],
    achieved_goal: &[f32; GOAL],
    desired_goal: &[f32; GOAL],
    goal_error: bool,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.extend_from_slice(observation);
    out.extend_from_slice(desired_goal);
    if goal_error {
        out.extend(achieved_goal.iter().zip(desired_goal).map(|(a, g)| a - g));
    }
}

/// Normalises `x` into `out`: `clip((x − μ)·s, −clip, clip)` — the one
/// formula both the learner (batches) and the actors (single steps) use.
pub fn normalize_into(x: &[f32], mean: &[f32], scale: &[f32], clip: f32, out: &mut [f32]) {
    for (((o, x), m), s) in out.iter_mut().zip(x).zip(mean).zip(scale) {
        *o = ((x - m) * s).clamp(-clip, clip);
    }
}

/// Two independent standard-normal draws from two uniforms in (0, 1]
/// (Box–Muller), for exploration and reparameterisation noise.
pub fn box_muller(u1: f64, u2: f64) -> (f64, f64) {
    let r = (-2.0 * u1.max(f64::MIN_POSITIVE).ln()).sqrt();
    let t = std::f64::consts::TAU * u2;
    (r * t.cos(), r * t.sin())
}

/// A policy evaluated from its flat vector (allocation-free per call).
#[derive(Clone, Debug)]
pub struct Policy {
    spec: PolicySpec,
    /// `spec.dims()`, kept so a forward pass does not allocate.
    dims: Vec<usize>,
    flat: Vec<f32>,
    a: Vec<f32>,
    b: Vec<f32>,
}

/// The head's reading of one forward pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadOut<'a> {
    /// Pre-squash mean (SquashedGaussian), raw output (Deterministic) or mean (Gaussian).
    pub mean: &'a [f32],
    /// `log σ` (clamped), empty for Deterministic.
    pub log_std: &'a [f32],
}

impl Policy {
    /// A policy with weights `flat` (checked: length and finiteness).
    pub fn new(spec: PolicySpec, flat: Vec<f32>) -> Result<Policy, PolicyError> {
        if flat.len() != spec.flat_len() {
            return Err(PolicyError::Length {
                expected: spec.flat_len(),
                got: flat.len(),
            });
        }
        if let Some(index) = flat.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::NonFinite { index });
        }
        let dims = spec.dims();
        let w = dims.iter().copied().max().unwrap_or(0);
        Ok(Policy {
            dims,
            spec,
            flat,
            a: vec![0.0; w],
            b: vec![0.0; w],
        })
    }

    /// The spec.
    pub fn spec(&self) -> &PolicySpec {
        &self.spec
    }

    /// The flat weights.
    pub fn flat(&self) -> &[f32] {
        &self.flat
    }

    /// Replaces the weights (same spec).
    pub fn set_flat(&mut self, flat: &[f32]) -> Result<(), PolicyError> {
        if flat.len() != self.flat.len() {
            return Err(PolicyError::Length {
                expected: self.flat.len(),
                got: flat.len(),
            });
        }
        if let Some(index) = flat.iter().position(|v| !v.is_finite()) {
            return Err(PolicyError::NonFinite { index });
        }
        self.flat.copy_from_slice(flat);
        Ok(())
    }

    /// One forward pass on the raw input `x` (normalised here).
    pub fn forward(&mut self, x: &[f32]) -> Result<HeadOut<'_>, PolicyError> {
        let s = &self.spec;
        let n = s.input_dim;
        if x.len() != n {
            return Err(PolicyError::Input {
                expected: n,
                got: x.len(),
            });
        }
        let (mu, rest) = self.flat.split_at(n);
        let (scale, mut w) = rest.split_at(n);
        normalize_into(x, mu, scale, s.obs_clip, &mut self.a[..n]);
        let layers = self.dims.len() - 1;
        for (l, d) in self.dims.windows(2).enumerate() {
            let (din, dout) = (d[0], d[1]);
            let (weight, r) = w.split_at(din * dout);
            let (bias, r) = r.split_at(dout);
            w = r;
            let out = &mut self.b[..dout];
            out.copy_from_slice(bias);
            for (i, &xi) in self.a[..din].iter().enumerate() {
                let row = &weight[i * dout..(i + 1) * dout];
                for (o, wij) in out.iter_mut().zip(row) {
                    *o += xi * wij;
                }
            }
            if l + 1 < layers {
                for o in out.iter_mut() {
                    *o = o.max(0.0);
                }
            }
            std::mem::swap(&mut self.a, &mut self.b);
        }
        let ad = s.action_dim;
        let out = &mut self.a[..s.mlp_out()];
        match s.kind {
            PolicyKind::SquashedGaussian => {
                for v in &mut out[ad..] {
                    *v = v.clamp(LOG_STD_MIN, LOG_STD_MAX);
                }
                let (mean, log_std) = out.split_at(ad);
                Ok(HeadOut { mean, log_std })
            }
            PolicyKind::Deterministic => Ok(HeadOut {
                mean: out,
                log_std: &[],
            }),
            PolicyKind::Gaussian => Ok(HeadOut {
                mean: out,
                log_std: w,
            }),
        }
    }

    /// The deterministic action (evaluation) into `action`.
    pub fn deterministic(&mut self, x: &[f32], action: &mut [f32]) -> Result<(), PolicyError> {
        let kind = self.spec.kind;
        let h = self.forward(x)?;
        for (a, m) in action.iter_mut().zip(h.mean) {
            *a = match kind {
                PolicyKind::Gaussian => *m,
                _ => m.tanh(),
            };
        }
        Ok(())
    }

    /// An exploration action given standard-normal draws `eps` (one per
    /// action dim); `sigma` is the Deterministic head's exploration noise.
    pub fn explore(
        &mut self,
        x: &[f32],
        eps: &[f32],
        sigma: f32,
        action: &mut [f32],
    ) -> Result<(), PolicyError> {
        let kind = self.spec.kind;
        let h = self.forward(x)?;
        for (i, a) in action.iter_mut().enumerate() {
            let e = eps.get(i).copied().unwrap_or(0.0);
            *a = match kind {
                PolicyKind::SquashedGaussian => (h.mean[i] + h.log_std[i].exp() * e).tanh(),
                PolicyKind::Deterministic => (h.mean[i].tanh() + sigma * e).clamp(-1.0, 1.0),
                PolicyKind::Gaussian => {
                    h.mean[i] + h.log_std[i].clamp(LOG_STD_MIN, LOG_STD_MAX).exp() * e
                }
            };
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: PolicyKind) -> PolicySpec {
        PolicySpec {
            kind,
            input_dim: 3,
            goal_error: false,
            hidden: vec![4],
            action_dim: 2,
            obs_clip: 5.0,
        }
    }

    #[test]
    fn goal_error_appends_achieved_minus_desired() {
        let mut x = Vec::new();
        policy_input(&[7.0], &[1.0, 2.0, 3.0], &[0.5, 2.5, 3.0], false, &mut x);
        assert_eq!(x, [7.0, 0.5, 2.5, 3.0]);
        assert_eq!(x.len(), input_dim(1, false));
        policy_input(&[7.0], &[1.0, 2.0, 3.0], &[0.5, 2.5, 3.0], true, &mut x);
        assert_eq!(x, [7.0, 0.5, 2.5, 3.0, 0.5, -0.5, 0.0]);
        assert_eq!(x.len(), input_dim(1, true));
    }

    #[test]
    fn flat_length_counts_normaliser_layers_and_log_std() {
        let s = spec(PolicyKind::SquashedGaussian);
        assert_eq!(s.flat_len(), 6 + (3 * 4 + 4) + (4 * 4 + 4));
        let g = spec(PolicyKind::Gaussian);
        assert_eq!(g.flat_len(), 6 + (3 * 4 + 4) + (4 * 2 + 2) + 2);
    }

    #[test]
    fn forward_matches_a_hand_computation() {
        // Identity-ish net: input 3 → hidden 4 → 2, deterministic head.
        let s = spec(PolicyKind::Deterministic);
        let mut flat = vec![0.0f32; s.flat_len()];
        flat[3..6].fill(1.0); // scale 1, mean 0
        let w1 = 6;
        // hidden j = x_j for j < 3, hidden 3 = −x_0 (ReLU cuts it for x_0 > 0)
        for j in 0..3 {
            flat[w1 + j * 4 + j] = 1.0;
        }
        flat[w1 + 3] = -1.0;
        let b1 = w1 + 12;
        flat[b1] = 0.5;
        let w2 = b1 + 4;
        // out0 = h0 + h3, out1 = h1 − h2 + bias 0.25
        flat[w2] = 1.0;
        flat[w2 + 3 * 2] = 1.0;
        flat[w2 + 2 + 1] = 1.0;
        flat[w2 + 2 * 2 + 1] = -1.0;
        flat[w2 + 8 + 1] = 0.25;
        let mut p = Policy::new(s, flat).expect("fits");
        let h = p.forward(&[1.0, 2.0, 7.0]).expect("dims");
        // h = relu([1.5, 2, 7, −1]) = [1.5, 2, 5 (clipped input), 0]
        assert_eq!(h.mean, &[1.5, 2.0 - 5.0 + 0.25]);
        let mut a = [0.0; 2];
        p.deterministic(&[1.0, 2.0, 7.0], &mut a).expect("dims");
        assert_eq!(a, [1.5f32.tanh(), (-2.75f32).tanh()]);
    }

    #[test]
    fn bad_weights_and_inputs_are_errors() {
        let s = spec(PolicyKind::Gaussian);
        let n = s.flat_len();
        assert!(matches!(
            Policy::new(s.clone(), vec![0.0; n - 1]),
            Err(PolicyError::Length { .. })
        ));
        let mut bad = vec![0.0; n];
        bad[7] = f32::NAN;
        assert_eq!(
            Policy::new(s.clone(), bad).err(),
            Some(PolicyError::NonFinite { index: 7 })
        );
        let mut p = Policy::new(s, vec![0.0; n]).expect("fits");
        assert!(matches!(
            p.forward(&[0.0; 2]),
            Err(PolicyError::Input {
                expected: 3,
                got: 2
            })
        ));
    }
}
