//! Conversions between the oracle's nalgebra types and rapier's glam types,
//! and the rigid-body algebra the builder needs (pose products, merged mass
//! properties). Component copies only: no rounding is introduced here.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};

/// A nalgebra vector as a glam vector.
pub(crate) fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A glam vector as a nalgebra vector.
pub(crate) fn vec_to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A nalgebra unit quaternion as a glam quaternion (same components).
pub(crate) fn quat_to_glam(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// A glam quaternion as a nalgebra unit quaternion (same components, not renormalised).
pub(crate) fn quat_to_na(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// The pose `(pos, quat)` of a frame given in its parent frame.
pub(crate) fn pose(pos: &Vector3<f64>, quat: &UnitQuaternion<f64>) -> Pose {
    Pose::from_parts(vec_to_glam(pos), quat_to_glam(quat))
}

/// Mass, centre of mass and rotational inertia about the centre of mass, all
/// in one body frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Inertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about `com`, in the frame's axes.
    pub inertia: Matrix3<f64>,
}

impl Inertial {
    /// Nothing.
    pub(crate) const ZERO: Inertial = Inertial {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// `self` expressed in a parent frame in which `self`'s frame has pose `offset`.
    pub(crate) fn transformed(&self, offset: &Pose) -> Inertial {
        let r = quat_to_na(offset.rotation)
            .to_rotation_matrix()
            .into_inner();
        Inertial {
            mass: self.mass,
            com: vec_to_na(offset.transform_point(vec_to_glam(&self.com))),
            inertia: r * self.inertia * r.transpose(),
        }
    }

    /// The combined inertial of `self` and `other` (same frame). Massless
    /// parts are skipped so that a body with only massless children keeps its
    /// own numbers bit for bit.
    pub(crate) fn combined(&self, other: &Inertial) -> Inertial {
        if other.mass <= 0.0 {
            return *self;
        }
        if self.mass <= 0.0 {
            return *other;
        }
        let mass = self.mass + other.mass;
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shifted = |p: &Inertial| {
            let d = p.com - com;
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
        };
        Inertial {
            mass,
            com,
            inertia: shifted(self) + shifted(other),
        }
    }
}

/// Eigen-decomposition `a = v · diag(e) · vᵀ` of a symmetric 3×3 matrix by
/// cyclic Jacobi rotations, to full double precision (nalgebra's iterative
/// solver stops ~1e-9 short on the repeated eigenvalues of Fetch's
/// `wrist_flex_link` inertia, which shows up in M at 1e-11). `v` is a proper
/// rotation (det +1).
pub(crate) fn symmetric_eigen3(a: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let mut a = (a + a.transpose()) * 0.5;
    let mut v = Matrix3::identity();
    for sweep in 0..64 {
        if a[(0, 1)] == 0.0 && a[(0, 2)] == 0.0 && a[(1, 2)] == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[(p, q)];
            if apq == 0.0 {
                continue;
            }
            let (app, aqq) = (a[(p, p)], a[(q, q)]);
            // Negligible against both diagonal entries: drop it (Numerical Recipes' test).
            if sweep > 3
                && app.abs() + 100.0 * apq.abs() == app.abs()
                && aqq.abs() + 100.0 * apq.abs() == aqq.abs()
            {
                a[(p, q)] = 0.0;
                a[(q, p)] = 0.0;
                continue;
            }
            let theta = (aqq - app) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            let mut j = Matrix3::identity();
            j[(p, p)] = c;
            j[(q, q)] = c;
            j[(p, q)] = s;
            j[(q, p)] = -s;
            a = j.transpose() * a * j;
            a[(p, q)] = 0.0;
            a[(q, p)] = 0.0;
            v *= j;
        }
    }
    let mut e = Vector3::new(a[(0, 0)], a[(1, 1)], a[(2, 2)]);
    if v.determinant() < 0.0 {
        v.swap_columns(1, 2);
        e.swap_rows(1, 2);
    }
    (e, v)
}
