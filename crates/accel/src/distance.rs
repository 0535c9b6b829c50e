//! Symmetric surface distance between two triangle meshes: [`surface_distance`].
//!
//! Each surface is sampled area-uniformly, and every sample is measured to the exact closest
//! point of the other surface (the BVH's [`Bvh::closest_point`], Ericson's point–triangle
//! test). The two directed distances `A → B` and `B → A` are reported separately
//! ([`DistanceStats`]: maximum, mean and root mean square) and combined ([`SurfaceDistance`]:
//! the Hausdorff distance is the larger maximum, the mean and RMS pool both sample sets).
//! This is the sampled Hausdorff and mean distance of Metro (Cignoni, Rocchini and Scopigno,
//! "Metro: Measuring Error on Simplified Surfaces", Computer Graphics Forum 17(2), 1998).
//!
//! # Sampling
//! Sample `i` of `n` on a mesh picks its triangle by inverting the cumulative area at
//! `(i + ξ) / n` (one stratum of the area per sample, Monte Carlo stratification: every
//! triangle gets its share of the samples up to one; the triangles are laid out along a
//! Morton curve through their centroids, so that consecutive samples, measured one after
//! another by one thread, lie close together and share the cache), then a uniform point in
//! the triangle by the square-root method (Osada, Funkhouser, Chazelle and Dobkin, "Shape
//! Distributions", ACM TOG 21(4), 2002, eq. 1): barycentrics `(1 - √r₁, √r₁ (1 - r₂), √r₁
//! r₂)`. The three numbers `ξ, r₁, r₂` of sample `i` are draws `3i .. 3i + 3` of the
//! counter-based [`Rng`] stream `(seed, mesh)`, so the samples, and every sum over them, do
//! not depend on the number of threads. Zero-area triangles get no samples.
//!
//! # Precision
//! Points and closest points are `f32` (the meshes' precision); distances and their sums are
//! `f64`, summed in fixed chunks in a fixed order. Where the two meshes together span more
//! than `2^24` or less than `2^-24` units, both are first scaled by one power of two (exact)
//! so that the products of the `f32` closest-point test neither overflow nor underflow, and,
//! where that scaling would carry a coordinate past `2^100` (a tiny mesh far from the
//! origin), first moved to the origin; distances are scaled back.

use crate::bvh::Bvh;
use crate::error::AccelError;
use crate::primitives::Triangles;
use luxel_math::{Point3, Rng};
use rayon::prelude::*;
use std::borrow::Cow;

/// The most samples per mesh [`DistanceOptions::samples`] may ask for: `2^32`.
pub const MAX_SAMPLES: u64 = 1 << 32;

/// Samples measured one after another, in order, by one task: the unit of parallel work and
/// of the fixed summation order.
const CHUNK: usize = 4096;

/// Random numbers each sample draws: the stratum offset and the two barycentric numbers.
const DRAWS_PER_SAMPLE: u64 = 3;

/// Combined extents (largest axis of the two meshes' joint bounding box) in which the
/// meshes are measured as given; outside it they are rescaled by a power of two. Inside it
/// the degree-four products of the point–triangle test (squared edge times squared offset)
/// stay within `2^±96`, far from `f32` overflow (`2^128`) and underflow (`2^-126`).
const EXTENT_AS_GIVEN: std::ops::RangeInclusive<f64> = (1.0 / 16_777_216.0)..=16_777_216.0;

/// How [`surface_distance`] samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DistanceOptions {
    /// Sample points per mesh, from 1 to [`MAX_SAMPLES`]; default 1 000 000. The error of the
    /// mean falls as `1 / √samples` (or faster: the samples are stratified by area); the
    /// sampled maximum approaches the true Hausdorff distance from below.
    pub samples: usize,
    /// Seed of the sample positions; default 0. One seed gives the same result on any
    /// number of threads.
    pub seed: u64,
}

impl Default for DistanceOptions {
    fn default() -> Self {
        Self {
            samples: 1_000_000,
            seed: 0,
        }
    }
}

/// Which of the two meshes of [`surface_distance`] an error or a sample set belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshId {
    /// The first mesh (`a_pos`, `a_tris`).
    A,
    /// The second mesh (`b_pos`, `b_tris`).
    B,
}

impl MeshId {
    /// The random stream of this mesh's samples.
    fn stream(self) -> u64 {
        match self {
            Self::A => 0,
            Self::B => 1,
        }
    }

