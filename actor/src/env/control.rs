//! Low-level controllers: the policy's action becomes joint torques.
//!
//! * `cartesian` (default) keeps Gymnasium's action meaning — `a[0..3]` a
//!   gripper displacement command (0.05 m per unit), `a[3]` the finger command
//!   — and reproduces Gymnasium's mocap weld (as `bench/weld_reference.py`
//!   measures it on MuJoCo): each control step the
//!   target moves to `x_t + 0.05·a`, and the gripper is pulled toward it by a
//!   critically damped second-order response re-evaluated every 2 ms physics
//!   substep, stiff when something blocks it. The controller is a
//!   [`StepPlan`] made at s_t and evaluated at every substep k:
//!
//!   ```text
//!   e_k   reference error to the mocap: e₀ = [−0.05 a_xyz ; −rot(R*_t R_t⁻¹)], ė₀ = J q̇_t,
//!         ë_k = G (−B ė_k − K d e_k) + (I − G) (a₀ − C_D (ė_k − ė₀)),
//!         ė_{k+1} = ė_k + h ë_k,  e_{k+1} = e_k + h ė_{k+1}
//!         G = A (A + R)⁻¹,  A = J M⁻¹ Jᵀ,  a₀ = −J M⁻¹ b,  C_D = J M⁻¹ D_arm J̄   (at s_t)
//!         R*_t = normalise(q_t + (1, 0, 1, 0))   (the mocap's orientation this step)
//!   ê_k   = [x_k − (x_t + 0.05 a_xyz) ; −rot(R*_t R_k⁻¹)],  v_k = J(q_k) q̇_k   (measured)
//!   F_k   = Λ (ë_k − J̇q̇ + P_ang fb_k) + m_fb P_lin fb_k,
//!   fb_k  = 2ω_in (ė_k − v_k) + ω_in² (e_k − ê_k)
//!   τ_k   = J(q_k)ᵀ F_k + Nᵀ (M q̈_null,k − D_arm q̇_k) + b + D (q̇_k − q̇_t)   (arm rows)
//!   Λ     = (J M⁻¹ Jᵀ)⁻¹ (damped),  N = I − Jᵀ (M⁻¹ Jᵀ Λ)ᵀ
//!   q̈_null,k = −k_n (q_k − q_rest) − d_n q̇_k      (arm joints)
//!   τ_f,k = g u_f + b₀ + b₁ q_f,k + b₂ q̇_f,k,  u_f = clip(q_f,t + a₃, ctrlrange)
//!                                               (each finger: the model's position actuator;
//!                                                0 if blocked)
//!   ```
//!   The reference is MuJoCo's weld law integrated the way MuJoCo does
//!   (semi-implicit Euler at the 2 ms substep): solref (tc 0.02, ζ 1) and
//!   solimp d = 0.95 give `B = 2/(d tc)`, `K = 1/(d² tc² ζ²)`, and MuJoCo's
//!   soft-constraint solve gives the six weld rows `a₀ + G (a_ref − a₀)`.
//!   J is the Jacobian of the gripper link's origin, the point the weld
//!   holds, and its angular rows. R = diag(2.415e-3 ×3, 4 × 3.992e-2 ×3):
//!   the weld's `efc_R` ((1 − d)/d times the gripper's `body_invweight0`),
//!   its rotation rows' in rotation-vector units (MuJoCo's rotation residual
//!   is the error quaternion's vector part, half the angle). G is ≈ 0.95 on
//!   its translational diagonal, couples the rows through A, and lets the
//!   arm sag under gravity and lag against its joints' damping by
//!   (I − G) a₀ as on MuJoCo, with a₀'s damping part following the
//!   reference's velocity within the step (J̄ = M⁻¹ Jᵀ Λ maps task to joint
//!   velocities). Each step Gymnasium sets the mocap's orientation to the
//!   gripper's plus (1, 0, 1, 0), normalised: the weld pulls the gripper
//!   only about 0.59 of the way back to (1, 0, 1, 0)/√2, and the gripper
//!   tilts as it does on MuJoCo when the arm moves (20 mrad in a full
//!   step along x from rest). The inner loop tracks it with
//!   ω_in = 250 s⁻¹ (ω_in h = 0.5: the explicit PD is stable and its damping
//!   dead-beat); its linear part uses an isotropic mass m_fb, the smallest
//!   eigenvalue of Λ's translational block, so that a blocked gripper pushes
//!   along its error (as the weld does) and the lightest direction sets the
//!   stability limit. Λ, N, J̇q̇, M and b = C q̇ + G − τ_passive are frozen
//!   at s_t; q_k, q̇_k are the scene's at each substep, and x_k, R_k, J(q_k)
//!   the oracle's forward kinematics there ([`GripPose`]; a linearisation
//!   J (q_k − q_t) is 4–15 % off over a 3 cm step). D is the joint damping
//!   (rapier applies it implicitly; the term keeps it compensated as q̇
//!   changes within the step, in the task space only: `−Nᵀ D_arm q̇_k`, the
//!   arm joints' damping, leaves the null space as damped as MuJoCo's, where
//!   the weld pulls only the gripper). Measured against MuJoCo on the same episodes
//!   (`actor/tests/weld.rs`): free-space steps 0.61/0.66/0.66 of 0.05·a
//!   (MuJoCo 0.61/0.66/0.65), a blocked gripper pushes with ≈ 20 kN per
//!   unit action (MuJoCo 55 kN), and the gripper's tilt under random
//!   actions follows MuJoCo's.
//!
//!   The affine part of the law: [`StepPlan::affine`] is the step-mean torque
//!   if the arm followed the reference exactly with the posture and damping
//!   terms at their s_t values, `τ_ff = A(s_t) a + c(s_t)` (exactly affine in
//!   a: e₀ is, everything else is frozen). What the feedback added on top is
//!   the step's remainder `τ̄ − (A a + c)` — near 0 in free space, the contact
//!   push when blocked.
//! * `torque`: `a ∈ [−1, 1]⁹` scaled by per-joint effort limits (the paper's
//!   a = τ), held over the step: `A = diag(limits)`, `c = 0`, remainder 0.

