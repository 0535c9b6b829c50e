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
/// never hit, nor does a hit whose `t` overflows `f32` (a direction tiny against the
/// distance). The triangle is two-sided.
///
/// When `t_min >= 0`, a hit is also rejected if its `t` does not exceed the bound on its own
/// rounding error, as pbrt-v4 does (section 6.8.7): such a hit may lie at or behind the
/// origin, and it is what a ray spawned off this triangle would otherwise see again (for a
/// long or thin triangle the error of `t` can exceed the offset of the spawned origin). In
/// particular a hit at exactly `t = 0` (an origin on the triangle) never counts then.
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
    // Zero: degenerate or edge-on. NaN: a non-finite vertex. Infinite: an edge function
    // overflowed (coordinates near f32::MAX), which would make t = t_scaled / det
    // meaningless (a spurious t = 0 was found by fuzzing).
    if det == 0.0 || !det.is_finite() {
        return None;
    }

    // The hit's z in sheared space is the barycentric blend of the scaled vertex depths.
    let (azs, bzs, czs) = (sz * az, sz * bz, sz * cz);
    let t_scaled = e0 * azs + e1 * bzs + e2 * czs;
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    if !(t >= t_min && t <= t_max && t.is_finite()) {
        return None;
    }
    if t_min >= 0.0
        && t <= t_error_bound(
            [ax, bx, cx],
            [ay, by, cy],
            [az, bz, cz],
            [azs, bzs, czs],
            [e0, e1, e2],
            inv_det,
        )
    {
        // The rounding error of t could put this hit at or behind the origin: a ray spawned
        // off this very triangle would see it again (pbrt-v4, section 6.8.7).
        return None;
    }
    Some(TriangleHit {
        t,
        b0: e0 * inv_det,
        b1: e1 * inv_det,
        b2: e2 * inv_det,
    })
}