    /// The other mesh.
    fn other(self) -> Self {
        match self {
            Self::A => Self::B,
            Self::B => Self::A,
        }
    }
}

impl std::fmt::Display for MeshId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::A => "A",
            Self::B => "B",
        })
    }
}

/// Why [`surface_distance`] could not measure.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DistanceError {
    /// The mesh's triangles could not be used: an index out of range, or too many triangles.
    #[error("mesh {mesh}: {source}")]
    Mesh {
        /// Which mesh.
        mesh: MeshId,
        /// What is wrong with it.
        source: AccelError,
    },
    /// The mesh has no triangles.
    #[error("mesh {mesh} has no triangles")]
    NoTriangles {
        /// Which mesh.
        mesh: MeshId,
    },
    /// Every triangle of the mesh has zero area, so there is no surface to sample.
    #[error("mesh {mesh} has zero surface area: all {triangles} of its triangles are degenerate")]
    ZeroArea {
        /// Which mesh.
        mesh: MeshId,
        /// Its number of triangles.
        triangles: usize,
    },
    /// A triangle uses a vertex with a NaN or infinite coordinate.
    #[error(
        "mesh {mesh}: triangle {triangle} uses vertex {vertex} at ({}, {}, {}), which is not finite",
        position[0], position[1], position[2]
    )]
    NonFinitePosition {
        /// Which mesh.
        mesh: MeshId,
        /// The first triangle that uses the vertex.
        triangle: usize,
        /// The vertex's index.
        vertex: u32,
        /// Its coordinates.
        position: [f32; 3],
    },
    /// [`DistanceOptions::samples`] out of range.
    #[error("samples = {samples} is out of range: expected 1 to {}", MAX_SAMPLES)]
    InvalidSamples {
        /// The value given.
        samples: usize,
    },
    /// The closest-point query found no point for a sample. Not expected for any input that
    /// passes the checks above; reported rather than guessed at.
    #[error("no closest point on mesh {} for sample {sample} of mesh {mesh}", mesh.other())]
    NoClosestPoint {
        /// The mesh the sample lies on.
        mesh: MeshId,
        /// The sample's index.
        sample: usize,
    },
}

/// The distances from the samples of one mesh to the other surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceStats {
    /// The largest sampled distance: the directed Hausdorff distance, approached from below
    /// as the number of samples grows. In the meshes' units.
    pub hausdorff: f64,
    /// The mean sampled distance, an area-weighted mean over the surface. In the meshes'
    /// units.
    pub mean: f64,
    /// The root mean square of the sampled distances. In the meshes' units.
    pub rms: f64,
    /// The number of samples.
    pub samples: usize,
}

/// The symmetric surface distance between two meshes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDistance {
    /// From the samples of mesh A to surface B.
    pub a_to_b: DistanceStats,
    /// From the samples of mesh B to surface A.
    pub b_to_a: DistanceStats,
    /// The (sampled) Hausdorff distance: the larger of the two directed ones.
    pub hausdorff: f64,
    /// The mean over both sample sets pooled.
    pub mean: f64,
    /// The root mean square over both sample sets pooled.
    pub rms: f64,
}

