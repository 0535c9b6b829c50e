//! Mesh simplification by quadric error edge collapse (Garland and Heckbert 1997).
//!
//! [`simplify`] collapses edges of a triangle mesh, cheapest first, until it reaches a face
//! count, a ratio of the faces, or an error:
//!
//! - **Quadrics.** Each vertex starts with the sum of its faces' plane quadrics, each weighted
//!   by the face's area. An open boundary edge adds the plane through it perpendicular to its
//!   face, weighted by [`SimplifyOptions::boundary_weight`] times the edge's squared length, so
//!   that boundaries stay where they are (or [`SimplifyOptions::lock_boundary`] keeps their
//!   vertices fixed).
//! - **Cost.** Collapsing edge (a, b) puts the merged vertex where `vᵀ(Q_a + Q_b)v` is least
//!   (a 3×3 solve); where that system is ill-conditioned, or its solution lies far off the
//!   edge, at the best of a, b and the midpoint. Collapses are taken from a queue sorted by
//!   that cost, in passes: each pass goes through the cheapest sixteenth of the queue (at
//!   least 256 entries) in order, skipping entries whose vertices a collapse of the pass has
//!   changed; then the edges of the changed vertices are costed afresh (in parallel) and
//!   merged into the rest of the queue. Every collapse is costed on the current quadrics and
//!   checked on the current mesh; the order departs from strictly cheapest-first only in
//!   that an edge changed during a pass waits for the next one. The queue is sorted by a
//!   radix sort on the costs' `f32` bits, stably, from entries made in vertex order, so that
//!   equal costs go in vertex order whatever the thread count. (On the Stanford bunny at
//!   10 % this gives the same RMS distance as a priority queue to 3 digits, in less than half
//!   the time.)
//! - **Error.** The error of a collapse is the distance `√(vᵀQv / w)`, `w` the total weight
//!   of the planes in `Q`: the root mean square distance from `v` to the planes of the faces
//!   merged into it. [`Simplification::error_max`] is the largest over all collapses, also
//!   given relative to the bounding box's largest extent.
//! - **What is never made.** A collapse is refused when it would make the mesh non-manifold
//!   (the link condition: the two vertices share exactly the neighbours opposite the edge, and
//!   no face pair would fold onto one another, as a tetrahedron collapsing to two faces), join
//!   two boundaries through an interior edge, turn any remaining face's normal by more than
//!   [`SimplifyOptions::max_normal_change`] or against its normal in the input (so no face
//!   ever ends up flipped), or leave a face without area.
//! - **Attributes.** Per-vertex data (uvs and normals per vertex, colours, alphas, weights) of
//!   a merged vertex is interpolated along the edge. Per-corner uvs and normals (OBJ `vt`,
//!   `vn`) are kept as they are on seams: a vertex whose corners use more than one uv or normal
//!   collapses only into another seam vertex, onto it, along the seam (its faces taking the
//!   other vertex's value on their side of the seam); a neighbour off the seam may collapse
//!   into it likewise. So seams never tear and keep their values; elsewhere a vertex has one
//!   value, interpolated like per-vertex data.
//!
//! Non-manifold vertices (separate fans touching) keep their place, and each fan around them
//! is simplified; vertices that no face uses are dropped (and counted) unless a line or point
//! uses them. Face ranges (groups, materials) keep their surviving faces. Crease tags follow
//! their vertices (dropped when their ends merge).
//!
//! **Cost.** O(n log n) for n faces. The checks of the input (duplicate faces by buckets on
//! the smallest vertex; boundary and non-manifold edges and fans from each vertex's sorted
//! link) take O(d log d) per vertex of d faces. Each collapse touches the faces around its
//! two vertices, and a collapse that would give a vertex more than [`MAX_VALENCE`] faces is
//! refused before anything is scanned, so no vertex of high valence makes the work
//! quadratic. A pass costs
//! time linear in the queue and takes at least a sixteenth of it, so the passes together
//! cost O(log n) per queue entry. The vertices are renumbered along a Morton curve (and the
//! faces after them) for the duration, so that collapses find their neighbours in the
//! cache. The quadrics, the first costs and the costs after each pass are computed in
//! parallel; the result does not depend on the thread count.

use std::cmp::Ordering;
use std::mem;

use luxel_math::{Normal3, Point2, Point3, Rgb};
use rayon::prelude::*;

use crate::connectivity::{bucket_order, UnionFind};
use crate::mesh::{
    idx, remap_ranges, Attribute, EdgeSharpness, PolyMesh, PolyMeshParts, VertexSharpness, NO_INDEX,
};
use crate::subdivision::topology::check_faces;
use crate::subdivision::SubdivisionError;

/// The most faces a vertex may have after a collapse.
pub const MAX_VALENCE: usize = 1024;

/// When to stop collapsing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimplifyTarget {
    /// At most this many faces.
    Faces(usize),
    /// At most this fraction of the faces, in `(0, 1]`.
    Ratio(f64),
    /// Collapse while the cheapest collapse's error (a distance, see the module docs) is at
    /// most this (≥ 0).
    MaxError(f64),
}

/// Options of [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct SimplifyOptions {
    /// When to stop.
    pub target: SimplifyTarget,
    /// Keep every boundary vertex where it is. Default `false`.
    pub lock_boundary: bool,
    /// The weight of the boundary planes, relative to face planes of the same area. Default
    /// 1: on the Stanford bunny (open at the base) it gives a lower RMS distance than a
    /// heavier penalty does (at 1 % of the faces 1.81e-3 of the diagonal against 2.06e-3 with
    /// 1000), and the boundaries still stay close (the Hausdorff distance falls too). Use
    /// [`Self::lock_boundary`] to keep them exactly.
    pub boundary_weight: f64,
    /// The most a remaining face's normal may turn in one collapse, in degrees (in
    /// `(0, 180]`). Default 75.
    pub max_normal_change: f64,
}

impl SimplifyOptions {
    /// Options with `target` and the defaults.
    #[must_use]
    pub fn new(target: SimplifyTarget) -> Self {
        Self {
            target,
            lock_boundary: false,
            boundary_weight: 1.0,
            max_normal_change: 75.0,
        }
    }
}

/// Why [`simplify`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The face count reached the target.
    Target,
    /// The cheapest collapse left would exceed the maximum error.
    MaxError,
    /// No collapse is left that keeps the mesh manifold and unfolded.
    NoValidCollapse,
}

/// The result of [`simplify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplification {
    /// The simplified mesh.
    pub mesh: PolyMesh,
    /// Faces of the input.
    pub faces_before: usize,
    /// Faces of the output.
    pub faces_after: usize,
    /// The largest error of a collapse (a distance in model units; 0 without collapses).
    pub error_max: f64,
    /// [`Self::error_max`] over the largest extent of the input's bounding box.
    pub error_max_relative: f64,
    /// Why it stopped.
    pub stopped: Stop,
    /// Vertices kept in place: non-manifold, on uv or normal seams, or (with
    /// [`SimplifyOptions::lock_boundary`]) on a boundary.
    pub locked_vertices: usize,
    /// Vertices of the input that no face, line or point used: not in the output.
    pub dropped_isolated_vertices: usize,
    /// The input face each output face is (faces are never made, only kept or removed,
    /// with their vertices moved): for carrying per-face data over.
    pub face_origin: Vec<u32>,
}

/// Why a mesh cannot be simplified.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimplifyError {
    /// A face is not a triangle.
    #[error(
        "simplification needs triangles, but face {face} has {corners} corners: triangulate \
         first"
    )]
    NotTriangles {
        /// The face (0-based).
        face: usize,
        /// Its corner count.
        corners: usize,
    },
    /// The mesh has a defect simplification cannot work on (a non-manifold edge, a face that
    /// repeats a vertex, a face twice).
    #[error(transparent)]
    Mesh(SubdivisionError),
    /// The target is out of range.
    #[error("{0}")]
    InvalidTarget(String),
}

