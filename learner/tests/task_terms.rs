//! Every task term of PIPER's penalty (reach, push, slide, grasp) and the
//! residual: the gradient of the penalty with respect to the action by
//! autodiff equals central finite differences of the same penalty, term by
//! term (each switched on alone), on records built so that every term's mask
//! has members. The action gradient is what reaches the policy
//! (∂L/∂θ = ∂L/∂a · ∂π/∂θ).

use burn::prelude::*;
use piper_learner::algo::{ActorPenalty, Losses, scalar};
use piper_learner::batch::{Row, TensorBatch};
use piper_learner::nets::seeded_init;
use piper_learner::physics::data::physics_batch;
use piper_learner::physics::{Physics, PhysicsConfig, TaskKind};
use piper_protocol::transition::{DOF, MAX_ACTION, Transition};

const ACT: usize = 4;
const DT: f32 = 0.04;

fn wave(i: usize, k: f64) -> f32 {
    ((i as f64 + 1.0) * k).sin() as f32
}

/// Records of an object task: SPD M, arbitrary b, A, c; the object moving,
/// touched, on the table or held, by row.
fn records(n: usize, obs_dim: usize) -> Vec<Transition> {
    (0..n)
        .map(|s| {
            let mut t = Transition::zeroed(obs_dim, ACT);
            for (k, v) in t.obs[..obs_dim].iter_mut().enumerate() {
                *v = 0.3 * wave(s * 31 + k, 0.7);
            }
            // Arm posture near Fetch's reset (FK of the reach term).
            for (k, q) in t.q[..7].iter_mut().enumerate() {
                *q = 0.2 * wave(s * 5 + k, 0.9);
            }
            t.obs[..3].copy_from_slice(&[1.3, 0.75, 0.55]);
            t.desired_goal = [1.25, 0.7, 0.6];
            if obs_dim > 22 {
                // Object velocity (v_obj − v_grip)Δt and v_grip Δt.
                for k in 0..3 {
                    let v_obj = [0.3, -0.2, 0.0][k] * (1.0 + 0.3 * wave(s + k, 1.3));
                    let v_grip = 0.1 * wave(s * 3 + k, 0.8);
                    t.obs[20 + k] = v_grip * DT;
                    t.obs[14 + k] = (v_obj - v_grip) * DT;
                    t.next_obs[20 + k] = v_grip * DT;
                    t.next_obs[14 + k] = (0.8 * v_obj - v_grip) * DT;
                }
            }
            for r in 0..DOF {
                for c in 0..DOF {
                    let sym = f64::from(wave(s + r * c + r + c, 0.3)) * 0.1;
                    t.mass[r * DOF + c] = (sym + if r == c { 1.5 } else { 0.0 }) as f32;
                }
                for c in 0..ACT {
                    t.a[r * MAX_ACTION + c] = 5.0 * wave(s * 7 + r * 5 + c, 0.9);
                }
                t.bias[r] = 3.0 * wave(s * 3 + r, 1.1);
                t.c[r] = wave(s * 11 + r, 0.5);
                t.qd[r] = wave(s * 13 + r, 0.4);
                t.qdd_obs[r] = 2.0 * wave(s * 17 + r, 0.6);
            }
            // Fingers: a closing force too weak to hold the 2 kg object at
            // μ 0.5 (the grasp hinge is active).
            t.c[7] = -10.0;
            t.c[8] = -10.0;
            let k = &mut t.contact;
            k.object_mass = 2.0;
            k.friction = 0.5;
            match s % 3 {
                // Pushed on the table.
                0 => {
                    k.object_table_normal = 19.62;
                    k.robot_object_impulse = [0.05, -0.02, 0.0];
                }
                // Sliding freely on the table.
                1 => k.object_table_normal = 19.62,
                // Held by both fingers, off the table.
                _ => k.finger_grip_normal = [30.0, 25.0],
            }
            t
        })
        .collect()
}