use nalgebra::{Quaternion, SMatrix, SVector, UnitQuaternion, Vector3};
use std::str::FromStr;

/// Robot dofs: 7 arm joints, right finger, left finger.
pub const N: usize = piper_protocol::fetch::ROBOT_DOFS;
/// Arm joints among them.
pub const ARM: usize = piper_protocol::fetch::ARM_DOFS;
/// n×n matrix.
pub type MatN = SMatrix<f64, N, N>;
/// n-vector.
pub type VecN = SVector<f64, N>;
/// Task-space 6-vector (linear; angular).
type Vec6 = SVector<f64, 6>;

pub use piper_protocol::fetch::EFFORT_LIMITS;

/// Gymnasium's displacement per unit action (m).
pub const ACTION_SCALE: f64 = 0.05;

/// Length ℓ (m) weighting rotations against translations in the
/// singularity damping of Λ.
const ROT_LENGTH: f64 = 0.1;

/// How actions become torques.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ControlMode {
    /// Gymnasium's 4-D action through the weld-like Cartesian controller.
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
    /// Rows 0..3: linear Jacobian of the weld point (the gripper link's
    /// origin, where Gymnasium's mocap weld acts); rows 3..6: the gripper
    /// link's angular Jacobian.
    pub jac: SMatrix<f64, 6, N>,
    /// J̇ q̇ (same rows).
    pub jdot_qd: Vec6,
    /// Gripper link orientation (world).
    pub grip_quat: UnitQuaternion<f64>,
    /// The weld point (world).
    pub weld_pos: Vector3<f64>,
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

/// A finger's position actuator as MuJoCo applies it (the model's
/// `<position>`: force `g u + b₀ + b₁ q + b₂ q̇`, with kp 30000 in the Fetch
/// MJCF). Gymnasium sets its control once per step to the finger's position
/// plus a₃ (`ctrl_set_action` for actuators with a bias), clipped to the
/// control range; the force then follows the finger's position at every
/// substep, so it centres the two fingers on what they hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerActuator {
    /// Gain g.
    pub gain: f64,
    /// Bias (b₀, b₁, b₂).
    pub bias: [f64; 3],
    /// Control range.
    pub ctrlrange: [f64; 2],
}

