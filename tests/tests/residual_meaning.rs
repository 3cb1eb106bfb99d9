//! What the Lagrangian residual means, on real annotated transitions of a
//! torque-mode Fetch environment: with Φ replaced by the true forward
//! dynamics q̈ = M⁻¹(A a + c − b), the residual r(s, a) vanishes for any
//! action a (to f32 precision), while the observed acceleration of the
//! simulator leaves the documented closure error; and the record's gripper
//! Jacobian matches an independent arm model (assets/fetch/arm.xml).

use burn::prelude::*;
use nalgebra::{DMatrix, DVector};
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset, ResetOverrides};
use piper_actor::record::{Origin, record};
use piper_learner::batch::Row;
use piper_learner::physics::FETCH_TORQUE_SCALE;
use piper_learner::physics::data::physics_batch;
use piper_learner::physics::residual::residual;
use piper_protocol::transition::{DOF, MAX_ACTION, Transition};

fn wave(i: usize, k: f64) -> f64 {
    ((i as f64 + 1.0) * k).sin()
}

fn transitions(task: &str, control: ControlMode, n: usize) -> Vec<Transition> {
    let cfg = EnvConfig {
        task: task.parse().expect("task"),
        control,
        preset: Preset::Gymnasium,
    };
    let mut env = FetchEnv::new(&cfg).expect("env");
    let mut obs = env.reset(3, &ResetOverrides::default()).expect("reset");
    let a_dim = env.action_dim();
    (0..n)
        .map(|i| {
            let action: Vec<f64> = (0..a_dim).map(|k| 0.8 * wave(i * 7 + k, 0.61)).collect();
            let out = env.step(&action).expect("step");
            let t = record(&obs, &action, &out, env.annotation(), Origin::default());
            obs = out.obs;
            t
        })
        .collect()
}

#[test]
fn true_forward_dynamics_zero_the_residual_for_any_action() {
    let ts = transitions("FetchPush-v4", ControlMode::Torque, 40);
    let d = Device::flex();
    let a_dim = DOF;
    // The residual covers the free dofs only (Push locks the fingers).
    let n = ts[0].free_dofs as usize;
    let p = physics_batch(ts.iter().map(Row::own), a_dim, n, true, false, &d);
    let inv: Vec<f32> = FETCH_TORQUE_SCALE[..n].iter().map(|s| 1.0 / s).collect();
    let inv = Tensor::<2>::from_data(TensorData::new(inv, [1, n]), &d);
    let b = ts.len();
    for trial in 0..3 {
        // Any action, not the stored one.
        let acts: Vec<f32> = (0..b * a_dim)
            .map(|i| wave(i + 1000 * trial, 0.37) as f32)
            .collect();
        let mut qdd = Vec::with_capacity(b * n);
        for (s, t) in ts.iter().enumerate() {
            let m = DMatrix::from_fn(n, n, |r, c| f64::from(t.mass[r * DOF + c]));
            let tau = DVector::from_fn(n, |r, _| {
                f64::from(t.c[r])
                    + f64::from(t.tau_rest[r])
                    + (0..a_dim)
                        .map(|k| {
                            f64::from(t.a[r * MAX_ACTION + k]) * f64::from(acts[s * a_dim + k])
                        })
                        .sum::<f64>()
            });
            let rhs = tau - DVector::from_fn(n, |r, _| f64::from(t.bias[r]));
            let x = m.clone().lu().solve(&rhs).expect("M is invertible");
            qdd.extend(x.iter().map(|&v| v as f32));
        }
        let qdd = Tensor::<2>::from_data(TensorData::new(qdd, [b, n]), &d);
        let a = Tensor::<2>::from_data(TensorData::new(acts, [b, a_dim]), &d);
        let r: Vec<f32> = residual(&p, qdd, a, &inv)
            .into_data()
            .iter::<f32>()
            .collect();
        let worst = r.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        assert!(
            worst < 1e-3,
            "true dynamics leave |r| = {worst} (torque-scaled)"
        );
    }
    // The simulator's own acceleration, for contrast (the annotation's
    // closure error over a 40 ms step).
    let qdd_obs = p.qdd_obs.clone();
    let stored: Vec<f32> = ts.iter().flat_map(|t| t.action[..a_dim].to_vec()).collect();
    let a = Tensor::<2>::from_data(TensorData::new(stored, [b, a_dim]), &d);
    let r_obs: Vec<f32> = residual(&p, qdd_obs, a, &inv)
        .into_data()
        .iter::<f32>()
        .collect();
    let rms = (r_obs.iter().map(|v| v * v).sum::<f32>() / r_obs.len() as f32).sqrt();
    println!("torque-scaled residual RMS with q̈_obs: {rms:.4} (true dynamics: < 1e-3)");
}

/// The record's gripper Jacobian (what the learner's reach term uses) is
/// the gripper's: it equals the Jacobian of an independent model file of the
/// arm (`assets/fetch/arm.xml`, base fixed at the Push reset pose) at the
/// record's q, and that model's FK puts the grip site where the observation
/// does.
#[test]
fn the_record_carries_the_gripper_jacobian() {
    let path = piper_actor::env::fetch::assets_dir()
        .join("fetch")
        .join("arm.xml");
    let model = piper_oracle::load(&path).expect("arm.xml");
    let site = model.site("robot0:grip").expect("grip site");
    let mut data = piper_oracle::Data::new(&model);
    let (mut jp, mut jr) = (
        nalgebra::Matrix3xX::zeros(model.nv),
        nalgebra::Matrix3xX::zeros(model.nv),
    );
    let mut worst = 0.0f64;
    for task in ["FetchReach-v4", "FetchPush-v4"] {
        for t in transitions(task, ControlMode::Cartesian, 30) {
            let q: Vec<f64> = t.q.iter().map(|&v| f64::from(v)).collect();
            piper_oracle::kinematics::forward(&model, &mut data, &q).expect("fk");
            piper_oracle::jacobian::site(&model, &data, site, &mut jp, &mut jr).expect("jacobian");
            let x = data.site_xpos[site];
            for r in 0..3 {
                // Reach's locked torso sits 0.1 mm from the Push reset pose.
                let err = (x[r] - f64::from(t.obs[r])).abs();
                assert!(err < 2e-4, "{task}: grip_pos[{r}] off by {err}");
                for c in 0..7 {
                    let e = (jp[(r, c)] - f64::from(t.grip_jac[r * DOF + c])).abs();
                    worst = worst.max(e);
                }
                for c in 7..DOF {
                    assert_eq!(t.grip_jac[r * DOF + c], 0.0, "{task}: locked finger column");
                }
            }
        }
    }
    println!("record grip Jacobian vs arm.xml: max abs difference {worst:.2e} m/rad");
    assert!(worst < 1e-5, "{worst}");
}
