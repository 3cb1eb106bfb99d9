//! The immutable robot model: bodies, joints, dofs, geoms, sites, actuators and
//! equality constraints, in MuJoCo's order and conventions.
//!
//! Bodies are numbered depth-first in document order with 0 the world; a
//! body's parent always has a smaller index. Joints are numbered in document
//! order and own consecutive `qpos`/`qvel` ranges: free = 7/6 (position, then
//! quaternion w,x,y,z / world-frame linear then body-frame angular velocity),
//! ball = 4/3 (quaternion / body-frame angular velocity), hinge and slide = 1/1.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

/// Where an element was defined: file and 1-based line.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Location {
    /// The file the element came from.
    pub file: Arc<PathBuf>,
    /// 1-based line number.
    pub line: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// Kind of a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Six dofs: 3 translation (world frame) + 3 rotation (body frame). Top-level bodies only.
    Free,
    /// Three rotational dofs (body frame), quaternion position.
    Ball,
    /// One translational dof along `axis`.
    Slide,
    /// One rotational dof about `axis` through `pos`.
    Hinge,
}

impl JointKind {
    /// Number of `qpos` entries.
    pub fn nq(self) -> usize {
        match self {
            JointKind::Free => 7,
            JointKind::Ball => 4,
            JointKind::Slide | JointKind::Hinge => 1,
        }
    }

    /// Number of `qvel` entries (dofs).
    pub fn nv(self) -> usize {
        match self {
            JointKind::Free => 6,
            JointKind::Ball => 3,
            JointKind::Slide | JointKind::Hinge => 1,
        }
    }

    /// MuJoCo's name of the joint type.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Free => "free",
            JointKind::Ball => "ball",
            JointKind::Slide => "slide",
            JointKind::Hinge => "hinge",
        }
    }
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name, if any.
    pub name: Option<String>,
    /// Parent body index (the world is its own parent).
    pub parent: usize,
    /// Top-level ancestor (child of the world); 0 for the world.
    pub root: usize,
    /// Position of the body frame in the parent frame.
    pub pos: Vector3<f64>,
    /// Orientation of the body frame in the parent frame.
    pub quat: UnitQuaternion<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub ipos: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body-frame axes.
    pub inertia: Matrix3<f64>,
    /// A mocap body (fixed in dynamics, moved by the user).
    pub mocap: bool,
    /// First joint index of this body.
    pub joint_start: usize,
    /// Number of joints of this body.
    pub joint_count: usize,
    /// First dof index of this body.
    pub dof_start: usize,
    /// Number of dofs of this body.
    pub dof_count: usize,
    /// Last dof of the nearest body at or above this one that has dofs: the
    /// start of the dof chain that moves this body.
    pub dof_chain_end: Option<usize>,
    /// Where it was defined.
    pub loc: Location,
}

/// A joint.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name, if any.
    pub name: Option<String>,
    /// Joint kind.
    pub kind: JointKind,
    /// Body the joint moves.
    pub body: usize,
    /// Anchor in the body frame.
    pub pos: Vector3<f64>,
    /// Unit axis in the body frame (hinge, slide).
    pub axis: Vector3<f64>,
    /// Whether the range is enforced.
    pub limited: bool,
    /// Range in SI units (radians for hinge and ball).
    pub range: [f64; 2],
    /// Spring stiffness.
    pub stiffness: f64,
    /// Damping (every dof of the joint).
    pub damping: f64,
    /// Armature (every dof of the joint).
    pub armature: f64,
    /// Dry friction (constraint; not part of the smooth dynamics).
    pub frictionloss: f64,
    /// Limit constraint solref (time constant, damping ratio).
    pub solref_limit: [f64; 2],
    /// Limit constraint solimp.
    pub solimp_limit: [f64; 5],
    /// First `qpos` index.
    pub qpos_adr: usize,
    /// First dof index.
    pub dof_adr: usize,
    /// Where it was defined.
    pub loc: Location,
}

/// One degree of freedom.
#[derive(Clone, Debug)]
pub struct Dof {
    /// Body it moves.
    pub body: usize,
    /// Joint it belongs to.
    pub joint: usize,
    /// Parent dof in the kinematic tree.
    pub parent: Option<usize>,
    /// Armature (added to M's diagonal).
    pub armature: f64,
    /// Viscous damping.
    pub damping: f64,
    /// Dry friction loss.
    pub frictionloss: f64,
}