fn batch(ts: &[Transition], obs_dim: usize, free: usize, grip: bool) -> TensorBatch {
    let d = Device::flex();
    let mut x = Vec::new();
    for t in ts {
        x.extend_from_slice(&t.obs[..obs_dim]);
        x.extend_from_slice(&t.desired_goal);
    }
    let b = ts.len();
    let z = |c: usize| Tensor::<2>::zeros([b, c], &d);
    TensorBatch {
        x: Tensor::<2>::from_data(TensorData::new(x, [b, obs_dim + 3]), &d),
        next_x: z(obs_dim + 3),
        action: z(ACT),
        reward: z(1),
        not_done: z(1),
        len: b,
        physics: Some(physics_batch(
            ts.iter().map(Row::own),
            ACT,
            free,
            obs_dim > 10,
            grip,
            &d,
        )),
    }
}

/// The Fetch arm (`assets/fetch/arm.xml`), its workspace and grip site:
/// what fills the records' gripper position and Jacobian here (the actor
/// writes them from its own oracle).
struct Arm {
    model: piper_oracle::Model,
    data: piper_oracle::Data,
    grip_site: usize,
}

fn arm() -> Arm {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/fetch/arm.xml");
    let model = piper_oracle::load(path).expect("arm.xml");
    let grip_site = model.site("robot0:grip").expect("grip site");
    let data = piper_oracle::Data::new(&model);
    Arm {
        model,
        data,
        grip_site,
    }
}

/// Checks ∂penalty/∂a for `cfg` on `b` with central differences of step
/// `h`; returns the term's value. (With a linear PINN the reach term and the
/// residual are quadratic in a, where central differences are exact for any
/// h: a large h keeps f32 rounding out of them.)
fn check(
    name: &str,
    cfg: &PhysicsConfig,
    (family, obs_dim, free): (TaskKind, usize, usize),
    b: &TensorBatch,
    h: f32,
) -> f32 {
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let physics = seeded_init(&d, 7, || {
        Physics::new(cfg, family, false, (obs_dim, ACT, free), &d)
    });
    let rows = b.len;
    let a0: Vec<f32> = (0..rows * ACT).map(|i| 0.5 * wave(i, 0.77)).collect();
    let loss_at = |a: &[f32]| -> f32 {
        let t = Tensor::<2>::from_data(TensorData::new(a.to_vec(), [rows, ACT]), &ad);
        let mut out = Losses::default();
        let l = physics.penalty(b, t, &mut out).expect("penalty");
        scalar(l.inner())
    };
    let a = Tensor::<2>::from_data(TensorData::new(a0.clone(), [rows, ACT]), &ad).require_grad();
    let mut out = Losses::default();
    let loss = physics.penalty(b, a.clone(), &mut out).expect("penalty");
    let value = scalar(loss.clone().inner());
    let g = loss.backward();
    let grad: Vec<f32> = a
        .grad(&g)
        .expect("action grad")
        .into_data()
        .iter::<f32>()
        .collect();
    let gmax = grad.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    assert!(gmax > 0.0, "{name}: the term does not depend on the action");
    let mut worst = 0.0f32;
    for i in 0..a0.len() {
        let mut p = a0.clone();
        p[i] += h;
        let lp = loss_at(&p);
        p[i] -= 2.0 * h;
        let lm = loss_at(&p);
        let fd = (lp - lm) / (2.0 * h);
        worst = worst.max((grad[i] - fd).abs() / gmax);
    }
    println!(
        "{name}: value {value:.4e}, max |∂a autodiff − FD| / max|g| = {worst:.2e} ({} action entries)",
        a0.len()
    );
    assert!(
        worst < 2e-2,
        "{name}: autodiff and finite differences differ by {worst}"
    );
    value
}

