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
//!   edge, at the best of a, b and the midpoint. Collapses are taken from a priority queue in
//!   order of that cost; entries made stale by earlier collapses are skipped (lazy
//!   invalidation) and the merged vertex's edges are queued again, so each collapse is the
//!   cheapest one left.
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
//! **Cost.** O(n log n) for n faces: each collapse touches the faces around its two vertices,
//! and a collapse that would give a vertex more than [`MAX_VALENCE`] faces is refused before
//! anything is scanned, so no vertex of high valence makes the work quadratic. The quadrics and the first costs
//! are computed in parallel.

use std::cmp::Ordering;

use luxel_math::{Normal3, Point2, Point3, Rgb};
use rayon::prelude::*;

use crate::mesh::{
    idx, remap_ranges, Attribute, EdgeSharpness, PolyMesh, PolyMeshParts, VertexSharpness, NO_INDEX,
};
use crate::subdivision::topology::{check_faces, Topology};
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
    /// 1000.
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
            boundary_weight: 1000.0,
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
        let norm = a
            .abs()
            .max(d.abs())
            .max(f.abs())
            .max(b.abs())
            .max(c.abs())
            .max(e.abs());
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

/// A [`Candidate`] in the queue: its cost and vertices only (16 bytes, so more of the heap
/// stays in cache; the position is computed again when it comes out valid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Queued {
    /// The cost as `f32` bits: costs are at least 0, so their bits order as the costs do
    /// (ties at `f32` resolution go by vertex index).
    cost: u32,
    a: u32,
    b: u32,
    /// The low 16 bits of the two vertices' versions when queued. An entry is stale when
    /// either differs; a version that moved on by a multiple of 65,536 would pass as current,
    /// which is harmless: the collapse is computed afresh from the current quadrics.
    versions: u32,
}

/// The versions of two vertices as [`Queued::versions`] stores them.
#[inline]
fn pack_versions(va: u32, vb: u32) -> u32 {
    (va & 0xffff) | (vb << 16)
}

impl From<&Candidate> for Queued {
    fn from(c: &Candidate) -> Self {
        Self {
            cost: (c.cost as f32).to_bits(),
            a: c.a,
            b: c.b,
            versions: pack_versions(c.va, c.vb),
        }
    }
}

impl PartialOrd for Queued {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Queued {
    /// Cheapest first in a max-heap; ties by vertex indices, so the order is deterministic.
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost
            .cmp(&self.cost)
            .then_with(|| o.a.cmp(&self.a))
            .then_with(|| o.b.cmp(&self.b))
    }
}

/// A 4-ary max-heap: half the depth of a binary one, and a node's four children share a
/// cache line or two, so sifting costs fewer misses.
struct QuadHeap<T> {
    v: Vec<T>,
}

impl<T: Ord + Copy> QuadHeap<T> {
    /// Heapifies `v` in linear time.
    fn from(v: Vec<T>) -> Self {
        let mut h = Self { v };
        let n = h.v.len();
        if n > 1 {
            for i in (0..=(n - 2) / 4).rev() {
                h.sift_down(i);
            }
        }
        h
    }

    fn push(&mut self, x: T) {
        let mut i = self.v.len();
        self.v.push(x);
        while i > 0 {
            let p = (i - 1) / 4;
            if self.v[p] >= x {
                break;
            }
            self.v[i] = self.v[p];
            i = p;
        }
        self.v[i] = x;
    }

    fn pop(&mut self) -> Option<T> {
        let last = self.v.pop()?;
        if self.v.is_empty() {
            return Some(last);
        }
        let top = self.v[0];
        self.v[0] = last;
        self.sift_down(0);
        Some(top)
    }

