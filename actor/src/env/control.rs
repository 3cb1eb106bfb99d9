//! Low-level controllers: the policy's action becomes joint torques that are
//! an explicit affine function of the action, `τ = A(s)·a + c(s)`, evaluated
//! at the start of a control step and held for its 20 physics steps.
//!
//! * `cartesian` (default) keeps Gymnasium's action meaning — `a[0..3]` a
//!   gripper displacement command (0.05 m per unit), `a[3]` the finger command —
//!   realised by operational-space control with gravity/Coriolis/passive
//!   compensation from the oracle:
//!
//!   ```text
//!   v_d   = κ (0.05 / Δt) a_xyz                     desired grip-site velocity
//!   ẍ_d   = [k_v (v_d − v) / Δt ;  k_v (k_r e_R − ω) / Δt]   (linear; angular)
//!   Λ     = (J M⁻¹ Jᵀ + εI)⁻¹,   J̄ = M⁻¹ Jᵀ Λ,   N = I − Jᵀ J̄ᵀ
//!   τ     = Jᵀ Λ (ẍ_d − J̇q̇) + Nᵀ M q̈_null + b + τ_fingers
//!   q̈_null = −k_n (q − q_rest) − d_n q̇               (arm joints)
//!   τ_fingers = f_g a₃ − d_g q̇_f                       (both fingers; 0 if blocked)
//!   ```
//!   with J the 6×9 Jacobian of the grip site (linear) and gripper link
//!   (angular), e_R the rotation vector from the gripper's orientation to its
//!   reset orientation, and b = C q̇ + G − τ_passive. Everything but `a` is
//!   evaluated at s_t, so τ is affine in `a`.
//! * `torque`: `a ∈ [−1, 1]⁹` scaled by per-joint effort limits (the paper's
//!   a = τ): `A = diag(limits)`, `c = 0`.

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use std::str::FromStr;

/// Robot dofs: 7 arm joints, right finger, left finger.
pub const N: usize = 9;
/// Arm joints among them.
pub const ARM: usize = 7;
/// n×n matrix.
pub type MatN = SMatrix<f64, N, N>;
/// n-vector.
pub type VecN = SVector<f64, N>;

/// Effort limits of the Fetch robot's joints (N·m; N for the fingers), from
/// Fetch Robotics' URDF: shoulder pan, shoulder lift, upper-arm roll, elbow
/// flex, forearm roll, wrist flex, wrist roll, right and left finger.
pub const EFFORT_LIMITS: [f64; N] = [33.82, 131.76, 76.94, 66.18, 29.35, 25.7, 7.36, 60.0, 60.0];

/// Length ℓ (m) weighting rotations against translations in the
/// singularity damping of Λ.
const ROT_LENGTH: f64 = 0.1;

/// How actions become torques.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ControlMode {
    /// Gymnasium's 4-D action through operational-space control.
    #[default]
    Cartesian,
    /// Joint torques scaled by effort limits (9-D action).
    Torque,
}

impl ControlMode {
    /// Action dimension.
    pub fn action_dim(self) -> usize {
        match self {
            ControlMode::Cartesian => 4,
            ControlMode::Torque => N,
        }
    }

    /// The mode's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ControlMode::Cartesian => "cartesian",
            ControlMode::Torque => "torque",
        }
    }
}

impl FromStr for ControlMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cartesian" => Ok(ControlMode::Cartesian),
            "torque" => Ok(ControlMode::Torque),
            other => Err(format!(
                "unknown control mode '{other}' (cartesian, torque)"
            )),
        }
    }
}

/// What the controllers read of the robot at s_t (oracle quantities, robot dofs).
#[derive(Clone, Debug)]
pub struct RobotState {
    /// Joint positions.
    pub q: VecN,
    /// Joint velocities.
    pub qd: VecN,
    /// Mass matrix incl. armature.
    pub mass: MatN,
    /// b = C q̇ + G − τ_passive.
    pub bias: VecN,
    /// Rows 0..3: grip-site linear Jacobian; rows 3..6: gripper angular Jacobian.
    pub jac: SMatrix<f64, 6, N>,
    /// J̇ q̇ (same rows).
    pub jdot_qd: SVector<f64, 6>,
    /// Gripper link orientation (world).
    pub grip_quat: UnitQuaternion<f64>,
}

/// τ = A·a + c, with A's first `action_dim` columns used.
#[derive(Clone, Debug, PartialEq)]
pub struct Affine {
    /// A (n × action_dim in the leading columns).
    pub a: MatN,
    /// c.
    pub c: VecN,
    /// Number of action dims (columns of A in use).
    pub action_dim: usize,
}

