//! The Cartesian controller against Gymnasium-Robotics' mocap weld on the
//! same episodes. `tests/fixtures/weld_mujoco.json` holds MuJoCo 3.11's
//! trajectories (written by `python3 bench/weld_reference.py`, which needs
//! mujoco==3.11.0 and gymnasium-robotics; this test does not): each episode's
//! reset seed, goal and object overrides and its exact action sequence, with
//! the grip (and object) positions after every step. Every episode is
//! replayed here through `FetchEnv` and compared.
//!
//! `cargo test --release -p piper-actor --test weld -- --nocapture` prints
//! every figure beside MuJoCo's.

use nalgebra::{Quaternion, UnitQuaternion};
use piper_actor::env::control::{ACTION_SCALE, ControlMode};
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset, ResetOverrides};
use serde::Deserialize;
use std::collections::HashMap;

#[derive(Deserialize)]
struct Fixture {
    episodes: Vec<Episode>,
}

#[derive(Deserialize, Clone)]
struct Episode {
    name: String,
    kind: String,
    task: String,
    seed: u64,
    object: Option<[f64; 2]>,
    goal: [f64; 3],
    actions: Vec<[f64; 4]>,
    grip: Vec<[f64; 3]>,
    grip_quat: Vec<[f64; 4]>,
    object_pos: Option<Vec<[f64; 3]>>,
    robot_table_normal: Option<Vec<f64>>,
    robot_contact: Vec<bool>,
}

/// Our replay of an episode.
struct Replay {
    grip: Vec<[f64; 3]>,
    /// The gripper link's orientation (w, x, y, z).
    grip_quat: Vec<[f64; 4]>,
    object: Vec<[f64; 3]>,
    /// Mean normal force of the table on the robot per step (N).
    table_normal: Vec<f64>,
}

fn fixture() -> Fixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/weld_mujoco.json"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

struct Envs(HashMap<String, FetchEnv>);

impl Envs {
    fn replay(&mut self, ep: &Episode) -> Replay {
        let env = self.0.entry(ep.task.clone()).or_insert_with(|| {
            FetchEnv::new(&EnvConfig {
                task: ep.task.parse().expect("task id"),
                control: ControlMode::Cartesian,
                preset: Preset::Gymnasium,
            })
            .expect("env")
        });
        let o = env
            .reset(
                ep.seed,
                &ResetOverrides {
                    goal: Some(ep.goal),
                    object: ep.object,
                    ..ResetOverrides::default()
                },
            )
            .expect("reset");
        let obj = |o: &[f64]| {
            if o.len() > 10 {
                [o[3], o[4], o[5]]
            } else {
                [0.0; 3]
            }
        };
        let gripper_quat = |env: &FetchEnv| {
            env.body_poses()
                .find(|b| b.name == "robot0:gripper_link")
                .expect("the gripper link")
                .quat
        };
        let mut out = Replay {
            grip: vec![[o.observation[0], o.observation[1], o.observation[2]]],
            grip_quat: vec![gripper_quat(env)],
            object: vec![obj(&o.observation)],
            table_normal: Vec::new(),
        };
        for (t, a) in ep.actions.iter().enumerate() {
            let s = env
                .step(a)
                .unwrap_or_else(|e| panic!("{} step {t}: {e}", ep.name));
            let o = &s.obs.observation;
            out.grip.push([o[0], o[1], o[2]]);
            out.grip_quat.push(gripper_quat(env));
            out.object.push(obj(o));
            out.table_normal
                .push(env.annotation().contact.robot_static_normal);
        }
        out
    }
}

