//! Ray–triangle intersection, in two forms.
//!
//! - [`intersect_triangle`]: the watertight test of Woop, Benthin and Wald, *Watertight
//!   Ray/Triangle Intersection*, JCGT 2(1), 2013, as pbrt-v4 implements it (section 6.5.3).
//!   The ray becomes the +z axis by a permutation and a shear; the 2D edge functions of the
//!   transformed vertices then decide coverage, with an exact `f64` re-evaluation of any edge
//!   function that comes out zero. A ray through a shared edge or vertex hits at least one
//!   of the triangles around it: nothing leaks between neighbours. The default everywhere.
//! - [`intersect_triangle_moller_trumbore`]: Möller and Trumbore, *Fast, Minimum Storage
//!   Ray/Triangle Intersection*, JGT 2(1), 1997, as the course derives it: solve
//!   `o + t d = (1 - b1 - b2) p0 + b1 p1 + b2 p2` by Cramer's rule. Fast and simple, but its
//!   per-triangle rounding lets rays slip through shared edges.

use crate::float::gamma;
use crate::hit::SurfaceHit;
use crate::ray::{PreparedRay, Ray};
use luxel_math::{Normal3, Point2, Point3, Vector3};

/// Where a ray meets a triangle: `t` and the barycentric weights `b0 + b1 + b2 = 1` of the
/// three vertices (the point is `b0 p0 + b1 p1 + b2 p2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Weight of `p0`.
    pub b0: f32,
    /// Weight of `p1` (Embree's `u`).
    pub b1: f32,
    /// Weight of `p2` (Embree's `v`).
    pub b2: f32,
}

/// The watertight ray–triangle test: the hit with `t_min <= t <= t_max`, or `None`.
///
/// Degenerate triangles (zero area, or seen edge-on) and triangles with a non-finite vertex
/// never hit. The triangle is two-sided.
#[inline]
#[must_use]
pub fn intersect_triangle(
    ray: &PreparedRay,
    p0: Point3,
    p1: Point3,
    p2: Point3,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    let [kx, ky, kz] = ray.k;
    let [sx, sy, sz] = ray.shear;
    let o = ray.ray().origin;

    // Translate the vertices so the ray starts at the origin, then permute the axes so the
    // ray's dominant axis is z.
    let a = p0 - o;
    let b = p1 - o;
    let c = p2 - o;
    let (az, bz, cz) = (a[kz], b[kz], c[kz]);
    // Shear x and y so the ray points along +z (z is scaled later, only if needed).
    let ax = a[kx] + sx * az;
    let ay = a[ky] + sy * az;
    let bx = b[kx] + sx * bz;
    let by = b[ky] + sy * bz;
    let cx = c[kx] + sx * cz;
    let cy = c[ky] + sy * cz;

    // Edge functions: twice the signed areas of the sub-triangles opposite each vertex, as
    // seen from the ray.
    let mut e0 = bx * cy - by * cx;
    let mut e1 = cx * ay - cy * ax;
    let mut e2 = ax * by - ay * bx;
    if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        // An exact zero may be a rounding artifact on a shared edge: decide it in f64, where
        // the products of f32 values are exact.
        let (ax, ay, bx, by, cx, cy) = (
            f64::from(ax),
            f64::from(ay),
            f64::from(bx),
            f64::from(by),
            f64::from(cx),
            f64::from(cy),
        );
        e0 = (bx * cy - by * cx) as f32;
        e1 = (cx * ay - cy * ax) as f32;
        e2 = (ax * by - ay * bx) as f32;
    }
    // Inside when all three edge functions share a sign (zeros count as either).
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    // Zero: degenerate or edge-on. NaN: a non-finite vertex.
    if det == 0.0 || det.is_nan() {
        return None;
    }

    // The hit's z in sheared space is the barycentric blend of the scaled vertex depths.
    let t_scaled = e0 * (sz * az) + e1 * (sz * bz) + e2 * (sz * cz);
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        b0: e0 * inv_det,
        b1: e1 * inv_det,
        b2: e2 * inv_det,
    })
}

/// The Möller–Trumbore ray–triangle test: the hit with `t_min <= t <= t_max`, or `None`.
///
/// Two-sided. A ray parallel to the triangle's plane (`det = 0`), a degenerate triangle or a
/// non-finite input never hits. Not watertight: prefer [`intersect_triangle`].
#[inline]
#[must_use]
pub fn intersect_triangle_moller_trumbore(
    ray: &Ray,
    p0: Point3,
    p1: Point3,
    p2: Point3,
    t_min: f32,
    t_max: f32,
) -> Option<TriangleHit> {
    // Solve [-d, e1, e2] (t, b1, b2)^T = o - p0 by Cramer's rule, with scalar triple products.
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let pvec = ray.dir.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = ray.origin - p0;
    let b1 = tvec.dot(pvec) * inv_det;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let b2 = ray.dir.dot(qvec) * inv_det;
    if !(b2 >= 0.0 && b1 + b2 <= 1.0) {
        return None;
    }
    let t = e2.dot(qvec) * inv_det;
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        b0: 1.0 - b1 - b2,
        b1,
        b2,
    })
}

/// The surface at barycentrics `(b0, b1, b2)` of a triangle: the point as the barycentric
/// blend (with its rounding-error bound `gamma(7) * sum |b_i p_i|`, pbrt-v4 section 6.8.5),
/// the unit geometric normal `(p1 - p0) x (p2 - p0)`, and `uv = (b1, b2)`. `None` for a
/// degenerate triangle (no normal).
#[must_use]
pub fn triangle_surface(p0: Point3, p1: Point3, p2: Point3, b: [f32; 3]) -> Option<SurfaceHit> {
    let n = (p1 - p0).cross(p2 - p0).try_normalize()?;
    let [b0, b1, b2] = b;
    let blend = |i: usize| b0 * p0[i] + b1 * p1[i] + b2 * p2[i];
    let point = Point3::new(blend(0), blend(1), blend(2));
    let abs_sum = |i: usize| (b0 * p0[i]).abs() + (b1 * p1[i]).abs() + (b2 * p2[i]).abs();
    let g = gamma(7);
    let error = Vector3::new(g * abs_sum(0), g * abs_sum(1), g * abs_sum(2));
    if !point.is_finite() || !error.is_finite() {
        return None;
    }
    Some(SurfaceHit {
        point,
        error,
        normal: Normal3::new(n.x, n.y, n.z),
        uv: Point2::new(b1, b2),
    })
}
