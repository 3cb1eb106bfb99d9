//! Gripper response of the cartesian controller, to compare with the
//! Gymnasium-Robotics measurements of the spec (§8): cumulative grip-site
//! displacement under constant actions, and drift at zero action.
//!
//! `cargo run --release -p piper-actor --example calibrate [TASK]`

use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset, ResetOverrides};
use piper_actor::env::task::TaskId;

fn run(env: &mut FetchEnv, action: [f64; 4], steps: usize) -> Vec<[f64; 3]> {
    let start = env
        .reset(0, &ResetOverrides::default())
        .expect("reset")
        .observation;
    (0..steps)
        .map(|_| {
            let o = env.step(&action).expect("step").obs.observation;
            [o[0] - start[0], o[1] - start[1], o[2] - start[2]]
        })
        .collect()
}

fn main() {
    let task: TaskId = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "FetchReach-v4".into())
        .parse()
        .expect("task id");
    let mut env = FetchEnv::new(&EnvConfig {
        task,
        control: ControlMode::Cartesian,
        preset: Preset::Gymnasium,
    })
    .expect("env");
    let mut g = env.cartesian_gains();
    let var = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    g.weld_timeconst = var("TC").unwrap_or(g.weld_timeconst);
    g.omega_track = var("OMEGA_TRACK").unwrap_or(g.omega_track);
    g.epsilon = var("EPS").unwrap_or(g.epsilon);
    g.kn = var("KN").unwrap_or(g.kn);
    g.dn = var("DN").unwrap_or(g.dn);
    env.set_cartesian_gains(g);
    println!("{g:?}");
    if std::env::var("TRACE").is_ok() {
        env.reset(0, &ResetOverrides::default()).expect("reset");
        for t in 0..12 {
            let o = env
                .step(&[1.0, 0.0, 0.0, 0.0])
                .expect("step")
                .obs
                .observation;
            let (q, _) = env.state();
            let tau = env.annotation().tau;
            println!(
                "t{t} x {:.3} q {:?} tau {:?}",
                o[0],
                q[..7].iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>(),
                tau.iter()
                    .take(7)
                    .map(|v| format!("{v:.0}"))
                    .collect::<Vec<_>>()
            );
        }
        return;
    }
    for (label, a, axis) in [
        ("a_x=1", [1.0, 0.0, 0.0, 0.0], 0),
        ("a_x=0.5", [0.5, 0.0, 0.0, 0.0], 0),
        ("a_x=0.1", [0.1, 0.0, 0.0, 0.0], 0),
        ("a_y=-1", [0.0, -1.0, 0.0, 0.0], 1),
        ("a_z=-1", [0.0, 0.0, -1.0, 0.0], 2),
    ] {
        let d = run(&mut env, a, 10);
        let s: Vec<String> = d.iter().map(|p| format!("{:.4}", p[axis])).collect();
        println!("{task} {label:8} cumulative: {}", s.join(" "));
    }
    let d = run(&mut env, [0.0; 4], 50);
    let last = d[49];
    println!(
        "{task} a=0 drift after 50 steps: x {:+.4} y {:+.4} z {:+.4} m",
        last[0], last[1], last[2]
    );
    if task.params().has_object || !task.params().block_gripper {
        env.reset(0, &ResetOverrides::default()).expect("reset");
        let mut fingers = Vec::new();
        for a3 in [1.0; 4].iter().chain([-1.0; 8].iter()) {
            let o = env
                .step(&[0.0, 0.0, 0.0, *a3])
                .expect("step")
                .obs
                .observation;
            let i = if o.len() == 25 { 9 } else { 3 };
            fingers.push(format!("{:.4}", o[i]));
        }
        println!(
            "{task} fingers (a3=+1 x4, then -1 x8): {}",
            fingers.join(" ")
        );
    }
}
