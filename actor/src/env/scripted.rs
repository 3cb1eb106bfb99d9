//! Scripted (hand-written) controllers for the four Fetch tasks, for
//! baselines, demonstrations and smoke tests of the environments.
//!
//! Every controller reads **only the observation dict** a policy gets
//! ([`Observation`]: `observation`, `achieved_goal`, `desired_goal`; layout in
//! [`super::obs`]) and returns a Cartesian action `[dx, dy, dz, gripper]` in
//! `[−1, 1]⁴` (see [`super::control`]: `a[0..3]` commands a grip-site velocity
//! of ≈ 0.034 m per step per unit at steady state, `a[3] > 0` opens the
//! fingers). It keeps a little memory between steps (the phase, a few
//! values), held in [`ScriptedState`]; reset it at every episode start.
//! Use [`scripted_action`] or the [`Scripted`] wrapper.
//!
//! The geometry they rely on is the task's (Gymnasium-Robotics Fetch*-v4):
//! a 5 cm cube (Push, PickAndPlace) or a puck of radius 2.5 cm and height
//! 4 cm (Slide) resting on a table whose top is at z = 0.4; the grip site
//! sits between the fingers, whose tips are 1.85 cm below it; the closed
//! fingers' footprint is ≈ 2.7 cm × 3.1 cm in x × y. Moves to a point are
//! proportional with velocity damping (14 action units per metre of error,
//! 0.25 per m/s), norm-limited.
//!
//! # Reach
//!
//! One phase: move the grip to the goal (fingers blocked, `a[3] = 0`).
//!
//! # Push
//!
//! The fingers are blocked closed and serve as the pusher. `u` is the unit
//! horizontal direction object → goal, recomputed every step until the
//! object is within 3 cm of the goal, then frozen.
//! 1. [`Phase::Approach`]: move to the pre-push point 6.5 cm behind the
//!    object along `u` (4 cm contact distance + 2.5 cm gap) at pushing height
//!    (grip z 0.425: fingertips ≈ 6 mm above the table). If the straight
//!    horizontal path passes within 6 cm of the object, [`Phase::Lift`] first.
//! 2. [`Phase::Lift`]: rise to z 0.495 (fingertips clear of the cube's top),
//!    moving only away from the object, then fly over the pre-push point.
//! 3. [`Phase::Descend`]: go down to pushing height there.
//! 4. [`Phase::Move`] (push): velocity along `u` proportional to the
//!    remaining distance (6 units/m, within 0.12..0.8: slows down near the
//!    goal), closing any gap to contact, plus a weak correction of the grip's
//!    lateral offset from the line through the object along `u` (the cube,
//!    friction 1, sticks to the fingers and follows their motion, so the
//!    motion direction steers it). If the object escapes sideways (> 2.5 cm
//!    off the line) or the grip is no longer behind it, back to 1.
//! 5. [`Phase::Done`]: the object is within 1.2 cm of the goal: hold still
//!    (the cube stops as soon as it is not pushed); back to 1 if it ends up
//!    more than 3 cm away.
//!
//! # PickAndPlace
//!
//! 1. [`Phase::Approach`]: fingers open (`a[3] = +1`); move to 6 cm above the
//!    object (rising first if the grip is lower and not over it).
//! 2. [`Phase::Descend`]: fingers open; descend onto the object, tracking its
//!    x/y, to grip z = object z − 0.5 cm; back to 1 if more than 2.5 cm off.
//! 3. [`Phase::Grasp`]: squeeze (`a[3] = −0.5`) for 3 steps holding the
//!    position; if the fingers closed on nothing (opening < 6 mm), back to 1.
//! 4. [`Phase::Move`] (carry): keep squeezing; move the grip by the object's
//!    error to the goal (on the table or in the air); while the goal is more
//!    than 3 cm away horizontally, the object is kept at least 4 cm above
//!    the table. If the object leaves the fingers (more than 3 cm from the
//!    grip, or the fingers closed), back to 1.
//! 5. [`Phase::Done`]: within 1 cm of the goal: keep squeezing and holding
//!    the object there.
//!
//! # Slide
//!
//! The fingers are blocked closed and strike the puck. The puck moves along
//! the contact normal (it spins freely on the low-friction table, so pushing
//! it with a flat face at an angle sends it along the face's normal), so the
//! controller hits it with the corner of the fingers' footprint on the side
//! of `u` (the unit horizontal direction puck → goal; an edge centre when
//! `u` is within ≈ 1° of an axis), placed so that the radius through the
//! contact point is `u`.
//! 1. [`Phase::Approach`]: move to the run-up point 4 cm before that contact
//!    pose along `u`, at strike height (grip z 0.42), coming in along `u`
//!    from 4 cm further back and going around the puck (through a point
//!    6.5 cm beside it) when the straight path passes within 5 cm of it.
//! 2. [`Phase::Move`] (strike): move along `u` at a grip speed fixed at the
//!    start, `0.8·√(2·μg·d)` (`d` the puck–goal distance along `u`; the
//!    factor because the struck puck leaves faster than the fingers move),
//!    capped by the arm's ≈ 0.75 m/s; the cross-track error is corrected
//!    before contact. If the strike is too slow the fingers keep carrying
//!    the puck. The puck is let go — the fingers
//!    stop — as soon as its own speed carries it to the goal,
//!    `v_puck² / (2·μg) ≥ d`. μg = 0.93 m/s² here, below the measured
//!    0.98 m/s² of the free-sliding puck, to let go a little early: the
//!    fingers take a step to stop.
//! 3. [`Phase::Done`]: stop and rise to z 0.49, off the puck's path.
//!
//! Goals more than ≈ 0.6 m from the puck are mostly out of reach: the arm
//! does not move the grip faster than ≈ 0.75 m/s, slows down as it
//! stretches, and stops at x ≈ 1.41 at table height, so the puck cannot be
//! let go fast enough far enough forward.

