//! Comparison of the oracle with MuJoCo fixtures, shared by the test files:
//! loading fixtures, entry-by-entry comparison at 1e-9 relative with a 1e-12
//! absolute floor (worst error overall and per quantity), the compiled-model
//! and per-state checks, and [`run`], which does both for one fixture.

use nalgebra::{Matrix3, Matrix3xX, Quaternion, UnitQuaternion, Vector3};
use piper_oracle::{Data, Model, crba, energy, jacobian, kinematics, passive, rnea};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Relative tolerance of every comparison.
pub const REL: f64 = 1e-9;
/// Absolute floor of the tolerance.
pub const ABS: f64 = 1e-12;

/// The workspace root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The fixture `tests/fixtures/<name>`.
pub fn fixture(name: &str) -> Value {
    let p = repo_root().join("oracle/tests/fixtures").join(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).expect("fixture is JSON")
}

/// A JSON array of numbers.
pub fn vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// A JSON array of arrays of numbers.
pub fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("array").iter().map(vec).collect()
}

/// Worst error of a comparison, scaled so that 1.0 means "at the tolerance",
/// overall and per quantity.
#[derive(Default)]
pub struct Worst {
    /// Worst error / tolerance.
    pub ratio: f64,
    /// Worst absolute error.
    pub abs: f64,
    /// The entry with the worst ratio.
    pub what: String,
    /// Per quantity ([`quantity`] of the entry): worst absolute error and worst ratio.
    pub per: BTreeMap<String, (f64, f64)>,
}

/// The quantity an entry belongs to: its description without state, body,
/// site and dof indices, names and `[..]` subscripts ("state 3 site 0 jacp row
/// 1[2]" → "site jacp row").
pub fn quantity(what: &str) -> String {
    let mut plain = String::new();
    let mut rest = what;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("Some(\"") {
            rest = r.find("\")").map_or("", |e| &r[e + 2..]);
        } else if let Some(r) = rest.strip_prefix('[') {
            rest = r.find(']').map_or("", |e| &r[e + 1..]);
        } else {
            let mut chars = rest.chars();
            if let Some(c) = chars.next() {
                plain.push(c);
            }
            rest = chars.as_str();
        }
    }
    plain
        .split_whitespace()
        .filter(|t| *t != "state" && *t != "None" && !t.chars().all(|c| c.is_ascii_digit()))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Worst {
    /// Compares one entry.
    pub fn check(&mut self, what: &str, got: f64, want: f64) {
        let err = (got - want).abs();
        let ratio = err / (REL * want.abs()).max(ABS);
        let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
        if err > self.abs {
            self.abs = err;
        }
        if ratio > self.ratio {
            self.ratio = ratio;
            self.what = format!("{what}: got {got:e}, MuJoCo {want:e}");
        }
        let q = self.per.entry(quantity(what)).or_insert((0.0, 0.0));
        q.0 = q.0.max(err);
        q.1 = q.1.max(ratio);
    }

    /// Compares two slices entry by entry.
    pub fn slice(&mut self, what: &str, got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{what}: length");
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            self.check(&format!("{what}[{i}]"), *g, *w);
        }
    }

    /// Passes if the worst error is within the tolerance.
    pub fn assert_ok(&self, model: &str) {
        self.assert_within(model, 1.0);
    }

    /// Passes if the worst error is within `factor` times the 1e-9 tolerance.
    pub fn assert_within(&self, model: &str, factor: f64) {
        println!(
            "{model}: max abs error {:.3e}, worst error / (1e-9 rel, 1e-12 abs) {:.3e} ({})",
            self.abs, self.ratio, self.what
        );
        for (q, (abs, ratio)) in &self.per {
            println!("    {q:<24} max abs error {abs:.3e}, worst / tolerance {ratio:.3e}");
        }
        assert!(self.ratio <= factor, "{model}: {}", self.what);
    }
}

/// A MuJoCo quaternion (w, x, y, z).
pub fn quat(v: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]))
}

/// Row-major rotation matrix of `q`.
pub fn mat(q: &UnitQuaternion<f64>) -> Vec<f64> {
    q.to_rotation_matrix()
        .into_inner()
        .transpose()
        .as_slice()
        .to_vec()
}

