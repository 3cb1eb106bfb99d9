//! Mass and inertia of primitive geoms, and of a body made of several geoms
//! (MuJoCo's `inertiafromgeom`).

use crate::model::GeomShape;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Volume of a primitive geom (None for planes and meshes).
pub(crate) fn volume(shape: &GeomShape, s: &[f64; 3]) -> Option<f64> {
    Some(match shape {
        GeomShape::Sphere => 4.0 / 3.0 * PI * s[0].powi(3),
        GeomShape::Capsule => PI * s[0] * s[0] * 2.0 * s[1] + 4.0 / 3.0 * PI * s[0].powi(3),
        GeomShape::Cylinder => PI * s[0] * s[0] * 2.0 * s[1],
        GeomShape::Ellipsoid => 4.0 / 3.0 * PI * s[0] * s[1] * s[2],
        GeomShape::Box => 8.0 * s[0] * s[1] * s[2],
        GeomShape::Plane | GeomShape::Mesh(_) => return None,
    })
}

/// Principal moments of inertia about the geom's centre, in its own frame,
/// for a solid of mass `m`.
pub(crate) fn principal_inertia(shape: &GeomShape, s: &[f64; 3], m: f64) -> Option<Vector3<f64>> {
    Some(match shape {
        GeomShape::Sphere => Vector3::repeat(0.4 * m * s[0] * s[0]),
        GeomShape::Box => {
            let (a, b, c) = (s[0] * s[0], s[1] * s[1], s[2] * s[2]);
            Vector3::new(m * (b + c) / 3.0, m * (a + c) / 3.0, m * (a + b) / 3.0)
        }
        GeomShape::Ellipsoid => {
            let (a, b, c) = (s[0] * s[0], s[1] * s[1], s[2] * s[2]);
            Vector3::new(m * (b + c) / 5.0, m * (a + c) / 5.0, m * (a + b) / 5.0)
        }
        GeomShape::Cylinder => {
            let (r, h) = (s[0], 2.0 * s[1]);
            let t = m * (3.0 * r * r + h * h) / 12.0;
            Vector3::new(t, t, m * r * r / 2.0)
        }
        GeomShape::Capsule => {
            // Cylinder plus two hemispheres displaced along z (MuJoCo's formula).
            let (r, h) = (s[0], 2.0 * s[1]);
            let ms = m * 4.0 * r / (4.0 * r + 3.0 * h);
            let mc = m - ms;
            let t = mc * (3.0 * r * r + h * h) / 12.0
                + 0.4 * ms * r * r
                + ms * h * (3.0 * r + 2.0 * h) / 8.0;
            Vector3::new(t, t, mc * r * r / 2.0 + 0.4 * ms * r * r)
        }
        GeomShape::Plane | GeomShape::Mesh(_) => return None,
    })
}

/// One geom's contribution to its body's inertia.
pub(crate) struct Part {
    pub mass: f64,
    pub pos: Vector3<f64>,
    pub quat: UnitQuaternion<f64>,
    pub principal: Vector3<f64>,
}

/// Mass, centre of mass and inertia about it (body axes) of a set of parts.
pub(crate) fn combine(parts: &[Part]) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    if mass <= 0.0 {
        return (0.0, Vector3::zeros(), Matrix3::zeros());
    }
    let com = parts.iter().map(|p| p.pos * p.mass).sum::<Vector3<f64>>() / mass;
    let mut inertia = Matrix3::zeros();
    for p in parts {
        let r = p.quat.to_rotation_matrix().into_inner();
        let d = p.pos - com;
        inertia += r * Matrix3::from_diagonal(&p.principal) * r.transpose()
            + (Matrix3::from_diagonal_element(d.dot(&d)) - d * d.transpose()) * p.mass;
    }
    (mass, com, inertia)
}