/// A quadric `vᵀQv` over homogeneous points, with the total weight of its planes.
#[derive(Clone, Copy, Debug, Default)]
struct Quadric {
    /// a11 a12 a13 a14 a22 a23 a24 a33 a34 a44.
    q: [f64; 10],
    weight: f64,
}

impl Quadric {
    fn plane(n: [f64; 3], d: f64, w: f64) -> Self {
        let [a, b, c] = n;
        Self {
            q: [
                w * a * a,
                w * a * b,
                w * a * c,
                w * a * d,
                w * b * b,
                w * b * c,
                w * b * d,
                w * c * c,
                w * c * d,
                w * d * d,
            ],
            weight: w,
        }
    }

    fn add(&self, o: &Self) -> Self {
        let mut q = self.q;
        for (a, b) in q.iter_mut().zip(o.q) {
            *a += b;
        }
        Self {
            q,
            weight: self.weight + o.weight,
        }
    }

    fn eval(&self, v: [f64; 3]) -> f64 {
        let [x, y, z] = v;
        let q = &self.q;
        let e = q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9];
        e.max(0.0)
    }

    /// The point minimizing the quadric, where the 3×3 system is well conditioned.
    fn optimum(&self) -> Option<[f64; 3]> {
        let q = &self.q;
        let (a, b, c, d, e, f) = (q[0], q[1], q[2], q[4], q[5], q[7]);
        // Cofactors of the symmetric matrix [a b c; b d e; c e f].
        let (c00, c01, c02) = (d * f - e * e, c * e - b * f, b * e - c * d);
        let det = a * c00 + b * c01 + c * c02;
        // (The matrix is a sum of plane quadrics, positive semi-definite, so no entry exceeds
        // the largest diagonal one.)
        let norm = a.max(d).max(f);
        // (Written so that a NaN determinant also fails.)
        if det.abs().partial_cmp(&(1e-10 * norm * norm * norm)) != Some(Ordering::Greater) {
            return None;
        }
        let (c11, c12, c22) = (a * f - c * c, b * c - a * e, a * d - b * b);
        let r = [-q[3], -q[6], -q[8]];
        let inv = 1.0 / det;
        let v = [
            (c00 * r[0] + c01 * r[1] + c02 * r[2]) * inv,
            (c01 * r[0] + c11 * r[1] + c12 * r[2]) * inv,
            (c02 * r[0] + c12 * r[1] + c22 * r[2]) * inv,
        ];
        v.iter().all(|x| x.is_finite()).then_some(v)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A queued collapse of `a` into `b` at `v`, valid while both vertices are at the versions
/// it was made at.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    cost: f64,
    a: u32,
    b: u32,
    va: u32,
    vb: u32,
    v: [f64; 3],
    error: f64,
}

/// A [`Candidate`] in the queue: its cost and vertices only, packed in one `u128`. From the
/// top: the cost as `f32` bits (costs are at least 0, so their bits order as the costs do;
/// see [`sort_by_cost`] for the order of ties), `a`, `b`, and the low 16 bits of the two
/// vertices' versions when queued. An entry is stale when either version differs; one that
/// moved on by a multiple of 65,536 would pass as current, which is harmless: the collapse
/// is computed afresh from the current quadrics. The position is computed again when an
/// entry comes out valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Queued(u128);

/// The versions of two vertices as [`Queued`] stores them.
#[inline]
fn pack_versions(va: u32, vb: u32) -> u32 {
    (va & 0xffff) | (vb << 16)
}

impl From<&Candidate> for Queued {
    fn from(c: &Candidate) -> Self {
        // (Without the sign bit: a cost of -0 orders as 0.)
        let cost = (c.cost as f32).to_bits() & 0x7fff_ffff;
        Self(
            (u128::from(cost) << 96)
                | (u128::from(c.a) << 64)
                | (u128::from(c.b) << 32)
                | u128::from(pack_versions(c.va, c.vb)),
        )
    }
}

impl Queued {
    /// The cost as `f32` bits.
    #[inline]
    fn cost_bits(self) -> u32 {
        (self.0 >> 96) as u32
    }

    #[inline]
    fn a(self) -> u32 {
        (self.0 >> 64) as u32
    }

    #[inline]
    fn b(self) -> u32 {
        (self.0 >> 32) as u32
    }

    #[inline]
    fn versions(self) -> u32 {
        self.0 as u32
    }
}

/// Sorts queue entries by cost, stably: a radix sort on the cost's `f32` bits (three passes
/// of 11 bits, linear time). Entries are made in index order (by the vertex whose edges they
/// are, then the other end), so ties in cost keep that order, whatever the thread count. The
/// tie order matters: among the many collapses of equal cost on a flat region, an arbitrary
/// order can leave more triangles at zero error than index order does.
fn sort_by_cost(v: &mut Vec<Queued>) {
    if v.len() < 64 {
        v.sort_by_key(|e| e.cost_bits());
        return;
    }
    let mut from = mem::take(v);
    let mut to = vec![Queued(0); from.len()];
    for shift in [0, 11, 22] {
        let mut at = [0u32; 2048];
        let digit = |e: &Queued| ((e.cost_bits() >> shift) & 0x7ff) as usize;
        for e in &from {
            at[digit(e)] += 1;
        }
        let mut sum = 0;
        for x in &mut at {
            (*x, sum) = (sum, sum + *x);
        }
        for e in &from {
            let d = digit(e);
            to[at[d] as usize] = *e;
            at[d] += 1;
        }
        mem::swap(&mut from, &mut to);
    }
    *v = from;
}

/// A pass takes the cheapest 1 in `BATCH_DIVISOR` entries of the queue (see the module
/// docs).
const BATCH_DIVISOR: usize = 16;

/// The fewest entries a pass takes, so that a short queue ends in few passes.
const MIN_BATCH: usize = 256;

/// [`State::meta`] flags above the version bits.
const FIXED: u32 = 1 << 24;
const SEAM: u32 = 1 << 25;
const BOUNDARY: u32 = 1 << 26;
const DEAD: u32 = 1 << 27;
const CHANGED: u32 = 1 << 28;
const VERSION: u32 = (1 << 24) - 1;

/// A vertex during simplification: what costing a collapse reads, in two cache lines.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Vert {
    q: Quadric,
    p: [f64; 3],
    /// Its live faces: `lists[start..start + len]`, room for `cap`.
    start: u32,
    len: u32,
    cap: u32,
}

/// What the faces around each vertex say about it, found from its face list alone: the
/// number of its fans (faces joined through shared edges at the vertex; more than one is a
/// non-manifold vertex), its boundary edges (an edge of one face), and edges of three or
/// more faces (non-manifold, refused). O(d log d) per vertex of d faces, in parallel.
struct VertexLinks {
    non_manifold: Vec<bool>,
    /// Each boundary edge once, from its smaller vertex: (smaller, larger, its face).
    boundary: Vec<[u32; 3]>,
    /// Each edge of more than two faces once: (smaller, larger, its faces).
    bad: Vec<(u32, u32, Vec<u32>)>,
}

impl VertexLinks {
    fn new(verts: &[Vert], lists: &[u32], tris: &[[u32; 3]]) -> Self {
        struct One {
            fans: usize,
            boundary: Vec<[u32; 3]>,
            bad: Vec<(u32, u32, Vec<u32>)>,
        }
        let per: Vec<One> = verts
            .par_iter()
            .enumerate()
            .map_init(
                || (Vec::new(), UnionFind::new(0)),
                |(ends, fans): &mut (Vec<(u32, u32)>, UnionFind), (v, x)| {
                    let faces = &lists[x.start as usize..(x.start + x.len) as usize];
                    let v = idx(v);
                    // (other end, position of the face in the list) for both edges at v.
                    ends.clear();
                    for (i, &f) in faces.iter().enumerate() {
                        for w in tris[f as usize] {
                            if w != v {
                                ends.push((w, idx(i)));
                            }
                        }
                    }
                    ends.sort_unstable();
                    fans.reset(faces.len());
                    let mut one = One {
                        fans: faces.len(),
                        boundary: Vec::new(),
                        bad: Vec::new(),
                    };
                    for run in ends.chunk_by(|p, q| p.0 == q.0) {
                        let w = run[0].0;
                        match run.len() {
                            1 if v < w => one.boundary.push([v, w, faces[run[0].1 as usize]]),
                            // (Joining two fans makes one fewer.)
                            2 if fans.union(run[0].1, run[1].1) => one.fans -= 1,
                            n if n > 2 && v < w => one.bad.push((
                                v,
                                w,
                                run.iter().map(|&(_, i)| faces[i as usize]).collect(),
                            )),
                            _ => {}
                        }
                    }
                    one
                },
            )
            .collect();
        let mut links = Self {
            non_manifold: per.iter().map(|o| o.fans > 1).collect(),
            boundary: Vec::new(),
            bad: Vec::new(),
        };
        for o in per {
            links.boundary.extend(o.boundary);
            links.bad.extend(o.bad);
        }
        links
    }

