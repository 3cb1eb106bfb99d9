//! The mutable workspace of the oracle's algorithms: allocated once per
//! [`Model`], reused for every call (no allocation on the hot path).

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion};
use nalgebra::{DMatrix, DVector, Matrix3, UnitQuaternion, Vector3};

/// Results and scratch of the algorithms for one model. Fields are filled by
/// the functions named in their docs; read them after calling those.
#[derive(Clone, Debug)]
pub struct Data {
    /// Body frame positions (world) — [`crate::kinematics::forward`].
    pub xpos: Vec<Vector3<f64>>,
    /// Body frame orientations (world).
    pub xquat: Vec<UnitQuaternion<f64>>,
    /// Body frame rotation matrices (world).
    pub xmat: Vec<Matrix3<f64>>,
    /// Body centres of mass (world).
    pub xipos: Vec<Vector3<f64>>,
    /// Joint anchors (world).
    pub xanchor: Vec<Vector3<f64>>,
    /// Joint axes (world; hinge and slide).
    pub xaxis: Vec<Vector3<f64>>,
    /// Site positions (world).
    pub site_xpos: Vec<Vector3<f64>>,
    /// Site rotation matrices (world).
    pub site_xmat: Vec<Matrix3<f64>>,
    /// Body spatial inertias about the world origin.
    pub cinert: Vec<Inertia>,
    /// Dof motion subspaces (world origin).
    pub cdof: Vec<Motion>,
    /// Composite inertias of subtrees — [`crate::crba::mass_matrix`] (zero
    /// for static bodies, which no dof reads).
    pub crb: Vec<Inertia>,
    /// Joint-space mass matrix incl. armature (= MuJoCo `mj_fullM`).
    pub mass_matrix: DMatrix<f64>,
    /// Body spatial velocities — [`crate::rnea::bias`] (static bodies: zero).
    pub cvel: Vec<Motion>,
    /// Time derivatives of `cdof` (MuJoCo's convention).
    pub cdof_dot: Vec<Motion>,
    /// Body accelerations with q̈ = 0 (gravity as base acceleration).
    pub cacc: Vec<Motion>,
    /// Subtree forces of the RNEA backward pass (static bodies: zero).
    pub cfrc: Vec<Force>,
    /// Coriolis + centrifugal + gravity (= MuJoCo `qfrc_bias`).
    pub qfrc_bias: DVector<f64>,
    /// Gravity alone — [`crate::rnea::gravity`].
    pub qfrc_gravity: DVector<f64>,
    /// Ṁ q̇ — [`crate::rnea::mdot_qvel`].
    pub mdot_qvel: DVector<f64>,
    /// Joint spring forces — [`crate::passive::passive`].
    pub qfrc_spring: DVector<f64>,
    /// Joint damper forces.
    pub qfrc_damper: DVector<f64>,
    /// Spring + damper (= the joint part of MuJoCo `qfrc_passive`).
    pub qfrc_passive: DVector<f64>,
    /// Scratch: subtree momenta.
    pub(crate) momentum: Vec<Force>,
    /// Scratch: true time derivatives of `cdof`.
    pub(crate) sdot: Vec<Motion>,
}

impl Data {
    /// A workspace sized for `model`, with the frames of its static bodies
    /// (which no configuration changes) already computed.
    pub fn new(model: &Model) -> Data {
        let nb = model.bodies.len();
        let nj = model.joints.len();
        let nv = model.nv;
        let ns = model.sites.len();
        let mut data = Data {
            xpos: vec![Vector3::zeros(); nb],
            xquat: vec![UnitQuaternion::identity(); nb],
            xmat: vec![Matrix3::identity(); nb],
            xipos: vec![Vector3::zeros(); nb],
            xanchor: vec![Vector3::zeros(); nj],
            xaxis: vec![Vector3::zeros(); nj],
            site_xpos: vec![Vector3::zeros(); ns],
            site_xmat: vec![Matrix3::identity(); ns],
            cinert: vec![Inertia::default(); nb],
            cdof: vec![Motion::ZERO; nv],
            crb: vec![Inertia::default(); nb],
            mass_matrix: DMatrix::zeros(nv, nv),
            cvel: vec![Motion::ZERO; nb],
            cdof_dot: vec![Motion::ZERO; nv],
            cacc: vec![Motion::ZERO; nb],
            cfrc: vec![Force::ZERO; nb],
            qfrc_bias: DVector::zeros(nv),
            qfrc_gravity: DVector::zeros(nv),
            mdot_qvel: DVector::zeros(nv),
            qfrc_spring: DVector::zeros(nv),
            qfrc_damper: DVector::zeros(nv),
            qfrc_passive: DVector::zeros(nv),
            momentum: vec![Force::ZERO; nb],
            sdot: vec![Motion::ZERO; nv],
        };
        crate::kinematics::static_frames(model, &mut data);
        data
    }
}
