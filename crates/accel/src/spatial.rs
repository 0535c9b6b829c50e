//! Pieces shared by the spatial subdivisions ([`crate::grid`], [`crate::octree`],
//! [`crate::kdtree`]): the list of hittable primitives with their bounds, the reference
//! budget, an inclusive slab test, and the rounding slack of traversal.
//!
//! # Why a slack
//! A spatial subdivision stores a primitive in every cell (node) its closed bounds overlap,
//! and traversal visits the cells along the ray in order of their entry `t`. Traversal never
//! rejects a hit for lying outside the current cell: every hit found shrinks the query's
//! `t_max`, and a cell is skipped only when it begins after the best hit so far. That alone
//! would be exact in real arithmetic. In `f32` both a cell's entry `t` (a plane crossing,
//! relative error about `1.5 eps`) and a triangle's hit `t` (an error of a few `eps` times the
//! distance from the origin to the triangle) are rounded, so every comparison of a hit `t`
//! with a cell boundary is made conservative by [`slack`]: `2^-16 |t|` plus `2^-16` times the
//! scene's diagonal over the ray's largest direction component. Visiting a cell too many
//! never changes the answer (the closest of all hits found is kept); it only costs a little
//! time, and only for hits within that slack of a cell boundary.

use crate::brute::is_hittable;
use crate::error::AccelError;
use crate::primitives::Primitives;
use crate::ray::PreparedRay;
use luxel_math::{Bounds3, Point3};

/// Relative slack of boundary comparisons in traversal (`2^-16`, about 128 `f32` ulps).
pub(crate) const SLACK_REL: f32 = 1.0 / 65536.0;

/// The hittable primitives of a set: their indices, their bounds (in the same order) and the
/// union of those bounds ([`Bounds3::EMPTY`] when there are none).
#[derive(Debug)]
pub(crate) struct Hittable {
    /// Original primitive indices of the hittable primitives.
    pub ids: Vec<u32>,
    /// `bounds[i]` bounds primitive `ids[i]`: finite and non-empty.
    pub bounds: Vec<Bounds3>,
    /// Union of `bounds`.
    pub scene: Bounds3,
}

impl Hittable {
    /// Collects the hittable primitives of `prims`.
    ///
    /// # Errors
    /// [`AccelError::TooManyPrimitives`] beyond `limit` hittable primitives (the largest count
    /// the structure can index).
    pub fn collect<P: Primitives + ?Sized>(prims: &P, limit: usize) -> Result<Self, AccelError> {
        let n = prims.len();
        let mut ids = Vec::new();
        let mut bounds = Vec::new();
        let mut scene = Bounds3::EMPTY;
        for i in 0..n {
            if is_hittable(prims, i) {
                let b = prims.bounds(i);
                // `is_hittable` says `b` is finite and non-empty. Normalise -0 to +0 so that
                // sorting by bit patterns (total order) agrees with numeric order.
                let b = Bounds3 {
                    min: b.min + luxel_math::Vector3::ZERO,
                    max: b.max + luxel_math::Vector3::ZERO,
                };
                ids.push(u32::try_from(i).map_err(|_| AccelError::TooManyPrimitives { count: n })?);
                bounds.push(b);
                scene = scene.union(b);
            }
        }
        if ids.len() > limit {
            return Err(AccelError::TooManyPrimitives { count: ids.len() });
        }
        Ok(Self { ids, bounds, scene })
    }

    /// The number of hittable primitives.
    pub fn len(&self) -> usize {
        self.ids.len()
    }
}

/// The reference budget `per_prim * n + extra`, at least `n` and at most `u32::MAX`
/// (references are indexed by `u32`; callers keep `n` below that).
pub(crate) fn reference_cap(n: usize, per_prim: usize, extra: usize) -> usize {
    let cap = per_prim.saturating_mul(n).saturating_add(extra);
    cap.max(n).min(u32::MAX as usize)
}

/// Checks that an integer option lies in `lo..=hi`.
pub(crate) fn check_range(
    option: &'static str,
    value: usize,
    lo: usize,
    hi: usize,
    expected: &'static str,
) -> Result<(), AccelError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(AccelError::InvalidOption {
            option,
            value: value.to_string(),
            expected,
        })
    }
}

/// Checks that a float option is finite and lies in `lo..=hi` (`lo < value` when
/// `lo_open`).
pub(crate) fn check_float(
    option: &'static str,
    value: f32,
    lo: f32,
    lo_open: bool,
    hi: f32,
    expected: &'static str,
) -> Result<(), AccelError> {
    let lo_ok = if lo_open { value > lo } else { value >= lo };
    if value.is_finite() && lo_ok && value <= hi {
        Ok(())
    } else {
        Err(AccelError::InvalidOption {
            option,
            value: value.to_string(),
            expected,
        })
    }
}

