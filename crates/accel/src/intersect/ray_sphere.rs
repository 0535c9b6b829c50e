//! Ray–sphere intersection with a numerically robust quadratic.
//!
//! The sphere `|x - c| = r` and the ray `o + t d` meet where
//! `a t^2 + 2 b t + c' = 0` with `f = o - c`, `a = d.d`, `b = f.d`, `c' = f.f - r^2`.
//! The textbook formula loses the hit in two ways (Haines, Günther and Akenine-Möller,
//! *Precision Improvements for Ray/Sphere Intersection*, Ray Tracing Gems, ch. 7, 2019;
//! pbrt-v4, section 6.8.3): `b^2 - a c'` cancels catastrophically for a small sphere far
//! away, and `-b ± sqrt(...)` cancels for the root near the origin. This module
//!
//! - computes in `f64` from the `f32` inputs (each product of two `f32` is exact in `f64`),
//! - takes the discriminant from the distance of the centre to the ray,
//!   `b^2 - a c' = a (r^2 - |l|^2)` with `l = f - (b / a) d` (Lagrange's identity
//!   `|f|^2 |d|^2 - (f.d)^2 = |f x d|^2`), which does not cancel,
//! - and takes both roots without cancellation: `q = -(b + sign(b) sqrt(disc))`,
//!   `t0 = q / a`, `t1 = c' / q` (Vieta: `t0 t1 = c' / a`).
//!
//! # Surface coordinates
//! With `w = (p - c) / r` the unit direction from the centre, the polar angle from `+z` is
//! `theta = acos(w.z)` in `[0, pi]` and the azimuth `phi = atan2(w.y, w.x)` wrapped to
//! `[0, 2 pi)`; then `u = phi / (2 pi)` and `v = theta / pi`, both in `[0, 1]`, so `v = 0` at
//! the north pole `c + r z` and `v = 1` at the south pole, and the point is
//! `c + r (sin theta cos phi, sin theta sin phi, cos theta)`. At a pole `phi` is `0`.

use crate::hit::SurfaceHit;
use crate::intersect::rounding::{round_point, unit_f32, EPS64};
use crate::ray::Ray;
use luxel_math::{Normal3, Point2, Point3, Point3d, Vector3d};
use std::f64::consts::{PI, TAU};

/// Where a ray meets a sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereHit {
    /// Ray parameter.
    pub t: f32,
    /// The surface there, as [`sphere_surface`] gives it: the hit point reprojected onto the
    /// sphere with its error bound, the unit outward normal, and the spherical coordinates
    /// `(phi / 2 pi, theta / pi)` (see the module documentation).
    pub surface: SurfaceHit,
}

/// Whether `center` and `radius` describe a sphere: finite, `radius > 0`.
#[inline]
fn is_valid_sphere(center: Point3, radius: f32) -> bool {
    center.is_finite() && radius.is_finite() && radius > 0.0
}

/// Both roots `t0 <= t1` in `f64`, for a valid ray and sphere.
fn roots_f64(ray: &Ray, center: Point3, radius: f32) -> Option<(f64, f64)> {
    if !ray.is_valid() || !is_valid_sphere(center, radius) {
        return None;
    }
    let f = ray.origin.as_f64() - center.as_f64();
    let d = ray.dir.as_f64();
    let r = f64::from(radius);
    let a = d.dot(d);
    let b = f.dot(d);
    let c = f.dot(f) - r * r;
    // Ray Tracing Gems ch. 7: the squared distance from the centre to the line is
    // |l|^2 with l = f - (f.d / d.d) d, and b^2 - a c = a (r^2 - |l|^2).
    let l = f - d * (b / a);
    let l_len = l.length();
    let disc = a * ((r - l_len) * (r + l_len));
    if !(disc >= 0.0) {
        return None;
    }
    // The cancellation-free pair of roots (Ray Tracing Gems ch. 7; pbrt-v4 section 6.8.3),
    // written for our halved b.
    let q = -(b + disc.sqrt().copysign(b));
    let (t0, t1) = if q == 0.0 {
        // b = 0 and disc = 0, hence c = 0: the origin is on the sphere and the ray tangent.
        (0.0, 0.0)
    } else {
        (q / a, c / q)
    };
    let (t0, t1) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    (t0.is_finite() && t1.is_finite()).then_some((t0, t1))
}

