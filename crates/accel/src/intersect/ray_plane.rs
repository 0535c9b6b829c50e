//! Ray–plane intersection, and the bounded planar shapes scenes use: disks and
//! rectangles (parallelograms).
//!
//! The plane through `p0` with normal `n` is `{x : (x - p0) . n = 0}`; the ray `o + t d`
//! meets it at `t = ((p0 - o) . n) / (d . n)` (Shirley and Marschner, *Fundamentals of
//! Computer Graphics*, ch. 4). A ray with `d . n = 0` is parallel to the plane and
//! misses, including a ray lying in the plane.
//!
//! Everything is evaluated in `f64` from the `f32` inputs. The hit point `o + t d` is then
//! projected back onto the plane, so that it is off the plane only by the `f64` rounding,
//! bounded by `32 * 2^-53 * (|q|_1 + |p0|_1)` per coordinate (`q` the point, `p0` the
//! plane's reference point: a few roundings of terms no larger than these), and rounded to
//! `f32`; the reported error bound adds that rounding. As in pbrt-v4 (section 6.8.5) the
//! bound says how far the point may be from the surface, which is what offsetting spawned
//! rays needs; it does not bound the distance to the exact `o + t d` along the surface.
//!
//! # Surface coordinates
//! - **Plane**: `uv = ((x - p0) . s, (x - p0) . t)` with `(s, t)` the tangents of
//!   [`Frame::from_normal`] of the unit normal: unbounded, in world units.
//! - **Disk** (centre `c`, unit normal `n`, radius `R`): polar coordinates in the same frame,
//!   `u = phi / (2 pi)` with `phi = atan2((x - c) . t, (x - c) . s)` in `[0, 2 pi)`, and
//!   `v = |x - c| / R` (`0` at the centre, `1` on the rim).
//! - **Rectangle** (corner `c`, edges `e_u`, `e_v`): `x = c + u e_u + v e_v` with `(u, v)` in
//!   `[0, 1]^2`; the normal is `e_u x e_v`, normalized. The edges need not be perpendicular,
//!   so any parallelogram works.
//!
//! Every boundary is inclusive: a hit exactly on a rim or an edge counts.

use crate::hit::SurfaceHit;
use crate::intersect::rounding::{round_point, unit_f32, EPS64};
use crate::ray::Ray;
use luxel_math::{Frame, Normal3, Point2, Point3, Point3d, Vector3, Vector3d};
use std::f64::consts::TAU;

/// Where a ray meets a planar shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneHit {
    /// Ray parameter.
    pub t: f32,
    /// The surface there: the point on the plane with its error bound, the unit normal (as
    /// given, normalized; for rectangles `e_u x e_v`), and the shape's coordinates (see the
    /// module documentation).
    pub surface: SurfaceHit,
}

/// `|v|_1` in `f64`.
#[inline]
fn norm1(v: Vector3d) -> f64 {
    v.x.abs() + v.y.abs() + v.z.abs()
}

/// A plane through `p0` with normal `n` (any nonzero length), in `f64`.
#[derive(Clone, Copy, Debug)]
struct Plane64 {
    p0: Point3d,
    n: Vector3d,
}

impl Plane64 {
    /// The plane, or `None` for a non-finite point or a zero or non-finite normal.
    fn new(p0: Point3, n: Vector3d) -> Option<Self> {
        let len = n.length();
        (p0.is_finite() && len > 0.0 && len.is_finite()).then(|| Self { p0: p0.as_f64(), n })
    }

    /// The ray parameter of the crossing in `f64`, and the rounded `f32` value, when the
    /// latter is finite and in `[t_min, t_max]`.
    fn hit_t(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f64, f32)> {
        if !ray.is_valid() || !(t_min <= t_max) {
            return None;
        }
        let o = ray.origin.as_f64();
        let d = ray.dir.as_f64();
        let den = d.dot(self.n);
        if den == 0.0 {
            return None;
        }
        let t = (self.p0 - o).dot(self.n) / den;
        #[allow(clippy::cast_possible_truncation)]
        let t32 = t as f32;
        (t32.is_finite() && t32 >= t_min && t32 <= t_max).then_some((t, t32))
    }

