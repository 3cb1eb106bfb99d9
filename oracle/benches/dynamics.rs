//! FK + CRBA + RNEA per call on the Fetch arm (7 arm joints + 2 fingers, nv = 9)
//! and on the full FetchPush scene (nv = 21), cycling over MuJoCo-fixture states.
//!
//! `cargo bench -p piper-oracle --bench dynamics`; compare with
//! `python3 bench/mujoco_dynamics.py` in the same session.

use criterion::{Criterion, criterion_group, criterion_main};
use piper_oracle::{Data, Model, crba, kinematics, mjcf, rnea};
use std::hint::black_box;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn states(fixture: &str) -> Vec<(Vec<f64>, Vec<f64>)> {
    let p = root().join("oracle/tests/fixtures").join(fixture);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p).expect("fixture")).expect("json");
    let num = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .expect("array")
            .iter()
            .map(|y| y.as_f64().expect("number"))
            .collect()
    };
    v["states"]
        .as_array()
        .expect("states")
        .iter()
        .map(|s| (num(&s["qpos"]), num(&s["qvel"])))
        .collect()
}

fn bench_model(c: &mut Criterion, name: &str, model: &str, fixture: &str) {
    let m: Model = mjcf::load(root().join(model)).expect("model");
    let mut d = Data::new(&m);
    let st = states(fixture);
    let mut g = c.benchmark_group(name);
    let mut i = 0;
    g.bench_function("fk+crba+rnea", |b| {
        b.iter(|| {
            let (q, qd) = &st[i % st.len()];
            i += 1;
            kinematics::forward(&m, &mut d, black_box(q)).expect("forward");
            crba::mass_matrix(&m, &mut d);
            rnea::bias(&m, &mut d, black_box(qd)).expect("bias");
            black_box(d.qfrc_bias[0] + d.mass_matrix[(0, 0)])
        })
    });
    g.bench_function("fk", |b| {
        b.iter(|| {
            let (q, _) = &st[i % st.len()];
            i += 1;
            kinematics::forward(&m, &mut d, black_box(q)).expect("forward");
            black_box(d.xpos[1].x)
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            crba::mass_matrix(&m, &mut d);
            black_box(d.mass_matrix[(0, 0)])
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let (_, qd) = &st[i % st.len()];
            i += 1;
            rnea::bias(&m, &mut d, black_box(qd)).expect("bias");
            black_box(d.qfrc_bias[0])
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_model(c, "fetch_arm_nv9", "assets/fetch/arm.xml", "arm.json");
    bench_model(c, "fetch_push_nv21", "assets/fetch/push.xml", "push.json");
}

criterion_group!(dynamics, benches);
criterion_main!(dynamics);
