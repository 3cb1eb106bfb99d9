//! Task constraints: extra, switchable physics terms of the actor loss, each
//! a function of the policy's action through the PINN's prediction (and,
//! for the grasp, through the finger torque). All are dimensionless and
//! averaged over the samples where they apply. Δt = 0.04 s, g = 9.81 m/s².
//!
//! - **Reach** (the paper's ‖FK(q) − g‖² does not depend on the action; we
//!   use the predicted next gripper position):
//!   `x̂ = FK(q) + J(q)(q̇Δt + ½ q̈̂ Δt²)`, `L = ‖x̂ − g‖² / ε²`, ε = 0.05 m.
//! - **Push** (friction work vs kinetic energy over a step, with the
//!   predicted object acceleration â, `v' = v + âΔt`, `v̄ = v + ½âΔt`):
//!   `r = [½m(‖v'‖² − ‖v‖²) − I·v̄ + μN‖v̄_xy‖Δt] / E`, where the robot
//!   touches or the object moves. `E = m v_ref² + |ΔKE| + |I·v̄| +
//!   μN‖v̄_xy‖Δt`, the same three flows of the *observed* step (observed
//!   acceleration in v' and v̄; data only, so E carries no gradient) plus
//!   m v_ref² (v_ref = 0.1 m/s), so r is the imbalance relative to the energy
//!   that actually flowed: O(1) when the prediction is as wrong as the flows
//!   are large. (Dividing by m v_ref² alone made the term 100–300 on
//!   FetchPush, where a 2 kg cube pushed at 0.1 m/s loses 4 m v_ref² to
//!   friction each step and impacts change its energy by more, and it
//!   swamped the actor loss: session 3's PIPER-TQC Push runs.)
//! - **Slide**: free sliding (no robot contact, on the table, ‖v_xy‖ > 1 cm/s)
//!   obeys Coulomb,
//!   `r = (â_xy + μ g v_xy/‖v_xy‖) / (μ g)`; at impact (robot contact)
//!   impulse–momentum, `r = (m â Δt − I + μNΔt v_xy/‖v_xy‖) / (m v_ref)`.
//! - **Grasp** (force closure while both fingers hold the lifted object):
//!   `h = max(0, m(g + â_z) − μ F_grip) / (m g)`, `F_grip = Σ_fingers
//!   max(0, −τ_f(a))` (closing force of the finger slides), `L = h²`.

use super::data::{DT, GripBatch, ObjectBatch};
use burn::prelude::*;

const G: f32 = 9.81;
const V_REF: f32 = 0.1;

/// Mean of `values` `[B,1]` over `mask` `[B,1]` (0 if the mask is empty).
fn masked_mean(values: Tensor<2>, mask: Tensor<2>) -> Tensor<1> {
    let n = mask.clone().sum().add_scalar(1e-6);
    (values * mask).sum() / n
}

/// Reach: `‖x̂ − g‖² / 0.05²` with `x̂ = drift + ½Δt² J q̈̂`.
pub fn reach(grip: &GripBatch, qdd: Tensor<2>) -> Tensor<1> {
    let [b, n] = qdd.dims();
    let jq = grip
        .jac
        .clone()
        .matmul(qdd.reshape([b, n, 1]))
        .reshape([b, 3]);
    let x = grip.drift.clone() + jq.mul_scalar(0.5 * DT * DT);
    (x - grip.goal.clone())
        .square()
        .sum_dim(1)
        .mean()
        .div_scalar(0.05 * 0.05)
}

fn norm_xy(v: Tensor<2>) -> Tensor<2> {
    v.slice(s![.., 0..2])
        .square()
        .sum_dim(1)
        .add_scalar(1e-12)
        .sqrt()
}

/// Push: the energy balance residual, squared, where it applies.
pub fn push(o: &ObjectBatch, acc: Tensor<2>) -> Tensor<1> {
    let v = o.vel.clone();
    let v_next = v.clone() + acc.clone().mul_scalar(DT);
    let v_mid = v.clone() + acc.mul_scalar(0.5 * DT);
    let dke = (v_next.square().sum_dim(1) - v.clone().square().sum_dim(1))
        .mul(o.mass.clone())
        .mul_scalar(0.5);
    let work = (o.impulse.clone() * v_mid.clone()).sum_dim(1);
    let friction = o.friction.clone() * o.table_normal.clone() * norm_xy(v_mid).mul_scalar(DT);
    // The observed step's flows (data only, no gradient).
    let v_obs_next = v.clone() + o.acc_obs.clone().mul_scalar(DT);
    let v_obs_mid = v.clone() + o.acc_obs.clone().mul_scalar(0.5 * DT);
    let flows = o.mass.clone().mul_scalar(V_REF * V_REF)
        + (v_obs_next.square().sum_dim(1) - v.clone().square().sum_dim(1))
            .mul(o.mass.clone())
            .mul_scalar(0.5)
            .abs()
        + (o.impulse.clone() * v_obs_mid.clone()).sum_dim(1).abs()
        + o.friction.clone() * o.table_normal.clone() * norm_xy(v_obs_mid).mul_scalar(DT);
    let r = (dke - work + friction) / flows.add_scalar(1e-9);
    let moving = norm_xy(v).greater_elem(1e-3).float();
    let mask = (moving + o.touched.clone()).clamp_max(1.0);
    masked_mean(r.square(), mask)
}