use super::fetch::Observation;
use super::task::TaskKind;
use nalgebra::Vector3;

use piper_protocol::fetch::{CONTROL_PERIOD as DT, object_obs, reach_obs};

type V3 = Vector3<f64>;

/// The memory a scripted controller keeps between the steps of an episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScriptedState {
    /// Current phase (its meaning depends on the task; 0 at the start).
    pub phase: Phase,
    /// Steps spent in the current phase.
    pub steps_in_phase: usize,
    /// Steps since the episode started.
    pub t: usize,
    /// Push: the push direction (horizontal unit vector), frozen when the
    /// object is close to the goal.
    pub direction: Option<[f64; 2]>,
    /// Slide: the grip speed of the strike (m/s), chosen when it starts.
    pub strike_speed: Option<f64>,
}

impl ScriptedState {
    /// A fresh state for a new episode.
    pub fn new() -> ScriptedState {
        ScriptedState::default()
    }

    /// Forgets everything (start of an episode).
    pub fn reset(&mut self) {
        *self = ScriptedState::default();
    }

    fn go(&mut self, phase: Phase) {
        if self.phase != phase {
            self.phase = phase;
            self.steps_in_phase = 0;
        }
    }
}

/// Phases of the scripted controllers (see the module docs for each task's).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Phase {
    /// Moving to where the manipulation starts (behind or above the object).
    #[default]
    Approach,
    /// Push: rising to clear the object before flying over it.
    Lift,
    /// Push: going down to pushing height; PickAndPlace: onto the object.
    Descend,
    /// PickAndPlace: closing the fingers on the object.
    Grasp,
    /// Moving the object: pushing (Push), carrying (PickAndPlace), striking (Slide).
    Move,
    /// Done: holding still (Push, PickAndPlace) or backing off (Slide).
    Done,
}

/// A scripted policy for one task: [`Scripted::act`] per step,
/// [`Scripted::reset`] per episode.
#[derive(Clone, Debug)]
pub struct Scripted {
    /// The task it solves.
    pub kind: TaskKind,
    /// Its memory.
    pub state: ScriptedState,
}

impl Scripted {
    /// A controller for `kind`.
    pub fn new(kind: TaskKind) -> Scripted {
        Scripted {
            kind,
            state: ScriptedState::new(),
        }
    }

    /// Forgets the previous episode.
    pub fn reset(&mut self) {
        self.state.reset();
    }

    /// The action for observation `obs`.
    pub fn act(&mut self, obs: &Observation) -> [f64; 4] {
        scripted_action(self.kind, obs, &mut self.state)
    }
}