fn envs() -> Envs {
    Envs(HashMap::new())
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The axis and signed magnitude of a constant single-axis action.
fn axis_of(a: &[f64; 4]) -> (usize, f64) {
    let k = (0..3)
        .max_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
        .unwrap_or(0);
    (k, a[k])
}

/// Displacement of step `t` (1-based) along `k` per commanded 0.05·a.
fn ratio(grip: &[[f64; 3]], t: usize, k: usize, a: f64) -> f64 {
    (grip[t][k] - grip[t - 1][k]) / (ACTION_SCALE * a)
}

#[test]
fn free_space_response_is_the_welds() {
    let fx = fixture();
    let mut e = envs();
    let mut n = 0;
    for ep in fx.episodes.iter().filter(|e| e.kind == "free_space") {
        if ep.robot_contact.iter().any(|&c| c) {
            continue;
        }
        let (k, a) = axis_of(&ep.actions[0]);
        let ours = e.replay(ep);
        let r: Vec<f64> = (1..ours.grip.len())
            .map(|t| ratio(&ours.grip, t, k, a))
            .collect();
        let m: Vec<f64> = (1..ep.grip.len())
            .map(|t| ratio(&ep.grip, t, k, a))
            .collect();
        println!(
            "{:14} ours {:?}\n{:14} mjc  {:?}",
            ep.name,
            r.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>(),
            "",
            m.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>()
        );
        assert!(
            (0.55..=0.65).contains(&r[0]),
            "{}: step 1 ratio {}",
            ep.name,
            r[0]
        );
        for (t, v) in r.iter().enumerate().take(5).skip(2) {
            assert!(
                (0.61..=0.70).contains(v),
                "{}: step {} ratio {v}",
                ep.name,
                t + 1
            );
        }
        n += 1;
    }
    assert!(n >= 12, "only {n} free-space episodes in the fixture");
}

#[test]
fn an_impulse_stops_like_the_weld() {
    let fx = fixture();
    let mut e = envs();
    let mut n = 0;
    for ep in fx.episodes.iter().filter(|e| e.kind == "impulse") {
        let (k, a) = axis_of(&ep.actions[0]);
        let ours = e.replay(ep);
        let second = ratio(&ours.grip, 2, k, a);
        let third = ratio(&ours.grip, 3, k, a);
        let (m2, m3) = (ratio(&ep.grip, 2, k, a), ratio(&ep.grip, 3, k, a));
        println!(
            "{:14} second/third step ours {second:.3} {third:.3}, MuJoCo {m2:.3} {m3:.3}",
            ep.name
        );
        assert!(second.abs() <= 0.1, "{}: second step {second}", ep.name);
        n += 1;
    }
    assert!(n >= 4, "only {n} impulse episodes");
}

#[test]
fn blocked_by_the_table_the_gripper_pushes_like_the_weld() {
    let fx = fixture();
    let mut e = envs();
    let mut per_unit = Vec::new();
    for ep in fx.episodes.iter().filter(|e| e.kind == "table_press") {
        let s = -ep.actions[0][2];
        let ours = e.replay(ep);
        let mj = ep.robot_table_normal.as_ref().expect("table_press forces");
        // Steps 2.. (the first moves the gripper onto the table).
        let mean = |f: &[f64]| f[1..].iter().sum::<f64>() / (f.len() - 1) as f64;
        let (f_ours, f_mj) = (mean(&ours.table_normal) / s, mean(mj) / s);
        let z_min = ours.grip.iter().map(|g| g[2]).fold(f64::INFINITY, f64::min);
        let z_mj = ep.grip.iter().map(|g| g[2]).fold(f64::INFINITY, f64::min);
        println!(
            "{:14} force per unit action: ours {:.1} kN, MuJoCo {:.1} kN; lowest grip z ours {z_min:.4}, MuJoCo {z_mj:.4}",
            ep.name,
            f_ours / 1e3,
            f_mj / 1e3
        );
        assert!(f_ours >= 10e3, "{}: {f_ours} N per unit action", ep.name);
        assert!(
            z_min > z_mj - 0.005,
            "{}: the gripper sinks into the table ({z_min} vs {z_mj})",
            ep.name
        );
        per_unit.push(f_ours);
    }
    assert!(
        per_unit.len() >= 3,
        "only {} table_press episodes",
        per_unit.len()
    );
    let (lo, hi) = per_unit
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(
        hi <= 1.15 * lo,
        "force not linear in the action: {per_unit:?}"
    );
}

#[test]
fn sliding_on_the_table_travels_like_the_weld() {
    // Pressing down while moving along the table. Up to a_z = −0.25 the
    // travel is within 20 % of MuJoCo's; pressing harder, rapier's Coulomb
    // friction holds the gripper where MuJoCo's soft contacts let it creep
    // (MuJoCo slides 4.3 mm per step at a_z = −1 although its 54 kN normal
    // force exceeds the 27 kN pull): there we only ask for a third of
    // MuJoCo's travel. The weld issue's 20–45 mm at a_z = −0.5 is not met
    // (11.9 mm, 2026-12-17). At a_z = −0.25 the travel was 35.2 mm before
    // env physics revision 5 (the weld's soft orientation) and is 32.6 mm
    // since (MuJoCo 40.0): the gripper now tilts as MuJoCo's does in free
    // space, but dragged along the table it tilts 22 mrad against MuJoCo's
    // 52, and its fingertips stay on the table longer.
    let fx = fixture();
    let mut e = envs();
    let mut n = 0;
    for ep in fx.episodes.iter().filter(|e| e.kind == "table_slide") {
        let ours = e.replay(ep);
        let last = ep.grip.len() - 1;
        let (x, x_mj) = (
            ours.grip[last][0] - ours.grip[0][0],
            ep.grip[last][0] - ep.grip[0][0],
        );
        println!(
            "{:14} x travel ours {:.1} mm, MuJoCo {:.1} mm; gripper tilt ours {:.1} mrad, MuJoCo {:.1}",
            ep.name,
            x * 1e3,
            x_mj * 1e3,
            angle_between(&ours.grip_quat[last], &ours.grip_quat[0]) * 1e3,
            angle_between(&ep.grip_quat[last], &ep.grip_quat[0]) * 1e3
        );
        if ep.actions[0][2] >= -0.25 {
            assert!(
                (x - x_mj).abs() <= 0.2 * x_mj.abs(),
                "{}: {x} vs MuJoCo {x_mj}",
                ep.name
            );
        } else {
            assert!(x >= x_mj / 3.0, "{}: {x} vs MuJoCo {x_mj}", ep.name);
        }
        n += 1;
    }
    assert!(n >= 4, "only {n} table_slide episodes");
}

#[test]
fn a_pushed_cube_moves_like_on_mujoco() {
    let fx = fixture();
    let mut e = envs();
    let mut n = 0;
    for ep in fx.episodes.iter().filter(|e| e.kind == "cube_push") {
        let ours = e.replay(ep);
        let mj = ep.object_pos.as_ref().expect("cube_push object");
        let last = mj.len() - 1;
        let (d, d_mj) = (
            dist(&ours.object[last], &ours.object[0]),
            dist(&mj[last], &mj[0]),
        );
        println!(
            "{:14} cube moved ours {:.1} mm, MuJoCo {:.1} mm",
            ep.name,
            d * 1e3,
            d_mj * 1e3
        );
        assert!(
            (d - d_mj).abs() <= 0.2 * d_mj,
            "{}: {d} vs MuJoCo {d_mj}",
            ep.name
        );
        n += 1;
    }
    assert!(n >= 3, "only {n} cube_push episodes");
}

#[test]
fn random_actions_track_mujocos_gripper_path() {
    let fx = fixture();
    let mut e = envs();
    let (mut sum, mut count) = (0.0, 0usize);
    for ep in fx.episodes.iter().filter(|e| e.kind == "random_reach") {
        let ours = e.replay(ep);
        for (a, b) in ours.grip.iter().zip(&ep.grip).skip(1) {
            sum += dist(a, b);
            count += 1;
        }
    }
    assert!(count > 0, "no random_reach episodes");
    let mean = sum / count as f64;
    println!(
        "random actions, FetchReach: mean grip gap to MuJoCo {:.1} mm over {count} steps",
        mean * 1e3
    );
    assert!(mean <= 0.008, "mean grip gap {mean} m");
}

/// The angle (rad) of the rotation between quaternions `a` and `b` (w, x, y, z).
fn angle_between(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let unit =
        |q: &[f64; 4]| UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]));
    unit(a).angle_to(&unit(b))
}

