//! Batch-normalised critic ensembles, CrossQ's critics (Bhatt et al., ICLR
//! 2024): `n` MLPs `Q_k(s, a)` with batch normalisation on the input and
//! after every hidden activation,
//!
//! `h₀ = BN([x, a])`, `h_l = BN_k,l(relu(h_{l−1} W_k,l + b_k,l))`,
//! `Q_k = h_L W_k,out + b_k,out`,
//!
//! where `BN(h) = γ (h − μ) / √(σ² + ε) + β` normalises every feature of
//! every critic over the batch. In training mode μ and σ² are the batch's
//! own (biased) statistics, and gradients flow through them; the running
//! statistics `μ̄ ← (1 − m) μ̄ + m μ` (and σ̄² alike) are updated on the
//! side. In evaluation mode μ̄ and σ̄² are used. CrossQ calls the critic in
//! training mode on the joint batch `[(s, a); (s', a')]`, so that both halves
//! see the same statistics, and in evaluation mode in the actor loss.
//!
//! Batch renormalisation (Ioffe 2017; SBX's CrossQ after a warm-up) keeps
//! the two modes close: training mode normalises as
//! `γ ((h − μ)/σ · r + d) + β`, with `σ = √(σ² + ε)`, `σ̄ = √(σ̄² + ε)` and
//! the constants (no gradient) `r = clip(σ/σ̄, 1/r_max, r_max)`,
//! `d = clip((μ − μ̄)/σ̄, −d_max, d_max)`: unclipped, that is the running
//! statistics' normalisation `(h − μ̄)/σ̄`, with the gradient of the batch's.
//!
//! The layout is [`super::critic::Critics`]'s: layer `l` of all critics is
//! one `[n, d_in, d_out]` weight and `[n, 1, d_out]` bias, and the hidden
//! normalisations hold `[n, 1, d_out]` γ, β, μ̄, σ̄². The input normalisation
//! is shared by the critics (its statistics are the same for all, and a
//! per-critic γ, β before a linear layer would be absorbed by its weights).

use super::critic::stacked_layers;
use burn::module::{Param, RunningState};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// ε of every normalisation.
const EPS: f64 = 1e-5;

/// `n` batch-normalised critics on `[x, a]`.
#[derive(Module, Debug)]
pub struct BnCritics {
    /// Per layer, input first: weights `[n, d_in, d_out]`.
    pub weights: Vec<Param<Tensor<3>>>,
    /// Per layer: biases `[n, 1, d_out]`.
    pub biases: Vec<Param<Tensor<3>>>,
    /// Input normalisation's scale and shift, `[1, d_in]` each.
    pub input_gamma: Param<Tensor<2>>,
    /// See `input_gamma`.
    pub input_beta: Param<Tensor<2>>,
    /// Running mean and variance of the input, `[1, d_in]`.
    pub input_mean: RunningState<Tensor<2>>,
    /// See `input_mean`.
    pub input_var: RunningState<Tensor<2>>,
    /// Per hidden layer: scale γ `[n, 1, d]`.
    pub gammas: Vec<Param<Tensor<3>>>,
    /// Per hidden layer: shift β `[n, 1, d]`.
    pub betas: Vec<Param<Tensor<3>>>,
    /// Per hidden layer: running mean `[n, 1, d]`.
    pub means: Vec<RunningState<Tensor<3>>>,
    /// Per hidden layer: running variance `[n, 1, d]`.
    pub vars: Vec<RunningState<Tensor<3>>>,
}

/// The clips of batch renormalisation's corrections `r` and `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Renorm {
    /// `r ∈ [1/r_max, r_max]`.
    pub r_max: f64,
    /// `d ∈ [−d_max, d_max]`.
    pub d_max: f64,
}

impl Renorm {
    /// SBX's CrossQ values (and Ioffe 2017's final ones): r_max 3, d_max 5.
    pub const SBX: Renorm = Renorm {
        r_max: 3.0,
        d_max: 5.0,
    };
}

/// Which statistics a forward pass normalises with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stats {
    /// The batch's own, and fold them into the running ones with rate `m`
    /// (`μ̄ ← (1 − m) μ̄ + m μ`); with `renorm`, corrected toward the
    /// running ones (batch renormalisation, module docs).
    Batch {
        /// The running statistics' update rate.
        momentum: f64,
        /// Batch renormalisation's clips (`None`: plain batch normalisation).
        renorm: Option<Renorm>,
    },
    /// The running statistics (evaluation).
    Running,
}

