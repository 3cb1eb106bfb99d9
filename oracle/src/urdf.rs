//! URDF front end: a `<robot>` compiled into the same [`Model`] as the MJCF
//! front end, with the URDF specification's semantics — which is what MuJoCo
//! does with `<compiler fusestatic="false"/>` once `<inertial><origin rpy>` is
//! applied (MuJoCo PR #3560; fixture `urdf_arm_rpyfix.json`).
//!
//! | URDF | Model |
//! |---|---|
//! | `<link>` | a body; bodies depth-first from the root link, children in `<joint>` document order |
//! | root link | welded to the world (no joint) — or, if it is called `world`, the world body itself |
//! | joint `<origin xyz rpy>` | the child body's pose in the parent link frame, R = Rz(y) Ry(p) Rx(r) |
//! | `fixed` | no joint: the child body sits at the joint origin |
//! | `revolute` / `continuous` | hinge limited by `<limit lower upper>` / unlimited hinge |
//! | `prismatic` | slide limited by `<limit lower upper>` |
//! | `floating` | free joint; only as a child joint of a link called `world` |
//! | `<axis xyz>` (default 1 0 0) | joint axis in the child frame, normalised; joint anchor at the origin |
//! | `<dynamics damping friction>` | dof damping / frictionloss (armature 0, no springs) |
//! | `<mimic joint multiplier offset>` | a joint equality `q = offset + multiplier · q_joint` |
//! | `<inertial>` | mass, centre of mass (`origin xyz`) and the full tensor R(rpy) I R(rpy)ᵀ in link axes |
//! | no `<inertial>` | mass and inertia of the collision primitives at density 1000 (MuJoCo's `inertiafromgeom`) |
//! | `<collision>` | a geom: box (half extents), cylinder (radius, half length), sphere, capsule (MuJoCo's extension), mesh (kept by file and scale) |
//!
//! Gravity (0, 0, −9.81) and timestep 0.002 are MuJoCo's defaults. `<visual>`,
//! `<material>`, `<gazebo>`, `<transmission>`, `<ros2_control>` and the
//! `<mujoco>` extension element are accepted and ignored (in particular the
//! model is never `fusestatic`-fused, whatever `<mujoco><compiler>` says), as
//! are `<calibration>` and `<safety_controller>`. Limit `effort` / `velocity`
//! are read (they must be numbers) but are not part of the model.
//!
//! Errors name the file, element, link or joint and line: malformed XML,
//! missing required elements or attributes, unknown links, a link with two
//! parents, cycles, several root links, non-finite numbers, unknown or
//! unsupported (`planar`) joint types, `floating` below a non-world link,
//! `lower >= upper`, negative mass, damping or friction, an inertia that is not
//! positive definite (a massless link may have a zero or semi-definite one),
//! a link without `<inertial>` whose collision geometry includes a mesh, and
//! elements the URDF format does not have (e.g. unexpanded xacro).

use crate::compile_common::{self as common, FRICTION, SOLIMP, SOLREF};
use crate::error::{OracleError, Result};
use crate::mjcf::geom_inertia::{self, Part};
use crate::model::{Equality, Geom, GeomShape, Joint, JointKind, Location, Mesh, Model};
use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Density of collision geoms when a link's inertia comes from them (MuJoCo's default).
const DENSITY: f64 = 1000.0;

/// Reads and compiles the URDF file `path`.
pub fn load(path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|reason| OracleError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    parse(&text, path)
}

