//! MuJoCo's soft contact between the robot and the object.
//!
//! MuJoCo's contacts are soft: a contact row is driven towards the reference
//! acceleration `a_ref = −b v − k d r` of its `solref` / `solimp` (r the
//! distance less the margin, d the impedance) and only a fraction d of it is
//! enforced. Struck, the object rebounds off that spring-damper faster than
//! the gripper moves: a FetchSlide puck hit at full speed leaves at
//! 1.04–1.09 m/s, against the gripper's peak of 0.94 m/s in a traced strike,
//! where rapier's contact (a speculative stop before the touch, its spring's
//! bias removed by the relax pass) launched it at the gripper's speed. Held, the
//! contact is stiff, its steady penetration `(1 − d)/d` times the spring's.
//! The vendored rapier solves the normal rows of the robot's contacts with a
//! dynamic body that way (`ContactImpedance`, `vendor/README.md`, fifth
//! change); this module takes the parameters from the model.

use piper_oracle::Model;
use rapier3d_f64::dynamics::ContactImpedance;

use super::layout::{ColliderInfo, ContactRole};

/// The MuJoCo pair parameters of a robot geom against an object geom
/// (`mj_contactParam`): those of the geom of higher `priority`, or else
/// `solref` and `solimp` mixed with the weight `solmix₁ / (solmix₁ + solmix₂)`
/// (`solref` elementwise minimum when either is in MuJoCo's direct,
/// negative form); the larger margin.
fn pair(model: &Model, robot: usize, object: usize) -> ContactImpedance {
    const MINVAL: f64 = 1e-15;
    let (a, b) = (&model.geoms[robot], &model.geoms[object]);
    let margin = a.margin.max(b.margin);
    let (solref, solimp) = if a.priority != b.priority {
        let g = if a.priority > b.priority { a } else { b };
        (g.solref, g.solimp)
    } else {
        let mix = match (a.solmix >= MINVAL, b.solmix >= MINVAL) {
            (true, true) => a.solmix / (a.solmix + b.solmix),
            (false, false) => 0.5,
            (false, true) => 0.0,
            (true, false) => 1.0,
        };
        let mixed = |x: f64, y: f64| mix * x + (1.0 - mix) * y;
        let solref = if a.solref[0] > 0.0 && b.solref[0] > 0.0 {
            [
                mixed(a.solref[0], b.solref[0]),
                mixed(a.solref[1], b.solref[1]),
            ]
        } else {
            [a.solref[0].min(b.solref[0]), a.solref[1].min(b.solref[1])]
        };
        (
            solref,
            std::array::from_fn(|i| mixed(a.solimp[i], b.solimp[i])),
        )
    };
    ContactImpedance {
        timeconst: solref[0],
        dampratio: solref[1],
        solimp,
        margin,
    }
}

/// The soft contact of the robot's geoms against the objects', or `None` when
/// no robot geom can touch an object geom. rapier takes one parameter set for
/// all of them: where the pairs differ (not in the Fetch models), the first
/// pair's is used and a warning names the pair that differs.
pub(crate) fn robot_object_impedance(
    model: &Model,
    colliders: &[ColliderInfo],
) -> Option<ContactImpedance> {
    let of = |role| colliders.iter().filter(move |c| c.role == role);
    let mut chosen: Option<(ContactImpedance, usize, usize)> = None;
    for r in of(ContactRole::Robot) {
        for o in of(ContactRole::Object) {
            let p = pair(model, r.geom, o.geom);
            match &chosen {
                None => chosen = Some((p, r.geom, o.geom)),
                Some((c, gr, go)) if *c != p => tracing::warn!(
                    robot_geom = r.geom,
                    object_geom = o.geom,
                    "contact solref/solimp/margin differ from those of geoms {gr} and {go}, \
                     which the scene uses for every robot-object contact"
                ),
                Some(_) => {}
            }
        }
    }
    let (c, gr, go) = chosen?;
    if c.timeconst <= 0.0 {
        // MuJoCo's direct form (−stiffness, −damping) is not carried over.
        tracing::warn!(
            robot_geom = gr,
            object_geom = go,
            solref = ?[c.timeconst, c.dampratio],
            "a negative (direct) contact solref is not supported: rapier's contact is used instead"
        );
        return None;
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::control::ControlMode;
    use crate::env::fetch::{EnvConfig, FetchEnv, Preset};

    fn push_model() -> Model {
        let env = FetchEnv::new(&EnvConfig {
            task: "FetchPush-v4".parse().expect("task id"),
            control: ControlMode::Cartesian,
            preset: Preset::Gymnasium,
        })
        .expect("FetchPush env");
        env.model().clone()
    }

    fn geom(model: &Model, name: &str) -> usize {
        model
            .geoms
            .iter()
            .position(|g| g.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no geom {name}"))
    }

    /// The finger–cube pair parameters MuJoCo 3.11 computes for Fetch: its
    /// contact of a finger with the cube in a PickAndPlace grasp has solref
    /// (0.015, 1), solimp (0.945, 0.97, 0.0055, 0.5, 2) and margin 0.001
    /// (read from `mjData.contact`; the spec of Fetch v4 this project was
    /// written against, "Geoms / contact").
    #[test]
    fn the_fetch_finger_cube_pair_is_mujocos() {
        let m = push_model();
        let p = pair(
            &m,
            geom(&m, "robot0:l_gripper_finger_link"),
            geom(&m, "object0"),
        );
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(
            close(p.timeconst, 0.015) && close(p.dampratio, 1.0),
            "{p:?}"
        );
        for (got, want) in p.solimp.iter().zip([0.945, 0.97, 0.0055, 0.5, 2.0]) {
            assert!(close(*got, want), "{p:?}");
        }
        assert!(close(p.margin, 0.001), "{p:?}");
    }

    #[test]
    fn priority_wins_and_solmix_weighs() {
        let mut m = push_model();
        let (f, o) = (
            geom(&m, "robot0:l_gripper_finger_link"),
            geom(&m, "object0"),
        );
        m.geoms[o].priority = 1;
        let p = pair(&m, f, o);
        assert_eq!([p.timeconst, p.dampratio], m.geoms[o].solref);
        assert_eq!(p.solimp, m.geoms[o].solimp);
        m.geoms[o].priority = 0;
        m.geoms[f].solmix = 3.0; // weight 3/4 on the finger's (0.01) against the cube's (0.02)
        assert!((pair(&m, f, o).timeconst - 0.0125).abs() < 1e-12);
        m.geoms[o].solref[0] = -1000.0; // direct form: elementwise minimum
        assert_eq!(pair(&m, f, o).timeconst, -1000.0);
    }
}
