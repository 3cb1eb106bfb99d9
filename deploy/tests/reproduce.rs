//! `piper reproduce` end to end: the aggregation on hand-made run
//! directories with known N95, d_final, σ and IQM; an interrupted `smoke`
//! reproduction resumed to the same results.json as an uninterrupted one;
//! a `smoke` reproduction writing report.md, results.json and plots; clear
//! errors for bad names.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piper-repro-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn piper(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_piper"));
    c.arg("reproduce").args(args);
    c
}

fn run(args: &[&str], out: &Path) -> Output {
    piper(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run piper reproduce")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

const HEADER: &str = "env_steps,updates,wall_s,success_rate,final_distance_mm,mean_return,replay_size,action_smoothness,gripper_jerk,energy_j";

/// A finished FetchReach SAC run of 11 000 steps, evaluated every 1000 steps
/// (12 rows) with the success rates `success`; the last row's distance is
/// `d_final` mm.
fn hand_made_run(dir: &Path, success: &[f64], d_final: f64, seed: u64) {
    std::fs::create_dir_all(dir).expect("mkdir");
    std::fs::write(
        dir.join("config.toml"),
        "[run]\ntask = \"FetchReach-v4\"\nalgo = \"sac\"\nsteps = 11000\n",
    )
    .expect("config");
    std::fs::write(
        dir.join("summary.json"),
        "{\"env_steps\": 11000, \"wall_s\": 5.0}\n",
    )
    .expect("summary");
    let mut csv = format!("{HEADER}\n");
    for (k, s) in success.iter().enumerate() {
        let d = if k + 1 == success.len() {
            d_final
        } else {
            300.0
        };
        csv.push_str(&format!(
            "{},{k},1.0,{s:.4},{d:.2},-10.0,0,{},{},{}\n",
            1000 * k,
            0.01 * seed as f64,
            2.0,
            10.0 * seed as f64
        ));
    }
    std::fs::write(dir.join("metrics.csv"), csv).expect("metrics");
}

fn find(items: &Value, pred: impl Fn(&Value) -> bool) -> &Value {
    items
        .as_array()
        .expect("array")
        .iter()
        .find(|v| pred(v))
        .expect("an item")
}

#[test]
fn aggregation_of_hand_made_runs_has_the_known_values() {
    let out = tmp("hand");
    // Baseline seeds 1..=8: 0.5 before evaluation k = seed, 0.96 from there
    // (N95 = 1000·seed), then the final success below; d_final = 10·seed mm.
    let finals = [1.0, 0.0, 0.7, 0.2, 0.6, 0.3, 0.5, 0.4];
    for seed in 1..=8u64 {
        let mut s: Vec<f64> = (0..12)
            .map(|k| if k < seed as usize { 0.5 } else { 0.96 })
            .collect();
        s[11] = finals[seed as usize - 1];
        let dir = out.join(format!("runs/FetchReach-v4-sac-baseline-{seed}"));
        hand_made_run(&dir, &s, 10.0 * seed as f64, seed);
        // PIPER: 0.9 throughout (never 95 %), σ = 0.
        let dir = out.join(format!("runs/FetchReach-v4-sac-piper-{seed}"));
        hand_made_run(&dir, &[0.9; 12], 20.0, seed);
    }
    let args = [
        "--report-only",
        "--table",
        "reach",
        "--algos",
        "sac",
        "--variants",
        "baseline,piper,lambda0",
        "--seeds",
        "1,2,3,4,5,6,7,8",
    ];
    ok(&run(&args, &out));
    let r = json(&out.join("results.json"));

    // One run by hand: seed 1's last 10 evaluations are nine 96 % and one
    // 100 %: mean 96.4, squares 9·0.16 + 12.96 = 14.4, σ = √(14.4/9).
    let run1 = find(&r["runs"], |v| v["name"] == "FetchReach-v4-sac-baseline-1");
    let m = &run1["metrics"];
    assert_eq!(run1["status"], "finished");
    assert_eq!(m["n95_steps"], 1000);
    assert!(close(f(&m["success_pct"]), 100.0));
    assert!(close(f(&m["final_distance_mm"]), 10.0));
    assert!(close(f(&m["sigma_pp"]), 1.6f64.sqrt()), "{m}");
    assert!(close(f(&m["energy_j"]), 10.0));
    assert_eq!(m["evaluations"], 12);

    let cell = |variant: &str| find(&r["cells"], |c| c["variant"] == variant);
    let base = cell("baseline");
    assert_eq!(base["seeds"].as_array().map(Vec::len), Some(8));
    // Final successes sorted: 0, 20, 30, 40, 50, 60, 70, 100 (%); the IQM
    // drops two at each end: (30 + 40 + 50 + 60) / 4 = 45; the mean is 46.25.
    let s = &base["success_pct"];
    assert!(close(f(&s["iqm"]["point"]), 45.0), "{s}");
    assert!(close(f(&s["mean"]), 46.25), "{s}");
    let (lo, hi) = (f(&s["iqm"]["low"]), f(&s["iqm"]["high"]));
    assert!(lo <= 45.0 && 45.0 <= hi && lo < hi, "{s}");
    // N95 = 1000·seed: IQM of 3000..6000 = 4500, mean 4500.
    assert!(close(f(&base["n95_steps"]["iqm"]["point"]), 4500.0));
    assert_eq!(base["n95_reached"], 8);
    // d_final 10..80 mm: mean 45.
    assert!(close(f(&base["final_distance_mm"]["mean"]), 45.0));

    let piper = cell("piper");
    assert_eq!(piper["n95_reached"], 0);
    assert!(
        close(f(&piper["n95_steps"]["mean"]), 11000.0),
        "never: the budget"
    );
    assert!(close(f(&piper["sigma_pp"]["mean"]), 0.0));
    let lambda0 = cell("lambda0");
    assert_eq!(lambda0["seeds"].as_array().map(Vec::len), Some(0));
    assert!(lambda0["success_pct"].is_null(), "not run: no number");

    // PIPER vs baseline: success 90 % everywhere against an IQM of 45 %.
    let cmp = find(&r["comparisons"], |c| c["task"] == "FetchReach-v4");
    let claim = |metric: &str| find(&cmp["claims"], |c| c["metric"] == metric);
    assert_eq!(claim("success_pct")["verdict"], "holds");
    assert!(close(f(&claim("success_pct")["difference"]["point"]), 45.0));
    assert_eq!(claim("n95_steps")["verdict"], "does not hold");
    assert_eq!(claim("sigma_pp")["verdict"], "holds");
    assert!(cmp["gain_n95_pct"].is_null(), "PIPER never reached 95 %");
    assert!(close(
        f(&cmp["gain_success_pct"]),
        100.0 * (90.0 - 46.25) / 46.25
    ));

    // Deterministic: the same runs, the same file.
    let first = std::fs::read_to_string(out.join("results.json")).expect("results");
    ok(&run(&args, &out));
    let second = std::fs::read_to_string(out.join("results.json")).expect("results");
    assert_eq!(first, second);

    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("> 11000 (0/8 reached)"), "{report}");
    // The IQM column is censored the same way: no seed reached 95 %.
    assert!(
        report.contains("> 11000 (0/8 reached) | > 11000 |"),
        "{report}"
    );
    assert!(report.contains("| SAC (FetchReach-v4) | PIPER λ=0 | 0 of 8 | not run | not run |"));
    assert!(report.contains("not given here"));
    assert!(report.contains("- commit: "));
    // Hand-written configurations are not the budget's: the report says so.
    assert!(
        report.contains("runs whose configuration is not this budget's")
            && report.contains("FetchReach-v4-sac-baseline-1,"),
        "{report}"
    );

    // Training into these directories would mix budgets: a clear error.
    let o = run(&args[1..], &out);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another configuration"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

const RESUME: [&str; 10] = [
    "--budget",
    "smoke",
    "--table",
    "reach",
    "--algos",
    "sac",
    "--variants",
    "baseline,piper",
    "--seeds",
    "42",
];

#[test]
fn an_interrupted_smoke_reproduction_resumes_to_the_same_results() {
    let (whole, split) = (tmp("whole"), tmp("split"));
    ok(&run(&RESUME, &whole));

    let mut child = piper(&RESUME)
        .arg("--out")
        .arg(&split)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start piper reproduce");
    // Interrupt when the first run has finished and the second has a
    // checkpoint (or, on a slow poll, has finished as well).
    let first = split.join("runs/FetchReach-v4-sac-baseline-42");
    let second = split.join("runs/FetchReach-v4-sac-piper-42");
    let t0 = Instant::now();
    while !(first.join("summary.json").exists()
        && (second.join("checkpoint").exists() || second.join("summary.json").exists()))
    {
        assert!(t0.elapsed() < Duration::from_secs(300), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let status = child.wait().expect("wait");
    assert!(
        !status.success(),
        "an interrupted reproduction is no success"
    );
    let partial = json(&split.join("results.json"));
    assert_eq!(
        find(&partial["runs"], |v| v["name"]
            == "FetchReach-v4-sac-baseline-42")["status"],
        "finished"
    );

    let o = run(&RESUME, &split);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("finished=1") || log.contains("finished=2"),
        "finished runs are skipped: {log}"
    );
    if log.contains("finished=1") {
        assert!(log.contains("resume=true"), "the second run resumes: {log}");
    }
    // Everything but the commit the two were written at (a commit between
    // them changes it; the runs' results must not).
    let results = |dir: &Path| {
        let mut v: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("results.json")).expect("results"),
        )
        .expect("json");
        v.as_object_mut().expect("object").remove("commit");
        v
    };
    assert_eq!(
        results(&whole),
        results(&split),
        "resumed and uninterrupted reproductions differ"
    );
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&split);
}