/// The scripted action of task `kind` for `obs`, updating `state`.
///
/// A malformed observation (wrong length, non-finite values) gives the zero
/// action.
pub fn scripted_action(kind: TaskKind, obs: &Observation, state: &mut ScriptedState) -> [f64; 4] {
    let Some(view) = View::parse(kind, obs) else {
        return [0.0; 4];
    };
    let a = match kind {
        TaskKind::Reach => reach(&view),
        TaskKind::Push => push(&view, state),
        TaskKind::PickAndPlace => pick_and_place(&view, state),
        TaskKind::Slide => slide(&view, state),
    };
    state.t += 1;
    state.steps_in_phase += 1;
    a.map(|x| {
        if x.is_finite() {
            x.clamp(-1.0, 1.0)
        } else {
            0.0
        }
    })
}

/// What the controllers read from the observation.
#[derive(Clone, Copy, Debug)]
struct View {
    grip: V3,
    /// Grip-site velocity (m/s).
    grip_vel: V3,
    /// Object position (the grip for Reach).
    obj: V3,
    /// Object velocity (m/s; the grip's for Reach).
    obj_vel: V3,
    goal: V3,
    /// Mean finger opening (m).
    fingers: f64,
}

impl View {
    fn parse(kind: TaskKind, obs: &Observation) -> Option<View> {
        let o = &obs.observation;
        let want = if kind == TaskKind::Reach {
            reach_obs::FINGER_VEL.end
        } else {
            object_obs::FINGER_VEL.end
        };
        if o.len() != want
            || !o.iter().all(|x| x.is_finite())
            || !obs.desired_goal.iter().all(|x| x.is_finite())
        {
            return None;
        }
        let v = |i: usize| V3::new(o[i], o[i + 1], o[i + 2]);
        let grip = v(object_obs::GRIP_POS.start);
        let goal = V3::from(obs.desired_goal);
        Some(if kind == TaskKind::Reach {
            let grip_vel = v(reach_obs::GRIP_VEL.start) / DT;
            View {
                grip,
                grip_vel,
                obj: grip,
                obj_vel: grip_vel,
                goal,
                fingers: 0.5 * (o[reach_obs::FINGERS.start] + o[reach_obs::FINGERS.start + 1]),
            }
        } else {
            let grip_vel = v(object_obs::GRIP_VEL.start) / DT;
            View {
                grip,
                grip_vel,
                obj: v(object_obs::OBJECT_POS.start),
                obj_vel: v(object_obs::OBJECT_REL_VEL.start) / DT + grip_vel,
                goal,
                fingers: 0.5 * (o[object_obs::FINGERS.start] + o[object_obs::FINGERS.start + 1]),
            }
        })
    }
}

/// Cartesian command moving the grip toward `target`: proportional with
/// velocity damping, the result's norm limited to `vmax` (action units).
fn move_to(v: &View, target: &V3, vmax: f64) -> V3 {
    move_by(v, &(target - v.grip), vmax)
}

/// Gain of [`move_by`]: action per metre of error.
const KP: f64 = 14.0;
/// Velocity damping of [`move_by`]: action per (m/s).
const KD: f64 = 0.25;

/// Cartesian command for a position error `err` of the grip (see [`move_to`]).
fn move_by(v: &View, err: &V3, vmax: f64) -> V3 {
    limit(err * KP - v.grip_vel * KD, vmax)
}

/// `x` scaled down to norm `max` if longer.
fn limit(x: V3, max: f64) -> V3 {
    let n = x.norm();
    if n > max && n > 0.0 { x * (max / n) } else { x }
}

fn action(xyz: V3, gripper: f64) -> [f64; 4] {
    [xyz.x, xyz.y, xyz.z, gripper]
}

/// Horizontal part of a vector.
fn xy(x: &V3) -> V3 {
    V3::new(x.x, x.y, 0.0)
}

/// Distance in the horizontal plane from point `p` to the segment `a`–`b`.
fn segment_distance_xy(p: &V3, a: &V3, b: &V3) -> f64 {
    let (p, a, b) = (xy(p), xy(a), xy(b));
    let ab = b - a;
    let l2 = ab.norm_squared();
    let s = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * s - p).norm()
}

/// Reach: a damped proportional move of the grip site to the goal (single
/// phase; the fingers are blocked, `a[3] = 0`).
fn reach(v: &View) -> [f64; 4] {
    action(move_to(v, &v.goal, 1.5), 0.0)
}