/// Gymnasium's weld does not hold the gripper's orientation rigidly: every
/// step the mocap's orientation is reset to the gripper's plus (1, 0, 1, 0),
/// and the weld's rotation rows are soft, so the gripper tilts by tens of
/// mrad as the arm moves (and hits a puck with a tilted finger). Under
/// random actions ours tilts as far from its reset orientation as MuJoCo's
/// does, and stays near MuJoCo's orientation on the same episodes.
#[test]
fn random_actions_tilt_the_gripper_as_on_mujoco() {
    let fx = fixture();
    let mut e = envs();
    let (mut tilt, mut tilt_mj, mut gap, mut n) = (0.0, 0.0, 0.0, 0usize);
    for ep in fx
        .episodes
        .iter()
        .filter(|e| e.kind == "random_reach" || e.kind == "random_push")
    {
        let ours = e.replay(ep);
        assert_eq!(ours.grip_quat.len(), ep.grip_quat.len(), "{}", ep.name);
        for (q, q_mj) in ours.grip_quat.iter().zip(&ep.grip_quat).skip(1) {
            tilt += angle_between(q, &ours.grip_quat[0]);
            tilt_mj += angle_between(q_mj, &ep.grip_quat[0]);
            gap += angle_between(q, q_mj);
            n += 1;
        }
    }
    assert!(n > 1000, "only {n} steps");
    let (tilt, tilt_mj, gap) = (tilt / n as f64, tilt_mj / n as f64, gap / n as f64);
    println!(
        "random actions ({n} paired steps): gripper tilt from reset, mean {:.1} mrad (MuJoCo {:.1}); mean gap to MuJoCo's orientation {:.1} mrad",
        tilt * 1e3,
        tilt_mj * 1e3,
        gap * 1e3
    );
    assert!(
        (0.8..=1.25).contains(&(tilt / tilt_mj)),
        "tilt ratio {}",
        tilt / tilt_mj
    );
    assert!(gap <= 0.5 * tilt_mj, "gap {gap} against tilt {tilt_mj}");
}

