//! Building the rapier world from an oracle [`Model`].
//!
//! Body mapping (oracle body → rapier):
//! - a body with one hinge or slide joint → a dynamic multibody link whose
//!   mass properties are exactly the oracle's (`ipos`, full `inertia`;
//!   colliders have density 0);
//! - a jointless body below a moving body → merged into that body's rapier
//!   body (mass properties combined, colliders attached at the relative pose);
//! - a body with a free joint → a dynamic rigid body (not a multibody link);
//! - a body with no dof on its path to the world → a fixed rigid body, created
//!   only if it has colliders or is the parent of a moving body (then it is
//!   the fixed root of the multibody: `torso_lift_link` for the locked Fetch).
//!
//! A moving rapier body's frame is its principal inertia frame `P` (see
//! [`principal`]); every oracle body `b` sits at the fixed pose
//! `offset[b] = P⁻¹ · rel[b]` in its rapier body (`rel`: pose in the carrying
//! oracle body; identity for the carrier itself). Static bodies: `P = I`.
//!
//! Joints: `local_frame1 = offset[parent] · (body.pos, body.quat) · A`,
//! `local_frame2 = offset[body] · A` with `A = (jnt.pos, R)` and `R` the
//! minimal rotation taking rapier's free axis +X onto `jnt.axis`; the child's
//! oracle frame is then `parent · (pos, quat) · T(jnt.pos) · Rot(axis, c) ·
//! T(−jnt.pos)` (hinge) or `parent · (pos, quat) · T(axis · c)` (slide), i.e.
//! MuJoCo's kinematics with rapier coordinate `c = q − qpos0`.

use super::SceneOptions;
use super::convert::{Inertial, pose, symmetric_eigen3, vec_to_glam};
use super::error::SceneError;
use super::layout::{BodyFrame, ColliderInfo, ContactRole, FreeBody, Layout, RobotJoint};
use super::world::World;
use nalgebra::Matrix3;
use piper_oracle::model::{GeomShape, JointKind, Model};
use piper_oracle::{Data, kinematics};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};
use rapier3d_f64::prelude::*;

/// Collision group of robot colliders.
const ROBOT: Group = Group::GROUP_1;
/// Collision group of static environment colliders.
const ENVIRONMENT: Group = Group::GROUP_2;
/// Collision group of object colliders.
const OBJECT: Group = Group::GROUP_3;

/// How one oracle body is simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// No dof on the path to the world.
    Static,
    /// Has a hinge or slide joint.
    Link,
    /// Has a free joint.
    Free,
    /// Jointless, rigidly attached to the moving body `rep`.
    Merged(usize),
}

/// The rapier world and the mapping, before settling.
pub(crate) struct Built {
    pub world: World,
    pub layout: Layout,
}

fn body_name(model: &Model, b: usize) -> String {
    model.bodies[b]
        .name
        .clone()
        .unwrap_or_else(|| format!("#{b}"))
}

/// Classifies every body (index 0, the world, is static).
fn classify(model: &Model) -> Result<Vec<Kind>, SceneError> {
    let mut kinds = vec![Kind::Static; model.bodies.len()];
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let parent_kind = kinds[body.parent];
        let rep_parent = match parent_kind {
            Kind::Static => None,
            Kind::Link | Kind::Free => Some(body.parent),
            Kind::Merged(r) => Some(r),
        };
        kinds[b] = match body.joint_count {
            0 => rep_parent.map_or(Kind::Static, Kind::Merged),
            1 => {
                let jnt = &model.joints[body.joint_start];
                match jnt.kind {
                    JointKind::Hinge | JointKind::Slide => {
                        if let Some(r) = rep_parent
                            && kinds[r] == Kind::Free
                        {
                            return Err(SceneError::Unsupported(format!(
                                "body '{}': a hinge/slide joint below a free body",
                                body_name(model, b)
                            )));
                        }
                        Kind::Link
                    }
                    JointKind::Free => Kind::Free,
                    JointKind::Ball => {
                        return Err(SceneError::Unsupported(format!(
                            "body '{}': ball joints are not simulated",
                            body_name(model, b)
                        )));
                    }
                }
            }
            n => {
                return Err(SceneError::Unsupported(format!(
                    "body '{}' has {n} joints (at most one is simulated)",
                    body_name(model, b)
                )));
            }
        };
    }
    Ok(kinds)
}