    /// `q` moved along the normal onto the plane.
    fn project(&self, q: Point3d) -> Point3d {
        let s = (q - self.p0).dot(self.n) / self.n.dot(self.n);
        q - self.n * s
    }

    /// The surface at `q` (projected onto the plane first), with normal `normal` and
    /// coordinates `uv`.
    fn surface(&self, q: Point3d, normal: Vector3, uv: Point2) -> Option<SurfaceHit> {
        let p = self.project(q);
        let e = 32.0 * EPS64 * (norm1(p.to_vector()) + norm1(self.p0.to_vector()));
        let (point, error) = round_point(p, Vector3d::splat(e))?;
        Some(SurfaceHit {
            point,
            error,
            normal: Normal3::new(normal.x, normal.y, normal.z),
            uv,
        })
    }
}

/// The unit normal `n` in `f32` and `f64`, or `None` for a zero or non-finite `n`.
fn unit_normal(n: Normal3) -> Option<(Vector3, Vector3d)> {
    let n64 = n.to_vector().as_f64();
    let unit = unit_f32(n64)?;
    Some((unit, n64))
}

/// The tangent frame of the unit normal `n` in `f64`.
fn tangents(n: Vector3) -> (Vector3d, Vector3d) {
    let f = Frame::from_z(n);
    (f.x.as_f64(), f.y.as_f64())
}

/// The intersection of `ray` with the infinite plane through `point` with normal `normal`
/// (any nonzero length), with `t_min <= t <= t_max`. The plane is two-sided; the reported
/// normal is `normal` normalized, whichever side the ray comes from, and `uv` the
/// coordinates in the plane's tangent frame (see the module documentation). `None` for a
/// parallel ray (one lying in the plane included), an invalid ray or plane, or an empty or
/// NaN interval.
#[must_use]
pub fn intersect_plane(
    ray: &Ray,
    point: Point3,
    normal: Normal3,
    t_min: f32,
    t_max: f32,
) -> Option<PlaneHit> {
    let (unit, n64) = unit_normal(normal)?;
    let plane = Plane64::new(point, n64)?;
    let (t, t32) = plane.hit_t(ray, t_min, t_max)?;
    let q = ray.origin.as_f64() + ray.dir.as_f64() * t;
    let p = plane.project(q);
    let (s, tt) = tangents(unit);
    let rel = p - plane.p0;
    #[allow(clippy::cast_possible_truncation)]
    let uv = Point2::new(rel.dot(s) as f32, rel.dot(tt) as f32);
    let surface = plane.surface(p, unit, uv)?;
    Some(PlaneHit { t: t32, surface })
}

/// The polar coordinates `(phi / 2 pi, rho / radius)` of the in-plane offset `rel` from a
/// disk's centre.
#[allow(clippy::cast_possible_truncation)]
fn disk_uv(rel: Vector3d, unit: Vector3, radius: f64) -> Point2 {
    let (s, t) = tangents(unit);
    let mut phi = rel.dot(t).atan2(rel.dot(s));
    if phi < 0.0 {
        phi += TAU;
    }
    Point2::new((phi / TAU) as f32, (rel.length() / radius) as f32)
}

/// The intersection of `ray` with the disk of centre `center`, normal `normal` (any nonzero
/// length) and radius `radius`, with `t_min <= t <= t_max`: a hit on the plane at distance
/// at most `radius` from the centre (the rim counts). Two-sided; the normal is `normal`
/// normalized, `uv` polar (see the module documentation). `None` for a miss, a parallel ray,
/// a radius that is not a positive finite number, or any other invalid input.
#[must_use]
pub fn intersect_disk(
    ray: &Ray,
    center: Point3,
    normal: Normal3,
    radius: f32,
    t_min: f32,
    t_max: f32,
) -> Option<PlaneHit> {
    if !(radius.is_finite() && radius > 0.0) {
        return None;
    }
    let (unit, n64) = unit_normal(normal)?;
    let plane = Plane64::new(center, n64)?;
    let (t, t32) = plane.hit_t(ray, t_min, t_max)?;
    let q = ray.origin.as_f64() + ray.dir.as_f64() * t;
    let p = plane.project(q);
    let rel = p - plane.p0;
    let r = f64::from(radius);
    if !(rel.length() <= r) {
        return None;
    }
    let surface = plane.surface(p, unit, disk_uv(rel, unit, r))?;
    Some(PlaneHit { t: t32, surface })
}

