//! The analytic annotation of a transition (DESIGN.md's table): at s_t the
//! oracle's M, b, G, the controller's A and c, the observed acceleration over
//! the step and contact quantities — everything the physics penalty needs.

use super::control::{MatN, N, VecN};
use nalgebra::SMatrix;

/// Contact quantities over one control step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactQuantities {
    /// Mean normal force of the table on the object (N).
    pub object_table_normal: f64,
    /// Impulse of the robot on the object over the step (N·s, world).
    pub robot_object_impulse: [f64; 3],
    /// Mean normal force of each finger [r, l] on the object (N).
    pub finger_grip_normal: [f64; 2],
    /// Object mass (kg); 0 without an object.
    pub object_mass: f64,
    /// Object sliding friction μ (combined with the table by `Max`).
    pub friction: f64,
    /// Mean total normal force of the static environment (table, floor) on
    /// the robot (N): how hard the gripper presses on the table.
    pub robot_static_normal: f64,
}

/// What the actor records for a transition besides (s, a, r, s').
#[derive(Clone, Debug, PartialEq)]
pub struct Annotation {
    /// Joint positions at s_t (robot dofs: 7 arm, r finger, l finger).
    pub q: VecN,
    /// Joint velocities at s_t.
    pub qd: VecN,
    /// M(q_t) incl. armature.
    pub mass: MatN,
    /// b over the step: C q̇ + G averaged between s_t and s_{t+1}, − τ_passive
    /// averaged over the substeps (rapier's implicit damping −D q̇_{k+1}),
    /// − τ_ext (Σ Jᵀ f of the contact forces on robot links at each
    /// substep's configuration, and the joint-limit torques) averaged over
    /// the step, + the change of M along the path, mean (M_k − M_t) q̈_k.
    /// With it the residual of the step's true motion closes,
    /// `M(q_t) q̈_obs + b − τ̄ ≈ 0`, up to rapier's integration against the
    /// oracle's dynamics.
    pub bias: VecN,
    /// G(q_t) alone.
    pub gravity: VecN,
    /// τ_ext of the contacts alone (mean over the step).
    pub contact_torque: VecN,
    /// Joint-limit torques (mean over the step; part of b like the contacts).
    pub limit_torque: VecN,
    /// A of τ = A a + c (first `action_dim` columns used).
    pub a: MatN,
    /// c of τ = A a + c.
    pub c: VecN,
    /// Action dimension (columns of `a`).
    pub action_dim: usize,
    /// τ̄, the mean joint torque applied over the step's substeps.
    pub tau: VecN,
    /// τ̄ − (A a + c): what the controller's feedback added to its affine
    /// (feed-forward) part; 0 in torque mode.
    pub tau_rest: VecN,
    /// Robot dofs that move: the first `free_dofs` (7 arm joints with the
    /// fingers locked, 9 otherwise). Rows and columns of locked dofs are 0.
    pub free_dofs: usize,
    /// J_p(q_t): the grip site's translational Jacobian (world).
    pub grip_jac: SMatrix<f64, 3, N>,
    /// (q̇_{t+1} − q̇_t)/Δt.
    pub qdd_obs: VecN,
    /// Contact quantities.
    pub contact: ContactQuantities,
}

impl Annotation {
    /// An all-zero annotation for `action_dim` action dims.
    pub fn zeros(action_dim: usize) -> Annotation {
        Annotation {
            q: VecN::zeros(),
            qd: VecN::zeros(),
            mass: MatN::zeros(),
            bias: VecN::zeros(),
            gravity: VecN::zeros(),
            contact_torque: VecN::zeros(),
            limit_torque: VecN::zeros(),
            a: MatN::zeros(),
            c: VecN::zeros(),
            action_dim,
            tau: VecN::zeros(),
            tau_rest: VecN::zeros(),
            free_dofs: N,
            grip_jac: SMatrix::zeros(),
            qdd_obs: VecN::zeros(),
            contact: ContactQuantities::default(),
        }
    }

    /// The Lagrangian residual with the observed acceleration,
    /// `M q̈_obs + b − τ̄` (≈ 0: see [`Annotation::bias`]).
    pub fn residual_observed(&self) -> VecN {
        self.mass * self.qdd_obs + self.bias - self.tau
    }

    /// Zeroes every row and column of the locked dofs (those from
    /// `free_dofs` on): nothing about them is a measurement.
    pub fn clear_locked(&mut self) {
        let f = self.free_dofs.min(N);
        for i in f..N {
            self.mass.row_mut(i).fill(0.0);
            self.mass.column_mut(i).fill(0.0);
            self.a.row_mut(i).fill(0.0);
            self.grip_jac.column_mut(i).fill(0.0);
            for v in [
                &mut self.q,
                &mut self.qd,
                &mut self.bias,
                &mut self.gravity,
                &mut self.contact_torque,
                &mut self.limit_torque,
                &mut self.c,
                &mut self.tau,
                &mut self.tau_rest,
                &mut self.qdd_obs,
            ] {
                v[i] = 0.0;
            }
        }
    }
}
