//! The physics scene: a Fetch task model (after `piper_oracle::lock`) simulated
//! in rapier3d-f64, built from the same [`Model`] the oracle evaluates, with
//! state in the model's MuJoCo layout.
//!
//! # What is simulated, and how it maps to MuJoCo
//!
//! - **Bodies**: hinge/slide bodies are links of a reduced-coordinate rapier
//!   multibody hanging from a fixed root (the static parent of the first arm
//!   link, `torso_lift_link` for the locked Fetch); their mass properties are
//!   exactly the oracle's (COM and full inertia tensor; colliders are
//!   massless), and jointless descendants (`gripper_link`, the camera frames)
//!   are merged into them. A free-joint body (the object) is a dynamic rigid
//!   body with the oracle's mass properties. Static bodies are fixed rigid
//!   bodies. [`Scene::body_pose`] gives every oracle body's frame.
//! - **Coordinates**: rapier joint coordinate `c = q − qpos0` (frames built so
//!   that `c = 0` is MuJoCo's reference configuration).
//! - **Armature** → `Multibody::armature_mut` (added to M's diagonal).
//! - **Joint damping** → rapier's per-dof multibody damping, which is
//!   implicit: each substep solves `(M + h·D + …) Δq̇ = h·(τ − b − D q̇)`, the
//!   same backward-Euler damping as MuJoCo's Euler integrator with
//!   `eulerdamp` (exactly so with one substep, `h = dt`).
//! - **Joint springs** (forearm_roll, k = 10) → an explicit generalized force
//!   `−k (q − q_spring)` evaluated at the start of each physics step and
//!   applied by the scene (MuJoCo's Euler integrator treats springs
//!   explicitly too). Do **not** include it in the torques you pass: compute
//!   them as e.g. `qfrc_bias − qfrc_spring` to hold a pose, since rapier adds
//!   the spring back (from this scene) and the damping (itself).
//! - **Free-joint damping** (0.01 per dof) → rapier's implicit linear/angular
//!   damping rates `c/m` and `c/Ī` (Ī: mean principal inertia; exact for the
//!   cube, whose inertia is isotropic and centred).
//! - **Joint limits** of limited joints → rapier's one-sided multibody limit
//!   constraints on `[lo − qpos0, hi − qpos0]` (stiff, unlike MuJoCo's soft
//!   `solreflimit`).
//! - **Generalized forces**: rapier has no API for them; a torque `τ` on joint
//!   k is applied as `+τ a` on the child link and `−τ a` on the parent (hinge,
//!   world axis `a`), or `+f a` on the child at its centre of mass and `−f a`
//!   on the parent at the same point (slide), which is exactly `τ` on dof k and
//!   zero on every other dof (`docs/notes/rapier.md` §4). The forces are fixed
//!   in the world frame for the whole step, so with several substeps they act
//!   on a slightly rotated axis after the first (an O(dt·ω) error).
//! - **Contacts**: geom → collider (box, sphere, capsule, cylinder; a plane is
//!   the top face of a 100 m box), friction = `friction[0]` combined with
//!   [`SceneOptions::friction_combine`] (MuJoCo takes the max), restitution 0,
//!   per-point Coulomb friction, with MuJoCo's pyramidal cone
//!   (`|f₁| + |f₂| ≤ μN` along the tangents of MuJoCo's contact frame) for
//!   contacts between rigid bodies (the object against the table) and
//!   rapier's round cone for the robot's (`vendor/README.md`, fourth change).
//!   The normal rows of the robot's contacts with the object follow MuJoCo's
//!   soft contact model (impedance from the pair's `solref`/`solimp`, active
//!   within its margin; `soft_contact`, fifth change), so a struck object
//!   rebounds off the gripper as on MuJoCo while a grasp stays stiff; every
//!   other contact is rapier's (no margin, its soft-step bias removed by the
//!   relax pass). Torsional and rolling friction are not reproduced. Geoms with `contype = conaffinity = 0`
//!   are skipped; mesh and ellipsoid geoms are an error. **Robot
//!   self-collision is off entirely**, including the static robot base/torso
//!   against the arm: our box approximations of the Fetch meshes overlap at
//!   every reset state (`assets/fetch/README.md`). Robot colliders touch only
//!   the environment (table, floor) and the object; objects touch everything.
//! - Not simulated: equality constraints (the mocap weld — the controller
//!   drives the arm with torques instead) and actuators (their forces are part
//!   of the torques you pass).
//!
//! # Reproducibility
//!
//! [`Scene::set_state`] first restores a snapshot of the freshly built world,
//! so the same `(qpos, qvel)` followed by the same torque sequence gives the
//! same trajectory bit for bit, whatever the scene did before.
//! [`Scene::snapshot`] / [`Scene::restore`] save and resume mid-trajectory
//! exactly.

