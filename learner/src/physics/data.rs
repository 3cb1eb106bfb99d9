//! The physics fields of a replay batch as tensors: what the residual, the
//! PINN and the task terms read.
//!
//! Per sample (n = the task's free robot dofs, the record's first n;
//! A = action dims; from the transition record): `M` `[B,n,n]`, `b` `[B,n]`,
//! `A` `[B,n,A]`, `c` `[B,n]` (c + the record's remainder τ_rest),
//! `q̇`, `q̈_obs` `[B,n]`; for object tasks the object's velocity
//! `v = (obs[14..17] + obs[20..23]) / Δt` (the observation holds
//! `(v_obj − v_grip)Δt` and `v_grip Δt`) at s_t and s_{t+1}, its observed
//! acceleration `(v' − v)/Δt`, and the contact terms; when asked, the
//! gripper Jacobian `J` `[B,3,n]` (the record's, exact from the actor's
//! oracle) and `x + J q̇ Δt`.

use crate::batch::Row;
use burn::prelude::*;
use piper_protocol::fetch::{object_obs, object_velocity, reach_obs};
use piper_protocol::transition::{DOF, MAX_ACTION};

/// Physics tensors of a batch (plain device).
#[derive(Clone, Debug)]
pub struct PhysicsBatch {
    /// M(q) `[B, n, n]`.
    pub mass: Tensor<3>,
    /// b `[B, n]`.
    pub bias: Tensor<2>,
    /// A of τ = A a + c, `[B, n, A]`.
    pub a: Tensor<3>,
    /// `c + τ_rest` `[B, n]`: the applied torque's part that does not move
    /// with the action (τ̄ = A a + c + τ_rest for the recorded action).
    pub c: Tensor<2>,
    /// q `[B, n]`.
    pub q: Tensor<2>,
    /// q̇ `[B, n]`.
    pub qd: Tensor<2>,
    /// Observed q̈ `[B, n]`.
    pub qdd_obs: Tensor<2>,
    /// Object tasks: the object terms.
    pub object: Option<ObjectBatch>,
    /// Gripper terms (when the reach term needs them).
    pub grip: Option<GripBatch>,
}

impl PhysicsBatch {
    /// Rows (samples).
    pub fn rows(&self) -> usize {
        self.bias.dims()[0]
    }

    /// The rows `idx` (PPO minibatches).
    pub fn select(&self, idx: Tensor<1, Int>) -> PhysicsBatch {
        let s2 = |t: &Tensor<2>| t.clone().select(0, idx.clone());
        let s3 = |t: &Tensor<3>| t.clone().select(0, idx.clone());
        PhysicsBatch {
            mass: s3(&self.mass),
            bias: s2(&self.bias),
            a: s3(&self.a),
            c: s2(&self.c),
            q: s2(&self.q),
            qd: s2(&self.qd),
            qdd_obs: s2(&self.qdd_obs),
            object: self.object.as_ref().map(|o| ObjectBatch {
                vel: s2(&o.vel),
                acc_obs: s2(&o.acc_obs),
                mass: s2(&o.mass),
                friction: s2(&o.friction),
                table_normal: s2(&o.table_normal),
                impulse: s2(&o.impulse),
                grasped: s2(&o.grasped),
                touched: s2(&o.touched),
            }),
            grip: self.grip.as_ref().map(|g| GripBatch {
                jac: s3(&g.jac),
                drift: s2(&g.drift),
                goal: s2(&g.goal),
            }),
        }
    }
}

/// Object quantities (object tasks).
#[derive(Clone, Debug)]
pub struct ObjectBatch {
    /// Object velocity at s_t `[B, 3]`.
    pub vel: Tensor<2>,
    /// Observed object acceleration `[B, 3]`.
    pub acc_obs: Tensor<2>,
    /// Object mass `[B, 1]`.
    pub mass: Tensor<2>,
    /// Sliding friction μ `[B, 1]`.
    pub friction: Tensor<2>,
    /// Mean object–table normal force `[B, 1]`.
    pub table_normal: Tensor<2>,
    /// Robot-on-object impulse over the step `[B, 3]`.
    pub impulse: Tensor<2>,
    /// 1 where both fingers touch the object and the table does not `[B, 1]`.
    pub grasped: Tensor<2>,
    /// 1 where the robot touches the object during the step `[B, 1]`.
    pub touched: Tensor<2>,
}

/// Gripper quantities (from the record's grip Jacobian).
#[derive(Clone, Debug)]
pub struct GripBatch {
    /// Site Jacobian of the gripper `[B, 3, n]`.
    pub jac: Tensor<3>,
    /// `FK(q) + J q̇ Δt` `[B, 3]` (the part of the predicted next position
    /// that does not depend on the action).
    pub drift: Tensor<2>,
    /// Desired goal `[B, 3]`.
    pub goal: Tensor<2>,
}