/// Push tuning.
mod push_k {
    /// Grip height while pushing (m): the object's centre is at 0.425, the
    /// fingertips 1.85 cm below the grip, so they clear the table by ≈ 6 mm.
    pub const Z: f64 = 0.425;
    /// Distance from the object's centre to the grip site when the closed
    /// fingers touch the cube (half cube + half finger, m).
    pub const CONTACT: f64 = 0.04;
    /// Extra gap behind the object where the approach ends (m).
    pub const GAP: f64 = 0.025;
    /// Grip height that clears the cube (top 0.45; fingertips 1.85 cm below).
    pub const SAFE_Z: f64 = 0.495;
    /// Horizontal clearance between the grip's path and the object's centre
    /// under which the gripper lifts over it (m).
    pub const CLEAR: f64 = 0.06;
    /// Object–goal distance below which pushing stops (m).
    pub const STOP: f64 = 0.012;
    /// Lateral correction while pushing (action units per metre).
    pub const LATERAL_GAIN: f64 = 1.5;
}

/// Push (phases in the module docs).
fn push(v: &View, s: &mut ScriptedState) -> [f64; 4] {
    use push_k::*;
    let to_goal = xy(&(v.goal - v.obj));
    let dist = to_goal.norm();
    let u = direction(s, &to_goal, 0.03);
    let pre = V3::new(v.obj.x, v.obj.y, Z) - u * (CONTACT + GAP);
    if s.phase == Phase::Done && dist > 0.03 {
        s.go(Phase::Approach);
    }
    if s.phase != Phase::Done && dist < STOP {
        s.go(Phase::Done);
    }
    // Grip relative to the object, in the (u, lateral) frame.
    let rel = xy(&(v.grip - v.obj));
    let along = rel.dot(&u);
    let lateral = rel - u * along;
    for _ in 0..3 {
        match s.phase {
            Phase::Approach => {
                let blocked = segment_distance_xy(&v.obj, &v.grip, &pre) < CLEAR
                    && xy(&(v.grip - pre)).norm() > 0.01;
                if blocked {
                    s.go(Phase::Lift);
                    continue;
                }
                if xy(&(v.grip - pre)).norm() < 0.012 && (v.grip.z - Z).abs() < 0.015 {
                    s.go(Phase::Move);
                    continue;
                }
                return action(move_to(v, &pre, 1.0), 0.0);
            }
            Phase::Lift => {
                if v.grip.z < SAFE_Z - 0.015 {
                    // Rise first; move horizontally only away from the object.
                    let mut cmd = move_to(v, &V3::new(v.grip.x, v.grip.y, SAFE_Z + 0.01), 1.0);
                    if rel.norm() < CLEAR {
                        cmd += rel.normalize() * 0.3;
                    }
                    return action(cmd, 0.0);
                }
                let over = V3::new(pre.x, pre.y, SAFE_Z);
                if xy(&(v.grip - over)).norm() < 0.012 {
                    s.go(Phase::Descend);
                    continue;
                }
                return action(move_to(v, &over, 1.0), 0.0);
            }
            Phase::Descend => {
                if (v.grip.z - Z).abs() < 0.012 {
                    s.go(Phase::Move);
                    continue;
                }
                return action(move_to(v, &pre, 1.0), 0.0);
            }
            Phase::Move => {
                if lateral.norm() > 0.025 || along > -0.02 {
                    s.go(Phase::Approach);
                    continue;
                }
                // Feed-forward push speed (action units) from the distance.
                let speed = (dist * 6.0).clamp(0.12, 0.8);
                let gap = along + CONTACT; // < 0 when farther than contact
                let correct = -lateral * LATERAL_GAIN - u * (gap.min(0.0) * 8.0);
                let z = (Z - v.grip.z) * KP;
                let mut cmd = u * speed + correct;
                cmd.z = z;
                return action(limit(cmd, 1.0), 0.0);
            }
            Phase::Done | Phase::Grasp => {
                return action(move_by(v, &V3::zeros(), 0.2), 0.0);
            }
        }
    }
    action(V3::zeros(), 0.0)
}

/// The remembered push direction: the horizontal unit vector of `to_goal`,
/// frozen once `to_goal` is shorter than `freeze`.
fn direction(s: &mut ScriptedState, to_goal: &V3, freeze: f64) -> V3 {
    let n = to_goal.norm();
    if n > freeze || s.direction.is_none() {
        let u = if n > 1e-9 {
            to_goal / n
        } else {
            V3::new(1.0, 0.0, 0.0)
        };
        s.direction = Some([u.x, u.y]);
    }
    let [x, y] = s.direction.unwrap_or([1.0, 0.0]);
    V3::new(x, y, 0.0)
}

