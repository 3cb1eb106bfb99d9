//! The rapier scene against the oracle: mass matrix, kinematics, held
//! torques, contact forces, state conversions and determinism.

use nalgebra::{DVector, UnitQuaternion, Vector3};
use piper_actor::env::scene::{ContactRole, Scene, SceneError, SceneOptions};
use piper_oracle::model::{GeomShape, JointKind, Model};
use piper_oracle::{Data, jacobian, lock};
use std::path::PathBuf;

type TestResult = Result<(), Box<dyn std::error::Error>>;

use piper_actor::env::fetch::LOCKED_JOINTS as LOCKED;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// MuJoCo's FetchPush-v4 reset state (full 22/21 layout).
fn push_reset() -> Result<(Vec<f64>, Vec<f64>), Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(root().join("assets/fetch/push_states.json"))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    let get = |k: &str| -> Option<Vec<f64>> {
        v["states"][0][k]
            .as_array()?
            .iter()
            .map(|x| x.as_f64())
            .collect()
    };
    Ok((get("qpos").ok_or("no qpos")?, get("qvel").ok_or("no qvel")?))
}

/// A task model with base, torso and head locked at the Push reset values,
/// and its reset state in the reduced layout.
struct Task {
    model: Model,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
}

fn task(file: &str) -> Result<Task, Box<dyn std::error::Error>> {
    let full = piper_oracle::mjcf::load(root().join("assets/fetch").join(file))?;
    let (mut qpos, mut qvel) = push_reset()?;
    qpos.truncate(full.nq);
    qvel.truncate(full.nv);
    let ids: Vec<usize> = LOCKED
        .iter()
        .map(|n| full.joint(n).ok_or(format!("no joint {n}")))
        .collect::<Result<_, _>>()?;
    let locked = lock::lock_joints(&full, &ids, &qpos)?;
    Ok(Task {
        qpos: locked.qpos_from(&qpos),
        qvel: locked.qvel_from(&qvel),
        model: locked.model,
    })
}

/// splitmix64: a small deterministic generator for test inputs.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A random configuration of the hinge/slide joints (inside their limits,
/// [-π, π] if unlimited; fingers in [0.005, 0.045]); other entries from `base`.
fn random_arm(model: &Model, base: &[f64], rng: &mut Rng) -> Vec<f64> {
    let mut q = base.to_vec();
    for j in &model.joints {
        let (lo, hi) = match j.kind {
            JointKind::Slide => (0.005, 0.045),
            JointKind::Hinge if j.limited => (j.range[0], j.range[1]),
            JointKind::Hinge => (-std::f64::consts::PI, std::f64::consts::PI),
            _ => continue,
        };
        q[j.qpos_adr] = rng.uniform(lo, hi);
    }
    q
}