    /// The edge of more than two faces that comes first in the input's numbering (smaller
    /// vertex, then larger), with its faces in increasing order, in the input's numbering.
    fn bad_edge(&self, old_vertex: &[u32], old_face: &[u32]) -> Option<(u32, u32, Vec<usize>)> {
        self.bad
            .iter()
            .map(|(a, b, faces)| {
                let (a, b) = (old_vertex[*a as usize], old_vertex[*b as usize]);
                let mut faces: Vec<usize> = faces
                    .iter()
                    .map(|&f| old_face[f as usize] as usize)
                    .collect();
                faces.sort_unstable();
                (a.min(b), a.max(b), faces)
            })
            .min()
    }
}

/// Vertices renumbered along a Morton curve and faces by their first vertex, so that
/// what is near on the surface is near in memory; collapses then hit the cache.
struct Order {
    /// The new index of each old vertex.
    new_vertex: Vec<u32>,
    /// The old index of each new vertex.
    old_vertex: Vec<u32>,
    /// The old index of each new face.
    old_face: Vec<u32>,
}

impl Order {
    fn new(positions: &[Point3], corners: &[u32]) -> Self {
        let nv = positions.len();
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in positions {
            for (i, x) in [p.x, p.y, p.z].into_iter().enumerate() {
                lo[i] = lo[i].min(x);
                hi[i] = hi[i].max(x);
            }
        }
        let scale = (0..3)
            .map(|i| hi[i] - lo[i])
            .fold(0f32, f32::max)
            .max(f32::MIN_POSITIVE);
        // 21 bits an axis, interleaved.
        let spread = |x: f32| {
            let mut v = u64::from((x * 2_097_151.0) as u32 & 0x1f_ffff);
            v = (v | v << 32) & 0x1f_0000_0000_ffff;
            v = (v | v << 16) & 0x1f_0000_ff00_00ff;
            v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
            v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
            (v | v << 2) & 0x1249_2492_4924_9249
        };
        let mut keys: Vec<(u64, u32)> = positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let c = [p.x, p.y, p.z];
                let k = (0..3).fold(0u64, |k, j| k | spread((c[j] - lo[j]) / scale) << j);
                (k, idx(i))
            })
            .collect();
        keys.par_sort_unstable();
        let old_vertex: Vec<u32> = keys.iter().map(|&(_, v)| v).collect();
        let mut new_vertex = vec![0u32; nv];
        for (n, &o) in old_vertex.iter().enumerate() {
            new_vertex[o as usize] = idx(n);
        }
        // Faces by their smallest new vertex (a counting sort, stable).
        let first: Vec<u32> = corners
            .chunks_exact(3)
            .map(|t| t.iter().map(|&v| new_vertex[v as usize]).min().unwrap_or(0))
            .collect();
        let (old_face, _) = bucket_order(&first, nv);
        Self {
            new_vertex,
            old_vertex,
            old_face,
        }
    }
}

/// What one collapse attempt came to.
enum Attempt {
    Collapsed,
    Refused,
    Stop(Stop),
}

/// The mesh being simplified, in [`Order`]'s numbering.
struct State {
    verts: Vec<Vert>,
    /// Each vertex's version (low 24 bits, wrapping) and flags: apart from [`Vert`], so that
    /// checking queue entries for staleness stays in the cache.
    meta: Vec<u32>,
    /// The face lists of the vertices (see [`Vert::start`]).
    lists: Vec<u32>,
    /// The words of `lists` no vertex uses.
    abandoned: usize,
    tris: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    alive_faces: usize,
    /// Each face's normal in the input: no collapse may turn a face against it.
    normals0: Vec<[f32; 3]>,
    /// The attribute index of every face corner (uvs, normals), kept up to date at seam
    /// vertices (elsewhere a vertex has one value, `corner_value`).
    corner_index: [Option<Vec<u32>>; 2],
    corner_value: [Vec<u32>; 2],
    data: VertexData,
    values_uv: Vec<Point2>,
    values_n: Vec<Normal3>,
    /// The vertex each removed vertex went into.
    rep: Vec<u32>,
    cos_limit: f64,
    max_error: f64,
    error_max: f64,
    collapses: usize,
    mark: Vec<u32>,
    stamp: u32,
    scratch: Vec<u32>,
    changed: Vec<u32>,
}

impl State {
    #[inline]
    fn has(&self, v: usize, flag: u32) -> bool {
        self.meta[v] & flag != 0
    }

    #[inline]
    fn version(&self, v: usize) -> u32 {
        self.meta[v] & VERSION
    }

    /// The faces of `v`.
    #[inline]
    fn faces(&self, v: usize) -> &[u32] {
        let x = &self.verts[v];
        &self.lists[x.start as usize..(x.start + x.len) as usize]
    }

    /// Removes face `f` from the list of `v`.
    fn unlist(&mut self, v: usize, f: u32) {
        let (s, n) = (self.verts[v].start as usize, self.verts[v].len as usize);
        let list = &mut self.lists[s..s + n];
        if let Some(i) = list.iter().position(|&g| g == f) {
            list.swap(i, n - 1);
            self.verts[v].len -= 1;
        }
    }

    /// Appends `faces` to the list of `v`, moving it to the end of the lists when full.
    fn append(&mut self, v: usize, faces: &[u32]) {
        let x = self.verts[v];
        let need = x.len as usize + faces.len();
        if need > x.cap as usize {
            let cap = (2 * need).max(8);
            let start = self.lists.len();
            self.lists
                .extend_from_within(x.start as usize..(x.start + x.len) as usize);
            self.lists.resize(start + cap, NO_INDEX);
            self.verts[v].start = idx(start);
            self.verts[v].cap = idx(cap);
            self.abandoned += x.cap as usize;
        }
        let s = (self.verts[v].start + self.verts[v].len) as usize;
        self.lists[s..s + faces.len()].copy_from_slice(faces);
        self.verts[v].len = idx(need);
    }

    /// Rewrites the lists contiguously once the space left behind (by lists that moved, and
    /// by removed vertices) outgrows the space in use.
    fn compact_lists(&mut self) {
        if self.abandoned <= self.lists.len() / 2 + 1024 {
            return;
        }
        let mut lists = Vec::with_capacity(self.lists.len() - self.abandoned);
        for (v, &m) in self.verts.iter_mut().zip(&self.meta) {
            if m & DEAD != 0 {
                (v.start, v.len, v.cap) = (0, 0, 0);
                continue;
            }
            let s = v.start as usize;
            v.start = idx(lists.len());
            lists.extend_from_slice(&self.lists[s..s + v.len as usize]);
            lists.resize(lists.len() + (v.cap - v.len) as usize, NO_INDEX);
        }
        self.lists = lists;
        self.abandoned = 0;
    }