/// PickAndPlace tuning.
mod pnp_k {
    /// Hover height above the object's centre during the approach (m).
    pub const HOVER: f64 = 0.06;
    /// Grip height relative to the object's centre when grasping (m).
    pub const GRASP_DZ: f64 = -0.005;
    /// Finger opening below which the fingers closed on nothing (m); on
    /// the 5 cm cube they stop at ≈ 0.024.
    pub const MISSED: f64 = 0.006;
    /// z of the object's centre resting on the table.
    pub const TABLE_Z: f64 = 0.425;
    /// Finger command while holding (a[3]; −1 squeezes with the full force).
    pub const SQUEEZE: f64 = -0.5;
    /// Carry height above the table while far from a goal on the table (m).
    pub const CARRY_LIFT: f64 = 0.04;
}

/// PickAndPlace (phases in the module docs).
fn pick_and_place(v: &View, s: &mut ScriptedState) -> [f64; 4] {
    use pnp_k::*;
    let rel = v.obj - v.grip;
    let held = rel.norm() < 0.03 && v.fingers > MISSED;
    for _ in 0..3 {
        match s.phase {
            Phase::Approach | Phase::Lift => {
                let above = v.obj + V3::new(0.0, 0.0, HOVER);
                let xy_err = xy(&rel).norm();
                if xy_err < 0.01 && v.fingers > 0.035 && v.grip.z < above.z + 0.02 {
                    s.go(Phase::Descend);
                    continue;
                }
                // Below the hover height and not over the object: rise first.
                let target = if xy_err > 0.02 && v.grip.z < above.z - 0.02 {
                    V3::new(v.grip.x, v.grip.y, above.z)
                        + xy(&(above - v.grip)) * (0.02 / xy_err.max(0.02))
                } else {
                    above
                };
                return action(move_to(v, &target, 1.5), 1.0);
            }
            Phase::Descend => {
                let target = v.obj + V3::new(0.0, 0.0, GRASP_DZ);
                if xy(&rel).norm() > 0.025 {
                    s.go(Phase::Approach);
                    continue;
                }
                if (v.grip.z - target.z).abs() < 0.008 && xy(&rel).norm() < 0.012 {
                    s.go(Phase::Grasp);
                    continue;
                }
                return action(move_to(v, &target, 1.2), 1.0);
            }
            Phase::Grasp => {
                if s.steps_in_phase >= 3 {
                    if v.fingers < MISSED {
                        s.go(Phase::Approach);
                        continue;
                    }
                    s.go(Phase::Move);
                    continue;
                }
                let target = v.obj + V3::new(0.0, 0.0, GRASP_DZ);
                return action(move_to(v, &target, 0.5), SQUEEZE);
            }
            Phase::Move | Phase::Done => {
                if !held {
                    s.go(Phase::Approach);
                    continue;
                }
                let mut err = v.goal - v.obj;
                if xy(&err).norm() > 0.03 {
                    let z = v.goal.z.max(TABLE_Z + CARRY_LIFT);
                    err.z = z - v.obj.z;
                }
                if (v.goal - v.obj).norm() < 0.01 {
                    s.go(Phase::Done);
                }
                return action(move_by(v, &err, 1.5), SQUEEZE);
            }
        }
    }
    action(V3::zeros(), -1.0)
}

/// Slide tuning.
mod slide_k {
    /// Grip height while striking (m): the puck's centre is at 0.42.
    pub const Z: f64 = 0.42;
    /// Puck radius (m).
    pub const RADIUS: f64 = 0.025;
    /// Half extents of the closed fingers' footprint in x and y (m).
    pub const HALF: [f64; 2] = [0.0135, 0.0155];
    /// Run-up: distance before contact where the approach ends (m).
    pub const GAP: f64 = 0.04;
    /// Grip height the fingers rise to after the strike (the puck's top is at 0.44).
    pub const SAFE_Z: f64 = 0.49;
    /// Horizontal clearance under which the gripper goes around the puck (m).
    pub const CLEAR: f64 = 0.05;
    /// Deceleration of the sliding puck assumed by the release rule (μ g,
    /// m/s²). The measured free-slide deceleration is 0.98 m/s²; the lower
    /// value lets go earlier, making up for the fingers still pushing during
    /// the step after the decision (tuned on seeds 0..200).
    pub const DECEL: f64 = 0.93;
    /// Strike speed relative to `√(2·μg·d)`: the puck leaves the fingers
    /// faster than they move (tuned on seeds 0..200).
    pub const STRIKE_GAIN: f64 = 0.8;
    /// Steady grip speed per unit of action at the strike (m/s), measured:
    /// the arm is slower than the nominal 0.85 m/s when stretched.
    pub const SPEED_PER_UNIT: f64 = 0.75;
}

