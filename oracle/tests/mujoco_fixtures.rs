//! The oracle against MuJoCo 3.11 itself: every MJCF fixture in
//! `tests/fixtures/` (made by `oracle/tools/gen_fixtures.py`) is recomputed and
//! compared entry by entry at 1e-9 relative with a 1e-12 absolute floor (the
//! comparison lives in `common/`, shared with the URDF tests).

mod common;

use common::{Worst, fixture, repo_root, rows, vec};
use piper_oracle::{Data, mjcf};

#[test]
fn branched_tree() {
    common::run("branched.json", common::INERTIA_REL, |p| mjcf::load(p));
}

#[test]
fn ball_free_and_multi_joint_bodies() {
    common::run("ball_free.json", common::INERTIA_REL, |p| mjcf::load(p));
}

#[test]
fn orientations_defaults_frames_includes_geom_inertia() {
    common::run("orient.json", common::INERTIA_REL, |p| mjcf::load(p));
}

#[test]
fn degree_is_the_default_angle_unit() {
    common::run("degree_default.json", 1e-9, |p| mjcf::load(p));
}

#[test]
fn extrinsic_euler_sequence() {
    common::run("euler_extrinsic.json", 1e-9, |p| mjcf::load(p));
}

#[test]
fn inertia_from_geom_true_overrides_inertial() {
    common::run("geom_inertia.json", common::INERTIA_REL, |p| mjcf::load(p));
}

#[test]
fn fetch_arm() {
    common::run("arm.json", 1e-9, |p| mjcf::load(p));
}

#[test]
fn fetch_push_scene() {
    common::run("push.json", 1e-9, |p| mjcf::load(p));
}

/// Our own Fetch MJCF against MuJoCo on Gymnasium-Robotics' original push.xml
/// (`fetch_v4_dynamics.json`, copied from the project's spec).
#[test]
fn fetch_push_matches_gymnasium_robotics_dynamics() {
    let fx = fixture("fetch_v4_dynamics.json");
    let m = mjcf::load(repo_root().join("assets/fetch/push.xml")).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<String> = fx["dof_names"]
        .as_array()
        .expect("dof_names")
        .iter()
        .map(|n| n.as_str().unwrap_or("").to_string())
        .collect();
    assert_eq!(m.dof_names(), names, "dof order");
    let mut d = Data::new(&m);
    let mut w = Worst::default();
    for cfg in fx["configs"].as_array().expect("configs") {
        let (qpos, qvel) = (vec(&cfg["qpos"]), vec(&cfg["qvel"]));
        piper_oracle::evaluate(&m, &mut d, &qpos, &qvel).expect("evaluate");
        let s = cfg["name"].as_str().expect("name");
        let mm = rows(&cfg["M"]);
        assert_eq!(mm.len(), m.nv, "{s} M rows");
        for (i, row) in mm.iter().enumerate() {
            assert_eq!(row.len(), m.nv, "{s} M columns");
            for (j, want) in row.iter().enumerate() {
                w.check(&format!("{s} M[{i},{j}]"), d.mass_matrix[(i, j)], *want);
            }
        }
        w.slice(
            &format!("{s} qfrc_bias"),
            d.qfrc_bias.as_slice(),
            &vec(&cfg["qfrc_bias"]),
        );
        w.slice(
            &format!("{s} gravity"),
            d.qfrc_gravity.as_slice(),
            &vec(&cfg["qfrc_gravity_only"]),
        );
        w.slice(
            &format!("{s} qfrc_passive"),
            d.qfrc_passive.as_slice(),
            &vec(&cfg["qfrc_passive"]),
        );
    }
    w.assert_ok("fetch_v4_dynamics.json");
}