impl Affine {
    /// τ for action `action` (length `action_dim`).
    pub fn apply(&self, action: &[f64]) -> VecN {
        let mut tau = self.c;
        for (k, &ak) in action.iter().enumerate().take(self.action_dim) {
            tau += self.a.column(k) * ak;
        }
        tau
    }
}

/// Gains of the Cartesian controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianGains {
    /// κ: fraction of the 0.05 m command reached per step at steady state.
    pub kappa: f64,
    /// Velocity-tracking gain per control step (1 = dead-beat).
    pub kv: f64,
    /// Orientation stiffness k_r (1/s).
    pub kr: f64,
    /// Null-space posture stiffness k_n (1/s²).
    pub kn: f64,
    /// Null-space damping d_n (1/s).
    pub dn: f64,
    /// Finger force per unit command f_g (N).
    pub finger_force: f64,
    /// Finger damping d_g (N·s/m).
    pub finger_damping: f64,
    /// Singularity damping ε of the operational-space inertia, relative to
    /// the largest eigenvalue of J M⁻¹ Jᵀ.
    pub epsilon: f64,
}

impl Default for CartesianGains {
    fn default() -> Self {
        CartesianGains {
            kappa: 0.68,
            kv: 1.0,
            kr: 5.0,
            kn: 4.0,
            dn: 4.0,
            finger_force: 750.0,
            finger_damping: 0.0,
            epsilon: 0.03,
        }
    }
}

/// The Cartesian (operational-space) controller.
#[derive(Clone, Debug)]
pub struct Cartesian {
    /// Gains.
    pub gains: CartesianGains,
    /// Orientation the gripper is held at (its reset orientation).
    pub target_quat: UnitQuaternion<f64>,
    /// Arm posture the null space is pulled toward.
    pub q_rest: SVector<f64, ARM>,
    /// Fingers locked (Reach, Push, Slide): no finger torque.
    pub blocked_gripper: bool,
    /// Control step Δt (s).
    pub dt: f64,
}

impl Cartesian {
    /// τ(s, a) computed directly from the action (what [`Cartesian::affine`] must equal).
    pub fn torque(&self, s: &RobotState, action: &[f64; 4]) -> VecN {
        let g = &self.gains;
        let scale = g.kappa * 0.05 / self.dt;
        let vd = Vector3::new(action[0], action[1], action[2]) * scale;
        let xdd = self.task_acceleration(s, &vd);
        let mut tau = self.task_torque(s, &xdd) + self.null_torque(s) + s.bias;
        if self.blocked_gripper {
            // The fingers are locked: nothing acts on them.
            tau.fixed_rows_mut::<2>(ARM).fill(0.0);
        } else {
            for f in ARM..N {
                tau[f] += g.finger_force * action[3] - g.finger_damping * s.qd[f];
            }
        }
        tau
    }

    /// A(s), c(s) with τ = A a + c for every action a.
    pub fn affine(&self, s: &RobotState) -> Affine {
        let c = self.torque(s, &[0.0; 4]);
        let mut a = MatN::zeros();
        let (lambda, _) = self.op_inertia(s);
        let jt_lambda = s.jac.transpose() * lambda;
        let per_unit = self.gains.kv * self.gains.kappa * 0.05 / (self.dt * self.dt);
        for k in 0..3 {
            a.set_column(k, &(jt_lambda.column(k) * per_unit));
        }
        if !self.blocked_gripper {
            for f in ARM..N {
                a[(f, 3)] = self.gains.finger_force;
            }
        }
        Affine {
            a,
            c,
            action_dim: 4,
        }
    }

    /// ẍ_d for a desired grip-site velocity `vd`.
    fn task_acceleration(&self, s: &RobotState, vd: &Vector3<f64>) -> SVector<f64, 6> {
        let g = &self.gains;
        let xd = s.jac * s.qd;
        let v = xd.fixed_rows::<3>(0);
        let w = xd.fixed_rows::<3>(3);
        let err = (self.target_quat * s.grip_quat.inverse()).scaled_axis();
        let lin = (vd - v) * (g.kv / self.dt);
        let ang = (err * g.kr - w) * (g.kv / self.dt);
        let mut out = SVector::<f64, 6>::zeros();
        out.fixed_rows_mut::<3>(0).copy_from(&lin);
        out.fixed_rows_mut::<3>(3).copy_from(&ang);
        out
    }

