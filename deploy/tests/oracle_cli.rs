//! `piper oracle` as a user runs it: the README's command, and bad input.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn piper(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run piper")
}

#[test]
fn readme_command_reproduces_mujoco_on_the_push_model() {
    let out = piper(&[
        "oracle",
        "--model",
        "assets/fetch/push.xml",
        "--states",
        "assets/fetch/push_states.json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("oracle/tests/fixtures/fetch_v4_dynamics.json"))
            .expect("fixture"),
    )
    .expect("fixture JSON");
    assert_eq!(got["nq"], 22);
    assert_eq!(got["nv"], 21);
    assert_eq!(got["dof_names"], want["dof_names"]);
    let results = got["results"].as_array().expect("results");
    let configs = want["configs"].as_array().expect("configs");
    assert_eq!(results.len(), configs.len());
    let close = |a: &Value, b: &Value| {
        let (a, b) = (a.as_f64().expect("num"), b.as_f64().expect("num"));
        (a - b).abs() <= 1e-9 * b.abs() + 1e-12
    };
    for (r, c) in results.iter().zip(configs) {
        for (key, wkey) in [
            ("qfrc_bias", "qfrc_bias"),
            ("gravity", "qfrc_gravity_only"),
            ("qfrc_passive", "qfrc_passive"),
        ] {
            let (g, w) = (
                r[key].as_array().expect("array"),
                c[wkey].as_array().expect("array"),
            );
            assert_eq!(g.len(), 21);
            assert!(g.iter().zip(w).all(|(a, b)| close(a, b)), "{key}");
        }
        let (gm, wm) = (r["M"].as_array().expect("M"), c["M"].as_array().expect("M"));
        assert_eq!(gm.len(), 21);
        for (gr, wr) in gm.iter().zip(wm) {
            let (gr, wr) = (gr.as_array().expect("row"), wr.as_array().expect("row"));
            assert_eq!(gr.len(), 21);
            assert!(gr.iter().zip(wr).all(|(a, b)| close(a, b)), "M");
        }
    }
}

fn one_line_error(out: &std::process::Output) -> String {
    assert!(!out.status.success(), "expected failure");
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    err
}

#[test]
fn malformed_model_and_states_are_one_line_errors() {
    let dir = std::env::temp_dir().join(format!("piper-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("bad.xml");
    std::fs::write(
        &bad,
        "<mujoco>\n<worldbody>\n<body><joint type=\"screw\"/></body>\n</worldbody>\n</mujoco>",
    )
    .expect("write");
    let err = one_line_error(&piper(&[
        "oracle",
        "--model",
        bad.to_str().expect("path"),
        "--states",
        "assets/fetch/push_states.json",
    ]));
    assert!(err.contains("bad.xml:3") && err.contains("screw"), "{err}");

    let states = dir.join("short.json");
    std::fs::write(&states, r#"{"states":[{"qpos":[0,0],"qvel":[0]}]}"#).expect("write");
    let err = one_line_error(&piper(&[
        "oracle",
        "--model",
        "assets/fetch/arm.xml",
        "--states",
        states.to_str().expect("path"),
    ]));
    assert!(err.contains("states[0]") && err.contains("nq = 9"), "{err}");

    std::fs::write(
        &states,
        r#"{"states":[{"qpos":[0],"qvel":[0],"qacc":[1]}]}"#,
    )
    .expect("write");
    let err = one_line_error(&piper(&[
        "oracle",
        "--model",
        "assets/fetch/arm.xml",
        "--states",
        states.to_str().expect("path"),
    ]));
    assert!(err.contains("unknown field `qacc`"), "{err}");

    let err = one_line_error(&piper(&[
        "oracle",
        "--model",
        "no/such.xml",
        "--states",
        "x.json",
    ]));
    assert!(err.contains("no/such.xml: cannot read"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