impl FingerActuator {
    /// The step's control `u = clip(q_t + a₃)` and du/da₃ (1 inside the
    /// range, 0 where clipped).
    fn control(&self, q: f64, a3: f64) -> (f64, f64) {
        let [lo, hi] = self.ctrlrange;
        let u = q + a3;
        if u <= lo {
            (lo, 0.0)
        } else if u >= hi {
            (hi, 0.0)
        } else {
            (u, 1.0)
        }
    }

    /// The force at control u and finger state (q, q̇).
    fn force(&self, u: f64, q: f64, qd: f64) -> f64 {
        self.gain * u + self.bias[0] + self.bias[1] * q + self.bias[2] * qd
    }
}

/// MuJoCo's weld residual for orientation is the vector part of the error
/// quaternion, half the rotation vector for small errors, and its rows are
/// half the angular Jacobian; in the rotation-vector coordinates used here
/// its regulariser `efc_R` is therefore `R / (1/2)²`.
const ROT_RESIDUAL_SCALE: f64 = 0.5;

/// The mocap's orientation for a step from the gripper's `grip`
/// (Gymnasium's `mocap_set_action`: `xquat + rot_ctrl`, normalised).
pub fn mocap_quat(grip: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let [w, i, j, k] = piper_protocol::fetch::MOCAP_ROT_CTRL;
    UnitQuaternion::new_normalize(grip.into_inner() + Quaternion::new(w, i, j, k))
}

/// Gains of the Cartesian controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianGains {
    /// The weld's `solref` time constant tc (s).
    pub weld_timeconst: f64,
    /// The weld's `solref` damping ratio ζ.
    pub weld_dampratio: f64,
    /// The weld's impedance d (`solimp` d_max at |r| ≥ 1 mm).
    pub weld_impedance: f64,
    /// The weld's translational compliance R (MuJoCo's constraint
    /// regulariser `efc_R` of its three position rows, (1 − d)/d times the
    /// gripper's `body_invweight0`; 1/kg).
    pub weld_compliance: f64,
    /// The same for its three rotation rows (1/(kg·m²)).
    pub weld_compliance_rot: f64,
    /// ω_in of the inner tracking loop (1/s), critically damped.
    pub omega_track: f64,
    /// Null-space posture stiffness k_n (1/s²).
    pub kn: f64,
    /// Null-space damping d_n (1/s).
    pub dn: f64,
    /// Singularity damping ε of the operational-space inertia, relative to
    /// the largest eigenvalue of J M⁻¹ Jᵀ.
    pub epsilon: f64,
}

impl Default for CartesianGains {
    fn default() -> Self {
        CartesianGains {
            weld_timeconst: 0.02,
            weld_dampratio: 1.0,
            weld_impedance: 0.95,
            weld_compliance: 2.415e-3,
            weld_compliance_rot: 3.992e-2,
            omega_track: 250.0,
            kn: 4.0,
            dn: 4.0,
            epsilon: 0.03,
        }
    }
}

/// The Cartesian controller.
#[derive(Clone, Debug)]
pub struct Cartesian {
    /// Gains.
    pub gains: CartesianGains,
    /// Arm posture the null space is pulled toward.
    pub q_rest: SVector<f64, ARM>,
    /// Fingers locked (Reach, Push, Slide): no finger torque.
    pub blocked_gripper: bool,
    /// The fingers' actuators (right, left) when they are not locked.
    pub fingers: Option<[FingerActuator; 2]>,
    /// Joint damping D of the robot dofs (N·m·s; N·s/m for the fingers).
    pub damping: VecN,
}

/// The measured gripper pose at a substep: weld-point position, gripper
/// orientation, and their velocity `J(q) q̇` (linear; angular).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripPose {
    /// Weld-point position (world; see [`RobotState::jac`]).
    pub x: Vector3<f64>,
    /// Gripper link orientation (world).
    pub rot: UnitQuaternion<f64>,
    /// `J(q) q̇`.
    pub vel: Vec6,
    /// J(q) (rows as [`RobotState::jac`]).
    pub jac: SMatrix<f64, 6, N>,
}

/// Most physics substeps per control step the plan holds coefficients for.
pub const MAX_SUBSTEPS: usize = 64;