mod build;
mod contacts;
mod convert;
mod error;
mod layout;
mod soft_contact;
mod world;

pub use contacts::{ContactReport, RobotContact};
pub use error::SceneError;
pub use layout::ContactRole;

use convert::{quat_to_na, vec_to_na};
use error::check_input;
use layout::{BodyFrame, Layout};
use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};
use piper_oracle::Model;
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, FrictionModel, IntegrationParameters, PhysicsPipeline,
};
use world::World;

/// Default number of rapier substeps per physics step (see [`SceneOptions::substeps`]).
///
/// One substep makes a physics step the same backward-Euler step as MuJoCo's
/// Euler integrator (implicit damping over the whole `dt`): holding the bias
/// at rest leaves |q̈| ≈ 5e-14 rad/s², and at |q̇| ≤ 1 the one-step
/// acceleration differs from MuJoCo-Euler's by ≈ 0.2 % (rapier's
/// semi-implicit Coriolis terms). With 4 substeps the damping is integrated in
/// 4 implicit sub-steps instead, which differs from MuJoCo's step by ≈ 3 %,
/// and a step costs ≈ 2.4× more (Push: ≈ 28 µs vs 69 µs); contact forces at
/// rest are exact either way.
pub const DEFAULT_SUBSTEPS: usize = 1;

/// How to build a [`Scene`].
#[derive(Clone, Debug)]
pub struct SceneOptions {
    /// Physics step length (s); `None` uses the model's `timestep` (0.002 for Fetch).
    pub dt: Option<f64>,
    /// rapier substeps per physics step (`IntegrationParameters::num_solver_iterations`).
    /// With 1 the smooth dynamics are exactly MuJoCo's Euler step up to the
    /// semi-implicit velocity terms; more substeps stiffen contacts and limits
    /// at a proportional cost.
    pub substeps: usize,
    /// How the two colliders' friction coefficients combine (MuJoCo: `Max`).
    pub friction_combine: CoefficientCombineRule,
    /// Restitution of every collider (MuJoCo has none: 0).
    pub restitution: f64,
    /// Overrides the mass of every free-joint body (kg); its inertia is scaled
    /// by the same factor (same shape, uniform density).
    pub object_mass: Option<f64>,
    /// Overrides the sliding friction coefficient of every free-joint body's geoms.
    pub object_friction: Option<f64>,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            dt: None,
            substeps: DEFAULT_SUBSTEPS,
            friction_combine: CoefficientCombineRule::Max,
            restitution: 0.0,
            object_mass: None,
            object_friction: None,
        }
    }
}

impl SceneOptions {
    /// The paper's object: 0.1 kg, μ = 0.5 (everything else default).
    pub fn paper() -> Self {
        SceneOptions {
            object_mass: Some(0.1),
            object_friction: Some(0.5),
            ..SceneOptions::default()
        }
    }
}