/// A bound on the rounding error of the `t` computed by [`intersect_triangle`], from bounds
/// on the errors of each stage (Pharr, Jakob and Humphreys, *Physically Based Rendering*,
/// 4th ed., section 6.8.7, "Avoiding Intersections Behind Ray Origins"), with `gamma(n)`
/// Higham's bound for `n` roundings:
///
/// - translated and sheared `x` (and `y`): `x' = (p - o)[kx] + s_x (p - o)[kz]` with
///   `|s_x| <= 1`, five roundings on terms no larger than `|x'| + 2 |z|`: error
///   `dx = gamma(5) (max |x'| + 2 max |z|)`;
/// - scaled depth `z_s = s_z (p - o)[kz]`: `dz = gamma(3) max |z_s|`;
/// - edge functions `e = x_a y_b - y_a x_b`: `de = 2 (gamma(2) max|x'| max|y'| + dy max|x'| +
///   dx max|y'|)`;
/// - `t_scaled = sum e_i z_s,i`: `3 (gamma(3) max|e| max|z_s| + de max|z_s| + dz max|e|)`,
///   divided by `|det|`.
#[inline]
fn t_error_bound(
    x: [f32; 3],
    y: [f32; 3],
    z: [f32; 3],
    zs: [f32; 3],
    e: [f32; 3],
    inv_det: f32,
) -> f32 {
    let max_abs = |v: [f32; 3]| v[0].abs().max(v[1].abs()).max(v[2].abs());
    let (max_x, max_y, max_z, max_zs, max_e) =
        (max_abs(x), max_abs(y), max_abs(z), max_abs(zs), max_abs(e));
    let delta_x = gamma(5) * (max_x + 2.0 * max_z);
    let delta_y = gamma(5) * (max_y + 2.0 * max_z);
    let delta_z = gamma(3) * max_zs;
    let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    3.0 * (gamma(3) * max_e * max_zs + delta_e * max_zs + delta_z * max_e) * inv_det.abs()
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
    if !(t >= t_min && t <= t_max && t.is_finite()) {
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
    // Component by component (no indexing), the same operations in the same order.
    let (x0, x1, x2) = (b0 * p0.x, b1 * p1.x, b2 * p2.x);
    let (y0, y1, y2) = (b0 * p0.y, b1 * p1.y, b2 * p2.y);
    let (z0, z1, z2) = (b0 * p0.z, b1 * p1.z, b2 * p2.z);
    let point = Point3::new(x0 + x1 + x2, y0 + y1 + y2, z0 + z1 + z2);
    let g = gamma(7);
    let error = Vector3::new(
        g * (x0.abs() + x1.abs() + x2.abs()),
        g * (y0.abs() + y1.abs() + y2.abs()),
        g * (z0.abs() + z1.abs() + z2.abs()),
    );
    // The error bound is finite exactly when every term is, and then so is the point.
    if !error.is_finite() {
        return None;
    }
    Some(SurfaceHit {
        point,
        error,
        normal: Normal3::new(n.x, n.y, n.z),
        uv: Point2::new(b1, b2),
    })
}

/// The coverage half of [`intersect_triangle`] on four triangles at once, as a filter: bit
/// `i` is set unless lane `i` surely misses. `v[vertex][axis][lane]` holds the corners.
///
/// The three edge functions are computed with the same `f32` operations in the same order
/// as the scalar test, so each lane's values are bit-identical to it; a lane is rejected
/// only where the scalar test rejects it too (mixed signs and no exact zero, which the
/// scalar test would re-evaluate in `f64`). Running the scalar test on the lanes that remain
/// therefore gives exactly the scalar results, and the same watertightness.
#[cfg(target_arch = "x86_64")]
#[inline]
#[must_use]
pub(crate) fn coverage_candidates(ray: &PreparedRay, v: &[[[f32; 4]; 3]; 3]) -> u32 {
    use std::arch::x86_64::*;
    let [kx, ky, kz] = ray.k;
    let [sx, sy, _] = ray.shear;
    let o = ray.ray().origin;
    // SAFETY: SSE and SSE2 are part of the x86-64 baseline; every load reads the four
    // initialized `f32`s of a `[f32; 4]`, unaligned (no alignment requirement).
    unsafe {
        let (ox, oy, oz) = (_mm_set1_ps(o[kx]), _mm_set1_ps(o[ky]), _mm_set1_ps(o[kz]));
        let (sx, sy) = (_mm_set1_ps(sx), _mm_set1_ps(sy));
        let sheared = |k: usize| {
            // Translate (a = p - o), then shear (ax = a[kx] + sx * a[kz]), as the scalar test.
            let z = _mm_sub_ps(_mm_loadu_ps(v[k][kz].as_ptr()), oz);
            let x = _mm_sub_ps(_mm_loadu_ps(v[k][kx].as_ptr()), ox);
            let y = _mm_sub_ps(_mm_loadu_ps(v[k][ky].as_ptr()), oy);
            (
                _mm_add_ps(x, _mm_mul_ps(sx, z)),
                _mm_add_ps(y, _mm_mul_ps(sy, z)),
            )
        };
        let (ax, ay) = sheared(0);
        let (bx, by) = sheared(1);
        let (cx, cy) = sheared(2);
        let e0 = _mm_sub_ps(_mm_mul_ps(bx, cy), _mm_mul_ps(by, cx));
        let e1 = _mm_sub_ps(_mm_mul_ps(cx, ay), _mm_mul_ps(cy, ax));
        let e2 = _mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx));
        let zero = _mm_setzero_ps();
        let any_neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(e0, zero), _mm_cmplt_ps(e1, zero)),
            _mm_cmplt_ps(e2, zero),
        );
        let any_pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(e0, zero), _mm_cmpgt_ps(e1, zero)),
            _mm_cmpgt_ps(e2, zero),
        );
        let any_zero = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(e0, zero), _mm_cmpeq_ps(e1, zero)),
            _mm_cmpeq_ps(e2, zero),
        );
        let rejected = _mm_andnot_ps(any_zero, _mm_and_ps(any_neg, any_pos));
        !(_mm_movemask_ps(rejected) as u32) & 0xf
    }
}

/// Up to four triangles as structure-of-arrays, `v[vertex][axis][lane]` (unused lanes 0):
/// the layout of [`coverage_candidates`] and [`intersect_triangles4`].
#[must_use]
pub(crate) fn pack_soa(tris: &[[Point3; 3]]) -> [[[f32; 4]; 3]; 3] {
    let mut v = [[[0.0; 4]; 3]; 3];
    for (lane, tri) in tris.iter().take(4).enumerate() {
        for (k, p) in tri.iter().enumerate() {
            v[k][0][lane] = p.x;
            v[k][1][lane] = p.y;
            v[k][2][lane] = p.z;
        }
    }
    v
}

/// What [`intersect_triangles4`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Packet4 {
    /// No lane is hit.
    Miss,
    /// The closest lane hit (or with `any`, the first in lane order) and its hit.
    Hit(usize, TriangleHit),
    /// Some lane has an edge function that is exactly zero, which the scalar test decides in
    /// f64: run [`intersect_triangle`] on the lanes instead.
    Scalar,
}

