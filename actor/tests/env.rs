//! The Fetch environments as a policy sees them: observation layout, rewards,
//! overrides, determinism, the affine control law, the annotation, bad input.

use piper_actor::env::control::{ControlMode, EFFORT_LIMITS, N, VecN};
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset, ResetOverrides};
use piper_actor::env::task::{RewardType, TaskId, TaskKind};

fn env(id: &str, control: ControlMode, preset: Preset) -> FetchEnv {
    FetchEnv::new(&EnvConfig {
        task: id.parse().expect("task id"),
        control,
        preset,
    })
    .expect("env")
}

fn cartesian(id: &str) -> FetchEnv {
    env(id, ControlMode::Cartesian, Preset::Gymnasium)
}

const TASKS: [&str; 4] = [
    "FetchReach-v4",
    "FetchPush-v4",
    "FetchSlide-v4",
    "FetchPickAndPlace-v4",
];

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn observation_layout_and_goals() {
    for id in TASKS {
        let mut e = cartesian(id);
        let p = e.params().clone();
        let o = e.reset(3, &ResetOverrides::default()).expect("reset");
        assert_eq!(o.observation.len(), p.obs_dim, "{id}");
        let grip = &o.observation[0..3];
        // At reset the gripper is where Gymnasium's warm-up left it.
        for k in 0..3 {
            assert!(
                (grip[k] - p.initial_gripper_xpos[k]).abs() < 2e-3,
                "{id} grip {grip:?}"
            );
        }
        let s = e.step(&[0.3, -0.2, 0.1, 0.5]).expect("step");
        let ob = &s.obs.observation;
        if p.has_object {
            assert_eq!(
                &ob[3..6],
                &s.obs.achieved_goal[..],
                "{id}: object_pos is the achieved goal"
            );
            for k in 0..3 {
                assert!(
                    (ob[6 + k] - (ob[3 + k] - ob[k])).abs() < 1e-15,
                    "{id}: relative position"
                );
            }
            // The object rests on the table: z ≈ height_offset, small rotation.
            let h = p.height_offset.expect("height offset");
            assert!((ob[5] - h).abs() < 6e-3, "{id}: object z {} vs {h}", ob[5]);
        } else {
            assert_eq!(
                &ob[0..3],
                &s.obs.achieved_goal[..],
                "{id}: grip is the achieved goal"
            );
        }
        if p.block_gripper {
            let f = if p.has_object { 9 } else { 3 };
            assert!(
                ob[f].abs() < 1e-3 && ob[f + 1].abs() < 1e-3,
                "{id}: blocked fingers {:?}",
                &ob[f..f + 2]
            );
        }
        assert_eq!(
            s.obs.desired_goal, o.desired_goal,
            "{id}: goal fixed in an episode"
        );
        assert!(!s.terminated && !s.truncated);
        // Reward and success agree with the distance.
        let d = dist(&s.obs.achieved_goal, &s.obs.desired_goal);
        assert_eq!(s.is_success, d < 0.05, "{id}");
        assert_eq!(s.reward, if d > 0.05 { -1.0 } else { 0.0 }, "{id}");
    }
}

#[test]
fn velocities_are_scaled_by_the_control_period() {
    // Under a constant command the grip speed settles. Like the weld it
    // follows (spec §10), the grip moves fastest early in a step: at its end
    // v·dt is 0.705 of the step's displacement on MuJoCo (FetchReach,
    // a = (0, 0.6, 0, 0), steps 3–6, gymnasium-robotics 1.4.2).
    let mut e = cartesian("FetchReach-v4");
    e.reset(0, &ResetOverrides::default()).expect("reset");
    let mut prev = e.observation().observation.clone();
    for t in 0..6 {
        let o = e.step(&[0.0, 0.6, 0.0, 0.0]).expect("step").obs.observation;
        if t >= 4 {
            let moved = o[1] - prev[1];
            let vdt = o[6];
            assert!(
                (vdt - 0.705 * moved).abs() < 0.05 * moved.abs(),
                "v·dt {vdt} vs Δy {moved}"
            );
        }
        prev = o;
    }
}