    fn next_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.fill(0);
            self.stamp = 1;
        }
        self.stamp
    }

    /// The collapse of edge (x, y): which vertex goes, where the other ends up, its cost.
    fn candidate(&self, x: u32, y: u32) -> Option<Candidate> {
        let (vx, vy) = (&self.verts[x as usize], &self.verts[y as usize]);
        let (mx, my) = (self.meta[x as usize], self.meta[y as usize]);
        let (fx, fy) = (mx & FIXED != 0, my & FIXED != 0);
        let (sx, sy) = (mx & SEAM != 0, my & SEAM != 0);
        // A seam vertex goes only into another seam vertex.
        if (fy && (fx || (sx && !sy))) || (fx && sy && !sx) {
            return None;
        }
        let q = vx.q.add(&vy.q);
        let (px, py) = (vx.p, vy.p);
        let (a, b, v) = if fx || (sx && !sy) {
            (y, x, px)
        } else if fy || (sy && !sx) {
            (x, y, py)
        } else if sx {
            // Both on seams: onto whichever end costs less.
            if q.eval(px) <= q.eval(py) {
                (y, x, px)
            } else {
                (x, y, py)
            }
        } else {
            let mid = [0, 1, 2].map(|i| 0.5 * (px[i] + py[i]));
            let edge2 = dot(sub(py, px), sub(py, px));
            let v = q
                .optimum()
                .filter(|v| dot(sub(*v, mid), sub(*v, mid)) <= 4.0 * edge2)
                .unwrap_or_else(|| {
                    let mut best = (q.eval(mid), mid);
                    for c in [px, py] {
                        let e = q.eval(c);
                        if e < best.0 {
                            best = (e, c);
                        }
                    }
                    best.1
                });
            // Keep the vertex with more faces: fewer faces move.
            if vx.len > vy.len {
                (y, x, v)
            } else {
                (x, y, v)
            }
        };
        let cost = q.eval(v);
        let error = if q.weight > 0.0 {
            (cost / q.weight).sqrt()
        } else {
            0.0
        };
        Some(Candidate {
            cost,
            a,
            b,
            va: self.version(a as usize),
            vb: self.version(b as usize),
            v,
            error,
        })
    }

    /// Whether a queued entry still describes the current vertices.
    #[inline]
    fn current(&self, e: &Queued) -> bool {
        let (ma, mb) = (self.meta[e.a() as usize], self.meta[e.b() as usize]);
        (ma | mb) & DEAD == 0 && pack_versions(ma & VERSION, mb & VERSION) == e.versions()
    }

    /// Collapses the edge of queue entry `e` if it is current and allowed.
    #[allow(clippy::too_many_lines)]
    fn attempt(&mut self, e: &Queued) -> Attempt {
        if !self.current(e) {
            return Attempt::Refused;
        }
        // Current: the quadrics are as they were, so this is the same collapse again.
        let Some(mut c) = self.candidate(e.a(), e.b()) else {
            return Attempt::Refused;
        };
        if c.error > self.max_error {
            return Attempt::Stop(Stop::MaxError);
        }
        let (mut a, mut b) = (c.a as usize, c.b as usize);
        // Bounded work: a merged vertex of too many faces is refused before any scan.
        if (self.verts[a].len + self.verts[b].len) as usize > MAX_VALENCE {
            return Attempt::Refused;
        }
        // The faces on the edge and the vertices opposite it.
        let mut shared = [u32::MAX; 2];
        let mut opposite = [u32::MAX; 2];
        let mut k = 0;
        for &f in self.faces(a) {
            let t = self.tris[f as usize];
            if t.contains(&c.b) {
                if k < 2 {
                    shared[k] = f;
                    opposite[k] = *t
                        .iter()
                        .find(|&&w| w != c.a && w != c.b)
                        .unwrap_or(&u32::MAX);
                }
                k += 1;
            }
        }
        if k == 0 || k > 2 {
            return Attempt::Refused;
        }
        // The vertex that goes must have faces beyond the edge's, or the collapse would
        // take the last faces of a fan (at a non-manifold vertex) or a whole component: keep
        // it and remove the other, if that one may go.
        if self.verts[a].len as usize == k {
            if self.has(b, FIXED)
                || (self.has(b, SEAM) && !self.has(a, SEAM))
                || self.verts[b].len as usize == k
            {
                return Attempt::Refused;
            }
            std::mem::swap(&mut c.a, &mut c.b);
            std::mem::swap(&mut a, &mut b);
        }
        // Two boundaries joined through an interior edge would pinch the surface.
        if k == 2 && self.has(a, BOUNDARY) && self.has(b, BOUNDARY) {
            return Attempt::Refused;
        }
        if !self.link_condition(a, b, k) {
            return Attempt::Refused;
        }
        let Some(side_map) = self.seam_sides(a, b, &shared[..k]) else {
            return Attempt::Refused;
        };
        // No two faces may fold onto one another (a tetrahedron's last collapse).
        if k == 2 {
            let (p, q) = (opposite[0], opposite[1]);
            let has = |v: usize, x: u32| {
                self.faces(v).iter().any(|&f| {
                    let t = &self.tris[f as usize];
                    !shared.contains(&f) && t.contains(&p) && t.contains(&x)
                })
            };
            if has(a, q) && has(b, q) {
                return Attempt::Refused;
            }
        }
        if !(self.keeps_normals(a, c.v, &shared) && self.keeps_normals(b, c.v, &shared)) {
            return Attempt::Refused;
        }
        self.collapse(&c, &shared[..k], &opposite[..k], &side_map);
        Attempt::Collapsed
    }

    /// The link condition: `a` and `b` share exactly the `k` vertices opposite their edge.
    fn link_condition(&mut self, a: usize, b: usize, k: usize) -> bool {
        let in_a = self.next_stamp();
        for i in 0..self.verts[a].len as usize {
            let f = self.lists[self.verts[a].start as usize + i];
            for w in self.tris[f as usize] {
                self.mark[w as usize] = in_a;
            }
        }
        let seen = self.next_stamp();
        let mut common = 0;
        for i in 0..self.verts[b].len as usize {
            let f = self.lists[self.verts[b].start as usize + i];
            for w in self.tris[f as usize] {
                let m = self.mark[w as usize];
                if m == seen || w as usize == a || w as usize == b {
                    continue;
                }
                if m == in_a {
                    common += 1;
                }
                self.mark[w as usize] = seen;
            }
        }
        common == k
    }

    /// Into a seam vertex `b`: each face that moves takes `b`'s value on its side of the
    /// seam, read off the edge's face on that side (the maps (value at `a`, value at `b`)
    /// per attribute and edge face). `None` refuses the collapse: a face whose side has no
    /// edge face (a junction of seams, or the seam leaving elsewhere).
    fn seam_sides(&self, a: usize, b: usize, shared: &[u32]) -> Option<SideMap> {
        let mut side_map = [[(NO_INDEX, NO_INDEX); 2]; 2];
        if !self.has(b, SEAM) {
            return Some(side_map);
        }
        let k = shared.len();
        for (kk, ids) in self.corner_index.iter().enumerate() {
            let Some(ids) = ids else { continue };
            let at = |f: u32, v: usize| {
                let j = self.tris[f as usize]
                    .iter()
                    .position(|&w| w as usize == v)
                    .unwrap_or(0);
                ids[3 * f as usize + j]
            };
            for (m, &f) in side_map[kk].iter_mut().zip(shared) {
                *m = (at(f, a), at(f, b));
            }
            if k == 2
                && side_map[kk][0].0 == side_map[kk][1].0
                && side_map[kk][0].1 != side_map[kk][1].1
            {
                return None;
            }
            let mapped = |u: u32| side_map[kk][..k].iter().any(|&(x, _)| x == u);
            if self
                .faces(a)
                .iter()
                .any(|&f| !shared.contains(&f) && !mapped(at(f, a)))
            {
                return None;
            }
        }
        Some(side_map)
    }

    /// Whether moving `v` to `to` keeps every face of `v` off the edge unflipped, unfolded
    /// and with area: never against the face's normal in the input (however many collapses
    /// turned it), never by more than the limit in one collapse.
    fn keeps_normals(&self, v: usize, to: [f64; 3], shared: &[u32; 2]) -> bool {
        let pv = self.verts[v].p;
        let cos = self.cos_limit;
        self.faces(v).iter().all(|&f| {
            if shared.contains(&f) {
                return true;
            }
            // The face from `v` on (a rotation, so the same normal), and its far edge.
            let t = self.tris[f as usize];
            let (x, y) = if t[0] as usize == v {
                (t[1], t[2])
            } else if t[1] as usize == v {
                (t[2], t[0])
            } else {
                (t[0], t[1])
            };
            let (px, py) = (self.verts[x as usize].p, self.verts[y as usize].p);
            let e = sub(py, px);
            let n0 = cross(sub(px, pv), e);
            let n1 = cross(sub(px, to), e);
            let n = self.normals0[f as usize].map(f64::from);
            if dot(n, n) > 0.0 && dot(n, n1) <= 0.0 {
                return false;
            }
            // With squared lengths: |n1| > 1e-12 |n0| and n0·n1 >= cos |n0| |n1|.
            let (s0, s1) = (dot(n0, n0), dot(n1, n1));
            if s0 == 0.0 {
                return true;
            }
            let d = dot(n0, n1);
            let bound = cos * cos * s0 * s1;
            s1 > 1e-24 * s0
                && if cos >= 0.0 {
                    d >= 0.0 && d * d >= bound
                } else {
                    d >= 0.0 || d * d <= bound
                }
        })
    }

    /// Collapses `c.a` into `c.b`.
    fn collapse(&mut self, c: &Candidate, shared: &[u32], opposite: &[u32], side_map: &SideMap) {
        let (a, b) = (c.a as usize, c.b as usize);
        let k = shared.len();
        for (&f, &o) in shared.iter().zip(opposite) {
            self.face_alive[f as usize] = false;
            self.alive_faces -= 1;
            self.unlist(o as usize, f);
            self.unlist(b, f);
        }
        let seam_b = self.has(b, SEAM);
        let mut moved = std::mem::take(&mut self.scratch);
        moved.clear();
        for i in 0..self.verts[a].len as usize {
            let f = self.lists[self.verts[a].start as usize + i];
            if shared.contains(&f) {
                continue;
            }
            let fi = f as usize;
            for j in 0..3 {
                if self.tris[fi][j] != c.a {
                    continue;
                }
                self.tris[fi][j] = c.b;
                if seam_b {
                    for (ids, map) in self.corner_index.iter_mut().zip(side_map) {
                        if let Some(ids) = ids {
                            let u = ids[3 * fi + j];
                            if let Some(&(_, to)) = map[..k].iter().find(|&&(x, _)| x == u) {
                                ids[3 * fi + j] = to;
                            }
                        }
                    }
                }
            }
            moved.push(f);
        }
        self.append(b, &moved);
        self.scratch = moved;
        self.verts[a].len = 0;
        self.abandoned += self.verts[a].cap as usize;
        self.verts[a].cap = 0;
        // Interpolate the per-vertex data along the edge.
        let (pa, pb) = (self.verts[a].p, self.verts[b].p);
        let d = sub(pa, pb);
        let len2 = dot(d, d);
        let t = if len2 > 0.0 {
            (dot(sub(c.v, pb), d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let s = self.data.stride;
        for j in 0..s {
            let (x, y) = (self.data.rows[a * s + j], self.data.rows[b * s + j]);
            self.data.rows[b * s + j] = (1.0 - t) * y + t * x;
        }
        if !seam_b {
            // (At a seam vertex its corners keep their own values, set above.)
            let lists: [&mut dyn AttrValues; 2] = [&mut self.values_uv, &mut self.values_n];
            for (k, vals) in lists.into_iter().enumerate() {
                let (ia, ib) = (self.corner_value[k][a], self.corner_value[k][b]);
                if self.corner_index[k].is_some() && ia != NO_INDEX && ib != NO_INDEX && ia != ib {
                    self.corner_value[k][b] = vals.push_lerp(ib, ia, t);
                } else if ib == NO_INDEX {
                    self.corner_value[k][b] = ia;
                }
            }
        }
        let qa = self.verts[a].q;
        let vb = &mut self.verts[b];
        vb.p = c.v;
        vb.q = qa.add(&vb.q);
        let (ma, mb) = (self.meta[a], self.meta[b]);
        self.meta[b] = (mb & !VERSION) | ((mb + 1) & VERSION) | (ma & BOUNDARY) | CHANGED;
        self.meta[a] |= DEAD;
        self.rep[a] = c.b;
        self.error_max = self.error_max.max(c.error);
        self.collapses += 1;
        self.changed.push(c.b);
    }

    /// The queue entries of the edges from each vertex of `of` to those neighbours `w` for
    /// which `keep(v, w)`, in the order of `of` and then of `w` (whatever the thread count).
    fn edge_entries(&self, of: &[u32], keep: impl Fn(u32, u32) -> bool + Sync) -> Vec<Queued> {
        of.par_iter()
            .fold(
                || (Vec::new(), Vec::new()),
                |(mut out, mut around): (Vec<Queued>, Vec<u32>), &b| {
                    if self.has(b as usize, DEAD) {
                        return (out, around);
                    }
                    around.clear();
                    around.extend(
                        self.faces(b as usize)
                            .iter()
                            .flat_map(|&f| self.tris[f as usize])
                            .filter(|&w| w != b && keep(b, w)),
                    );
                    around.sort_unstable();
                    around.dedup();
                    // Start every neighbour's loads before costing any: the misses overlap.
                    for &w in &around {
                        let x = &self.verts[w as usize];
                        std::hint::black_box((x.q.q[0], x.p[0]));
                    }
                    out.extend(
                        around
                            .iter()
                            .filter_map(|&w| self.candidate(b, w).map(|c| Queued::from(&c))),
                    );
                    (out, around)
                },
            )
            .map(|(out, _)| out)
            .reduce(Vec::new, |mut x, mut y| {
                x.append(&mut y);
                x
            })
    }

    /// The queue entries of the edges of the vertices changed in the last pass, in queue
    /// order; clears their [`CHANGED`] flags.
    fn fresh_entries(&mut self) -> Vec<Queued> {
        // In index order, so that ties in cost keep index order (see [`sort_by_cost`]).
        self.changed.sort_unstable();
        let this = &*self;
        let mut fresh = this.edge_entries(&this.changed, |b, w| {
            !(this.has(w as usize, CHANGED) && w < b)
        });
        sort_by_cost(&mut fresh);
        for &b in &self.changed {
            self.meta[b as usize] &= !CHANGED;
        }
        self.changed.clear();
        fresh
    }
}

/// Per attribute (uvs, normals) and edge face: (value at the removed vertex, value at the
/// kept one); see [`State::seam_sides`].
type SideMap = [[(u32, u32); 2]; 2];

/// Per-vertex data interpolated on collapse: one row of `f64`s per vertex.
struct VertexData {
    stride: usize,
    rows: Vec<f64>,
}

/// Simplifies a triangle mesh; see the [module docs](self).
///
/// # Errors
/// [`SimplifyError::NotTriangles`], [`SimplifyError::Mesh`] (a non-manifold edge, a face
/// that repeats a vertex, a face twice), [`SimplifyError::InvalidTarget`] (a ratio outside
/// (0, 1], a face count above the mesh's, a negative or NaN error, a normal change outside
/// (0, 180], a negative boundary weight).
pub fn simplify(
    mesh: &PolyMesh,
    options: &SimplifyOptions,
) -> Result<Simplification, SimplifyError> {
    simplify_with_progress(mesh, options, &mut |_| {})
}

/// [`simplify`], calling `progress(faces)` with the current face count every 4,096 collapses,
/// for a progress display.
///
/// # Errors
/// As [`simplify`].
#[allow(clippy::too_many_lines)]
pub fn simplify_with_progress(
    mesh: &PolyMesh,
    options: &SimplifyOptions,
    progress: &mut dyn FnMut(usize),
) -> Result<Simplification, SimplifyError> {
    let nf = mesh.num_faces();
    if let Some((face, f)) = mesh.faces().enumerate().find(|(_, f)| f.len() != 3) {
        return Err(SimplifyError::NotTriangles {
            face,
            corners: f.len(),
        });
    }
    let target_faces = match options.target {
        SimplifyTarget::Faces(n) if n > nf => {
            return Err(SimplifyError::InvalidTarget(format!(
                "the target of {n} faces is more than the mesh's {nf}"
            )))
        }
        SimplifyTarget::Faces(n) => n,
        SimplifyTarget::Ratio(r) if r > 0.0 && r <= 1.0 => (r * nf as f64).round() as usize,
        SimplifyTarget::Ratio(r) => {
            return Err(SimplifyError::InvalidTarget(format!(
                "the ratio must be in (0, 1], not {r}"
            )))
        }
        SimplifyTarget::MaxError(e) if e >= 0.0 => 0,
        SimplifyTarget::MaxError(e) => {
            return Err(SimplifyError::InvalidTarget(format!(
                "the maximum error must be at least 0, not {e}"
            )))
        }
    };
    let max_error = match options.target {
        SimplifyTarget::MaxError(e) => e,
        _ => f64::INFINITY,
    };
    if !(options.max_normal_change > 0.0 && options.max_normal_change <= 180.0) {
        return Err(SimplifyError::InvalidTarget(format!(
            "the normal change must be in (0, 180] degrees, not {}",
            options.max_normal_change
        )));
    }
    if !(options.boundary_weight >= 0.0 && options.boundary_weight.is_finite()) {
        return Err(SimplifyError::InvalidTarget(format!(
            "the boundary weight must be finite and at least 0, not {}",
            options.boundary_weight
        )));
    }
    let nv = mesh.num_vertices();
    let corners = mesh.corner_positions();
    check_faces(mesh.face_starts(), corners).map_err(SimplifyError::Mesh)?;

    // Seam vertices (a uv or normal seam) keep their per-corner values: they collapse only
    // into another seam vertex, onto it. Elsewhere a vertex has one value per attribute.
    let corner_attrs = [mesh.uvs().corner_indices(), mesh.normals().corner_indices()];
    let mut seam = vec![false; nv];
    let mut corner_value_old = [vec![NO_INDEX; nv], vec![NO_INDEX; nv]];
    for (k, ids) in corner_attrs.iter().enumerate() {
        let Some(ids) = ids else { continue };
        let mut seen = vec![false; nv];
        for (c, &v) in corners.iter().enumerate() {
            let v = v as usize;
            if !seen[v] {
                seen[v] = true;
                corner_value_old[k][v] = ids[c];
            } else if corner_value_old[k][v] != ids[c] {
                seam[v] = true;
            }
        }
    }

    // From here on in the cache-friendly order.
    let order = Order::new(mesh.positions(), corners);
    let (nvx, ofx) = (&order.new_vertex, &order.old_face);
    let pos: Vec<[f64; 3]> = order
        .old_vertex
        .iter()
        .map(|&o| {
            let p = mesh.positions()[o as usize];
            [p.x, p.y, p.z].map(f64::from)
        })
        .collect();
    let tris: Vec<[u32; 3]> = ofx
        .iter()
        .map(|&f| {
            let c = &corners[3 * f as usize..3 * f as usize + 3];
            [c[0], c[1], c[2]].map(|v| nvx[v as usize])
        })
        .collect();
    let corner_index: [Option<Vec<u32>>; 2] = corner_attrs.map(|a| {
        a.map(|ids| {
            ofx.iter()
                .flat_map(|&f| ids[3 * f as usize..3 * f as usize + 3].iter().copied())
                .collect()
        })
    });
    let corner_value =
        corner_value_old.map(|old| order.old_vertex.iter().map(|&o| old[o as usize]).collect());

    // The face lists, each with room to grow to twice its size.
    let mut verts = vec![Vert::default(); nv];
    let mut meta = vec![0u32; nv];
    for t in &tris {
        for &v in t {
            verts[v as usize].len += 1;
        }
    }
    let mut start = 0u32;
    for v in &mut verts {
        v.start = start;
        v.cap = 2 * v.len;
        start += v.cap;
        v.len = 0;
    }
    let mut lists = vec![NO_INDEX; start as usize];
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            let x = &mut verts[v as usize];
            lists[(x.start + x.len) as usize] = idx(f);
            x.len += 1;
        }
    }
    // Each face's unit normal, offset and area; the quadrics are the area-weighted face
    // planes, summed in parallel per vertex over its faces.
    let planes: Vec<([f64; 3], f64, f64)> = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let len = dot(n, n).sqrt();
            if len > 0.0 {
                let n = n.map(|x| x / len);
                (n, -dot(n, a), 0.5 * len)
            } else {
                ([0.0; 3], 0.0, 0.0)
            }
        })
        .collect();
    verts.par_iter_mut().enumerate().for_each(|(v, x)| {
        x.p = pos[v];
        for &f in &lists[x.start as usize..(x.start + x.len) as usize] {
            let (n, d, w) = planes[f as usize];
            x.q = x.q.add(&Quadric::plane(n, d, w));
        }
    });
    let normals0: Vec<[f32; 3]> = planes.iter().map(|p| p.0.map(|x| x as f32)).collect();
    drop(planes);
    // Each vertex's fans and boundary edges; an edge of three or more faces is refused.
    let links = VertexLinks::new(&verts, &lists, &tris);
    if let Some((lo, hi, faces)) = links.bad_edge(&order.old_vertex, ofx) {
        return Err(SimplifyError::Mesh(SubdivisionError::NonManifoldEdge {
            vertices: [lo, hi],
            faces,
        }));
    }
    // Boundary planes, and which vertices are on a boundary.
    for &[a, b, f] in &links.boundary {
        let (a, b, f) = (a as usize, b as usize, f as usize);
        meta[a] |= BOUNDARY;
        meta[b] |= BOUNDARY;
        let t = tris[f].map(|v| pos[v as usize]);
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let (pa, pb) = (pos[a], pos[b]);
        let d = sub(pb, pa);
        let m = cross(d, n);
        let len = dot(m, m).sqrt();
        if len > 0.0 && options.boundary_weight > 0.0 {
            let m = m.map(|x| x / len);
            let q = Quadric::plane(m, -dot(m, pa), options.boundary_weight * dot(d, d));
            verts[a].q = verts[a].q.add(&q);
            verts[b].q = verts[b].q.add(&q);
        }
    }
    // Fixed vertices keep their place (non-manifold; boundary with lock_boundary): a neighbour
    // may collapse into one, never it into a neighbour.
    let mut locked_vertices = 0;
    for ((m, &o), &nm) in meta
        .iter_mut()
        .zip(&order.old_vertex)
        .zip(&links.non_manifold)
    {
        let o = o as usize;
        if nm || (options.lock_boundary && *m & BOUNDARY != 0) {
            *m |= FIXED;
        }
        if seam[o] {
            *m |= SEAM;
        }
        if *m & (FIXED | SEAM) != 0 {
            locked_vertices += 1;
        }
    }
    let extent = {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in &tris {
            for &v in t {
                for i in 0..3 {
                    lo[i] = lo[i].min(pos[v as usize][i]);
                    hi[i] = hi[i].max(pos[v as usize][i]);
                }
            }
        }
        (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max)
    };
    let data = {
        let old = vertex_data(mesh);
        let s = old.stride;
        let mut rows = Vec::with_capacity(old.rows.len());
        for &o in &order.old_vertex {
            rows.extend_from_slice(&old.rows[o as usize * s..(o as usize + 1) * s]);
        }
        VertexData { stride: s, rows }
    };

    let mut st = State {
        verts,
        meta,
        lists,
        abandoned: 0,
        face_alive: vec![true; nf],
        alive_faces: nf,
        tris,
        normals0,
        corner_index,
        corner_value,
        data,
        values_uv: mesh.uvs().values().to_vec(),
        values_n: mesh.normals().values().to_vec(),
        rep: (0..idx(nv)).collect(),
        cos_limit: options.max_normal_change.to_radians().cos(),
        max_error,
        error_max: 0.0,
        collapses: 0,
        mark: vec![0; nv],
        stamp: 0,
        scratch: Vec::new(),
        changed: Vec::new(),
    };
    let all: Vec<u32> = (0..idx(nv)).collect();
    let mut queue = st.edge_entries(&all, |v, w| v < w);
    drop(all);
    sort_by_cost(&mut queue);
    drop(links);

    // Passes: collapse in queue order through the cheapest part of the queue, skipping
    // entries whose vertices changed in the pass; then cost the changed vertices' edges
    // afresh and merge them into the rest of the queue.
    let mut stopped = Stop::NoValidCollapse;
    let mut merged: Vec<Queued> = Vec::with_capacity(queue.len());
    'passes: while !queue.is_empty() {
        let batch = (queue.len() / BATCH_DIVISOR)
            .max(MIN_BATCH)
            .min(queue.len());
        for e in &queue[..batch] {
            if st.alive_faces <= target_faces {
                stopped = Stop::Target;
                break 'passes;
            }
            match st.attempt(e) {
                Attempt::Collapsed => {
                    if st.collapses % 4096 == 0 {
                        progress(st.alive_faces);
                    }
                }
                Attempt::Refused => {}
                Attempt::Stop(s) => {
                    stopped = s;
                    break 'passes;
                }
            }
        }
        let fresh = st.fresh_entries();
        merged.clear();
        let mut rest = queue[batch..].iter().filter(|e| st.current(e)).peekable();
        let mut new = fresh.iter().peekable();
        while let Some(&&x) = rest.peek() {
            while let Some(&&y) = new.peek() {
                if y.cost_bits() >= x.cost_bits() {
                    break;
                }
                merged.push(y);
                new.next();
            }
            merged.push(x);
            rest.next();
        }
        merged.extend(new);
        mem::swap(&mut queue, &mut merged);
        st.compact_lists();
    }
    if st.alive_faces <= target_faces {
        stopped = Stop::Target;
    }

    // Back to the input's numbering.
    let old_vertex = &order.old_vertex;
    let mut tris_old = vec![[0u32; 3]; nf];
    let mut face_alive = vec![false; nf];
    for (f, &o) in ofx.iter().enumerate() {
        tris_old[o as usize] = st.tris[f].map(|v| old_vertex[v as usize]);
        face_alive[o as usize] = st.face_alive[f];
    }
    let mut pos_old = vec![[0f64; 3]; nv];
    let mut rep = vec![0u32; nv];
    let s = st.data.stride;
    let mut rows = vec![0f64; st.data.rows.len()];
    let mut corner_value = [vec![NO_INDEX; nv], vec![NO_INDEX; nv]];
    for (v, &o) in old_vertex.iter().enumerate() {
        let o = o as usize;
        pos_old[o] = st.verts[v].p;
        rep[o] = old_vertex[st.rep[v] as usize];
        rows[o * s..(o + 1) * s].copy_from_slice(&st.data.rows[v * s..(v + 1) * s]);
        for (to, from) in corner_value.iter_mut().zip(&st.corner_value) {
            to[o] = from[v];
        }
    }
    let corner_index = st.corner_index.map(|ids| {
        ids.map(|ids| {
            let mut out = vec![0u32; ids.len()];
            for (f, &o) in ofx.iter().enumerate() {
                let o = o as usize;
                out[3 * o..3 * o + 3].copy_from_slice(&ids[3 * f..3 * f + 3]);
            }
            out
        })
    });
    let face_origin: Vec<u32> = (0..nf).filter(|&f| face_alive[f]).map(idx).collect();
    let out = build_output(
        mesh,
        &tris_old,
        &face_alive,
        &pos_old,
        &VertexData { stride: s, rows },
        &rep,
        &seam,
        &corner_value,
        &corner_index,
        st.values_uv,
        st.values_n,
    );
    let dropped_isolated_vertices = {
        let mut used = vec![false; nv];
        for &v in corners {
            used[v as usize] = true;
        }
        for &v in mesh.line_vertices().iter().chain(mesh.points()) {
            used[v as usize] = true;
        }
        used.iter().filter(|&&u| !u).count()
    };
    Ok(Simplification {
        faces_after: out.num_faces(),
        mesh: out,
        faces_before: nf,
        error_max: st.error_max,
        error_max_relative: if extent > 0.0 {
            st.error_max / extent
        } else {
            0.0
        },
        stopped,
        locked_vertices,
        dropped_isolated_vertices,
        face_origin,
    })
}