/// Slide: Coulomb sliding and impulse–momentum at impact, squared.
pub fn slide(o: &ObjectBatch, acc: Tensor<2>) -> Tensor<1> {
    let v = o.vel.clone();
    let speed = norm_xy(v.clone());
    let dir = v.slice(s![.., 0..2]) / speed.clone();
    let mu_g = o.friction.clone().mul_scalar(G);
    let a_xy = acc.clone().slice(s![.., 0..2]);
    let free = (a_xy + dir.clone() * mu_g.clone()) / mu_g.add_scalar(1e-6);
    let on_table = o.table_normal.clone().greater_elem(0.0).float();
    let sliding =
        speed.greater_elem(1e-2).float() * (o.touched.clone().neg().add_scalar(1.0)) * on_table;
    let l_free = masked_mean(free.square().sum_dim(1), sliding);
    let m = o.mass.clone();
    let imp_xy = o.impulse.clone().slice(s![.., 0..2]);
    let fric = dir * (o.friction.clone() * o.table_normal.clone()).mul_scalar(DT);
    let impact = (acc.slice(s![.., 0..2]) * m.clone().mul_scalar(DT) - imp_xy + fric)
        / m.mul_scalar(V_REF).add_scalar(1e-9);
    let l_impact = masked_mean(impact.square().sum_dim(1), o.touched.clone());
    l_free + l_impact
}

