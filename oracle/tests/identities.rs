//! Properties the algorithms must satisfy whatever the model: Ṁq̇ and the
//! Jacobians against central finite differences, the skew-symmetry of Ṁ − 2C,
//! and input checking.

use nalgebra::{DVector, Matrix3xX};
use piper_oracle::{
    Data, Model, OracleError, configuration, crba, jacobian, kinematics, mjcf, rnea,
};
use serde_json::Value;
use std::path::Path;

fn load(rel: &str) -> Model {
    mjcf::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The random states of a fixture (states 1..): (qpos, qvel).
fn states(fixture: &str) -> Vec<(Vec<f64>, Vec<f64>)> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(fixture);
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(p).expect("fixture")).expect("json");
    let num = |x: &Value| -> Vec<f64> {
        x.as_array()
            .expect("array")
            .iter()
            .map(|y| y.as_f64().expect("f64"))
            .collect()
    };
    v["states"].as_array().expect("states")[1..]
        .iter()
        .map(|s| (num(&s["qpos"]), num(&s["qvel"])))
        .collect()
}

const MODELS: [(&str, &str); 4] = [
    ("oracle/tests/models/branched.xml", "branched.json"),
    ("oracle/tests/models/ball_free.xml", "ball_free.json"),
    ("oracle/tests/models/orient.xml", "orient.json"),
    ("assets/fetch/push.xml", "push.json"),
];

/// M(q) q̇ at `q` displaced by `s·q̇`.
fn m_times_qvel(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], s: f64) -> DVector<f64> {
    let mut q2 = q.to_vec();
    configuration::integrate(m, &mut q2, qd, s).expect("integrate");
    kinematics::forward(m, d, &q2).expect("forward");
    crba::mass_matrix(m, d);
    &d.mass_matrix * DVector::from_column_slice(qd)
}

#[test]
fn mdot_qvel_matches_finite_differences() {
    for (model, fx) in MODELS {
        let m = load(model);
        let mut d = Data::new(&m);
        for (q, qd) in states(fx) {
            let h = 1e-6;
            let fd = (m_times_qvel(&m, &mut d, &q, &qd, h) - m_times_qvel(&m, &mut d, &q, &qd, -h))
                / (2.0 * h);
            kinematics::forward(&m, &mut d, &q).expect("forward");
            rnea::mdot_qvel(&m, &mut d, &qd).expect("mdot");
            let err = (&d.mdot_qvel - &fd).amax();
            let scale = fd.amax().max(1.0);
            assert!(
                err <= 1e-6 * scale,
                "{model}: |Ṁq̇ − FD| = {err:e} (scale {scale:e})"
            );
        }
    }
}

#[test]
fn mdot_minus_two_c_is_skew() {
    // q̇ᵀ(Ṁ − 2C)q̇ = 0 with C q̇ = bias − gravity.
    for (model, fx) in MODELS {
        let m = load(model);
        let mut d = Data::new(&m);
        for (q, qd) in states(fx) {
            kinematics::forward(&m, &mut d, &q).expect("forward");
            rnea::bias(&m, &mut d, &qd).expect("bias");
            rnea::gravity(&m, &mut d);
            rnea::mdot_qvel(&m, &mut d, &qd).expect("mdot");
            let v = DVector::from_column_slice(&qd);
            let c = &d.qfrc_bias - &d.qfrc_gravity;
            let lhs = v.dot(&d.mdot_qvel);
            let rhs = 2.0 * v.dot(&c);
            assert!(
                (lhs - rhs).abs() <= 1e-9 * lhs.abs().max(1.0),
                "{model}: {lhs} vs {rhs}"
            );
        }
    }
}

