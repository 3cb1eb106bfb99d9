//! Assembling a [`Model`], shared by the MJCF and URDF front ends: the empty
//! model with its world body, bodies and joints appended in MuJoCo's
//! numbering, MuJoCo's default contact/limit parameters, the principal-inertia
//! validity check, and the final pass ([`finish`]: dof tree, unique names,
//! every dof moves mass).

use crate::error::{OracleError, Result};
use crate::model::{Body, Dof, Joint, Location, Model, Options};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// MuJoCo's default constraint `solref` (time constant, damping ratio).
pub(crate) const SOLREF: [f64; 2] = [0.02, 1.0];
/// MuJoCo's default constraint `solimp`.
pub(crate) const SOLIMP: [f64; 5] = [0.9, 0.95, 0.001, 0.5, 2.0];
/// MuJoCo's default geom friction (sliding, torsional, rolling).
pub(crate) const FRICTION: [f64; 3] = [1.0, 0.005, 0.0001];

/// A model of `source` with only the world body (index 0, named "world",
/// defined at `world_loc`) and default options.
pub(crate) fn new_model(source: Arc<PathBuf>, world_loc: Location) -> Model {
    let mut m = Model {
        source,
        opt: Options::default(),
        bodies: Vec::new(),
        joints: Vec::new(),
        dofs: Vec::new(),
        geoms: Vec::new(),
        sites: Vec::new(),
        meshes: Vec::new(),
        actuators: Vec::new(),
        equalities: Vec::new(),
        excludes: Vec::new(),
        nq: 0,
        nv: 0,
        qpos0: Vec::new(),
        qpos_spring: Vec::new(),
    };
    add_body(
        &mut m,
        Some("world".into()),
        0,
        Vector3::zeros(),
        UnitQuaternion::identity(),
        world_loc,
    );
    m
}

/// Appends a massless, joint-less body under `parent` at pose (`pos`, `quat`)
/// in the parent frame; returns its index. Its joints must be added next
/// (with [`add_joint`]), before any other body.
pub(crate) fn add_body(
    m: &mut Model,
    name: Option<String>,
    parent: usize,
    pos: Vector3<f64>,
    quat: UnitQuaternion<f64>,
    loc: Location,
) -> usize {
    let id = m.bodies.len();
    let root = match (id, parent) {
        (0, _) => 0,
        (_, 0) => id,
        (_, p) => m.bodies[p].root,
    };
    m.bodies.push(Body {
        name,
        parent,
        root,
        pos,
        quat,
        mass: 0.0,
        ipos: Vector3::zeros(),
        inertia: Matrix3::zeros(),
        mocap: false,
        joint_start: m.joints.len(),
        joint_count: 0,
        dof_start: m.nv,
        dof_count: 0,
        dof_chain_end: None,
        loc,
    });
    id
}

/// Appends `joint` to its body (which must be the last body added), with its
/// reference and spring-reference coordinates; sets `qpos_adr` and `dof_adr`,
/// creates its dofs and returns its index.
pub(crate) fn add_joint(
    m: &mut Model,
    mut joint: Joint,
    qpos0: &[f64],
    qpos_spring: &[f64],
) -> usize {
    let jid = m.joints.len();
    let (nq, nv) = (joint.kind.nq(), joint.kind.nv());
    debug_assert_eq!(qpos0.len(), nq);
    debug_assert_eq!(qpos_spring.len(), nq);
    joint.qpos_adr = m.nq;
    joint.dof_adr = m.nv;
    for _ in 0..nv {
        m.dofs.push(Dof {
            body: joint.body,
            joint: jid,
            parent: None,
            armature: joint.armature,
            damping: joint.damping,
            frictionloss: joint.frictionloss,
        });
    }
    m.qpos0.extend_from_slice(qpos0);
    m.qpos_spring.extend_from_slice(qpos_spring);
    m.nq += nq;
    m.nv += nv;
    let b = &mut m.bodies[joint.body];
    b.joint_count += 1;
    b.dof_count += nv;
    m.joints.push(joint);
    jid
}

/// What is wrong with principal moments `d` (None if they can be those of a
/// rigid body: non-negative, and A + B ≥ C for every ordering).
pub(crate) fn principal_problem(d: &Vector3<f64>) -> Option<String> {
    if d.iter().any(|&x| x < 0.0) {
        return Some("inertia must be positive semi-definite".into());
    }
    let tol = 1e-12 * d.max().max(1e-300);
    if d[0] + d[1] < d[2] - tol || d[0] + d[2] < d[1] - tol || d[1] + d[2] < d[0] - tol {
        return Some(format!(
            "principal inertia ({}, {}, {}) violates the triangle inequality A + B >= C",
            d[0], d[1], d[2]
        ));
    }
    None
}

/// Dof tree and `dof_chain_end`, name uniqueness, the mocap check, and the
/// check that every dof moves mass: the last step of every front end.
pub(crate) fn finish(mut m: Model) -> Result<Model> {
    for b in 1..m.bodies.len() {
        let parent = m.bodies[b].parent;
        let mut prev = m.bodies[parent].dof_chain_end;
        let body = &m.bodies[b];
        for d in body.dof_start..body.dof_start + body.dof_count {
            m.dofs[d].parent = prev;
            prev = Some(d);
        }
        m.bodies[b].dof_chain_end = prev;
    }
    unique(m.bodies.iter().map(|b| (&b.name, &b.loc)), "body")?;
    unique(m.joints.iter().map(|j| (&j.name, &j.loc)), "joint")?;
    unique(m.geoms.iter().map(|g| (&g.name, &g.loc)), "geom")?;
    if let Some(b) = m.bodies.iter().find(|b| b.mocap && b.joint_count > 0) {
        return Err(OracleError::Element {
            loc: b.loc.clone(),
            element: "body".into(),
            message: "a mocap body cannot have joints".into(),
        });
    }
    // Every dof must carry inertia: M(q0) must have a positive diagonal.
    let mut data = crate::Data::new(&m);
    let q0 = m.qpos0.clone();
    crate::kinematics::forward(&m, &mut data, &q0)?;
    crate::crba::mass_matrix(&m, &mut data);
    for (i, dof) in m.dofs.iter().enumerate() {
        if data.mass_matrix[(i, i)] < 1e-15 {
            let j = &m.joints[dof.joint];
            return Err(OracleError::Model {
                path: m.source.as_ref().clone(),
                message: format!(
                    "joint '{}' ({}) moves no mass: the bodies it moves are massless \
                     and it has no armature",
                    j.name.as_deref().unwrap_or("?"),
                    j.loc
                ),
            });
        }
    }
    Ok(m)
}

fn unique<'a>(
    items: impl Iterator<Item = (&'a Option<String>, &'a Location)>,
    kind: &str,
) -> Result<()> {
    let mut seen: HashMap<&str, &Location> = HashMap::new();
    for (name, loc) in items {
        if let Some(n) = name
            && let Some(first) = seen.insert(n, loc)
        {
            return Err(OracleError::Element {
                loc: loc.clone(),
                element: kind.into(),
                message: format!("repeated {kind} name '{n}' (first at {first})"),
            });
        }
    }
    Ok(())
}