/// A list of attribute values that can grow by an interpolated value.
trait AttrValues {
    /// Appends `(1 − t)·values[i] + t·values[j]` and returns its index.
    fn push_lerp(&mut self, i: u32, j: u32, t: f64) -> u32;
}

impl AttrValues for Vec<Point2> {
    fn push_lerp(&mut self, i: u32, j: u32, t: f64) -> u32 {
        let (a, b) = (self[i as usize], self[j as usize]);
        let l = |x: f32, y: f32| ((1.0 - t) * f64::from(x) + t * f64::from(y)) as f32;
        self.push(Point2::new(l(a.x, b.x), l(a.y, b.y)));
        idx(self.len() - 1)
    }
}

impl AttrValues for Vec<Normal3> {
    fn push_lerp(&mut self, i: u32, j: u32, t: f64) -> u32 {
        let (a, b) = (self[i as usize], self[j as usize]);
        let l = |x: f32, y: f32| (1.0 - t) * f64::from(x) + t * f64::from(y);
        let n = [l(a.x, b.x), l(a.y, b.y), l(a.z, b.z)];
        let len = dot(n, n).sqrt();
        let s = if len > 0.0 { 1.0 / len } else { 0.0 };
        self.push(Normal3::new(
            (n[0] * s) as f32,
            (n[1] * s) as f32,
            (n[2] * s) as f32,
        ));
        idx(self.len() - 1)
    }
}

