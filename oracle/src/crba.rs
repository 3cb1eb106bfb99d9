//! Composite-rigid-body algorithm: the joint-space mass matrix (MuJoCo
//! `mj_crb` + `mj_fullM`).

use crate::data::Data;
use crate::model::Model;

/// Fills `data.mass_matrix` with M(q), armature included, from the frames of the
/// last [`crate::kinematics::forward`].
///
/// Composite inertias `Iᶜ_b = I_b + Σ_children Iᶜ_c`; for every dof i of body
/// b and every dof j on the path from i to the root, `M_ij = S_jᵀ Iᶜ_b S_i`;
/// `M_ii += armature_i`.
pub fn mass_matrix(model: &Model, data: &mut Data) {
    // Static bodies are skipped: no dof reads their composite inertia.
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if !body.is_static() {
            data.crb[b] = data.cinert[b];
        }
    }
    for b in (1..model.bodies.len()).rev() {
        let p = model.bodies[b].parent;
        if !model.bodies[p].is_static() {
            let c = data.crb[b];
            data.crb[p] += c;
        }
    }
    let m = &mut data.mass_matrix;
    // A slice fill: nalgebra's `fill` walks an element iterator, which was
    // a third of this function's time at nv = 15.
    m.as_mut_slice().fill(0.0);
    for (i, dof) in model.dofs.iter().enumerate() {
        let f = data.crb[dof.body].mul(&data.cdof[i]);
        let mut j = Some(i);
        while let Some(k) = j {
            let v = data.cdof[k].dot(&f);
            m[(i, k)] = v;
            m[(k, i)] = v;
            j = model.dofs[k].parent;
        }
        m[(i, i)] += dof.armature;
    }
}