/// Rejects joint features the scene does not simulate.
fn check_joints(model: &Model) -> Result<(), SceneError> {
    for jnt in &model.joints {
        let name = jnt.name.as_deref().unwrap_or("?");
        if jnt.frictionloss != 0.0 {
            return Err(SceneError::Unsupported(format!(
                "joint '{name}': frictionloss is not simulated"
            )));
        }
        if jnt.kind == JointKind::Free && (jnt.armature != 0.0 || jnt.stiffness != 0.0) {
            return Err(SceneError::Unsupported(format!(
                "free joint '{name}': armature/stiffness are not simulated"
            )));
        }
    }
    Ok(())
}

/// The principal inertia frame of a moving body (pose in the body frame: at
/// the centre of mass, axes along the principal axes, found by Jacobi
/// rotations) and the rapier mass properties in that frame (COM at the
/// origin, diagonal inertia).
///
/// rapier's rigid-body frame is this principal frame, not the oracle body
/// frame: rapier re-diagonalises a body's inertia with glam's closed-form
/// eigensolver whenever it sums collider and additional mass properties,
/// which is only ~1e-8 accurate for repeated eigenvalues (Fetch's
/// `wrist_flex_link`: 0.0042, 0.0042, 0.0018) but exact for a diagonal input.
fn principal(
    model: &Model,
    b: usize,
    inertial: &Inertial,
) -> Result<(Pose, MassProperties), SceneError> {
    let err = |message: String| SceneError::MassProperties {
        body: body_name(model, b),
        message,
    };
    if inertial.mass.is_nan() || inertial.mass <= 0.0 {
        return Err(err(format!(
            "a moving body needs a positive mass (got {})",
            inertial.mass
        )));
    }
    let (e, v) = symmetric_eigen3(&inertial.inertia);
    if e.iter().any(|&x| x.is_nan() || x <= 0.0) {
        return Err(err(format!(
            "a moving body needs a positive definite inertia (eigenvalues {:?})",
            e.as_slice()
        )));
    }
    let frame = Matrix::from_cols(
        Vector::new(v[(0, 0)], v[(1, 0)], v[(2, 0)]),
        Vector::new(v[(0, 1)], v[(1, 1)], v[(2, 1)]),
        Vector::new(v[(0, 2)], v[(1, 2)], v[(2, 2)]),
    );
    let rotation = if v == Matrix3::identity() {
        Rotation::IDENTITY
    } else {
        Rotation::from_mat3(&frame).normalize()
    };
    Ok((
        Pose::from_parts(vec_to_glam(&inertial.com), rotation),
        MassProperties::new(Vector::ZERO, inertial.mass, Vector::new(e[0], e[1], e[2])),
    ))
}

/// The inertial of a body in its own frame.
fn own_inertial(model: &Model, b: usize) -> Inertial {
    let body = &model.bodies[b];
    Inertial {
        mass: body.mass,
        com: body.ipos,
        inertia: body.inertia,
    }
}

/// Half extent (m) of the box that stands in for a MuJoCo plane: far beyond
/// any reach of a Fetch scene (the table is 0.7 m across, the arm about 1 m
/// long), so within it the box's top face is the plane.
const PLANE_HALF_EXTENT: f64 = 50.0;