#[test]
fn dense_reward_is_minus_the_distance() {
    let mut e = cartesian("FetchPushDense-v4");
    assert_eq!(e.params().reward_type, RewardType::Dense);
    e.reset(1, &ResetOverrides::default()).expect("reset");
    let s = e.step(&[0.0; 4]).expect("step");
    let d = dist(&s.obs.achieved_goal, &s.obs.desired_goal);
    assert!((s.reward + d).abs() < 1e-6, "{} vs {d}", s.reward);
}

#[test]
fn overrides_replay_a_case() {
    let mut e = cartesian("FetchPush-v4");
    let goal = [1.30, 0.70, 0.42];
    let o = e
        .reset(
            0,
            &ResetOverrides {
                goal: Some(goal),
                object: Some([1.20, 0.80]),
                ..ResetOverrides::default()
            },
        )
        .expect("reset");
    assert_eq!(o.desired_goal, goal);
    assert!((o.observation[3] - 1.20).abs() < 1e-12 && (o.observation[4] - 0.80).abs() < 1e-12);
    let mut reach = cartesian("FetchReach-v4");
    let err = reach
        .reset(
            0,
            &ResetOverrides {
                goal: None,
                object: Some([1.2, 0.8]),
                ..ResetOverrides::default()
            },
        )
        .expect_err("no object");
    assert!(err.to_string().contains("has no object"), "{err}");
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    for id in ["FetchPush-v4", "FetchPickAndPlace-v4"] {
        let run = |e: &mut FetchEnv| -> Vec<u64> {
            let mut bits = Vec::new();
            e.reset(7, &ResetOverrides::default()).expect("reset");
            for t in 0..30 {
                let a = [
                    ((t as f64) * 0.7).sin(),
                    ((t as f64) * 0.3).cos(),
                    -0.5,
                    ((t as f64) * 1.3).sin(),
                ];
                let s = e.step(&a).expect("step");
                bits.extend(s.obs.observation.iter().map(|x| x.to_bits()));
            }
            bits
        };
        let (mut a, mut b) = (cartesian(id), cartesian(id));
        let first = run(&mut a);
        assert_eq!(first, run(&mut b), "{id}: two environments");
        assert_eq!(first, run(&mut a), "{id}: the same environment reset again");
    }
}