#[test]
fn random_actions_move_the_object_as_often_and_as_far_as_on_mujoco() {
    let fx = fixture();
    let mut e = envs();
    let (mut moved, mut moved_mj, mut n) = (0usize, 0usize, 0usize);
    let mut ratios = Vec::new();
    let (mut sum, mut sum_mj) = (0.0, 0.0);
    for ep in fx.episodes.iter().filter(|e| e.kind == "random_push") {
        let ours = e.replay(ep);
        let mj = ep.object_pos.as_ref().expect("random_push object");
        let last = mj.len() - 1;
        let d = dist(&ours.object[last], &ours.object[0]);
        let d_mj = dist(&mj[last], &mj[0]);
        moved += usize::from(d > 0.01);
        moved_mj += usize::from(d_mj > 0.01);
        if d > 0.01 || d_mj > 0.01 {
            ratios.push(d / d_mj.max(1e-3));
            sum += d;
            sum_mj += d_mj;
        }
        n += 1;
    }
    assert!(n >= 100, "only {n} random_push episodes");
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    let (share, share_mj) = (moved as f64 / n as f64, moved_mj as f64 / n as f64);
    println!(
        "random actions, FetchPush ({n} paired episodes): object moved > 1 cm in {share:.3} (MuJoCo {share_mj:.3}); paired displacement ratio median {median:.2}, sum {:.2}",
        sum / sum_mj
    );
    assert!(
        (share - share_mj).abs() <= 0.03,
        "share {share} vs {share_mj}"
    );
    assert!((0.8..=1.25).contains(&median), "median ratio {median}");
    assert!(
        (0.8..=1.25).contains(&(sum / sum_mj)),
        "sum ratio {}",
        sum / sum_mj
    );
}