/// Compiles URDF text; `path` names it in errors (mesh files are not read).
pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Model> {
    let path = path.as_ref();
    let doc = Document::parse(text).map_err(|e| OracleError::Xml {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let src = Src {
        doc: &doc,
        file: Arc::new(path.to_path_buf()),
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(src.error(robot, "the root element of a URDF must be <robot>"));
    }
    let tree = Tree::read(&src, robot)?;
    let mut b = Builder {
        src: &src,
        tree: &tree,
        m: common::new_model(src.file.clone(), src.loc(robot)),
        mesh_ids: HashMap::new(),
        geom_names: HashSet::new(),
        mimics: Vec::new(),
    };
    b.bodies()?;
    b.mimics()?;
    common::finish(b.m)
}

/// The document and the file it names in errors.
struct Src<'a, 'i> {
    doc: &'a Document<'i>,
    file: Arc<PathBuf>,
}

impl<'a, 'i> Src<'a, 'i> {
    fn loc(&self, n: Node) -> Location {
        Location {
            file: self.file.clone(),
            line: self.doc.text_pos_at(n.range().start).row,
        }
    }

    /// An error about element `n`; `message` says which link or joint.
    fn error(&self, n: Node, message: impl Into<String>) -> OracleError {
        OracleError::Element {
            loc: self.loc(n),
            element: n.tag_name().name().to_string(),
            message: message.into(),
        }
    }

    /// Attribute `attr` of `n`, which must be present.
    fn required(&self, n: Node<'a, 'i>, attr: &str, ctx: &str) -> Result<&'a str> {
        n.attribute(attr)
            .ok_or_else(|| self.error(n, format!("{ctx}: missing attribute '{attr}'")))
    }

    /// Attribute `attr` of `n` as exactly `K` finite numbers, if present.
    fn numbers<const K: usize>(
        &self,
        n: Node<'a, 'i>,
        attr: &str,
        ctx: &str,
    ) -> Result<Option<[f64; K]>> {
        let Some(text) = n.attribute(attr) else {
            return Ok(None);
        };
        let mut out = [0.0; K];
        let mut count = 0;
        for t in text.split_whitespace() {
            let v = t
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    self.error(
                        n,
                        format!("{ctx}: attribute '{attr}': '{t}' is not a finite number"),
                    )
                })?;
            if count < K {
                out[count] = v;
            }
            count += 1;
        }
        if count != K {
            return Err(self.error(
                n,
                format!("{ctx}: attribute '{attr}': expected {K} numbers, got {count} ('{text}')"),
            ));
        }
        Ok(Some(out))
    }

    /// Attribute `attr` of `n` as exactly `K` finite numbers; it must be present.
    fn required_numbers<const K: usize>(
        &self,
        n: Node<'a, 'i>,
        attr: &str,
        ctx: &str,
    ) -> Result<[f64; K]> {
        self.numbers::<K>(n, attr, ctx)?
            .ok_or_else(|| self.error(n, format!("{ctx}: missing attribute '{attr}'")))
    }

    /// Attribute `attr` of `n` as one finite number, if present.
    fn number(&self, n: Node<'a, 'i>, attr: &str, ctx: &str) -> Result<Option<f64>> {
        Ok(self.numbers::<1>(n, attr, ctx)?.map(|[v]| v))
    }

    /// Attribute `attr` of `n` as one finite number ≥ 0, `default` if absent.
    fn non_negative(&self, n: Node<'a, 'i>, attr: &str, default: f64, ctx: &str) -> Result<f64> {
        let v = self.number(n, attr, ctx)?.unwrap_or(default);
        if v < 0.0 {
            return Err(self.error(n, format!("{ctx}: attribute '{attr}' must be non-negative")));
        }
        Ok(v)
    }

    /// Attribute `attr` of `n`: required, one number > 0 (a geometry size).
    fn positive(&self, n: Node<'a, 'i>, attr: &str, ctx: &str) -> Result<f64> {
        match self.required_numbers::<1>(n, attr, ctx)? {
            [v] if v > 0.0 => Ok(v),
            _ => Err(self.error(n, format!("{ctx}: attribute '{attr}' must be positive"))),
        }
    }

    /// The `<tag>` child of `n`, if any (more than one is an error).
    fn single(&self, n: Node<'a, 'i>, tag: &str, ctx: &str) -> Result<Option<Node<'a, 'i>>> {
        let mut found = elements(n).filter(|c| c.tag_name().name() == tag);
        let first = found.next();
        if let Some(second) = found.next() {
            return Err(self.error(second, format!("{ctx}: more than one <{tag}>")));
        }
        Ok(first)
    }

    /// The `<tag>` child of `n`, which must exist (exactly once).
    fn one(&self, n: Node<'a, 'i>, tag: &str, ctx: &str) -> Result<Node<'a, 'i>> {
        self.single(n, tag, ctx)?
            .ok_or_else(|| self.error(n, format!("{ctx}: missing element <{tag}>")))
    }

    /// Errors on a child element of `n` not in `allowed`.
    fn known_children(&self, n: Node<'a, 'i>, allowed: &[&str], ctx: &str) -> Result<()> {
        match elements(n).find(|c| !allowed.contains(&c.tag_name().name())) {
            Some(c) => Err(self.error(
                c,
                format!(
                    "{ctx}: unknown element <{}> in <{}>",
                    c.tag_name().name(),
                    n.tag_name().name()
                ),
            )),
            None => Ok(()),
        }
    }

    /// The pose of `n`'s `<origin xyz rpy>` (identity if absent).
    fn origin(&self, n: Node<'a, 'i>, ctx: &str) -> Result<(Vector3<f64>, UnitQuaternion<f64>)> {
        let Some(o) = self.single(n, "origin", ctx)? else {
            return Ok((Vector3::zeros(), UnitQuaternion::identity()));
        };
        let xyz = self.numbers::<3>(o, "xyz", ctx)?.unwrap_or([0.0; 3]);
        let [r, p, y] = self.numbers::<3>(o, "rpy", ctx)?.unwrap_or([0.0; 3]);
        // nalgebra's roll-pitch-yaw is R = Rz(y) Ry(p) Rx(r), as in URDF.
        Ok((
            Vector3::from(xyz),
            UnitQuaternion::from_euler_angles(r, p, y),
        ))
    }
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(Node::is_element)
}