/// The weld's reference response over one control step, MuJoCo's way. Its
/// soft constraint gives the six weld rows the acceleration
/// `ë = a₀ + G (a_ref − a₀)`, `G = A (A + R)⁻¹`, `A = J M⁻¹ Jᵀ`, with
/// `a_ref = −B ė − K d e` (`B = 2/(d tc)`, `K = 1/(d² tc² ζ²)`), R the
/// weld's regulariser and a₀ = −J M⁻¹ b the rows' acceleration without the
/// weld (gravity, damping, Coriolis): the rows are coupled through A, and
/// the arm lags and sags by `(I − G)(a₀ − a_ref)` as on MuJoCo. G and a₀
/// are frozen at s_t; e and ė are integrated by semi-implicit Euler at the
/// substep h, as MuJoCo does.
#[derive(Clone, Copy, Debug)]
struct Reference {
    n: usize,
    err: [Vec6; MAX_SUBSTEPS],
    vel: [Vec6; MAX_SUBSTEPS],
    acc: [Vec6; MAX_SUBSTEPS],
}

/// The weld's response law over a step: `ë = G a_ref(e, ė) + drift`.
#[derive(Clone, Copy, Debug)]
struct WeldLaw {
    /// G = A (A + R)⁻¹.
    mix: SMatrix<f64, 6, 6>,
    /// (I − G) a₀.
    drift: Vec6,
    /// (I − G) J M⁻¹ D J̄: the damping's share of a₀ per unit of ė − ė₀.
    drag: SMatrix<f64, 6, 6>,
    /// B and K d of a_ref.
    b: f64,
    k: f64,
    h: f64,
    n: usize,
}

impl WeldLaw {
    fn new(
        g: &CartesianGains,
        mix: SMatrix<f64, 6, 6>,
        drift: Vec6,
        drag: SMatrix<f64, 6, 6>,
        h: f64,
        substeps: usize,
    ) -> WeldLaw {
        let d = g.weld_impedance;
        WeldLaw {
            mix,
            drift,
            drag,
            b: 2.0 / (d * g.weld_timeconst),
            k: 1.0 / (d * d * g.weld_timeconst.powi(2) * g.weld_dampratio.powi(2)) * d,
            h,
            n: substeps.clamp(1, MAX_SUBSTEPS),
        }
    }

    /// Integrates the law from (e₀, ė₀), with the drift or without it,
    /// handing `each(i, e_i, ė_i, ë_i)` every substep.
    fn integrate(
        &self,
        e0: &Vec6,
        v0: &Vec6,
        with_drift: bool,
        mut each: impl FnMut(usize, Vec6, Vec6, Vec6),
    ) {
        let (mut e, mut v) = (*e0, *v0);
        for i in 0..self.n {
            let mut a = self.mix * (v * -self.b - e * self.k) - self.drag * (v - v0);
            if with_drift {
                a += self.drift;
            }
            each(i, e, v, a);
            v += a * self.h;
            e += v * self.h;
        }
    }

    /// The reference from (e₀, ė₀), with the drift or without it.
    fn reference(&self, e0: &Vec6, v0: &Vec6, with_drift: bool) -> Reference {
        let mut r = Reference {
            n: self.n,
            err: [Vec6::zeros(); MAX_SUBSTEPS],
            vel: [Vec6::zeros(); MAX_SUBSTEPS],
            acc: [Vec6::zeros(); MAX_SUBSTEPS],
        };
        self.integrate(e0, v0, with_drift, |i, e, v, a| {
            r.err[i] = e;
            r.vel[i] = v;
            r.acc[i] = a;
        });
        r
    }

    /// Mean of ë over the step from (e₀, ė₀), without storing the reference.
    fn mean_acc(&self, e0: &Vec6, v0: &Vec6, with_drift: bool) -> Vec6 {
        let mut sum = Vec6::zeros();
        self.integrate(e0, v0, with_drift, |_, _, _, a| sum += a);
        sum / self.n as f64
    }
}