/// The collider shape of a geom (in the geom frame), or `None` for geoms that
/// take part in no contact (`contype = conaffinity = 0`).
fn collider_shape(model: &Model, g: usize) -> Result<Option<(ColliderBuilder, Pose)>, SceneError> {
    let geom = &model.geoms[g];
    if geom.contype == 0 && geom.conaffinity == 0 {
        return Ok(None);
    }
    let s = geom.size;
    let name = || geom.name.clone().unwrap_or_else(|| format!("#{g}"));
    let (builder, local) = match geom.shape {
        GeomShape::Box => (ColliderBuilder::cuboid(s[0], s[1], s[2]), Pose::IDENTITY),
        GeomShape::Sphere => (ColliderBuilder::ball(s[0]), Pose::IDENTITY),
        GeomShape::Capsule => (ColliderBuilder::capsule_z(s[1], s[0]), Pose::IDENTITY),
        // rapier's cylinder is along its local Y; MuJoCo's along z: turn Y onto z.
        GeomShape::Cylinder => (
            ColliderBuilder::cylinder(s[1], s[0]),
            Pose::from_rotation(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2)),
        ),
        // An infinite plane with normal +z: the solid below it, as a box of
        // `PLANE_HALF_EXTENT` whose top face is the plane. A half-space would
        // be exact, but its bounding box is infinite, so rapier's broad phase
        // pairs it with every moving collider and the narrow phase tests
        // each pair at every substep (on Push 11 of 16 pairs, none touching:
        // 9 % of a step's instructions). The box pairs only with colliders
        // near the floor.
        GeomShape::Plane => (
            ColliderBuilder::cuboid(PLANE_HALF_EXTENT, PLANE_HALF_EXTENT, PLANE_HALF_EXTENT),
            Pose::from_translation(Vector::new(0.0, 0.0, -PLANE_HALF_EXTENT)),
        ),
        GeomShape::Ellipsoid => {
            return Err(SceneError::Unsupported(format!(
                "geom '{}': ellipsoid collision shapes are not simulated",
                name()
            )));
        }
        GeomShape::Mesh(_) => {
            return Err(SceneError::Unsupported(format!(
                "geom '{}': mesh collision shapes are not simulated (replace them by primitives)",
                name()
            )));
        }
    };
    Ok(Some((builder, pose(&geom.pos, &geom.quat) * local)))
}