/// URDF joint types that have a Model counterpart.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Kind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
}

struct LinkDef<'a, 'i> {
    name: &'a str,
    node: Node<'a, 'i>,
}

struct JointDef<'a, 'i> {
    name: &'a str,
    kind: Kind,
    node: Node<'a, 'i>,
    parent: usize,
    child: usize,
}

/// The link tree: links, the joints connecting them, and the root link.
struct Tree<'a, 'i> {
    links: Vec<LinkDef<'a, 'i>>,
    joints: Vec<JointDef<'a, 'i>>,
    /// Child joints of each link, in document order.
    children: Vec<Vec<usize>>,
    root: usize,
}

impl<'a, 'i> Tree<'a, 'i> {
    fn read(src: &Src<'a, 'i>, robot: Node<'a, 'i>) -> Result<Self> {
        let mut links: Vec<LinkDef> = Vec::new();
        let mut link_ids: HashMap<&str, usize> = HashMap::new();
        let mut joint_nodes = Vec::new();
        for c in elements(robot) {
            match c.tag_name().name() {
                "link" => {
                    let name = c
                        .attribute("name")
                        .ok_or_else(|| src.error(c, "a <link> needs a 'name'"))?;
                    if let Some(&first) = link_ids.get(name) {
                        return Err(src.error(
                            c,
                            format!(
                                "link '{name}' defined twice (first at {})",
                                src.loc(links[first].node)
                            ),
                        ));
                    }
                    link_ids.insert(name, links.len());
                    links.push(LinkDef { name, node: c });
                }
                "joint" => joint_nodes.push(c),
                "material" | "gazebo" | "transmission" | "mujoco" | "ros2_control" => {}
                other => {
                    let hint = if c
                        .tag_name()
                        .namespace()
                        .is_some_and(|ns| ns.contains("xacro"))
                    {
                        " (a xacro element: expand the file with xacro first)"
                    } else {
                        ""
                    };
                    return Err(src.error(c, format!("unknown element <{other}> in <robot>{hint}")));
                }
            }
        }
        if links.is_empty() {
            return Err(src.error(robot, "a <robot> needs at least one <link>"));
        }
        let mut joints: Vec<JointDef> = Vec::new();
        let mut joint_ids: HashMap<&str, usize> = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        let mut children = vec![Vec::new(); links.len()];
        for n in joint_nodes {
            let name = n
                .attribute("name")
                .ok_or_else(|| src.error(n, "a <joint> needs a 'name'"))?;
            let ctx = format!("joint '{name}'");
            if let Some(&first) = joint_ids.get(name) {
                return Err(src.error(
                    n,
                    format!(
                        "{ctx} defined twice (first at {})",
                        src.loc(joints[first].node)
                    ),
                ));
            }
            let kind = match src.required(n, "type", &ctx)? {
                "revolute" => Kind::Revolute,
                "continuous" => Kind::Continuous,
                "prismatic" => Kind::Prismatic,
                "fixed" => Kind::Fixed,
                "floating" => Kind::Floating,
                "planar" => {
                    return Err(src.error(n, format!("{ctx}: type 'planar' is not supported")));
                }
                other => {
                    return Err(src.error(
                        n,
                        format!(
                            "{ctx}: unknown joint type '{other}' (expected revolute, \
                             continuous, prismatic, fixed, floating or planar)"
                        ),
                    ));
                }
            };
            let link = |tag: &str| -> Result<usize> {
                let el = src.one(n, tag, &ctx)?;
                let l = src.required(el, "link", &ctx)?;
                link_ids
                    .get(l)
                    .copied()
                    .ok_or_else(|| src.error(el, format!("{ctx}: unknown link '{l}'")))
            };
            let (parent, child) = (link("parent")?, link("child")?);
            if let Some(other) = parent_joint[child] {
                return Err(src.error(
                    n,
                    format!(
                        "{ctx}: link '{}' has two parents ('{}' by joint '{}' at {}, and '{}')",
                        links[child].name,
                        links[joints[other].parent].name,
                        joints[other].name,
                        src.loc(joints[other].node),
                        links[parent].name
                    ),
                ));
            }
            parent_joint[child] = Some(joints.len());
            children[parent].push(joints.len());
            joint_ids.insert(name, joints.len());
            joints.push(JointDef {
                name,
                kind,
                node: n,
                parent,
                child,
            });
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        // Every link reachable from a root is in a tree; the others are on or
        // below a cycle (each has one parent, so following parents loops).
        let mut reached = vec![false; links.len()];
        let mut stack = roots.clone();
        while let Some(l) = stack.pop() {
            reached[l] = true;
            stack.extend(children[l].iter().map(|&j| joints[j].child));
        }
        if let Some(start) = (0..links.len()).find(|&l| !reached[l]) {
            // Follow parents until a link repeats: that link is on the cycle.
            let parent_of = |l: usize| parent_joint[l].map(|j| joints[j].parent);
            let mut seen = vec![false; links.len()];
            let mut l = start;
            while !seen[l] {
                seen[l] = true;
                l = parent_of(l).unwrap_or(l);
            }
            let mut up = vec![l];
            let mut k = l;
            while let Some(p) = parent_of(k).filter(|&p| p != l) {
                up.push(p);
                k = p;
            }
            // Parent to child: l -> ... -> parent(l) -> l.
            let names: Vec<String> = std::iter::once(l)
                .chain(up.into_iter().rev())
                .map(|k| format!("'{}'", links[k].name))
                .collect();
            let node = parent_joint[l].map_or(links[l].node, |j| joints[j].node);
            let joint = parent_joint[l].map_or("?", |j| joints[j].name);
            return Err(src.error(
                node,
                format!(
                    "joint '{joint}': the links {} form a cycle",
                    names.join(" -> ")
                ),
            ));
        }
        let root = match roots.as_slice() {
            [root] => *root,
            [first, second, ..] => {
                return Err(src.error(
                    links[*second].node,
                    format!(
                        "link '{}' has no parent joint, but link '{}' (at {}) is already the \
                         root: a URDF must be a single tree",
                        links[*second].name,
                        links[*first].name,
                        src.loc(links[*first].node)
                    ),
                ));
            }
            // Without a root every link is on or below a cycle, reported above.
            [] => return Err(src.error(robot, "the URDF has no root link")),
        };
        if let Some(w) = links.iter().position(|l| l.name == "world")
            && w != root
        {
            return Err(src.error(
                links[w].node,
                "link 'world' is the world body: it must be the root link",
            ));
        }
        Ok(Tree {
            links,
            joints,
            children,
            root,
        })
    }
}

/// A `<mimic>` waiting for every joint to exist.
struct Mimic<'a, 'i> {
    node: Node<'a, 'i>,
    joint: usize,
    ctx: String,
}

struct Builder<'s, 'a, 'i> {
    src: &'s Src<'a, 'i>,
    tree: &'s Tree<'a, 'i>,
    m: Model,
    /// Mesh assets by file stem: one per distinct scale (MuJoCo's naming).
    mesh_ids: HashMap<String, Vec<usize>>,
    geom_names: HashSet<String>,
    mimics: Vec<Mimic<'a, 'i>>,
}