/// A struck puck: FetchSlide episodes in which the gripper strikes the puck
/// towards the goal (the actions of `bench/mujoco_scripted.py`'s
/// `SlideController` on MuJoCo, at strike speeds 1.0 and 0.7). MuJoCo's soft
/// contact gives momentum back: the puck leaves faster than the gripper moves
/// (1.04–1.09 m/s at full speed). With rapier's contact, whose bias the relax
/// pass removes, ours left at 0.84–0.94 m/s and went about 0.8 as far; with
/// MuJoCo's impedance model in the solver (`scene::soft_contact`) both are
/// within a few per cent. Episodes whose puck leaves the table on either side
/// count for the launch speed only.
#[test]
fn a_struck_puck_leaves_as_fast_and_slides_as_far_as_on_mujoco() {
    let fx = fixture();
    let mut e = envs();
    // Fastest xy speed of the object over one step (m/s).
    let launch = |o: &[[f64; 3]]| {
        o.windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .fold(0.0, f64::max)
            / 0.04
    };
    let on_table = |o: &[[f64; 3]]| o[o.len() - 1][2] > o[0][2] - 0.02;
    let (mut v, mut v_mj, mut d, mut d_mj, mut n, mut n_travel) = (0.0, 0.0, 0.0, 0.0, 0, 0);
    for ep in fx.episodes.iter().filter(|e| e.kind == "puck_strike") {
        let ours = e.replay(ep);
        let mj = ep.object_pos.as_ref().expect("puck_strike object");
        let last = mj.len() - 1;
        let (l, l_mj) = (launch(&ours.object), launch(mj));
        let (t, t_mj) = (
            dist(&ours.object[last], &ours.object[0]),
            dist(&mj[last], &mj[0]),
        );
        println!(
            "{:20} launch ours {l:.3} m/s, MuJoCo {l_mj:.3}; travel ours {:.0} mm, MuJoCo {:.0}",
            ep.name,
            t * 1e3,
            t_mj * 1e3
        );
        assert!(l_mj > 0.5, "{}: MuJoCo's puck was not struck", ep.name);
        v += l;
        v_mj += l_mj;
        n += 1;
        if on_table(&ours.object) && on_table(mj) {
            d += t;
            d_mj += t_mj;
            n_travel += 1;
        }
    }
    assert!(
        n >= 10 && n_travel >= 10,
        "{n} episodes, {n_travel} on the table"
    );
    let (rv, rd) = (v / v_mj, d / d_mj);
    println!(
        "struck puck ({n} paired episodes): launch speed ratio {rv:.3}; travel ratio {rd:.3} ({n_travel} on the table)"
    );
    assert!((0.94..=1.06).contains(&rv), "launch speed ratio {rv}");
    assert!((0.88..=1.12).contains(&rd), "travel ratio {rd}");
}