/// One control step of the Cartesian controller, planned at s_t.
#[derive(Clone, Debug)]
pub struct StepPlan {
    jt_lambda: SMatrix<f64, N, 6>,
    /// Λ, m_fb and Nᵀ M, at s_t or at the substep they were last
    /// re-evaluated at (`inertia_q`).
    inertia: TaskInertia,
    inertia_q: VecN,
    /// ε of the singularity damping (to re-evaluate Λ at a substep).
    epsilon: f64,
    jdot_qd: Vec6,
    e0: Vec6,
    v0: Vec6,
    /// The step's target position x_t + 0.05 a and the held orientation.
    target: Vector3<f64>,
    target_quat: UnitQuaternion<f64>,
    q0: VecN,
    qd0: VecN,
    /// b + τ_fingers (rows of locked fingers 0).
    base: VecN,
    damping: VecN,
    q_rest: SVector<f64, ARM>,
    kn: f64,
    dn: f64,
    /// The weld's law over the step and the reference it gives from (e₀, ė₀).
    law: WeldLaw,
    reference: Reference,
    omega_track: f64,
    /// The fingers' actuators and this step's controls u_f with du_f/da₃.
    fingers: Option<[FingerActuator; 2]>,
    finger_ctrl: [(f64, f64); 2],
    /// a₃, the finger command.
    finger_cmd: f64,
    affine: Affine,
}

/// How far (rad, any arm joint) the arm may move within a control step
/// from where Λ, m_fb and N were evaluated (q_t) before a substep
/// re-evaluates them at its own configuration. Ordinary steps move less,
/// so they keep the plan at s_t; an arm swinging fast near a singularity
/// (where Λ changes by orders of magnitude within a step) would otherwise
/// be driven with a stale Λ whose loop gain reaches 1/(2ε).
pub const RELINEARISE_AFTER: f64 = 0.05;

/// The operational-space quantities of one configuration.
#[derive(Clone, Debug)]
struct TaskInertia {
    /// Λ = (J M⁻¹ Jᵀ)⁻¹, damped near singularities.
    lambda: SMatrix<f64, 6, 6>,
    /// Isotropic mass of the linear feedback (kg): the smallest eigenvalue
    /// of Λ's translational block.
    fb_mass: f64,
    /// Nᵀ M, N = I − Jᵀ (M⁻¹ Jᵀ Λ)ᵀ.
    null_mass: MatN,
    /// Nᵀ.
    null_t: MatN,
    /// J M⁻¹ (unweighted).
    j_minv: SMatrix<f64, 6, N>,
}

impl TaskInertia {
    /// Λ is the damped inverse `V diag(λᵢ/(λᵢ² + δ²)) Vᵀ` of
    /// `J M⁻¹ Jᵀ = V diag(λ) Vᵀ` with `δ = ε·max λ`: exact away from
    /// singularities, bounded near them (a stretched arm).
    fn new(mass: &MatN, jac: &SMatrix<f64, 6, N>, epsilon: f64) -> TaskInertia {
        let minv = mass
            .cholesky()
            .map(|c| c.inverse())
            .unwrap_or_else(|| mass.try_inverse().unwrap_or_else(MatN::identity));
        // Rotations weighted by a length ℓ so linear and angular directions
        // have comparable eigenvalues: Λ = S (S J M⁻¹ Jᵀ S)⁻¹_δ S.
        let w = Vec6::from_column_slice(&[1.0, 1.0, 1.0, ROT_LENGTH, ROT_LENGTH, ROT_LENGTH]);
        let scale = SMatrix::<f64, 6, 6>::from_diagonal(&w);
        let jmj = scale * jac * minv * jac.transpose() * scale;
        let eig = jmj.symmetric_eigen();
        let delta = epsilon * eig.eigenvalues.max().max(0.0);
        let inv = eig.eigenvalues.map(|l| {
            let d = l * l + delta * delta;
            if d > 0.0 { l / d } else { 0.0 }
        });
        let lambda_w = eig.eigenvectors
            * SMatrix::<f64, 6, 6>::from_diagonal(&inv)
            * eig.eigenvectors.transpose();
        let lambda = scale * lambda_w * scale;
        let jbar = minv * jac.transpose() * lambda;
        let null = MatN::identity() - jac.transpose() * jbar.transpose();
        TaskInertia {
            fb_mass: lambda
                .fixed_view::<3, 3>(0, 0)
                .into_owned()
                .symmetric_eigenvalues()
                .min()
                .max(0.0),
            lambda,
            null_mass: null.transpose() * mass,
            null_t: null.transpose(),
            j_minv: jac * minv,
        }
    }
}

