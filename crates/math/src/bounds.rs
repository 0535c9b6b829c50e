//! Axis-aligned bounding boxes: [`Bounds3`] (`f32`, for rendering) and [`Bounds3d`] (`f64`,
//! for geometry processing), with the ray-box slab test.
//!
//! A box is the closed set `min <= p <= max` (per component); its faces belong to it. The
//! empty box [`Bounds3::EMPTY`] has `min = +inf` and `max = -inf`, so that it is the identity
//! of [`Bounds3::union`].
//!
//! # The slab test
//! [`Bounds3::intersect_ray`] intersects the ray `o + t d` with the three slabs
//! `min[i] <= x[i] <= max[i]` (Kay and Kajiya, "Ray Tracing Complex Scenes", SIGGRAPH 1986;
//! the form of pbrt-v4's `Bounds3::IntersectP`). Per axis the ray is inside the slab for `t`
//! between `t0 = (min - o) / d` and `t1 = (max - o) / d`, ordered so that `t0 <= t1`;
//! `t_enter` is the largest `t0`, `t_exit` the smallest `t1`, clamped to `t_max`, and the ray
//! hits iff `t_enter < t_exit` and `t_exit >= 0`. The exact rules at the edges:
//!
//! - **Origin inside.** `t_enter` is then negative and is returned as is; clamp it to zero
//!   when you need the first point on the ray inside the box.
//! - **Direction component zero (ray parallel to a slab).** IEEE division gives `1 / ±0 =
//!   ±inf`, and `0 * inf` is NaN when the origin lies exactly on a slab plane. This module
//!   does not rely on IEEE: an axis whose inverse direction is infinite constrains nothing
//!   when `min <= o <= max` and rejects the ray otherwise. The box is closed, so **a ray
//!   parallel to a slab and lying exactly in one of its boundary planes hits** (for example
//!   a ray gliding along a face). A direction component so small that its reciprocal
//!   overflows (`|d| < 2^-128` in `f32`) counts as zero.
//! - **Touching.** `t_enter < t_exit` is strict: a ray that only touches an edge or a corner
//!   misses, and so does a ray crossing a box that is flat along a non-parallel axis (its
//!   entry equals its exit). Pad flat boxes (for example with [`Bounds3::expand`]) before
//!   using them as culling volumes.
//! - **Invalid input.** A NaN or infinite origin, a NaN or infinite direction, or a NaN
//!   `t_max` returns `None`, as does a box with NaN bounds; nothing panics. An empty box
//!   is never hit: the ordering of `t0` and `t1` is chosen by the sign of the direction, not
//!   by comparing them, so an inverted box (`min > max`) stays inverted.
//!
//! A zero direction is a point: it "hits" with `(-inf, t_max)` when the origin lies in the
//! box.

use crate::vector::{Point3, Point3d, Vector3, Vector3d};