/// The surface of a disk at polar coordinates `uv` (see the module documentation): the
/// inverse of the `uv` [`intersect_disk`] reports, with the same error bound. `None` for an
/// invalid disk or non-finite `uv`.
#[must_use]
pub fn disk_surface_at_uv(
    center: Point3,
    normal: Normal3,
    radius: f32,
    uv: Point2,
) -> Option<SurfaceHit> {
    if !(radius.is_finite() && radius > 0.0 && uv.x.is_finite() && uv.y.is_finite()) {
        return None;
    }
    let (unit, n64) = unit_normal(normal)?;
    let plane = Plane64::new(center, n64)?;
    let (s, t) = tangents(unit);
    let (sin_p, cos_p) = (TAU * f64::from(uv.x)).sin_cos();
    let rho = f64::from(radius) * f64::from(uv.y);
    let q = plane.p0 + (s * cos_p + t * sin_p) * rho;
    plane.surface(q, unit, uv)
}

/// The plane of a rectangle, with `n = e_u x e_v`, or `None` when degenerate.
fn rectangle_plane(corner: Point3, edge_u: Vector3, edge_v: Vector3) -> Option<(Plane64, Vector3)> {
    if !(edge_u.is_finite() && edge_v.is_finite()) {
        return None;
    }
    // Each product of two f32 is exact in f64, so n is the cross product rounded once.
    let n = edge_u.as_f64().cross(edge_v.as_f64());
    let unit = unit_f32(n)?;
    Some((Plane64::new(corner, n)?, unit))
}

/// The intersection of `ray` with the parallelogram `corner + u edge_u + v edge_v`,
/// `(u, v)` in `[0, 1]^2` (edges and corners count), with `t_min <= t <= t_max`. Two-sided;
/// the normal is `edge_u x edge_v` normalized. `None` for a miss, a parallel ray, parallel
/// or zero edges, or any other invalid input.
#[must_use]
pub fn intersect_rectangle(
    ray: &Ray,
    corner: Point3,
    edge_u: Vector3,
    edge_v: Vector3,
    t_min: f32,
    t_max: f32,
) -> Option<PlaneHit> {
    let (plane, unit) = rectangle_plane(corner, edge_u, edge_v)?;
    let (t, t32) = plane.hit_t(ray, t_min, t_max)?;
    let q = ray.origin.as_f64() + ray.dir.as_f64() * t;
    let p = plane.project(q);
    // Solve p - corner = u e_u + v e_v in the plane: crossing with e_v (resp. e_u) and
    // dotting with n = e_u x e_v isolates u (resp. v), by the scalar triple product.
    let rel = p - plane.p0;
    let (eu, ev, n) = (edge_u.as_f64(), edge_v.as_f64(), plane.n);
    let nn = n.dot(n);
    let u = rel.cross(ev).dot(n) / nn;
    let v = eu.cross(rel).dot(n) / nn;
    if !((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)) {
        return None;
    }
    #[allow(clippy::cast_possible_truncation)]
    let uv = Point2::new(u as f32, v as f32);
    let surface = plane.surface(p, unit, uv)?;
    Some(PlaneHit { t: t32, surface })
}

