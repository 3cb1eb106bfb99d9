//! Malformed or unsupported MJCF: each is a clear error naming the file,
//! element and line — never a panic, never a silently wrong model.

use piper_oracle::mjcf;
use std::path::PathBuf;

/// Parses `body` placed inside `<mujoco><worldbody>…`; the body text starts on line 3.
fn world(body: &str) -> String {
    format!("<mujoco>\n<worldbody>\n{body}\n</worldbody>\n</mujoco>\n")
}

fn error_of(text: &str) -> String {
    match mjcf::parse(text, "bad.xml") {
        Ok(_) => panic!("accepted a malformed model:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn expect(text: &str, fragments: &[&str]) {
    let msg = error_of(text);
    for f in fragments {
        assert!(msg.contains(f), "error {msg:?} lacks {f:?}");
    }
}

const MASS: &str = r#"<inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>"#;

#[test]
fn malformed_xml() {
    expect(
        "<mujoco><worldbody></mujoco>",
        &["bad.xml", "malformed XML"],
    );
}

#[test]
fn root_must_be_mujoco() {
    expect(
        "<robot name='x'/>",
        &["bad.xml:1", "root element must be <mujoco>"],
    );
}

#[test]
fn missing_attribute() {
    expect(
        &world(r#"<body><joint/><inertial pos="0 0 0" diaginertia="1 1 1"/></body>"#),
        &["bad.xml:3", "<inertial>", "missing attribute 'mass'"],
    );
}

#[test]
fn bad_number() {
    expect(
        &world(r#"<body pos="0 0 x1"><joint/></body>"#),
        &[
            "bad.xml:3",
            "<body>",
            "attribute 'pos'",
            "'x1' is not a finite number",
        ],
    );
    expect(
        &world(r#"<geom size="nan"/>"#),
        &["bad.xml:3", "<geom>", "'nan' is not a finite number"],
    );
}

#[test]
fn wrong_number_of_values() {
    expect(
        &world(&format!(r#"<body pos="1 2">{MASS}</body>"#)),
        &["bad.xml:3", "attribute 'pos': expected 3 numbers, got 2"],
    );
}

#[test]
fn unknown_joint_type() {
    expect(
        &world(&format!(r#"<body>{MASS}<joint type="screw"/></body>"#)),
        &[
            "bad.xml:3",
            "<joint>",
            "'screw' is not one of free, ball, slide, hinge",
        ],
    );
}

#[test]
fn unknown_attribute_and_element() {
    expect(
        &world(&format!(r#"<body>{MASS}<joint dampin="1"/></body>"#)),
        &["bad.xml:3", "<joint>", "unknown attribute 'dampin'"],
    );
    expect(
        &world(&format!("<body>{MASS}<widget/></body>")),
        &["bad.xml:3", "unknown element <widget> in <body>"],
    );
}

#[test]
fn unknown_default_class() {
    expect(
        &world(&format!(r#"<body>{MASS}<joint class="nope"/></body>"#)),
        &["bad.xml:3", "unknown default class 'nope'"],
    );
}

#[test]
fn zero_mass_with_a_joint() {
    expect(
        &world(r#"<body name="b"><joint name="j"/></body>"#),
        &["bad.xml", "joint 'j'", "bad.xml:3", "moves no mass"],
    );
}

#[test]
fn free_joint_below_the_top_level() {
    expect(
        &world(&format!(
            "<body>{MASS}<joint/><body>{MASS}<freejoint/></body></body>"
        )),
        &[
            "bad.xml:3",
            "a free joint can only be used in a child of the world",
        ],
    );
}

#[test]
fn rotation_after_a_ball_joint() {
    expect(
        &world(&format!(
            r#"<body>{MASS}<joint type="ball"/><joint type="hinge"/></body>"#
        )),
        &[
            "bad.xml:3",
            "ball joint cannot be followed by a rotational joint",
        ],
    );
}

#[test]
fn repeated_name() {
    expect(
        &world(&format!(
            "<body name=\"a\">{MASS}<joint/></body>\n<body name=\"a\">{MASS}<joint/></body>"
        )),
        &["bad.xml:4", "repeated body name 'a' (first at bad.xml:3)"],
    );
}

#[test]
fn several_orientations() {
    expect(
        &world(&format!(
            r#"<body quat="1 0 0 0" euler="0 0 1">{MASS}</body>"#
        )),
        &["bad.xml:3", "more than one orientation given: quat, euler"],
    );
}

#[test]
fn inverted_range() {
    expect(
        &world(&format!(r#"<body>{MASS}<joint range="1 -1"/></body>"#)),
        &["bad.xml:3", "lower limit", "is not below upper limit"],
    );
}

#[test]
fn impossible_inertia() {
    expect(
        &world(r#"<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 1 3"/></body>"#),
        &["bad.xml:3", "triangle inequality"],
    );
    expect(
        &world(
            r#"<body><joint/><inertial pos="0 0 0" mass="1" fullinertia="1 1 1 2 0 0"/></body>"#,
        ),
        &["bad.xml:3", "positive semi-definite"],
    );
}

#[test]
fn mesh_inertia_needs_an_inertial() {
    let text = "<mujoco>\n<asset><mesh name=\"m\" file=\"m.stl\"/></asset>\n<worldbody>\n\
                <body><joint/><geom type=\"mesh\" mesh=\"m\"/></body>\n</worldbody>\n</mujoco>";
    expect(
        text,
        &["bad.xml:4", "<geom>", "give the body an <inertial>"],
    );
}

#[test]
fn unsupported_dynamics() {
    expect(
        "<mujoco>\n<option density=\"1.2\"/>\n</mujoco>",
        &["bad.xml:2", "<option>", "fluid forces are not supported"],
    );
    expect(
        "<mujoco>\n<tendon><fixed name=\"t\"/></tendon>\n</mujoco>",
        &["bad.xml:2", "<tendon>", "not supported"],
    );
    expect(
        &world(&format!(r#"<body gravcomp="1">{MASS}</body>"#)),
        &["bad.xml:3", "'gravcomp' is not supported"],
    );
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piper-oracle-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
fn include_cycle_and_missing_include() {
    let d = temp_dir("include");
    std::fs::write(
        d.join("a.xml"),
        "<mujoco>\n<include file=\"b.xml\"/>\n</mujoco>",
    )
    .expect("write");
    std::fs::write(
        d.join("b.xml"),
        "<mujoco>\n\n<include file=\"a.xml\"/>\n</mujoco>",
    )
    .expect("write");
    let msg = mjcf::load(d.join("a.xml")).expect_err("cycle").to_string();
    assert!(
        msg.contains("b.xml:3") && msg.contains("include cycle"),
        "{msg}"
    );
    std::fs::write(
        d.join("c.xml"),
        "<mujoco>\n<include file=\"nowhere.xml\"/>\n</mujoco>",
    )
    .expect("write");
    let msg = mjcf::load(d.join("c.xml"))
        .expect_err("missing")
        .to_string();
    assert!(
        msg.contains("c.xml:2") && msg.contains("cannot read included file"),
        "{msg}"
    );
    let msg = mjcf::load(d.join("absent.xml"))
        .expect_err("absent")
        .to_string();
    assert!(
        msg.contains("absent.xml") && msg.contains("cannot read"),
        "{msg}"
    );
    std::fs::remove_dir_all(&d).ok();
}
