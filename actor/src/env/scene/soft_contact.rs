//! MuJoCo's soft contact between the robot and the object.
//!
//! MuJoCo's contacts are soft: a contact row is driven towards the reference
//! acceleration `a_ref = −b v − k d r` of its `solref` / `solimp` (r the
//! distance less the margin, d the impedance) and only a fraction d of it is
//! enforced. Struck, the object rebounds off that spring-damper faster than
//! the gripper moves: a FetchSlide puck hit at full speed leaves at about
//! 1.06 m/s behind a gripper at 0.99 m/s, where rapier's contact (its bias
//! removed by the relax pass) launches it at the gripper's speed. Held, the
//! contact is stiff, its steady penetration `(1 − d)/d` times the spring's.
//! The vendored rapier solves the normal rows of the robot's contacts with a
//! dynamic body that way (`ContactImpedance`, `vendor/README.md`, fifth
//! change); this module takes the parameters from the model.

use piper_oracle::Model;
use rapier3d_f64::dynamics::ContactImpedance;

use super::layout::{ColliderInfo, ContactRole};

/// The MuJoCo pair parameters of a robot geom against an object geom: `solref`
/// and `solimp` averaged (equal `solmix`, no `priority`), the larger margin.
fn pair(model: &Model, robot: usize, object: usize) -> ContactImpedance {
    let (a, b) = (&model.geoms[robot], &model.geoms[object]);
    let mix = |x: f64, y: f64| 0.5 * (x + y);
    ContactImpedance {
        timeconst: mix(a.solref[0], b.solref[0]),
        dampratio: mix(a.solref[1], b.solref[1]),
        solimp: std::array::from_fn(|i| mix(a.solimp[i], b.solimp[i])),
        margin: a.margin.max(b.margin),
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
    chosen.map(|(c, _, _)| c)
}
