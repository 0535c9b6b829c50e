//! Ray–box intersection: the box as a shape ([`intersect_box`]: where the ray enters or
//! leaves, through which face) and as a culling volume ([`box_overlaps_interval`]).
//!
//! Both are slab tests (Kay and Kajiya, *Ray Tracing Complex Scenes*, SIGGRAPH 1986): per
//! axis the ray is between the planes `min[i]` and `max[i]` for `t` in
//! `[(near - o) / d, (far - o) / d]`, and in the box where all three intervals overlap. They
//! differ in what counts as overlapping:
//!
//! - [`intersect_box`] is built on luxel-math's [`Bounds3::intersect_ray_inv`], which is
//!   **strict**: `t_enter < t_exit`. A ray that only touches an edge or a corner misses, and
//!   so does any ray crossing a *flat* box (zero thickness along an axis the ray is not
//!   parallel to), whose entry equals its exit. That is right for a solid box: a box of zero
//!   volume is not a solid.
//! - [`box_overlaps_interval`] is **inclusive** (`t_enter <= t_exit`) and **conservative**:
//!   as in pbrt-v4 (section 6.8.2, *Conservative Ray–Bounds Intersections*), each far
//!   distance is widened by `2 gamma(3)` relative, the largest rounding error of the two
//!   computed distances, so a ray that crosses the exact box is never culled by rounding.
//!   Flat boxes (the bounds of an axis-aligned triangle or rectangle) are reported whenever
//!   the ray crosses them within `[t_min, t_max]`, as accelerators need. It may report a ray
//!   that passes within a few ulps of the box.
//!
//! # Faces and surface coordinates
//! Face `2 a` is the plane `x[a] = min[a]` (outward normal `-e_a`), face `2 a + 1` the plane
//! `x[a] = max[a]` (normal `+e_a`), for the axis `a` in `0..3`. On the face of axis `a`,
//! `u` and `v` are the relative positions along the axes `(a + 1) % 3` and `(a + 2) % 3`, in
//! `[0, 1]` (`0` along an axis of zero width), as [`Bounds3::offset`] gives them.

use crate::float::gamma;
use crate::hit::SurfaceHit;
use crate::intersect::rounding::round_point;
use crate::ray::{PreparedRay, Ray};
use luxel_math::{Bounds3, Normal3, Point2, Point3d, Vector3d};

/// Where a ray meets a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxHit {
    /// Ray parameter.
    pub t: f32,
    /// The face crossed, in `0..6` (see the module documentation).
    pub face: usize,
    /// The surface there: the point on the face with its error bound, the face's outward
    /// normal, and the face coordinates.
    pub surface: SurfaceHit,
}

/// The entry (or, for an origin inside the box or an entry before `t_min`, the exit) of
/// `ray` into the solid box `bounds` with `t_min <= t <= t_max`, the face crossed and its
/// outward normal. Strict like [`Bounds3::intersect_ray`]: flat boxes and rays that only
/// touch an edge miss (see the module documentation). `None` for a miss, an invalid ray, an
/// empty or NaN box, or an empty or NaN interval; a face at infinity is never hit.
#[must_use]
pub fn intersect_box(ray: &Ray, bounds: Bounds3, t_min: f32, t_max: f32) -> Option<BoxHit> {
    intersect_box_prepared(&PreparedRay::new(*ray)?, bounds, t_min, t_max)
}