    fn sift_down(&mut self, mut i: usize) {
        let n = self.v.len();
        let x = self.v[i];
        loop {
            let first = 4 * i + 1;
            if first >= n {
                break;
            }
            let mut best = first;
            for c in first + 1..(first + 4).min(n) {
                if self.v[c] > self.v[best] {
                    best = c;
                }
            }
            if self.v[best] <= x {
                break;
            }
            self.v[i] = self.v[best];
            i = best;
        }
        self.v[i] = x;
    }
}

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
    let topo = Topology::build(mesh.face_starts(), corners, nv).map_err(SimplifyError::Mesh)?;

    let mut pos: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|p| [p.x, p.y, p.z].map(f64::from))
        .collect();
    let mut tris: Vec<[u32; 3]> = corners
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();

    // Each face's normal in the input: no collapse may turn a face against it.
    let original_normals: Vec<[f64; 3]> = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            cross(sub(b, a), sub(c, a))
        })
        .collect();
    // Quadrics: area-weighted face planes, in parallel per vertex over its faces.
    let face_planes: Vec<Quadric> = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let len = dot(n, n).sqrt();
            if len > 0.0 {
                let n = n.map(|x| x / len);
                Quadric::plane(n, -dot(n, a), 0.5 * len)
            } else {
                Quadric::default()
            }
        })
        .collect();
    let mut quad = vec![Quadric::default(); nv];
    let mut counts = vec![0usize; nv];
    for &v in corners {
        counts[v as usize] += 1;
    }
    let mut vfaces: Vec<Vec<u32>> = counts.iter().map(|&n| Vec::with_capacity(n)).collect();
    for (f, t) in tris.iter().enumerate() {
        for &v in t {
            quad[v as usize] = quad[v as usize].add(&face_planes[f]);
            vfaces[v as usize].push(f as u32);
        }
    }
    // Boundary planes, and which vertices are on a boundary.
    let mut boundary = vec![false; nv];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        if !topo.is_boundary(e) {
            continue;
        }
        boundary[a as usize] = true;
        boundary[b as usize] = true;
        let f = topo.edge_he[e][0] as usize / 3;
        let t = tris[f].map(|v| pos[v as usize]);
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let (pa, pb) = (pos[a as usize], pos[b as usize]);
        let d = sub(pb, pa);
        let m = cross(d, n);
        let len = dot(m, m).sqrt();
        if len > 0.0 && options.boundary_weight > 0.0 {
            let m = m.map(|x| x / len);
            let q = Quadric::plane(m, -dot(m, pa), options.boundary_weight * dot(d, d));
            quad[a as usize] = quad[a as usize].add(&q);
            quad[b as usize] = quad[b as usize].add(&q);
        }
    }

    // Fixed vertices keep their place (non-manifold; boundary with lock_boundary): a neighbour
    // may collapse into one, never it into a neighbour. Seam vertices (a uv or normal seam)
    // keep their per-corner values: they collapse only into another seam vertex, onto it.
    let non_manifold = topo.non_manifold_vertices(corners, nv);
    let fixed: Vec<bool> = (0..nv)
        .map(|v| non_manifold[v] || (options.lock_boundary && boundary[v]))
        .collect();
    let mut seam = vec![false; nv];
    let mut corner_value = [vec![NO_INDEX; nv], vec![NO_INDEX; nv]];
    let corner_attrs = [mesh.uvs().corner_indices(), mesh.normals().corner_indices()];
    for (k, ids) in corner_attrs.iter().enumerate() {
        let Some(ids) = ids else { continue };
        let mut seen = vec![false; nv];
        for (c, &v) in corners.iter().enumerate() {
            let v = v as usize;
            if !seen[v] {
                seen[v] = true;
                corner_value[k][v] = ids[c];
            } else if corner_value[k][v] != ids[c] {
                seam[v] = true;
            }
        }
    }
    let seam = seam;
    // The attribute index of every face corner, kept up to date at seam vertices (elsewhere
    // a vertex has one value, `corner_value`).
    let mut corner_index: [Option<Vec<u32>>; 2] = corner_attrs.map(|a| a.map(<[u32]>::to_vec));
    let locked_vertices = (0..nv).filter(|&v| fixed[v] || seam[v]).count();

    let mut data = vertex_data(mesh);
    let mut values_uv: Vec<Point2> = mesh.uvs().values().to_vec();
    let mut values_n: Vec<Normal3> = mesh.normals().values().to_vec();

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

    // The face counts at set-up, for choosing the survivor deterministically.
    let initial_faces: Vec<u32> = vfaces.iter().map(|f| idx(f.len())).collect();
    // The collapse of edge (x, y): which vertex goes, where the other ends up, its cost.
    let candidate = |x: u32,
                     y: u32,
                     pos: &[[f64; 3]],
                     quad: &[Quadric],
                     version: &[u32]|
     -> Option<Candidate> {
        let (xi, yi) = (x as usize, y as usize);
        let (fx, fy) = (fixed[xi], fixed[yi]);
        // A seam vertex goes only into another seam vertex.
        let seam_off_seam = |s: usize, t: usize| seam[s] && !seam[t];
        if (fy && (fx || seam_off_seam(xi, yi))) || (fx && seam_off_seam(yi, xi)) {
            return None;
        }
        let q = quad[xi].add(&quad[yi]);
        let (px, py) = (pos[xi], pos[yi]);
        let (a, b, v) = if fx || (seam[xi] && !seam[yi]) {
            (y, x, px)
        } else if fy || (seam[yi] && !seam[xi]) {
            (x, y, py)
        } else if seam[xi] {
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
            if initial_faces[xi] > initial_faces[yi] {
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
            va: version[a as usize],
            vb: version[b as usize],
            v,
            error,
        })
    };
    let mut version = vec![0u32; nv];
    let initial: Vec<Queued> = topo
        .edges
        .par_iter()
        .filter_map(|&[x, y]| candidate(x, y, &pos, &quad, &version).map(|c| Queued::from(&c)))
        .collect();
    let mut heap = QuadHeap::from(initial);

    let mut face_alive = vec![true; nf];
    let mut alive_faces = nf;
    let mut vertex_alive = vec![true; nv];
    // Each vertex's number of live faces.
    let mut degree: Vec<u32> = vfaces.iter().map(|f| idx(f.len())).collect();
    let mut rep: Vec<u32> = (0..nv as u32).collect();
    let mut error_max = 0f64;
    let cos_limit = options.max_normal_change.to_radians().cos();
    let mut mark = vec![0u32; nv];
    let mut stamp = 0u32;
    let mut stopped = Stop::NoValidCollapse;
    let mut collapses = 0usize;
    let mut neighbours: Vec<u32> = Vec::new();

    while let Some(e) = heap.pop() {
        if alive_faces <= target_faces {
            stopped = Stop::Target;
            break;
        }
        let (mut a, mut b) = (e.a as usize, e.b as usize);
        if !vertex_alive[a]
            || !vertex_alive[b]
            || pack_versions(version[a], version[b]) != e.versions
        {
            continue;
        }
        // Valid: the quadrics are as they were, so this is the same collapse again.
        let Some(mut c) = candidate(e.a, e.b, &pos, &quad, &version) else {
            continue;
        };
        if c.error > max_error {
            stopped = Stop::MaxError;
            break;
        }
        // Bounded work: a merged vertex of too many faces is refused before any scan.
        if (degree[a] + degree[b]) as usize > MAX_VALENCE {
            continue;
        }
        // Tidy both face lists.
        vfaces[a].retain(|&f| face_alive[f as usize]);
        vfaces[b].retain(|&f| face_alive[f as usize]);
        // The faces on the edge and the vertices opposite it.
        let mut shared = [u32::MAX; 2];
        let mut opposite = [u32::MAX; 2];
        let mut k = 0;
        for &f in &vfaces[a] {
            let t = tris[f as usize];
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
            continue;
        }
        // The vertex that goes must have faces beyond the edge's, or the collapse would
        // take the last faces of a fan (at a non-manifold vertex) or a whole component: keep
        // it and remove the other, if that one may go.
        if degree[a] as usize == k {
            if fixed[b] || (seam[b] && !seam[a]) || degree[b] as usize == k {
                continue;
            }
            std::mem::swap(&mut c.a, &mut c.b);
            std::mem::swap(&mut a, &mut b);
        }
        // Two boundaries joined through an interior edge would pinch the surface.
        if k == 2 && boundary[a] && boundary[b] {
            continue;
        }
        // The link condition: the two vertices share exactly the opposite vertices.
        stamp = stamp.wrapping_add(1);
        if stamp == 0 {
            mark.fill(0);
            stamp = 1;
        }
        neighbours.clear();
        for &f in &vfaces[a] {
            for &w in &tris[f as usize] {
                if w != c.a && mark[w as usize] != stamp {
                    mark[w as usize] = stamp;
                    neighbours.push(w);
                }
            }
        }
        let mut common = 0;
        stamp = stamp.wrapping_add(1);
        if stamp == 0 {
            mark.fill(0);
            stamp = 1;
        }
        let in_a = stamp - 1;
        for &f in &vfaces[b] {
            for &w in &tris[f as usize] {
                if w == c.b || mark[w as usize] == stamp {
                    continue;
                }
                if mark[w as usize] == in_a && w != c.a {
                    common += 1;
                }
                mark[w as usize] = stamp;
            }
        }
        if common != k {
            continue;
        }
        // Into a seam vertex: each face that moves takes the seam vertex's value on its side
        // of the seam, read off the edge's face on that side; a face whose side has no edge
        // face (a junction of seams, or the seam leaving elsewhere) refuses the collapse.
        let mut side_map = [[(NO_INDEX, NO_INDEX); 2]; 2];
        if seam[b] {
            let mut ok = true;
            for (kk, ids) in corner_index.iter().enumerate() {
                let Some(ids) = ids else { continue };
                let at = |f: u32, v: u32| {
                    let j = tris[f as usize].iter().position(|&w| w == v).unwrap_or(0);
                    ids[3 * f as usize + j]
                };
                for (m, &f) in side_map[kk].iter_mut().zip(&shared[..k]) {
                    *m = (at(f, c.a), at(f, c.b));
                }
                if k == 2
                    && side_map[kk][0].0 == side_map[kk][1].0
                    && side_map[kk][0].1 != side_map[kk][1].1
                {
                    ok = false;
                }
                let mapped = |u: u32| side_map[kk][..k].iter().any(|&(x, _)| x == u);
                if vfaces[a]
                    .iter()
                    .any(|&f| !shared[..k].contains(&f) && !mapped(at(f, c.a)))
                {
                    ok = false;
                }
            }
            if !ok {
                continue;
            }
        }
        // No two faces may fold onto one another (a tetrahedron's last collapse).
        if k == 2 {
            let (p, q) = (opposite[0], opposite[1]);
            let has = |v: usize, x: u32| {
                vfaces[v].iter().any(|&f| {
                    !shared.contains(&f)
                        && tris[f as usize].contains(&p)
                        && tris[f as usize].contains(&x)
                })
            };
            if has(a, q) && has(b, q) {
                continue;
            }
        }
        // No remaining face may flip, fold or lose its area.
        let ok = [a, b].iter().all(|&v| {
            vfaces[v].iter().all(|&f| {
                if shared.contains(&f) {
                    return true;
                }
                let t = tris[f as usize];
                let before = t.map(|w| pos[w as usize]);
                let after = t.map(|w| {
                    if w as usize == v {
                        c.v
                    } else {
                        pos[w as usize]
                    }
                });
                let n0 = cross(sub(before[1], before[0]), sub(before[2], before[0]));
                let n1 = cross(sub(after[1], after[0]), sub(after[2], after[0]));
                let (l0, l1) = (dot(n0, n0).sqrt(), dot(n1, n1).sqrt());
                // Never against the face's normal in the input (however many collapses
                // turned it), never by more than the limit in one collapse.
                let n = original_normals[f as usize];
                if dot(n, n) > 0.0 && dot(n, n1) <= 0.0 {
                    return false;
                }
                if l0 == 0.0 {
                    return true;
                }
                l1 > 1e-12 * l0 && dot(n0, n1) >= cos_limit * l0 * l1
            })
        });
        if !ok {
            continue;
        }
        // Collapse a into b.
        for (&f, &o) in shared[..k].iter().zip(&opposite) {
            face_alive[f as usize] = false;
            alive_faces -= 1;
            degree[o as usize] -= 1;
        }
        degree[b] = degree[a] + degree[b] - 2 * idx(k);
        degree[a] = 0;
        let moved = std::mem::take(&mut vfaces[a]);
        for &f in &moved {
            if face_alive[f as usize] {
                for (j, w) in tris[f as usize].iter_mut().enumerate() {
                    if *w == c.a {
                        *w = c.b;
                        if seam[b] {
                            for (ids, map) in corner_index.iter_mut().zip(&side_map) {
                                if let Some(ids) = ids {
                                    let u = ids[3 * f as usize + j];
                                    if let Some(&(_, to)) = map[..k].iter().find(|&&(x, _)| x == u)
                                    {
                                        ids[3 * f as usize + j] = to;
                                    }
                                }
                            }
                        }
                    }
                }
                vfaces[b].push(f);
            }
        }
        vfaces[b].retain(|&f| face_alive[f as usize]);
        // Interpolate the per-vertex data along the edge.
        let (pa, pb) = (pos[a], pos[b]);
        let d = sub(pa, pb);
        let len2 = dot(d, d);
        let t = if len2 > 0.0 {
            (dot(sub(c.v, pb), d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        if data.stride > 0 {
            let s = data.stride;
            for j in 0..s {
                let (x, y) = (data.rows[a * s + j], data.rows[b * s + j]);
                data.rows[b * s + j] = (1.0 - t) * y + t * x;
            }
        }
        let lists: [&mut dyn AttrValues; 2] = [&mut values_uv, &mut values_n];
        for (k, vals) in lists.into_iter().enumerate() {
            if seam[b] {
                // Its corners keep their own values (set above).
                continue;
            }
            let (ia, ib) = (corner_value[k][a], corner_value[k][b]);
            if corner_attrs[k].is_some() && ia != NO_INDEX && ib != NO_INDEX && ia != ib {
                corner_value[k][b] = vals.push_lerp(ib, ia, t);
            } else if ib == NO_INDEX {
                corner_value[k][b] = ia;
            }
        }
        pos[b] = c.v;
        quad[b] = quad[a].add(&quad[b]);
        boundary[b] |= boundary[a];
        vertex_alive[a] = false;
        rep[a] = c.b;
        version[b] += 1;
        error_max = error_max.max(c.error);
        collapses += 1;
        if collapses % 4096 == 0 {
            progress(alive_faces);
        }
        // Queue the edges of the merged vertex again.
        neighbours.clear();
        stamp = stamp.wrapping_add(1);
        if stamp == 0 {
            mark.fill(0);
            stamp = 1;
        }
        for &f in &vfaces[b] {
            for &w in &tris[f as usize] {
                if w != c.b && mark[w as usize] != stamp {
                    mark[w as usize] = stamp;
                    neighbours.push(w);
                }
            }
        }
        for &w in &neighbours {
            if let Some(e) = candidate(c.b, w, &pos, &quad, &version) {
                heap.push(Queued::from(&e));
            }
        }
    }
    if alive_faces <= target_faces {
        stopped = Stop::Target;
    }

    let face_origin: Vec<u32> = (0..nf).filter(|&f| face_alive[f]).map(idx).collect();
    let out = build_output(
        mesh,
        &tris,
        &face_alive,
        &pos,
        &data,
        &rep,
        &seam,
        &corner_value,
        &corner_index,
        values_uv,
        values_n,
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
        error_max,
        error_max_relative: if extent > 0.0 {
            error_max / extent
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
