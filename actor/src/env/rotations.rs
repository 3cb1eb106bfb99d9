//! Rotation conversions with the exact formulas of Gymnasium-Robotics
//! `gymnasium_robotics/utils/rotations.py` (spec `fetch_v4.md` §3).
//!
//! Conventions (those of `rotations.py`): quaternions are `[w, x, y, z]`;
//! Euler angles are `[x, y, z]` with rotation matrix `Rx(x) · Ry(y) · Rz(z)`
//! (what `rotations.py::euler2mat` builds and [`mat2euler`] inverts;
//! `rotations.py` calls it "sxyz" but negates and reverses the angles
//! internally — verified numerically). Note this is **not** nalgebra's
//! `Rotation3::from_euler_angles(x, y, z)`, which is `Rz · Ry · Rx`.
//! Matrices are indexed
//! `m[(row, col)]`, so MuJoCo's row-major `site_xmat` maps to
//! `Matrix3::from_row_slice(&xmat)`.
//!
//! The functions reproduce the Python arithmetic operation by operation
//! (same operand order), so results agree with numpy to the last bit up to
//! the `atan2`/`sqrt` implementations of the C library.

use nalgebra::Matrix3;

/// `np.finfo(np.float64).eps * 4.0`: the gimbal-lock threshold of
/// [`mat2euler`] (`_EPS4` in `rotations.py`).
pub const EPS4: f64 = f64::EPSILON * 4.0;

/// Rotation matrix of a quaternion `[w, x, y, z]` (`rotations.py::quat2mat`).
///
/// The quaternion need not be normalised: it is scaled by `2 / |q|²`, so any
/// non-zero multiple of a unit quaternion gives the same matrix. A quaternion
/// with `|q|² <= f64::EPSILON` yields the identity, as in the Python code.
pub fn quat2mat(q: &[f64; 4]) -> Matrix3<f64> {
    let [w, x, y, z] = *q;
    let nq = w * w + x * x + y * y + z * z;
    if nq <= f64::EPSILON {
        return Matrix3::identity();
    }
    let s = 2.0 / nq;
    let (big_x, big_y, big_z) = (x * s, y * s, z * s);
    let (w_x, w_y, w_z) = (w * big_x, w * big_y, w * big_z);
    let (x_x, x_y, x_z) = (x * big_x, x * big_y, x * big_z);
    let (y_y, y_z, z_z) = (y * big_y, y * big_z, z * big_z);
    Matrix3::new(
        1.0 - (y_y + z_z),
        x_y - w_z,
        x_z + w_y,
        x_y + w_z,
        1.0 - (x_x + z_z),
        y_z - w_x,
        x_z - w_y,
        y_z + w_x,
        1.0 - (x_x + y_y),
    )
}

/// Euler angles `[x, y, z]` ("sxyz") of a rotation matrix
/// (`rotations.py::mat2euler`), used for the object orientation in the
/// observation (spec §3, obs indices 11..14).
///
/// With `cy = sqrt(M22² + M12²)`:
/// - if `cy > 4·eps`: `z = -atan2(M01, M00)`, `y = -atan2(-M02, cy)`,
///   `x = -atan2(M12, M22)`;
/// - else (gimbal lock, `y = ±π/2`): `z = -atan2(-M10, M11)`,
///   `y = -atan2(-M02, cy)`, `x = 0`.
///
/// The input is not checked for orthonormality; only the entries named above
/// are read.
pub fn mat2euler(m: &Matrix3<f64>) -> [f64; 3] {
    let cy = (m[(2, 2)] * m[(2, 2)] + m[(1, 2)] * m[(1, 2)]).sqrt();
    let y = -(-m[(0, 2)]).atan2(cy);
    if cy > EPS4 {
        let z = -m[(0, 1)].atan2(m[(0, 0)]);
        let x = -m[(1, 2)].atan2(m[(2, 2)]);
        [x, y, z]
    } else {
        let z = -(-m[(1, 0)]).atan2(m[(1, 1)]);
        [0.0, y, z]
    }
}