/// Number of robot (hinge/slide) dofs; they come first in the Fetch models.
fn robot_nv(model: &Model) -> usize {
    model
        .joints
        .iter()
        .filter(|j| matches!(j.kind, JointKind::Hinge | JointKind::Slide))
        .count()
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Random arm configurations for which one step from rest touches nothing.
fn free_configs(
    scene: &mut Scene,
    t: &Task,
    rng: &mut Rng,
    n: usize,
) -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> {
    let zero = vec![0.0; t.model.nv];
    let mut out = Vec::new();
    for _ in 0..200 {
        let q = random_arm(&t.model, &t.qpos, rng);
        scene.set_state(&q, &zero)?;
        scene.step();
        if scene.contacts().robot.is_empty() {
            out.push(q);
            if out.len() == n {
                return Ok(out);
            }
        }
    }
    Err("too few contact-free configurations".into())
}

#[test]
fn mass_matrix_matches_oracle() -> TestResult {
    for file in ["push.xml", "reach.xml"] {
        let t = task(file)?;
        let mut scene = Scene::build(&t.model, &SceneOptions::default())?;
        let nr = robot_nv(&t.model);
        assert_eq!(scene.robot_dofs(), (0..nr).collect::<Vec<_>>());
        let mut data = Data::new(&t.model);
        let mut rng = Rng(1);
        let zero = vec![0.0; t.model.nv];
        let mut configs = vec![t.qpos.clone()];
        configs.extend((0..6).map(|_| random_arm(&t.model, &t.qpos, &mut rng)));
        let mut worst: f64 = 0.0;
        for q in &configs {
            scene.set_state(q, &zero)?;
            let m = scene.robot_mass_matrix();
            piper_oracle::evaluate(&t.model, &mut data, q, &zero)?;
            let reference = data.mass_matrix.view((0, 0), (nr, nr)).into_owned();
            let err =
                max_abs((&m - &reference).iter().copied()) / max_abs(reference.iter().copied());
            worst = worst.max(err);
        }
        // Also after stepping (the body Jacobians follow the integrated q).
        scene.set_state(&t.qpos, &t.qvel)?;
        for _ in 0..20 {
            scene.step();
        }
        let (mut q, mut v) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
        scene.state(&mut q, &mut v)?;
        piper_oracle::evaluate(&t.model, &mut data, &q, &v)?;
        let reference = data.mass_matrix.view((0, 0), (nr, nr)).into_owned();
        let m = scene.robot_mass_matrix();
        let after = max_abs((&m - &reference).iter().copied()) / max_abs(reference.iter().copied());
        println!(
            "{file}: max |M_rapier − M_oracle| / max |M| = {worst:.2e} (7 configs), {after:.2e} after 20 steps"
        );
        assert!(worst < 1e-12, "{file}: mass matrix error {worst:e}");
        assert!(
            after < 1e-10,
            "{file}: mass matrix error after steps {after:e}"
        );
    }
    Ok(())
}

fn quat_distance(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.coords - b.coords;
    let s = a.coords + b.coords;
    max_abs(d.iter().copied()).min(max_abs(s.iter().copied()))
}

#[test]
fn body_poses_match_oracle_kinematics() -> TestResult {
    let t = task("push.xml")?;
    let mut scene = Scene::build(&t.model, &SceneOptions::default())?;
    let mut data = Data::new(&t.model);
    let mut rng = Rng(2);
    let mut worst: f64 = 0.0;
    let check = |scene: &Scene, data: &Data, worst: &mut f64| -> TestResult {
        for b in 1..t.model.bodies.len() {
            let (p, q) = scene.body_pose(b).ok_or("no pose")?;
            let e =
                max_abs((p - data.xpos[b]).iter().copied()).max(quat_distance(&q, &data.xquat[b]));
            *worst = worst.max(e);
        }
        Ok(())
    };
    for k in 0..6 {
        let mut q = if k == 0 {
            t.qpos.clone()
        } else {
            random_arm(&t.model, &t.qpos, &mut rng)
        };
        // A random object pose too.
        let a = t.model.joints[t.model.joint("object0:joint").ok_or("no object")?].qpos_adr;
        if k > 0 {
            let r = UnitQuaternion::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            );
            q[a..a + 7].copy_from_slice(&[
                rng.uniform(1.0, 1.5),
                rng.uniform(0.5, 1.0),
                rng.uniform(0.45, 0.6),
                r.w,
                r.i,
                r.j,
                r.k,
            ]);
        }
        scene.set_state(&q, &vec![0.0; t.model.nv])?;
        piper_oracle::kinematics::forward(&t.model, &mut data, &q)?;
        check(&scene, &data, &mut worst)?;
    }
    // After stepping: the poses follow the integrated state.
    scene.set_state(&t.qpos, &t.qvel)?;
    for _ in 0..30 {
        scene.step();
    }
    let (mut q, mut v) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
    scene.state(&mut q, &mut v)?;
    piper_oracle::kinematics::forward(&t.model, &mut data, &q)?;
    check(&scene, &data, &mut worst)?;
    println!("max body pose error (position m / quaternion) = {worst:.2e}");
    assert!(worst < 1e-12, "body pose error {worst:e}");
    Ok(())
}