/// The watertight test of [`intersect_triangle`] on the first `count` (at most 4) triangles
/// of `v` (`v[vertex][axis][lane]`) at once, with the same operations in the same order on
/// each lane, so that every lane's result is the scalar test's bit for bit.
///
/// Of the lanes hit within `[t_min, t_max]` it returns the one with the smallest `t`, the
/// highest such lane on a tie; with `any`, the lowest lane hit. This is what testing the
/// lanes in order with [`intersect_triangle`] gives when each hit shrinks `t_max` to its `t`
/// (a tie passes the inclusive test and replaces the earlier lane), and, with `any`, stops
/// at the first hit.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
#[must_use]
pub(crate) fn intersect_triangles4(
    ray: &PreparedRay,
    v: &[[[f32; 4]; 3]; 3],
    count: usize,
    t_min: f32,
    t_max: f32,
    any: bool,
) -> Packet4 {
    use std::arch::x86_64::*;
    let [kx, ky, kz] = ray.k;
    let [sx, sy, sz] = ray.shear;
    let o = ray.ray().origin;
    let lanes = (1u32 << count.min(4)) - 1;
    // SAFETY: SSE and SSE2 are part of the x86-64 baseline; every load reads the four
    // initialized `f32`s of a `[f32; 4]` and every store writes four into a `[f32; 4]`, both
    // unaligned (no alignment requirement).
    unsafe {
        let (ox, oy, oz) = (_mm_set1_ps(o[kx]), _mm_set1_ps(o[ky]), _mm_set1_ps(o[kz]));
        let (vsx, vsy) = (_mm_set1_ps(sx), _mm_set1_ps(sy));
        let sheared = |k: usize| {
            // a = p - o, then ax = a[kx] + sx * az and ay = a[ky] + sy * az.
            let z = _mm_sub_ps(_mm_loadu_ps(v[k][kz].as_ptr()), oz);
            let x = _mm_sub_ps(_mm_loadu_ps(v[k][kx].as_ptr()), ox);
            let y = _mm_sub_ps(_mm_loadu_ps(v[k][ky].as_ptr()), oy);
            (
                _mm_add_ps(x, _mm_mul_ps(vsx, z)),
                _mm_add_ps(y, _mm_mul_ps(vsy, z)),
                z,
            )
        };
        let (ax, ay, az) = sheared(0);
        let (bx, by, bz) = sheared(1);
        let (cx, cy, cz) = sheared(2);
        let e0 = _mm_sub_ps(_mm_mul_ps(bx, cy), _mm_mul_ps(by, cx));
        let e1 = _mm_sub_ps(_mm_mul_ps(cx, ay), _mm_mul_ps(cy, ax));
        let e2 = _mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx));
        let zero = _mm_setzero_ps();
        let any_zero = _mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(e0, zero), _mm_cmpeq_ps(e1, zero)),
            _mm_cmpeq_ps(e2, zero),
        );
        if _mm_movemask_ps(any_zero) as u32 & lanes != 0 {
            return Packet4::Scalar;
        }
        let any_neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(e0, zero), _mm_cmplt_ps(e1, zero)),
            _mm_cmplt_ps(e2, zero),
        );
        let any_pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(e0, zero), _mm_cmpgt_ps(e1, zero)),
            _mm_cmpgt_ps(e2, zero),
        );
        let mut ok = _mm_movemask_ps(_mm_and_ps(any_neg, any_pos)) as u32 ^ 0xf;
        ok &= lanes;
        if ok == 0 {
            return Packet4::Miss;
        }
        let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
        let abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fff_ffff));
        let abs = |x: __m128| _mm_and_ps(x, abs_mask);
        let inf = _mm_set1_ps(f32::INFINITY);
        // det != 0 and finite (false for NaN).
        let det_ok = _mm_and_ps(_mm_cmpneq_ps(det, zero), _mm_cmplt_ps(abs(det), inf));
        ok &= _mm_movemask_ps(det_ok) as u32;
        if ok == 0 {
            return Packet4::Miss;
        }
        let vsz = _mm_set1_ps(sz);
        let (azs, bzs, czs) = (
            _mm_mul_ps(vsz, az),
            _mm_mul_ps(vsz, bz),
            _mm_mul_ps(vsz, cz),
        );
        let t_scaled = _mm_add_ps(
            _mm_add_ps(_mm_mul_ps(e0, azs), _mm_mul_ps(e1, bzs)),
            _mm_mul_ps(e2, czs),
        );
        let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
        let t = _mm_mul_ps(t_scaled, inv_det);
        let in_range = _mm_and_ps(
            _mm_and_ps(
                _mm_cmpge_ps(t, _mm_set1_ps(t_min)),
                _mm_cmple_ps(t, _mm_set1_ps(t_max)),
            ),
            _mm_cmplt_ps(abs(t), inf),
        );
        ok &= _mm_movemask_ps(in_range) as u32;
        if ok == 0 {
            return Packet4::Miss;
        }
        if t_min >= 0.0 {
            // `t_error_bound`, lane by lane, in the same order.
            let max3 =
                |a: __m128, b: __m128, c: __m128| _mm_max_ps(_mm_max_ps(abs(a), abs(b)), abs(c));
            let (max_x, max_y, max_z) = (max3(ax, bx, cx), max3(ay, by, cy), max3(az, bz, cz));
            let (max_zs, max_e) = (max3(azs, bzs, czs), max3(e0, e1, e2));
            let g = |n: u32| _mm_set1_ps(gamma(n));
            let two = _mm_set1_ps(2.0);
            let delta_x = _mm_mul_ps(g(5), _mm_add_ps(max_x, _mm_mul_ps(two, max_z)));
            let delta_y = _mm_mul_ps(g(5), _mm_add_ps(max_y, _mm_mul_ps(two, max_z)));
            let delta_z = _mm_mul_ps(g(3), max_zs);
            let delta_e = _mm_mul_ps(
                two,
                _mm_add_ps(
                    _mm_add_ps(
                        _mm_mul_ps(_mm_mul_ps(g(2), max_x), max_y),
                        _mm_mul_ps(delta_y, max_x),
                    ),
                    _mm_mul_ps(delta_x, max_y),
                ),
            );
            let sum = _mm_add_ps(
                _mm_add_ps(
                    _mm_mul_ps(_mm_mul_ps(g(3), max_e), max_zs),
                    _mm_mul_ps(delta_e, max_zs),
                ),
                _mm_mul_ps(delta_z, max_e),
            );
            let bound = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(3.0), sum), abs(inv_det));
            ok &= _mm_movemask_ps(_mm_cmpgt_ps(t, bound)) as u32;
            if ok == 0 {
                return Packet4::Miss;
            }
        }
        let mut ts = [0f32; 4];
        _mm_storeu_ps(ts.as_mut_ptr(), t);
        let lane = if any {
            ok.trailing_zeros() as usize
        } else {
            // The smallest t; the highest lane among equal ones.
            let mut best = ok.trailing_zeros() as usize;
            let mut rest = ok & (ok - 1);
            while rest != 0 {
                let l = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if ts[l] <= ts[best] {
                    best = l;
                }
            }
            best
        };
        let mut inv = [0f32; 4];
        _mm_storeu_ps(inv.as_mut_ptr(), inv_det);
        let mut es = [[0f32; 4]; 3];
        _mm_storeu_ps(es[0].as_mut_ptr(), e0);
        _mm_storeu_ps(es[1].as_mut_ptr(), e1);
        _mm_storeu_ps(es[2].as_mut_ptr(), e2);
        let inv_det = inv[lane];
        Packet4::Hit(
            lane,
            TriangleHit {
                t: ts[lane],
                b0: es[0][lane] * inv_det,
                b1: es[1][lane] * inv_det,
                b2: es[2][lane] * inv_det,
            },
        )
    }
}