impl Cartesian {
    /// Plans the control step from s_t with the (clipped) action, over
    /// `substeps` physics steps of `h` seconds.
    pub fn plan(&self, s: &RobotState, action: &[f64; 4], substeps: usize, h: f64) -> StepPlan {
        let g = &self.gains;
        let inertia = TaskInertia::new(&s.mass, &s.jac, g.epsilon);
        let lambda = inertia.lambda;
        let jt_lambda = s.jac.transpose() * lambda;
        // e₀: where the gripper is relative to the mocap (linear: −0.05 a;
        // angular: minus the rotation vector taking it to the mocap's
        // orientation for this step).
        let target_quat = mocap_quat(&s.grip_quat);
        let rot_err = (target_quat * s.grip_quat.inverse()).scaled_axis();
        let mut e0 = Vec6::zeros();
        for k in 0..3 {
            e0[k] = -ACTION_SCALE * action[k];
            e0[3 + k] = -rot_err[k];
        }
        let v0 = s.jac * s.qd;
        // MuJoCo's weld: G = A (A + R)⁻¹ and a₀ = −J M⁻¹ b, at s_t.
        let mobility = inertia.j_minv * s.jac.transpose();
        let mut regularised = mobility;
        for r in 0..6 {
            regularised[(r, r)] += if r < 3 {
                g.weld_compliance
            } else {
                g.weld_compliance_rot / (ROT_RESIDUAL_SCALE * ROT_RESIDUAL_SCALE)
            };
        }
        // (A + R)⁻¹ A, transposed (both symmetric).
        let mix = regularised
            .cholesky()
            .map(|c| c.solve(&mobility).transpose())
            .unwrap_or_else(SMatrix::<f64, 6, 6>::identity);
        let a0 = -(inertia.j_minv * s.bias);
        let leak = SMatrix::<f64, 6, 6>::identity() - mix;
        let drift = leak * a0;
        // a₀ changes within the step as the joints' damping force −D q̇
        // does: −J M⁻¹ D J̄ (ė − ė₀), J̄ = M⁻¹ Jᵀ Λ (task to joint
        // velocity), of which the weld lets (I − G) through as well.
        let mut d_jbar = inertia.j_minv.transpose() * inertia.lambda;
        for r in 0..N {
            d_jbar
                .row_mut(r)
                .scale_mut(if r < ARM { self.damping[r] } else { 0.0 });
        }
        let drag = leak * inertia.j_minv * d_jbar;
        let law = WeldLaw::new(g, mix, drift, drag, h, substeps);
        // The fingers get their actuators' force alone, as on MuJoCo.
        let mut base = s.bias;
        base.fixed_rows_mut::<2>(ARM).fill(0.0);
        let fingers = if self.blocked_gripper {
            None
        } else {
            self.fingers
        };
        let mut finger_ctrl = [(0.0, 0.0); 2];
        if let Some(acts) = &fingers {
            for (i, act) in acts.iter().enumerate() {
                finger_ctrl[i] = act.control(s.q[ARM + i], action[3]);
            }
        }
        let mut plan = StepPlan {
            jt_lambda,
            inertia,
            inertia_q: s.q,
            epsilon: g.epsilon,
            jdot_qd: s.jdot_qd,
            e0,
            v0,
            target: s.weld_pos + Vector3::new(action[0], action[1], action[2]) * ACTION_SCALE,
            target_quat,
            q0: s.q,
            qd0: s.qd,
            base,
            damping: self.damping,
            q_rest: self.q_rest,
            kn: g.kn,
            dn: g.dn,
            law,
            reference: law.reference(&e0, &v0, true),
            omega_track: g.omega_track,
            fingers,
            finger_ctrl,
            finger_cmd: action[3],
            affine: Affine {
                a: MatN::zeros(),
                c: VecN::zeros(),
                action_dim: 4,
            },
        };
        plan.affine = plan.feed_forward_affine();
        plan
    }
}