/// Both parameters `t0 <= t1` where the line `o + t d` meets the sphere (equal for a tangent
/// line), in `f32`; a root beyond the `f32` range is `±inf`. `None` when the line misses, the
/// ray is not [valid](Ray::is_valid), or the sphere is not (non-finite centre, radius not a
/// positive finite number).
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn sphere_roots(ray: &Ray, center: Point3, radius: f32) -> Option<(f32, f32)> {
    let (t0, t1) = roots_f64(ray, center, radius)?;
    Some((t0 as f32, t1 as f32))
}

/// The nearest intersection of `ray` with the sphere with `t_min <= t <= t_max`: the near
/// root, or the far one when the near one is out of range (an origin inside the sphere gets
/// the exit point). `None` for a miss, a degenerate sphere, an invalid ray, or an interval
/// that is empty or NaN. The reported `t` is the root rounded to `f32`, and the interval test
/// is applied to that value; roots beyond the `f32` range never hit.
#[must_use]
pub fn intersect_sphere(
    ray: &Ray,
    center: Point3,
    radius: f32,
    t_min: f32,
    t_max: f32,
) -> Option<SphereHit> {
    if !(t_min <= t_max) {
        return None;
    }
    let (t0, t1) = roots_f64(ray, center, radius)?;
    #[allow(clippy::cast_possible_truncation)]
    let in_range = |t: f64| {
        let t32 = t as f32;
        (t32.is_finite() && t32 >= t_min && t32 <= t_max).then_some((t, t32))
    };
    let (t, t32) = in_range(t0).or_else(|| in_range(t1))?;
    let q = ray.origin.as_f64() + ray.dir.as_f64() * t;
    let surface = surface_from_direction(center, radius, q - center.as_f64())?;
    Some(SphereHit { t: t32, surface })
}

/// The surface of the sphere at the point nearest `point` (its radial projection): point,
/// error bound, outward normal and spherical `uv`. `None` for a degenerate sphere, a
/// non-finite `point`, or `point == center` (no direction to project along).
///
/// The point is `c + r w` with `w = (point - c) / |point - c|`, computed in `f64`, so it lies
/// on the sphere up to `16 * 2^-53 * (|c_i| + r)` per coordinate (a few roundings in the
/// normalization and the sum), then rounded to `f32`; the bound adds the rounding. This is
/// pbrt-v4's reprojection (section 6.8.5) with the error bounded
/// for a sphere anywhere, not only at the origin of object space.
#[must_use]
pub fn sphere_surface(center: Point3, radius: f32, point: Point3) -> Option<SurfaceHit> {
    if !point.is_finite() {
        return None;
    }
    surface_from_direction(center, radius, point.as_f64() - center.as_f64())
}

/// The surface of the sphere at spherical coordinates `uv` (see the module documentation):
/// the inverse of the `uv` that [`intersect_sphere`] reports, up to the rounding of `uv` to
/// `f32`, with the error bound of [`sphere_surface`]. `None` for a degenerate sphere or a
/// non-finite `uv`; coordinates outside `[0, 1]` continue periodically in `u` and are clamped
/// in `v`.
#[must_use]
pub fn sphere_surface_at_uv(center: Point3, radius: f32, uv: Point2) -> Option<SurfaceHit> {
    if !(uv.x.is_finite() && uv.y.is_finite()) {
        return None;
    }
    let phi = TAU * f64::from(uv.x);
    let theta = PI * f64::from(uv.y).clamp(0.0, 1.0);
    let (sin_t, cos_t) = theta.sin_cos();
    let (sin_p, cos_p) = phi.sin_cos();
    let w = Vector3d::new(sin_t * cos_p, sin_t * sin_p, cos_t);
    surface_from_direction(center, radius, w)
}

/// The sphere's surface in the direction `dir` from the centre (any nonzero length).
fn surface_from_direction(center: Point3, radius: f32, dir: Vector3d) -> Option<SurfaceHit> {
    if !is_valid_sphere(center, radius) {
        return None;
    }
    let len = dir.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let w = dir / len;
    let c = center.as_f64();
    let r = f64::from(radius);
    let p = Point3d::new(c.x + r * w.x, c.y + r * w.y, c.z + r * w.z);
    let scale = Vector3d::new(c.x.abs() + r, c.y.abs() + r, c.z.abs() + r);
    let (point, error) = round_point(p, scale * (16.0 * EPS64))?;
    let n = unit_f32(w)?;
    Some(SurfaceHit {
        point,
        error,
        normal: Normal3::new(n.x, n.y, n.z),
        uv: spherical_uv(w),
    })
}