/// [`intersect_box`] for a [`PreparedRay`].
#[must_use]
pub fn intersect_box_prepared(
    ray: &PreparedRay,
    bounds: Bounds3,
    t_min: f32,
    t_max: f32,
) -> Option<BoxHit> {
    if !(t_min <= t_max) {
        return None;
    }
    let o = ray.ray().origin;
    let inv = ray.inv_dir();
    let (t_enter, t_exit) = bounds.intersect_ray_inv(o, inv, f32::INFINITY)?;
    let in_range = |t: f32| t.is_finite() && t >= t_min && t <= t_max;
    // Recompute the slab distances exactly as the slab test does (same operations, so the
    // same values) to find the axis that set the entry or the exit.
    let slab = |axis: usize| -> Option<(f32, f32, bool)> {
        let ia = inv[axis];
        if ia.is_infinite() {
            return None;
        }
        let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
        let (near, far) = if ia > 0.0 { (lo, hi) } else { (hi, lo) };
        Some(((near - o[axis]) * ia, (far - o[axis]) * ia, ia > 0.0))
    };
    let (t, face) = if in_range(t_enter) {
        // Entering through the near plane: the min plane when moving up the axis.
        let axis = (0..3).find(|&a| slab(a).is_some_and(|(t0, _, _)| t0 == t_enter))?;
        let up = slab(axis)?.2;
        (t_enter, 2 * axis + usize::from(!up))
    } else if in_range(t_exit) {
        let axis = (0..3).find(|&a| slab(a).is_some_and(|(_, t1, _)| t1 == t_exit))?;
        let up = slab(axis)?.2;
        (t_exit, 2 * axis + usize::from(up))
    } else {
        return None;
    };
    let q = ray.ray().origin.as_f64() + ray.ray().dir.as_f64() * f64::from(t);
    let surface = face_surface(bounds, face, q)?;
    Some(BoxHit { t, face, surface })
}

/// The surface of face `face` (`0..6`) of `bounds` at face coordinates `uv` (see the module
/// documentation; clamped to `[0, 1]`). `None` for a face out of range, an empty or
/// non-finite box, or non-finite `uv`.
#[must_use]
pub fn box_surface_at_uv(bounds: Bounds3, face: usize, uv: Point2) -> Option<SurfaceHit> {
    if face >= 6 || !(uv.x.is_finite() && uv.y.is_finite()) {
        return None;
    }
    let axis = face / 2;
    let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
    let (lo, hi) = (bounds.min.as_f64(), bounds.max.as_f64());
    let mut q = Point3d::ZERO;
    q[j] = lo[j] + (hi[j] - lo[j]) * f64::from(uv.x.clamp(0.0, 1.0));
    q[k] = lo[k] + (hi[k] - lo[k]) * f64::from(uv.y.clamp(0.0, 1.0));
    face_surface(bounds, face, q)
}

/// The surface of face `face` of `bounds` at the point of the face nearest `q`: `q` with its
/// face coordinate set to the face's plane and the others clamped into the box. That point
/// is on the closed face exactly in `f64`, so the only error is the final rounding to `f32`
/// (with the half-ulp floor of `round_point`, so that spawned rays start strictly off the
/// face even though the face coordinate is exact).
fn face_surface(bounds: Bounds3, face: usize, q: Point3d) -> Option<SurfaceHit> {
    let (lo, hi) = (bounds.min, bounds.max);
    if face >= 6 || bounds.is_empty() || !lo.is_finite() || !hi.is_finite() {
        return None;
    }
    let axis = face / 2;
    let max_side = face % 2 == 1;
    let mut p = q;
    let mut uv = [0.0_f32; 2];
    for (slot, a) in [(axis + 1) % 3, (axis + 2) % 3].into_iter().enumerate() {
        let (l, h) = (f64::from(lo[a]), f64::from(hi[a]));
        p[a] = p[a].clamp(l, h);
        if h > l {
            #[allow(clippy::cast_possible_truncation)]
            let rel = ((p[a] - l) / (h - l)) as f32;
            uv[slot] = rel;
        }
    }
    p[axis] = f64::from(if max_side { hi[axis] } else { lo[axis] });
    if !p.is_finite() {
        return None;
    }
    let (point, error) = round_point(p, Vector3d::ZERO)?;
    let mut n = Normal3::ZERO;
    n[axis] = if max_side { 1.0 } else { -1.0 };
    Some(SurfaceHit {
        point,
        error,
        normal: n,
        uv: Point2::new(uv[0], uv[1]),
    })
}