/// The null space: under random actions the arm's joints move about as fast
/// as on MuJoCo (`tests/fixtures/random_joint_speeds_mujoco.json`, written
/// by `python3 bench/joint_speed_reference.py`: 100 episodes of 50 uniform
/// random actions per task; the action sequences differ, the distributions
/// are compared). Before the null space kept the joints' damping
/// (2026-12-23) FetchReach's 99th percentile of the fastest arm joint was
/// 8.1 rad/s against MuJoCo's 4.0; it is 5.6 now.
#[test]
fn random_actions_move_the_joints_as_fast_as_on_mujoco() {
    #[derive(Deserialize)]
    struct Reference {
        percentiles: Vec<f64>,
        tasks: Vec<TaskSpeeds>,
    }
    #[derive(Deserialize)]
    struct TaskSpeeds {
        task: String,
        episodes: u64,
        max_arm_qd: Vec<f64>,
        max_arm_qdd: Vec<f64>,
        arm_qd_p99: Vec<f64>,
        gripper_tilt_deg: Vec<f64>,
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/random_joint_speeds_mujoco.json"
    );
    let text = std::fs::read_to_string(path).expect("the fixture");
    let r: Reference = serde_json::from_str(&text).expect("fixture json");
    for t in &r.tasks {
        let mut env = FetchEnv::new(&EnvConfig {
            task: t.task.parse().expect("task"),
            control: ControlMode::Cartesian,
            preset: Preset::Gymnasium,
        })
        .expect("env");
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            (x.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (mut qd_max, mut qdd_max) = (Vec::new(), Vec::new());
        let (mut per_joint, mut tilt) = (vec![Vec::new(); 7], Vec::new());
        let gripper = |env: &FetchEnv| {
            env.body_poses()
                .find(|b| b.name == "robot0:gripper_link")
                .map(|b| b.quat)
                .expect("the gripper link")
        };
        for ep in 0..t.episodes {
            env.reset(ep, &ResetOverrides::default()).expect("reset");
            let mut prev = env.state().1[..7].to_vec();
            let q0 = gripper(&env);
            for _ in 0..50 {
                let a: Vec<f64> = (0..4).map(|_| uniform()).collect();
                env.step(&a).expect("step");
                let qd = env.state().1[..7].to_vec();
                qd_max.push(qd.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                qdd_max.push(
                    qd.iter()
                        .zip(&prev)
                        .fold(0.0f64, |m, (v, p)| m.max(((v - p) / 0.04).abs())),
                );
                for (j, v) in qd.iter().enumerate() {
                    per_joint[j].push(v.abs());
                }
                let q = gripper(&env);
                let dot: f64 = (0..4).map(|i| q[i] * q0[i]).sum::<f64>().abs().min(1.0);
                tilt.push(2.0 * dot.acos().to_degrees());
                prev = qd;
            }
        }
        let pct = |v: &mut Vec<f64>| -> Vec<f64> {
            v.sort_by(f64::total_cmp);
            r.percentiles
                .iter()
                .map(|p| v[((v.len() - 1) as f64 * p / 100.0).round() as usize])
                .collect()
        };
        let (ours_qd, ours_qdd) = (pct(&mut qd_max), pct(&mut qdd_max));
        println!(
            "{}: percentiles {:?} of the fastest arm joint (rad/s) ours {:.2?}, MuJoCo {:.2?}; of its acceleration (rad/s²) ours {:.0?}, MuJoCo {:.0?}",
            t.task, r.percentiles, ours_qd, t.max_arm_qd, ours_qdd, t.max_arm_qdd
        );
        // Printed, not asserted: where the remaining gap comes from.
        let p99: Vec<f64> = per_joint
            .iter_mut()
            .map(|v| {
                v.sort_by(f64::total_cmp);
                v[((v.len() - 1) as f64 * 0.99).round() as usize]
            })
            .collect();
        println!(
            "{}: p99 of each arm joint's speed ours {:.2?}, MuJoCo {:.2?}; gripper tilt from reset (deg) ours {:.2?}, MuJoCo {:.2?}",
            t.task,
            p99,
            t.arm_qd_p99,
            pct(&mut tilt),
            t.gripper_tilt_deg
        );
        // Median and 99th percentile within 1.6× of MuJoCo's (2026-12-23,
        // FetchReach: speed 1.17× and 1.40×, acceleration 1.21× and 1.51×;
        // before the null space kept its damping the speed was 2.0× at p99).
        for (k, name) in [(0, "median"), (2, "99th percentile")] {
            for (ours, theirs, what) in [
                (ours_qd[k], t.max_arm_qd[k], "speed"),
                (ours_qdd[k], t.max_arm_qdd[k], "acceleration"),
            ] {
                assert!(
                    ours < 1.6 * theirs && ours > theirs / 1.6,
                    "{}: {name} of the fastest joint's {what} {ours:.2}, MuJoCo {theirs:.2}",
                    t.task
                );
            }
        }
    }
}
