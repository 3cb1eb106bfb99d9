//! Locking joints: the reduced model's dynamics equal the full model's with
//! the locked joints held still.

use piper_oracle::{Data, evaluate, lock::lock_joints, mjcf};
use std::path::Path;

fn push_model() -> piper_oracle::Model {
    mjcf::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/fetch/push.xml"))
        .expect("model")
}

#[test]
fn locked_fetch_equals_the_full_model_with_still_joints() {
    let m = push_model();
    let names = [
        "slide0",
        "slide1",
        "slide2",
        "torso_lift_joint",
        "head_pan_joint",
        "head_tilt_joint",
    ];
    let locked: Vec<usize> = names
        .iter()
        .map(|n| m.joint(&format!("robot0:{n}")).expect("joint"))
        .collect();
    let fx: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/push.json"),
        )
        .expect("fixture"),
    )
    .expect("json");
    let num = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .expect("a")
            .iter()
            .map(|x| x.as_f64().expect("f"))
            .collect()
    };
    for st in fx["states"].as_array().expect("states") {
        let qpos = num(&st["qpos"]);
        let mut qvel = num(&st["qvel"]);
        for &j in &locked {
            qvel[m.joints[j].dof_adr] = 0.0;
        }
        let red = lock_joints(&m, &locked, &qpos).expect("lock");
        assert_eq!(red.model.nv, 15);
        assert_eq!(red.model.nq, 16);
        assert_eq!(red.dof_index, (6..21).collect::<Vec<_>>());
        let (mut d, mut dr) = (Data::new(&m), Data::new(&red.model));
        evaluate(&m, &mut d, &qpos, &qvel).expect("full");
        evaluate(
            &red.model,
            &mut dr,
            &red.qpos_from(&qpos),
            &red.qvel_from(&qvel),
        )
        .expect("reduced");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        for (i, &fi) in red.dof_index.iter().enumerate() {
            for (k, &fk) in red.dof_index.iter().enumerate() {
                assert!(
                    close(dr.mass_matrix[(i, k)], d.mass_matrix[(fi, fk)]),
                    "M[{i},{k}]"
                );
            }
            assert!(close(dr.qfrc_bias[i], d.qfrc_bias[fi]), "bias[{i}]");
            assert!(
                close(dr.qfrc_gravity[i], d.qfrc_gravity[fi]),
                "gravity[{i}]"
            );
            assert!(
                close(dr.qfrc_passive[i], d.qfrc_passive[fi]),
                "passive[{i}]"
            );
        }
        for s in 0..m.sites.len() {
            assert!(
                (dr.site_xpos[s] - d.site_xpos[s]).norm() < 1e-12,
                "site {s}"
            );
        }
    }
}

#[test]
fn locking_after_a_free_joint_of_the_same_body_is_an_error() {
    let m = mjcf::parse(
        "<mujoco><worldbody><body><joint name='a'/><joint name='b' axis='1 0 0'/>\
         <inertial pos='0 0 0' mass='1' diaginertia='1 1 1'/></body></worldbody></mujoco>",
        "two.xml",
    )
    .expect("model");
    let err = lock_joints(&m, &[1], &m.qpos0).expect_err("b after unlocked a");
    assert!(err.to_string().contains("cannot lock joint 'b'"), "{err}");
    let ok = lock_joints(&m, &[0], &[0.3, 0.0]).expect("prefix");
    assert_eq!(ok.model.nv, 1);
}
