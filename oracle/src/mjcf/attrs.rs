//! Attribute values: numbers, vectors, flags, and orientations, each parse
//! error naming the element, attribute and line.

use super::tree::Element;
use crate::error::Result;
use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};

/// Parses a whitespace-separated list of finite numbers.
pub(crate) fn numbers(el: &Element, name: &str, text: &str) -> Result<Vec<f64>> {
    text.split_whitespace()
        .map(|t| match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(el.error(format!("attribute '{name}': '{t}' is not a finite number"))),
        })
        .collect()
}

/// Exactly `N` numbers.
pub(crate) fn fixed<const N: usize>(el: &Element, name: &str, text: &str) -> Result<[f64; N]> {
    let v = numbers(el, name, text)?;
    v.as_slice().try_into().map_err(|_| {
        el.error(format!(
            "attribute '{name}': expected {N} numbers, got {} ('{text}')",
            v.len()
        ))
    })
}

/// Up to `N` numbers overriding the leading entries of `default`.
pub(crate) fn prefix<const N: usize>(
    el: &Element,
    name: &str,
    text: &str,
    default: [f64; N],
) -> Result<[f64; N]> {
    let v = numbers(el, name, text)?;
    if v.is_empty() || v.len() > N {
        return Err(el.error(format!(
            "attribute '{name}': expected 1 to {N} numbers, got {} ('{text}')",
            v.len()
        )));
    }
    let mut out = default;
    out[..v.len()].copy_from_slice(&v);
    Ok(out)
}

/// One number.
pub(crate) fn scalar(el: &Element, name: &str, text: &str) -> Result<f64> {
    Ok(fixed::<1>(el, name, text)?[0])
}

/// A non-negative integer.
pub(crate) fn integer(el: &Element, name: &str, text: &str) -> Result<u32> {
    text.trim().parse::<u32>().map_err(|_| {
        el.error(format!(
            "attribute '{name}': '{text}' is not a non-negative integer"
        ))
    })
}

/// An integer, of either sign.
pub(crate) fn signed(el: &Element, name: &str, text: &str) -> Result<i64> {
    text.trim()
        .parse::<i64>()
        .map_err(|_| el.error(format!("attribute '{name}': '{text}' is not an integer")))
}

/// `true`/`false`.
pub(crate) fn boolean(el: &Element, name: &str, text: &str) -> Result<bool> {
    match text.trim() {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(el.error(format!(
            "attribute '{name}': expected 'true' or 'false', got '{text}'"
        ))),
    }
}

/// One of `choices`.
pub(crate) fn keyword<'a>(
    el: &Element,
    name: &str,
    text: &'a str,
    choices: &[&str],
) -> Result<&'a str> {
    let t = text.trim();
    if choices.contains(&t) {
        Ok(t)
    } else {
        Err(el.error(format!(
            "attribute '{name}': '{text}' is not one of {}",
            choices.join(", ")
        )))
    }
}

/// A vector normalised to unit length.
pub(crate) fn unit(el: &Element, name: &str, v: Vector3<f64>) -> Result<Vector3<f64>> {
    let n = v.norm();
    if n < 1e-14 {
        return Err(el.error(format!("attribute '{name}': zero-length vector")));
    }
    Ok(v / n)
}

/// Angle settings of `<compiler>`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Angles {
    /// Angles in degrees (MuJoCo's default) rather than radians.
    pub degree: bool,
    /// Euler sequence, e.g. `b"xyz"`; lowercase intrinsic, uppercase extrinsic.
    pub eulerseq: [u8; 3],
}

impl Angles {
    /// An angle in the model's unit, in radians.
    pub fn to_rad(self, a: f64) -> f64 {
        if self.degree { a.to_radians() } else { a }
    }
}

/// The orientation attributes MuJoCo accepts on frames.
pub(crate) const ORIENTATION: [&str; 5] = ["quat", "axisangle", "euler", "xyaxes", "zaxis"];

/// The orientation given by whichever one of `quat`, `axisangle`, `euler`,
/// `xyaxes`, `zaxis` is set among `lookup`'s values (None if none is); more
/// than one is an error.
pub(crate) fn orientation<'a>(
    el: &Element,
    lookup: impl Fn(&str) -> Option<&'a str>,
    angles: &Angles,
) -> Result<Option<UnitQuaternion<f64>>> {
    let given: Vec<(&str, &str)> = ORIENTATION
        .iter()
        .filter_map(|k| lookup(k).map(|v| (*k, v)))
        .collect();
    let (kind, text) = match given.as_slice() {
        [] => return Ok(None),
        [one] => *one,
        _ => {
            let names: Vec<&str> = given.iter().map(|(k, _)| *k).collect();
            return Err(el.error(format!(
                "more than one orientation given: {}",
                names.join(", ")
            )));
        }
    };
    let q = match kind {
        "quat" => {
            let q = fixed::<4>(el, kind, text)?;
            let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
            if raw.norm() < 1e-14 {
                return Err(el.error("attribute 'quat': zero quaternion"));
            }
            UnitQuaternion::from_quaternion(raw)
        }
        "axisangle" => {
            let a = fixed::<4>(el, kind, text)?;
            let axis = unit(el, kind, Vector3::new(a[0], a[1], a[2]))?;
            UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), angles.to_rad(a[3]))
        }
        "euler" => {
            let e = fixed::<3>(el, kind, text)?;
            let mut q = UnitQuaternion::identity();
            for (i, &c) in angles.eulerseq.iter().enumerate() {
                let axis = match c.to_ascii_lowercase() {
                    b'x' => Vector3::x_axis(),
                    b'y' => Vector3::y_axis(),
                    _ => Vector3::z_axis(),
                };
                let r = UnitQuaternion::from_axis_angle(&axis, angles.to_rad(e[i]));
                q = if c.is_ascii_lowercase() { q * r } else { r * q };
            }
            q
        }
        "xyaxes" => {
            let a = fixed::<6>(el, kind, text)?;
            let x = unit(el, kind, Vector3::new(a[0], a[1], a[2]))?;
            let y0 = Vector3::new(a[3], a[4], a[5]);
            let y = unit(el, kind, y0 - x * x.dot(&y0))?;
            let z = x.cross(&y);
            let m = Matrix3::from_columns(&[x, y, z]);
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
        }
        _ => z_to_quat(unit(el, kind, Vector3::from(fixed::<3>(el, kind, text)?))?),
    };
    Ok(Some(q))
}

/// The minimal rotation taking +z to the unit vector `z` (MuJoCo's
/// `zaxis` and `fromto` convention; antiparallel → π about x).
pub(crate) fn z_to_quat(z: Vector3<f64>) -> UnitQuaternion<f64> {
    let mut axis = Vector3::z().cross(&z);
    let s = axis.norm();
    if s < 1e-10 {
        axis = Vector3::x();
    } else {
        axis /= s;
    }
    let angle = s.atan2(z.z);
    UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), angle)
}