/// The symmetric surface distance between triangle meshes A and B: `options.samples`
/// area-uniform samples on each, each measured to the exact closest point of the other
/// surface (see the [module documentation](self) for the method).
///
/// `a_pos`/`b_pos` are vertex positions; `a_tris`/`b_tris` index triples into them.
/// Vertices no triangle uses are ignored; zero-area triangles are measured to, but never
/// sampled. The result is the same, bit for bit, for one seed on any number of threads.
///
/// Cost: building the two BVHs is `O(n log n)` for `n = n_a + n_b` triangles, the area
/// tables `O(n)`, and each sample a binary search over its mesh's areas (`O(log n)`) and an
/// expected `O(log n)` closest-point query: `O(n log n + samples · log n)` expected in all,
/// in parallel over the samples. Memory: the two BVHs, two `f64` area tables, and a copy of
/// the positions only where the meshes are rescaled.
///
/// # Errors
/// [`DistanceError::InvalidSamples`] for `options.samples` outside `1..=`[`MAX_SAMPLES`];
/// naming the mesh: [`DistanceError::Mesh`] for a vertex index out of range or more than
/// `u32::MAX` triangles, [`DistanceError::NonFinitePosition`] for a triangle with a NaN or
/// infinite vertex, [`DistanceError::NoTriangles`], [`DistanceError::ZeroArea`].
///
/// # Example
/// ```
/// use luxel_accel::{surface_distance, DistanceOptions};
/// use luxel_math::Point3;
///
/// // A unit square at z = 0 and the same square at z = 0.5.
/// let square = |z: f32| {
///     [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].map(|(x, y)| Point3::new(x, y, z))
/// };
/// let tris = [[0, 1, 2], [0, 2, 3]];
/// let options = DistanceOptions { samples: 1000, seed: 7 };
/// let d = surface_distance(&square(0.0), &tris, &square(0.5), &tris, &options)?;
/// assert!((d.hausdorff - 0.5).abs() < 1e-6 && (d.mean - 0.5).abs() < 1e-6);
/// # Ok::<(), luxel_accel::DistanceError>(())
/// ```
pub fn surface_distance(
    a_pos: &[Point3],
    a_tris: &[[u32; 3]],
    b_pos: &[Point3],
    b_tris: &[[u32; 3]],
    options: &DistanceOptions,
) -> Result<SurfaceDistance, DistanceError> {
    check_samples(options.samples)?;
    let a = Surface::new(a_pos, a_tris, MeshId::A)?;
    let b = Surface::new(b_pos, b_tris, MeshId::B)?;

    // One frame for both meshes in which the f32 closest-point test works in a safe range.
    let frame = Frame::for_bounds(&a.bounds.union(&b.bounds));
    let a_moved = frame.positions(a_pos);
    let b_moved = frame.positions(b_pos);
    let (a_bvh, b_bvh) = rayon::join(
        || build_bvh(&a_moved, a_tris, MeshId::A),
        || build_bvh(&b_moved, b_tris, MeshId::B),
    );
    let (a_bvh, b_bvh) = (a_bvh?, b_bvh?);

    let a_to_b = directed(&a, &b_bvh, &frame, options)?;
    let b_to_a = directed(&b, &a_bvh, &frame, options)?;
    #[allow(clippy::cast_precision_loss)]
    let pooled = 2.0 * options.samples as f64;
    Ok(SurfaceDistance {
        a_to_b: a_to_b.stats(options.samples),
        b_to_a: b_to_a.stats(options.samples),
        hausdorff: a_to_b.max.max(b_to_a.max),
        mean: (a_to_b.sum + b_to_a.sum) / pooled,
        rms: ((a_to_b.sum_sq + b_to_a.sum_sq) / pooled).sqrt(),
    })
}

/// The sample points [`surface_distance`] measures from on one mesh, for the same `options`,
/// in order: `options.samples` area-uniform points, sample `i` from draws `3i .. 3i + 3` of
/// the [`Rng`] stream `(options.seed, 0)` for [`MeshId::A`] and `(options.seed, 1)` for
/// [`MeshId::B`] (where `surface_distance` rescales, its points are these times the power of
/// two, exactly, unless it also moves the meshes). For checking the distances against another closest-point computation, or
/// as a point cloud of the surface. `O(n + samples · log n)` for `n` triangles.
///
/// # Errors
/// As [`surface_distance`] for this one mesh, named `mesh`.
pub fn sample_surface(
    positions: &[Point3],
    indices: &[[u32; 3]],
    mesh: MeshId,
    options: &DistanceOptions,
) -> Result<Vec<Point3>, DistanceError> {
    check_samples(options.samples)?;
    let surface = Surface::new(positions, indices, mesh)?;
    let n = options.samples;
    let mut points = Vec::with_capacity(n);
    (0..n)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|i| surface.sample(i, n, options.seed, &Frame::IDENTITY))
        .collect_into_vec(&mut points);
    Ok(points)
}

/// The BVH of one mesh, its errors named by `mesh`.
fn build_bvh<'a>(
    positions: &'a [Point3],
    indices: &'a [[u32; 3]],
    mesh: MeshId,
) -> Result<Bvh<Triangles<'a>>, DistanceError> {
    Triangles::new(positions, indices)
        .and_then(Bvh::build)
        .map_err(|source| DistanceError::Mesh { mesh, source })
}

fn check_samples(samples: usize) -> Result<(), DistanceError> {
    if samples == 0 || samples as u64 > MAX_SAMPLES {
        return Err(DistanceError::InvalidSamples { samples });
    }
    Ok(())
}