/// Compiled model: tree, names, frames, inertias, joints, sites.
pub fn check_compiled(m: &Model, fx: &Value, w: &mut Worst, inertia_worst: &mut Worst) {
    let c = &fx["compiled"];
    assert_eq!(
        m.bodies.len(),
        fx["nbody"].as_u64().expect("nbody") as usize,
        "nbody"
    );
    assert_eq!(m.nq, fx["nq"].as_u64().expect("nq") as usize, "nq");
    assert_eq!(m.nv, fx["nv"].as_u64().expect("nv") as usize, "nv");
    let names = |key: &str| -> Vec<Option<String>> {
        fx[key]
            .as_array()
            .expect("names")
            .iter()
            .map(|n| n.as_str().map(str::to_string))
            .collect()
    };
    let ours: Vec<Option<String>> = m.bodies.iter().map(|b| b.name.clone()).collect();
    assert_eq!(ours, names("body_names"), "body_names");
    let ours: Vec<Option<String>> = m.joints.iter().map(|j| j.name.clone()).collect();
    assert_eq!(ours, names("joint_names"), "joint_names");
    let parents: Vec<usize> = vec(&c["body_parent"]).iter().map(|&p| p as usize).collect();
    let ours: Vec<usize> = m.bodies.iter().map(|b| b.parent).collect();
    assert_eq!(ours, parents, "body_parent");
    let (bpos, bquat) = (rows(&c["body_pos"]), rows(&c["body_quat"]));
    let (mass, ipos) = (vec(&c["body_mass"]), rows(&c["body_ipos"]));
    let (iquat, inertia) = (rows(&c["body_iquat"]), rows(&c["body_inertia"]));
    for (i, b) in m.bodies.iter().enumerate().skip(1) {
        let name = format!("body {i} {:?}", b.name);
        w.check(&format!("{name} mass"), b.mass, mass[i]);
        if b.mass == 0.0 {
            continue; // MuJoCo's frame of a massless body is arbitrary.
        }
        let free =
            b.joint_count == 1 && m.joints[b.joint_start].kind == piper_oracle::JointKind::Free;
        if !free {
            w.slice(&format!("{name} pos"), b.pos.as_slice(), &bpos[i]);
            w.slice(
                &format!("{name} quat"),
                &mat(&b.quat),
                &mat(&quat(&bquat[i])),
            );
        }
        w.slice(&format!("{name} ipos"), b.ipos.as_slice(), &ipos[i]);
        let full = mujoco_inertia(&iquat[i], &inertia[i]);
        let scale = full.diagonal().max().max(ABS);
        for (k, (g, want)) in b.inertia.iter().zip(full.iter()).enumerate() {
            // Error relative to the tensor's largest moment, in units of INERTIA_REL.
            let ratio = (g - want).abs() / scale / INERTIA_REL;
            if ratio > inertia_worst.ratio {
                inertia_worst.ratio = ratio;
                inertia_worst.abs = (g - want).abs();
                inertia_worst.what = format!("{name} inertia[{k}]: got {g:e}, MuJoCo {want:e}");
            }
        }
    }
    let (jpos, jaxis) = (rows(&c["jnt_pos"]), rows(&c["jnt_axis"]));
    for (j, jnt) in m.joints.iter().enumerate() {
        let name = format!("joint {j} {:?}", jnt.name);
        assert_eq!(
            jnt.kind.name(),
            c["jnt_type"][j].as_str().expect("type"),
            "{name} type"
        );
        if jnt.kind != piper_oracle::JointKind::Free {
            w.slice(&format!("{name} pos"), jnt.pos.as_slice(), &jpos[j]);
        }
        if matches!(
            jnt.kind,
            piper_oracle::JointKind::Hinge | piper_oracle::JointKind::Slide
        ) {
            w.slice(&format!("{name} axis"), jnt.axis.as_slice(), &jaxis[j]);
        }
        assert_eq!(
            jnt.limited,
            c["jnt_limited"][j].as_bool().expect("limited"),
            "{name} limited"
        );
        if jnt.limited {
            w.slice(
                &format!("{name} range"),
                &jnt.range,
                &vec(&c["jnt_range"][j]),
            );
        }
        w.check(
            &format!("{name} stiffness"),
            jnt.stiffness,
            c["jnt_stiffness"][j].as_f64().expect("k"),
        );
    }
    w.slice("qpos0", &m.qpos0, &vec(&c["qpos0"]));
    w.slice("qpos_spring", &m.qpos_spring, &vec(&c["qpos_spring"]));
    let arm: Vec<f64> = m.dofs.iter().map(|d| d.armature).collect();
    let damp: Vec<f64> = m.dofs.iter().map(|d| d.damping).collect();
    w.slice("dof_armature", &arm, &vec(&c["dof_armature"]));
    w.slice("dof_damping", &damp, &vec(&c["dof_damping"]));
    let friction: Vec<f64> = m.dofs.iter().map(|d| d.frictionloss).collect();
    w.slice("dof_frictionloss", &friction, &vec(&c["dof_frictionloss"]));
    let (spos, squat) = (rows(&c["site_pos"]), rows(&c["site_quat"]));
    for (s, site) in m.sites.iter().enumerate() {
        assert_eq!(
            site.body,
            c["site_body"][s].as_u64().expect("site_body") as usize,
            "site {s} body"
        );
        w.slice(&format!("site {s} pos"), site.pos.as_slice(), &spos[s]);
        w.slice(
            &format!("site {s} quat"),
            &mat(&site.quat),
            &mat(&quat(&squat[s])),
        );
    }
    w.slice("opt gravity", m.opt.gravity.as_slice(), &vec(&c["gravity"]));
    w.check(
        "opt timestep",
        m.opt.timestep,
        c["timestep"].as_f64().expect("timestep"),
    );
}