/// The length of the diagonal of a non-empty box, in `f32` (infinite if it overflows).
pub(crate) fn diagonal_length(b: Bounds3) -> f32 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.max.as_f64() - b.min.as_f64();
    d.length() as f32
}

/// A ray as traversal uses it: origin, inverse direction and the absolute part of the slack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TraversalRay {
    /// The origin.
    pub o: [f32; 3],
    /// `1 / dir` per axis; infinite on axes the ray is parallel to.
    pub inv: [f32; 3],
    /// `SLACK_REL * scene diagonal / max |dir|`.
    pub slack_abs: f32,
}

impl TraversalRay {
    /// The traversal data of `ray` in a scene whose bounds have diagonal length `diag`.
    #[inline]
    pub fn new(ray: &PreparedRay, diag: f32) -> Self {
        let o = ray.ray().origin;
        let inv = ray.inv_dir();
        // A prepared ray has max |dir| >= f32::MIN_POSITIVE, so this is finite.
        let dmax = ray.ray().dir.abs().max_component();
        Self {
            o: [o.x, o.y, o.z],
            inv: [inv.x, inv.y, inv.z],
            slack_abs: SLACK_REL * (diag / dmax),
        }
    }

    /// The slack of a comparison with `t`: `SLACK_REL |t| + slack_abs`.
    #[inline]
    pub fn slack(&self, t: f32) -> f32 {
        SLACK_REL * t.abs() + self.slack_abs
    }

    /// The inclusive slab test of the closed box `[lo, hi]` clipped to `[t0, t1]`: the
    /// interval `(enter, exit)` of the ray inside the box, or `None` when it misses by more
    /// than the slack. Unlike [`Bounds3::intersect_ray`] a box of zero thickness is hit, and
    /// the interval may be empty by up to the slack (`enter > exit`).
    #[inline]
    pub fn clip_box(&self, lo: Point3, hi: Point3, t0: f32, t1: f32) -> Option<(f32, f32)> {
        let mut enter = t0;
        let mut exit = t1;
        for axis in 0..3 {
            let (l, h) = (lo[axis], hi[axis]);
            let (o, inv) = (self.o[axis], self.inv[axis]);
            if inv.is_infinite() {
                if !(l <= o && o <= h) {
                    return None;
                }
                continue;
            }
            let (near, far) = if inv > 0.0 { (l, h) } else { (h, l) };
            // Finite bounds and origin, finite nonzero inv: never NaN (at worst infinite).
            enter = enter.max((near - o) * inv);
            exit = exit.min((far - o) * inv);
        }
        (enter <= exit + self.slack(exit)).then_some((enter, exit))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::Ray;
    use luxel_math::Vector3;

    fn tray(o: [f32; 3], d: [f32; 3]) -> TraversalRay {
        let r = PreparedRay::new(Ray::new(Point3::from_array(o), Vector3::from_array(d)))
            .expect("valid ray");
        TraversalRay::new(&r, 1.0)
    }

    #[test]
    fn flat_boxes_are_hit_and_parallel_rays_in_a_face_count() {
        let lo = Point3::new(0.0, 0.0, 0.0);
        let hi = Point3::new(1.0, 1.0, 0.0);
        // Crossing the flat box: entry equals exit.
        let r = tray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]);
        let (a, b) = r.clip_box(lo, hi, 0.0, f32::INFINITY).expect("hits");
        assert_eq!((a, b), (1.0, 1.0));
        // Gliding in the plane of the flat box.
        let r = tray([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0]);
        let (a, b) = r.clip_box(lo, hi, 0.0, f32::INFINITY).expect("hits");
        assert_eq!((a, b), (1.0, 2.0));
        // Parallel and off the plane: misses.
        let r = tray([-1.0, 0.5, 0.001], [1.0, 0.0, 0.0]);
        assert!(r.clip_box(lo, hi, 0.0, f32::INFINITY).is_none());
        // Behind the interval: misses.
        let r = tray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]);
        assert!(r.clip_box(lo, hi, 0.0, 0.5).is_none());
    }

    #[test]
    fn reference_cap_is_at_least_n_and_fits_u32() {
        assert_eq!(reference_cap(10, 2, 5), 25);
        assert_eq!(reference_cap(10, 0, 0), 10);
        assert_eq!(reference_cap(1 << 30, 64, 1), u32::MAX as usize);
    }
}