macro_rules! define_bounds {
    ($name:ident, $s:ty, $point:ident, $vector:ident, $doc:literal) => {
        #[doc = $doc]
        ///
        /// See the [module documentation](self) for the conventions of the slab test.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name {
            /// Corner with the smallest coordinates.
            pub min: $point,
            /// Corner with the largest coordinates.
            pub max: $point,
        }

        impl Default for $name {
            /// The empty box.
            fn default() -> Self {
                Self::EMPTY
            }
        }

        impl $name {
            /// The empty box (`min = +inf`, `max = -inf`): contains nothing and is the
            /// identity of [`Self::union`].
            pub const EMPTY: Self = Self {
                min: $point::splat(<$s>::INFINITY),
                max: $point::splat(<$s>::NEG_INFINITY),
            };

            /// The box spanned by two opposite corners given in any order.
            #[inline]
            #[must_use]
            pub fn new(a: $point, b: $point) -> Self {
                Self {
                    min: a.min(b),
                    max: a.max(b),
                }
            }

            /// The degenerate box holding the single point `p`.
            #[inline]
            #[must_use]
            pub const fn from_point(p: $point) -> Self {
                Self { min: p, max: p }
            }

            /// The smallest box holding all `points`; [`Self::EMPTY`] when there are none.
            #[must_use]
            pub fn from_points(points: impl IntoIterator<Item = $point>) -> Self {
                points
                    .into_iter()
                    .fold(Self::EMPTY, |b, p| b.union_point(p))
            }

            /// The smallest box holding both boxes.
            #[inline]
            #[must_use]
            pub fn union(self, o: Self) -> Self {
                Self {
                    min: self.min.min(o.min),
                    max: self.max.max(o.max),
                }
            }

            /// The smallest box holding this box and the point `p`.
            #[inline]
            #[must_use]
            pub fn union_point(self, p: $point) -> Self {
                Self {
                    min: self.min.min(p),
                    max: self.max.max(p),
                }
            }

            /// The points in both boxes; empty (see [`Self::is_empty`]) when they do not
            /// overlap.
            #[inline]
            #[must_use]
            pub fn intersection(self, o: Self) -> Self {
                Self {
                    min: self.min.max(o.min),
                    max: self.max.min(o.max),
                }
            }

            /// True when the boxes share at least one point (touching faces count).
            #[inline]
            #[must_use]
            pub fn overlaps(self, o: Self) -> bool {
                !self.intersection(o).is_empty()
            }

            /// True when the box holds no point: `min > max` along some axis, or a bound is
            /// NaN. A box of zero width (`min == max`) is not empty.
            #[inline]
            #[must_use]
            pub fn is_empty(self) -> bool {
                !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
            }

            /// The vector from `min` to `max`; zero for an empty box.
            #[inline]
            #[must_use]
            pub fn diagonal(self) -> $vector {
                if self.is_empty() {
                    $vector::ZERO
                } else {
                    self.max - self.min
                }
            }

            /// The centre of the box; NaN components for an empty box.
            #[inline]
            #[must_use]
            pub fn centroid(self) -> $point {
                self.min.midpoint(self.max)
            }

            /// Total area of the six faces; zero for an empty box.
            #[inline]
            #[must_use]
            pub fn surface_area(self) -> $s {
                let d = self.diagonal();
                2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
            }

            /// Volume; zero for an empty box.
            #[inline]
            #[must_use]
            pub fn volume(self) -> $s {
                let d = self.diagonal();
                d.x * d.y * d.z
            }

            /// True when `p` lies in the closed box (faces included).
            #[inline]
            #[must_use]
            pub fn contains(self, p: $point) -> bool {
                p.x >= self.min.x
                    && p.x <= self.max.x
                    && p.y >= self.min.y
                    && p.y <= self.max.y
                    && p.z >= self.min.z
                    && p.z <= self.max.z
            }

            /// True when `o` lies entirely inside this box.
            #[inline]
            #[must_use]
            pub fn contains_bounds(self, o: Self) -> bool {
                o.is_empty() || (self.contains(o.min) && self.contains(o.max))
            }

            /// The axis (0 = x, 1 = y, 2 = z) along which the box is longest; the first on
            /// ties. The split axis of a BVH node.
            #[inline]
            #[must_use]
            pub fn max_extent(self) -> usize {
                self.diagonal().max_dimension()
            }

            /// Where `p` lies relative to the corners: `(0, 0, 0)` at `min`, `(1, 1, 1)` at
            /// `max`, linear in between and beyond. An axis of zero width gives 0.
            #[inline]
            #[must_use]
            pub fn offset(self, p: $point) -> $vector {
                let mut o = p - self.min;
                let d = self.max - self.min;
                for axis in 0..3 {
                    if d[axis] > 0.0 {
                        o[axis] /= d[axis];
                    } else {
                        o[axis] = 0.0;
                    }
                }
                o
            }

            /// The point at relative position `t` (inverse of [`Self::offset`]): `min` at
            /// `(0, 0, 0)`, `max` at `(1, 1, 1)`.
            #[inline]
            #[must_use]
            pub fn lerp(self, t: $point) -> $point {
                $point::new(
                    self.min.x + (self.max.x - self.min.x) * t.x,
                    self.min.y + (self.max.y - self.min.y) * t.y,
                    self.min.z + (self.max.z - self.min.z) * t.z,
                )
            }

            /// Corner `i` in `0..8`: bit 0 picks `max.x` over `min.x`, bit 1 `max.y`, bit 2
            /// `max.z`. Higher bits are ignored.
            #[inline]
            #[must_use]
            pub fn corner(self, i: usize) -> $point {
                $point::new(
                    if i & 1 == 0 { self.min.x } else { self.max.x },
                    if i & 2 == 0 { self.min.y } else { self.max.y },
                    if i & 4 == 0 { self.min.z } else { self.max.z },
                )
            }

            /// All eight corners, in the order of [`Self::corner`].
            #[inline]
            #[must_use]
            pub fn corners(self) -> [$point; 8] {
                core::array::from_fn(|i| self.corner(i))
            }

            /// The box grown by `delta` on every side (shrunk for negative `delta`). An empty
            /// box stays empty.
            #[inline]
            #[must_use]
            pub fn expand(self, delta: $s) -> Self {
                let d = $vector::splat(delta);
                Self {
                    min: self.min - d,
                    max: self.max + d,
                }
            }

            /// Slab test of the ray `origin + t * dir` against the box for `t <= t_max`.
            ///
            /// Returns `Some((t_enter, t_exit))` when the ray hits: `t_enter < t_exit`,
            /// `t_exit >= 0`, `t_exit <= t_max`, and `t_enter` negative when the origin lies
            /// inside. `dir` need not be normalized; `t` is in units of `dir`. See the
            /// [module documentation](self) for zero direction components, touching rays and
            /// invalid input (NaN gives `None`, never a panic).
            #[inline]
            #[must_use]
            pub fn intersect_ray(
                self,
                origin: $point,
                dir: $vector,
                t_max: $s,
            ) -> Option<($s, $s)> {
                if !dir.is_finite() {
                    return None;
                }
                let inv = $vector::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
                self.intersect_ray_inv(origin, inv, t_max)
            }

            /// [`Self::intersect_ray`] with the component-wise inverse direction
            /// `inv_dir = (1 / dir.x, 1 / dir.y, 1 / dir.z)` precomputed once per ray, for
            /// testing one ray against many boxes. An infinite component marks an axis
            /// parallel to the ray; a zero component (from an infinite direction) or a NaN
            /// one gives `None`.
            #[inline]
            #[must_use]
            pub fn intersect_ray_inv(
                self,
                origin: $point,
                inv_dir: $vector,
                t_max: $s,
            ) -> Option<($s, $s)> {
                if !origin.is_finite() || t_max.is_nan() {
                    return None;
                }
                let mut t_enter = <$s>::NEG_INFINITY;
                let mut t_exit = t_max;
                for axis in 0..3 {
                    let (lo, hi) = (self.min[axis], self.max[axis]);
                    let (o, inv) = (origin[axis], inv_dir[axis]);
                    if inv.is_infinite() {
                        // Parallel to this slab: the ray is in it everywhere or nowhere.
                        // Closed slab, so lying in a boundary plane counts as in it.
                        if !(lo <= o && o <= hi) {
                            return None;
                        }
                        continue;
                    }
                    if inv == 0.0 || inv.is_nan() {
                        // From an infinite or NaN direction component.
                        return None;
                    }
                    // Pick the near plane by the direction's sign rather than by comparing
                    // t0 and t1, so that an inverted (empty) box cannot pass as a valid one.
                    let (near, far) = if inv > 0.0 { (lo, hi) } else { (hi, lo) };
                    let t0 = (near - o) * inv;
                    let t1 = (far - o) * inv;
                    if t0.is_nan() || t1.is_nan() {
                        // Only a NaN bound gets here, since o is finite and inv nonzero.
                        return None;
                    }
                    t_enter = t_enter.max(t0);
                    t_exit = t_exit.min(t1);
                }
                (t_enter < t_exit && t_exit >= 0.0).then_some((t_enter, t_exit))
            }
        }
    };
}