/// Geometric shape of a geom.
#[derive(Clone, Debug, PartialEq)]
pub enum GeomShape {
    /// Infinite plane (z up); size = half extents of the rendered part.
    Plane,
    /// Sphere of radius `size[0]`.
    Sphere,
    /// Capsule of radius `size[0]`, half-length `size[1]` along z.
    Capsule,
    /// Ellipsoid with semi-axes `size`.
    Ellipsoid,
    /// Cylinder of radius `size[0]`, half-height `size[1]` along z.
    Cylinder,
    /// Box with half-sizes `size`.
    Box,
    /// Mesh asset, by index into [`Model::meshes`].
    Mesh(usize),
}

/// A collision/visual geometry attached to a body.
#[derive(Clone, Debug)]
pub struct Geom {
    /// Name, if any.
    pub name: Option<String>,
    /// Body it belongs to.
    pub body: usize,
    /// Shape.
    pub shape: GeomShape,
    /// Size parameters (meaning by shape).
    pub size: [f64; 3],
    /// Position in the body frame.
    pub pos: Vector3<f64>,
    /// Orientation in the body frame.
    pub quat: UnitQuaternion<f64>,
    /// Mass this geom contributes when inertia comes from geoms.
    pub mass: f64,
    /// Sliding, torsional, rolling friction.
    pub friction: [f64; 3],
    /// Contact dimensionality.
    pub condim: u32,
    /// Contact type bitmask.
    pub contype: u32,
    /// Contact affinity bitmask.
    pub conaffinity: u32,
    /// Contact solref.
    pub solref: [f64; 2],
    /// Contact solimp.
    pub solimp: [f64; 5],
    /// Contact margin.
    pub margin: f64,
    /// Contact gap.
    pub gap: f64,
    /// Contact priority: in a pair, the higher one's `solref`/`solimp`
    /// (and friction) are used.
    pub priority: i64,
    /// Weight of this geom's `solref`/`solimp` when mixed with a geom of the
    /// same priority.
    pub solmix: f64,
    /// Where it was defined.
    pub loc: Location,
}

/// A mesh asset (the oracle keeps its name and file; it does not load it).
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Name (defaults to the file stem).
    pub name: String,
    /// File as written in the model.
    pub file: Option<String>,
    /// Scale.
    pub scale: [f64; 3],
}

/// A site: a named frame on a body.
#[derive(Clone, Debug)]
pub struct Site {
    /// Name, if any.
    pub name: Option<String>,
    /// Body it belongs to.
    pub body: usize,
    /// Position in the body frame.
    pub pos: Vector3<f64>,
    /// Orientation in the body frame.
    pub quat: UnitQuaternion<f64>,
}

/// An actuator with a joint transmission: force = gain·ctrl + bias₀ + bias₁·q + bias₂·q̇,
/// times `gear`, applied to the joint.
#[derive(Clone, Debug)]
pub struct Actuator {
    /// Name, if any.
    pub name: Option<String>,
    /// The element it came from (`motor`, `position`, `velocity`, `general`).
    pub kind: String,
    /// Joint it drives.
    pub joint: usize,
    /// Transmission gear (first component).
    pub gear: f64,
    /// Fixed gain.
    pub gain: f64,
    /// Affine bias parameters `[b0, b1, b2]`.
    pub bias: [f64; 3],
    /// Control range, if limited.
    pub ctrlrange: Option<[f64; 2]>,
    /// Force range, if limited.
    pub forcerange: Option<[f64; 2]>,
}

/// An equality constraint.
#[derive(Clone, Debug)]
pub enum Equality {
    /// Weld `body2`'s frame to `body1`'s at the given relative pose.
    Weld {
        /// First body.
        body1: usize,
        /// Second body (the world if absent).
        body2: usize,
        /// solref.
        solref: [f64; 2],
        /// solimp.
        solimp: [f64; 5],
        /// Relative position, if specified.
        relpos: Option<Vector3<f64>>,
        /// Relative orientation, if specified.
        relquat: Option<UnitQuaternion<f64>>,
        /// Torque scale.
        torquescale: f64,
        /// Initially active.
        active: bool,
    },
    /// Connect (ball constraint) of two bodies at `anchor` in body1's frame.
    Connect {
        /// First body.
        body1: usize,
        /// Second body.
        body2: usize,
        /// Anchor in body1's frame.
        anchor: Vector3<f64>,
        /// Initially active.
        active: bool,
    },
    /// Polynomial coupling of two joints.
    Joint {
        /// First joint.
        joint1: usize,
        /// Second joint (None: fixes joint1).
        joint2: Option<usize>,
        /// Polynomial coefficients.
        polycoef: [f64; 5],
        /// Initially active.
        active: bool,
    },
}

