//! PIPER's dynamics oracle: a robot's MuJoCo MJCF ([`mjcf`]) or URDF
//! ([`urdf`]) file parsed into the same immutable [`Model`], a reusable
//! [`Data`] workspace, and the rigid-body algorithms as plain functions over
//! `(&Model, &mut Data, q, q̇)`:
//!
//! | function | computes | MuJoCo |
//! |---|---|---|
//! | [`mjcf::load`], [`urdf::load`], [`load`] | [`Model`] from MJCF / URDF (URDF semantics as MuJoCo after PR #3560, `fusestatic="false"`) | `mj_loadXML` |
//! | [`kinematics::forward`] | body/site frames, `cinert`, `cdof` | `mj_kinematics` + `mj_comPos` |
//! | [`crba::mass_matrix`] | M(q) incl. armature | `mj_crb` + `mj_fullM` |
//! | [`rnea::bias`] | C(q,q̇)q̇ + G(q) | `qfrc_bias` |
//! | [`rnea::gravity`] | G(q) | `qfrc_bias` at q̇ = 0 |
//! | [`rnea::mdot_qvel`] | Ṁ q̇ | – |
//! | [`passive::passive`] | joint springs + dampers | joint part of `qfrc_passive` |
//! | [`energy::kinetic`], [`energy::potential`] | energies | `mj_energyVel`, `mj_energyPos` |
//! | [`jacobian::site`], [`jacobian::point`] | 3×nv Jacobians | `mj_jacSite`, `mj_jac` |
//! | [`jacobian::apply_force`] | Jᵀf of a Cartesian wrench | `mj_applyFT` |
//!
//! Conventions are MuJoCo's exactly (body, joint, qpos and dof order; free and
//! ball joint coordinates), so results compare entry by entry. f64 throughout;
//! nothing allocates after [`Data::new`].

mod compile_common;
pub mod configuration;
pub mod crba;
pub mod data;
pub mod energy;
pub mod error;
pub mod jacobian;
pub mod kinematics;
pub mod lock;
pub mod mjcf;
pub mod model;
pub mod passive;
pub mod rnea;
pub mod spatial;
pub mod urdf;

pub use data::Data;
pub use error::{OracleError, Result};
pub use model::{JointKind, Model};

/// Everything the physics penalty needs at one state: frames, M, bias,
/// gravity and passive forces (`forward` + `mass_matrix` + `bias` + `gravity`
/// + `passive`).
pub fn evaluate(model: &Model, data: &mut Data, qpos: &[f64], qvel: &[f64]) -> Result<()> {
    kinematics::forward(model, data, qpos)?;
    crba::mass_matrix(model, data);
    rnea::bias(model, data, qvel)?;
    rnea::gravity(model, data);
    passive::passive(model, data, qpos, qvel)
}

/// Loads a model file: MJCF, or URDF when the extension is `.urdf`.
pub fn load(path: impl AsRef<std::path::Path>) -> Result<Model> {
    let path = path.as_ref();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        urdf::load(path)
    } else {
        mjcf::load(path)
    }
}
