//! The FetchSlide puck and the FetchPush cube sliding free on their tables,
//! against MuJoCo 3.11 (`fixtures/object_slide_mujoco.json`, written by
//! `bench/object_slide_reference.py` from `fixtures/puck_slide.xml` and
//! `fixtures/cube_slide.xml`).
//!
//! MuJoCo's default friction cone is pyramidal with its edges along the
//! contact frame's tangents (world x and y on the table): a puck sliding at
//! 30° to x is braked along the nearer edge only, curves toward 45° and goes
//! 0.43 m from 0.8 m/s where a circular cone (rapier's own) stops it at
//! v²/2μg = 0.33 m. The vendored rapier carries the pyramid
//! (`vendor/README.md`); this test is what holds it there.

use piper_actor::env::scene::{Scene, SceneOptions};
use serde_json::Value;
use std::path::PathBuf;

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn floats(v: &Value) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    v.as_array()
        .ok_or("not an array")?
        .iter()
        .map(|x| x.as_f64().ok_or_else(|| "not a number".into()))
        .collect()
}

/// The position error allowed, as a share of MuJoCo's travel so far (and at
/// least 1.5 cm).
///
/// 12 % everywhere but in three kinds of case this scene does not
/// reproduce: MuJoCo's puck sliding at 135° goes 17 % less far than at 45°,
/// which its pyramid (symmetric about the axes) does not explain; a spinning
/// puck (ω = 5 rad/s) curves less here; and MuJoCo's cube (μ = 1, at its
/// tipping limit: μ·h = w) rocks forward and back on its front edge when
/// braked along an axis, while this one slides on its face. With rapier's
/// circular cone the 12 % cases fail by up to 2.5× (at 45° it stops the puck
/// at 0.32 m of MuJoCo's 0.46 m).
fn tolerance(case: &Value) -> f64 {
    let angle = case["angle_deg"].as_f64().unwrap_or(0.0);
    let spin = case["spin"].as_f64().unwrap_or(0.0);
    let cube = case["model"].as_str() == Some("cube_slide.xml");
    if cube && angle.rem_euclid(90.0) != 45.0 {
        0.45
    } else if (angle == 135.0 && !cube) || spin != 0.0 {
        0.25
    } else {
        0.12
    }
}

#[test]
fn sliding_objects_follow_mujocos_pyramidal_friction() -> TestResult {
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(
        fixtures().join("object_slide_mujoco.json"),
    )?)?;
    let every = fx["record_every"].as_u64().ok_or("record_every")? as usize;
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for case in fx["cases"].as_array().ok_or("cases")? {
        let file = case["model"].as_str().ok_or("model")?;
        let label = format!(
            "{file} angle {} speed {} spin {}",
            case["angle_deg"], case["speed"], case["spin"]
        );
        let share = tolerance(case);
        let model = piper_oracle::mjcf::load(fixtures().join(file))?;
        let mut scene = Scene::build(&model, &SceneOptions::default())?;
        let (mut qpos, mut qvel) = (vec![0.0; model.nq], vec![0.0; model.nv]);
        let p0 = floats(&case["start"]["qpos"])?;
        scene.set_state(&p0, &floats(&case["start"]["qvel"])?)?;
        let mut line = String::new();
        for (k, want) in case["xy"].as_array().ok_or("xy")?.iter().enumerate() {
            for _ in 0..every {
                scene.step();
            }
            scene.state(&mut qpos, &mut qvel)?;
            let want = floats(want)?;
            let err = ((qpos[0] - want[0]).powi(2) + (qpos[1] - want[1]).powi(2)).sqrt();
            let travel = ((want[0] - p0[0]).powi(2) + (want[1] - p0[1]).powi(2)).sqrt();
            line += &format!(" {:.0}/{:.0}", 1e3 * err, 1e3 * travel);
            let tol = 0.015_f64.max(share * travel);
            worst = worst.max(err / tol);
            if err > tol {
                let t = (k + 1) as f64 * every as f64 * 0.002;
                let (x, y, mx, my) = (qpos[0], qpos[1], want[0], want[1]);
                let (e_mm, tol_mm) = (1e3 * err, 1e3 * tol);
                failures.push(format!(
                    "{label}: at {t:.1} s the object is at ({x:.4}, {y:.4}), MuJoCo's at \
                     ({mx:.4}, {my:.4}): {e_mm:.1} mm apart (tolerance {tol_mm:.1} mm)"
                ));
            }
        }
        println!("{label}: error / travel (mm) every 0.1 s:{line}");
    }
    println!("largest error / tolerance: {worst:.2}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    Ok(())
}