/// Euler angles `[x, y, z]` of a quaternion `[w, x, y, z]`:
/// `mat2euler(quat2mat(q))`, as `rotations.py::quat2euler`.
pub fn quat2euler(q: &[f64; 4]) -> [f64; 3] {
    mat2euler(&quat2mat(q))
}

#[cfg(test)]
// The reference values are pasted Python output, some of them ≈ π/2.
#[allow(clippy::approx_constant)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    /// Relative-with-floor comparison: the only expected differences are the
    /// last-bit ones of the C library's `atan2`.
    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-15 * a.abs().max(b.abs()).max(1.0)
    }

    fn assert_euler(got: [f64; 3], want: [f64; 3]) {
        for i in 0..3 {
            assert!(
                close(got[i], want[i]),
                "component {i}: got {got:?}, want {want:?}"
            );
        }
    }

    // Reference values produced with python3 + numpy 2.4.6 running the
    // formulas of gymnasium_robotics 1.4.2 utils/rotations.py (quat2mat,
    // mat2euler, euler2mat copied verbatim), floats printed with repr():
    //   q = [1,0,0,0], [1,0,1,0], [0.7129,-0.0005,0.7013,-0.0002] and three
    //   quaternions from numpy.random.default_rng(12345).normal(size=4);
    //   m = quat2mat(q); e = mat2euler(m).
    const QUAT_CASES: [([f64; 4], [f64; 9], [f64; 3]); 6] = [
        (
            [1.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
        ),
        // The Fetch gripper orientation (gimbal lock: cy = 0).
        (
            [1.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0],
            [0.0, 1.5707963267948966, 0.0],
        ),
        // Unnormalised mocap quaternion of spec §2 (normalised by quat2mat).
        (
            [0.7129, -0.0005, 0.7013, -0.0002],
            [
                0.016404136203849173,
                -0.000416119863959783,
                0.999865356515398,
                -0.000986412267510375,
                0.9999994200280649,
                0.0004323590781442086,
                -0.9998649565347532,
                -0.000993371930732272,
                0.016403716224171916,
            ],
            [
                -0.026351284812542324,
                1.5543861771192684,
                0.02536132590597702,
            ],
        ),
        (
            [
                -1.4238250364546312,
                1.2637284581291104,
                -0.8706617379590857,
                -0.2591732349343976,
            ],
            [
                0.6290725802447641,
                -0.6604310872951562,
                0.4099981313595621,
                -0.3286935768678478,
                0.2519713901844194,
                0.910203796440309,
                -0.7044346820749353,
                -0.7073480030809934,
                -0.05857116378659377,
            ],
            [-1.6350572311228588, 0.4224520134319715, 0.8097116480729197],
        ),
        (
            [
                -0.07534330701052097,
                -0.740884652085609,
                -1.3677927017829434,
                0.6488928021930399,
            ],
            [
                -0.6103385739866214,
                0.7463652379657699,
                -0.26537851582273403,
                0.6776638342356189,
                0.3184822851345608,
                -0.6628278523301112,
                -0.4101933115898612,
                -0.5843868287459668,
                -0.7001667526490922,
            ],
            [2.38358239310886, -0.2685964936194785, -2.256265835445111],
        ),
        (
            [
                0.361058113054895,
                -1.95286306301219,
                2.347409654378852,
                0.9684969057519236,
            ],
            [
                -0.24097340117956922,
                -0.9495158819029618,
                -0.20087660375959862,
                -0.8149232317135219,
                0.08554698227768076,
                0.5732205860197026,
                -0.5270976629976075,
                0.3018299253507224,
                -0.7943970983237776,
            ],
            [-2.5165302018662405, -0.20225268258615176, 1.819334665740684],
        ),
    ];

    // Near gimbal lock, same provenance. The first two are not rotations
    // (only the entries mat2euler reads matter): M22 = 1e-15 (> 4·eps, first
    // branch) and 8e-16 (< 4·eps = 8.88e-16, second branch) with everything
    // else equal, showing the jump of z from -π/2 to -0.3 across the
    // threshold. The last three are euler2mat([0.1, π/2-1e-15, -0.4])
    // (cy = 1.17e-15, first branch), euler2mat([0.2, -π/2+3e-16, 0.7])
    // (cy = 2.8e-16) and euler2mat([0.3, π/2, 1.1]) (cy = 6.1e-17).
    const GIMBAL_CASES: [([f64; 9], [f64; 3]); 5] = [
        (
            [
                1e-17,
                0.29552020666133955,
                -1.0,
                -0.29552020666133955,
                0.955336489125606,
                0.0,
                0.0,
                0.0,
                1e-15,
            ],
            [0.0, -1.5707963267948957, -1.5707963267948966],
        ),
        (
            [
                1e-17,
                0.29552020666133955,
                -1.0,
                -0.29552020666133955,
                0.955336489125606,
                0.0,
                0.0,
                0.0,
                8e-16,
            ],
            [0.0, -1.570796326794896, -0.3],
        ),
        (
            [
                1.078981842532392e-15,
                4.561862061643024e-16,
                1.0,
                -0.29552020666133966,
                0.9553364891256061,
                -1.169503914955291e-16,
                -0.9553364891256061,
                -0.29552020666133966,
                1.1656029671968998e-15,
            ],
            [0.09999999999999999, 1.5707963267948954, -0.4],
        ),
        (
            [
                2.1666215813112152e-16,
                -1.8249201827989793e-16,
                -1.0,
                0.47942553860420295,
                0.8775825618903728,
                -5.627844106945564e-17,
                0.8775825618903728,
                -0.47942553860420295,
                2.776302659522148e-16,
            ],
            [0.0, -1.5707963267948963, 0.49999999999999994],
        ),
        (
            [
                2.777475191047437e-17,
                -5.457071204378998e-17,
                1.0,
                0.9854497299884601,
                0.1699671429002409,
                -1.809539375855869e-17,
                -0.1699671429002409,
                0.9854497299884601,
                5.849748867581718e-17,
            ],
            [0.0, 1.5707963267948966, 1.4],
        ),
    ];

    #[test]
    fn eps4_value() {
        assert_eq!(EPS4, 8.881784197001252e-16);
    }

    #[test]
    fn quat2mat_matches_python() {
        for (q, m, _) in QUAT_CASES {
            let got = quat2mat(&q);
            let want = Matrix3::from_row_slice(&m);
            for r in 0..3 {
                for c in 0..3 {
                    assert!(
                        close(got[(r, c)], want[(r, c)]),
                        "q {q:?} ({r},{c}): {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn mat2euler_matches_python() {
        for (q, m, e) in QUAT_CASES {
            assert_euler(mat2euler(&Matrix3::from_row_slice(&m)), e);
            assert_euler(quat2euler(&q), e);
        }
    }

    #[test]
    fn mat2euler_gimbal_lock_matches_python() {
        for (m, e) in GIMBAL_CASES {
            assert_euler(mat2euler(&Matrix3::from_row_slice(&m)), e);
        }
    }

    #[test]
    fn degenerate_quaternion_is_identity() {
        assert_eq!(quat2mat(&[0.0; 4]), Matrix3::identity());
        assert_eq!(quat2mat(&[1e-9, 0.0, 0.0, 0.0]), Matrix3::identity());
    }

    #[test]
    fn inverts_rx_ry_rz_away_from_gimbal_lock() {
        // mat2euler(Rx(x)·Ry(y)·Rz(z)) == [x, y, z] for |y| < π/2.
        let axis = |v: Vector3<f64>, a: f64| {
            Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(v), a).into_inner()
        };
        for &(x, y, z) in &[
            (0.3, -0.2, 1.1),
            (-2.9, 1.2, -3.0),
            (1.0, -1.5, 0.5),
            (0.0, 0.0, 3.1),
        ] {
            let m = axis(Vector3::x(), x) * axis(Vector3::y(), y) * axis(Vector3::z(), z);
            let e = mat2euler(&m);
            for (got, want) in e.iter().zip([x, y, z]) {
                assert!((got - want).abs() < 1e-12, "{e:?} vs {:?}", (x, y, z));
            }
        }
    }
}