/// Slide (phases in the module docs).
fn slide(v: &View, s: &mut ScriptedState) -> [f64; 4] {
    use slide_k::*;
    let to_goal = xy(&(v.goal - v.obj));
    let n = to_goal.norm();
    let u = if n > 1e-9 {
        to_goal / n
    } else {
        V3::new(1.0, 0.0, 0.0)
    };
    // The fingers' footprint point that hits the puck: the corner on the
    // side of u (an edge centre when u is within ~1° of an axis), so that
    // the contact normal — the puck's radius through it — is u.
    let corner = V3::new(
        if u.x.abs() > 0.02 {
            u.x.signum() * HALF[0]
        } else {
            0.0
        },
        if u.y.abs() > 0.02 {
            u.y.signum() * HALF[1]
        } else {
            0.0
        },
        0.0,
    );
    let contact = V3::new(v.obj.x, v.obj.y, Z) - u * RADIUS - corner;
    let pre = contact - u * GAP;
    for _ in 0..3 {
        match s.phase {
            Phase::Approach | Phase::Lift | Phase::Descend | Phase::Grasp => {
                if xy(&(v.grip - pre)).norm() < 0.006 && (v.grip.z - Z).abs() < 0.015 {
                    s.go(Phase::Move);
                    continue;
                }
                // Come in along u from behind the run-up point.
                let back = xy(&(pre - v.grip));
                let along = back.dot(&u);
                let cross = (back - u * along).norm();
                let target = if along >= 0.0 && cross < 0.005 + 0.5 * along {
                    pre
                } else {
                    detour(&v.grip, &(pre - u * 0.04), &v.obj, CLEAR)
                };
                return action(move_to(v, &V3::new(target.x, target.y, Z), 1.0), 0.0);
            }
            Phase::Move => {
                let puck_speed = xy(&v.obj_vel).dot(&u);
                let ahead = (v.goal - v.obj).dot(&u);
                let released =
                    puck_speed > 0.05 && puck_speed * puck_speed / (2.0 * DECEL) >= ahead;
                if released || ahead < 0.0 {
                    s.go(Phase::Done);
                    continue;
                }
                // The strike speed, chosen once from the distance at the start.
                let v_des = *s
                    .strike_speed
                    .get_or_insert_with(|| (2.0 * DECEL * ahead).sqrt() * STRIKE_GAIN);
                // Cross-track correction toward the line through the contact
                // pose, only before the puck moves.
                let rel = xy(&(contact - v.grip));
                let cross = rel - u * rel.dot(&u);
                let correct = if puck_speed < 0.05 {
                    cross * 10.0
                } else {
                    V3::zeros()
                };
                let mut cmd = u * (v_des / SPEED_PER_UNIT).min(1.0) + correct;
                cmd.z = (Z - v.grip.z) * KP;
                return action(cmd, 0.0);
            }
            Phase::Done => {
                // Stop; rise a little so the fingers stay clear of the puck.
                let mut cmd = -xy(&v.grip_vel) * 0.8;
                cmd.z = (SAFE_Z - v.grip.z) * 5.0;
                return action(limit(cmd, 1.0), 0.0);
            }
        }
    }
    action(V3::zeros(), 0.0)
}

/// The next point to move to on the way from `from` to `to` (horizontal),
/// going around an obstacle at `obstacle`: `to` itself if the straight
/// segment (but its last 3 cm, where `to` may be close to the obstacle)
/// keeps `clear` from it, else a point `1.3·clear` beside the obstacle on
/// the side `from` is on.
fn detour(from: &V3, to: &V3, obstacle: &V3, clear: f64) -> V3 {
    let d = xy(&(to - from));
    let len = d.norm();
    if len < 0.03 {
        return *to;
    }
    let dir = d / len;
    let end = from + dir * (len - 0.03);
    if segment_distance_xy(obstacle, from, &end) >= clear {
        return *to;
    }
    let perp = V3::new(-dir.y, dir.x, 0.0);
    let rel = xy(&(from - obstacle));
    let side = if rel.dot(&perp) >= 0.0 { 1.0 } else { -1.0 };
    let mut w = xy(obstacle) + perp * (side * 1.3 * clear);
    w.z = to.z;
    w
}