/// The per-vertex data of `mesh` (per-vertex uvs and normals, colours, alphas, weights) in
/// rows, in that order.
fn vertex_data(mesh: &PolyMesh) -> VertexData {
    let nv = mesh.num_vertices();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    if let Some(t) = mesh.uvs().per_vertex() {
        cols.push(t.iter().map(|t| f64::from(t.x)).collect());
        cols.push(t.iter().map(|t| f64::from(t.y)).collect());
    }
    if let Some(n) = mesh.normals().per_vertex() {
        cols.push(n.iter().map(|n| f64::from(n.x)).collect());
        cols.push(n.iter().map(|n| f64::from(n.y)).collect());
        cols.push(n.iter().map(|n| f64::from(n.z)).collect());
    }
    if let Some(c) = mesh.colors() {
        cols.push(c.iter().map(|c| f64::from(c.r)).collect());
        cols.push(c.iter().map(|c| f64::from(c.g)).collect());
        cols.push(c.iter().map(|c| f64::from(c.b)).collect());
    }
    if let Some(a) = mesh.alphas() {
        cols.push(a.iter().map(|&a| f64::from(a)).collect());
    }
    if let Some(w) = mesh.weights() {
        cols.push(w.iter().map(|&w| f64::from(w)).collect());
    }
    let stride = cols.len();
    let mut rows = vec![0f64; nv * stride];
    for (j, col) in cols.iter().enumerate() {
        for v in 0..nv {
            rows[v * stride + j] = col[v];
        }
    }
    VertexData { stride, rows }
}

