//! Parameter utilities: the flat f32 vector of a module (what the learner
//! broadcasts to the actors) and the Polyak target update
//! `θ' ← τ θ + (1 − τ) θ'`. Parameters are matched by module traversal order
//! (field declaration order, `Vec` items by index): both sides must use the
//! same architecture.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::prelude::*;

/// Why a flat parameter vector does not fit a module.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("flat parameter vector has {got} values, the module has {expected}")]
pub struct ParamCountError {
    /// The module's parameter count.
    pub expected: usize,
    /// The vector's length.
    pub got: usize,
}

/// Every float parameter of `module`, in traversal order, as one vector.
pub fn flat_params<M: Module>(module: &M) -> Vec<f32> {
    struct Collect(Vec<f32>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let data = param.transform_for_save().val().into_data();
            match data.as_slice::<f32>() {
                Ok(values) => self.0.extend_from_slice(values),
                // Float parameters of another precision: convert.
                Err(_) => self.0.extend(data.iter::<f32>()),
            }
        }
    }
    let mut c = Collect(Vec::with_capacity(module.num_params()));
    module.visit(&mut c);
    c.0
}

/// `module` with its parameters replaced by `flat` (the inverse of
/// [`flat_params`]); ids, devices and gradient requirements are kept.
pub fn load_flat_params<M: Module>(module: M, flat: &[f32]) -> Result<M, ParamCountError> {
    struct Load<'a> {
        flat: &'a [f32],
        offset: usize,
    }
    impl ModuleMapper for Load<'_> {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let shape = param.lazy_shape();
            let n = shape.num_elements();
            let chunk = &self.flat[self.offset..self.offset + n];
            self.offset += n;
            let device = param.lazy_device();
            let tensor = Tensor::<D>::from_data(TensorData::new(chunk.to_vec(), shape), &device);
            let id = param.id;
            param.transform_for_load(tensor, id)
        }
    }
    let expected = module.num_params();
    if flat.len() != expected {
        return Err(ParamCountError {
            expected,
            got: flat.len(),
        });
    }
    let mut l = Load { flat, offset: 0 };
    Ok(module.map(&mut l))
}

/// Polyak update `target ← τ·online + (1 − τ)·target` (τ = 1: hard copy).
/// `online` may live on an autodiff device; `target` is usually plain.
pub fn soft_update<M: Module>(target: M, online: &M, tau: f64) -> M {
    struct Collect(Vec<Tensor<1>>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let t = param.val().inner();
            let n = t.shape().num_elements();
            self.0.push(t.reshape([n]));
        }
    }
    struct Blend {
        src: std::vec::IntoIter<Tensor<1>>,
        tau: f64,
    }
    impl ModuleMapper for Blend {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            // Same architecture (traversal order) on both sides: one tensor each.
            let Some(src) = self.src.next() else {
                return param;
            };
            let tau = self.tau;
            param.map(|t| {
                let src: Tensor<D> = src.reshape(t.shape()).to_device(&t.device());
                t.mul_scalar(1.0 - tau) + src.mul_scalar(tau)
            })
        }
    }
    let mut c = Collect(Vec::new());
    online.visit(&mut c);
    let mut b = Blend {
        src: c.0.into_iter(),
        tau,
    };
    target.map(&mut b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::mlp::MlpConfig;

    #[test]
    fn flat_parameters_round_trip_bit_exactly() {
        let plain = Device::flex();
        plain.seed(7);
        let a = MlpConfig::new(31, vec![64, 64], 4).init(&plain);
        let flat = flat_params(&a);
        assert_eq!(flat.len(), 31 * 64 + 64 + 64 * 64 + 64 + 64 * 4 + 4);
        let b = load_flat_params(MlpConfig::new(31, vec![64, 64], 4).init(&plain), &flat)
            .expect("fits");
        assert_eq!(flat_params(&b), flat);
        let x = Tensor::<2>::from_data(TensorData::new(vec![0.1f32; 31 * 3], [3, 31]), &plain);
        let (ya, yb) = (a.forward(x.clone()).into_data(), b.forward(x).into_data());
        assert_eq!(
            ya.as_slice::<f32>().expect("f32"),
            yb.as_slice::<f32>().expect("f32")
        );
        let err = load_flat_params(b, &flat[1..]).expect_err("short");
        assert_eq!(
            err,
            ParamCountError {
                expected: flat.len(),
                got: flat.len() - 1
            }
        );
    }

    #[test]
    fn soft_update_blends_and_hard_copies() {
        let plain = Device::flex();
        plain.seed(3);
        let online = MlpConfig::new(5, vec![8], 2).init(&plain);
        let target = MlpConfig::new(5, vec![8], 2).init(&plain);
        let (o, t) = (flat_params(&online), flat_params(&target));
        assert_ne!(o, t);
        let tau = 0.05;
        let blended = flat_params(&soft_update(target.clone(), &online, tau));
        for ((b, o), t) in blended.iter().zip(&o).zip(&t) {
            let want = (1.0 - tau as f32) * t + tau as f32 * o;
            assert!(
                (b - want).abs() <= 1e-6 * want.abs().max(1.0),
                "{b} vs {want}"
            );
        }
        assert_eq!(flat_params(&soft_update(target, &online, 1.0)), o);
    }
}