impl StepPlan {
    /// The torque to hold over substep `k` (0-based) given the scene's joint
    /// positions and velocities at its start, the grip pose they give and
    /// the mass matrix there (read only once the arm has moved more than
    /// [`RELINEARISE_AFTER`] from where Λ was last evaluated).
    pub fn torque(
        &mut self,
        k: usize,
        q: &VecN,
        qd: &VecN,
        grip: &GripPose,
        mass: impl FnOnce() -> MatN,
    ) -> VecN {
        if (q - self.inertia_q).fixed_rows::<ARM>(0).amax() > RELINEARISE_AFTER {
            self.inertia = TaskInertia::new(&mass(), &grip.jac, self.epsilon);
            self.inertia_q = *q;
        }
        let inertia = &self.inertia;
        let i = k.min(self.reference.n - 1);
        let (ref_err, ref_vel, ref_acc) = (
            self.reference.err[i],
            self.reference.vel[i],
            self.reference.acc[i],
        );
        let mut err = Vec6::zeros();
        err.fixed_rows_mut::<3>(0)
            .copy_from(&(grip.x - self.target));
        let rot = (self.target_quat * grip.rot.inverse()).scaled_axis();
        err.fixed_rows_mut::<3>(3).copy_from(&(-rot));
        let w = self.omega_track;
        let fb = (ref_vel - grip.vel) * (2.0 * w) + (ref_err - err) * (w * w);
        let mut fb_ang = fb;
        fb_ang.fixed_rows_mut::<3>(0).fill(0.0);
        let mut force = inertia.lambda * (ref_acc - self.jdot_qd + fb_ang);
        for r in 0..3 {
            force[r] += inertia.fb_mass * fb[r];
        }
        let mut tau = grip.jac.transpose() * force
            + self.null_torque(inertia, q, qd)
            + self.base
            + self.damping.component_mul(&(qd - self.qd0));
        tau.fixed_rows_mut::<2>(ARM).fill(0.0);
        if let Some(acts) = &self.fingers {
            for (i, act) in acts.iter().enumerate() {
                tau[ARM + i] = act.force(self.finger_ctrl[i].0, q[ARM + i], qd[ARM + i]);
            }
        }
        tau
    }

    /// `A(s_t), c(s_t)`: the step-mean torque of the feed-forward law
    /// (the arm on its reference, posture and damping terms at s_t).
    pub fn affine(&self) -> &Affine {
        &self.affine
    }

    /// `Nᵀ (M q̈_null − D_arm q̇)` at (q, q̇): the posture law, and the arm
    /// joints' damping left to act in the null space (`b` and the
    /// damping term cancel D q̇ everywhere; MuJoCo's weld only pulls the
    /// gripper, so its joints' damping still brakes the motions that leave
    /// the gripper put). The fingers' rows are replaced by their actuators'.
    fn null_torque(&self, inertia: &TaskInertia, q: &VecN, qd: &VecN) -> VecN {
        let mut qdd = VecN::zeros();
        let mut arm_damping = VecN::zeros();
        for k in 0..ARM {
            qdd[k] = -self.kn * (q[k] - self.q_rest[k]) - self.dn * qd[k];
            arm_damping[k] = self.damping[k] * qd[k];
        }
        inertia.null_mass * qdd - inertia.null_t * arm_damping
    }

