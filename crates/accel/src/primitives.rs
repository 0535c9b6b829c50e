//! What accelerators are built over: any indexed set of bounded, ray-testable primitives.
//!
//! [`Primitives`] is the whole contract. [`Triangles`] implements it over borrowed slices of
//! points and index triples, as a mesh or a scene hands them over; analytic shapes implement
//! it too (see [`crate::shapes`]), so one accelerator can hold both.

use crate::error::AccelError;
use crate::hit::{PrimHit, SurfaceHit};
use crate::intersect::ray_triangle::{coverage_candidates, pack_soa};
use crate::intersect::ray_triangle::{
    intersect_triangle, intersect_triangle_moller_trumbore, triangle_surface,
};
#[cfg(target_arch = "x86_64")]
use crate::intersect::ray_triangle::{intersect_triangles4, Packet4};
use crate::ray::PreparedRay;
use luxel_math::{Bounds3, Point3};

/// An indexed set of primitives an accelerator can be built over.
///
/// Indices run over `0..len()`. A primitive whose bounds are empty or not finite (a
/// triangle with a NaN vertex, say) is skipped by every builder: it can never be hit.
pub trait Primitives: Sync {
    /// A primitive's data as accelerators copy it into their leaves, in traversal order, so
    /// that a leaf's primitives lie next to each other in memory (for triangles: the three
    /// corners, not their indices).
    type Leaf: Copy + Send + Sync + std::fmt::Debug;

    /// One to four primitives' leaf data packed to be tested together (for triangles: four
    /// lanes of structure-of-arrays, for SIMD); the wide BVH stores its leaves as packets.
    type Packet: Copy + Send + Sync + std::fmt::Debug;

    /// The number of primitives (at most `u32::MAX`).
    fn len(&self) -> usize;

    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The bounding box of primitive `index`: closed, possibly flat (zero thickness on an
    /// axis), [`Bounds3::EMPTY`] for a primitive that cannot be hit.
    fn bounds(&self, index: usize) -> Bounds3;

    /// The leaf data of primitive `index`. Accelerators call it only with
    /// `index < self.len()`; an index out of range may panic.
    fn leaf(&self, index: usize) -> Self::Leaf;

    /// The intersection of `ray` with a primitive given by its leaf data, with
    /// `t_min <= t <= t_max`.
    fn intersect_leaf(
        &self,
        leaf: &Self::Leaf,
        ray: &PreparedRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<PrimHit>;

    /// Packs the first (up to) four of `leaves`; an empty slice gives a packet whose lanes
    /// [`Self::intersect_packet`] is never asked about.
    fn pack(&self, leaves: &[Self::Leaf]) -> Self::Packet;

    /// The closest intersection with the first `count` (at most 4) primitives of `packet`
    /// within `[t_min, *t_max]`, or with `any` the first found: the lane and the hit, with
    /// `*t_max` shrunk to the hit's `t`. It must find exactly what [`Self::intersect_leaf`]
    /// finds on each lane.
    fn intersect_packet(
        &self,
        packet: &Self::Packet,
        count: usize,
        ray: &PreparedRay,
        t_min: f32,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, PrimHit)>;

    /// The intersection of `ray` with primitive `index` with `t_min <= t <= t_max`.
    fn intersect(
        &self,
        index: usize,
        ray: &PreparedRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<PrimHit> {
        self.intersect_leaf(&self.leaf(index), ray, t_min, t_max)
    }

    /// The surface at a hit on primitive `index` reported by [`Self::intersect`] with
    /// coordinates `(u, v)`: point, error bound, normal. `None` for an index out of range or a
    /// degenerate primitive.
    fn surface(&self, index: usize, u: f32, v: f32) -> Option<SurfaceHit>;
}

/// Which ray–triangle test [`Triangles`] uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TriangleTest {
    /// Woop, Benthin and Wald 2013: no ray slips between triangles sharing an edge.
    #[default]
    Watertight,
    /// Möller–Trumbore 1997: the course's derivation; may leak through shared edges.
    MollerTrumbore,
}

/// Triangles over borrowed slices: `positions` and index triples into it.
///
/// Checked on construction (every index in range, at most `u32::MAX` triangles), so queries
/// never index out of bounds. Degenerate and non-finite triangles are allowed: they are
/// never hit.
#[derive(Clone, Copy, Debug)]
pub struct Triangles<'a> {
    positions: &'a [Point3],
    indices: &'a [[u32; 3]],
    test: TriangleTest,
}

impl<'a> Triangles<'a> {
    /// Triangles `indices` over `positions`, with the watertight test.
    ///
    /// # Errors
    /// [`AccelError::IndexOutOfRange`] naming the first triangle that references a missing
    /// vertex; [`AccelError::TooManyPrimitives`] beyond `u32::MAX` triangles.
    pub fn new(positions: &'a [Point3], indices: &'a [[u32; 3]]) -> Result<Self, AccelError> {
        if u32::try_from(indices.len()).is_err() {
            return Err(AccelError::TooManyPrimitives {
                count: indices.len(),
            });
        }
        let count = positions.len();
        for (triangle, tri) in indices.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= count) {
                return Err(AccelError::IndexOutOfRange {
                    triangle,
                    index,
                    count,
                });
            }
        }
        Ok(Self {
            positions,
            indices,
            test: TriangleTest::Watertight,
        })
    }

    /// The same triangles tested with `test`.
    #[must_use]
    pub fn with_test(mut self, test: TriangleTest) -> Self {
        self.test = test;
        self
    }

    /// The vertex positions.
    #[must_use]
    pub fn positions(&self) -> &'a [Point3] {
        self.positions
    }

    /// The index triples.
    #[must_use]
    pub fn indices(&self) -> &'a [[u32; 3]] {
        self.indices
    }

    /// The test in use.
    #[must_use]
    pub fn test(&self) -> TriangleTest {
        self.test
    }

    /// The three corners of triangle `index` (which must be `< len()`).
    #[inline]
    #[must_use]
    pub fn vertices(&self, index: usize) -> [Point3; 3] {
        let [a, b, c] = self.indices[index];
        // In range by construction.
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }
}

