//! Automatic entropy tuning, shared by SAC and TQC (Haarnoja et al. 2018,
//! "Soft Actor-Critic Algorithms and Applications", §5):
//!
//! `α = exp(log α)`, `J(log α) = −E_{a∼π}[log α · (log π(a|s) + H̄)]`,
//! with the target entropy `H̄ = −dim(A)` by default. The gradient step uses
//! the pre-update α for the critic target and the actor loss, as SB3 does.

use super::{CheckpointError, adam, load_module, load_optim, save_module, save_optim, scalar};
use burn::module::Param;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use std::path::Path;

/// The target entropy: the configured one, or −dim(A) (SB3's "auto").
pub fn target_entropy(configured: Option<f32>, action_dim: usize) -> f32 {
    configured.unwrap_or(-(action_dim as f32))
}

/// `log α` as a one-parameter module (so Adam and burnpack handle it).
#[derive(Module, Debug)]
pub struct LogAlpha {
    /// The value, shape `[1]`.
    pub value: Param<Tensor<1>>,
}

/// The temperature α, fixed or tuned.
pub struct Entropy {
    log_alpha: LogAlpha,
    opt: ModuleOptimizer,
    /// H̄; `None` = fixed α.
    target: Option<f32>,
    lr: f64,
}

impl Entropy {
    /// α starting at `init`, tuned toward `target` entropy (or fixed if `None`).
    pub fn new(init: f32, target: Option<f32>, lr: f64, device: &Device) -> Entropy {
        let v = Tensor::<1>::from_data(TensorData::new(vec![init.ln()], [1]), device);
        Entropy {
            log_alpha: LogAlpha {
                value: Param::from_tensor(v),
            },
            opt: adam(),
            target,
            lr,
        }
    }

    /// The current α.
    pub fn alpha(&self) -> f32 {
        scalar(self.log_alpha.value.val().inner()).exp()
    }

    /// One step on `J(log α)` given the (plain) log-probabilities `[B, 1]`
    /// of fresh policy actions; returns the loss (0 when α is fixed).
    pub fn update(&mut self, logp: Tensor<2>) -> f32 {
        let Some(target) = self.target else {
            return 0.0;
        };
        let term = logp.add_scalar(target).mean();
        let loss = (self.log_alpha.value.val() * term).neg();
        let value = scalar(loss.clone().inner());
        let g = GradientsParams::from_grads(loss.backward(), &self.log_alpha);
        self.log_alpha = self.opt.step(self.lr, self.log_alpha.clone(), g);
        value
    }

    /// Records α (the value the update used), the temperature loss and the
    /// policy entropy estimate `−mean log π` into `out`.
    pub fn record(out: &mut super::Losses, alpha: f32, alpha_loss: f32, logp: Tensor<2>) {
        out.push("alpha", alpha);
        out.push("alpha_loss", alpha_loss);
        out.push("entropy", -scalar(logp.inner().mean()));
    }

    /// Saves `log α` and its optimizer.
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        save_module(&self.log_alpha, dir, "log_alpha")?;
        save_optim(&self.opt, dir, "log_alpha")
    }

    /// Loads what [`Entropy::save`] wrote.
    pub fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.log_alpha = load_module(self.log_alpha.clone(), dir, "log_alpha")?;
        self.opt = load_optim(dir, "log_alpha")?;
        Ok(())
    }
}