/// Builds the rapier world (not yet settled: assembly ids are resolved by the caller).
pub(crate) fn build(model: &Model, opts: &SceneOptions) -> Result<Built, SceneError> {
    check_joints(model)?;
    let kinds = classify(model)?;
    let nb = model.bodies.len();
    let mut data = Data::new(model);
    kinematics::forward(model, &mut data, &model.qpos0)?;
    let world_pose = |b: usize| pose(&data.xpos[b], &data.xquat[b]);

    // Representative (rapier-carrying) body of every body and its pose in
    // the representative's (oracle) frame.
    let mut rep = vec![0usize; nb];
    let mut rel = vec![Pose::IDENTITY; nb];
    for b in 0..nb {
        if let Kind::Merged(_) = kinds[b] {
            let p = model.bodies[b].parent;
            rep[b] = rep[p];
            rel[b] = rel[p] * pose(&model.bodies[b].pos, &model.bodies[b].quat);
        } else {
            rep[b] = b;
        }
    }

    // Which static bodies need a rapier body: colliders or moving children.
    let mut needs_body = vec![false; nb];
    for g in 0..model.geoms.len() {
        let geom = &model.geoms[g];
        if geom.contype != 0 || geom.conaffinity != 0 {
            needs_body[rep[geom.body]] = true;
        }
    }
    for b in 1..nb {
        match kinds[b] {
            Kind::Link => {
                needs_body[b] = true;
                needs_body[rep[model.bodies[b].parent]] = true;
            }
            Kind::Free => needs_body[b] = true,
            _ => {}
        }
    }

    // Robot = the top-level subtrees that contain a hinge/slide joint.
    let robot_roots: Vec<usize> = (1..nb)
        .filter(|&b| kinds[b] == Kind::Link)
        .map(|b| model.bodies[b].root)
        .collect();
    let role_of = |b: usize| -> ContactRole {
        if kinds[rep[b]] == Kind::Free {
            ContactRole::Object
        } else if robot_roots.contains(&model.bodies[b].root) && b != 0 {
            ContactRole::Robot
        } else {
            ContactRole::Environment
        }
    };
    for &(b1, b2) in &model.excludes {
        if role_of(b1) != ContactRole::Robot || role_of(b2) != ContactRole::Robot {
            return Err(SceneError::Unsupported(format!(
                "contact exclude '{}'–'{}': only robot–robot excludes are supported \
                 (robot self-contacts are off anyway)",
                body_name(model, b1),
                body_name(model, b2)
            )));
        }
    }

    // Merged inertials of moving bodies.
    let mut inertial = vec![Inertial::ZERO; nb];
    for b in 0..nb {
        match kinds[b] {
            Kind::Link | Kind::Free => inertial[b] = own_inertial(model, b),
            Kind::Merged(r) => {
                let part = own_inertial(model, b).transformed(&rel[b]);
                inertial[r] = inertial[r].combined(&part);
            }
            Kind::Static => {}
        }
    }
    let object_scale = |b: usize| -> Result<(f64, f64), SceneError> {
        let m = inertial[b].mass;
        match opts.object_mass {
            None => Ok((m, 1.0)),
            Some(new) if new > 0.0 && new.is_finite() && m > 0.0 => Ok((new, new / m)),
            Some(new) => Err(SceneError::Options(format!(
                "object mass override {new} for body '{}' (mass {m})",
                body_name(model, b)
            ))),
        }
    };

    // Principal frames of the moving bodies (identity for static ones), and
    // every body's pose in its rapier body's frame.
    let mut frame = vec![Pose::IDENTITY; nb];
    let mut mprops = vec![None; nb];
    for b in 0..nb {
        let scaled = match kinds[b] {
            Kind::Link => inertial[b],
            Kind::Free => {
                let (mass, scale) = object_scale(b)?;
                Inertial {
                    mass,
                    com: inertial[b].com,
                    inertia: inertial[b].inertia * scale,
                }
            }
            _ => continue,
        };
        let (p, mp) = principal(model, b, &scaled)?;
        frame[b] = p;
        mprops[b] = Some((mp, scaled));
    }
    let offset: Vec<Pose> = (0..nb).map(|b| frame[rep[b]].inverse() * rel[b]).collect();

    let mut world = World::new();
    let mut slot_of = vec![usize::MAX; nb];
    let mut slots = Vec::new();
    let mut link_slots = Vec::new();
    let mut free = Vec::new();
    for b in 0..nb {
        if !needs_body[b] {
            continue;
        }
        let builder = match (kinds[b], mprops[b]) {
            (Kind::Link, Some((mp, _))) => RigidBodyBuilder::dynamic()
                .pose(world_pose(b) * frame[b])
                .additional_mass_properties(mp)
                .can_sleep(false),
            (Kind::Free, Some((mp, scaled))) => {
                // MuJoCo's free-joint damping c (per dof, implicit under
                // eulerdamp) as rapier's implicit damping rates v/(1 + dt·d):
                // d = c/m for the translation and c/Ī for the rotation, Ī the
                // mean principal inertia (exact for the isotropic cube).
                let jnt = &model.joints[model.bodies[b].joint_start];
                let c = if model.opt.damper_enabled {
                    jnt.damping
                } else {
                    0.0
                };
                let mean_inertia = scaled.inertia.trace() / 3.0;
                RigidBodyBuilder::dynamic()
                    .pose(world_pose(b) * frame[b])
                    .additional_mass_properties(mp)
                    .linear_damping(c / scaled.mass)
                    .angular_damping(if mean_inertia > 0.0 {
                        c / mean_inertia
                    } else {
                        0.0
                    })
                    .can_sleep(false)
            }
            _ => RigidBodyBuilder::fixed().pose(world_pose(b)),
        };
        let handle = world.bodies.insert(builder);
        slot_of[b] = slots.len();
        if kinds[b] == Kind::Link {
            link_slots.push(slots.len());
        }
        if kinds[b] == Kind::Free {
            let jnt = &model.joints[model.bodies[b].joint_start];
            free.push(FreeBody {
                qpos_adr: jnt.qpos_adr,
                dof_adr: jnt.dof_adr,
                handle,
                offset: offset[b],
                com: frame[b].translation,
            });
        }
        slots.push(handle);
    }

    // Fingers: leaf links moved by a slide joint.
    let fingers: Vec<usize> = (1..nb)
        .filter(|&b| {
            kinds[b] == Kind::Link
                && model.joints[model.bodies[b].joint_start].kind == JointKind::Slide
                && !(1..nb).any(|c| kinds[c] == Kind::Link && rep[model.bodies[c].parent] == b)
        })
        .collect();

    // Colliders.
    let mut colliders = Vec::new();
    for g in 0..model.geoms.len() {
        let Some((builder, local)) = collider_shape(model, g)? else {
            continue;
        };
        let body = model.geoms[g].body;
        let r = rep[body];
        let role = role_of(body);
        let mut friction = model.geoms[g].friction[0];
        if role == ContactRole::Object
            && let Some(mu) = opts.object_friction
        {
            friction = mu;
        }
        let (member, filter) = match role {
            ContactRole::Robot => (ROBOT, ENVIRONMENT | OBJECT),
            ContactRole::Environment => (ENVIRONMENT, ROBOT | OBJECT),
            ContactRole::Object => (OBJECT, ROBOT | ENVIRONMENT | OBJECT),
        };
        let slot = slot_of[r];
        let collider = builder
            .position(offset[body] * local)
            .density(0.0)
            .friction(friction)
            .friction_combine_rule(opts.friction_combine)
            .restitution(opts.restitution)
            .restitution_combine_rule(CoefficientCombineRule::Max)
            .collision_groups(InteractionGroups::new(
                member,
                filter,
                InteractionTestMode::And,
            ))
            .user_data(colliders.len() as u128);
        world
            .colliders
            .insert_with_parent(collider, slots[slot], &mut world.bodies);
        colliders.push(ColliderInfo {
            geom: g,
            body,
            role,
            slot,
            finger: fingers.iter().position(|&f| f == r),
        });
    }

    // Multibody joints, parents first (body order).
    let mut robot = Vec::new();
    for b in 1..nb {
        if kinds[b] != Kind::Link {
            continue;
        }
        let body = &model.bodies[b];
        let jnt = &model.joints[body.joint_start];
        let p = body.parent;
        let parent_handle = slots[slot_of[rep[p]]];
        let child_handle = slots[slot_of[b]];
        let r = GenericJoint::complete_ang_frame(vec_to_glam(&jnt.axis).normalize());
        let anchor = Pose::from_parts(vec_to_glam(&jnt.pos), r);
        let frame1 = offset[p] * pose(&body.pos, &body.quat) * anchor;
        let frame2 = offset[b] * anchor;
        let slide = jnt.kind == JointKind::Slide;
        let (mask, axis) = if slide {
            (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX)
        } else {
            (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX)
        };
        let q0 = model.qpos0[jnt.qpos_adr];
        let mut jb = GenericJointBuilder::new(mask)
            .local_frame1(frame1)
            .local_frame2(frame2)
            .contacts_enabled(false);
        if jnt.limited {
            jb = jb.limits(axis, [jnt.range[0] - q0, jnt.range[1] - q0]);
        }
        let refused = || {
            SceneError::Rapier(format!(
                "cannot insert the joint of body '{}'",
                body_name(model, b)
            ))
        };
        world
            .multibody_joints
            .insert(parent_handle, child_handle, jb.build(), true)
            .ok_or_else(refused)?;
        let multibody = world
            .multibody_joints
            .rigid_body_link(child_handle)
            .ok_or_else(refused)?
            .multibody;
        robot.push(RobotJoint {
            dof: jnt.dof_adr,
            qpos_adr: jnt.qpos_adr,
            qpos0: q0,
            slide,
            child: child_handle,
            parent: parent_handle,
            axis_in_parent: frame1.rotation * Vector::X,
            stiffness: if model.opt.spring_enabled {
                jnt.stiffness
            } else {
                0.0
            },
            spring_ref: model.qpos_spring[jnt.qpos_adr],
            // Link id and dof offset are final only after the settle step.
            multibody,
            link: usize::MAX,
            assembly: usize::MAX,
        });
    }
    robot.sort_by_key(|j| j.dof);

    let frames = (0..nb)
        .map(|b| {
            let r = rep[b];
            if slot_of[r] == usize::MAX {
                BodyFrame::Static(world_pose(b))
            } else {
                BodyFrame::Attached {
                    slot: slot_of[r],
                    offset: offset[b],
                }
            }
        })
        .collect();

    Ok(Built {
        world,
        layout: Layout {
            nq: model.nq,
            nv: model.nv,
            robot,
            free,
            colliders,
            frames,
            slots,
            link_slots,
            multibodies: Vec::new(),
            fingers,
        },
    })
}