/// Every state: frames, M, bias, gravity, passive, Jacobians, energy, applyFT.
pub fn check_states(m: &Model, fx: &Value, w: &mut Worst, frames: bool) {
    let mut d = Data::new(m);
    let nv = m.nv;
    for (k, st) in fx["states"].as_array().expect("states").iter().enumerate() {
        let (qpos, qvel) = (vec(&st["qpos"]), vec(&st["qvel"]));
        kinematics::forward(m, &mut d, &qpos).expect("forward");
        crba::mass_matrix(m, &mut d);
        rnea::bias(m, &mut d, &qvel).expect("bias");
        rnea::gravity(m, &mut d);
        passive::passive(m, &mut d, &qpos, &qvel).expect("passive");
        let s = format!("state {k}");
        let mm = rows(&st["M"]);
        assert_eq!(mm.len(), nv, "{s} M rows");
        for (i, row) in mm.iter().enumerate() {
            assert_eq!(row.len(), nv, "{s} M columns");
            for (j, want) in row.iter().enumerate() {
                w.check(&format!("{s} M[{i},{j}]"), d.mass_matrix[(i, j)], *want);
            }
        }
        w.slice(
            &format!("{s} qfrc_bias"),
            d.qfrc_bias.as_slice(),
            &vec(&st["qfrc_bias"]),
        );
        w.slice(
            &format!("{s} gravity"),
            d.qfrc_gravity.as_slice(),
            &vec(&st["gravity"]),
        );
        w.slice(
            &format!("{s} qfrc_passive"),
            d.qfrc_passive.as_slice(),
            &vec(&st["qfrc_passive"]),
        );
        w.slice(
            &format!("{s} qfrc_spring"),
            d.qfrc_spring.as_slice(),
            &vec(&st["qfrc_spring"]),
        );
        w.slice(
            &format!("{s} qfrc_damper"),
            d.qfrc_damper.as_slice(),
            &vec(&st["qfrc_damper"]),
        );
        let e = vec(&st["energy"]);
        w.check(
            &format!("{s} potential"),
            energy::potential(m, &d, &qpos).expect("pe"),
            e[0],
        );
        w.check(
            &format!("{s} kinetic"),
            energy::kinetic(m, &d, &qvel).expect("ke"),
            e[1],
        );
        let ap = &st["applied"];
        let body = ap["body"].as_u64().expect("body") as usize;
        let v3 = |key: &str| Vector3::from_column_slice(&vec(&ap[key]));
        let mut qfrc = vec![0.0; nv];
        jacobian::apply_force(
            m,
            &d,
            body,
            &v3("point"),
            &v3("force"),
            &v3("torque"),
            &mut qfrc,
        )
        .expect("apply_force");
        w.slice(&format!("{s} applyFT"), &qfrc, &vec(&ap["qfrc"]));
        if !frames {
            continue;
        }
        let (xpos, xquat, xipos) = (rows(&st["xpos"]), rows(&st["xquat"]), rows(&st["xipos"]));
        for b in 1..m.bodies.len() {
            w.slice(&format!("{s} xpos[{b}]"), d.xpos[b].as_slice(), &xpos[b]);
            w.slice(
                &format!("{s} xmat[{b}]"),
                &mat(&d.xquat[b]),
                &mat(&quat(&xquat[b])),
            );
            if m.bodies[b].mass > 0.0 {
                w.slice(&format!("{s} xipos[{b}]"), d.xipos[b].as_slice(), &xipos[b]);
            }
        }
        let (sxpos, sxmat) = (rows(&st["site_xpos"]), rows(&st["site_xmat"]));
        let mut jp = Matrix3xX::zeros(nv);
        let mut jr = Matrix3xX::zeros(nv);
        for site in 0..m.sites.len() {
            w.slice(
                &format!("{s} site_xpos[{site}]"),
                d.site_xpos[site].as_slice(),
                &sxpos[site],
            );
            w.slice(
                &format!("{s} site_xmat[{site}]"),
                d.site_xmat[site].transpose().as_slice(),
                &sxmat[site],
            );
            jacobian::site(m, &d, site, &mut jp, &mut jr).expect("jacobian");
            let (wp, wr) = (rows(&st["site_jacp"][site]), rows(&st["site_jacr"][site]));
            for r in 0..3 {
                let gp: Vec<f64> = (0..nv).map(|c| jp[(r, c)]).collect();
                let gr: Vec<f64> = (0..nv).map(|c| jr[(r, c)]).collect();
                w.slice(&format!("{s} site {site} jacp row {r}"), &gp, &wp[r]);
                w.slice(&format!("{s} site {site} jacr row {r}"), &gr, &wr[r]);
            }
        }
    }
}

