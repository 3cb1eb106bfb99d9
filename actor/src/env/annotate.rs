//! The analytic annotation of a transition (DESIGN.md's table): at s_t the
//! oracle's M, b, G, the controller's A and c, the observed acceleration over
//! the step and contact quantities — everything the physics penalty needs.

use super::control::{MatN, VecN};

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
    /// b = C q̇ + G − τ_passive − τ_ext at s_t, with τ_ext = Σ Jᵀ f of the
    /// contact forces on robot links averaged over the step.
    pub bias: VecN,
    /// G(q_t) alone.
    pub gravity: VecN,
    /// τ_ext alone (mean over the step).
    pub contact_torque: VecN,
    /// A of τ = A a + c (first `action_dim` columns used).
    pub a: MatN,
    /// c of τ = A a + c.
    pub c: VecN,
    /// Action dimension (columns of `a`).
    pub action_dim: usize,
    /// The torque applied over the step, A a + c.
    pub tau: VecN,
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
            a: MatN::zeros(),
            c: VecN::zeros(),
            action_dim,
            tau: VecN::zeros(),
            qdd_obs: VecN::zeros(),
            contact: ContactQuantities::default(),
        }
    }

    /// The Lagrangian residual with the observed acceleration,
    /// `M q̈_obs + b − τ` (≈ 0 up to the step's discretisation).
    pub fn residual_observed(&self) -> VecN {
        self.mass * self.qdd_obs + self.bias - self.tau
    }
}