/// `(phi / 2 pi, theta / pi)` of the unit vector `w`.
#[allow(clippy::cast_possible_truncation)]
fn spherical_uv(w: Vector3d) -> Point2 {
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += TAU;
    }
    let theta = w.z.clamp(-1.0, 1.0).acos();
    // phi just below 2 pi may round up to u = 1: the same meridian as u = 0.
    Point2::new((phi / TAU) as f32, (theta / PI) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Vector3;
    use proptest::prelude::*;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Point3::from_array(o), Vector3::from_array(d))
    }

    #[test]
    fn unit_sphere_from_outside_and_inside() {
        let c = Point3::ORIGIN;
        // From z = -5 straight at the unit sphere: roots 4 and 6.
        let r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert_eq!(sphere_roots(&r, c, 1.0), Some((4.0, 6.0)));
        let hit = intersect_sphere(&r, c, 1.0, 0.0, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 4.0);
        assert_eq!(hit.surface.point, Point3::new(0.0, 0.0, -1.0));
        assert_eq!(hit.surface.normal, Normal3::new(0.0, 0.0, -1.0));
        // The south pole: v = 1.
        assert_eq!(hit.surface.uv.y, 1.0);
        // A direction of length 2 halves t.
        let r2 = ray([0.0, 0.0, -5.0], [0.0, 0.0, 2.0]);
        assert_eq!(sphere_roots(&r2, c, 1.0), Some((2.0, 3.0)));
        // From the centre: the far root (the exit), normal outward.
        let inside = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert_eq!(sphere_roots(&inside, c, 2.0), Some((-2.0, 2.0)));
        let hit = intersect_sphere(&inside, c, 2.0, 0.0, f32::INFINITY).unwrap();
        assert_eq!(hit.t, 2.0);
        assert_eq!(hit.surface.normal, Normal3::new(1.0, 0.0, 0.0));
        // On the equator at phi = 0: uv = (0, 1/2).
        assert_eq!(hit.surface.uv, Point2::new(0.0, 0.5));
        // Behind the ray: no hit at t >= 0, but a negative t_min finds it.
        let away = ray([0.0, 0.0, -5.0], [0.0, 0.0, -1.0]);
        assert!(intersect_sphere(&away, c, 1.0, 0.0, f32::INFINITY).is_none());
        let back = intersect_sphere(&away, c, 1.0, -100.0, 0.0).unwrap();
        assert_eq!(back.t, -6.0);
    }

    #[test]
    fn interval_is_inclusive_and_selects_the_root() {
        let c = Point3::new(1.0, 2.0, 3.0);
        let r = ray([1.0, 2.0, -2.0], [0.0, 0.0, 1.0]);
        // Roots 4 and 6 (radius 1).
        assert_eq!(
            intersect_sphere(&r, c, 1.0, 0.0, 4.0).map(|h| h.t),
            Some(4.0)
        );
        assert_eq!(
            intersect_sphere(&r, c, 1.0, 4.0, 4.0).map(|h| h.t),
            Some(4.0)
        );
        assert_eq!(
            intersect_sphere(&r, c, 1.0, 4.5, 10.0).map(|h| h.t),
            Some(6.0)
        );
        assert_eq!(
            intersect_sphere(&r, c, 1.0, 6.0, 6.0).map(|h| h.t),
            Some(6.0)
        );
        assert!(intersect_sphere(&r, c, 1.0, 0.0, 3.999).is_none());
        assert!(intersect_sphere(&r, c, 1.0, 6.001, 10.0).is_none());
        assert!(intersect_sphere(&r, c, 1.0, 4.5, 5.5).is_none());
        assert!(intersect_sphere(&r, c, 1.0, 5.0, 1.0).is_none());
        assert!(intersect_sphere(&r, c, 1.0, f32::NAN, 10.0).is_none());
        assert!(intersect_sphere(&r, c, 1.0, 0.0, f32::NAN).is_none());
    }

    #[test]
    fn invalid_input_misses() {
        let r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        let inf = f32::INFINITY;
        for radius in [0.0, -1.0, f32::NAN, inf, -0.0] {
            assert!(
                sphere_roots(&r, Point3::ORIGIN, radius).is_none(),
                "{radius}"
            );
            assert!(intersect_sphere(&r, Point3::ORIGIN, radius, 0.0, inf).is_none());
        }
        for c in [Point3::new(f32::NAN, 0.0, 0.0), Point3::new(0.0, inf, 0.0)] {
            assert!(sphere_roots(&r, c, 1.0).is_none());
        }
        for bad in [
            ray([0.0, 0.0, -5.0], [0.0, 0.0, 0.0]),
            ray([0.0, 0.0, -5.0], [f32::NAN, 0.0, 1.0]),
            ray([0.0, 0.0, -5.0], [0.0, inf, 1.0]),
            ray([0.0, f32::NAN, -5.0], [0.0, 0.0, 1.0]),
            ray([0.0, 0.0, -inf], [0.0, 0.0, 1.0]),
        ] {
            assert!(sphere_roots(&bad, Point3::ORIGIN, 1.0).is_none(), "{bad:?}");
        }
        assert!(sphere_surface(Point3::ORIGIN, 1.0, Point3::ORIGIN).is_none());
        assert!(sphere_surface(Point3::ORIGIN, 0.0, Point3::new(1.0, 0.0, 0.0)).is_none());
        assert!(sphere_surface_at_uv(Point3::ORIGIN, 1.0, Point2::new(f32::NAN, 0.0)).is_none());
    }

    #[test]
    fn tangent_and_grazing_rays() {
        // The line x = 1 in the plane y = 0 touches the unit sphere at (1, 0, 0), t = 5.
        let r = ray([1.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        let (t0, t1) = sphere_roots(&r, Point3::ORIGIN, 1.0).unwrap();
        assert_eq!((t0, t1), (5.0, 5.0));
        // Just outside: miss.
        let r = ray([1.0001, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert!(sphere_roots(&r, Point3::ORIGIN, 1.0).is_none());
        // Origin on the sphere, tangent direction: the double root 0.
        let r = ray([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(sphere_roots(&r, Point3::ORIGIN, 1.0), Some((0.0, 0.0)));
    }

    #[test]
    fn small_sphere_far_away_and_huge_sphere_near() {
        // A sphere of radius 1e-3 at distance 1e5 along x: roots 1e5 -/+ 1e-3. The textbook
        // f32 formula has b^2 ~ 1e20 and b^2 - a c ~ 1e-6 * 1: the discriminant is lost.
        let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let c = Point3::new(1e5, 0.0, 0.0);
        let (t0, t1) = sphere_roots(&r, c, 1e-3).unwrap();
        // f32 resolution at 1e5 is 2^-7 = 0.0078: both roots round to 1e5 (within one ulp).
        assert!((f64::from(t0) - 1e5).abs() <= 0.008 && (f64::from(t1) - 1e5).abs() <= 0.008);
        // Off-axis by 0.5e-3 still hits (the distance from the centre to the line is < r).
        let r = ray([0.0, 0.5e-3, 0.0], [1.0, 0.0, 0.0]);
        assert!(sphere_roots(&r, c, 1e-3).is_some());
        let r = ray([0.0, 1.5e-3, 0.0], [1.0, 0.0, 0.0]);
        assert!(sphere_roots(&r, c, 1e-3).is_none());
        // A sphere of radius 1e6 whose surface is 1 unit in front of the origin: the near
        // root is 1 (no cancellation in -b + sqrt(disc)).
        let big = Point3::new(0.0, 0.0, 1e6 + 1.0);
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let (t0, t1) = sphere_roots(&r, big, 1e6).unwrap();
        assert_eq!(t0, 1.0);
        assert_eq!(t1, 2e6 + 1.0);
        // Same at an oblique angle: the near root is within 1e-6 relative of the f64 answer
        // of the textbook formula with the exact inputs (which is well conditioned in f64).
        let d = Vector3::new(0.3, -0.2, 1.0);
        let r = Ray::new(Point3::new(0.0, 0.0, 0.0), d);
        let (t0, _) = sphere_roots(&r, big, 1e6).unwrap();
        let (dd, f) = (d.as_f64(), Point3::ORIGIN.as_f64() - big.as_f64());
        let (a, b, c) = (dd.dot(dd), f.dot(dd), f.dot(f) - 1e12);
        let want = (-b - (b * b - a * c).sqrt()) / a;
        assert!(
            (f64::from(t0) - want).abs() <= 1e-6 * want,
            "{t0} vs {want}"
        );
    }

    #[test]
    fn uv_convention() {
        let c = Point3::new(1.0, -2.0, 0.5);
        let r = 2.0;
        let cases = [
            // (direction from the centre, u, v)
            (Vector3d::new(0.0, 0.0, 1.0), 0.0, 0.0),
            (Vector3d::new(0.0, 0.0, -1.0), 0.0, 1.0),
            (Vector3d::new(1.0, 0.0, 0.0), 0.0, 0.5),
            (Vector3d::new(0.0, 1.0, 0.0), 0.25, 0.5),
            (Vector3d::new(-1.0, 0.0, 0.0), 0.5, 0.5),
            (Vector3d::new(0.0, -1.0, 0.0), 0.75, 0.5),
            (Vector3d::new(1.0, 1.0, 2.0_f64.sqrt()), 0.125, 0.25),
        ];
        for (w, u, v) in cases {
            let p = (c.as_f64() + w * (f64::from(r) / w.length())).as_f32();
            let s = sphere_surface(c, r, p).unwrap();
            assert!(
                (s.uv.x - u).abs() < 1e-6 && (s.uv.y - v).abs() < 1e-6,
                "{w:?}: {:?}",
                s.uv
            );
            let back = sphere_surface_at_uv(c, r, s.uv).unwrap();
            assert!(
                back.point.distance(p) < 1e-5,
                "{w:?}: {:?} vs {p:?}",
                back.point
            );
        }
    }

    fn unit_vector() -> impl Strategy<Value = Vector3> {
        (-1.0_f32..=1.0, 0.0_f32..std::f32::consts::TAU).prop_map(|(z, phi)| {
            let s = (1.0 - z * z).max(0.0).sqrt();
            Vector3::new(s * phi.cos(), s * phi.sin(), z)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The roots satisfy |o + t d - c| = r (checked in f64), the reported point is on
        /// the sphere within its error bound, and the normal is the radial direction.
        #[test]
        fn roots_lie_on_the_sphere(
            c in (-100.0_f32..100.0, -100.0_f32..100.0, -100.0_f32..100.0),
            radius in 0.01_f32..50.0,
            o in (-200.0_f32..200.0, -200.0_f32..200.0, -200.0_f32..200.0),
            target in unit_vector(),
            spread in 0.0_f32..1.2,
        ) {
            let c = Point3::new(c.0, c.1, c.2);
            let o = Point3::new(o.0, o.1, o.2);
            // Aim near the sphere so that about 70% hit.
            let aim = c + target * (radius * spread);
            let d = aim - o;
            prop_assume!(d.length() > 1e-3);
            let ray = Ray::new(o, d);
            // The exact line–sphere distance decides hit or miss (in f64).
            let (o64, d64, c64) = (o.as_f64(), d.as_f64(), c.as_f64());
            let f = o64 - c64;
            let dist = (f.cross(d64)).length() / d64.length();
            let r64 = f64::from(radius);
            match sphere_roots(&ray, c, radius) {
                Some((t0, t1)) => {
                    prop_assert!(dist <= r64 * (1.0 + 1e-9), "hit at distance {dist} > {r64}");
                    prop_assert!(t0 <= t1);
                    for t in [t0, t1] {
                        let p = o64 + d64 * f64::from(t);
                        let err = ((p - c64).length() - r64).abs();
                        // The f32 rounding of t moves the point by ulp(t) |d|.
                        let tol = 1e-6 * (f64::from(t.abs()) * d64.length() + r64 + f.length());
                        prop_assert!(err <= tol, "t = {t}: |p - c| - r = {err}");
                    }
                    if let Some(hit) = intersect_sphere(&ray, c, radius, 0.0, f32::INFINITY) {
                        prop_assert!(hit.t == t0 || hit.t == t1);
                        let s = hit.surface;
                        let radial = (s.point.as_f64() - c64).length() - r64;
                        let e = s.error.as_f64().length();
                        prop_assert!(radial.abs() <= e, "{radial} > {e}");
                        // Reprojecting the reported point again changes nothing beyond its
                        // bound.
                        let again = sphere_surface(c, radius, s.point).unwrap();
                        prop_assert!((again.point.as_f64() - s.point.as_f64()).length() <= 2.0 * e);
                        // The normal is the radial direction (up to the point's rounding).
                        let n = s.normal.to_vector().as_f64();
                        let w = (s.point.as_f64() - c64) / r64;
                        prop_assert!((n - w).length() <= 1e-6 + 2.0 * e / r64);
                    }
                }
                None => prop_assert!(dist >= r64 * (1.0 - 1e-6), "missed at distance {dist} < {r64}"),
            }
        }
    }
}