// Both observations start with the grip position (the reach term reads it).
const _: () = assert!(
    object_obs::GRIP_POS.start == reach_obs::GRIP_POS.start
        && object_obs::GRIP_POS.end == reach_obs::GRIP_POS.end
);

/// Control period of the Fetch tasks (s).
pub const DT: f32 = piper_protocol::fetch::CONTROL_PERIOD as f32;

fn t2(v: Vec<f32>, rows: usize, cols: usize, d: &Device) -> Tensor<2> {
    Tensor::<2>::from_data(TensorData::new(v, [rows, cols]), d)
}

/// Builds the physics tensors of `rows` over the first `free_dofs` robot dofs.
pub fn physics_batch<'a>(
    rows: impl ExactSizeIterator<Item = Row<'a>> + Clone,
    action_dim: usize,
    free_dofs: usize,
    has_object: bool,
    grip: bool,
    device: &Device,
) -> PhysicsBatch {
    let b = rows.len();
    let n = free_dofs.clamp(1, DOF);
    let mut mass = Vec::with_capacity(b * n * n);
    let mut a = Vec::with_capacity(b * n * action_dim);
    let (mut bias, mut c, mut q, mut qd, mut qdd) = (
        Vec::with_capacity(b * n),
        Vec::with_capacity(b * n),
        Vec::with_capacity(b * n),
        Vec::with_capacity(b * n),
        Vec::with_capacity(b * n),
    );
    for Row { t, .. } in rows.clone() {
        for r in 0..n {
            mass.extend_from_slice(&t.mass[r * DOF..r * DOF + n]);
            a.extend_from_slice(&t.a[r * MAX_ACTION..r * MAX_ACTION + action_dim]);
        }
        bias.extend_from_slice(&t.bias[..n]);
        c.extend(t.c[..n].iter().zip(&t.tau_rest[..n]).map(|(c, r)| c + r));
        q.extend_from_slice(&t.q[..n]);
        qd.extend_from_slice(&t.qd[..n]);
        qdd.extend_from_slice(&t.qdd_obs[..n]);
    }
    let object = has_object.then(|| {
        let mut vel = Vec::with_capacity(b * 3);
        let mut acc = Vec::with_capacity(b * 3);
        let (mut m, mut mu, mut nrm, mut imp, mut grasped, mut touched) =
            (vec![], vec![], vec![], vec![], vec![], vec![]);
        for Row { t, .. } in rows.clone() {
            let (v, v2) = (object_velocity(&t.obs), object_velocity(&t.next_obs));
            for k in 0..3 {
                vel.push(v[k]);
                acc.push((v2[k] - v[k]) / DT);
            }
            let k = &t.contact;
            m.push(k.object_mass);
            mu.push(k.friction);
            nrm.push(k.object_table_normal);
            imp.extend_from_slice(&k.robot_object_impulse);
            let both = k.finger_grip_normal[0] > 0.0 && k.finger_grip_normal[1] > 0.0;
            grasped.push(f32::from(u8::from(both && k.object_table_normal <= 0.0)));
            let i2: f32 = k.robot_object_impulse.iter().map(|x| x * x).sum();
            touched.push(f32::from(u8::from(i2 > 0.0)));
        }
        ObjectBatch {
            vel: t2(vel, b, 3, device),
            acc_obs: t2(acc, b, 3, device),
            mass: t2(m, b, 1, device),
            friction: t2(mu, b, 1, device),
            table_normal: t2(nrm, b, 1, device),
            impulse: t2(imp, b, 3, device),
            grasped: t2(grasped, b, 1, device),
            touched: t2(touched, b, 1, device),
        }
    });
    let grip = grip.then(|| {
        let mut jac = Vec::with_capacity(b * 3 * n);
        let mut drift = Vec::with_capacity(b * 3);
        let mut goal = Vec::with_capacity(b * 3);
        for Row { t, goal: g, .. } in rows {
            for r in 0..3 {
                let row = &t.grip_jac[r * DOF..r * DOF + n];
                jac.extend_from_slice(row);
                let jqd: f32 = row.iter().zip(&t.qd[..n]).map(|(j, v)| j * v).sum();
                drift.push(t.obs[object_obs::GRIP_POS.start + r] + jqd * DT);
            }
            goal.extend_from_slice(g);
        }
        GripBatch {
            jac: Tensor::<3>::from_data(TensorData::new(jac, [b, 3, n]), device),
            drift: t2(drift, b, 3, device),
            goal: t2(goal, b, 3, device),
        }
    });
    PhysicsBatch {
        mass: Tensor::<3>::from_data(TensorData::new(mass, [b, n, n]), device),
        bias: t2(bias, b, n, device),
        a: Tensor::<3>::from_data(TensorData::new(a, [b, n, action_dim]), device),
        c: t2(c, b, n, device),
        q: t2(q, b, n, device),
        qd: t2(qd, b, n, device),
        qdd_obs: t2(qdd, b, n, device),
        object,
        grip,
    }
}
