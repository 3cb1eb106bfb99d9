//! Critic ensembles: `n` independent MLPs `Q_k(s, a)`, each with `m` outputs
//! (m = 1: twin/clipped double Q for SAC and TD3; m = 25: TQC's quantiles),
//! and the PPO value net `V(s)` (an [`super::mlp::Mlp`] with one output).
//!
//! The `n` critics are evaluated together: layer `l` holds all their weights
//! as one `[n, d_in, d_out]` tensor and their biases as `[n, 1, d_out]`, and
//! a forward pass is one batched matrix product per layer,
//! `h_k ← relu(h_k W_k + b_k)` for every `k` at once (the first layer
//! broadcasts the shared input `[1, B, d]` over the `n` weight matrices).
//! Numerically this is the ensemble of separate MLPs; it exists because at
//! small widths a learner update is dominated by the per-operation cost of
//! the tensor library, and this halves the operations of twin critics
//! (forward, backward and Adam). Each critic is initialised as a
//! `burn::nn::Linear` (and PyTorch's `nn.Linear`): weights and biases
//! uniform in `±1/√d_in`.

use burn::module::Param;
use burn::prelude::*;
use burn::tensor::Distribution;
use burn::tensor::activation::relu;

/// Per layer, input first: the weights and the biases of stacked MLPs.
pub type StackedLayers = (Vec<Param<Tensor<3>>>, Vec<Param<Tensor<3>>>);

/// The stacked linear layers of `n` MLPs `d_in → hidden → outputs`:
/// per layer a `[n, d_in, d_out]` weight and a `[n, 1, d_out]` bias, drawn
/// from `device`'s generator layer by layer, uniform in `±1/√d_in` (as
/// `burn::nn::Linear` and PyTorch's `nn.Linear`). `n = 0` builds one.
pub fn stacked_layers(
    n: usize,
    d_in: usize,
    hidden: &[usize],
    outputs: usize,
    device: &Device,
) -> StackedLayers {
    let n = n.max(1);
    let mut dims = vec![d_in];
    dims.extend(hidden);
    dims.push(outputs);
    let (mut weights, mut biases) = (Vec::new(), Vec::new());
    for w in dims.windows(2) {
        let bound = 1.0 / (w[0] as f64).sqrt();
        let uniform = Distribution::Uniform(-bound, bound);
        weights.push(Param::from_tensor(Tensor::random(
            [n, w[0], w[1]],
            uniform,
            device,
        )));
        biases.push(Param::from_tensor(Tensor::random(
            [n, 1, w[1]],
            uniform,
            device,
        )));
    }
    (weights, biases)
}

/// `n` critics on `[x, a]`.
#[derive(Module, Debug)]
pub struct Critics {
    /// Per layer, input first: the critics' weights `[n, d_in, d_out]`.
    pub weights: Vec<Param<Tensor<3>>>,
    /// Per layer: the critics' biases `[n, 1, d_out]`.
    pub biases: Vec<Param<Tensor<3>>>,
}

impl Critics {
    /// `n` critics of `input_dim + action_dim → hidden → outputs`, drawn
    /// from `device`'s generator, layer by layer (`n = 0` builds one: the
    /// configuration rejects 0 before this is reached).
    pub fn new(
        n: usize,
        input_dim: usize,
        action_dim: usize,
        hidden: &[usize],
        outputs: usize,
        device: &Device,
    ) -> Critics {
        let (weights, biases) = stacked_layers(n, input_dim + action_dim, hidden, outputs, device);
        Critics { weights, biases }
    }

    /// The number of critics.
    pub fn len(&self) -> usize {
        self.weights.first().map_or(0, |w| w.dims()[0])
    }

    /// Whether the ensemble is empty (never, when built by [`Critics::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every critic's output on `[x, a]`: `[n, B, outputs]`.
    pub fn forward(&self, x: Tensor<2>, a: Tensor<2>) -> Tensor<3> {
        self.run(x, a, None)
    }

    /// The first critic only, `[B, outputs]` (TD3's actor loss uses Q₁).
    pub fn first(&self, x: Tensor<2>, a: Tensor<2>) -> Tensor<2> {
        let q = self.run(x, a, Some(1));
        let [_, b, m] = q.dims();
        q.reshape([b, m])
    }

    /// Element-wise minimum over the critics, `[B, outputs]`.
    pub fn min(&self, x: Tensor<2>, a: Tensor<2>) -> Tensor<2> {
        let q = self.forward(x, a);
        let [_, b, m] = q.dims();
        q.min_dim(0).reshape([b, m])
    }

