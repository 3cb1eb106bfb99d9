//! Jacobians of points and sites, and generalized forces of Cartesian wrenches
//! (MuJoCo `mj_jac`, `mj_jacSite`, `mj_applyFT`).

use crate::data::Data;
use crate::error::{OracleError, Result};
use crate::model::Model;
use crate::spatial::Force;
use nalgebra::{Matrix3xX, Vector3};

/// Translational and rotational Jacobians (3×nv each, world frame) of the
/// world point `point` moving with body `body`: column j is `v_j + ω_j × p`
/// and `ω_j` for every dof on the body's chain, zero elsewhere.
pub fn point(
    model: &Model,
    data: &Data,
    body: usize,
    point: &Vector3<f64>,
    jacp: &mut Matrix3xX<f64>,
    jacr: &mut Matrix3xX<f64>,
) -> Result<()> {
    check_body(model, body)?;
    check_shape("jacp", jacp, model.nv)?;
    check_shape("jacr", jacr, model.nv)?;
    jacp.as_mut_slice().fill(0.0);
    jacr.as_mut_slice().fill(0.0);
    let mut d = model.bodies[body].dof_chain_end;
    while let Some(j) = d {
        let s = &data.cdof[j];
        jacp.set_column(j, &s.point_velocity(point));
        jacr.set_column(j, &s.ang);
        d = model.dofs[j].parent;
    }
    Ok(())
}

/// Jacobians of site `site` at the frames of the last [`crate::kinematics::forward`].
pub fn site(
    model: &Model,
    data: &Data,
    site: usize,
    jacp: &mut Matrix3xX<f64>,
    jacr: &mut Matrix3xX<f64>,
) -> Result<()> {
    let s = model.sites.get(site).ok_or_else(|| OracleError::NotFound {
        kind: "site",
        name: site.to_string(),
    })?;
    point(model, data, s.body, &data.site_xpos[site], jacp, jacr)
}

/// The velocity-product acceleration `J̇(q,q̇) q̇` of the world point `point`
/// moving with `body`: `(linear, angular)`, the point's acceleration when
/// q̈ = 0 (no gravity). Uses the velocities of the last [`crate::rnea::bias`]
/// (or [`crate::rnea::mdot_qvel`]) at the same `qvel`.
///
/// With the spatial acceleration `(α, a_o) = Σ_chain Ṡ_j q̇_j`, the point's
/// classical acceleration is `a_o + α × p + ω × v_p`.
pub fn point_bias_acceleration(
    model: &Model,
    data: &Data,
    body: usize,
    point: &Vector3<f64>,
    qvel: &[f64],
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    check_body(model, body)?;
    crate::error::check_vector("qvel", qvel, model.nv)?;
    let mut acc = crate::spatial::Motion::ZERO;
    let mut d = model.bodies[body].dof_chain_end;
    while let Some(j) = d {
        acc = acc.add_scaled(&data.cdof_dot[j], qvel[j]);
        d = model.dofs[j].parent;
    }
    let v = &data.cvel[body];
    let lin = acc.point_velocity(point) + v.ang.cross(&v.point_velocity(point));
    Ok((lin, acc.ang))
}

/// Adds to `qfrc` the generalized force `Jpᵀ f + Jrᵀ t` of a world-frame force
/// `force` applied at world point `point` of `body` plus a pure `torque`
/// (MuJoCo `mj_applyFT`). Used for contact forces on robot links.
pub fn apply_force(
    model: &Model,
    data: &Data,
    body: usize,
    point: &Vector3<f64>,
    force: &Vector3<f64>,
    torque: &Vector3<f64>,
    qfrc: &mut [f64],
) -> Result<()> {
    check_body(model, body)?;
    if qfrc.len() != model.nv {
        return Err(OracleError::Dimension {
            field: "qfrc",
            expected: model.nv,
            got: qfrc.len(),
        });
    }
    let w = Force::at_point(force, torque, point);
    let mut d = model.bodies[body].dof_chain_end;
    while let Some(j) = d {
        qfrc[j] += data.cdof[j].dot(&w);
        d = model.dofs[j].parent;
    }
    Ok(())
}

fn check_body(model: &Model, body: usize) -> Result<()> {
    if body >= model.bodies.len() {
        return Err(OracleError::NotFound {
            kind: "body",
            name: body.to_string(),
        });
    }
    Ok(())
}

fn check_shape(field: &'static str, m: &Matrix3xX<f64>, nv: usize) -> Result<()> {
    if m.ncols() != nv {
        return Err(OracleError::Dimension {
            field,
            expected: nv,
            got: m.ncols(),
        });
    }
    Ok(())
}