#[test]
fn site_jacobians_match_finite_differences() {
    for (model, fx) in MODELS {
        let m = load(model);
        let mut d = Data::new(&m);
        let (mut jp, mut jr) = (Matrix3xX::zeros(m.nv), Matrix3xX::zeros(m.nv));
        for (q, qd) in states(fx) {
            let h = 1e-6;
            let pos = |s: f64, d: &mut Data| {
                let mut q2 = q.clone();
                configuration::integrate(&m, &mut q2, &qd, s).expect("integrate");
                kinematics::forward(&m, d, &q2).expect("forward");
                d.site_xpos.clone()
            };
            let (plus, minus) = (pos(h, &mut d), pos(-h, &mut d));
            kinematics::forward(&m, &mut d, &q).expect("forward");
            for s in 0..m.sites.len() {
                jacobian::site(&m, &d, s, &mut jp, &mut jr).expect("jacobian");
                let v = &jp * DVector::from_column_slice(&qd);
                let fd = (plus[s] - minus[s]) / (2.0 * h);
                assert!(
                    (v - fd).amax() <= 1e-6 * fd.amax().max(1.0),
                    "{model} site {s}"
                );
            }
        }
    }
}

#[test]
fn wrong_dimensions_and_non_finite_inputs_are_errors() {
    let m = load("assets/fetch/arm.xml");
    let mut d = Data::new(&m);
    let err = kinematics::forward(&m, &mut d, &[0.0; 3]).expect_err("short qpos");
    assert!(
        matches!(
            err,
            OracleError::Dimension {
                field: "qpos",
                expected: 9,
                got: 3
            }
        ),
        "{err}"
    );
    let mut q = m.qpos0.clone();
    q[4] = f64::NAN;
    let err = kinematics::forward(&m, &mut d, &q).expect_err("NaN qpos");
    assert_eq!(err.to_string(), "qpos[4] is not finite (NaN)");
    kinematics::forward(&m, &mut d, &m.qpos0).expect("forward");
    let err = rnea::bias(&m, &mut d, &[0.0; 10]).expect_err("long qvel");
    assert!(
        matches!(
            err,
            OracleError::Dimension {
                field: "qvel",
                expected: 9,
                got: 10
            }
        ),
        "{err}"
    );
    let err = piper_oracle::evaluate(&m, &mut d, &m.qpos0, &[f64::INFINITY; 9]).expect_err("inf");
    assert_eq!(err.to_string(), "qvel[0] is not finite (inf)");
}

#[test]
fn point_bias_acceleration_matches_finite_differences_of_jacobian_times_qvel() {
    // d/dt (J(q) q̇) at fixed q̇ = J̇ q̇: central difference along q̇.
    for (model, fx) in MODELS {
        let m = load(model);
        let mut d = Data::new(&m);
        let (mut jp, mut jr) = (Matrix3xX::zeros(m.nv), Matrix3xX::zeros(m.nv));
        for (q, qd) in states(fx) {
            let h = 1e-6;
            let v = DVector::from_column_slice(&qd);
            for s in 0..m.sites.len() {
                let body = m.sites[s].body;
                let mut vel_at = |step: f64, d: &mut Data| {
                    let mut q2 = q.clone();
                    configuration::integrate(&m, &mut q2, &qd, step).expect("integrate");
                    kinematics::forward(&m, d, &q2).expect("forward");
                    jacobian::site(&m, d, s, &mut jp, &mut jr).expect("jacobian");
                    (&jp * &v, &jr * &v)
                };
                let (lp, ap) = vel_at(h, &mut d);
                let (lm, am) = vel_at(-h, &mut d);
                kinematics::forward(&m, &mut d, &q).expect("forward");
                rnea::bias(&m, &mut d, &qd).expect("bias");
                let p = d.site_xpos[s];
                let (lin, ang) =
                    jacobian::point_bias_acceleration(&m, &d, body, &p, &qd).expect("acc");
                let (fl, fa) = ((lp - lm) / (2.0 * h), (ap - am) / (2.0 * h));
                let scale = fl.amax().max(fa.amax()).max(1.0);
                assert!(
                    (lin - fl).amax() <= 1e-6 * scale,
                    "{model} site {s} linear: {lin:?} vs {fl:?}"
                );
                assert!(
                    (ang - fa).amax() <= 1e-6 * scale,
                    "{model} site {s} angular"
                );
            }
        }
    }
}