/// The largest power of two at most `x` (`x` positive and finite).
fn power_of_two_below(x: f64) -> f64 {
    // The exponent field of a positive normal f64 is floor(log2 x) + 1023; extents are
    // differences of f32 values, so never subnormal in f64.
    let biased = (x.to_bits() >> 52) & 0x7ff;
    f64::from_bits(biased << 52)
}

/// Where the meshes are measured: `p ↦ (p - offset) · scale`, rounded to `f32`, with `scale`
/// a power of two.
#[derive(Clone, Copy, Debug)]
struct Frame {
    offset: [f64; 3],
    scale: f64,
}

impl Frame {
    const IDENTITY: Self = Self {
        offset: [0.0; 3],
        scale: 1.0,
    };

    /// The identity for meshes whose joint extent is in [`EXTENT_AS_GIVEN`]; otherwise a
    /// power-of-two scale to an extent in `[1, 2)`, exact for every point in the normal
    /// range, and where that would carry a coordinate past `2^100` (a flat axis far from the
    /// origin), a move of the box's centre to the origin as well.
    fn for_bounds(bounds: &Box3) -> Self {
        let extent = bounds.extent();
        if EXTENT_AS_GIVEN.contains(&extent) {
            return Self::IDENTITY;
        }
        let scale = power_of_two_below(extent).recip();
        if bounds.max_abs() * scale <= 2f64.powi(100) {
            return Self {
                offset: [0.0; 3],
                scale,
            };
        }
        Self {
            offset: [0, 1, 2].map(|axis| 0.5 * (bounds.min[axis] + bounds.max[axis])),
            scale,
        }
    }

    fn is_identity(&self) -> bool {
        self.scale == 1.0 && self.offset == [0.0; 3]
    }

    /// `p` (in `f64`) in this frame.
    #[inline]
    #[allow(clippy::cast_possible_truncation)]
    fn apply(&self, p: [f64; 3]) -> Point3 {
        let t = |axis: usize| ((p[axis] - self.offset[axis]) * self.scale) as f32;
        Point3::new(t(0), t(1), t(2))
    }

    /// The point `a + wb (b - a) + wc (c - a)` of a triangle, in this frame: from `a` (as
    /// moved), so that the rounding of the `f64` blend is relative to the edges, not to the
    /// coordinates (which can be far larger on a flat axis far from the origin). The edges
    /// of `f32` points are exact in `f64`; the result is within the points' range up to
    /// `f64` rounding, far below `f32`'s.
    #[inline]
    #[allow(clippy::cast_possible_truncation)]
    fn blend(&self, a: [f64; 3], b: [f64; 3], c: [f64; 3], wb: f64, wc: f64) -> Point3 {
        let t = |axis: usize| {
            let moved = a[axis] - self.offset[axis];
            ((moved + wb * (b[axis] - a[axis]) + wc * (c[axis] - a[axis])) * self.scale) as f32
        };
        Point3::new(t(0), t(1), t(2))
    }

    /// `positions` in this frame: borrowed for the identity.
    fn positions<'a>(&self, positions: &'a [Point3]) -> Cow<'a, [Point3]> {
        if self.is_identity() {
            return Cow::Borrowed(positions);
        }
        Cow::Owned(
            positions
                .par_iter()
                .with_min_len(CHUNK)
                .map(|p| self.apply([f64::from(p.x), f64::from(p.y), f64::from(p.z)]))
                .collect(),
        )
    }
}

/// A bounding box in `f64`, so that its extent cannot overflow.
#[derive(Clone, Copy, Debug)]
struct Box3 {
    min: [f64; 3],
    max: [f64; 3],
}