/// Without SSE every lane is a candidate: the scalar test decides.
#[cfg(not(target_arch = "x86_64"))]
#[inline]
#[must_use]
pub(crate) fn coverage_candidates(_ray: &PreparedRay, _v: &[[[f32; 4]; 3]; 3]) -> u32 {
    0xf
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::float::{next_float_down, next_float_up};
    use luxel_math::{Point3d, Rng};

    const INF: f32 = f32::INFINITY;

    fn p(x: f32, y: f32, z: f32) -> Point3 {
        Point3::new(x, y, z)
    }

    fn prepared(o: Point3, d: Vector3) -> PreparedRay {
        PreparedRay::new(Ray::new(o, d)).expect("valid ray")
    }

    /// Both tests on one ray and triangle.
    fn both(
        o: Point3,
        d: Vector3,
        tri: [Point3; 3],
        t_min: f32,
        t_max: f32,
    ) -> [Option<TriangleHit>; 2] {
        let [a, b, c] = tri;
        let wt = PreparedRay::new(Ray::new(o, d))
            .and_then(|r| intersect_triangle(&r, a, b, c, t_min, t_max));
        let mt = intersect_triangle_moller_trumbore(&Ray::new(o, d), a, b, c, t_min, t_max);
        [wt, mt]
    }

    #[test]
    fn a_known_hit() {
        let tri = [p(0.0, 0.0, 0.0), p(2.0, 0.0, 0.0), p(0.0, 4.0, 0.0)];
        // (0.5, 1, 0) = 0.5 p0 + 0.25 p1 + 0.25 p2, reached from z = 3 along -z at t = 3.
        for hit in both(
            p(0.5, 1.0, 3.0),
            Vector3::new(0.0, 0.0, -1.0),
            tri,
            0.0,
            INF,
        ) {
            let hit = hit.unwrap();
            assert_eq!(hit.t, 3.0);
            assert!((hit.b0 - 0.5).abs() < 1e-7 && (hit.b1 - 0.25).abs() < 1e-7);
            assert!((hit.b2 - 0.25).abs() < 1e-7);
        }
        let s = triangle_surface(tri[0], tri[1], tri[2], [0.5, 0.25, 0.25]).unwrap();
        assert_eq!(s.point, p(0.5, 1.0, 0.0));
        assert_eq!(s.normal, Normal3::new(0.0, 0.0, 1.0));
        assert_eq!(s.uv, Point2::new(0.25, 0.25));
    }

    #[test]
    fn interval_bounds_are_inclusive() {
        let tri = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
        let (o, d) = (p(0.25, 0.25, 1.0), Vector3::new(0.0, 0.0, -1.0));
        // The hit is at t = 1 exactly, in both tests.
        for (t_min, t_max, want) in [
            (0.0, 1.0, true),
            (1.0, 1.0, true),
            (1.0, INF, true),
            (0.0, next_float_down(1.0), false),
            (next_float_up(1.0), INF, false),
            (1.0, 0.0, false),
            (f32::NAN, INF, false),
            (0.0, f32::NAN, false),
        ] {
            for (name, hit) in ["watertight", "moller-trumbore"]
                .into_iter()
                .zip(both(o, d, tri, t_min, t_max))
            {
                assert_eq!(hit.is_some(), want, "{name}: [{t_min}, {t_max}]");
                if let Some(h) = hit {
                    assert_eq!(h.t, 1.0);
                }
            }
        }
    }

    #[test]
    fn degenerate_nan_and_parallel_give_none() {
        let d = Vector3::new(0.0, 0.0, -1.0);
        let o = p(0.25, 0.25, 1.0);
        let nan = f32::NAN;
        let cases = [
            // Collinear, repeated vertices, a single point.
            [p(0.0, 0.0, 0.0), p(1.0, 1.0, 0.0), p(2.0, 2.0, 0.0)],
            [p(0.0, 0.0, 0.0), p(0.0, 0.0, 0.0), p(0.0, 1.0, 0.0)],
            [p(0.25, 0.25, 0.0); 3],
            // NaN and infinite vertices.
            [p(nan, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)],
            [p(0.0, 0.0, 0.0), p(1.0, nan, 0.0), p(0.0, 1.0, 0.0)],
            [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, INF)],
            [p(-INF, 0.0, 0.0), p(INF, 0.0, 0.0), p(0.0, 1.0, 0.0)],
            // Seen edge-on: the triangle contains the ray's direction.
            [p(0.25, 0.0, -1.0), p(0.25, 1.0, -1.0), p(0.25, 0.0, 2.0)],
        ];
        for (i, tri) in cases.iter().enumerate() {
            for hit in both(o, d, *tri, -INF, INF) {
                assert!(hit.is_none(), "{tri:?}: {hit:?}");
            }
            // No surface for the degenerate and non-finite ones; the edge-on one (the last)
            // is a proper triangle.
            let s = triangle_surface(tri[0], tri[1], tri[2], [0.2, 0.3, 0.5]);
            assert_eq!(s.is_some(), i == cases.len() - 1, "{tri:?}: {s:?}");
        }
        // Rays parallel to the plane z = 0: above it, and lying in it.
        let tri = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
        for o in [p(-1.0, 0.25, 0.5), p(-1.0, 0.25, 0.0)] {
            for hit in both(o, Vector3::X, tri, -INF, INF) {
                assert!(hit.is_none(), "{o:?}: {hit:?}");
            }
        }
        // Invalid rays never get prepared, and MT rejects them itself.
        assert!(PreparedRay::new(Ray::new(o, Vector3::ZERO)).is_none());
        assert!(intersect_triangle_moller_trumbore(
            &Ray::new(o, Vector3::ZERO),
            tri[0],
            tri[1],
            tri[2],
            -INF,
            INF
        )
        .is_none());
        let nan_dir = Vector3::new(nan, 0.0, -1.0);
        assert!(intersect_triangle_moller_trumbore(
            &Ray::new(o, nan_dir),
            tri[0],
            tri[1],
            tri[2],
            -INF,
            INF
        )
        .is_none());
        assert!(triangle_surface(cases[0][0], cases[0][1], cases[0][2], [0.2, 0.3, 0.5]).is_none());
    }

    /// Uniform in [-s, s).
    fn coord(rng: &mut Rng, s: f32) -> f32 {
        (rng.uniform_f32() * 2.0 - 1.0) * s
    }

    fn point(rng: &mut Rng, s: f32) -> Point3 {
        p(coord(rng, s), coord(rng, s), coord(rng, s))
    }

    #[test]
    fn watertight_and_moller_trumbore_agree_away_from_edges() {
        let mut rng = Rng::new(7, 0);
        let mut tested = 0;
        while tested < 20_000 {
            let tri = [
                point(&mut rng, 10.0),
                point(&mut rng, 10.0),
                point(&mut rng, 10.0),
            ];
            let [a, b, c] = tri.map(Point3::as_f64);
            let n = (b - a).cross(c - a);
            // Not a sliver: area at least 5% of the squared longest edge.
            let longest = (b - a).length().max((c - b).length()).max((a - c).length());
            if n.length() < 0.1 * longest * longest {
                continue;
            }
            // Barycentrics at least 0.02 from every edge.
            let (u, v) = (rng.uniform_f64(), rng.uniform_f64());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let bary = [1.0 - u - v, u, v];
            if bary.iter().any(|&x| x < 0.02) {
                continue;
            }
            let target = Point3d::new(
                bary[0] * a.x + bary[1] * b.x + bary[2] * c.x,
                bary[0] * a.y + bary[1] * b.y + bary[2] * c.y,
                bary[0] * a.z + bary[1] * b.z + bary[2] * c.z,
            );
            let o = point(&mut rng, 30.0);
            let d = target - o.as_f64();
            // Not grazing: |cos| >= 0.05, where t is well conditioned.
            if d.dot(n).abs() < 0.05 * d.length() * n.length() {
                continue;
            }
            tested += 1;
            let d = d.as_f32();
            let [wt, mt] = both(o, d, tri, 0.0, INF);
            let (wt, mt) = (
                wt.expect("watertight hit"),
                mt.expect("Möller–Trumbore hit"),
            );
            // Both agree with each other and with the analytic answer: t = 1 (d reaches the
            // target, up to d's rounding), barycentrics as aimed.
            assert!(
                (wt.t - mt.t).abs() <= 1e-5 * wt.t.abs(),
                "t {} vs {}",
                wt.t,
                mt.t
            );
            for (x, y, want) in [
                (wt.b0, mt.b0, bary[0]),
                (wt.b1, mt.b1, bary[1]),
                (wt.b2, mt.b2, bary[2]),
            ] {
                assert!((x - y).abs() <= 1e-4, "barycentric {x} vs {y}");
                assert!(
                    (f64::from(x) - want).abs() <= 1e-4,
                    "barycentric {x} vs exact {want}"
                );
            }
            assert!((f64::from(wt.t) - 1.0).abs() <= 1e-4, "t = {}", wt.t);
            assert!((wt.b0 + wt.b1 + wt.b2 - 1.0).abs() <= 1e-5);
        }
    }

    /// A closed mesh: the octahedron with each face split into `k^2` triangles, vertices
    /// pushed onto the unit sphere. Vertices are shared by index, so neighbouring triangles
    /// see bit-identical edges.
    fn subdivided_octahedron(k: usize) -> (Vec<Point3>, Vec<[usize; 3]>) {
        let axes = [
            Vector3::X,
            Vector3::Y,
            Vector3::Z,
            -Vector3::X,
            -Vector3::Y,
            -Vector3::Z,
        ];
        let faces = [
            [0, 1, 2],
            [1, 3, 2],
            [3, 4, 2],
            [4, 0, 2],
            [1, 0, 5],
            [3, 1, 5],
            [4, 3, 5],
            [0, 4, 5],
        ];
        let mut verts: Vec<Point3> = Vec::new();
        let mut index = std::collections::HashMap::new();
        let mut tris = Vec::new();
        for [ia, ib, ic] in faces {
            let (a, b, c) = (axes[ia], axes[ib], axes[ic]);
            // Grid point (i, j) of the face: a + i/k (b - a) + j/k (c - a), i + j <= k, made
            // canonical by its exact rational position so shared edges share vertices.
            let mut id = |i: usize, j: usize| -> usize {
                let kf = k as f32;
                let q = a * ((k - i - j) as f32 / kf) + b * (i as f32 / kf) + c * (j as f32 / kf);
                let key = q.to_array().map(|x| (x * kf * 1024.0).round() as i64);
                *index.entry(key).or_insert_with(|| {
                    let n = q.normalize();
                    verts.push(Point3::new(n.x, n.y, n.z));
                    verts.len() - 1
                })
            };
            for i in 0..k {
                for j in 0..k - i {
                    tris.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                    if i + j + 1 < k {
                        tris.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
                    }
                }
            }
        }
        (verts, tris)
    }

    #[test]
    #[allow(clippy::print_stderr)]
    fn no_ray_leaks_through_shared_edges_and_vertices() {
        let k = 3;
        let (verts, tris) = subdivided_octahedron(k);
        // Euler: V - E + F = 2 for the closed mesh, with E = 3F / 2.
        let f = tris.len();
        assert_eq!(f, 8 * k * k);
        assert_eq!(verts.len() as i64 - (3 * f / 2) as i64 + f as i64, 2);
        let mut edges: Vec<(usize, usize)> = tris
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let mut rng = Rng::new(11, 0);
        let (mut rays, mut wt_leaks, mut mt_leaks) = (0_u32, 0_u32, 0_u32);
        while rays < 100_000 {
            // From the centre, or from a point near it, toward a vertex or a point on an edge
            // (rounded to f32: on the edge up to rounding, which is where leaks happen).
            let o = if rays % 2 == 0 {
                Point3::ORIGIN
            } else {
                point(&mut rng, 0.2)
            };
            let target = if rays % 5 == 0 {
                verts[(rng.next_u32() as usize) % verts.len()]
            } else {
                let (a, b) = edges[(rng.next_u32() as usize) % edges.len()];
                verts[a].lerp(verts[b], rng.uniform_f32())
            };
            let d = target - o;
            let Some(ray) = PreparedRay::new(Ray::new(o, d)) else {
                continue;
            };
            rays += 1;
            let wt_hit = tris.iter().any(|t| {
                intersect_triangle(&ray, verts[t[0]], verts[t[1]], verts[t[2]], 0.0, INF).is_some()
            });
            let mt_hit = tris.iter().any(|t| {
                intersect_triangle_moller_trumbore(
                    ray.ray(),
                    verts[t[0]],
                    verts[t[1]],
                    verts[t[2]],
                    0.0,
                    INF,
                )
                .is_some()
            });
            wt_leaks += u32::from(!wt_hit);
            mt_leaks += u32::from(!mt_hit);
        }
        eprintln!("closed mesh, {rays} rays at edges and vertices: watertight leaks {wt_leaks}, Möller–Trumbore leaks {mt_leaks}");
        assert_eq!(wt_leaks, 0);
        // Deterministic (fixed seed, IEEE arithmetic): about 4% of these rays slip through
        // Möller–Trumbore, which is what the watertight test is for.
        assert!(mt_leaks > 0);
    }

    #[test]
    #[allow(clippy::print_stderr)]
    fn no_ray_leaks_through_the_centre_of_a_fan() {
        // 17 triangles around a shared apex, on a non-planar cone, with irregular angles.
        let apex = p(0.1, -0.2, 0.3);
        let n = 17;
        let rim: Vec<Point3> = (0..n)
            .map(|i| {
                let phi =
                    std::f32::consts::TAU * (i as f32 + 0.3 * (i as f32 * 1.7).sin()) / n as f32;
                apex + Vector3::new(phi.cos(), phi.sin(), 0.2 * (3.0 * phi).cos())
            })
            .collect();
        let tris: Vec<[Point3; 3]> = (0..n).map(|i| [apex, rim[i], rim[(i + 1) % n]]).collect();
        let mut rng = Rng::new(12, 0);
        let (mut wt_leaks, mut mt_leaks) = (0, 0);
        let rays = 20_000;
        for i in 0..rays {
            // From above or below, at the apex or at a point on a spoke. Watertightness is
            // owed only where the triangles around the edge are all seen from the same side
            // (front or back): a ray through a silhouette edge may rightly touch nothing. The
            // fan's faces slope by less than 0.6, so near-vertical rays see no silhouette;
            // checked below.
            let side = if i % 2 == 0 { 10.0 } else { -10.0 };
            let o = apex + Vector3::new(coord(&mut rng, 0.5), coord(&mut rng, 0.5), side);
            let target = if i % 3 == 0 {
                apex
            } else {
                apex.lerp(rim[i % n], rng.uniform_f32())
            };
            let d = target - o;
            let facing = |t: &[Point3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).dot(d) > 0.0;
            assert!(
                tris.iter().all(|t| facing(t) == facing(&tris[0])),
                "silhouette"
            );
            let ray = prepared(o, d);
            let wt = tris
                .iter()
                .any(|t| intersect_triangle(&ray, t[0], t[1], t[2], 0.0, INF).is_some());
            let mt = tris.iter().any(|t| {
                intersect_triangle_moller_trumbore(ray.ray(), t[0], t[1], t[2], 0.0, INF).is_some()
            });
            wt_leaks += u32::from(!wt);
            mt_leaks += u32::from(!mt);
        }
        eprintln!("fan, {rays} rays at the apex and spokes: watertight leaks {wt_leaks}, Möller–Trumbore leaks {mt_leaks}");
        assert_eq!(wt_leaks, 0);
    }

    #[test]
    fn the_four_lane_filter_never_rejects_a_hit() {
        use luxel_math::Rng;
        let mut rng = Rng::for_sample(11, 0, 0);
        let mut r = |s: f32| (rng.uniform_f32() - 0.5) * s;
        let (mut hits, mut rejected) = (0, 0);
        for case in 0..20_000 {
            let c = Point3::new(r(2.0), r(2.0), r(2.0));
            let s = if case % 3 == 0 { 1.0 } else { 0.2 };
            let mut tris: Vec<[Point3; 3]> = (0..4)
                .map(|_| [0, 1, 2].map(|_| c + Vector3::new(r(s), r(s), r(s))))
                .collect();
            // Half the time lanes 0 and 1 share an edge, and the ray aims at its middle.
            let target = if case % 2 == 0 {
                tris[1][0] = tris[0][0];
                tris[1][1] = tris[0][1];
                tris[0][0].lerp(tris[0][1], 0.5)
            } else {
                c
            };
            let v = pack_soa(&tris);
            let o = Point3::new(r(6.0), r(6.0), r(6.0));
            let ray = PreparedRay::new(Ray::new(o, target - o)).unwrap();
            let mask = coverage_candidates(&ray, &v);
            for (lane, t) in tris.iter().enumerate() {
                if intersect_triangle(&ray, t[0], t[1], t[2], 0.0, f32::INFINITY).is_some() {
                    hits += 1;
                    assert!(mask & (1 << lane) != 0, "case {case}: lane {lane} filtered");
                } else if mask & (1 << lane) == 0 {
                    rejected += 1;
                }
            }
        }
        // And it does its job: most misses are rejected.
        assert!(
            hits > 5000 && rejected > 30_000,
            "{hits} hits, {rejected} rejected"
        );
    }

    /// The scalar test on the lanes in order, each hit shrinking `t_max`: what
    /// `intersect_triangles4` must reproduce.
    fn lanes_in_order(
        ray: &PreparedRay,
        tris: &[[Point3; 3]],
        t_min: f32,
        mut t_max: f32,
        any: bool,
    ) -> Option<(usize, TriangleHit)> {
        let mut best = None;
        for (lane, t) in tris.iter().enumerate() {
            if let Some(h) = intersect_triangle(ray, t[0], t[1], t[2], t_min, t_max) {
                t_max = h.t;
                best = Some((lane, h));
                if any {
                    break;
                }
            }
        }
        best
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lanes_at_once_are_the_scalar_test_bit_for_bit() {
        let mut rng = Rng::for_sample(12, 0, 0);
        let mut r = |s: f32| (rng.uniform_f32() - 0.5) * s;
        let (mut hits, mut scalar) = (0, 0);
        for case in 0..40_000 {
            let c = Point3::new(r(2.0), r(2.0), r(2.0));
            let s = [1.0, 0.2, 1e-3][case % 3];
            let mut tris: Vec<[Point3; 3]> = (0..4)
                .map(|_| [0, 1, 2].map(|_| c + Vector3::new(r(s), r(s), r(s))))
                .collect();
            match case % 5 {
                // Lanes 0 and 1 share an edge; aim at its middle.
                0 => {
                    tris[1][0] = tris[0][0];
                    tris[1][1] = tris[0][1];
                }
                // Two identical lanes: a tie.
                1 => tris[2] = tris[1],
                // A degenerate lane.
                2 => tris[3][2] = tris[3][0],
                _ => {}
            }
            let target = if case % 5 == 0 {
                tris[0][0].lerp(tris[0][1], 0.5)
            } else {
                c
            };
            let v = pack_soa(&tris);
            let o = Point3::new(r(6.0), r(6.0), r(6.0));
            let ray = PreparedRay::new(Ray::new(o, target - o)).unwrap();
            let count = 1 + case % 4;
            let (t_min, t_max) = match case % 7 {
                0 => (-1.0, f32::INFINITY),
                1 => (0.5, 1.0),
                _ => (0.0, f32::INFINITY),
            };
            for any in [false, true] {
                let want = lanes_in_order(&ray, &tris[..count], t_min, t_max, any);
                match intersect_triangles4(&ray, &v, count, t_min, t_max, any) {
                    Packet4::Scalar => scalar += 1,
                    Packet4::Miss => assert_eq!(want, None, "case {case}"),
                    Packet4::Hit(lane, h) => {
                        hits += 1;
                        let (wl, wh) = want.unwrap_or_else(|| panic!("case {case}: spurious"));
                        assert_eq!(lane, wl, "case {case}");
                        assert_eq!(h.t.to_bits(), wh.t.to_bits(), "case {case}");
                        assert_eq!(h.b0.to_bits(), wh.b0.to_bits(), "case {case}");
                        assert_eq!(h.b1.to_bits(), wh.b1.to_bits(), "case {case}");
                        assert_eq!(h.b2.to_bits(), wh.b2.to_bits(), "case {case}");
                    }
                }
            }
        }
        assert!(hits > 10_000 && scalar > 0, "{hits} hits, {scalar} scalar");
    }

    #[test]
    fn overflowing_edge_functions_are_no_hit() {
        // Found by the accel fuzzer: a vertex near -f32::MAX made one edge function infinite,
        // so t = t_scaled / det came out as -0 for a triangle nowhere near the origin.
        let o = Point3::new(-2.0, -2.0, -2.0);
        let ray = PreparedRay::new(Ray::new(o, Vector3::new(-2.0, -2.0, -2.0))).unwrap();
        let p0 = Point3::new(4e6, 4e6, -1.767_873_2e38);
        let p1 = Point3::new(0.0, -1.75, 4e6);
        let p2 = Point3::new(-2.0, -1.5, -1.25);
        assert_eq!(
            intersect_triangle(&ray, p0, p1, p2, 0.0, f32::INFINITY),
            None
        );
    }
}