#[test]
fn without_the_annotation_the_trajectory_is_the_same_bit_for_bit() {
    // Annotation off skips the oracle's substep bias forces and computes the
    // mass matrix only when the controller relinearises: observations,
    // rewards, success and applied torques must not move by one bit, over
    // whole episodes of random actions (contacts, joint limits, grasps).
    for control in [ControlMode::Cartesian, ControlMode::Torque] {
        for id in TASKS {
            let run = |annotate: bool| -> (Vec<u64>, f64) {
                let mut e = env(id, control, Preset::Gymnasium);
                e.set_annotate(annotate);
                let mut x = 0x2545_f491_4f6c_dd1du64;
                let mut bits = Vec::new();
                let mut mass_trace = 0.0;
                for episode in 0..3u64 {
                    e.reset(episode, &ResetOverrides::default()).expect("reset");
                    for _ in 0..50 {
                        let a: Vec<f64> = (0..e.action_dim())
                            .map(|_| {
                                x ^= x >> 12;
                                x ^= x << 25;
                                x ^= x >> 27;
                                (x.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64
                                    / (1u64 << 53) as f64
                                    * 2.0
                                    - 1.0
                            })
                            .collect();
                        let s = e.step(&a).expect("step");
                        bits.extend(s.obs.observation.iter().map(|v| v.to_bits()));
                        bits.push(s.reward.to_bits());
                        bits.push(u64::from(s.is_success));
                        bits.extend(e.applied_torques().iter().map(|v| v.to_bits()));
                        mass_trace += e.annotation().mass.trace();
                    }
                }
                (bits, mass_trace)
            };
            let (on, on_mass) = run(true);
            let (off, off_mass) = run(false);
            assert!(
                on == off,
                "{id} {control:?}: annotation off changed the trajectory"
            );
            assert!(on_mass > 0.0, "{id} {control:?}: annotation on gives M");
            assert_eq!(
                off_mass, 0.0,
                "{id} {control:?}: annotation off gives zeros"
            );
        }
    }
}

#[test]
fn applied_torque_is_the_affine_part_plus_the_remainder() {
    for control in [ControlMode::Cartesian, ControlMode::Torque] {
        let mut e = env("FetchPickAndPlace-v4", control, Preset::Gymnasium);
        e.reset(2, &ResetOverrides::default()).expect("reset");
        for t in 0..8 {
            let a: Vec<f64> = (0..e.action_dim())
                .map(|k| ((t * 7 + k) as f64 * 0.9).sin() * 1.4)
                .collect();
            e.step(&a).expect("step");
            let ann = e.annotation();
            let clipped: Vec<f64> = a.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
            let mut tau = ann.c + ann.tau_rest;
            for (k, ak) in clipped.iter().enumerate() {
                tau += ann.a.column(k) * *ak;
            }
            let applied = VecN::from_column_slice(e.applied_torques());
            let err = (tau - applied).amax();
            assert!(
                err <= 1e-12 * applied.amax().max(1.0),
                "{control:?}: |A a + c + rest − τ̄| = {err}"
            );
            assert_eq!(ann.tau, applied);
            if control == ControlMode::Torque {
                assert_eq!(ann.tau_rest, VecN::zeros(), "torque mode holds A a + c");
            }
        }
    }
}

/// Torque-scaled residual rows `S⁻¹(M q̈_obs + b − τ̄)` of the free dofs.
fn scaled_residual(e: &FetchEnv) -> Vec<f64> {
    let ann = e.annotation();
    let r = ann.residual_observed();
    (0..ann.free_dofs)
        .map(|i| r[i] / EFFORT_LIMITS[i])
        .collect()
}

#[test]
fn the_annotation_closes_with_the_observed_acceleration() {
    // M q̈_obs + b − τ̄ with the step-mean τ̄ and b (damping as rapier applied
    // it, C q̇ + G between s_t and s_{t+1}, contact torques as applied) leaves
    // only the change of M over the 40 ms step.
    //
    // Contact steps close to 0.1 (the weld issue's target) on Push; on
    // PickAndPlace the fingers slam into their limits with several kN and the
    // shoulder-pan row keeps 0.26 RMS there: 0.12 is what holds today.
    for (task, control, contact_bound) in [
        ("FetchPush-v4", ControlMode::Cartesian, 0.1),
        ("FetchPickAndPlace-v4", ControlMode::Cartesian, 0.12),
        ("FetchPush-v4", ControlMode::Torque, 0.1),
        ("FetchPickAndPlace-v4", ControlMode::Torque, 0.12),
    ] {
        let mut e = env(task, control, Preset::Gymnasium);
        let (mut free, mut contact) = (Vec::new(), Vec::new());
        for episode in 0..4u64 {
            e.reset(episode, &ResetOverrides::default()).expect("reset");
            for t in 0..50usize {
                let g = e.annotation().gravity;
                let a: Vec<f64> = (0..e.action_dim())
                    .map(|k| {
                        let wave = ((t * 3 + k * 5 + episode as usize * 11) as f64 * 0.7).sin();
                        match control {
                            // Toward the table half the time: contact steps.
                            ControlMode::Cartesian if k == 2 => 0.6 * wave - 0.3,
                            ControlMode::Cartesian => wave,
                            // Shoulder and elbow pushed down: table contacts.
                            ControlMode::Torque if k == 1 || k == 3 => {
                                g[k] / EFFORT_LIMITS[k] + 0.3 * wave + 0.15
                            }
                            ControlMode::Torque => g[k] / EFFORT_LIMITS[k] + 0.3 * wave,
                        }
                    })
                    .collect();
                e.step(&a).expect("step");
                let ann = e.annotation();
                assert!(
                    ann.free_dofs == 7 || task.contains("Pick"),
                    "{task}: fingers locked"
                );
                for i in ann.free_dofs..N {
                    assert_eq!(ann.mass.row(i).amax(), 0.0, "locked row {i} of M");
                    assert_eq!(ann.tau[i], 0.0, "locked τ[{i}]");
                }
                let r = scaled_residual(&e);
                if ann.contact_torque.amax() == 0.0 {
                    free.extend(r);
                } else {
                    contact.extend(r);
                }
            }
        }
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let (rf, rc) = (rms(&free), rms(&contact));
        println!(
            "{task} {control:?}: torque-scaled residual RMS {rf:.4} over {} free-space rows, {rc:.4} over {} contact rows",
            free.len(),
            contact.len()
        );
        assert!(free.len() >= 100, "{task} {control:?}: few free steps");
        assert!(
            contact.len() >= 100,
            "{task} {control:?}: few contact steps"
        );
        assert!(rf <= 0.05, "{task} {control:?}: free-space RMS {rf}");
        assert!(rc <= contact_bound, "{task} {control:?}: contact RMS {rc}");
    }
}

#[test]
fn paper_preset_object_reads_its_weight() {
    for (preset, mass) in [(Preset::Gymnasium, 2.0), (Preset::Paper, 0.1)] {
        let mut e = env("FetchPush-v4", ControlMode::Cartesian, preset);
        // Object far from the gripper so only the table touches it.
        e.reset(
            0,
            &ResetOverrides {
                goal: None,
                object: Some([1.15, 0.95]),
                ..ResetOverrides::default()
            },
        )
        .expect("reset");
        e.step(&[0.0; 4]).expect("step");
        let c = e.annotation().contact;
        assert_eq!(c.object_mass, mass);
        assert!(
            (c.object_table_normal - mass * 9.81).abs() < 0.05 * mass * 9.81,
            "{preset:?}: {}",
            c.object_table_normal
        );
        assert_eq!(c.friction, if preset == Preset::Paper { 0.5 } else { 1.0 });
    }
}

#[test]
fn bad_input_is_an_error_and_the_env_keeps_working() {
    let mut e = cartesian("FetchReach-v4");
    assert!(
        e.step(&[0.0; 4])
            .expect_err("before reset")
            .to_string()
            .contains("before reset")
    );
    e.reset(0, &ResetOverrides::default()).expect("reset");
    let err = e.step(&[0.0, f64::NAN, 0.0, 0.0]).expect_err("NaN");
    assert!(err.to_string().contains("action[1] is not finite"), "{err}");
    let err = e.step(&[0.0; 3]).expect_err("short");
    assert!(err.to_string().contains("expected 4 values"), "{err}");
    for _ in 0..50 {
        e.step(&[0.0; 4]).expect("step");
    }
    let err = e.step(&[0.0; 4]).expect_err("over");
    assert!(err.to_string().contains("reset first"), "{err}");
    assert_eq!(e.kind(), TaskKind::Reach);
    let id: Result<TaskId, _> = "FetchJuggle-v4".parse();
    assert!(id.is_err());
}

#[test]
fn vectorised_envs_reset_themselves_reproducibly() {
    use piper_actor::env::vec_env::{VecEnv, episode_seed};
    let config = EnvConfig {
        task: "FetchReach-v4".parse().expect("id"),
        control: ControlMode::Cartesian,
        preset: Preset::Gymnasium,
    };
    let mut v = VecEnv::new(&config, 3).expect("vec env");
    let first = v.reset(11).expect("reset");
    assert_eq!(first.len(), 3);
    // Env 1 of the vector equals a lone env reset with the same episode seed.
    let mut lone = cartesian("FetchReach-v4");
    let o = lone
        .reset(episode_seed(11, 1, 0), &ResetOverrides::default())
        .expect("reset");
    assert_eq!(o, first[1]);
    let actions = vec![vec![0.2, -0.1, 0.0, 0.0]; 3];
    let mut resets = 0;
    for t in 0..50 {
        let steps = v.step(&actions).expect("step");
        let s = lone.step(&actions[1]).expect("step");
        assert_eq!(steps[1].outcome.as_ref().expect("stepped").obs, s.obs);
        for st in &steps {
            assert_eq!(st.outcome.as_ref().expect("stepped").truncated, t == 49);
            resets += usize::from(st.reset_obs.is_some());
        }
    }
    assert_eq!(resets, 3);
    let next = lone
        .reset(episode_seed(11, 1, 1), &ResetOverrides::default())
        .expect("reset");
    assert_eq!(v.envs()[1].observation(), &next);
    assert!(v.step(&actions[..2]).is_err());
}

#[test]
fn a_diverged_simulation_abandons_the_episode_and_rebuilds_the_env() {
    use piper_actor::env::fetch::EnvError;
    use piper_actor::env::vec_env::{NoStep, VecEnv, episode_seed};
    let config = EnvConfig {
        task: "FetchPush-v4".parse().expect("id"),
        control: ControlMode::Cartesian,
        preset: Preset::Gymnasium,
    };
    // A lone env driven to infinite torques reports a divergence, not bad input.
    let mut lone = FetchEnv::new(&config).expect("env");
    lone.reset(3, &ResetOverrides::default()).expect("reset");
    let mut wild = lone.cartesian_gains();
    wild.omega_track = 1e200;
    lone.set_cartesian_gains(wild);
    let err = lone.step(&[1.0, 0.0, 0.0, 0.0]).expect_err("diverges");
    assert!(matches!(err, EnvError::Diverged(_)), "{err}");
    assert!(lone.step(&[0.0; 4]).is_err(), "unusable until reset");
    // In a vector env: that env's episode is abandoned, the env rebuilt (its
    // gains back to the defaults), and it sits out the episode's remaining
    // steps while the others step on; then all start their next episodes
    // together, at an episode boundary (where a run can checkpoint).
    let mut v = VecEnv::new(&config, 2).expect("vec env");
    v.reset(5).expect("reset");
    let actions = vec![vec![1.0, 0.0, 0.0, 0.0]; 2];
    for _ in 0..3 {
        v.step(&actions).expect("step");
    }
    v.env_mut(0).expect("env 0").set_cartesian_gains(wild);
    let steps = v.step(&actions).expect("step");
    match &steps[0].outcome {
        Err(NoStep::Diverged(why)) => assert!(why.contains("env 0, episode 0"), "{why}"),
        other => panic!("expected a divergence, got {other:?}"),
    }
    assert!(steps[0].reset_obs.is_none());
    assert!(steps[1].outcome.is_ok());
    assert_eq!(
        v.envs()[0].cartesian_gains(),
        FetchEnv::new(&config).expect("env").cartesian_gains()
    );
    assert!(!v.at_episode_boundary());
    for t in 4..50 {
        let steps = v.step(&actions).expect("step");
        assert_eq!(
            steps[0].outcome.as_ref().err(),
            Some(&NoStep::SittingOut),
            "step {t}"
        );
        let ok = steps[1].outcome.as_ref().expect("env 1 steps on");
        assert_eq!(ok.truncated, t == 49);
        assert_eq!(steps[0].reset_obs.is_some(), t == 49, "step {t}");
        if t == 49 {
            let mut fresh = FetchEnv::new(&config).expect("env");
            let next = fresh
                .reset(episode_seed(5, 0, 1), &ResetOverrides::default())
                .expect("reset");
            assert_eq!(steps[0].reset_obs.as_ref(), Some(&next));
        }
    }
    assert_eq!(v.episodes(), &[1, 1]);
    assert!(v.at_episode_boundary());
    let again = v.step(&actions).expect("step");
    assert!(again.iter().all(|s| s.outcome.is_ok()));
}

#[test]
fn steps_become_valid_transition_records() {
    use piper_actor::record::{Origin, record};
    let mut e = cartesian("FetchPickAndPlace-v4");
    let mut obs = e.reset(4, &ResetOverrides::default()).expect("reset");
    for t in 0..3u32 {
        let action = [0.4, -0.3, 1.7, -1.0];
        let out = e.step(&action).expect("step");
        let rec = record(
            &obs,
            &action,
            &out,
            e.annotation(),
            Origin {
                step: t,
                ..Origin::default()
            },
        );
        rec.validate(25, 4).expect("valid record");
        assert_eq!(rec.action[2], 1.0, "clipped");
        assert_eq!(rec.obs[0], obs.observation[0] as f32);
        assert_eq!(rec.next_obs[3], out.obs.observation[3] as f32);
        assert_eq!(rec.mass[10], e.annotation().mass[(1, 1)] as f32);
        assert_eq!(rec.a[9 + 2], e.annotation().a[(1, 2)] as f32);
        obs = out.obs;
    }
}

#[test]
fn random_actions_never_break_the_simulation() {
    // Uniform random actions drive the arm into its joint limits, the
    // table and its reach boundary: the stiff Cartesian law must stay finite
    // there, and so must torque mode.
    for control in [ControlMode::Cartesian, ControlMode::Torque] {
        for task in TASKS {
            let mut e = env(task, control, Preset::Gymnasium);
            let mut x = 0x9e37_79b9_7f4a_7c15u64;
            let mut uniform = move || {
                // xorshift64*: a fixed, dependency-free stream.
                x ^= x >> 12;
                x ^= x << 25;
                x ^= x >> 27;
                (x.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64 * 2.0
                    - 1.0
            };
            for episode in 0..40u64 {
                e.reset(episode, &ResetOverrides::default()).expect("reset");
                for t in 0..50 {
                    let a: Vec<f64> = (0..e.action_dim()).map(|_| uniform()).collect();
                    let out = e.step(&a).unwrap_or_else(|err| {
                        panic!("{task} {control:?} episode {episode} step {t}: {err}")
                    });
                    assert!(
                        out.obs
                            .observation
                            .iter()
                            .all(|v| v.is_finite() && v.abs() < 10.0),
                        "{task} {control:?} episode {episode} step {t}: {:?}",
                        out.obs.observation
                    );
                }
            }
        }
    }
}

#[test]
fn a_held_object_is_in_the_contact_torques_not_in_m() {
    // The paper's grasp mass matrix M_comb = M + Jᵀ m J adds the held
    // object's inertia to the arm's. Our b already carries the fingers'
    // contact forces on the object (Σ Jᵀ f), which include its inertial
    // and gravitational reaction: adding Jᵀ m J as well counts it twice.
    // On steps where both fingers hold the lifted cube, the residual with M
    // closes and the one with M_comb does not.
    use piper_actor::env::scripted::Scripted;
    let mut e = cartesian("FetchPickAndPlace-v4");
    let model = e.model().clone();
    let site = model.site("robot0:grip").expect("grip site");
    let mut data = piper_oracle::Data::new(&model);
    let mut jp = nalgebra::Matrix3xX::zeros(model.nv);
    let mut jr = nalgebra::Matrix3xX::zeros(model.nv);
    let (mut plain, mut comb, mut held) = (0.0, 0.0, 0usize);
    for episode in 0..6u64 {
        let mut policy = Scripted::new(TaskKind::PickAndPlace);
        let mut obs = e.reset(episode, &ResetOverrides::default()).expect("reset");
        for _ in 0..50 {
            let (q, _) = e.state();
            piper_oracle::kinematics::forward(&model, &mut data, q).expect("fk");
            piper_oracle::jacobian::site(&model, &data, site, &mut jp, &mut jr).expect("jac");
            let a = policy.act(&obs);
            obs = e.step(&a).expect("step").obs;
            let ann = e.annotation();
            let k = &ann.contact;
            if !(k.finger_grip_normal[0] > 1.0 && k.finger_grip_normal[1] > 1.0)
                || k.object_table_normal > 0.0
            {
                continue;
            }
            held += 1;
            let j = nalgebra::SMatrix::<f64, 3, N>::from_fn(|r, c| jp[(r, c)]);
            let m_comb = ann.mass + j.transpose() * j * k.object_mass;
            let r1 = ann.residual_observed();
            let r2 = m_comb * ann.qdd_obs + ann.bias - ann.tau;
            for i in 0..N {
                plain += (r1[i] / EFFORT_LIMITS[i]).powi(2);
                comb += (r2[i] / EFFORT_LIMITS[i]).powi(2);
            }
        }
    }
    let rms = |s: f64| (s / (held * N).max(1) as f64).sqrt();
    println!(
        "{held} held steps: torque-scaled residual RMS {:.4} with M, {:.4} with M + Jᵀ m J",
        rms(plain),
        rms(comb)
    );
    assert!(held >= 50, "only {held} steps with the object held");
    assert!(rms(plain) < 0.1, "M: {}", rms(plain));
    assert!(rms(comb) > 2.0 * rms(plain), "M_comb: {}", rms(comb));
}

/// A policy driving the gripper to the edge of the arm's reach (x 1.66 m,
/// z 0.9 m; an episode recorded from a Push training run) once made the
/// weld-like controller chatter from step 14 — the elbow swinging through
/// straight at 30–60 rad/s — and the simulation diverge at step 29 (NaN
/// torque): Λ, m_fb and N were frozen at s_t while the arm moved a radian
/// within the step. The substeps now re-evaluate them once the arm has
/// moved more than `RELINEARISE_AFTER` from where they were evaluated.
/// MuJoCo on the same actions (`bench/edge_reference.py`, stored in the
/// fixture): its fastest arm joint reaches 5.5 rad/s; ours must stay below
/// twice that. Since revision 5 our weld trades the gripper's orientation for
/// reach as MuJoCo's soft weld does (before, ours stopped 11–18 cm short):
/// the grip must stay within 3 cm of MuJoCo's at every step (1.5 cm at
/// worst on 2026-12-25).
#[test]
fn an_episode_at_the_edge_of_the_workspace_stays_finite_and_near_mujoco() {
    #[derive(serde::Deserialize)]
    struct Mujoco {
        grip: Vec<[f64; 3]>,
        max_arm_qd: Vec<f64>,
    }
    #[derive(serde::Deserialize)]
    struct Fixture {
        task: String,
        seed: u64,
        actions: Vec<[f64; 4]>,
        mujoco: Mujoco,
    }
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/diverging_push_episode.json"
    );
    let text = std::fs::read_to_string(path).expect("the fixture");
    let f: Fixture = serde_json::from_str(&text).expect("fixture json");
    let mut e = cartesian(&f.task);
    e.reset(f.seed, &ResetOverrides::default()).expect("reset");
    let (mut ours, mut theirs, mut reach) = (0.0f64, 0.0f64, (0.0f64, 0.0f64));
    let mut apart = (0.0f64, 0usize);
    for (t, a) in f.actions.iter().enumerate() {
        let o = match e.step(a) {
            Ok(o) => o,
            Err(err) => panic!("step {t}: {err}"),
        };
        let (_, qd) = e.state();
        let fastest = qd[..7].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (grip, mj) = (&o.obs.observation[..3], &f.mujoco.grip[t]);
        println!(
            "step {t:2}: grip x ours {:.3} MuJoCo {:.3} m; fastest arm joint ours {fastest:5.2} MuJoCo {:5.2} rad/s",
            grip[0], mj[0], f.mujoco.max_arm_qd[t]
        );
        let gap = (0..3)
            .map(|k| (grip[k] - mj[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if gap > apart.0 {
            apart = (gap, t);
        }
        ours = ours.max(fastest);
        theirs = theirs.max(f.mujoco.max_arm_qd[t]);
        reach = (reach.0.max(grip[0]), reach.1.max(mj[0]));
    }
    println!(
        "fastest arm joint: ours {ours:.2}, MuJoCo {theirs:.2} rad/s; furthest grip x: ours {:.3}, MuJoCo {:.3} m",
        reach.0, reach.1
    );
    println!(
        "grip apart from MuJoCo's: at most {:.4} m (step {})",
        apart.0, apart.1
    );
    assert!(
        ours < 2.0 * theirs,
        "an arm joint reached {ours} rad/s (MuJoCo {theirs})"
    );
    assert!(
        apart.0 < 0.03,
        "the grip was {:.4} m from MuJoCo's at step {}",
        apart.0,
        apart.1
    );
}