impl Box3 {
    const EMPTY: Self = Self {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    fn add(&mut self, p: [f64; 3]) {
        for (axis, &v) in p.iter().enumerate() {
            self.min[axis] = self.min[axis].min(v);
            self.max[axis] = self.max[axis].max(v);
        }
    }

    fn union(&self, o: &Self) -> Self {
        let mut u = *self;
        u.add(o.min);
        u.add(o.max);
        u
    }

    /// The largest absolute coordinate (positive: the box holds a triangle of positive
    /// area).
    fn max_abs(&self) -> f64 {
        self.min
            .iter()
            .chain(&self.max)
            .fold(0.0, |m: f64, &v| m.max(v.abs()))
    }

    /// The largest side.
    fn extent(&self) -> f64 {
        (0..3)
            .map(|axis| self.max[axis] - self.min[axis])
            .fold(0.0, f64::max)
    }
}

/// A checked mesh with its table for picking triangles by area.
struct Surface<'a> {
    positions: &'a [Point3],
    indices: &'a [[u32; 3]],
    mesh: MeshId,
    /// `cumulative[k]`: the total area of the first `k + 1` triangles of `triangles`.
    cumulative: Vec<f64>,
    /// The triangles of positive area, in the Morton order of their centroids.
    triangles: Vec<u32>,
    /// The bounds of the vertices the triangles use.
    bounds: Box3,
}

impl<'a> Surface<'a> {
    /// Checks the mesh (indices in range, used vertices finite, positive area) and builds
    /// the area table. `O(n)`.
    fn new(
        positions: &'a [Point3],
        indices: &'a [[u32; 3]],
        mesh: MeshId,
    ) -> Result<Self, DistanceError> {
        if indices.is_empty() {
            return Err(DistanceError::NoTriangles { mesh });
        }
        // Triangles::new checks the indices and the count; the BVH is built from it later.
        Triangles::new(positions, indices)
            .map_err(|source| DistanceError::Mesh { mesh, source })?;
        // Check the used vertices; keep the triangles of positive area with their areas
        // and centroids.
        let mut bounds = Box3::EMPTY;
        let mut kept: Vec<(u32, f64, [f64; 3])> = Vec::new();
        for (t, tri) in indices.iter().enumerate() {
            let mut corners = [[0.0; 3]; 3];
            for (corner, &v) in corners.iter_mut().zip(tri) {
                let p = positions[v as usize];
                if !p.is_finite() {
                    return Err(DistanceError::NonFinitePosition {
                        mesh,
                        triangle: t,
                        vertex: v,
                        position: [p.x, p.y, p.z],
                    });
                }
                *corner = [f64::from(p.x), f64::from(p.y), f64::from(p.z)];
                bounds.add(*corner);
            }
            let area = triangle_area(corners);
            if area > 0.0 {
                let centroid = [0, 1, 2]
                    .map(|axis| (corners[0][axis] + corners[1][axis] + corners[2][axis]) / 3.0);
                // In range: Triangles::new refused more than u32::MAX triangles.
                #[allow(clippy::cast_possible_truncation)]
                kept.push((t as u32, area, centroid));
            }
        }
        if kept.is_empty() {
            return Err(DistanceError::ZeroArea {
                mesh,
                triangles: indices.len(),
            });
        }
        // Lay the strata out along a Morton curve through the centroids, so that
        // consecutive samples lie close together whatever the mesh's triangle order, and
        // their closest-point queries walk the same nodes (20% faster than a shuffled order
        // on a 70k-triangle grid). The keys with the triangle index are distinct, so the
        // order is deterministic.
        let mut keyed: Vec<(u64, u32, f64)> = kept
            .par_iter()
            .with_min_len(CHUNK)
            .map(|&(t, area, centroid)| (morton_key(centroid, &bounds), t, area))
            .collect();
        keyed.par_sort_unstable_by_key(|&(key, t, _)| (key, t));
        let mut total = 0.0;
        let cumulative = keyed
            .iter()
            .map(|&(_, _, area)| {
                total += area;
                total
            })
            .collect();
        let triangles = keyed.iter().map(|&(_, t, _)| t).collect();
        Ok(Self {
            positions,
            indices,
            mesh,
            cumulative,
            triangles,
            bounds,
        })
    }

    /// Sample `i` of `n`, in `frame`.
    fn sample(&self, i: usize, n: usize, seed: u64, frame: &Frame) -> Point3 {
        let mut rng = Rng::new(seed, self.mesh.stream());
        rng.advance((i as u64).wrapping_mul(DRAWS_PER_SAMPLE));
        self.sample_with(&mut rng, i, n, frame)
    }

