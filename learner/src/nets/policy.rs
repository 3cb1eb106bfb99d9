//! The policy network on the learner side (burn), laid out exactly as
//! [`piper_protocol::policy`] reads it on the actor side: an [`Mlp`] and, for
//! the Gaussian (PPO) head, a state-independent `log σ` parameter.
//!
//! Heads (A = action dims, `u = μ + σ ε`, ε ~ N(0, I)):
//! - squashed Gaussian (SAC, TQC): `a = tanh u`,
//!   `log π(a|s) = Σᵢ [log N(uᵢ; μᵢ, σᵢ) − log(1 − tanh² uᵢ)]`, with
//!   `log(1 − tanh² u) = 2 (ln 2 − u − softplus(−2u))` (stable form);
//! - deterministic (TD3): `a = tanh(out)`;
//! - Gaussian (PPO): `log π(a|s) = Σᵢ [−(aᵢ − μᵢ)²/(2σᵢ²) − log σᵢ − ½ ln 2π]`,
//!   entropy `Σᵢ (log σᵢ + ½ ln(2πe))`.

use super::mlp::{Mlp, MlpConfig};
use burn::module::Param;
use burn::prelude::*;
use burn::tensor::activation::softplus;
use piper_protocol::policy::{LOG_STD_MAX, LOG_STD_MIN, PolicyKind, PolicySpec};

const HALF_LN_2PI: f64 = 0.918_938_533_204_672_7;

/// Policy network.
#[derive(Module, Debug)]
pub struct PolicyNet {
    /// The trunk (`input → hidden → mlp_out`).
    pub mlp: Mlp,
    /// State-independent `log σ` (Gaussian head only).
    pub log_std: Option<Param<Tensor<1>>>,
    /// Head kind (code of [`PolicyKind`]).
    #[module(skip)]
    pub kind: u32,
    /// Action width.
    #[module(skip)]
    pub action_dim: usize,
}

impl PolicyNet {
    /// A network of `spec` on `device`; `log_std_init` seeds the Gaussian head's `log σ`.
    pub fn new(spec: &PolicySpec, log_std_init: f32, device: &Device) -> PolicyNet {
        let mlp = MlpConfig::new(spec.input_dim, spec.hidden.clone(), spec.mlp_out()).init(device);
        let log_std = (spec.kind == PolicyKind::Gaussian).then(|| {
            Param::from_tensor(Tensor::<1>::from_data(
                TensorData::new(vec![log_std_init; spec.action_dim], [spec.action_dim]),
                device,
            ))
        });
        PolicyNet {
            mlp,
            log_std,
            kind: spec.kind as u32,
            action_dim: spec.action_dim,
        }
    }

    /// Squashed-Gaussian sample with reparameterisation: `(a [B,A], log π [B,1])`.
    pub fn sample_squashed(&self, x: Tensor<2>, eps: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = self.mlp.forward(x);
        let a = self.action_dim;
        let mean = out.clone().slice(s![.., 0..a]);
        let log_std = out.slice(s![.., a..2 * a]).clamp(LOG_STD_MIN, LOG_STD_MAX);
        let u = mean + log_std.clone().exp() * eps.clone();
        let logp_u = (eps.square().mul_scalar(-0.5) - log_std)
            .sub_scalar(HALF_LN_2PI)
            .sum_dim(1);
        let log_det = (u.clone().neg() - softplus(u.clone().mul_scalar(-2.0), 1.0))
            .add_scalar(std::f64::consts::LN_2)
            .mul_scalar(2.0)
            .sum_dim(1);
        (u.tanh(), logp_u - log_det)
    }

    /// Deterministic action `tanh(out)` (TD3) or `tanh μ` (squashed head).
    pub fn deterministic(&self, x: Tensor<2>) -> Tensor<2> {
        let out = self.mlp.forward(x);
        out.slice(s![.., 0..self.action_dim]).tanh()
    }

    /// Gaussian head: `(μ [B,A], log σ [1,A])`.
    pub fn gaussian(&self, x: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let mean = self.mlp.forward(x);
        let log_std = match &self.log_std {
            Some(p) => p.val().unsqueeze_dim::<2>(0),
            None => mean.zeros_like().slice(s![0..1, ..]),
        };
        (mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX))
    }

    /// Gaussian head: `(log π(a|s) [B,1], entropy [1,1])` of actions `a`.
    pub fn gaussian_log_prob(&self, x: Tensor<2>, a: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let (mean, log_std) = self.gaussian(x);
        let std = log_std.clone().exp();
        let z = (a - mean) / std;
        let logp = (z.square().mul_scalar(-0.5) - log_std.clone())
            .sub_scalar(HALF_LN_2PI)
            .sum_dim(1);
        let entropy = log_std.add_scalar(HALF_LN_2PI + 0.5).sum_dim(1);
        (logp, entropy)
    }
}