    /// `Σ_k E_batch[(Q_k(x, a) − y)²]` against the target `y` `[B, outputs]`
    /// (the twin-Q critic loss; SAC halves it).
    pub fn squared_error(&self, x: Tensor<2>, a: Tensor<2>, y: Tensor<2>) -> Tensor<1> {
        let q = self.forward(x, a);
        let n = q.dims()[0] as f64;
        (q - y.unsqueeze::<3>()).square().mean().mul_scalar(n)
    }

    /// The critics' outputs side by side, `[B, n · outputs]` (critic k's in
    /// columns `k·outputs ..`): TQC's pooled quantiles.
    pub fn pooled(&self, x: Tensor<2>, a: Tensor<2>) -> Tensor<2> {
        let q = self.forward(x, a);
        let [n, b, m] = q.dims();
        q.swap_dims(0, 1).reshape([b, n * m])
    }

    /// The forward pass of all critics, or of the first `only` of them.
    fn run(&self, x: Tensor<2>, a: Tensor<2>, only: Option<usize>) -> Tensor<3> {
        let mut h = Tensor::cat(vec![x, a], 1).unsqueeze::<3>();
        let layers = self.weights.len();
        for (i, (w, b)) in self.weights.iter().zip(&self.biases).enumerate() {
            let (mut w, mut b) = (w.val(), b.val());
            if let Some(k) = only {
                w = w.narrow(0, 0, k);
                b = b.narrow(0, 0, k);
            }
            h = h.matmul(w) + b;
            if i + 1 < layers {
                h = relu(h);
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().iter::<f32>().collect()
    }

    /// Critic `k` as a separate MLP: its slices of the stacked parameters.
    fn one(c: &Critics, k: usize, x: Tensor<2>, a: Tensor<2>) -> Tensor<2> {
        let mut h = Tensor::cat(vec![x, a], 1);
        let layers = c.weights.len();
        for (i, (w, b)) in c.weights.iter().zip(&c.biases).enumerate() {
            let [_, d_in, d_out] = w.dims();
            let w = w.val().narrow(0, k, 1).reshape([d_in, d_out]);
            let b = b.val().narrow(0, k, 1).reshape([1, d_out]);
            h = h.matmul(w) + b;
            if i + 1 < layers {
                h = relu(h);
            }
        }
        h
    }

    #[test]
    fn the_stacked_ensemble_is_separate_mlps_in_value_and_gradient() {
        let ad = Device::flex().autodiff();
        ad.seed(11);
        let c = Critics::new(3, 5, 2, &[8, 6], 4, &ad);
        let x = Tensor::<2>::random([7, 5], Distribution::Default, &ad);
        let a0 = Tensor::<2>::random([7, 2], Distribution::Default, &ad);
        let close = |p: &[f32], q: &[f32]| {
            assert_eq!(p.len(), q.len());
            for (u, v) in p.iter().zip(q) {
                assert!((u - v).abs() <= 1e-5 * v.abs().max(1.0), "{u} vs {v}");
            }
        };
        // Values: all, pooled, min, first.
        let all = c.forward(x.clone(), a0.clone());
        assert_eq!(all.dims(), [3, 7, 4]);
        let sep: Vec<Tensor<2>> = (0..3).map(|k| one(&c, k, x.clone(), a0.clone())).collect();
        for (k, s) in sep.iter().enumerate() {
            close(
                &host(all.clone().narrow(0, k, 1).reshape([7, 4])),
                &host(s.clone()),
            );
        }
        close(
            &host(c.pooled(x.clone(), a0.clone())),
            &host(Tensor::cat(sep.clone(), 1)),
        );
        let min = sep.iter().cloned().reduce(|m, q| m.min_pair(q)).expect("3");
        close(&host(c.min(x.clone(), a0.clone())), &host(min));
        close(&host(c.first(x.clone(), a0.clone())), &host(sep[0].clone()));
        // Gradients: to the action, and to every parameter of critic 1.
        let grads = |stacked: bool| {
            let a = a0.clone().detach().require_grad();
            let loss = if stacked {
                c.pooled(x.clone(), a.clone()).square().sum()
            } else {
                let qs = (0..3).map(|k| one(&c, k, x.clone(), a.clone())).collect();
                Tensor::cat(qs, 1).square().sum()
            };
            let g = loss.backward();
            let mut out = host(a.grad(&g).expect("action grad"));
            for p in c.weights.iter().chain(&c.biases) {
                let t = p.val().grad(&g).expect("param grad");
                let [_, r, s] = t.dims();
                out.extend(host(t.narrow(0, 1, 1).reshape([r, s])));
            }
            out
        };
        close(&grads(true), &grads(false));
    }
}