/// A saved scene state ([`Scene::snapshot`]): every rapier set plus the held torques.
#[derive(Clone)]
pub struct Snapshot {
    world: World,
    tau: Vec<f64>,
}

/// A rapier world built from an oracle model (see the module docs).
pub struct Scene {
    world: World,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    gravity: Vector,
    layout: Layout,
    /// The world right after building (state qpos0, q̇ = 0), restored by `set_state`.
    base: Box<World>,
    /// Held generalized forces on the robot dofs.
    tau: Vec<f64>,
    /// Scratch: centres of mass of the rapier bodies before the step.
    com_before: Vec<Vector>,
    report: ContactReport,
}

impl Scene {
    /// Builds the scene for `model` (a model whose only joints are hinges and
    /// slides in one tree plus free joints; e.g. Fetch after `lock_joints`).
    ///
    /// The state is `qpos0` with zero velocity until [`Scene::set_state`].
    pub fn build(model: &Model, opts: &SceneOptions) -> Result<Scene, SceneError> {
        let dt = opts.dt.unwrap_or(model.opt.timestep);
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SceneError::Options(format!(
                "dt must be positive, got {dt}"
            )));
        }
        if opts.substeps == 0 {
            return Err(SceneError::Options("substeps must be at least 1".into()));
        }
        if !(opts.restitution >= 0.0 && opts.restitution.is_finite()) {
            return Err(SceneError::Options(format!(
                "restitution must be ≥ 0, got {}",
                opts.restitution
            )));
        }
        if let Some(mu) = opts.object_friction
            && !(mu >= 0.0 && mu.is_finite())
        {
            return Err(SceneError::Options(format!(
                "object friction must be ≥ 0, got {mu}"
            )));
        }
        let build::Built {
            mut world,
            mut layout,
        } = build::build(model, opts)?;
        // MuJoCo takes the friction of a pair's higher-priority geom; rapier
        // combines both colliders' by `friction_combine` alone.
        let mut priorities = layout
            .colliders
            .iter()
            .map(|c| model.geoms[c.geom].priority);
        if let Some(p0) = priorities.next()
            && priorities.any(|p| p != p0)
        {
            tracing::warn!(
                "the model's geoms have different contact priorities: friction is combined by \
                 {:?} regardless (solref/solimp of robot-object pairs do follow priority)",
                opts.friction_combine
            );
        }
        let params = IntegrationParameters {
            dt,
            num_solver_iterations: opts.substeps,
            friction_model: FrictionModel::Coulomb,
            // rapier otherwise keeps a pair's contact points until the bodies
            // have moved 5 cm relative to each other: a finger lifted off the
            // cube kept pushing it through stale points (found by the
            // scripted Push controller).
            contact_recycling: false,
            // MuJoCo has no continuous collision detection; rapier's sweeps
            // every fast dynamic body against the fixed colliders by default.
            max_ccd_substeps: 0,
            // MuJoCo's Euler step: the velocity-product forces explicit, only
            // the damping implicit (rapier's default adds a semi-implicit
            // Coriolis matrix, with its own factorisation).
            multibody_explicit_coriolis: true,
            // MuJoCo's soft contact for the robot against the object (`soft_contact`).
            multibody_contact_impedance: soft_contact::robot_object_impedance(
                model,
                &layout.colliders,
            ),
            ..IntegrationParameters::default()
        };
        let g = &model.opt.gravity;
        let gravity = if model.opt.gravity_enabled {
            Vector::new(g.x, g.y, g.z)
        } else {
            Vector::ZERO
        };
        let mut pipeline = PhysicsPipeline::new();
        // Resolves the fixed multibody root (dof offsets are final only afterwards),
        // applies the mass properties and computes the first contacts.
        world.settle(&mut pipeline, gravity, &params);
        resolve_dofs(model, &mut world, &mut layout)?;
        let nslots = layout.slots.len();
        let report = ContactReport::new(layout.fingers.len());
        let tau = vec![0.0; layout.robot.len()];
        Ok(Scene {
            base: Box::new(world.clone()),
            world,
            pipeline,
            params,
            gravity,
            layout,
            tau,
            com_before: vec![Vector::ZERO; nslots],
            report,
        })
    }

    /// Physics step length (s).
    pub fn dt(&self) -> f64 {
        self.params.dt
    }

    /// rapier substeps per physics step.
    pub fn substeps(&self) -> usize {
        self.params.num_solver_iterations
    }

    /// `qpos` length of the model.
    pub fn nq(&self) -> usize {
        self.layout.nq
    }

    /// `qvel` length of the model.
    pub fn nv(&self) -> usize {
        self.layout.nv
    }

    /// The model dof index of each robot dof, in the order of
    /// [`Scene::apply_joint_torques`] and [`Scene::robot_mass_matrix`]
    /// (model dof order: for locked Fetch, `0..9` = 7 arm hinges, r, l finger).
    pub fn robot_dofs(&self) -> Vec<usize> {
        self.layout.robot.iter().map(|j| j.dof).collect()
    }

    /// Oracle bodies of the fingers (leaf robot bodies moved by a slide joint),
    /// in the order of [`ContactReport::finger_object_normal`].
    pub fn finger_bodies(&self) -> &[usize] {
        &self.layout.fingers
    }

    /// Sets the state (MuJoCo layout of the model: hinge/slide `q`; free joint
    /// position, quaternion (w, x, y, z); free joint `qvel` = world linear
    /// velocity of the body origin, then angular velocity in the body frame).
    ///
    /// Restores the as-built world first and clears the held torques, so the
    /// result does not depend on anything done before. A non-unit quaternion
    /// is normalised (MuJoCo does the same when it uses it). Ends with a
    /// zero-length rapier step that refreshes contacts without moving anything.
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) -> Result<(), SceneError> {
        check_input("qpos", qpos, self.layout.nq)?;
        check_input("qvel", qvel, self.layout.nv)?;
        let mut quats = Vec::with_capacity(self.layout.free.len());
        for f in &self.layout.free {
            let a = f.qpos_adr;
            let raw = Rotation::from_xyzw(qpos[a + 4], qpos[a + 5], qpos[a + 6], qpos[a + 3]);
            let n2 = raw.length_squared();
            if n2 <= 1e-30 {
                return Err(SceneError::NonFinite {
                    field: "qpos (free joint quaternion norm)",
                    index: a + 3,
                    value: n2.sqrt(),
                });
            }
            quats.push(if (n2 - 1.0).abs() <= 4.0 * f64::EPSILON {
                raw
            } else {
                raw.normalize()
            });
        }
        self.world.restore_from(&self.base);
        self.tau.fill(0.0);
        self.report.clear();
        let World {
            bodies,
            multibody_joints,
            ..
        } = &mut self.world;
        for j in &self.layout.robot {
            let mb = multibody_joints
                .get_multibody_mut(j.multibody)
                .ok_or_else(|| SceneError::Rapier("multibody vanished".into()))?;
            let link = mb
                .link_mut(j.link)
                .ok_or_else(|| SceneError::Rapier("multibody link vanished".into()))?;
            // The restored coordinates are all 0: this sets c = q − qpos0 exactly.
            link.joint.apply_displacement(&[qpos[j.qpos_adr] - j.qpos0]);
            mb.generalized_velocity_mut()[j.assembly] = qvel[j.dof];
        }
        for &m in &self.layout.multibodies {
            if let Some(mb) = multibody_joints.get_multibody_mut(m) {
                mb.forward_kinematics(bodies, false);
                // Not `update_rigid_bodies`: it moves the bodies without flagging a
                // position change, so their colliders (and broad-phase boxes) would
                // stay at the restored pose for the next collision detection.
                for link in mb.links() {
                    if let Some(rb) = bodies.get_mut(link.rigid_body_handle())
                        && rb.is_dynamic()
                    {
                        rb.set_position(*link.local_to_world(), true);
                    }
                }
            }
        }
        for (f, q) in self.layout.free.iter().zip(quats) {
            let (a, d) = (f.qpos_adr, f.dof_adr);
            let Some(rb) = bodies.get_mut(f.handle) else {
                continue;
            };
            let body = Pose::from_parts(Vector::new(qpos[a], qpos[a + 1], qpos[a + 2]), q);
            let v = Vector::new(qvel[d], qvel[d + 1], qvel[d + 2]);
            let w = q * Vector::new(qvel[d + 3], qvel[d + 4], qvel[d + 5]);
            rb.set_position(compose(&body, &f.offset.inverse(), f.offset), true);
            rb.set_linvel(v + w.cross(q * f.com), true);
            rb.set_angvel(w, true);
        }
        self.world
            .settle(&mut self.pipeline, self.gravity, &self.params);
        Ok(())
    }

    /// Writes the current state into `qpos` (length nq) and `qvel` (length nv),
    /// in the layout of [`Scene::set_state`].
    ///
    /// Robot coordinates and velocities read back bit-exactly what `set_state`
    /// wrote, and so do a free body's position and quaternion when its centre
    /// of mass is at its origin and its inertia is diagonal (the cube, the
    /// puck: its rapier frame is then its own frame). Free-joint velocities go
    /// through the body ↔ world frame (and COM ↔ origin) conversions and agree
    /// to rounding (≲ 1e-15 relative), as do other free-body poses.
    pub fn state(&self, qpos: &mut [f64], qvel: &mut [f64]) -> Result<(), SceneError> {
        for (field, v, n) in [
            ("qpos", &*qpos, self.layout.nq),
            ("qvel", &*qvel, self.layout.nv),
        ] {
            if v.len() != n {
                return Err(SceneError::Dimension {
                    field,
                    expected: n,
                    got: v.len(),
                });
            }
        }
        for j in &self.layout.robot {
            let mb = self
                .world
                .multibody_joints
                .get_multibody(j.multibody)
                .ok_or_else(|| SceneError::Rapier("multibody vanished".into()))?;
            let link = mb
                .link(j.link)
                .ok_or_else(|| SceneError::Rapier("multibody link vanished".into()))?;
            qpos[j.qpos_adr] = j.qpos0 + link.joint().coords()[j.coord_axis()];
            qvel[j.dof] = mb.generalized_velocity()[j.assembly];
        }
        for f in &self.layout.free {
            let (a, d) = (f.qpos_adr, f.dof_adr);
            let Some(rb) = self.world.bodies.get(f.handle) else {
                continue;
            };
            let body = compose(rb.position(), &f.offset, f.offset);
            let (p, q) = (body.translation, body.rotation);
            let w = rb.angvel();
            let v = rb.linvel() - w.cross(q * f.com);
            let wb = q.inverse() * w;
            qpos[a..a + 7].copy_from_slice(&[p.x, p.y, p.z, q.w, q.x, q.y, q.z]);
            qvel[d..d + 6].copy_from_slice(&[v.x, v.y, v.z, wb.x, wb.y, wb.z]);
        }
        Ok(())
    }

    /// Holds generalized forces `tau` on the robot dofs (one per
    /// [`Scene::robot_dofs`] entry; N·m for hinges, N for slides) until changed
    /// or until [`Scene::set_state`]. Joint springs and damping are added by
    /// the scene/rapier and must not be included.
    pub fn apply_joint_torques(&mut self, tau: &[f64]) -> Result<(), SceneError> {
        check_input("tau", tau, self.tau.len())?;
        self.tau.copy_from_slice(tau);
        Ok(())
    }

    /// The held generalized forces.
    pub fn joint_torques(&self) -> &[f64] {
        &self.tau
    }

    /// Advances one physics step of [`Scene::dt`]: rewrites the robot links'
    /// forces from the held torques plus the joint springs at the current
    /// configuration, runs rapier (all substeps) and collects the contact
    /// report.
    pub fn step(&mut self) {
        let World {
            bodies,
            multibody_joints,
            ..
        } = &mut self.world;
        for &s in &self.layout.link_slots {
            if let Some(rb) = bodies.get_mut(self.layout.slots[s]) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        for (j, &tau) in self.layout.robot.iter().zip(&self.tau) {
            let mut total = tau;
            if j.stiffness != 0.0 {
                let c = multibody_joints
                    .get_multibody(j.multibody)
                    .and_then(|mb| mb.link(j.link))
                    .map_or(0.0, |l| l.joint().coords()[j.coord_axis()]);
                total -= j.stiffness * (j.qpos0 + c - j.spring_ref);
            }
            if total == 0.0 {
                continue;
            }
            let Some(parent) = bodies.get(j.parent) else {
                continue;
            };
            let a = parent.rotation() * j.axis_in_parent * total;
            if j.slide {
                let Some(child) = bodies.get_mut(j.child) else {
                    continue;
                };
                let at = child.center_of_mass();
                child.add_force(a, true);
                if let Some(parent) = bodies.get_mut(j.parent) {
                    // Ignored by rapier when the parent is the fixed root.
                    parent.add_force_at_point(-a, at, true);
                }
            } else {
                if let Some(child) = bodies.get_mut(j.child) {
                    child.add_torque(a, true);
                }
                if let Some(parent) = bodies.get_mut(j.parent) {
                    parent.add_torque(-a, true);
                }
            }
        }
        for (com, h) in self.com_before.iter_mut().zip(&self.layout.slots) {
            *com = bodies
                .get(*h)
                .map_or(Vector::ZERO, |rb| rb.center_of_mass());
        }
        self.world
            .step(&mut self.pipeline, self.gravity, &self.params);
        contacts::collect(
            &self.world,
            &self.layout,
            &self.com_before,
            self.params.dt,
            &mut self.report,
        );
    }

    /// The contact forces of the last [`Scene::step`] (empty after `set_state`).
    pub fn contacts(&self) -> &ContactReport {
        &self.report
    }

    /// Saves the complete simulation state (rapier sets, held torques).
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            world: self.world.clone(),
            tau: self.tau.clone(),
        }
    }

    /// Resumes from a [`Snapshot`] of this scene, bit-exactly. The contact
    /// report is cleared.
    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.world.restore_from(&snapshot.world);
        self.tau.copy_from_slice(&snapshot.tau);
        self.report.clear();
    }

    /// World pose (position, orientation) of an oracle body's frame as
    /// simulated (for merged bodies: their carrier's pose times the fixed
    /// offset). `None` for an out-of-range index.
    pub fn body_pose(&self, body: usize) -> Option<(Vector3<f64>, UnitQuaternion<f64>)> {
        let pose = match *self.layout.frames.get(body)? {
            BodyFrame::Static(p) => p,
            BodyFrame::Attached { slot, offset } => {
                *self
                    .world
                    .bodies
                    .get(*self.layout.slots.get(slot)?)?
                    .position()
                    * offset
            }
        };
        Some((vec_to_na(pose.translation), quat_to_na(pose.rotation)))
    }

    /// rapier's joint-space mass matrix of the robot dofs (order of
    /// [`Scene::robot_dofs`]), armature included: `Σ Jᵢᵀ diag(mᵢ, Iᵢ) Jᵢ` from
    /// the multibody's body Jacobians and world inertias (the matrix rapier
    /// factorises, minus its `h·D` damping term), at the configuration of the
    /// last kinematics update (after `set_state` or `step`).
    pub fn robot_mass_matrix(&self) -> DMatrix<f64> {
        let n = self.layout.robot.len();
        let mut out = DMatrix::zeros(n, n);
        for &m in &self.layout.multibodies {
            let Some(mb) = self.world.multibody_joints.get_multibody(m) else {
                continue;
            };
            let nd = mb.ndofs();
            let mut mm = DMatrix::<f64>::zeros(nd, nd);
            for link in mb.links() {
                let Some(rb) = self.world.bodies.get(link.rigid_body_handle()) else {
                    continue;
                };
                let j = mb.body_jacobian(link.link_id());
                if j.ncols() != nd || !rb.is_dynamic() {
                    continue;
                }
                let s = rb.mass_properties().effective_angular_inertia();
                let i = Matrix3::new(
                    s.m11, s.m12, s.m13, s.m12, s.m22, s.m23, s.m13, s.m23, s.m33,
                );
                let jv = j.fixed_rows::<3>(0);
                let jw = j.fixed_rows::<3>(3);
                mm += jv.transpose() * jv * rb.mass() + jw.transpose() * i * jw;
            }
            for k in 0..nd {
                mm[(k, k)] += mb.armature()[k];
            }
            let ours: Vec<(usize, usize)> = self
                .layout
                .robot
                .iter()
                .enumerate()
                .filter(|(_, j)| j.multibody == m)
                .map(|(k, j)| (k, j.assembly))
                .collect();
            for &(a, ia) in &ours {
                for &(b, ib) in &ours {
                    out[(a, b)] = mm[(ia, ib)];
                }
            }
        }
        out
    }
}