impl<'a, 'i> Builder<'_, 'a, 'i> {
    /// Every link, depth-first from the root, children in joint document order.
    fn bodies(&mut self) -> Result<()> {
        let tree = self.tree;
        // (link, parent body, joint from the parent link)
        let mut stack: Vec<(usize, usize, Option<usize>)> = vec![(tree.root, 0, None)];
        while let Some((link, parent, joint)) = stack.pop() {
            let def = &tree.links[link];
            let body = match joint {
                None if def.name == "world" => 0,
                None => common::add_body(
                    &mut self.m,
                    Some(def.name.to_string()),
                    0,
                    Vector3::zeros(),
                    UnitQuaternion::identity(),
                    self.src.loc(def.node),
                ),
                Some(j) => self.child_body(j, parent)?,
            };
            self.link(def, body)?;
            for &j in tree.children[link].iter().rev() {
                stack.push((tree.joints[j].child, body, Some(j)));
            }
        }
        Ok(())
    }

    /// The body of joint `j`'s child link under body `parent`, and its joint.
    fn child_body(&mut self, j: usize, parent: usize) -> Result<usize> {
        let src = self.src;
        let jd = &self.tree.joints[j];
        let n = jd.node;
        let ctx = format!("joint '{}'", jd.name);
        src.known_children(
            n,
            &[
                "origin",
                "parent",
                "child",
                "axis",
                "limit",
                "dynamics",
                "calibration",
                "mimic",
                "safety_controller",
            ],
            &ctx,
        )?;
        let (pos, quat) = src.origin(n, &ctx)?;
        let child = &self.tree.links[jd.child];
        let body = common::add_body(
            &mut self.m,
            Some(child.name.to_string()),
            parent,
            pos,
            quat,
            src.loc(child.node),
        );
        let limit = src.single(n, "limit", &ctx)?;
        let (mut lower, mut upper) = (0.0, 0.0);
        if let Some(l) = limit {
            lower = src.number(l, "lower", &ctx)?.unwrap_or(0.0);
            upper = src.number(l, "upper", &ctx)?.unwrap_or(0.0);
            src.number(l, "effort", &ctx)?;
            src.number(l, "velocity", &ctx)?;
        }
        let mimic = src.single(n, "mimic", &ctx)?;
        let kind = match jd.kind {
            Kind::Fixed if mimic.is_some() => {
                return Err(src.error(n, format!("{ctx}: a fixed joint cannot <mimic>")));
            }
            Kind::Fixed => return Ok(body),
            Kind::Revolute | Kind::Continuous => JointKind::Hinge,
            Kind::Prismatic => JointKind::Slide,
            Kind::Floating => {
                if parent != 0 {
                    return Err(src.error(
                        n,
                        format!(
                            "{ctx}: a floating joint must be a child joint of the link \
                             'world' (the root link is welded to the world)"
                        ),
                    ));
                }
                JointKind::Free
            }
        };
        let limited = matches!(jd.kind, Kind::Revolute | Kind::Prismatic);
        if limited {
            if limit.is_none() {
                let ty = if kind == JointKind::Hinge {
                    "revolute"
                } else {
                    "prismatic"
                };
                return Err(src.error(n, format!("{ctx}: a {ty} joint needs a <limit>")));
            }
            if lower >= upper {
                return Err(src.error(
                    limit.unwrap_or(n),
                    format!("{ctx}: <limit> lower {lower} is not below upper {upper}"),
                ));
            }
        }
        let axis = match (kind, src.single(n, "axis", &ctx)?) {
            (JointKind::Free, _) => Vector3::z(),
            (_, None) => Vector3::x(),
            (_, Some(a)) => {
                let v = Vector3::from(src.required_numbers::<3>(a, "xyz", &ctx)?);
                let norm = v.norm();
                if norm < 1e-14 {
                    return Err(src.error(a, format!("{ctx}: <axis> xyz has zero length")));
                }
                v / norm
            }
        };
        let (damping, frictionloss) = match src.single(n, "dynamics", &ctx)? {
            Some(d) => (
                src.non_negative(d, "damping", 0.0, &ctx)?,
                src.non_negative(d, "friction", 0.0, &ctx)?,
            ),
            None => (0.0, 0.0),
        };
        let q0 = match kind {
            JointKind::Free => vec![pos.x, pos.y, pos.z, quat.w, quat.i, quat.j, quat.k],
            _ => vec![0.0],
        };
        let jid = common::add_joint(
            &mut self.m,
            Joint {
                name: Some(jd.name.to_string()),
                kind,
                body,
                pos: Vector3::zeros(),
                axis,
                limited,
                range: if limited { [lower, upper] } else { [0.0, 0.0] },
                stiffness: 0.0,
                damping,
                armature: 0.0,
                frictionloss,
                solref_limit: SOLREF,
                solimp_limit: SOLIMP,
                qpos_adr: 0,
                dof_adr: 0,
                loc: src.loc(n),
            },
            &q0,
            &q0,
        );
        if let Some(node) = mimic {
            self.mimics.push(Mimic {
                node,
                joint: jid,
                ctx,
            });
        }
        Ok(body)
    }

    /// Inertia and collision geoms of `link`, attached to `body`.
    fn link(&mut self, link: &LinkDef<'a, 'i>, body: usize) -> Result<()> {
        let src = self.src;
        let ctx = format!("link '{}'", link.name);
        src.known_children(link.node, &["inertial", "visual", "collision"], &ctx)?;
        let inertial = src
            .single(link.node, "inertial", &ctx)?
            .map(|n| self.inertial(n, &ctx).map(|i| (n, i)))
            .transpose()?;
        let mut parts = Vec::new();
        let mut mesh = None;
        for c in elements(link.node).filter(|c| c.has_tag_name("collision")) {
            match self.collision(c, body, &ctx)? {
                Some(part) => parts.push(part),
                None => mesh = mesh.or(Some(c)),
            }
        }
        let (mass, ipos, inertia) = match inertial {
            Some((n, _)) if body == 0 => {
                return Err(src.error(
                    n,
                    "link 'world' is the world body: it cannot have an <inertial>",
                ));
            }
            Some((_, i)) => i,
            None if body == 0 => return Ok(()),
            None => {
                if let Some(c) = mesh {
                    return Err(src.error(
                        c,
                        format!(
                            "{ctx} has no <inertial>, and its inertia cannot be derived from \
                             a mesh collision geometry (meshes are not loaded): give it an \
                             <inertial>"
                        ),
                    ));
                }
                geom_inertia::combine(&parts)
            }
        };
        let b = &mut self.m.bodies[body];
        b.mass = mass;
        b.ipos = ipos;
        b.inertia = inertia;
        Ok(())
    }

    /// `(mass, centre of mass, inertia about it in link axes)` of an `<inertial>`.
    fn inertial(&self, n: Node<'a, 'i>, ctx: &str) -> Result<(f64, Vector3<f64>, Matrix3<f64>)> {
        let src = self.src;
        src.known_children(n, &["origin", "mass", "inertia"], ctx)?;
        let (pos, quat) = src.origin(n, ctx)?;
        let mass_el = src.one(n, "mass", ctx)?;
        let [mass] = src.required_numbers::<1>(mass_el, "value", ctx)?;
        if mass < 0.0 {
            return Err(src.error(mass_el, format!("{ctx}: mass {mass} is negative")));
        }
        let el = src.one(n, "inertia", ctx)?;
        let mut v = [0.0; 6];
        for (x, k) in v.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
            [*x] = src.required_numbers::<1>(el, k, ctx)?;
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = v;
        let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let eig = SymmetricEigen::new(i).eigenvalues;
        if let Some(msg) = common::principal_problem(&eig) {
            return Err(src.error(el, format!("{ctx}: {msg}")));
        }
        if mass > 0.0 && eig.min() <= 1e-12 * eig.max() {
            return Err(src.error(
                el,
                format!(
                    "{ctx}: inertia is not positive definite (principal moments {}, {}, {}) \
                     for mass {mass}",
                    eig[0], eig[1], eig[2]
                ),
            ));
        }
        let r = quat.to_rotation_matrix().into_inner();
        Ok((mass, pos, r * i * r.transpose()))
    }

    /// Adds the geom of a `<collision>`; returns its inertia at density 1000
    /// (None for a mesh).
    fn collision(&mut self, c: Node<'a, 'i>, body: usize, ctx: &str) -> Result<Option<Part>> {
        let src = self.src;
        src.known_children(c, &["origin", "geometry"], ctx)?;
        let (pos, quat) = src.origin(c, ctx)?;
        let g = src.one(c, "geometry", ctx)?;
        let mut shapes = elements(g);
        let s = shapes
            .next()
            .ok_or_else(|| src.error(g, format!("{ctx}: empty <geometry>")))?;
        if let Some(extra) = shapes.next() {
            return Err(src.error(extra, format!("{ctx}: a <geometry> has exactly one shape")));
        }
        let (shape, size) = match s.tag_name().name() {
            "box" => {
                let d = src.required_numbers::<3>(s, "size", ctx)?;
                if d.iter().any(|&x| x <= 0.0) {
                    return Err(src.error(s, format!("{ctx}: box sizes must be positive")));
                }
                (GeomShape::Box, d.map(|x| x / 2.0))
            }
            "cylinder" | "capsule" => {
                let r = src.positive(s, "radius", ctx)?;
                let l = src.positive(s, "length", ctx)?;
                let shape = if s.has_tag_name("cylinder") {
                    GeomShape::Cylinder
                } else {
                    GeomShape::Capsule
                };
                (shape, [r, l / 2.0, 0.0])
            }
            "sphere" => (
                GeomShape::Sphere,
                [src.positive(s, "radius", ctx)?, 0.0, 0.0],
            ),
            "mesh" => {
                let file = src.required(s, "filename", ctx)?;
                let scale = src.numbers::<3>(s, "scale", ctx)?.unwrap_or([1.0; 3]);
                (GeomShape::Mesh(self.mesh(file, scale)), [0.0; 3])
            }
            other => {
                return Err(src.error(s, format!("{ctx}: unknown geometry <{other}>")));
            }
        };
        let volume = geom_inertia::volume(&shape, &size);
        let mass = volume.map_or(0.0, |v| DENSITY * v);
        // MuJoCo keeps the first geom of a name and leaves repeats unnamed.
        let name = c
            .attribute("name")
            .filter(|n| !n.is_empty() && self.geom_names.insert(n.to_string()))
            .map(str::to_string);
        self.m.geoms.push(Geom {
            name,
            body,
            shape: shape.clone(),
            size,
            pos,
            quat,
            mass,
            friction: FRICTION,
            condim: 3,
            contype: 1,
            conaffinity: 1,
            solref: SOLREF,
            solimp: SOLIMP,
            margin: 0.0,
            gap: 0.0,
            priority: 0,
            solmix: 1.0,
            loc: src.loc(c),
        });
        Ok(
            geom_inertia::principal_inertia(&shape, &size, mass).map(|principal| Part {
                mass,
                pos,
                quat,
                principal,
            }),
        )
    }

    /// The mesh asset of `file` at `scale`: named by the file stem, with the
    /// index appended for a second scale of the same file (MuJoCo's naming).
    fn mesh(&mut self, file: &str, scale: [f64; 3]) -> usize {
        let base = file.rsplit(['/', '\\']).next().unwrap_or(file);
        let stem = base.rsplit_once('.').map_or(base, |(s, _)| s).to_string();
        let ids = self.mesh_ids.entry(stem.clone()).or_default();
        if let Some(&id) = ids.iter().find(|&&id| self.m.meshes[id].scale == scale) {
            return id;
        }
        let name = match ids.len() {
            0 => stem,
            k => format!("{stem}{k}"),
        };
        let id = self.m.meshes.len();
        ids.push(id);
        self.m.meshes.push(Mesh {
            name,
            file: Some(file.to_string()),
            scale,
        });
        id
    }

    /// `<mimic>`s as joint equalities (every joint exists now).
    fn mimics(&mut self) -> Result<()> {
        let src = self.src;
        for mimic in std::mem::take(&mut self.mimics) {
            let (n, ctx) = (mimic.node, &mimic.ctx);
            let target = src.required(n, "joint", ctx)?;
            let other = self.m.joint(target).ok_or_else(|| {
                src.error(
                    n,
                    format!("{ctx}: <mimic> joint '{target}' is not a moving joint of the model"),
                )
            })?;
            for j in [mimic.joint, other] {
                if self.m.joints[j].kind == JointKind::Free {
                    return Err(src.error(
                        n,
                        format!("{ctx}: a floating joint cannot mimic or be mimicked"),
                    ));
                }
            }
            let multiplier = src.number(n, "multiplier", ctx)?.unwrap_or(1.0);
            let offset = src.number(n, "offset", ctx)?.unwrap_or(0.0);
            self.m.equalities.push(Equality::Joint {
                joint1: mimic.joint,
                joint2: Some(other),
                polycoef: [offset, multiplier, 0.0, 0.0, 0.0],
                active: true,
            });
        }
        Ok(())
    }
}