    /// Λ and M⁻¹. Λ is the damped inverse `V diag(λᵢ/(λᵢ² + δ²)) Vᵀ` of
    /// `J M⁻¹ Jᵀ = V diag(λ) Vᵀ` with `δ = ε·max λ`: exact away from
    /// singularities, bounded near them (a stretched arm).
    fn op_inertia(&self, s: &RobotState) -> (SMatrix<f64, 6, 6>, MatN) {
        let minv = s
            .mass
            .cholesky()
            .map(|c| c.inverse())
            .unwrap_or_else(|| s.mass.try_inverse().unwrap_or_else(MatN::identity));
        // Rotations weighted by a length ℓ so linear and angular directions
        // have comparable eigenvalues: Λ = S (S J M⁻¹ Jᵀ S)⁻¹_δ S.
        let w = SVector::<f64, 6>::from_column_slice(&[
            1.0, 1.0, 1.0, ROT_LENGTH, ROT_LENGTH, ROT_LENGTH,
        ]);
        let scale = SMatrix::<f64, 6, 6>::from_diagonal(&w);
        let jmj = scale * s.jac * minv * s.jac.transpose() * scale;
        let eig = jmj.symmetric_eigen();
        let delta = self.gains.epsilon * eig.eigenvalues.max().max(0.0);
        let inv = eig.eigenvalues.map(|l| {
            let d = l * l + delta * delta;
            if d > 0.0 { l / d } else { 0.0 }
        });
        let lambda_w = eig.eigenvectors
            * SMatrix::<f64, 6, 6>::from_diagonal(&inv)
            * eig.eigenvectors.transpose();
        (scale * lambda_w * scale, minv)
    }

    fn task_torque(&self, s: &RobotState, xdd: &SVector<f64, 6>) -> VecN {
        let (lambda, _) = self.op_inertia(s);
        s.jac.transpose() * (lambda * (xdd - s.jdot_qd))
    }

    fn null_torque(&self, s: &RobotState) -> VecN {
        let g = &self.gains;
        let (lambda, minv) = self.op_inertia(s);
        let jbar = minv * s.jac.transpose() * lambda;
        let null = MatN::identity() - s.jac.transpose() * jbar.transpose();
        let mut qdd = VecN::zeros();
        for k in 0..ARM {
            qdd[k] = -g.kn * (s.q[k] - self.q_rest[k]) - g.dn * s.qd[k];
        }
        null.transpose() * (s.mass * qdd)
    }
}

/// The torque-mode controller: τ = diag(limits)·a.
pub fn torque_affine(limits: &[f64; N]) -> Affine {
    Affine {
        a: MatN::from_diagonal(&VecN::from_column_slice(limits)),
        c: VecN::zeros(),
        action_dim: N,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> RobotState {
        // A synthetic but well-conditioned state.
        let mut mass = MatN::identity() * 2.0;
        for i in 0..N {
            for j in 0..N {
                if i != j {
                    mass[(i, j)] = 0.1 / (1.0 + (i as f64 - j as f64).abs());
                }
            }
        }
        let mut jac = SMatrix::<f64, 6, N>::zeros();
        for r in 0..6 {
            for c in 0..ARM {
                jac[(r, c)] = ((r * 7 + c) as f64 * 0.37).sin();
            }
        }
        RobotState {
            q: VecN::from_fn(|i, _| 0.1 * i as f64),
            qd: VecN::from_fn(|i, _| 0.05 * (i as f64 - 4.0)),
            mass,
            bias: VecN::from_fn(|i, _| i as f64 - 3.0),
            jac,
            jdot_qd: SVector::<f64, 6>::from_fn(|i, _| 0.01 * i as f64),
            grip_quat: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.05),
        }
    }

    #[test]
    fn affine_form_equals_the_direct_torque() {
        for blocked in [false, true] {
            let ctl = Cartesian {
                gains: CartesianGains::default(),
                target_quat: UnitQuaternion::identity(),
                q_rest: SVector::<f64, ARM>::zeros(),
                blocked_gripper: blocked,
                dt: 0.04,
            };
            let s = state();
            let aff = ctl.affine(&s);
            for action in [[0.0; 4], [1.0, -0.5, 0.25, 0.7], [-1.0, 1.0, -1.0, -1.0]] {
                let direct = ctl.torque(&s, &action);
                let via = aff.apply(&action);
                let err = (direct - via).amax();
                assert!(
                    err < 1e-9 * direct.amax().max(1.0),
                    "blocked={blocked} {action:?}: {err}"
                );
            }
        }
    }

    #[test]
    fn torque_mode_scales_by_limits() {
        let aff = torque_affine(&EFFORT_LIMITS);
        let tau = aff.apply(&[1.0, -1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(tau[0], 33.82);
        assert_eq!(tau[1], -131.76);
        assert_eq!(tau[2], 0.5 * 76.94);
        assert_eq!(tau[8], 60.0);
        assert_eq!("torque".parse::<ControlMode>(), Ok(ControlMode::Torque));
        assert!("joint".parse::<ControlMode>().is_err());
    }
}