    fn feed_forward_affine(&self) -> Affine {
        // The reference's mean acceleration at a = 0 (the angular part of e₀
        // does not depend on a), and per unit of e₀'s linear part (the law
        // is linear in e₀).
        let mut e0_free = self.e0;
        e0_free.fixed_rows_mut::<3>(0).fill(0.0);
        let acc0 = self.law.mean_acc(&e0_free, &self.v0, true);
        let mut c = self.jt_lambda * (acc0 - self.jdot_qd)
            + self.null_torque(&self.inertia, &self.q0, &self.qd0)
            + self.base;
        let mut a = MatN::zeros();
        for k in 0..3 {
            let mut unit = Vec6::zeros();
            unit[k] = 1.0;
            let per_unit = self.law.mean_acc(&unit, &Vec6::zeros(), false);
            a.set_column(k, &(self.jt_lambda * per_unit * -ACTION_SCALE));
        }
        // The fingers: their actuators' force at s_t, affine in a₃ with
        // slope g du/da₃ (0 where the control is clipped).
        c.fixed_rows_mut::<2>(ARM).fill(0.0);
        if let Some(acts) = &self.fingers {
            for (i, act) in acts.iter().enumerate() {
                let f = ARM + i;
                let (u, slope) = self.finger_ctrl[i];
                let force = act.force(u, self.q0[f], self.qd0[f]);
                a[(f, 3)] = act.gain * slope;
                c[f] = force - a[(f, 3)] * self.finger_cmd;
            }
        }
        Affine {
            a,
            c,
            action_dim: 4,
        }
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
        let jac = SMatrix::<f64, 6, N>::from_fn(|r, c| {
            if c < ARM {
                ((r * 7 + c) as f64 * 0.37).sin()
            } else {
                0.0
            }
        });
        RobotState {
            q: VecN::from_fn(|i, _| 0.1 * i as f64),
            qd: VecN::from_fn(|i, _| 0.05 * (i as f64 - 4.0)),
            mass,
            bias: VecN::from_fn(|i, _| i as f64 - 3.0),
            jac,
            jdot_qd: Vec6::from_fn(|i, _| 0.01 * i as f64),
            grip_quat: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.05),
            weld_pos: Vector3::new(1.3, 0.7, 0.5),
        }
    }

    #[test]
    fn on_its_reference_the_law_is_its_affine_part() {
        // With the grip exactly on the reference (and the posture and
        // damping terms at their s_t values) the feedback vanishes, and the
        // mean of the substep torques is A a + c — for every action.
        let s = state();
        for blocked in [false, true] {
            let ctl = Cartesian {
                gains: CartesianGains {
                    kn: 0.0,
                    dn: 0.0,
                    ..CartesianGains::default()
                },
                q_rest: SVector::<f64, ARM>::zeros(),
                blocked_gripper: blocked,
                fingers: Some(
                    [FingerActuator {
                        gain: 30000.0,
                        bias: [0.0, -30000.0, 0.0],
                        ctrlrange: [0.0, 0.2],
                    }; 2],
                ),
                damping: VecN::from_fn(|i, _| if i < ARM { 50.0 } else { 1000.0 }),
            };
            for action in [[0.0; 4], [1.0, -0.5, 0.25, 0.7], [-1.0, 1.0, -1.0, -1.0]] {
                let mut plan = ctl.plan(&s, &action, 20, 0.002);
                let mut mean = VecN::zeros();
                for k in 0..20 {
                    let e = plan.reference.err[k];
                    let v = plan.reference.vel[k];
                    let ang = Vector3::new(e[3], e[4], e[5]);
                    let grip = GripPose {
                        x: plan.target + Vector3::new(e[0], e[1], e[2]),
                        rot: UnitQuaternion::from_scaled_axis(ang) * plan.target_quat,
                        vel: v,
                        jac: s.jac,
                    };
                    mean += plan.torque(k, &s.q, &s.qd, &grip, || s.mass) / 20.0;
                }
                let affine = plan.affine().apply(&action);
                let err = (mean - affine).amax();
                assert!(
                    err < 1e-9 * affine.amax().max(1.0),
                    "blocked={blocked} {action:?}: {err}"
                );
            }
        }
    }

    #[test]
    fn the_reference_is_the_welds_free_space_response() {
        // From rest, one control step of the weld law covers 0.60–0.62 of
        // the commanded displacement (MuJoCo: 0.59–0.62, see actor/tests/weld.rs).
        let g = CartesianGains::default();
        let f = 1.0 / (1.0 + g.weld_compliance * 20.0);
        let law = WeldLaw::new(
            &g,
            SMatrix::<f64, 6, 6>::identity() * f,
            Vec6::zeros(),
            SMatrix::<f64, 6, 6>::zeros(),
            0.002,
            20,
        );
        let mut unit = Vec6::zeros();
        unit[0] = 1.0;
        let r = law.reference(&unit, &Vec6::zeros(), false);
        // e after the last substep: one more semi-implicit Euler step.
        let (e, v, a) = (r.err[19][0], r.vel[19][0], r.acc[19][0]);
        let v_end = v + 0.002 * a;
        let e_end = e + 0.002 * v_end;
        let covered = 1.0 - e_end;
        assert!((0.60..=0.62).contains(&covered), "{covered}");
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