/// `γ (h − μ) / √(σ² + ε) + β` over dimension `dim`, with the statistics of
/// `stats` (batch statistics are also folded into `running`).
fn normalize<const D: usize>(
    h: Tensor<D>,
    dim: usize,
    gamma: Tensor<D>,
    beta: Tensor<D>,
    running: (&RunningState<Tensor<D>>, &RunningState<Tensor<D>>),
    stats: Stats,
) -> Tensor<D> {
    let (mean, var, correction) = match stats {
        Stats::Batch { momentum, renorm } => {
            let mean = h.clone().mean_dim(dim);
            // E[h²] − μ²: one pass fewer over the batch than E[(h − μ)²].
            let var = (h.clone().square().mean_dim(dim) - mean.clone().square()).clamp_min(0.0);
            // r and d from the running statistics before this batch's fold.
            let correction = renorm.map(|c| {
                let device = h.device();
                let run_mean = running.0.value_sync().to_device(&device);
                let run_std = running
                    .1
                    .value_sync()
                    .to_device(&device)
                    .add_scalar(EPS)
                    .sqrt();
                let std = var.clone().detach().add_scalar(EPS).sqrt();
                let r = (std / run_std.clone()).clamp(1.0 / c.r_max, c.r_max);
                let d = ((mean.clone().detach() - run_mean) / run_std).clamp(-c.d_max, c.d_max);
                (r.detach(), d.detach())
            });
            let fold = |state: &RunningState<Tensor<D>>, batch: &Tensor<D>| {
                let old = state.value_sync();
                let new =
                    old.mul_scalar(1.0 - momentum) + batch.clone().detach().mul_scalar(momentum);
                state.update(new.detach());
                // Fold the update in now, so that a checkpoint never holds a stale value.
                state.value_sync();
            };
            fold(running.0, &mean);
            fold(running.1, &var);
            (mean, var, correction)
        }
        Stats::Running => {
            let device = h.device();
            (
                running.0.value_sync().to_device(&device),
                running.1.value_sync().to_device(&device),
                None,
            )
        }
    };
    // γ (h − μ)/√(σ² + ε) + β as h·s + (β − μ s), s = γ/√(σ² + ε): the
    // per-feature factors are computed once, and the batch sees two operations.
    // Renormalised: s = γ r/√(σ² + ε) and the shift gains γ d.
    let (scale, beta) = match correction {
        None => (gamma / var.add_scalar(EPS).sqrt(), beta),
        Some((r, d)) => (
            gamma.clone() * r / var.add_scalar(EPS).sqrt(),
            beta + gamma * d,
        ),
    };
    let shift = beta - mean * scale.clone();
    h * scale + shift
}

impl BnCritics {
    /// `n` critics of `input_dim + action_dim → hidden → outputs`, the
    /// linear layers [`stacked_layers`]; γ = 1, β = 0, μ̄ = 0, σ̄² = 1.
    pub fn new(
        n: usize,
        input_dim: usize,
        action_dim: usize,
        hidden: &[usize],
        outputs: usize,
        device: &Device,
    ) -> BnCritics {
        let n = n.max(1);
        let d_in = input_dim + action_dim;
        let (weights, biases) = stacked_layers(n, d_in, hidden, outputs, device);
        let ones3 = |d: usize| Tensor::<3>::ones([n, 1, d], device);
        let zeros3 = |d: usize| Tensor::<3>::zeros([n, 1, d], device);
        BnCritics {
            weights,
            biases,
            input_gamma: Param::from_tensor(Tensor::ones([1, d_in], device)),
            input_beta: Param::from_tensor(Tensor::zeros([1, d_in], device)),
            input_mean: RunningState::new(Tensor::zeros([1, d_in], device).detach()),
            input_var: RunningState::new(Tensor::ones([1, d_in], device).detach()),
            gammas: hidden
                .iter()
                .map(|&d| Param::from_tensor(ones3(d)))
                .collect(),
            betas: hidden
                .iter()
                .map(|&d| Param::from_tensor(zeros3(d)))
                .collect(),
            means: hidden
                .iter()
                .map(|&d| RunningState::new(zeros3(d).detach()))
                .collect(),
            vars: hidden
                .iter()
                .map(|&d| RunningState::new(ones3(d).detach()))
                .collect(),
        }
    }