/// `a · b`, or exactly `a` when `offset` (the pose `b` derives from) is the
/// identity, so that the cube's pose round-trips bit for bit.
fn compose(a: &Pose, b: &Pose, offset: Pose) -> Pose {
    if offset == Pose::IDENTITY {
        *a
    } else {
        *a * *b
    }
}

/// After the settle step: each robot joint's multibody, link id and dof
/// offset; damping and armature from the model; self-contacts off.
fn resolve_dofs(model: &Model, world: &mut World, layout: &mut Layout) -> Result<(), SceneError> {
    let mut multibodies = Vec::new();
    for j in &mut layout.robot {
        let id = *world
            .multibody_joints
            .rigid_body_link(j.child)
            .ok_or_else(|| SceneError::Rapier("a robot link is not in a multibody".into()))?;
        let mb = world
            .multibody_joints
            .get_multibody(id.multibody)
            .ok_or_else(|| SceneError::Rapier("missing multibody".into()))?;
        let link = mb
            .link(id.id)
            .ok_or_else(|| SceneError::Rapier("missing multibody link".into()))?;
        if link.joint().ndofs() != 1 {
            return Err(SceneError::Rapier(format!(
                "joint of dof {} has {} rapier dofs",
                j.dof,
                link.joint().ndofs()
            )));
        }
        j.multibody = id.multibody;
        j.link = id.id;
        j.assembly = link.assembly_id();
        if !multibodies.contains(&id.multibody) {
            multibodies.push(id.multibody);
        }
    }
    for &m in &multibodies {
        let count = layout.robot.iter().filter(|j| j.multibody == m).count();
        let mb = world
            .multibody_joints
            .get_multibody_mut(m)
            .ok_or_else(|| SceneError::Rapier("missing multibody".into()))?;
        if mb.ndofs() != count {
            return Err(SceneError::Rapier(format!(
                "multibody has {} dofs, expected {count} (is its root fixed?)",
                mb.ndofs()
            )));
        }
        mb.set_self_contacts_enabled(false);
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
        for j in layout.robot.iter().filter(|j| j.multibody == m) {
            let dof = &model.dofs[j.dof];
            mb.damping_mut()[j.assembly] = if model.opt.damper_enabled {
                dof.damping
            } else {
                0.0
            };
            mb.armature_mut()[j.assembly] = dof.armature;
        }
    }
    layout.multibodies = multibodies;
    Ok(())
}