/// MuJoCo's compiled inertia tensor `R(iquat) diag(I) R(iquat)ᵀ`.
pub fn mujoco_inertia(iquat: &[f64], diag: &[f64]) -> Matrix3<f64> {
    let r = quat(iquat).to_rotation_matrix().into_inner();
    r * Matrix3::from_diagonal(&Vector3::from_column_slice(diag)) * r.transpose()
}

/// Compares the model that `load` reads from the fixture's model file with
/// the fixture: the compiled model, then every state.
///
/// MuJoCo's compiler diagonalises `fullinertia` and multi-geom inertias with a
/// Jacobi iteration that stops early, so the tensor it stores differs from the
/// exact one by up to ~4e-7 of the tensor's scale (measured by the fixture
/// generator). Models with such bodies pass `inertia_tol` = [`INERTIA_REL`];
/// the others (diagonal inertias, single geoms: the Fetch models) 1e-9. The
/// states are then computed with MuJoCo's compiled inertias substituted, which
/// isolates the algorithms, at 1e-9; for models with exact inertias the
/// substitution changes nothing.
pub fn run(
    fixture_name: &str,
    inertia_tol: f64,
    load: impl Fn(&Path) -> piper_oracle::Result<Model>,
) {
    let fx = fixture(fixture_name);
    let path = repo_root().join(fx["model"].as_str().expect("model path"));
    let mut m = load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut w = Worst::default();
    let mut inertia = Worst::default();
    check_compiled(&m, &fx, &mut w, &mut inertia);
    w.assert_ok(&format!("{fixture_name} compiled model"));
    let ratio = inertia.ratio * INERTIA_REL / inertia_tol;
    println!(
        "{fixture_name} inertia tensors: worst error {:.3e} of the largest moment, tolerance {inertia_tol:e} ({})",
        inertia.ratio * INERTIA_REL,
        inertia.what
    );
    assert!(ratio <= 1.0, "{fixture_name}: {}", inertia.what);
    let c = &fx["compiled"];
    let (ipos, iquat, diag) = (
        rows(&c["body_ipos"]),
        rows(&c["body_iquat"]),
        rows(&c["body_inertia"]),
    );
    for (i, b) in m.bodies.iter_mut().enumerate().skip(1) {
        if b.mass > 0.0 {
            b.ipos = Vector3::from_column_slice(&ipos[i]);
            b.inertia = mujoco_inertia(&iquat[i], &diag[i]);
        }
    }
    let mut states = Worst::default();
    check_states(&m, &fx, &mut states, true);
    states.assert_ok(&format!("{fixture_name} states"));
}

/// Tolerance of comparisons that involve MuJoCo's diagonalised inertias.
pub const INERTIA_REL: f64 = 1e-6;