/// Four triangles as structure-of-arrays: `v[vertex][axis][lane]`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct TrianglePacket {
    v: [[[f32; 4]; 3]; 3],
}

impl TrianglePacket {
    /// The corners of lane `lane` (< 4).
    #[inline(always)]
    fn triangle(&self, lane: usize) -> [Point3; 3] {
        let p = |k: usize| Point3::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane]);
        [p(0), p(1), p(2)]
    }
}

impl Primitives for Triangles<'_> {
    type Leaf = [Point3; 3];
    type Packet = TrianglePacket;

    #[inline]
    fn len(&self) -> usize {
        self.indices.len()
    }

    fn bounds(&self, index: usize) -> Bounds3 {
        let [a, b, c] = self.vertices(index);
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return Bounds3::EMPTY;
        }
        Bounds3::from_point(a).union_point(b).union_point(c)
    }

    #[inline]
    fn leaf(&self, index: usize) -> [Point3; 3] {
        self.vertices(index)
    }

    #[inline(always)]
    fn intersect_leaf(
        &self,
        leaf: &[Point3; 3],
        ray: &PreparedRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<PrimHit> {
        let [a, b, c] = *leaf;
        let hit = match self.test {
            TriangleTest::Watertight => intersect_triangle(ray, a, b, c, t_min, t_max),
            TriangleTest::MollerTrumbore => {
                intersect_triangle_moller_trumbore(ray.ray(), a, b, c, t_min, t_max)
            }
        }?;
        Some(PrimHit {
            t: hit.t,
            u: hit.b1,
            v: hit.b2,
        })
    }

    fn pack(&self, leaves: &[[Point3; 3]]) -> TrianglePacket {
        TrianglePacket {
            v: pack_soa(leaves),
        }
    }

    #[inline(always)]
    fn intersect_packet(
        &self,
        packet: &TrianglePacket,
        count: usize,
        ray: &PreparedRay,
        t_min: f32,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, PrimHit)> {
        let count = count.min(4);
        #[cfg(target_arch = "x86_64")]
        if self.test == TriangleTest::Watertight {
            // All four lanes at once; lanes with an exactly zero edge function fall through
            // to the scalar test below, which decides them in f64.
            match intersect_triangles4(ray, &packet.v, count, t_min, *t_max, any) {
                Packet4::Miss => return None,
                Packet4::Hit(lane, h) => {
                    *t_max = h.t;
                    return Some((
                        lane,
                        PrimHit {
                            t: h.t,
                            u: h.b1,
                            v: h.b2,
                        },
                    ));
                }
                Packet4::Scalar => {}
            }
        }
        // The watertight test's coverage half on all four lanes at once rejects most
        // triangles; the ones it keeps get the full scalar test, so results are exactly the
        // scalar test's.
        let mut lanes = match self.test {
            TriangleTest::Watertight => coverage_candidates(ray, &packet.v),
            TriangleTest::MollerTrumbore => 0xf,
        } & ((1u32 << count) - 1);
        let mut best = None;
        while lanes != 0 {
            let lane = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            if let Some(h) = self.intersect_leaf(&packet.triangle(lane), ray, t_min, *t_max) {
                *t_max = h.t;
                best = Some((lane, h));
                if any {
                    break;
                }
            }
        }
        best
    }

    fn surface(&self, index: usize, u: f32, v: f32) -> Option<SurfaceHit> {
        if index >= self.indices.len() {
            return None;
        }
        let [a, b, c] = self.vertices(index);
        triangle_surface(a, b, c, [1.0 - u - v, u, v])
    }
}