    /// Sample `i` of `n` from the next three draws of `rng`.
    #[allow(clippy::cast_precision_loss)]
    fn sample_with(&self, rng: &mut Rng, i: usize, n: usize, frame: &Frame) -> Point3 {
        // Pick the triangle whose stretch of the cumulative area holds (i + xi) / n.
        let total = self.cumulative[self.cumulative.len() - 1];
        let u = (i as f64 + rng.uniform_f64()) / n as f64;
        let target = u * total;
        // The first triangle whose cumulative area exceeds the target; zero-area triangles
        // are not in the table. Rounding can put the target at the total: take the last.
        let k = self
            .cumulative
            .partition_point(|&c| c <= target)
            .min(self.cumulative.len() - 1);
        let [a, b, c] = self.indices[self.triangles[k] as usize];
        let [a, b, c] = [a, b, c].map(|v| {
            let p = self.positions[v as usize];
            [f64::from(p.x), f64::from(p.y), f64::from(p.z)]
        });
        // Uniform barycentrics (1 - √r₁, √r₁ (1 - r₂), √r₁ r₂) by the square-root method
        // (Osada et al. 2002, eq. 1); the first is implied.
        let r1 = rng.uniform_f64().sqrt();
        let r2 = rng.uniform_f64();
        let (wb, wc) = (r1 * (1.0 - r2), r1 * r2);
        frame.blend(a, b, c, wb, wc)
    }
}

/// The Morton code of `p` in `bounds`: 21 bits per axis, interleaved (x lowest).
fn morton_key(p: [f64; 3], bounds: &Box3) -> u64 {
    /// Spreads the low 21 bits of `v` to every third bit.
    fn spread(v: u64) -> u64 {
        let mut v = v & 0x1f_ffff;
        v = (v | v << 32) & 0x001f_0000_0000_ffff;
        v = (v | v << 16) & 0x001f_0000_ff00_00ff;
        v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
        v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
        v = (v | v << 2) & 0x1249_2492_4924_9249;
        v
    }
    let mut key = 0;
    for (axis, &v) in p.iter().enumerate() {
        let side = bounds.max[axis] - bounds.min[axis];
        let t = if side > 0.0 {
            (v - bounds.min[axis]) / side
        } else {
            0.0
        };
        // 2^21 cells; the conversion saturates (t is in [0, 1] up to rounding), and t = 1
        // goes to the last cell.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let cell = ((t * 2_097_152.0) as u64).min(2_097_151);
        key |= spread(cell) << axis;
    }
    key
}

/// The area of a triangle, in `f64` (half the cross product's length).
fn triangle_area([a, b, c]: [[f64; 3]; 3]) -> f64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

/// Sums of sampled distances, in the meshes' units.
#[derive(Clone, Copy, Debug)]
struct Sums {
    sum: f64,
    sum_sq: f64,
    max: f64,
}

impl Sums {
    const ZERO: Self = Self {
        sum: 0.0,
        sum_sq: 0.0,
        max: 0.0,
    };

    fn add(&mut self, d: f64) {
        self.sum += d;
        self.sum_sq += d * d;
        self.max = self.max.max(d);
    }

    fn merge(&mut self, o: &Self) {
        self.sum += o.sum;
        self.sum_sq += o.sum_sq;
        self.max = self.max.max(o.max);
    }

    #[allow(clippy::cast_precision_loss)]
    fn stats(&self, samples: usize) -> DistanceStats {
        DistanceStats {
            hausdorff: self.max,
            mean: self.sum / samples as f64,
            rms: (self.sum_sq / samples as f64).sqrt(),
            samples,
        }
    }
}