    /// Every critic's output on `[x, a]`: `[n, B, outputs]`.
    pub fn forward(&self, x: Tensor<2>, a: Tensor<2>, stats: Stats) -> Tensor<3> {
        let h = Tensor::cat(vec![x, a], 1);
        let h = normalize(
            h,
            0,
            self.input_gamma.val(),
            self.input_beta.val(),
            (&self.input_mean, &self.input_var),
            stats,
        );
        let mut h = h.unsqueeze::<3>();
        let hidden = self.gammas.len();
        for (i, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            h = h.matmul(w.val()) + b.val();
            if i < hidden {
                h = normalize(
                    relu(h),
                    1,
                    self.gammas[i].val(),
                    self.betas[i].val(),
                    (&self.means[i], &self.vars[i]),
                    stats,
                );
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().iter::<f32>().collect()
    }

    fn close(p: &[f32], q: &[f32], tol: f32) {
        assert_eq!(p.len(), q.len());
        for (u, v) in p.iter().zip(q) {
            assert!((u - v).abs() <= tol * v.abs().max(1.0), "{u} vs {v}");
        }
    }

    /// Critic `k` written out on the host in f64: per-feature batch
    /// statistics, the biased variance, ReLU then normalisation.
    fn reference(c: &BnCritics, k: usize, input: &[Vec<f64>]) -> Vec<f64> {
        let bn = |h: &mut Vec<Vec<f64>>, gamma: &[f32], beta: &[f32]| {
            let (b, d) = (h.len(), h[0].len());
            for j in 0..d {
                let mean = h.iter().map(|r| r[j]).sum::<f64>() / b as f64;
                let var = h.iter().map(|r| (r[j] - mean).powi(2)).sum::<f64>() / b as f64;
                for r in h.iter_mut() {
                    r[j] = gamma[j] as f64 * (r[j] - mean) / (var + EPS).sqrt() + beta[j] as f64;
                }
            }
        };
        let mut h: Vec<Vec<f64>> = input.to_vec();
        bn(
            &mut h,
            &host(c.input_gamma.val()),
            &host(c.input_beta.val()),
        );
        for (l, (w, bias)) in c.weights.iter().zip(&c.biases).enumerate() {
            let [_, d_in, d_out] = w.dims();
            let w = host(w.val().narrow(0, k, 1).reshape([d_in, d_out]));
            let bias = host(bias.val().narrow(0, k, 1).reshape([d_out]));
            let mut next: Vec<Vec<f64>> = h
                .iter()
                .map(|r| {
                    (0..d_out)
                        .map(|o| {
                            bias[o] as f64
                                + (0..d_in)
                                    .map(|i| r[i] * w[i * d_out + o] as f64)
                                    .sum::<f64>()
                        })
                        .collect()
                })
                .collect();
            if l < c.gammas.len() {
                for r in next.iter_mut() {
                    r.iter_mut().for_each(|v| *v = v.max(0.0));
                }
                let g = host(c.gammas[l].val().narrow(0, k, 1).reshape([d_out]));
                let b = host(c.betas[l].val().narrow(0, k, 1).reshape([d_out]));
                bn(&mut next, &g, &b);
            }
            h = next;
        }
        h.into_iter().flatten().collect()
    }

    #[test]
    fn batch_mode_normalises_each_critic_over_the_batch_and_updates_the_running_statistics() {
        let ad = Device::flex().autodiff();
        ad.seed(5);
        let c = BnCritics::new(2, 4, 2, &[8, 6], 1, &ad);
        // Non-trivial γ, β so that the reference checks their placement.
        let c = BnCritics {
            gammas: c
                .gammas
                .iter()
                .map(|g| Param::from_tensor(g.val().mul_scalar(1.5).detach()))
                .collect(),
            betas: c
                .betas
                .iter()
                .map(|b| Param::from_tensor(b.val().add_scalar(0.25).detach()))
                .collect(),
            ..c
        };
        let x = Tensor::<2>::random([9, 4], Distribution::Normal(1.0, 2.0), &ad);
        let a = Tensor::<2>::random([9, 2], Distribution::Default, &ad);
        let q = c.forward(
            x.clone(),
            a.clone(),
            Stats::Batch {
                momentum: 0.25,
                renorm: None,
            },
        );
        assert_eq!(q.dims(), [2, 9, 1]);
        let xs = host(Tensor::cat(vec![x.clone(), a.clone()], 1));
        let rows: Vec<Vec<f64>> = xs
            .chunks(6)
            .map(|r| r.iter().map(|&v| v as f64).collect())
            .collect();
        for k in 0..2 {
            let want: Vec<f32> = reference(&c, k, &rows).iter().map(|&v| v as f32).collect();
            close(&host(q.clone().narrow(0, k, 1)), &want, 1e-4);
        }
        // Running input mean: (1 − m)·0 + m·batch mean.
        let mean: Vec<f32> = (0..6)
            .map(|j| 0.25 * rows.iter().map(|r| r[j]).sum::<f64>() as f32 / 9.0)
            .collect();
        close(&host(c.input_mean.value_sync()), &mean, 1e-5);
        // With m = 1 the running statistics become the batch's: running mode
        // then gives the batch-mode output on that batch, row by row (here
        // on a single row, where batch statistics would be degenerate).
        let batch = c.forward(
            x.clone(),
            a.clone(),
            Stats::Batch {
                momentum: 1.0,
                renorm: None,
            },
        );
        let row = c.forward(x.narrow(0, 3, 1), a.narrow(0, 3, 1), Stats::Running);
        assert_eq!(row.dims(), [2, 1, 1]);
        close(&host(row), &host(batch.narrow(1, 3, 1)), 1e-5);
    }

    /// Batch renormalisation's two limits: with clips that never bind it is
    /// the running statistics' normalisation (the output of evaluation mode),
    /// and with r_max = 1, d_max = 0 it is plain batch normalisation.
    #[test]
    fn batch_renormalisation_spans_running_and_batch_statistics() {
        let ad = Device::flex().autodiff();
        ad.seed(6);
        let c = BnCritics::new(2, 4, 2, &[8, 6], 1, &ad);
        let batch = |mean: f64, std: f64| {
            (
                Tensor::<2>::random([16, 4], Distribution::Normal(mean, std), &ad),
                Tensor::<2>::random([16, 2], Distribution::Default, &ad),
            )
        };
        // Running statistics of one batch (m = 1), then another batch.
        let (x0, a0) = batch(1.0, 2.0);
        c.forward(
            x0,
            a0,
            Stats::Batch {
                momentum: 1.0,
                renorm: None,
            },
        );
        let (x, a) = batch(-0.5, 0.7);
        let frozen = |renorm| Stats::Batch {
            momentum: 0.0,
            renorm: Some(renorm),
        };
        let wide = Renorm {
            r_max: 1e6,
            d_max: 1e6,
        };
        let running = host(c.forward(x.clone(), a.clone(), Stats::Running));
        let renormed = host(c.forward(x.clone(), a.clone(), frozen(wide)));
        close(&renormed, &running, 1e-4);
        let plain = host(c.forward(
            x.clone(),
            a.clone(),
            Stats::Batch {
                momentum: 0.0,
                renorm: None,
            },
        ));
        let tight = Renorm {
            r_max: 1.0,
            d_max: 0.0,
        };
        close(
            &host(c.forward(x.clone(), a.clone(), frozen(tight))),
            &plain,
            1e-5,
        );
        // The batches differ, so the limits do too, and SBX's clips lie between.
        let gap = |p: &[f32], q: &[f32]| p.iter().zip(q).map(|(u, v)| (u - v).abs()).sum::<f32>();
        assert!(gap(&running, &plain) > 1e-2, "the two limits coincide");
        let sbx = host(c.forward(x, a, frozen(Renorm::SBX)));
        assert!(gap(&sbx, &plain) > 1e-3, "SBX's clips bind everywhere");
    }

    #[test]
    fn gradients_flow_through_the_batch_statistics() {
        // d/dx of Σ Q² with batch statistics (Σ Q alone is constant in x: the
        // last normalisation centres every feature), against central differences.
        let ad = Device::flex().autodiff();
        ad.seed(8);
        let c = BnCritics::new(2, 3, 1, &[5], 1, &ad);
        let x0: Vec<f32> = (0..12).map(|i| ((i * 7 % 5) as f32 - 2.0) * 0.4).collect();
        let a = Tensor::<2>::from_data(TensorData::new(vec![0.1f32, -0.3, 0.5, 0.2], [4, 1]), &ad);
        let f = |x: &[f32]| -> f64 {
            let x = Tensor::<2>::from_data(TensorData::new(x.to_vec(), [4, 3]), &ad);
            let q = c.forward(
                x,
                a.clone(),
                Stats::Batch {
                    momentum: 0.0,
                    renorm: None,
                },
            );
            host(q.square().sum())[0] as f64
        };
        let x = Tensor::<2>::from_data(TensorData::new(x0.clone(), [4, 3]), &ad).require_grad();
        let loss = c
            .forward(
                x.clone(),
                a.clone(),
                Stats::Batch {
                    momentum: 0.0,
                    renorm: None,
                },
            )
            .square()
            .sum();
        let g = host(x.grad(&loss.backward()).expect("grad"));
        for i in 0..12 {
            let (mut p, mut m) = (x0.clone(), x0.clone());
            p[i] += 1e-2;
            m[i] -= 1e-2;
            let fd = (f(&p) - f(&m)) / 2e-2;
            assert!(
                (g[i] as f64 - fd).abs() <= 2e-2 * fd.abs().max(1.0),
                "{i}: {} vs {fd}",
                g[i]
            );
        }
    }
}
