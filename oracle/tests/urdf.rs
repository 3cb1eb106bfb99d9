//! The URDF front end: `urdf_arm.urdf` against MuJoCo with URDF semantics
//! (`urdf_arm_rpyfix.json`: compiled model and every state, compared as the
//! MJCF fixtures are), the parts of the model the fixture does not cover
//! (geoms, meshes, the `world` link, mimic), and malformed URDFs, each a clear
//! error naming the file, element, link or joint and line.

mod common;

use nalgebra::Vector3;
use piper_oracle::model::{Equality, GeomShape};
use piper_oracle::{JointKind, Model, urdf};

#[test]
fn urdf_arm_matches_mujoco_with_urdf_inertial_rotation() {
    common::run("urdf_arm_rpyfix.json", common::INERTIA_REL, |p| {
        urdf::load(p)
    });
}

#[test]
fn crate_load_dispatches_on_the_extension() {
    let m = piper_oracle::load(common::repo_root().join("oracle/tests/models/urdf_arm.urdf"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((m.bodies.len(), m.nv), (9, 4));
}

fn model(text: &str) -> Model {
    urdf::parse(text, "test.urdf").unwrap_or_else(|e| panic!("{e}"))
}

fn robot(body: &str) -> String {
    format!("<robot name=\"r\">\n{body}\n</robot>\n")
}

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

#[test]
fn collision_geoms_and_meshes() {
    let m = urdf::load(common::repo_root().join("oracle/tests/models/urdf_arm.urdf"))
        .unwrap_or_else(|e| panic!("{e}"));
    let shapes: Vec<(usize, GeomShape, [f64; 3])> = m
        .geoms
        .iter()
        .map(|g| (g.body, g.shape.clone(), g.size))
        .collect();
    assert_eq!(
        shapes,
        vec![
            (1, GeomShape::Cylinder, [0.1, 0.05, 0.0]),
            (2, GeomShape::Box, [0.04, 0.04, 0.06]),
            (3, GeomShape::Cylinder, [0.03, 0.15, 0.0]),
            (4, GeomShape::Box, [0.05, 0.02, 0.02]),
            (6, GeomShape::Sphere, [0.03, 0.0, 0.0]),
            (7, GeomShape::Box, [0.02, 0.01, 0.02]),
        ]
    );
    // Visual geometry is ignored; collision geoms collide.
    assert!(m.geoms.iter().all(|g| g.contype == 1 && g.conaffinity == 1));
    assert_eq!(m.opt.timestep, 0.002);

    let m = model(&robot(&format!(
        r#"<link name="a">{INERTIAL}
  <collision name="c"><geometry><mesh filename="package://r/meshes/arm.STL"/></geometry></collision>
  <collision name="c"><geometry><mesh filename="package://r/meshes/arm.STL" scale="2 2 2"/></geometry></collision>
  <collision><geometry><mesh filename="package://r/meshes/arm.STL"/></geometry></collision>
</link>"#
    )));
    let meshes: Vec<(&str, Option<&str>, [f64; 3])> = m
        .meshes
        .iter()
        .map(|x| (x.name.as_str(), x.file.as_deref(), x.scale))
        .collect();
    let file = Some("package://r/meshes/arm.STL");
    assert_eq!(
        meshes,
        vec![("arm", file, [1.0; 3]), ("arm1", file, [2.0; 3])]
    );
    let shapes: Vec<GeomShape> = m.geoms.iter().map(|g| g.shape.clone()).collect();
    assert_eq!(
        shapes,
        vec![GeomShape::Mesh(0), GeomShape::Mesh(1), GeomShape::Mesh(0)]
    );
    // A repeated geom name is dropped (as MuJoCo does), not an error.
    let names: Vec<Option<&str>> = m.geoms.iter().map(|g| g.name.as_deref()).collect();
    assert_eq!(names, vec![Some("c"), None, None]);
}

#[test]
fn inertia_from_several_collision_geoms() {
    // Two unit-density-1000 boxes of 0.1 x 0.1 x 0.1 at x = ±0.1: 1 kg each.
    let m = model(&robot(
        r#"<link name="a">
  <collision><origin xyz="0.1 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  <collision><origin xyz="-0.1 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
</link>"#,
    ));
    let b = &m.bodies[1];
    assert!((b.mass - 2.0).abs() < 1e-12);
    assert!(b.ipos.norm() < 1e-15);
    let box_i = 1.0 * (0.05f64.powi(2) * 2.0) / 3.0;
    let expect = [
        box_i * 2.0,
        box_i * 2.0 + 2.0 * 0.01,
        box_i * 2.0 + 2.0 * 0.01,
    ];
    for (k, e) in expect.iter().enumerate() {
        assert!((b.inertia[(k, k)] - e).abs() < 1e-15, "{k}: {}", b.inertia);
    }
}

#[test]
fn world_link_floating_joint_and_mimic() {
    let m = model(&robot(&format!(
        r#"<link name="world"/>
<link name="base">{INERTIAL}</link>
<link name="finger_a">{INERTIAL}</link>
<link name="finger_b">{INERTIAL}</link>
<joint name="float" type="floating">
  <parent link="world"/><child link="base"/><origin xyz="1 2 3" rpy="0 0 1.5707963267948966"/>
</joint>
<joint name="a" type="prismatic">
  <parent link="base"/><child link="finger_a"/><axis xyz="0 2 0"/>
  <limit lower="0" upper="0.04" effort="1" velocity="1"/>
</joint>
<joint name="b" type="prismatic">
  <parent link="base"/><child link="finger_b"/><axis xyz="0 -1 0"/>
  <limit lower="0" upper="0.04" effort="1" velocity="1"/>
  <mimic joint="a" multiplier="1" offset="0.001"/>
</joint>"#
    )));
    let names: Vec<Option<&str>> = m.bodies.iter().map(|b| b.name.as_deref()).collect();
    assert_eq!(
        names,
        vec![
            Some("world"),
            Some("base"),
            Some("finger_a"),
            Some("finger_b")
        ]
    );
    assert_eq!(m.bodies[1].parent, 0);
    assert_eq!(m.joints[0].kind, JointKind::Free);
    assert_eq!((m.nq, m.nv), (9, 8));
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let want = [1.0, 2.0, 3.0, s, 0.0, 0.0, s];
    for (q, w) in m.qpos0[..7].iter().zip(want) {
        assert!((q - w).abs() < 1e-15, "{:?}", m.qpos0);
    }
    assert_eq!(m.joints[1].axis, Vector3::new(0.0, 1.0, 0.0));
    assert!(m.joints[1].limited && m.joints[1].range == [0.0, 0.04]);
    match m.equalities.as_slice() {
        [
            Equality::Joint {
                joint1: 2,
                joint2: Some(1),
                polycoef,
                active: true,
            },
        ] => assert_eq!(*polycoef, [0.001, 1.0, 0.0, 0.0, 0.0]),
        other => panic!("{other:?}"),
    }
}

/// The error message of a URDF that must be rejected.
fn error_of(text: &str) -> String {
    match urdf::parse(text, "bad.urdf") {
        Ok(_) => panic!("accepted a malformed URDF:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// Asserts that the error of `text` contains every fragment.
fn expect(text: &str, fragments: &[&str]) {
    let msg = error_of(text);
    for f in fragments {
        assert!(msg.contains(f), "error {msg:?} lacks {f:?}");
    }
}

/// Two links `a` (line 2) and `b` (line 3) joined on line 4 by `joint`.
fn pair(joint: &str) -> String {
    robot(&format!(
        "<link name=\"a\">{INERTIAL}</link>\n<link name=\"b\">{INERTIAL}</link>\n{joint}"
    ))
}

const PARENT_CHILD: &str = r#"<parent link="a"/><child link="b"/>"#;

#[test]
fn malformed_xml() {
    expect(
        "<robot><link name=\"a\"></robot>",
        &["bad.urdf", "malformed XML"],
    );
    expect("<mujoco/>", &["bad.urdf:1", "<mujoco>", "must be <robot>"]);
}

#[test]
fn missing_names_and_attributes() {
    expect(&robot("<link/>"), &["bad.urdf:2", "<link>", "'name'"]);
    expect(
        &pair(&format!(r#"<joint type="fixed">{PARENT_CHILD}</joint>"#)),
        &["bad.urdf:4", "<joint>", "'name'"],
    );
    expect(
        &pair(&format!(r#"<joint name="j">{PARENT_CHILD}</joint>"#)),
        &[
            "bad.urdf:4",
            "<joint>",
            "joint 'j'",
            "missing attribute 'type'",
        ],
    );
    expect(
        &pair(r#"<joint name="j" type="fixed"><child link="b"/></joint>"#),
        &[
            "bad.urdf:4",
            "<joint>",
            "joint 'j'",
            "missing element <parent>",
        ],
    );
    expect(
        &pair(r#"<joint name="j" type="fixed"><parent/><child link="b"/></joint>"#),
        &[
            "bad.urdf:4",
            "<parent>",
            "joint 'j'",
            "missing attribute 'link'",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        ),
        &[
            "bad.urdf:2",
            "<inertial>",
            "link 'a'",
            "missing element <mass>",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        ),
        &["bad.urdf:2", "<inertia>", "link 'a'", "'ixz'"],
    );
}

#[test]
fn unknown_link() {
    expect(
        &pair(
            r#"<joint name="j" type="fixed">
<parent link="a"/><child link="c"/></joint>"#,
        ),
        &["bad.urdf:5", "<child>", "joint 'j'", "unknown link 'c'"],
    );
}

#[test]
fn link_with_two_parents() {
    expect(
        &robot(&format!(
            r#"<link name="a">{INERTIAL}</link>
<link name="b">{INERTIAL}</link>
<link name="c">{INERTIAL}</link>
<joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>"#
        )),
        &[
            "bad.urdf:6",
            "<joint>",
            "joint 'j2'",
            "link 'c' has two parents",
            "'j1'",
        ],
    );
}

#[test]
fn cycle() {
    expect(
        &robot(&format!(
            r#"<link name="root">{INERTIAL}</link>
<link name="a">{INERTIAL}</link>
<link name="b">{INERTIAL}</link>
<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#
        )),
        &["bad.urdf:", "<joint>", "form a cycle", "'a'", "'b'"],
    );
    expect(
        &robot(&format!(
            r#"<link name="a">{INERTIAL}</link>
<joint name="self" type="fixed"><parent link="a"/><child link="a"/></joint>"#
        )),
        &[
            "bad.urdf:3",
            "<joint>",
            "joint 'self'",
            "'a' -> 'a' form a cycle",
        ],
    );
}

#[test]
fn several_roots() {
    expect(
        &robot(&format!(
            "<link name=\"a\">{INERTIAL}</link>\n<link name=\"b\">{INERTIAL}</link>"
        )),
        &[
            "bad.urdf:3",
            "<link>",
            "link 'b' has no parent joint",
            "'a'",
            "single tree",
        ],
    );
}

#[test]
fn duplicate_link_and_joint_names() {
    expect(
        &robot("<link name=\"a\"/>\n<link name=\"a\"/>"),
        &[
            "bad.urdf:3",
            "<link>",
            "link 'a' defined twice",
            "bad.urdf:2",
        ],
    );
    expect(
        &robot(&format!(
            r#"<link name="a">{INERTIAL}</link>
<link name="b">{INERTIAL}</link>
<link name="c">{INERTIAL}</link>
<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint>"#
        )),
        &[
            "bad.urdf:6",
            "<joint>",
            "joint 'j' defined twice",
            "bad.urdf:5",
        ],
    );
}

#[test]
fn bad_numbers() {
    expect(
        &pair(&format!(
            r#"<joint name="j" type="fixed">{PARENT_CHILD}<origin xyz="0 nan 0"/></joint>"#
        )),
        &[
            "bad.urdf:4",
            "<origin>",
            "joint 'j'",
            "'xyz'",
            "'nan' is not a finite number",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="fixed">{PARENT_CHILD}<origin rpy="0 0"/></joint>"#
        )),
        &[
            "bad.urdf:4",
            "<origin>",
            "joint 'j'",
            "expected 3 numbers, got 2",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><inertial><mass value="inf"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        ),
        &[
            "bad.urdf:2",
            "<mass>",
            "link 'a'",
            "'inf' is not a finite number",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="revolute">{PARENT_CHILD}<limit lower="-1" upper="1e999"/></joint>"#
        )),
        &["bad.urdf:4", "<limit>", "joint 'j'", "'upper'"],
    );
}

#[test]
fn unknown_and_unsupported_joint_types() {
    expect(
        &pair(&format!(
            r#"<joint name="j" type="hinge">{PARENT_CHILD}</joint>"#
        )),
        &[
            "bad.urdf:4",
            "<joint>",
            "joint 'j'",
            "unknown joint type 'hinge'",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="planar">{PARENT_CHILD}</joint>"#
        )),
        &[
            "bad.urdf:4",
            "<joint>",
            "joint 'j'",
            "'planar' is not supported",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="floating">{PARENT_CHILD}</joint>"#
        )),
        &[
            "bad.urdf:4",
            "<joint>",
            "joint 'j'",
            "floating joint",
            "'world'",
        ],
    );
}

#[test]
fn limits() {
    expect(
        &pair(&format!(
            r#"<joint name="j" type="revolute">{PARENT_CHILD}</joint>"#
        )),
        &["bad.urdf:4", "<joint>", "joint 'j'", "needs a <limit>"],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="prismatic">{PARENT_CHILD}<limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#
        )),
        &[
            "bad.urdf:4",
            "<limit>",
            "joint 'j'",
            "lower 1 is not below upper -1",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="continuous">{PARENT_CHILD}<dynamics damping="-1"/></joint>"#
        )),
        &[
            "bad.urdf:4",
            "<dynamics>",
            "joint 'j'",
            "'damping' must be non-negative",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="continuous">{PARENT_CHILD}<axis xyz="0 0 0"/></joint>"#
        )),
        &["bad.urdf:4", "<axis>", "joint 'j'", "zero length"],
    );
}

#[test]
fn negative_mass_and_bad_inertia() {
    expect(
        &robot(
            r#"<link name="a">
<inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        ),
        &["bad.urdf:3", "<mass>", "link 'a'", "negative"],
    );
    expect(
        &robot(
            r#"<link name="a">
<inertial><mass value="1"/>
<inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#,
        ),
        &[
            "bad.urdf:4",
            "<inertia>",
            "link 'a'",
            "positive semi-definite",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><inertial><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
        ),
        &[
            "bad.urdf:2",
            "<inertia>",
            "link 'a'",
            "not positive definite",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"/></inertial></link>"#,
        ),
        &["bad.urdf:2", "<inertia>", "link 'a'", "triangle inequality"],
    );
    // A massless link may have zero inertia.
    model(&robot(
        r#"<link name="a"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
    ));
}

#[test]
fn inertia_cannot_come_from_a_mesh() {
    expect(
        &robot(
            r#"<link name="a">
<collision><geometry><mesh filename="a.stl"/></geometry></collision></link>"#,
        ),
        &[
            "bad.urdf:3",
            "<collision>",
            "link 'a'",
            "give it an <inertial>",
        ],
    );
}

#[test]
fn massless_moving_link() {
    expect(
        &robot(&format!(
            r#"<link name="a">{INERTIAL}</link>
<link name="b"/>
<joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>"#
        )),
        &["bad.urdf", "joint 'j'", "bad.urdf:4", "moves no mass"],
    );
}

#[test]
fn unknown_elements_and_geometry() {
    expect(
        &robot(
            "<link name=\"a\"/>\n<xacro:property xmlns:xacro=\"http://www.ros.org/wiki/xacro\" name=\"x\" value=\"1\"/>",
        ),
        &["bad.urdf:3", "<property>", "expand the file with xacro"],
    );
    expect(
        &robot(r#"<link name="a"><inertia/></link>"#),
        &[
            "bad.urdf:2",
            "<inertia>",
            "link 'a'",
            "unknown element <inertia> in <link>",
        ],
    );
    expect(
        &robot(
            r#"<link name="a"><collision><geometry><cone radius="1"/></geometry></collision></link>"#,
        ),
        &["bad.urdf:2", "<cone>", "link 'a'", "unknown geometry"],
    );
    expect(
        &robot(
            r#"<link name="a"><collision><geometry><box size="1 0 1"/></geometry></collision></link>"#,
        ),
        &["bad.urdf:2", "<box>", "link 'a'", "must be positive"],
    );
    expect(
        &robot(
            r#"<link name="a"><collision><geometry><cylinder radius="1"/></geometry></collision></link>"#,
        ),
        &[
            "bad.urdf:2",
            "<cylinder>",
            "link 'a'",
            "missing attribute 'length'",
        ],
    );
}

#[test]
fn world_link_rules_and_mimic_errors() {
    expect(
        &robot(&format!(
            r#"<link name="a">{INERTIAL}</link>
<link name="world"/>
<joint name="j" type="fixed"><parent link="a"/><child link="world"/></joint>"#
        )),
        &["bad.urdf:3", "<link>", "link 'world'", "must be the root"],
    );
    expect(
        &robot(&format!("<link name=\"world\">{INERTIAL}</link>")),
        &[
            "bad.urdf:2",
            "<inertial>",
            "world",
            "cannot have an <inertial>",
        ],
    );
    expect(
        &pair(&format!(
            r#"<joint name="j" type="continuous">{PARENT_CHILD}<mimic joint="nope"/></joint>"#
        )),
        &["bad.urdf:4", "<mimic>", "joint 'j'", "'nope'"],
    );
}

#[test]
fn missing_file_is_an_error() {
    let e = urdf::load("/nonexistent/robot.urdf")
        .map(|_| ())
        .expect_err("no such file");
    assert!(e.to_string().contains("/nonexistent/robot.urdf"), "{e}");
}