/// The surviving faces and the vertices they, the lines and the points use, compacted.
#[allow(clippy::too_many_arguments)]
fn build_output(
    mesh: &PolyMesh,
    tris: &[[u32; 3]],
    face_alive: &[bool],
    pos: &[[f64; 3]],
    data: &VertexData,
    rep: &[u32],
    seam: &[bool],
    corner_value: &[Vec<u32>; 2],
    corner_index: &[Option<Vec<u32>>; 2],
    values_uv: Vec<Point2>,
    values_n: Vec<Normal3>,
) -> PolyMesh {
    let nv = pos.len();
    // Follow collapses to the surviving vertex.
    let find = |mut v: u32| {
        while rep[v as usize] != v {
            v = rep[v as usize];
        }
        v
    };
    let mut new_index = vec![NO_INDEX; nv];
    let mut kept: Vec<u32> = Vec::new();
    let mut keep = |v: u32, new_index: &mut Vec<u32>| {
        if new_index[v as usize] == NO_INDEX {
            new_index[v as usize] = idx(kept.len());
            kept.push(v);
        }
        new_index[v as usize]
    };
    let mut corners = Vec::new();
    let mut corner_src = Vec::new();
    let mut faces_before = Vec::with_capacity(tris.len() + 1);
    faces_before.push(0u32);
    for (f, t) in tris.iter().enumerate() {
        if face_alive[f] {
            for (k, &v) in t.iter().enumerate() {
                corners.push(keep(v, &mut new_index));
                corner_src.push((f, k, v));
            }
        }
        faces_before.push(idx(corners.len() / 3));
    }
    let line_vertices: Vec<u32> = mesh
        .line_vertices()
        .iter()
        .map(|&v| keep(find(v), &mut new_index))
        .collect();
    let points: Vec<u32> = mesh
        .points()
        .iter()
        .map(|&v| keep(find(v), &mut new_index))
        .collect();
    let positions = kept
        .iter()
        .map(|&v| {
            let p = pos[v as usize];
            Point3::new(p[0] as f32, p[1] as f32, p[2] as f32)
        })
        .collect();
    let s = data.stride;
    let mut col = 0;
    let mut take = |n: usize| {
        let at = col;
        col += n;
        at
    };
    let row = |v: u32, j: usize| data.rows[v as usize * s + j] as f32;
    let per_corner = |k: usize| -> Option<Vec<u32>> {
        let ids = corner_index[k].as_ref()?;
        Some(
            corner_src
                .iter()
                .map(|&(f, c, v)| {
                    if seam[v as usize] {
                        ids[3 * f + c]
                    } else {
                        corner_value[k][v as usize]
                    }
                })
                .collect(),
        )
    };
    let uvs = match mesh.uvs() {
        Attribute::PerVertex(_) => {
            let o = take(2);
            Attribute::PerVertex(
                kept.iter()
                    .map(|&v| Point2::new(row(v, o), row(v, o + 1)))
                    .collect(),
            )
        }
        Attribute::PerCorner { .. } => Attribute::PerCorner {
            indices: per_corner(0).unwrap_or_default(),
            values: values_uv,
        },
        Attribute::None => Attribute::None,
    };
    let normals = match mesh.normals() {
        Attribute::PerVertex(_) => {
            let o = take(3);
            Attribute::PerVertex(
                kept.iter()
                    .map(|&v| {
                        let n = [row(v, o), row(v, o + 1), row(v, o + 2)].map(f64::from);
                        let len = dot(n, n).sqrt();
                        let k = if len > 0.0 { 1.0 / len } else { 0.0 };
                        Normal3::new((n[0] * k) as f32, (n[1] * k) as f32, (n[2] * k) as f32)
                    })
                    .collect(),
            )
        }
        Attribute::PerCorner { .. } => Attribute::PerCorner {
            indices: per_corner(1).unwrap_or_default(),
            values: values_n,
        },
        Attribute::None => Attribute::None,
    };
    let colors = mesh.colors().map(|_| {
        let o = take(3);
        kept.iter()
            .map(|&v| Rgb::new(row(v, o), row(v, o + 1), row(v, o + 2)))
            .collect()
    });
    let alphas = mesh.alphas().map(|_| {
        let o = take(1);
        kept.iter().map(|&v| row(v, o)).collect()
    });
    let weights = mesh.weights().map(|_| {
        let o = take(1);
        kept.iter().map(|&v| row(v, o)).collect()
    });
    let nf_out = corners.len() / 3;
    let edge_sharpness = mesh
        .edge_sharpness()
        .iter()
        .filter_map(|e| {
            let [a, b] = e.vertices.map(|v| new_index[find(v) as usize]);
            (a != b && a != NO_INDEX && b != NO_INDEX).then_some(EdgeSharpness {
                vertices: [a, b],
                sharpness: e.sharpness,
            })
        })
        .collect();
    let vertex_sharpness = mesh
        .vertex_sharpness()
        .iter()
        .filter_map(|c| {
            let v = new_index[find(c.vertex) as usize];
            (v != NO_INDEX).then_some(VertexSharpness {
                vertex: v,
                sharpness: c.sharpness,
            })
        })
        .collect();
    let mut line_starts = mesh.line_starts().to_vec();
    if line_starts.is_empty() {
        line_starts.push(0);
    }
    let parts = PolyMeshParts {
        positions,
        weights,
        colors,
        alphas,
        uvs,
        normals,
        face_starts: (0..=nf_out).map(|f| idx(3 * f)).collect(),
        corner_positions: corners,
        line_starts,
        line_vertices,
        points,
        objects: remap_ranges(mesh.objects(), &faces_before),
        groups: remap_ranges(mesh.groups(), &faces_before),
        smoothing_groups: remap_ranges(mesh.smoothing_groups(), &faces_before),
        materials: remap_ranges(mesh.materials(), &faces_before),
        material_libs: mesh.material_libs().to_vec(),
        edge_sharpness,
        vertex_sharpness,
    };
    PolyMesh::from_parts_unchecked(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::analyze;
    use proptest::prelude::*;

    /// [`VertexLinks`] over `tris` as they are (no reordering).
    fn links_of(nv: usize, tris: &[[u32; 3]]) -> VertexLinks {
        let mut verts = vec![Vert::default(); nv];
        for t in tris {
            for &v in t {
                verts[v as usize].len += 1;
            }
        }
        let mut start = 0;
        for v in &mut verts {
            (v.start, v.cap, v.len) = (start, v.len, 0);
            start += v.cap;
        }
        let mut lists = vec![0; start as usize];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                let x = &mut verts[v as usize];
                lists[(x.start + x.len) as usize] = f as u32;
                x.len += 1;
            }
        }
        VertexLinks::new(&verts, &lists, tris)
    }

    proptest! {
        /// The links agree with the mesh analysis on boundary and non-manifold edges, and,
        /// where every edge has at most two faces, on non-manifold vertices.
        #[test]
        fn vertex_links_agree_with_the_analysis(
            raw in prop::collection::vec((0u32..7, 0u32..7, 0u32..7), 1..24)
        ) {
            let mut tris: Vec<[u32; 3]> = Vec::new();
            for (a, b, c) in raw {
                let mut s = [a, b, c];
                s.sort_unstable();
                let dup = tris.iter().any(|t| {
                    let mut u = *t;
                    u.sort_unstable();
                    u == s
                });
                if a != b && a != c && b != c && !dup {
                    tris.push([a, b, c]);
                }
            }
            prop_assume!(!tris.is_empty());
            let pts = (0..7).map(|i| Point3::new(i as f32, (i * i) as f32, 0.5 * i as f32)).collect();
            let report = analyze(&PolyMesh::from_polygons(pts, &tris).unwrap());
            let links = links_of(7, &tris);
            let mut boundary: Vec<[u32; 2]> = links.boundary.iter().map(|b| [b[0], b[1]]).collect();
            boundary.sort_unstable();
            let mut expect: Vec<[u32; 2]> =
                report.boundary_edges.iter().map(|e| [e[0].min(e[1]), e[0].max(e[1])]).collect();
            expect.sort_unstable();
            prop_assert_eq!(boundary, expect);
            let mut bad: Vec<[u32; 2]> = links.bad.iter().map(|b| [b.0, b.1]).collect();
            bad.sort_unstable();
            let mut expect: Vec<[u32; 2]> = report
                .non_manifold_edges
                .iter()
                .map(|e| [e[0].min(e[1]), e[0].max(e[1])])
                .collect();
            expect.sort_unstable();
            prop_assert_eq!(&bad, &expect);
            if bad.is_empty() {
                let nm: Vec<u32> =
                    (0..7).filter(|&v| links.non_manifold[v as usize]).collect();
                prop_assert_eq!(nm, report.non_manifold_vertices.clone());
            }
        }
    }
}