/// Robot block of `qfrc_bias − qfrc_spring`, the torque that holds a state
/// still up to damping (the scene adds the spring, rapier the damping).
fn holding_torque(
    t: &Task,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    piper_oracle::evaluate(&t.model, data, q, v)?;
    let nr = robot_nv(&t.model);
    Ok((0..nr)
        .map(|i| data.qfrc_bias[i] - data.qfrc_spring[i])
        .collect())
}

/// max |Δq̇/dt| of the robot dofs over one step holding `tau` from (q, v), and
/// MuJoCo-Euler's Δq̇/dt = (M + dt·D)⁻¹ (τ + qfrc_passive − qfrc_bias).
fn one_step_acceleration(
    scene: &mut Scene,
    t: &Task,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<(DVector<f64>, DVector<f64>), Box<dyn std::error::Error>> {
    let nr = tau.len();
    scene.set_state(q, v)?;
    scene.apply_joint_torques(tau)?;
    scene.step();
    let (mut q1, mut v1) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
    scene.state(&mut q1, &mut v1)?;
    let dt = scene.dt();
    let rapier = DVector::from_fn(nr, |i, _| (v1[i] - v[i]) / dt);
    piper_oracle::evaluate(&t.model, data, q, v)?;
    let mut a = data.mass_matrix.view((0, 0), (nr, nr)).into_owned();
    for i in 0..nr {
        a[(i, i)] += dt * t.model.dofs[i].damping;
    }
    let f = DVector::from_fn(nr, |i, _| tau[i] + data.qfrc_passive[i] - data.qfrc_bias[i]);
    let mujoco = a.lu().solve(&f).ok_or("singular M")?;
    Ok((rapier, mujoco))
}

#[test]
fn holding_bias_keeps_the_arm_still() -> TestResult {
    let t = task("push.xml")?;
    let mut data = Data::new(&t.model);
    for substeps in [1, 4] {
        let opts = SceneOptions {
            substeps,
            ..SceneOptions::default()
        };
        let mut scene = Scene::build(&t.model, &opts)?;
        let mut rng = Rng(3);
        let configs = free_configs(&mut scene, &t, &mut rng, 6)?;
        let zero = vec![0.0; t.model.nv];
        let (mut still, mut moving_err, mut moving_scale): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for q in &configs {
            let tau = holding_torque(&t, &mut data, q, &zero)?;
            let (acc, _) = one_step_acceleration(&mut scene, &t, &mut data, q, &zero, &tau)?;
            assert!(scene.contacts().robot.is_empty());
            still = still.max(acc.amax());
            // q̇ ≠ 0: the bias (Coriolis + gravity) at (q, q̇) is held; what is
            // left is the implicit damping (and, with substeps, the velocity
            // terms' change between them; the scene treats them explicitly, as
            // MuJoCo's Euler step does).
            let mut v = zero.clone();
            for x in v.iter_mut().take(robot_nv(&t.model)) {
                *x = rng.uniform(-1.0, 1.0);
            }
            let tau = holding_torque(&t, &mut data, q, &v)?;
            let (acc, expected) = one_step_acceleration(&mut scene, &t, &mut data, q, &v, &tau)?;
            moving_err = moving_err.max((&acc - &expected).amax());
            moving_scale = moving_scale.max(expected.amax());
        }
        println!(
            "substeps {substeps}: q̇ = 0: max |Δq̇/dt| = {still:.2e} rad/s²; \
             q̇ ~ U(-1,1): max |Δq̇/dt − MuJoCo Euler| = {moving_err:.3e} (max |expected| {moving_scale:.3e})"
        );
        let bound = if substeps == 1 { 1e-9 } else { 1e-3 };
        assert!(
            still < bound,
            "substeps {substeps}: arm accelerates by {still:e}"
        );
        // One substep is MuJoCo's Euler step to rounding (before the explicit
        // Coriolis forces of 2026-12-25: 8.3e-2 against 35 rad/s²).
        let rel = if substeps == 1 { 1e-10 } else { 0.05 };
        assert!(
            moving_err < rel * moving_scale.max(1.0),
            "substeps {substeps}: velocity-term error {moving_err:e}"
        );
    }
    Ok(())
}

#[test]
fn block_rests_on_the_table() -> TestResult {
    let t = task("push.xml")?;
    let mut data = Data::new(&t.model);
    let a = t.model.joints[t.model.joint("object0:joint").ok_or("no object")?].qpos_adr;
    let cases = [
        (SceneOptions::default(), 2.0),
        (SceneOptions::paper(), 0.1),
        (
            SceneOptions {
                substeps: 4,
                ..SceneOptions::default()
            },
            2.0,
        ),
    ];
    for (opts, mass) in cases {
        let mut scene = Scene::build(&t.model, &opts)?;
        let mut rng = Rng(4);
        let q0 = free_configs(&mut scene, &t, &mut rng, 1)?.remove(0);
        let zero = vec![0.0; t.model.nv];
        scene.set_state(&q0, &zero)?;
        let (mut q, mut v) = (q0.clone(), zero.clone());
        let (mut sum, mut n) = (0.0, 0);
        for k in 0..300 {
            let tau = holding_torque(&t, &mut data, &q, &v)?;
            scene.apply_joint_torques(&tau)?;
            scene.step();
            scene.state(&mut q, &mut v)?;
            let c = scene.contacts();
            assert!(c.robot.is_empty(), "the arm touched something");
            assert_eq!(c.robot_on_object, Vector3::zeros());
            if k >= 250 {
                sum += c.object_table_normal;
                n += 1;
            }
        }
        let normal = sum / n as f64;
        let mg = mass * 9.81;
        println!(
            "object {mass} kg, {} substep(s): table normal force {normal:.6} N (m·g = {mg:.4} N), \
             block bottom {:.2e} m below the table top",
            scene.substeps(),
            0.425 - q[a + 2]
        );
        assert!(
            (normal - mg).abs() < 0.01 * mg,
            "normal force {normal} vs {mg}"
        );
    }
    Ok(())
}

#[test]
fn state_round_trip() -> TestResult {
    let t = task("push.xml")?;
    let mut scene = Scene::build(&t.model, &SceneOptions::default())?;
    let mut rng = Rng(5);
    let a = t.model.joints[t.model.joint("object0:joint").ok_or("no object")?].qpos_adr;
    let d = t.model.joints[t.model.joint("object0:joint").ok_or("no object")?].dof_adr;
    let mut worst: f64 = 0.0;
    for k in 0..20 {
        let mut q = random_arm(&t.model, &t.qpos, &mut rng);
        let mut v: Vec<f64> = (0..t.model.nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
        if k == 0 {
            q = t.qpos.clone();
            v = t.qvel.clone();
        } else {
            let r = UnitQuaternion::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            );
            q[a..a + 7].copy_from_slice(&[1.2, 0.7, 0.5, r.w, r.i, r.j, r.k]);
        }
        scene.set_state(&q, &v)?;
        let (mut q1, mut v1) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
        scene.state(&mut q1, &mut v1)?;
        assert_eq!(q1, q, "qpos must read back exactly");
        assert_eq!(v1[..d], v[..d], "robot qvel must read back exactly");
        for i in d..d + 6 {
            worst = worst.max((v1[i] - v[i]).abs() / v[i].abs().max(1.0));
        }
    }
    println!("object qvel round trip: max relative error {worst:.2e}");
    assert!(worst < 1e-15, "object velocity conversion error {worst:e}");

    // An object with an off-centre COM and a non-diagonal inertia: the rapier
    // body frame (principal axes at the COM) differs from the body frame.
    let mut m = t.model.clone();
    let ob = t.model.body("object0").ok_or("no object body")?;
    m.bodies[ob].ipos = Vector3::new(0.004, -0.003, 0.002);
    let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5)
        .to_rotation_matrix()
        .into_inner();
    m.bodies[ob].inertia =
        r * nalgebra::Matrix3::from_diagonal(&Vector3::new(6e-4, 8e-4, 1e-3)) * r.transpose();
    let mut skew = Scene::build(&m, &SceneOptions::default())?;
    let mut data = Data::new(&m);
    let mut worst_pose: f64 = 0.0;
    worst = 0.0;
    for _ in 0..10 {
        let mut q = random_arm(&m, &t.qpos, &mut rng);
        let rq = UnitQuaternion::from_euler_angles(
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        );
        q[a..a + 7].copy_from_slice(&[1.2, 0.7, 0.5, rq.w, rq.i, rq.j, rq.k]);
        let v: Vec<f64> = (0..m.nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
        skew.set_state(&q, &v)?;
        let (mut q1, mut v1) = (vec![0.0; m.nq], vec![0.0; m.nv]);
        skew.state(&mut q1, &mut v1)?;
        for i in 0..m.nq {
            worst = worst.max((q1[i] - q[i]).abs());
        }
        for i in 0..m.nv {
            worst = worst.max((v1[i] - v[i]).abs() / v[i].abs().max(1.0));
        }
        piper_oracle::kinematics::forward(&m, &mut data, &q)?;
        let (p, rq1) = skew.body_pose(ob).ok_or("no pose")?;
        worst_pose = worst_pose
            .max((p - data.xpos[ob]).amax())
            .max(quat_distance(&rq1, &data.xquat[ob]));
    }
    println!("off-centre object: state round trip {worst:.2e}, body pose {worst_pose:.2e}");
    assert!(worst < 1e-14 && worst_pose < 1e-14);

    // The paper preset (mass override) keeps the same layout.
    let mut paper = Scene::build(&t.model, &SceneOptions::paper())?;
    paper.set_state(&t.qpos, &t.qvel)?;
    let (mut q1, mut v1) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
    paper.state(&mut q1, &mut v1)?;
    assert_eq!(q1, t.qpos);

    // Input errors.
    assert!(matches!(
        scene.set_state(&t.qpos[1..], &t.qvel),
        Err(SceneError::Dimension { .. })
    ));
    let mut bad = t.qpos.clone();
    bad[2] = f64::NAN;
    assert!(matches!(
        scene.set_state(&bad, &t.qvel),
        Err(SceneError::NonFinite { .. })
    ));
    assert!(scene.apply_joint_torques(&[0.0; 3]).is_err());
    assert!(scene.state(&mut [0.0; 3], &mut v1).is_err());
    Ok(())
}

fn bits(q: &[f64], v: &[f64]) -> Vec<u64> {
    q.iter().chain(v).map(|x| x.to_bits()).collect()
}

/// 200 steps with a fixed pseudo-random torque sequence; the states' bits.
fn trajectory(
    scene: &mut Scene,
    t: &Task,
    steps: usize,
) -> Result<Vec<Vec<u64>>, Box<dyn std::error::Error>> {
    let mut rng = Rng(6);
    let nr = robot_nv(&t.model);
    let (mut q, mut v) = (vec![0.0; t.model.nq], vec![0.0; t.model.nv]);
    let mut out = Vec::new();
    for _ in 0..steps {
        let tau: Vec<f64> = (0..nr).map(|_| rng.uniform(-20.0, 20.0)).collect();
        scene.apply_joint_torques(&tau)?;
        scene.step();
        scene.state(&mut q, &mut v)?;
        out.push(bits(&q, &v));
    }
    Ok(out)
}

#[test]
fn trajectories_are_bitwise_reproducible() -> TestResult {
    let t = task("push.xml")?;
    let mut a = Scene::build(&t.model, &SceneOptions::default())?;
    let mut b = Scene::build(&t.model, &SceneOptions::default())?;
    a.set_state(&t.qpos, &t.qvel)?;
    b.set_state(&t.qpos, &t.qvel)?;
    let ta = trajectory(&mut a, &t, 200)?;
    let tb = trajectory(&mut b, &t, 200)?;
    assert_eq!(ta, tb, "two scenes diverged");
    // The trajectory is not trivial: the arm and fingers moved.
    assert_ne!(ta[0], ta[199]);

    // Resetting the used scene reproduces the fresh one.
    a.set_state(&t.qpos, &t.qvel)?;
    assert_eq!(
        trajectory(&mut a, &t, 200)?,
        ta,
        "reset is not reproducible"
    );

    // Snapshot in the middle, continue, restore, continue again.
    a.set_state(&t.qpos, &t.qvel)?;
    let _ = trajectory(&mut a, &t, 50)?;
    let snap = a.snapshot();
    let first = trajectory(&mut a, &t, 100)?;
    a.restore(&snap);
    let second = trajectory(&mut a, &t, 100)?;
    assert_eq!(first, second, "snapshot/restore is not exact");
    Ok(())
}

/// At the Push reset pose (fingers on the table, opened to 1 cm so they are
/// off their limits) with q̇ = 0 and only half the bias held, the arm sags
/// onto the table; over one 1-substep step the contact forces must account
/// for the rest: (M + dt·D) (Δq̇/dt − a_free) = Σ Jᵀ f over the reported
/// contacts, a_free = MuJoCo-Euler's contact-free acceleration.
#[test]
fn reported_contact_forces_explain_the_motion() -> TestResult {
    let t = task("push.xml")?;
    let mut scene = Scene::build(&t.model, &SceneOptions::default())?;
    let mut data = Data::new(&t.model);
    let nr = robot_nv(&t.model);
    let mut q = t.qpos.clone();
    for name in [
        "robot0:r_gripper_finger_joint",
        "robot0:l_gripper_finger_joint",
    ] {
        q[t.model.joints[t.model.joint(name).ok_or("no finger")?].qpos_adr] = 0.01;
    }
    let zero = vec![0.0; t.model.nv];
    let tau: Vec<f64> = holding_torque(&t, &mut data, &q, &zero)?
        .iter()
        .map(|x| 0.5 * x)
        .collect();
    let (acc, free) = one_step_acceleration(&mut scene, &t, &mut data, &q, &zero, &tau)?;
    let report = scene.contacts().clone();
    assert!(
        !report.robot.is_empty(),
        "the fingers should press on the table"
    );
    assert!(
        report
            .robot
            .iter()
            .all(|c| c.other == ContactRole::Environment)
    );
    let fingers = scene.finger_bodies().to_vec();
    assert_eq!(fingers.len(), 2);
    piper_oracle::evaluate(&t.model, &mut data, &q, &zero)?;
    let mut qfrc = vec![0.0; t.model.nv];
    for c in &report.robot {
        jacobian::apply_force(
            &t.model,
            &data,
            c.body,
            &c.point,
            &c.force,
            &Vector3::zeros(),
            &mut qfrc,
        )?;
    }
    let mut a = data.mass_matrix.view((0, 0), (nr, nr)).into_owned();
    for i in 0..nr {
        a[(i, i)] += scene.dt() * t.model.dofs[i].damping;
    }
    let lhs: DVector<f64> = &a * (&acc - &free);
    let rhs = DVector::from_fn(nr, |i, _| qfrc[i]);
    let err = (&lhs - &rhs).amax() / rhs.amax();
    let normal: f64 = report.robot.iter().map(|c| c.normal_force).sum();
    println!(
        "{} finger–table contacts, Σ normal {normal:.3} N; |(M + dtD)(q̈ − a_free) − Σ Jᵀf| / |Σ Jᵀf| = {err:.2e}",
        report.robot.len()
    );
    assert!(err < 1e-8, "contact generalized forces mismatch: {err:e}");
    // The normal force is along the reported normal, friction is within the cone.
    for c in &report.robot {
        let fnormal = c.force.dot(&c.normal);
        let tangential = (c.force - c.normal * fnormal).norm();
        assert!((fnormal - c.normal_force).abs() <= 1e-9 * c.normal_force.max(1.0));
        assert!(tangential <= 1.0 * c.normal_force * (1.0 + 1e-9) + 1e-9);
    }
    Ok(())
}

/// The robot pushing the block: Newton's third law between the report's
/// robot-side forces and `robot_on_object`, and finger normal forces.
#[test]
fn robot_on_object_is_the_reaction_of_the_robot_contacts() -> TestResult {
    let t = task("push.xml")?;
    let mut scene = Scene::build(&t.model, &SceneOptions::default())?;
    let mut data = Data::new(&t.model);
    let zero = vec![0.0; t.model.nv];
    // Put the block between the open fingers: 1.5 cm below the grip site.
    let mut q = t.qpos.clone();
    for name in [
        "robot0:r_gripper_finger_joint",
        "robot0:l_gripper_finger_joint",
    ] {
        q[t.model.joints[t.model.joint(name).ok_or("no finger")?].qpos_adr] = 0.04;
    }
    piper_oracle::kinematics::forward(&t.model, &mut data, &q)?;
    let grip = data.site_xpos[t.model.site("robot0:grip").ok_or("no grip")?];
    let a = t.model.joints[t.model.joint("object0:joint").ok_or("no object")?].qpos_adr;
    q[a] = grip.x;
    q[a + 1] = grip.y;
    q[a + 2] = 0.425;
    scene.set_state(&q, &zero)?;
    // Close the fingers on it.
    let nr = robot_nv(&t.model);
    let (mut qs, mut vs) = (q.clone(), zero.clone());
    let mut touched = false;
    for _ in 0..200 {
        let mut tau = holding_torque(&t, &mut data, &qs, &vs)?;
        tau[nr - 2] -= 200.0;
        tau[nr - 1] -= 200.0;
        scene.apply_joint_torques(&tau)?;
        scene.step();
        scene.state(&mut qs, &mut vs)?;
        let c = scene.contacts();
        let on_robot: Vector3<f64> = c
            .robot
            .iter()
            .filter(|r| r.other == ContactRole::Object)
            .map(|r| r.force)
            .sum();
        assert!((on_robot + c.robot_on_object).norm() <= 1e-9 * on_robot.norm().max(1.0));
        if c.finger_object_normal.iter().all(|&f| f > 1.0) {
            touched = true;
        }
    }
    let c = scene.contacts();
    println!(
        "finger–object normal forces {:?} N, robot on object {:?} N",
        c.finger_object_normal,
        c.robot_on_object.as_slice()
    );
    assert!(touched, "both fingers should squeeze the block");
    Ok(())
}

#[test]
fn unsupported_models_are_errors() -> TestResult {
    let t = task("push.xml")?;
    let mut m = t.model.clone();
    m.geoms[t.model.geom("object0").ok_or("no geom")?].shape = GeomShape::Mesh(0);
    assert!(matches!(
        Scene::build(&m, &SceneOptions::default()),
        Err(SceneError::Unsupported(_))
    ));
    let opts = SceneOptions {
        dt: Some(0.0),
        ..SceneOptions::default()
    };
    assert!(matches!(
        Scene::build(&t.model, &opts),
        Err(SceneError::Options(_))
    ));
    let opts = SceneOptions {
        substeps: 0,
        ..SceneOptions::default()
    };
    assert!(Scene::build(&t.model, &opts).is_err());
    let mut m = t.model.clone();
    let b = t.model.body("robot0:wrist_roll_link").ok_or("no body")?;
    m.bodies[b].mass = 0.0;
    m.bodies[b].inertia = nalgebra::Matrix3::zeros();
    m.bodies[t.model.body("robot0:gripper_link").ok_or("no body")?].mass = 0.0;
    assert!(matches!(
        Scene::build(&m, &SceneOptions::default()),
        Err(SceneError::MassProperties { .. })
    ));
    // The unlocked model: base_link has three slide joints.
    let full = piper_oracle::mjcf::load(root().join("assets/fetch/push.xml"))?;
    assert!(matches!(
        Scene::build(&full, &SceneOptions::default()),
        Err(SceneError::Unsupported(_))
    ));
    Ok(())
}