/// Whether `ray` passes through the closed box `bounds` for some `t` in `[t_min, t_max]`:
/// the inclusive, conservative slab test of accelerator traversal (see the module
/// documentation). Unlike [`Bounds3::intersect_ray`] it reports flat boxes the ray crosses,
/// and rays touching an edge or a corner. `false` for an empty or NaN box and for an empty
/// or NaN interval.
#[must_use]
pub fn box_overlaps_interval(bounds: Bounds3, ray: &PreparedRay, t_min: f32, t_max: f32) -> bool {
    if !(t_min <= t_max) {
        return false;
    }
    let o = ray.ray().origin;
    let inv = ray.inv_dir();
    // pbrt-v4 section 6.8.2: a far distance computed as (far - o) * (1 / d) is within gamma(3)
    // of the exact one, and so is a near distance; widening the far one by 2 gamma(3)
    // keeps every exact overlap.
    let g = 2.0 * gamma(3);
    let mut t0 = t_min;
    let mut t1 = t_max;
    for axis in 0..3 {
        let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
        if !(lo <= hi) {
            return false;
        }
        let (oa, ia) = (o[axis], inv[axis]);
        if ia.is_infinite() {
            // Parallel to this slab: in it everywhere (faces included) or nowhere.
            if !(lo <= oa && oa <= hi) {
                return false;
            }
            continue;
        }
        let (near, far) = if ia > 0.0 { (lo, hi) } else { (hi, lo) };
        let t_near = (near - oa) * ia;
        let t_far = (far - oa) * ia;
        let t_far = t_far * if t_far > 0.0 { 1.0 + g } else { 1.0 - g };
        if t_near.is_nan() || t_far.is_nan() {
            return false;
        }
        t0 = t0.max(t_near);
        t1 = t1.min(t_far);
        if t0 > t1 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::{Point3, Vector3};
    use proptest::prelude::*;

    const INF: f32 = f32::INFINITY;

    fn prepared(o: [f32; 3], d: [f32; 3]) -> PreparedRay {
        PreparedRay::new(Ray::new(Point3::from_array(o), Vector3::from_array(d))).unwrap()
    }

    fn unit() -> Bounds3 {
        Bounds3::new(Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 2.0, 4.0))
    }

    #[test]
    fn entry_face_normal_and_uv() {
        let b = unit();
        // Along +x through (x, 0.5, 1): enter at x = 0 (face 0, normal -x) at t = 1.
        let r = Ray::new(Point3::new(-1.0, 0.5, 1.0), Vector3::X);
        let hit = intersect_box(&r, b, 0.0, INF).unwrap();
        assert_eq!((hit.t, hit.face), (1.0, 0));
        assert_eq!(hit.surface.normal, Normal3::new(-1.0, 0.0, 0.0));
        assert_eq!(hit.surface.point, Point3::new(0.0, 0.5, 1.0));
        // Face of axis x: u along y (0.5 / 2), v along z (1 / 4).
        assert_eq!(hit.surface.uv, Point2::new(0.25, 0.25));
        // Along -z from above: enter the max-z face (5) at t = 6 for a length-1/2 direction
        // reaching it after 3 units.
        let r = Ray::new(Point3::new(0.5, 1.0, 7.0), Vector3::new(0.0, 0.0, -0.5));
        let hit = intersect_box(&r, b, 0.0, INF).unwrap();
        assert_eq!((hit.t, hit.face), (6.0, 5));
        assert_eq!(hit.surface.normal, Normal3::new(0.0, 0.0, 1.0));
        // Face of axis z: u along x, v along y.
        assert_eq!(hit.surface.uv, Point2::new(0.5, 0.5));
        // An oblique entry through the y = 0 face.
        let r = Ray::new(Point3::new(0.5, -1.0, 1.0), Vector3::new(0.1, 1.0, 0.2));
        let hit = intersect_box(&r, b, 0.0, INF).unwrap();
        assert_eq!(hit.face, 2);
        assert!((hit.t - 1.0).abs() < 1e-6);
    }

    #[test]
    fn origin_inside_gets_the_exit() {
        let b = unit();
        let r = Ray::new(Point3::new(0.5, 1.0, 2.0), Vector3::new(0.0, 1.0, 0.0));
        let hit = intersect_box(&r, b, 0.0, INF).unwrap();
        assert_eq!((hit.t, hit.face), (1.0, 3));
        assert_eq!(hit.surface.normal, Normal3::new(0.0, 1.0, 0.0));
        let r = Ray::new(Point3::new(0.5, 1.0, 2.0), Vector3::new(0.0, 0.0, -1.0));
        let hit = intersect_box(&r, b, 0.0, INF).unwrap();
        assert_eq!((hit.t, hit.face), (2.0, 4));
        // t_min beyond the entry: also the exit.
        let r = Ray::new(Point3::new(-1.0, 0.5, 1.0), Vector3::X);
        let hit = intersect_box(&r, b, 1.5, INF).unwrap();
        assert_eq!((hit.t, hit.face), (2.0, 1));
        // Inclusive at t_max, none past it.
        assert_eq!(intersect_box(&r, b, 0.0, 1.0).map(|h| h.t), Some(1.0));
        assert!(intersect_box(&r, b, 0.0, 0.999).is_none());
        assert!(intersect_box(&r, b, 2.001, INF).is_none());
        assert!(intersect_box(&r, b, 1.0, 0.0).is_none());
        assert!(intersect_box(&r, b, f32::NAN, 1.0).is_none());
    }

    #[test]
    fn flat_boxes_strict_versus_inclusive() {
        // Zero thickness in x, at x = 0.5.
        let flat = Bounds3::new(Point3::new(0.5, 0.0, 0.0), Point3::new(0.5, 1.0, 1.0));
        let across = prepared([0.0, 0.5, 0.5], [1.0, 0.0, 0.0]);
        assert!(intersect_box(across.ray(), flat, 0.0, INF).is_none());
        assert!(box_overlaps_interval(flat, &across, 0.0, INF));
        // ...within the interval only: the crossing is at t = 0.5.
        assert!(box_overlaps_interval(flat, &across, 0.5, 0.5));
        assert!(!box_overlaps_interval(flat, &across, 0.0, 0.49));
        assert!(!box_overlaps_interval(flat, &across, 0.51, 1.0));
        // An oblique ray crossing the flat box, and one missing it in y.
        let oblique = prepared([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]);
        assert!(box_overlaps_interval(flat, &oblique, 0.0, INF));
        let miss = prepared([0.0, 0.6, 0.0], [1.0, 1.0, 1.0]);
        assert!(!box_overlaps_interval(flat, &miss, 0.0, INF));
        // A box flat in two axes (a segment) and a point box.
        let seg = Bounds3::new(Point3::new(0.5, 0.5, 0.0), Point3::new(0.5, 0.5, 1.0));
        assert!(box_overlaps_interval(seg, &across, 0.0, INF));
        let point = Bounds3::from_point(Point3::new(0.5, 0.5, 0.5));
        assert!(box_overlaps_interval(point, &across, 0.0, INF));
        assert!(box_overlaps_interval(point, &oblique, 0.0, INF));
        // Touching a corner: the strict test misses, the inclusive one does not.
        let b = Bounds3::new(Point3::new(1.0, 1.0, 1.0), Point3::new(2.0, 2.0, 2.0));
        let corner = prepared([0.0, 0.0, 0.0], [1.0, 1.0, -1.0]);
        let corner_ray = prepared([0.0, 0.0, 2.0], [1.0, 1.0, -1.0]);
        assert!(!box_overlaps_interval(b, &corner, 0.0, INF));
        assert!(intersect_box(corner_ray.ray(), b, 0.0, INF).is_none());
        assert!(box_overlaps_interval(b, &corner_ray, 0.0, INF));
    }

    #[test]
    fn invalid_boxes_and_intervals() {
        let r = prepared([-1.0, 0.5, 0.5], [1.0, 0.0, 0.0]);
        let nan = Bounds3 {
            min: Point3::new(f32::NAN, 0.0, 0.0),
            max: Point3::splat(1.0),
        };
        for b in [Bounds3::EMPTY, nan] {
            assert!(!box_overlaps_interval(b, &r, 0.0, INF));
            assert!(intersect_box(r.ray(), b, 0.0, INF).is_none());
        }
        let b = Bounds3::new(Point3::ORIGIN, Point3::splat(1.0));
        assert!(!box_overlaps_interval(b, &r, 2.0, 1.0));
        assert!(!box_overlaps_interval(b, &r, f32::NAN, 1.0));
        assert!(!box_overlaps_interval(b, &r, 0.0, f32::NAN));
        // An infinite box is overlapped but has no finite face to report from inside.
        let all = Bounds3::new(Point3::splat(-INF), Point3::splat(INF));
        assert!(box_overlaps_interval(all, &r, 0.0, INF));
        assert!(intersect_box(r.ray(), all, 0.0, INF).is_none());
        let bad = Ray::new(Point3::ORIGIN, Vector3::ZERO);
        assert!(intersect_box(&bad, b, 0.0, INF).is_none());
        assert!(box_surface_at_uv(b, 6, Point2::new(0.5, 0.5)).is_none());
    }

    #[test]
    fn face_uv_round_trip() {
        let b = Bounds3::new(Point3::new(-1.0, 2.0, 3.0), Point3::new(1.0, 5.0, 3.5));
        for face in 0..6 {
            let s = box_surface_at_uv(b, face, Point2::new(0.25, 0.75)).unwrap();
            let axis = face / 2;
            let plane = if face % 2 == 1 {
                b.max[axis]
            } else {
                b.min[axis]
            };
            assert_eq!(s.point[axis], plane);
            assert_eq!(s.uv, Point2::new(0.25, 0.75));
            assert_eq!(s.normal[axis], if face % 2 == 1 { 1.0 } else { -1.0 });
            // A ray from outside toward that point along the inward normal enters there.
            let o = s.point + s.normal.to_vector() * 2.0;
            let hit = intersect_box(&Ray::new(o, -s.normal.to_vector()), b, 0.0, INF).unwrap();
            assert_eq!(hit.face, face);
            assert!(hit.surface.point.distance(s.point) < 1e-6);
            assert!(s.error[axis] > 0.0);
        }
    }

    /// Exact (f64) clipping reference: the closed parametric interval inside the box.
    fn reference(b: Bounds3, o: Point3, d: Vector3) -> Option<(f64, f64)> {
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        for a in 0..3 {
            let (lo, hi, oa, da) = (
                f64::from(b.min[a]),
                f64::from(b.max[a]),
                f64::from(o[a]),
                f64::from(d[a]),
            );
            if da == 0.0 {
                if oa < lo || oa > hi {
                    return None;
                }
            } else {
                let (x, y) = ((lo - oa) / da, (hi - oa) / da);
                t0 = t0.max(x.min(y));
                t1 = t1.min(x.max(y));
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    fn coord() -> impl Strategy<Value = f32> {
        prop_oneof![4 => -10.0_f32..10.0, 1 => Just(0.0_f32), 1 => Just(1.0_f32)]
    }

    fn point() -> impl Strategy<Value = Point3> {
        (coord(), coord(), coord()).prop_map(|(x, y, z)| Point3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// Boxes (often flat: coordinates repeat) against the exact f64 reference: the
        /// inclusive test never misses an exact overlap of [t_min, t_max], and reports a
        /// non-overlap only within rounding of touching.
        #[test]
        fn overlap_agrees_with_exact_clipping(
            a in point(), b in point(), o in point(), d in point(),
            t_min in prop_oneof![Just(0.0_f32), -5.0_f32..5.0],
            len in prop_oneof![Just(f32::INFINITY), 0.0_f32..20.0],
        ) {
            let Some(ray) = PreparedRay::new(Ray::new(o, d.to_vector())) else {
                return Ok(());
            };
            let bx = Bounds3::new(a, b);
            let t_max = t_min + len;
            let got = box_overlaps_interval(bx, &ray, t_min, t_max);
            let exact = reference(bx, o, d.to_vector())
                .map(|(t0, t1)| (t0.max(f64::from(t_min)), t1.min(f64::from(t_max))));
            match exact {
                Some((t0, t1)) if t0 <= t1 => prop_assert!(got, "missed exact overlap [{t0}, {t1}]"),
                Some((t0, t1)) => {
                    // Disjoint: the gap must be within rounding for a report.
                    let tol = 1e-5 * (1.0 + t0.abs().min(1e6) + t1.abs().min(1e6));
                    prop_assert!(!got || t0 - t1 <= tol, "reported gap [{t0}, {t1}]");
                }
                None => {
                    // The line misses: a report needs a near-touch. Check by inflating.
                    if got {
                        let grown = bx.expand(1e-4 * (1.0 + bx.max.to_vector().abs().max_component()));
                        prop_assert!(reference(grown, o, d.to_vector()).is_some());
                    }
                }
            }
            // The strict test hits only where the inclusive one does, and its t is in range.
            if let Some(hit) = intersect_box_prepared(&ray, bx, t_min, t_max) {
                prop_assert!(got);
                prop_assert!(hit.t >= t_min && hit.t <= t_max);
                let p = hit.surface.point;
                prop_assert!(bx.expand(1e-4).contains(p), "{p:?} not on {bx:?}");
            }
        }
    }
}
