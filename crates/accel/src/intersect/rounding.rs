//! Rounding points computed in `f64` to `f32`, with a bound on the result's error.
//!
//! The analytic shapes compute their hit points in `f64` from `f32` data and round once at
//! the end. The exact surface point is then within `err64` (the bound on the `f64`
//! evaluation, which each caller derives from the magnitudes of the terms it summed) of the
//! `f64` result, and the rounded point within `|p32 - p64| + err64` of the exact one: the
//! triangle inequality. `|p32 - p64|` is computed exactly, since the two values are within a
//! factor of two of each other (Sterbenz's lemma).

use crate::float::{next_float_down, next_float_up, MACHINE_EPSILON};
use luxel_math::{Bounds3, Point3, Point3d, Vector3, Vector3d};

/// The unit roundoff of `f64` arithmetic, `2^-53`.
pub(crate) const EPS64: f64 = f64::EPSILON * 0.5;

/// `x` rounded up to an `f32` (the smallest `f32 >= x`); `+inf` beyond the range.
#[inline]
pub(crate) fn f32_up(x: f64) -> f32 {
    #[allow(clippy::cast_possible_truncation)]
    let y = x as f32;
    if f64::from(y) < x {
        next_float_up(y)
    } else {
        y
    }
}

/// `x` rounded down to an `f32` (the largest `f32 <= x`); `-inf` beyond the range.
#[inline]
pub(crate) fn f32_down(x: f64) -> f32 {
    #[allow(clippy::cast_possible_truncation)]
    let y = x as f32;
    if f64::from(y) > x {
        next_float_down(y)
    } else {
        y
    }
}

/// The `f32` point nearest `p` and a bound on each coordinate's distance from the exact
/// value, given that `p` is within `err64` of it. Each bound is at least half an ulp of the
/// coordinate (and at least `f32::MIN_POSITIVE`), so that a ray spawned with
/// [`crate::offset_ray_origin`] always starts strictly off the surface, even where the
/// coordinate is exact. `None` when the point or its bound is not finite in `f32`.
pub(crate) fn round_point(p: Point3d, err64: Vector3d) -> Option<(Point3, Vector3)> {
    let p32 = p.as_f32();
    if !p32.is_finite() {
        return None;
    }
    let mut error = Vector3::ZERO;
    for axis in 0..3 {
        let rounding = (f64::from(p32[axis]) - p[axis]).abs();
        let floor = f64::from(MACHINE_EPSILON) * f64::from(p32[axis]).abs();
        let e = (rounding + err64[axis]).max(floor);
        error[axis] = f32_up(e).max(f32::MIN_POSITIVE);
    }
    error.is_finite().then_some((p32, error))
}

/// The smallest `f32` box holding the `f64` box `[lo, hi]`: each bound rounded outward.
pub(crate) fn round_bounds_outward(lo: Point3d, hi: Point3d) -> Bounds3 {
    Bounds3 {
        min: Point3::new(f32_down(lo.x), f32_down(lo.y), f32_down(lo.z)),
        max: Point3::new(f32_up(hi.x), f32_up(hi.y), f32_up(hi.z)),
    }
}

/// `v` normalized in `f64` and rounded to `f32`, or `None` for a zero or non-finite `v`.
/// Works over the whole `f32` range (no overflow of `|v|^2`).
pub(crate) fn unit_f32(v: Vector3d) -> Option<Vector3> {
    let len = v.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    Some((v / len).as_f32())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directed_rounding_brackets_the_value() {
        for x in [0.1_f64, -0.1, 1.0 / 3.0, -1e30, 1e-40, 0.0, 1.0, 3.0e38] {
            let (lo, hi) = (f32_down(x), f32_up(x));
            assert!(
                f64::from(lo) <= x && x <= f64::from(hi),
                "{x}: [{lo}, {hi}]"
            );
            // Tight: at most one ulp apart, equal when x is an f32.
            assert!(next_float_up(lo) >= hi, "{x}: [{lo}, {hi}]");
        }
        assert_eq!(f32_up(1.0), 1.0);
        assert_eq!(f32_up(1e300), f32::INFINITY);
        assert_eq!(f32_down(-1e300), f32::NEG_INFINITY);
    }

    #[test]
    fn rounded_points_are_within_their_bound() {
        let p = Point3d::new(0.1, -1.0 / 3.0, 12_345.678_9);
        let (q, e) = round_point(p, Vector3d::ZERO).unwrap();
        for axis in 0..3 {
            assert!((f64::from(q[axis]) - p[axis]).abs() <= f64::from(e[axis]));
            assert!(e[axis] > 0.0);
        }
        // An exactly representable coordinate still gets a half-ulp bound.
        let (q, e) = round_point(Point3d::new(1.0, 0.0, -2.0), Vector3d::ZERO).unwrap();
        assert_eq!(q, Point3::new(1.0, 0.0, -2.0));
        assert_eq!(e.x, MACHINE_EPSILON);
        assert_eq!(e.y, f32::MIN_POSITIVE);
        assert_eq!(e.z, 2.0 * MACHINE_EPSILON);
        assert!(round_point(Point3d::new(1e39, 0.0, 0.0), Vector3d::ZERO).is_none());
        assert!(round_point(Point3d::new(f64::NAN, 0.0, 0.0), Vector3d::ZERO).is_none());
    }
}
