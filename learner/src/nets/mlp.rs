//! A multilayer perceptron: Linear → ReLU → … → Linear.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

/// MLP shape: `d_in → hidden[0] → … → d_out`.
#[derive(Config, Debug)]
pub struct MlpConfig {
    /// Input width.
    pub d_in: usize,
    /// Hidden layer widths (may be empty).
    pub hidden: Vec<usize>,
    /// Output width.
    pub d_out: usize,
}

impl MlpConfig {
    /// The layers on `device` (parameters are initialised lazily, at first use).
    pub fn init(&self, device: &Device) -> Mlp {
        let mut dims = vec![self.d_in];
        dims.extend(&self.hidden);
        dims.push(self.d_out);
        let layers = dims
            .windows(2)
            .map(|w| LinearConfig::new(w[0], w[1]).init(device))
            .collect();
        Mlp { layers }
    }
}

/// Linear layers with ReLU between them (none after the last).
#[derive(Module, Debug)]
pub struct Mlp {
    /// The layers, input first.
    pub layers: Vec<Linear>,
}

impl Mlp {
    /// Forward pass on a batch `[n, d_in]` → `[n, d_out]`.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let n = self.layers.len();
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i + 1 < n {
                x = relu(x);
            }
        }
        x
    }
}