/// The distances from the samples of `from` to the surface in `to` (built over positions
/// in `frame`). Chunks of [`CHUNK`] samples run in parallel, each summed in order,
/// and the chunk sums are added in order: the same bits on any number of threads.
fn directed(
    from: &Surface<'_>,
    to: &Bvh<Triangles<'_>>,
    frame: &Frame,
    options: &DistanceOptions,
) -> Result<Sums, DistanceError> {
    let n = options.samples;
    let unscale = frame.scale.recip();
    let chunk_sums: Vec<Result<Sums, DistanceError>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|chunk| {
            let start = chunk * CHUNK;
            let mut rng = Rng::new(options.seed, from.mesh.stream());
            rng.advance((start as u64).wrapping_mul(DRAWS_PER_SAMPLE));
            let mut sums = Sums::ZERO;
            for i in start..(start + CHUNK).min(n) {
                let p = from.sample_with(&mut rng, i, n, frame);
                let hit =
                    to.closest_point(p, f32::INFINITY)
                        .ok_or(DistanceError::NoClosestPoint {
                            mesh: from.mesh,
                            sample: i,
                        })?;
                // The distance again in f64, from the f32 points, for the sums.
                let d = (hit.point.as_f64() - p.as_f64()).length();
                sums.add(d * unscale);
            }
            Ok(sums)
        })
        .collect();
    let mut total = Sums::ZERO;
    for sums in chunk_sums {
        total.merge(&sums?);
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_keys_interleave_the_axes() {
        let b = Box3 {
            min: [0.0; 3],
            max: [1.0; 3],
        };
        assert_eq!(morton_key([0.0; 3], &b), 0);
        assert_eq!(morton_key([1.0, 0.0, 0.0], &b), 0x1249_2492_4924_9249);
        assert_eq!(morton_key([0.0, 0.0, 1.0], &b), 0x1249_2492_4924_9249 << 2);
        assert_eq!(morton_key([1.0; 3], &b), (1 << 63) - 1);
        // The top bit of each axis first: x = 1/2 sorts after y, z just below 1/2.
        let below = 0.5 - 1e-9;
        assert!(morton_key([0.5, 0.0, 0.0], &b) > morton_key([below, below, below], &b));
    }

    #[test]
    fn frames_scale_out_of_range_extents_and_move_far_flat_meshes() {
        let b = |min: [f64; 3], max: [f64; 3]| Frame::for_bounds(&Box3 { min, max });
        assert!(b([0.0; 3], [1.0, 5.0, 0.0]).is_identity());
        let huge = b([0.0; 3], [3.0e30, 1.0, 0.0]);
        assert_eq!((huge.offset, huge.scale), ([0.0; 3], 2f64.powi(-101)));
        let tiny = b([0.0; 3], [1e-10, 0.0, 0.0]);
        assert_eq!((tiny.offset, tiny.scale), ([0.0; 3], 2f64.powi(34)));
        // Scaling 1e-10 up by 2^34 would carry z = 1e30 past 2^100: move to the centre.
        let far = b([0.0, 0.0, 1e30], [1e-10, 0.0, 1e30]);
        assert_eq!(
            (far.offset, far.scale),
            ([0.5e-10, 0.0, 1e30], 2f64.powi(34))
        );
        let p = far.apply([1e-10, 0.0, 1e30]);
        assert_eq!((p.y, p.z), (0.0, 0.0));
        assert!((p.x - 0.5e-10 * 2f32.powi(34)).abs() < 1e-6);
    }

    #[test]
    fn power_of_two_below_is_exact() {
        assert_eq!(power_of_two_below(1.0), 1.0);
        assert_eq!(power_of_two_below(1.5), 1.0);
        assert_eq!(power_of_two_below(0.75), 0.5);
        assert_eq!(power_of_two_below(3.0e30), 2f64.powi(101));
    }

    #[test]
    fn one_sample_per_stratum_for_equal_areas() {
        // Four unit triangles and four samples: one in each, in order.
        let pos: Vec<Point3> = (0..4)
            .flat_map(|k| {
                let x = k as f32 * 2.0;
                [
                    Point3::new(x, 0.0, 0.0),
                    Point3::new(x + 1.0, 0.0, 0.0),
                    Point3::new(x, 1.0, 0.0),
                ]
            })
            .collect();
        let tris: Vec<[u32; 3]> = (0..4).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        let s = Surface::new(&pos, &tris, MeshId::A).unwrap();
        for i in 0..4 {
            let p = s.sample(i, 4, 9, &Frame::IDENTITY);
            assert!(
                p.x >= 2.0 * i as f32 && p.x <= 2.0 * i as f32 + 1.0,
                "{p:?}"
            );
        }
    }

    #[test]
    fn zero_area_triangles_get_no_samples() {
        let pos = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(5.0, 5.0, 5.0),
        ];
        // A point triangle and a line triangle around the one real triangle.
        let tris = [[3, 3, 3], [0, 1, 2], [0, 1, 1]];
        let s = Surface::new(&pos, &tris, MeshId::B).unwrap();
        assert_eq!(s.triangles, vec![1]);
        for i in 0..1000 {
            let p = s.sample(i, 1000, 1, &Frame::IDENTITY);
            assert!(p.x >= 0.0 && p.y >= 0.0 && p.x + p.y <= 1.0 + 1e-6 && p.z == 0.0);
        }
    }
}