#[test]
fn a_smoke_reproduction_writes_report_results_and_plots() {
    let out = tmp("smoke");
    let args = [
        "--budget",
        "smoke",
        "--algos",
        "ppo,tqc",
        "--env-physics",
        "gymnasium",
        "--variants",
        "baseline,piper",
        "--jobs",
        "2",
    ];
    ok(&run(&args, &out));
    let r = json(&out.join("results.json"));
    let runs = r["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 8, "PPO on Reach and TQC on 3 tasks, 2 variants");
    for run in runs {
        assert_eq!(run["status"], "finished", "{run}");
        assert_eq!(run["seed"], 42, "smoke's default seed");
        assert_eq!(
            run["env_physics"],
            piper_actor::env::PHYSICS_REVISION,
            "{run}"
        );
        let m = &run["metrics"];
        for k in ["action_smoothness", "gripper_jerk", "energy_j"] {
            assert!(f(&m[k]) >= 0.0, "{k}: {m}");
        }
        let name = run["name"].as_str().expect("name");
        let csv = std::fs::read_to_string(out.join("runs").join(name).join("metrics.csv"))
            .expect("metrics.csv");
        assert!(csv.starts_with(HEADER), "{csv}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(
        report.contains(&format!(
            "- env physics: revision {}: 8 finished runs\n",
            piper_actor::env::PHYSICS_REVISION
        )),
        "every run records the env physics it was trained on: {report}"
    );
    assert!(
        !report.contains("configuration is not this budget's"),
        "{report}"
    );
    for s in [
        "## Table 2: FetchReach",
        "## Table 3: contact tasks, TQC+HER",
        "FetchReachDense-v4",
        "- command: `piper reproduce",
        "plots/FetchPush-v4.svg",
    ] {
        assert!(report.contains(s), "{s}: {report}");
    }
    for task in [
        "FetchReachDense-v4",
        "FetchPush-v4",
        "FetchSlide-v4",
        "FetchPickAndPlace-v4",
    ] {
        let png = std::fs::read(out.join(format!("plots/{task}.png"))).expect("png");
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 1000,
            "{task}.png"
        );
        let svg = std::fs::read_to_string(out.join(format!("plots/{task}.svg"))).expect("svg");
        let doc = roxmltree::Document::parse(&svg).expect("the SVG is XML");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(svg.contains("PIPER"), "legend");
    }
    // Rerun: everything finished, nothing trained, the same results.
    let before = std::fs::read_to_string(out.join("results.json")).expect("results");
    let o = run(&args, &out);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("to_run=0"));
    let after = std::fs::read_to_string(out.join("results.json")).expect("results");
    assert_eq!(before, after);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_names_are_clear_errors() {
    let out = tmp("bad");
    for (args, want) in [
        (
            &["--variants", "baseline,pipr"][..],
            "baseline, piper, lambda0, residual_only, task_only",
        ),
        (&["--budget", "huge"][..], "smoke, cpu, paper"),
        (&["--table", "push"][..], "reach, contact, all"),
    ] {
        let o = run(args, &out);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!out.exists(), "nothing written");
}

/// `piper plot` draws labelled groups of `metrics.csv` files with the
/// reproduction's figure code; bad series name what is wrong.
#[test]
fn piper_plot_draws_labelled_groups_and_names_bad_series() {
    let dir = tmp("plot");
    for (name, success) in [
        ("a1", [0.1, 0.4, 0.9]),
        ("a2", [0.1, 0.2, 0.7]),
        ("b1", [0.1, 0.1, 0.2]),
    ] {
        hand_made_run(&dir.join(name), &success, 40.0, 1);
    }
    let csv = |n: &str| dir.join(n).join("metrics.csv").display().to_string();
    let stem = dir.join("figs").join("push");
    let plot = |series: &[String]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_piper"));
        c.arg("plot");
        for s in series {
            c.arg("--series").arg(s);
        }
        c.args([
            "--title",
            "FetchPush-v4",
            "--subtitle",
            "hand-made, no demonstrations",
        ])
        .arg("--out")
        .arg(&stem)
        .output()
        .expect("run piper plot")
    };
    ok(&plot(&[
        format!("energy={},{}", csv("a1"), csv("a2")),
        format!("uniform={}", csv("b1")),
    ]));
    let svg = std::fs::read_to_string(stem.with_extension("svg")).expect("svg");
    for text in [
        "energy (2 seeds)",
        "uniform (1 seed)",
        "FetchPush-v4",
        "no demonstrations",
    ] {
        assert!(svg.contains(text), "the SVG lacks '{text}'");
    }
    let png = std::fs::read(stem.with_extension("png")).expect("png");
    assert_eq!(&png[1..4], b"PNG");

    let missing = dir.join("nowhere.csv").display().to_string();
    for (series, says) in [
        ("no-equals-sign".to_string(), "LABEL=FILE".to_string()),
        (format!("x={missing}"), missing.clone()),
        ("=a.csv".to_string(), "label is empty".to_string()),
    ] {
        let o = plot(std::slice::from_ref(&series));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{series}: accepted");
        assert!(err.contains(&says), "{series}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