fn only(term: &str) -> PhysicsConfig {
    let w = |t: &str| Some(if t == term { 1.0 } else { 0.0 });
    PhysicsConfig {
        enabled: true,
        lambda: Some(1.0),
        pinn_hidden: vec![],
        energy_weight: Some(0.0),
        residual_weight: if term == "residual" { 1.0 } else { 0.0 },
        reach_weight: w("reach"),
        push_weight: w("push"),
        slide_weight: w("slide"),
        grasp_weight: w("grasp"),
        ..PhysicsConfig::default()
    }
}

#[test]
fn every_task_term_has_the_finite_difference_gradient() {
    let mut reach = records(6, 10);
    let mut model = arm();
    // Goals 3 cm from each record's gripper (the term is O(1), not 10²).
    let nv = model.model.nv;
    let (mut jp, mut jr) = (
        nalgebra::Matrix3xX::zeros(nv),
        nalgebra::Matrix3xX::zeros(nv),
    );
    for t in &mut reach {
        let q: Vec<f64> = t.q.iter().map(|&v| f64::from(v)).collect();
        piper_oracle::kinematics::forward(&model.model, &mut model.data, &q).expect("fk");
        piper_oracle::jacobian::site(&model.model, &model.data, model.grip_site, &mut jp, &mut jr)
            .expect("jacobian");
        let x = model.data.site_xpos[model.grip_site];
        for r in 0..3 {
            t.obs[r] = x[r] as f32;
            for c in 0..7 {
                t.grip_jac[r * DOF + c] = jp[(r, c)] as f32;
            }
        }
        t.desired_goal = [x[0] as f32 + 0.03, x[1] as f32 - 0.02, x[2] as f32 + 0.01];
    }
    let b = batch(&reach, 10, 7, true);
    let reach_task = (TaskKind::Reach, 10, 7);
    check("reach", &only("reach"), reach_task, &b, 0.25);
    check(
        "residual (Reach, 7 free dofs)",
        &only("residual"),
        reach_task,
        &b,
        0.25,
    );
    let objects = records(9, 25);
    let b7 = batch(&objects, 25, 7, false);
    check("push", &only("push"), (TaskKind::Push, 25, 7), &b7, 1e-2);
    check("slide", &only("slide"), (TaskKind::Slide, 25, 7), &b7, 1e-2);
    let b9 = batch(&objects, 25, 9, false);
    let pnp = (TaskKind::PickAndPlace, 25, 9);
    let g = check("grasp", &only("grasp"), pnp, &b9, 1e-2);
    assert!(g > 0.0, "the grasp hinge is active on the held rows");
    check(
        "residual (PickAndPlace, 9 free dofs)",
        &only("residual"),
        pnp,
        &b9,
        0.25,
    );
}

#[test]
fn lambda_zero_runs_the_penalty_and_adds_exactly_nothing() {
    let ts = records(9, 25);
    let b = batch(&ts, 25, 7, false);
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let cfg = PhysicsConfig {
        lambda: Some(0.0),
        ..only("push")
    };
    let physics = seeded_init(&d, 7, || {
        Physics::new(&cfg, TaskKind::Push, false, (25, ACT, 7), &d)
    });
    let a = Tensor::<2>::from_data(TensorData::new(vec![0.3f32; 9 * ACT], [9, ACT]), &ad)
        .require_grad();
    let mut out = Losses::default();
    let loss = physics
        .penalty(&b, a.clone(), &mut out)
        .expect("the penalty runs at λ = 0");
    assert_eq!(scalar(loss.clone().inner()), 0.0);
    let grad: Vec<f32> = a
        .grad(&loss.backward())
        .expect("grad")
        .into_data()
        .iter::<f32>()
        .collect();
    assert!(grad.iter().all(|&g| g == 0.0), "{grad:?}");
    // The terms were computed (telemetry), only weighted by 0.
    let names: Vec<&str> = out.0.iter().map(|(k, _)| k.as_ref()).collect();
    assert!(
        names.contains(&"task_push") && names.contains(&"r_norm"),
        "{names:?}"
    );
}