/// Global options (`<option>` and `<flag>`).
#[derive(Clone, Debug)]
pub struct Options {
    /// Integration timestep (s).
    pub timestep: f64,
    /// Gravity (m/s²).
    pub gravity: Vector3<f64>,
    /// Gravity enabled (`<flag gravity>`).
    pub gravity_enabled: bool,
    /// Joint springs enabled (`<flag spring>`).
    pub spring_enabled: bool,
    /// Joint dampers enabled (`<flag damper>`).
    pub damper_enabled: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            timestep: 0.002,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            gravity_enabled: true,
            spring_enabled: true,
            damper_enabled: true,
        }
    }
}

/// The parsed, compiled model.
#[derive(Clone, Debug)]
pub struct Model {
    /// File it was read from.
    pub source: Arc<PathBuf>,
    /// Options.
    pub opt: Options,
    /// Bodies; index 0 is the world.
    pub bodies: Vec<Body>,
    /// Joints in document order.
    pub joints: Vec<Joint>,
    /// Degrees of freedom.
    pub dofs: Vec<Dof>,
    /// Geoms in document order.
    pub geoms: Vec<Geom>,
    /// Sites in document order.
    pub sites: Vec<Site>,
    /// Mesh assets.
    pub meshes: Vec<Mesh>,
    /// Actuators in document order.
    pub actuators: Vec<Actuator>,
    /// Equality constraints.
    pub equalities: Vec<Equality>,
    /// Excluded contact body pairs.
    pub excludes: Vec<(usize, usize)>,
    /// Number of position coordinates.
    pub nq: usize,
    /// Number of dofs.
    pub nv: usize,
    /// Reference configuration (joint `ref`, body pose for free joints, identity for balls).
    pub qpos0: Vec<f64>,
    /// Spring reference configuration.
    pub qpos_spring: Vec<f64>,
}

impl Body {
    /// No dof moves this body (`dof_chain_end` is `None`): its frame is fixed
    /// in the world, so [`crate::Data::new`] computes it once and the
    /// per-configuration algorithms skip it.
    pub fn is_static(&self) -> bool {
        self.dof_chain_end.is_none()
    }
}

impl Model {
    /// Index of the body called `name`.
    pub fn body(&self, name: &str) -> Option<usize> {
        self.bodies
            .iter()
            .position(|b| b.name.as_deref() == Some(name))
    }

    /// Index of the joint called `name`.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints
            .iter()
            .position(|j| j.name.as_deref() == Some(name))
    }

    /// Index of the site called `name`.
    pub fn site(&self, name: &str) -> Option<usize> {
        self.sites
            .iter()
            .position(|s| s.name.as_deref() == Some(name))
    }

    /// Index of the geom called `name`.
    pub fn geom(&self, name: &str) -> Option<usize> {
        self.geoms
            .iter()
            .position(|g| g.name.as_deref() == Some(name))
    }

    /// A name for each dof: the joint's name, with `[k]` appended for the
    /// k-th dof of a ball or free joint ("" for unnamed joints).
    pub fn dof_names(&self) -> Vec<String> {
        self.dofs
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let j = &self.joints[d.joint];
                let name = j.name.clone().unwrap_or_default();
                if j.kind.nv() > 1 {
                    format!("{name}[{}]", i - j.dof_adr)
                } else {
                    name
                }
            })
            .collect()
    }

    /// Total mass of the subtree rooted at each body.
    pub fn subtree_mass(&self) -> Vec<f64> {
        let mut m: Vec<f64> = self.bodies.iter().map(|b| b.mass).collect();
        for i in (1..self.bodies.len()).rev() {
            let p = self.bodies[i].parent;
            m[p] += m[i];
        }
        m
    }
}
