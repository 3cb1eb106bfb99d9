//! Spatial (6-D) vectors and rigid-body inertia, all expressed in the world
//! frame about the world origin.
//!
//! A motion `(ω, v)` is an angular velocity and the linear velocity of the
//! body-fixed point that is momentarily at the world origin; a force `(n, f)`
//! is a moment about the origin and a linear force. The power of a force on a
//! motion is `ω·n + v·f`. This is the convention of MuJoCo's `cdof`/`cvel`
//! with the reference point fixed at the origin instead of a subtree centre of
//! mass; results that MuJoCo reports (`qM`, `qfrc_bias`, Jacobians) do not
//! depend on that choice.

use nalgebra::{Matrix3, Vector3};

/// A spatial motion vector (twist) about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part ω.
    pub ang: Vector3<f64>,
    /// Linear velocity of the body point at the world origin.
    pub lin: Vector3<f64>,
}

/// A spatial force vector (wrench) about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the world origin.
    pub ang: Vector3<f64>,
    /// Linear force.
    pub lin: Vector3<f64>,
}

/// Spatial inertia of a rigid body (or a composite of bodies) about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia {
    /// Mass m.
    pub mass: f64,
    /// First moment h = m·c (c: centre of mass).
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin, I_c + m(|c|²E − c cᵀ).
    pub rot: Matrix3<f64>,
}

/// `r · i · rᵀ` for a symmetric `i`, written out (nalgebra's generic 3×3
/// product is not inlined on the hot path).
#[inline]
pub fn rotate_symmetric(r: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    // t = r · i
    let mut t = [[0.0; 3]; 3];
    for (a, row) in t.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = r[(a, 0)] * i[(0, b)] + r[(a, 1)] * i[(1, b)] + r[(a, 2)] * i[(2, b)];
        }
    }
    let mut out = Matrix3::zeros();
    for a in 0..3 {
        for b in a..3 {
            let v = t[a][0] * r[(b, 0)] + t[a][1] * r[(b, 1)] + t[a][2] * r[(b, 2)];
            out[(a, b)] = v;
            out[(b, a)] = v;
        }
    }
    out
}

/// `m · v` for a 3×3 matrix, written out.
#[inline]
pub fn mul3(m: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(0, 0)] * v.x + m[(0, 1)] * v.y + m[(0, 2)] * v.z,
        m[(1, 0)] * v.x + m[(1, 1)] * v.y + m[(1, 2)] * v.z,
        m[(2, 0)] * v.x + m[(2, 1)] * v.y + m[(2, 2)] * v.z,
    )
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Motion of a rotation about the unit `axis` through `point`, at unit rate.
    #[inline]
    pub fn rotation(axis: Vector3<f64>, point: &Vector3<f64>) -> Motion {
        Motion {
            ang: axis,
            lin: point.cross(&axis),
        }
    }

    /// Motion of a translation along `axis` at unit rate.
    #[inline]
    pub fn translation(axis: Vector3<f64>) -> Motion {
        Motion {
            ang: Vector3::zeros(),
            lin: axis,
        }
    }

    /// Linear velocity of the world point `p` moving with this motion.
    #[inline]
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.lin + self.ang.cross(p)
    }

    /// Motion cross product `self × m` (derivative of `m` carried by `self`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// Power `ω·n + v·f` of force `f` on this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    /// `self + s·m`.
    #[inline]
    pub fn add_scaled(&self, m: &Motion, s: f64) -> Motion {
        Motion {
            ang: self.ang + m.ang * s,
            lin: self.lin + m.lin * s,
        }
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Wrench of a linear force `force` applied at world point `point` plus a pure `torque`.
    #[inline]
    pub fn at_point(force: &Vector3<f64>, torque: &Vector3<f64>, point: &Vector3<f64>) -> Force {
        Force {
            ang: torque + point.cross(force),
            lin: *force,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl Inertia {
    /// Inertia of a body of `mass` with centre of mass `com` and rotational inertia
    /// `i_com` about its centre of mass, all in world coordinates.
    #[inline]
    pub fn from_com(mass: f64, com: &Vector3<f64>, i_com: &Matrix3<f64>) -> Inertia {
        let cc = com.dot(com);
        let shift = Matrix3::from_diagonal_element(cc) - com * com.transpose();
        Inertia {
            mass,
            h: com * mass,
            rot: i_com + shift * mass,
        }
    }

    /// Momentum (force-like) of this inertia moving with motion `m`:
    /// angular `I_o ω + h × v`, linear `m v − h × ω`.
    #[inline]
    pub fn mul(&self, m: &Motion) -> Force {
        Force {
            ang: mul3(&self.rot, &m.ang) + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }
}

impl std::ops::AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.rot += o.rot;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_mass_momentum_matches_particle_mechanics() {
        // A 2 kg particle at c moving with a rotation about z through the origin.
        let c = Vector3::new(1.0, 0.5, 0.0);
        let i = Inertia::from_com(2.0, &c, &Matrix3::zeros());
        let m = Motion::rotation(Vector3::z(), &Vector3::zeros());
        let f = i.mul(&m);
        let v = m.point_velocity(&c);
        assert!((f.lin - v * 2.0).norm() < 1e-15);
        assert!((f.ang - c.cross(&(v * 2.0))).norm() < 1e-15);
    }

    #[test]
    fn kinetic_energy_is_invariant_to_reference_point() {
        // ½ vᵀ I v equals ½ m |v_c|² + ½ ωᵀ I_c ω.
        let c = Vector3::new(0.3, -0.2, 0.9);
        let ic = Matrix3::new(0.2, 0.01, 0.0, 0.01, 0.3, 0.02, 0.0, 0.02, 0.1);
        let i = Inertia::from_com(1.5, &c, &ic);
        let m = Motion {
            ang: Vector3::new(0.1, -0.4, 0.7),
            lin: Vector3::new(0.5, 0.2, -0.3),
        };
        let t = 0.5 * m.dot(&i.mul(&m));
        let vc = m.point_velocity(&c);
        let t2 = 0.5 * 1.5 * vc.dot(&vc) + 0.5 * m.ang.dot(&(ic * m.ang));
        assert!((t - t2).abs() < 1e-14, "{t} vs {t2}");
    }
}
