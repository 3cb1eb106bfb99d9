//! The Lagrangian residual and the energy residual.
//!
//! `r(s, a) = S⁻¹ (M(q) q̈̂ + b(q, q̇) − (A a + c))`, `S = diag(τ_scale)`:
//! each joint's residual in units of its torque scale (by default the Fetch
//! effort limits), so the 131 N·m shoulder does not drown the 7 N·m wrist.
//!
//! Energy (power) residual: the DESIGN formula
//! `q̇ᵀMq̈̂ + ½q̇ᵀṀq̇ + q̇ᵀG − q̇ᵀτ − q̇ᵀτ_passive` equals `q̇ᵀ(M q̈̂ + b − τ)`
//! plus the external power `q̇ᵀτ_ext`, because `½q̇ᵀṀq̇ = q̇ᵀCq̇` (passivity,
//! `Ṁ − 2C` skew) and our `b = Cq̇ + G − τ_passive − τ_ext`. With contact
//! power kept inside b, the balance is `P = q̇ᵀ S r`, made dimensionless as
//! `e = Σⱼ q̇ⱼ Sⱼ rⱼ / (Σⱼ |q̇ⱼ| Sⱼ + ε)` (a velocity-weighted mean residual).

use super::data::PhysicsBatch;
use burn::prelude::*;

/// `S⁻¹(M q̈ + b − (A a + c))` `[B, n]`; `inv_scale` is `[1, n]`.
pub fn residual(
    p: &PhysicsBatch,
    qdd: Tensor<2>,
    action: Tensor<2>,
    inv_scale: &Tensor<2>,
) -> Tensor<2> {
    let [b, n] = qdd.dims();
    let [_, a_dim] = action.dims();
    let mq = p
        .mass
        .clone()
        .matmul(qdd.reshape([b, n, 1]))
        .reshape([b, n]);
    let tau =
        p.a.clone()
            .matmul(action.reshape([b, a_dim, 1]))
            .reshape([b, n])
            + p.c.clone();
    (mq + p.bias.clone() - tau) * inv_scale.clone()
}

/// The controller torque `A a + c` `[B, n]`.
pub fn torque(p: &PhysicsBatch, action: Tensor<2>) -> Tensor<2> {
    let [b, a_dim] = action.dims();
    let [_, n] = p.c.dims();
    p.a.clone()
        .matmul(action.reshape([b, a_dim, 1]))
        .reshape([b, n])
        + p.c.clone()
}

/// The dimensionless power residual `e` `[B, 1]` of a scaled residual `r`.
pub fn energy_residual(p: &PhysicsBatch, r: Tensor<2>, scale: &Tensor<2>) -> Tensor<2> {
    let w = p.qd.clone() * scale.clone();
    let num = (w.clone() * r).sum_dim(1);
    let den = w.abs().sum_dim(1).add_scalar(1e-6);
    num / den
}