/// Grasp: the force-closure hinge, squared, where the object is held.
/// `finger_torque` `[B, 2]` is τ of the r and l finger slides at the action.
pub fn grasp(o: &ObjectBatch, acc: Tensor<2>, finger_torque: Tensor<2>) -> Tensor<1> {
    let grip = finger_torque.neg().clamp_min(0.0).sum_dim(1);
    let need = o.mass.clone() * acc.slice(s![.., 2..3]).add_scalar(G);
    let h = (need - o.friction.clone() * grip).clamp_min(0.0)
        / o.mass.clone().mul_scalar(G).add_scalar(1e-9);
    masked_mean(h.square(), o.grasped.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(v: &[f32], d: usize) -> Tensor<2> {
        let dev = Device::flex();
        Tensor::<2>::from_data(TensorData::new(v.to_vec(), [v.len() / d, d]), &dev)
    }

    /// One cube sample: mass 2 kg, μ 1, table normal m g, moving at `v`,
    /// pushed with impulse `imp`.
    fn cube(v: [f32; 3], imp: [f32; 3], touched: f32) -> ObjectBatch {
        observed(v, [0.0; 3], imp, touched)
    }

    /// [`cube`] with the observed acceleration `acc`.
    fn observed(v: [f32; 3], acc: [f32; 3], imp: [f32; 3], touched: f32) -> ObjectBatch {
        ObjectBatch {
            vel: col(&v, 3),
            acc_obs: col(&acc, 3),
            mass: col(&[2.0], 1),
            friction: col(&[1.0], 1),
            table_normal: col(&[2.0 * G], 1),
            impulse: col(&imp, 3),
            grasped: col(&[0.0], 1),
            touched: col(&[touched], 1),
        }
    }

    fn value(t: Tensor<1>) -> f32 {
        t.into_data().iter::<f32>().next().unwrap_or(f32::NAN)
    }

    #[test]
    fn push_residual_is_the_relative_energy_imbalance() {
        // Observed: sliding freely at 1 m/s along x, decelerated by μg
        // (it does not stop within Δt).
        let o = observed([1.0, 0.0, 0.0], [-G, 0.0, 0.0], [0.0; 3], 0.0);
        // r for a predicted acceleration a along x, by hand.
        let energy = |a: f32| {
            let (v, dt, m, mu_n) = (1.0f32, DT, 2.0f32, 2.0 * G);
            let flow = |a: f32| {
                let (vn, vm) = (v + a * dt, v + 0.5 * a * dt);
                (0.5 * m * (vn * vn - v * v), mu_n * vm.abs() * dt)
            };
            let (dke, fric) = flow(a);
            let (dke_obs, fric_obs) = flow(-G);
            (dke + fric) / (m * V_REF * V_REF + dke_obs.abs() + fric_obs)
        };
        // The Coulomb acceleration balances the energy.
        let balanced = value(push(&o, col(&[-G, 0.0, 0.0], 3)));
        assert!((balanced - energy(-G).powi(2)).abs() < 1e-6, "{balanced}");
        assert!(balanced < 1e-6, "a balanced step: {balanced}");
        // Predicting no deceleration misses the friction loss, about half
        // of the flows (friction and kinetic energy): r ≈ 0.61.
        let coasting = value(push(&o, col(&[0.0; 3], 3)));
        assert!((coasting - energy(0.0).powi(2)).abs() < 1e-5, "{coasting}");
        assert!(coasting > 0.3 && coasting < 0.5, "{coasting}");
        // At rest, untouched: the term does not apply.
        let rest = cube([0.0; 3], [0.0; 3], 0.0);
        assert_eq!(value(push(&rest, col(&[5.0, 0.0, 0.0], 3))), 0.0);
        // Touched but observed at rest, with no impulse: predicting motion
        // creates energy nobody supplied, many times m v_ref².
        let poked = cube([0.0; 3], [0.0; 3], 1.0);
        let jump = value(push(&poked, col(&[5.0, 0.0, 0.0], 3)));
        assert!(jump > 10.0, "{jump}");
    }

    #[test]
    fn slide_residual_vanishes_for_coulomb_sliding_and_impulse_balance() {
        // Free sliding along +x at 0.5 m/s: Coulomb says â = −μg x̂.
        let o = cube([0.5, 0.0, 0.0], [0.0; 3], 0.0);
        assert!(value(slide(&o, col(&[-G, 0.0, 0.0], 3))) < 1e-8);
        // Predicting no deceleration is off by exactly μg: r = 1.
        let off = value(slide(&o, col(&[0.0; 3], 3)));
        assert!((off - 1.0).abs() < 1e-4, "{off}");
        // At impact: m â Δt = I − μNΔt v̂ balances.
        let imp = [0.3f32, 0.0, 0.0];
        let hit = cube([0.5, 0.0, 0.0], imp, 1.0);
        let a = (imp[0] - 2.0 * G * DT) / (2.0 * DT);
        assert!(value(slide(&hit, col(&[a, 0.0, 0.0], 3))) < 1e-8);
        let wrong = value(slide(&hit, col(&[a + 1.0, 0.0, 0.0], 3)));
        // r = m·1·Δt / (m v_ref) = 0.4, squared.
        assert!((wrong - 0.16).abs() < 1e-4, "{wrong}");
    }

    #[test]
    fn grasp_hinge_is_zero_when_friction_holds_the_object() {
        let mut o = cube([0.0; 3], [0.0; 3], 1.0);
        o.grasped = col(&[1.0], 1);
        // Holding still needs m g = 19.62 N of friction: μ F_grip with the
        // fingers closing with 10 N each (τ < 0 closes) holds it.
        let held = value(grasp(&o, col(&[0.0; 3], 3), col(&[-10.0, -10.0], 2)));
        assert_eq!(held, 0.0);
        // Opening fingers (τ > 0) give no grip: h = 1.
        let open = value(grasp(&o, col(&[0.0; 3], 3), col(&[5.0, 5.0], 2)));
        assert!((open - 1.0).abs() < 1e-5, "{open}");
        // 4.9 N per finger holds half the weight: h = ½.
        let half = value(grasp(&o, col(&[0.0; 3], 3), col(&[-G / 2.0, -G / 2.0], 2)));
        assert!((half - 0.25).abs() < 1e-5, "{half}");
        // Not grasped: the term does not apply.
        o.grasped = col(&[0.0], 1);
        assert_eq!(
            value(grasp(&o, col(&[0.0; 3], 3), col(&[5.0, 5.0], 2))),
            0.0
        );
    }

    #[test]
    fn reach_term_is_the_predicted_next_distance_in_units_of_the_threshold() {
        let dev = Device::flex();
        // One joint per axis: J = I (3 × 3).
        let jac = Tensor::<3>::from_data(
            TensorData::new(
                vec![1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                [1, 3, 3],
            ),
            &dev,
        );
        let grip = GripBatch {
            jac,
            drift: col(&[0.0; 3], 3),
            goal: col(&[0.05, 0.0, 0.0], 3),
        };
        // q̈ that lands on the goal: ½Δt² q̈ = 0.05.
        let on = 0.05 / (0.5 * DT * DT);
        assert!(value(reach(&grip, col(&[on, 0.0, 0.0], 3))) < 1e-8);
        // Standing still: one threshold away, L = 1.
        let still = value(reach(&grip, col(&[0.0; 3], 3)));
        assert!((still - 1.0).abs() < 1e-5, "{still}");
    }
}
