//! Wall time of one physics step of the FetchPush scene (locked Fetch arm,
//! table, block; fingers pressing on the table at the reset pose) for 1 and
//! 4 rapier substeps, plus `set_state` (the reset) and one oracle
//! `evaluate` for comparison.
//!
//! `cargo run --release -p piper-actor --example scene_step [steps]`

use piper_actor::env::scene::{Scene, SceneOptions};
use piper_oracle::model::JointKind;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = match std::env::args().nth(1) {
        Some(s) => s.parse()?,
        None => 20_000,
    };
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let full = piper_oracle::mjcf::load(root.join("assets/fetch/push.xml"))?;
    let text = std::fs::read_to_string(root.join("assets/fetch/push_states.json"))?;
    let json: serde_json::Value = serde_json::from_str(&text)?;
    let read = |k: &str| -> Option<Vec<f64>> {
        json["states"][0][k]
            .as_array()?
            .iter()
            .map(|x| x.as_f64())
            .collect()
    };
    let (qpos, qvel) = (read("qpos").ok_or("qpos")?, read("qvel").ok_or("qvel")?);
    let names = piper_actor::env::fetch::LOCKED_JOINTS;
    let ids = names
        .iter()
        .map(|n| full.joint(n).ok_or(format!("no joint {n}")))
        .collect::<Result<Vec<_>, _>>()?;
    let locked = piper_oracle::lock::lock_joints(&full, &ids, &qpos)?;
    let model = &locked.model;
    let (q0, v0) = (locked.qpos_from(&qpos), locked.qvel_from(&qvel));
    let nr = model
        .joints
        .iter()
        .filter(|j| matches!(j.kind, JointKind::Hinge | JointKind::Slide))
        .count();
    let mut data = piper_oracle::Data::new(model);
    piper_oracle::evaluate(model, &mut data, &q0, &v0)?;
    let tau: Vec<f64> = (0..nr)
        .map(|i| data.qfrc_bias[i] - data.qfrc_spring[i])
        .collect();
    let t = Instant::now();
    let reps = 10_000;
    for _ in 0..reps {
        piper_oracle::evaluate(model, &mut data, &q0, &v0)?;
    }
    println!(
        "oracle evaluate: {:.2} µs",
        t.elapsed().as_secs_f64() * 1e6 / reps as f64
    );
    // "held": the reset pose held by gravity compensation (fingers resting on
    // the table); "sagging": half the compensation, so the arm leans on the
    // table through the fingers (several contact points every step).
    let half: Vec<f64> = tau.iter().map(|x| 0.5 * x).collect();
    for substeps in [1, 4] {
        let opts = SceneOptions {
            substeps,
            ..SceneOptions::default()
        };
        let mut scene = Scene::build(model, &opts)?;
        let t = Instant::now();
        for _ in 0..1000 {
            scene.set_state(&q0, &v0)?;
        }
        let reset = t.elapsed().as_secs_f64() * 1e6 / 1000.0;
        for (name, torques) in [("held", &tau), ("sagging", &half)] {
            // Episodes of 1000 steps (2 s), as an environment would run them.
            let mut total = 0.0;
            let mut contacts = 0;
            let mut done = 0;
            while done < steps {
                scene.set_state(&q0, &v0)?;
                scene.apply_joint_torques(torques)?;
                let n = (steps - done).min(1000);
                let t = Instant::now();
                for _ in 0..n {
                    scene.step();
                    contacts += scene.contacts().robot.len();
                }
                total += t.elapsed().as_secs_f64();
                done += n;
            }
            println!(
                "substeps {substeps}, {name}: step {:.2} µs ({:.0} µs per 20-step env step), \
                 {:.1} robot contacts/step",
                total * 1e6 / steps as f64,
                total * 1e6 * 20.0 / steps as f64,
                contacts as f64 / steps as f64
            );
        }
        println!("substeps {substeps}: set_state {reset:.2} µs");
    }
    Ok(())
}