/// The surface of the parallelogram at `uv`: `corner + u edge_u + v edge_v` (computed in
/// `f64`, then rounded, with the error bound of the module documentation), the normal
/// `edge_u x edge_v` normalized. `None` for a degenerate parallelogram or non-finite `uv`.
#[must_use]
pub fn rectangle_surface_at_uv(
    corner: Point3,
    edge_u: Vector3,
    edge_v: Vector3,
    uv: Point2,
) -> Option<SurfaceHit> {
    if !(uv.x.is_finite() && uv.y.is_finite()) {
        return None;
    }
    let (plane, unit) = rectangle_plane(corner, edge_u, edge_v)?;
    let q = plane.p0 + edge_u.as_f64() * f64::from(uv.x) + edge_v.as_f64() * f64::from(uv.y);
    plane.surface(q, unit, uv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const INF: f32 = f32::INFINITY;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Point3::from_array(o), Vector3::from_array(d))
    }

    #[test]
    fn plane_hits_and_misses() {
        let n = Normal3::new(0.0, 0.0, 2.0);
        let p0 = Point3::new(1.0, 2.0, 3.0);
        // Straight down from z = 10 onto z = 3: t = 7 for a unit direction, 3.5 for length 2.
        let r = ray([4.0, 5.0, 10.0], [0.0, 0.0, -1.0]);
        let hit = intersect_plane(&r, p0, n, 0.0, INF).unwrap();
        assert_eq!(hit.t, 7.0);
        assert_eq!(hit.surface.point, Point3::new(4.0, 5.0, 3.0));
        assert_eq!(hit.surface.normal, Normal3::new(0.0, 0.0, 1.0));
        // Frame::from_z(+z) is the identity: uv is (x - 1, y - 2).
        assert_eq!(hit.surface.uv, Point2::new(3.0, 3.0));
        let r2 = ray([4.0, 5.0, 10.0], [0.0, 0.0, -2.0]);
        assert_eq!(intersect_plane(&r2, p0, n, 0.0, INF).unwrap().t, 3.5);
        // From below, the normal stays as given.
        let below = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let hit = intersect_plane(&below, p0, n, 0.0, INF).unwrap();
        assert_eq!((hit.t, hit.surface.normal.z), (3.0, 1.0));
        // An oblique ray: from (0, 0, 0) along (1, 1, 1) meets z = 3 at t = 3.
        let oblique = ray([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        let hit = intersect_plane(&oblique, p0, n, 0.0, INF).unwrap();
        assert_eq!(hit.t, 3.0);
        assert_eq!(hit.surface.point, Point3::new(3.0, 3.0, 3.0));
        // Interval: inclusive at both ends.
        assert!(intersect_plane(&below, p0, n, 3.0, 3.0).is_some());
        assert!(intersect_plane(&below, p0, n, 0.0, 2.999).is_none());
        assert!(intersect_plane(&below, p0, n, 3.001, INF).is_none());
        assert!(intersect_plane(&below, p0, n, 4.0, 1.0).is_none());
        // Behind the origin.
        let away = ray([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        assert!(intersect_plane(&away, p0, n, 0.0, INF).is_none());
        assert_eq!(intersect_plane(&away, p0, n, -INF, 0.0).unwrap().t, -3.0);
    }

    #[test]
    fn parallel_and_in_plane_rays_miss() {
        let n = Normal3::new(0.0, 1.0, 0.0);
        let p0 = Point3::ORIGIN;
        // Parallel, above.
        assert!(
            intersect_plane(&ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]), p0, n, -INF, INF).is_none()
        );
        // Lying in the plane.
        assert!(
            intersect_plane(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]), p0, n, -INF, INF).is_none()
        );
        let (c, eu, ev) = (Point3::ORIGIN, Vector3::X, Vector3::Z);
        assert!(intersect_rectangle(
            &ray([0.5, 0.0, -1.0], [0.0, 0.0, 1.0]),
            c,
            eu,
            ev,
            -INF,
            INF
        )
        .is_none());
        assert!(intersect_disk(
            &ray([-2.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            c,
            n,
            1.0,
            -INF,
            INF
        )
        .is_none());
    }

    #[test]
    fn invalid_planar_shapes_miss() {
        let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        let n = Normal3::new(0.0, 0.0, 1.0);
        let o = Point3::ORIGIN;
        for bad_n in [
            Normal3::ZERO,
            Normal3::new(f32::NAN, 0.0, 1.0),
            Normal3::new(INF, 0.0, 0.0),
        ] {
            assert!(intersect_plane(&r, o, bad_n, 0.0, INF).is_none());
            assert!(intersect_disk(&r, o, bad_n, 1.0, 0.0, INF).is_none());
        }
        for radius in [0.0, -1.0, f32::NAN, INF] {
            assert!(intersect_disk(&r, o, n, radius, 0.0, INF).is_none());
        }
        assert!(intersect_plane(&r, Point3::new(f32::NAN, 0.0, 0.0), n, 0.0, INF).is_none());
        // Parallel edges, a zero edge, a NaN edge.
        let x = Vector3::X;
        for (eu, ev) in [
            (x, x * 2.0),
            (x, Vector3::ZERO),
            (x, Vector3::new(0.0, f32::NAN, 0.0)),
        ] {
            assert!(intersect_rectangle(&r, o, eu, ev, 0.0, INF).is_none());
            assert!(rectangle_surface_at_uv(o, eu, ev, Point2::new(0.5, 0.5)).is_none());
        }
        let bad_ray = ray([0.0, 0.0, 5.0], [0.0, 0.0, 0.0]);
        assert!(intersect_plane(&bad_ray, o, n, 0.0, INF).is_none());
        assert!(disk_surface_at_uv(o, n, 1.0, Point2::new(f32::NAN, 0.0)).is_none());
    }

    #[test]
    fn disk_boundary_and_coordinates() {
        let c = Point3::new(0.0, 0.0, 1.0);
        let n = Normal3::new(0.0, 0.0, -3.0);
        // The frame of -z (Duff et al.: sign = -1): x = (1, 0, 0)... computed, not assumed.
        let f = Frame::from_z(Vector3::new(0.0, 0.0, -1.0));
        for (phi, rho) in [
            (0.0_f32, 0.0_f32),
            (0.3, 0.5),
            (2.0, 1.0),
            (4.5, 1.9999),
            (6.0, 1.999),
        ] {
            let target = c + (f.x * phi.cos() + f.y * phi.sin()) * rho;
            let r = Ray::new(
                Point3::new(target.x, target.y, 5.0),
                Vector3::new(0.0, 0.0, -1.0),
            );
            let hit = intersect_disk(&r, c, n, 2.0, 0.0, INF).unwrap();
            assert!((hit.t - 4.0).abs() < 1e-6);
            assert_eq!(hit.surface.normal, Normal3::new(0.0, 0.0, -1.0));
            let (u, v) = (hit.surface.uv.x, hit.surface.uv.y);
            assert!((v - rho / 2.0).abs() < 1e-6, "{v} vs {}", rho / 2.0);
            if rho > 0.0 {
                assert!(
                    (u - phi / std::f32::consts::TAU).abs() < 1e-6,
                    "{u} vs phi {phi}"
                );
            }
            let back = disk_surface_at_uv(c, n, 2.0, hit.surface.uv).unwrap();
            assert!(back.point.distance(hit.surface.point) < 1e-6);
        }
        // The rim counts: a ray through (2, 0, 1) exactly.
        let rim = ray([2.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(intersect_disk(&rim, c, n, 2.0, 0.0, INF).is_some());
        let outside = ray([2.0001, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert!(intersect_disk(&outside, c, n, 2.0, 0.0, INF).is_none());
        let diag = ray([1.5, 1.5, 5.0], [0.0, 0.0, -1.0]);
        assert!(intersect_disk(&diag, c, n, 2.0, 0.0, INF).is_none());
    }

    #[test]
    fn rectangle_coordinates_edges_and_corners() {
        let c = Point3::new(1.0, 1.0, 0.0);
        let eu = Vector3::new(2.0, 0.0, 0.0);
        let ev = Vector3::new(0.0, 4.0, 0.0);
        // Normal e_u x e_v = +z.
        let r = ray([2.0, 4.0, 3.0], [0.0, 0.0, -1.0]);
        let hit = intersect_rectangle(&r, c, eu, ev, 0.0, INF).unwrap();
        assert_eq!(hit.t, 3.0);
        assert_eq!(hit.surface.uv, Point2::new(0.5, 0.75));
        assert_eq!(hit.surface.normal, Normal3::new(0.0, 0.0, 1.0));
        // Corners and edges count.
        for (x, y) in [
            (1.0, 1.0),
            (3.0, 5.0),
            (3.0, 1.0),
            (1.0, 5.0),
            (2.0, 5.0),
            (3.0, 2.0),
        ] {
            let r = ray([x, y, 3.0], [0.0, 0.0, -1.0]);
            assert!(
                intersect_rectangle(&r, c, eu, ev, 0.0, INF).is_some(),
                "({x}, {y})"
            );
        }
        for (x, y) in [(0.999, 1.0), (3.001, 5.0), (2.0, 5.001), (2.0, 0.999)] {
            let r = ray([x, y, 3.0], [0.0, 0.0, -1.0]);
            assert!(
                intersect_rectangle(&r, c, eu, ev, 0.0, INF).is_none(),
                "({x}, {y})"
            );
        }
        // A skewed parallelogram: e_v = (1, 1, 0); the point c + 0.5 e_u + 0.5 e_v = (2.5, 1.5).
        let skew = Vector3::new(1.0, 1.0, 0.0);
        let r = ray([2.5, 1.5, 3.0], [0.0, 0.0, -1.0]);
        let hit = intersect_rectangle(&r, c, eu, skew, 0.0, INF).unwrap();
        assert_eq!(hit.surface.uv, Point2::new(0.5, 0.5));
        // (1.2, 1.8) is inside the bounding box but left of the slanted edge: v = 0.8,
        // u = (0.2 - 0.8) / 2 < 0.
        let r = ray([1.2, 1.8, 3.0], [0.0, 0.0, -1.0]);
        assert!(intersect_rectangle(&r, c, eu, skew, 0.0, INF).is_none());
    }

    fn coord() -> impl Strategy<Value = f32> {
        -50.0_f32..50.0
    }

    fn vec3() -> impl Strategy<Value = Vector3> {
        (coord(), coord(), coord()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Aim at a known point c + u e_u + v e_v from a random origin: the rectangle test
        /// recovers (u, v), t, and a point within its error bound of the plane.
        #[test]
        fn rectangle_recovers_the_aimed_point(
            c in vec3(), eu in vec3(), ev in vec3(), o in vec3(),
            u in -0.2_f64..1.2, v in -0.2_f64..1.2,
        ) {
            let corner = Point3::new(c.x, c.y, c.z);
            let n = eu.as_f64().cross(ev.as_f64());
            prop_assume!(eu.length() > 1.0 && ev.length() > 1.0);
            prop_assume!(n.length() > 1e-2 * eu.length() as f64 * ev.length() as f64);
            let target = corner.as_f64() + eu.as_f64() * u + ev.as_f64() * v;
            let o = Point3::new(o.x, o.y, o.z);
            let d = (target - o.as_f64()).as_f32();
            // Keep away from grazing rays, where t is ill-conditioned.
            let cos = d.as_f64().dot(n).abs() / (d.as_f64().length() * n.length());
            prop_assume!(cos > 1e-2);
            let hit = intersect_rectangle(&Ray::new(o, d), corner, eu, ev, 0.0, INF);
            let inside = |x: f64| (1e-4..=1.0 - 1e-4).contains(&x);
            let outside = |x: f64| !(-1e-4..=1.0 + 1e-4).contains(&x);
            if inside(u) && inside(v) {
                let hit = hit.expect("aimed inside, must hit");
                prop_assert!((f64::from(hit.surface.uv.x) - u).abs() < 1e-3);
                prop_assert!((f64::from(hit.surface.uv.y) - v).abs() < 1e-3);
                // t is 1 up to the rounding of d (relative 1e-7) and its conditioning.
                prop_assert!((hit.t - 1.0).abs() < 1e-3 / cos as f32, "t = {}", hit.t);
                let p = hit.surface.point.as_f64();
                let off = (p - corner.as_f64()).dot(n) / n.length();
                prop_assert!(off.abs() <= hit.surface.error.as_f64().length(), "{off}");
            } else if outside(u) || outside(v) {
                prop_assert!(hit.is_none(), "aimed outside at ({u}, {v}), hit {hit:?}");
            }
        }
    }
}