define_bounds!(
    Bounds3,
    f32,
    Point3,
    Vector3,
    "An axis-aligned box in `f32` (rendering), closed: its faces belong to it."
);
define_bounds!(
    Bounds3d,
    f64,
    Point3d,
    Vector3d,
    "An axis-aligned box in `f64` (geometry processing), closed: its faces belong to it."
);

impl Bounds3 {
    /// The same box in `f64` (exact).
    #[inline]
    #[must_use]
    pub fn as_f64(self) -> Bounds3d {
        Bounds3d {
            min: self.min.as_f64(),
            max: self.max.as_f64(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const UNIT: Bounds3 = Bounds3 {
        min: Point3::new(0.0, 0.0, 0.0),
        max: Point3::new(1.0, 1.0, 1.0),
    };

    #[test]
    fn empty_box_is_union_identity() {
        assert!(Bounds3::EMPTY.is_empty());
        assert_eq!(Bounds3::EMPTY.union(UNIT), UNIT);
        assert_eq!(Bounds3::from_points([]), Bounds3::EMPTY);
        assert_eq!(Bounds3::EMPTY.surface_area(), 0.0);
        assert_eq!(Bounds3::EMPTY.volume(), 0.0);
        assert_eq!(Bounds3::EMPTY.diagonal(), Vector3::ZERO);
        assert!(!Bounds3::EMPTY.contains(Point3::ORIGIN));
        assert!(Bounds3::EMPTY.expand(1.0).is_empty());
        assert_eq!(Bounds3::default(), Bounds3::EMPTY);
        assert!(!Bounds3::from_point(Point3::ORIGIN).is_empty());
    }

    #[test]
    fn measures_of_a_box() {
        let b = Bounds3::from_points([
            Point3::new(1.0, 2.0, 3.0),
            Point3::new(-1.0, 4.0, 3.5),
            Point3::new(0.0, 3.0, 7.0),
        ]);
        assert_eq!(b.min, Point3::new(-1.0, 2.0, 3.0));
        assert_eq!(b.max, Point3::new(1.0, 4.0, 7.0));
        assert_eq!(b.diagonal(), Vector3::new(2.0, 2.0, 4.0));
        assert_eq!(b.centroid(), Point3::new(0.0, 3.0, 5.0));
        assert_eq!(b.surface_area(), 2.0 * (4.0 + 8.0 + 8.0));
        assert_eq!(b.volume(), 16.0);
        assert_eq!(b.max_extent(), 2);
        assert_eq!(b.offset(b.max), Vector3::splat(1.0));
        assert_eq!(b.offset(b.centroid()), Vector3::splat(0.5));
        assert_eq!(b.lerp(Point3::splat(0.5)), b.centroid());
        assert!(b.contains(b.min) && b.contains(b.max) && b.contains(b.centroid()));
        assert!(!b.contains(Point3::new(0.0, 3.0, 7.001)));
        assert_eq!(b.corner(0), b.min);
        assert_eq!(b.corner(7), b.max);
        assert_eq!(b.corner(5), Point3::new(1.0, 2.0, 7.0));
        assert_eq!(Bounds3::from_points(b.corners()), b);
        assert!(b.contains_bounds(Bounds3::new(b.centroid(), b.max)));
        assert_eq!(Bounds3::new(b.max, b.min), b);
    }

    #[test]
    fn intersection_and_overlap() {
        let a = UNIT;
        let b = Bounds3::new(Point3::splat(0.5), Point3::splat(2.0));
        assert_eq!(
            a.intersection(b),
            Bounds3::new(Point3::splat(0.5), Point3::splat(1.0))
        );
        assert!(a.overlaps(b));
        let touching = Bounds3::new(Point3::new(1.0, 0.0, 0.0), Point3::new(2.0, 1.0, 1.0));
        assert!(a.overlaps(touching));
        let apart = Bounds3::new(Point3::splat(1.5), Point3::splat(2.0));
        assert!(!a.overlaps(apart) && a.intersection(apart).is_empty());
    }

    #[test]
    fn nan_bounds_are_empty() {
        let b = Bounds3::new(Point3::ORIGIN, Point3::splat(1.0));
        let nan = Bounds3 {
            min: Point3::new(f32::NAN, 0.0, 0.0),
            ..b
        };
        assert!(nan.is_empty());
        assert_eq!(
            nan.intersect_ray(Point3::splat(-1.0), Vector3::splat(1.0), f32::INFINITY),
            None
        );
    }

    #[test]
    fn ray_through_the_box() {
        let hit = UNIT.intersect_ray(Point3::new(-1.0, 0.5, 0.5), Vector3::X, f32::INFINITY);
        assert_eq!(hit, Some((1.0, 2.0)));
        // Backwards: the box is behind the origin.
        let miss = UNIT.intersect_ray(Point3::new(-1.0, 0.5, 0.5), -Vector3::X, f32::INFINITY);
        assert_eq!(miss, None);
        // t_max clamps the exit and can cut the ray short of the box.
        assert_eq!(
            UNIT.intersect_ray(Point3::new(-1.0, 0.5, 0.5), Vector3::X, 1.5),
            Some((1.0, 1.5))
        );
        assert_eq!(
            UNIT.intersect_ray(Point3::new(-1.0, 0.5, 0.5), Vector3::X, 1.0),
            None
        );
        assert_eq!(
            UNIT.intersect_ray(Point3::new(-1.0, 0.5, 0.5), Vector3::X, -1.0),
            None
        );
    }

    #[test]
    fn ray_starting_inside_hits_with_negative_entry() {
        let o = Point3::new(0.25, 0.5, 0.5);
        let (t0, t1) = UNIT.intersect_ray(o, Vector3::X, f32::INFINITY).unwrap();
        assert_eq!((t0, t1), (-0.25, 0.75));
        let (t0, t1) = UNIT.intersect_ray(o, -Vector3::X, f32::INFINITY).unwrap();
        assert_eq!((t0, t1), (-0.75, 0.25));
        // On the exit face, leaving: t_exit = 0 still counts.
        let (t0, t1) = UNIT
            .intersect_ray(Point3::new(1.0, 0.5, 0.5), Vector3::X, f32::INFINITY)
            .unwrap();
        assert_eq!((t0, t1), (-1.0, 0.0));
    }

    #[test]
    fn zero_direction_components() {
        let inf = f32::INFINITY;
        // Parallel to x and y slabs, strictly inside them: hits.
        let d = Vector3::new(0.0, 0.0, 1.0);
        assert_eq!(
            UNIT.intersect_ray(Point3::new(0.5, 0.5, -2.0), d, inf),
            Some((2.0, 3.0))
        );
        // Parallel and outside a slab: misses, however far the ray goes.
        assert_eq!(
            UNIT.intersect_ray(Point3::new(1.5, 0.5, -2.0), d, inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray(Point3::new(-0.5, 0.5, -2.0), d, inf),
            None
        );
        // Parallel and exactly in a boundary plane (0 * inf would be NaN): hits, the box is
        // closed. Both signs of zero behave the same.
        for zero in [0.0_f32, -0.0] {
            let d = Vector3::new(zero, 0.0, 1.0);
            for x in [0.0, 1.0] {
                let hit = UNIT.intersect_ray(Point3::new(x, 0.5, -2.0), d, inf);
                assert_eq!(hit, Some((2.0, 3.0)), "x = {x}, d.x = {zero}");
                let hit = UNIT.intersect_ray(Point3::new(x, 1.0, -2.0), d, inf);
                assert_eq!(hit, Some((2.0, 3.0)), "edge x = {x}");
            }
        }
        // A flat box (zero width in x) hit by a ray lying in its plane.
        let flat = Bounds3::new(Point3::new(0.5, 0.0, 0.0), Point3::new(0.5, 1.0, 1.0));
        assert_eq!(
            flat.intersect_ray(Point3::new(0.5, 0.5, -1.0), Vector3::Z, inf),
            Some((1.0, 2.0))
        );
        // ...but not by a ray crossing it: entry equals exit.
        assert_eq!(
            flat.intersect_ray(Point3::new(0.0, 0.5, 0.5), Vector3::X, inf),
            None
        );
        assert!(flat
            .expand(1e-4)
            .intersect_ray(Point3::new(0.0, 0.5, 0.5), Vector3::X, inf)
            .is_some());
        // A zero direction is a point.
        assert_eq!(
            UNIT.intersect_ray(Point3::splat(0.5), Vector3::ZERO, 4.0),
            Some((f32::NEG_INFINITY, 4.0))
        );
        assert_eq!(
            UNIT.intersect_ray(Point3::splat(2.0), Vector3::ZERO, 4.0),
            None
        );
    }

    #[test]
    fn nan_and_infinite_input_misses_without_panicking() {
        let inf = f32::INFINITY;
        let o = Point3::new(-1.0, 0.5, 0.5);
        let nan = f32::NAN;
        assert_eq!(
            UNIT.intersect_ray(Point3::new(nan, 0.5, 0.5), Vector3::X, inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray(o, Vector3::new(1.0, nan, 0.0), inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray(o, Vector3::new(nan, 0.0, 0.0), inf),
            None
        );
        assert_eq!(UNIT.intersect_ray(o, Vector3::X, nan), None);
        assert_eq!(
            UNIT.intersect_ray(o, Vector3::new(inf, 0.0, 0.0), inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray(Point3::new(-inf, 0.5, 0.5), Vector3::X, inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray_inv(o, Vector3::new(nan, inf, inf), inf),
            None
        );
        assert_eq!(
            UNIT.intersect_ray_inv(o, Vector3::new(0.0, inf, inf), inf),
            None
        );
        assert_eq!(Bounds3::EMPTY.intersect_ray(o, Vector3::X, inf), None);
        assert_eq!(
            Bounds3::EMPTY.intersect_ray(o, Vector3::splat(1.0), inf),
            None
        );
    }

    #[test]
    fn f64_box_behaves_like_f32_box() {
        let b = UNIT.as_f64();
        let hit = b.intersect_ray(Point3d::new(0.5, 0.5, -2.0), Vector3d::Z, f64::INFINITY);
        assert_eq!(hit, Some((2.0, 3.0)));
        let on_plane = b.intersect_ray(Point3d::new(0.0, 0.5, -2.0), Vector3d::Z, f64::INFINITY);
        assert_eq!(on_plane, Some((2.0, 3.0)));
        assert_eq!(b.surface_area(), 6.0);
    }

    /// Independent reference: Cyrus-Beck clipping of the parametric line against the six
    /// face half-spaces in `f64`, with each face written as `n . x <= c`.
    fn reference_clip(b: Bounds3, o: Point3, d: Vector3, t_max: f32) -> Option<(f64, f64)> {
        let o = o.as_f64();
        let d = d.as_f64();
        let (lo, hi) = (b.min.as_f64(), b.max.as_f64());
        let mut t_in = f64::NEG_INFINITY;
        let mut t_out = f64::from(t_max);
        for axis in 0..3 {
            for (sign, c) in [(-1.0, -lo[axis]), (1.0, hi[axis])] {
                // Half-space sign * x[axis] <= c along the line: sign * (o + t d) <= c.
                let num = c - sign * o[axis];
                let den = sign * d[axis];
                if den == 0.0 {
                    if num < 0.0 {
                        return None;
                    }
                } else if den > 0.0 {
                    t_out = t_out.min(num / den);
                } else {
                    t_in = t_in.max(num / den);
                }
            }
        }
        (t_in < t_out && t_out >= 0.0).then_some((t_in, t_out))
    }

    fn coord() -> impl Strategy<Value = f32> {
        -10.0_f32..10.0
    }

    fn dir_component() -> impl Strategy<Value = f32> {
        prop_oneof![1 => Just(0.0_f32), 1 => Just(-0.0_f32), 6 => -1.0_f32..1.0]
    }

    /// A box, a ray origin whose components are sometimes exactly on a slab plane, a
    /// direction with some exactly-zero components, and `t_max`.
    fn ray_box() -> impl Strategy<Value = (Bounds3, Point3, Vector3, f32)> {
        let corner = || (coord(), coord(), coord()).prop_map(|(x, y, z)| Point3::new(x, y, z));
        let origin_choice = prop_oneof![4 => Just(0_u8), 1 => Just(1_u8), 1 => Just(2_u8)];
        (
            corner(),
            corner(),
            (coord(), coord(), coord()),
            [origin_choice.clone(), origin_choice.clone(), origin_choice],
            (dir_component(), dir_component(), dir_component()),
            prop_oneof![Just(f32::INFINITY), 0.0_f32..40.0],
        )
            .prop_map(|(a, b, (ox, oy, oz), choice, (dx, dy, dz), t_max)| {
                let bounds = Bounds3::new(a, b);
                let mut o = Point3::new(ox * 2.0, oy * 2.0, oz * 2.0);
                for axis in 0..3 {
                    match choice[axis] {
                        1 => o[axis] = bounds.min[axis],
                        2 => o[axis] = bounds.max[axis],
                        _ => {}
                    }
                }
                (bounds, o, Vector3::new(dx, dy, dz), t_max)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        #[test]
        fn slab_test_agrees_with_clipping_reference((b, o, d, t_max) in ray_box()) {
            let got = b.intersect_ray(o, d, t_max);
            let want = reference_clip(b, o, d, t_max);
            // Rounding can flip the outcome only when the entry and exit (or the exit and
            // zero) nearly coincide; outside those ties the answers must agree.
            let tie = |(t_in, t_out): (f64, f64)| {
                let scale = 1e-4 * (1.0 + t_in.abs().min(1e6) + t_out.abs().min(1e6));
                (t_out - t_in).abs() < scale || t_out.abs() < scale
            };
            match (got, want) {
                (Some((g0, g1)), Some((w0, w1))) => {
                    for (g, w) in [(f64::from(g0), w0), (f64::from(g1), w1)] {
                        prop_assert!(
                            g == w || (g - w).abs() <= 1e-4 * (1.0 + w.abs()),
                            "interval ({g0}, {g1}) vs reference ({w0}, {w1})"
                        );
                    }
                }
                (None, None) => {}
                (Some((g0, g1)), None) => {
                    prop_assert!(tie((f64::from(g0), f64::from(g1))), "spurious hit ({g0}, {g1})");
                }
                (None, Some(w)) => prop_assert!(tie(w), "missed reference hit {w:?}"),
            }
            // The precomputed-inverse variant is the same test.
            let inv = Vector3::new(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
            prop_assert_eq!(b.intersect_ray_inv(o, inv, t_max), got);
        }

        #[test]
        fn slab_test_agrees_with_points_along_the_ray((b, o, d, t_max) in ray_box()) {
            let t_end = t_max.min(100.0);
            match b.intersect_ray(o, d, t_max) {
                Some((t0, t1)) => {
                    // The middle of the hit interval (clipped to t >= 0) is inside the box.
                    let start = t0.max(0.0);
                    let end = if t1.is_finite() { t1 } else { start + 1.0 };
                    let mid = 0.5 * (start + end);
                    let p = o + d * mid;
                    prop_assert!(b.expand(1e-3).contains(p), "{p:?} at t = {mid} not in {b:?}");
                }
                None => {
                    // No sampled point of the segment lies inside the box shrunk a little.
                    let inner = b.expand(-1e-3);
                    for i in 0..=1000_u16 {
                        let t = t_end * f32::from(i) / 1000.0;
                        let p = o + d * t;
                        prop_assert!(!inner.contains(p), "missed {p:?} at t = {t} inside {b:?}");
                    }
                }
            }
        }
    }
}
