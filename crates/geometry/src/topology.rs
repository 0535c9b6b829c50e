//! Topology queries and validation of a [`PolyMesh`]: edges, boundaries, manifoldness,
//! orientation, components, Euler characteristic and genus, degenerate and duplicate faces.
//!
//! All queries look at position indices only (texture-coordinate and normal indices are
//! ignored, so a UV seam is not a boundary). Faces are polygons; an *edge* is the unordered
//! pair of position indices of two consecutive corners of a face (the last corner is followed
//! by the first). A corner pair that repeats one index (`[.., 4, 4, ..]`) is a *self-loop*: it
//! is not an edge, and its face is reported as degenerate.
//!
//! [`analyze`] computes everything at once into a [`MeshReport`]; the functions next to it
//! answer one question each and cost about as much as their part of `analyze`.
//!
//! # Definitions
//! - The *use count* of an edge is the number of face sides on it. A **boundary edge** is used
//!   once, a **non-manifold edge** more than twice. An edge used exactly twice in the same
//!   direction (both faces go from `a` to `b`) is **inconsistently oriented**; edges used more
//!   than twice are reported as non-manifold only.
//! - A *fan* of a vertex is a maximal set of its face corners that are connected through the
//!   edges at that vertex (two corners at `v` are neighbours when their faces share an edge
//!   `(v, w)`). A **non-manifold vertex** has more than one fan (a "bowtie", or two surfaces
//!   touching at a point) or lies on a non-manifold edge.
//! - **Connected components** are sets of faces connected through shared *vertices* (not only
//!   through edges), so the two cones of a bowtie form one component. This is the count
//!   `../shared/data/meshes/SOURCES.md` lists. Unreferenced vertices belong to no component.
//! - **Boundary loops** chain the boundary edges in the direction their faces give them (the
//!   orientation the surface induces on its boundary: counter-clockwise around a disk whose
//!   faces are counter-clockwise). At a vertex where loops touch, the chain continues in the
//!   same fan it arrived in, so touching loops stay separate loops. Where the boundary is not
//!   consistently oriented or not manifold, the chaining is best effort.
//! - The **Euler characteristic** is χ = V − E + F with V the *referenced* vertices and E the
//!   unique edges. For an orientable manifold with C components and B boundary loops the
//!   total **genus** (summed over components) is g = (2C − χ − B) / 2.
//! - A mesh is **manifold** when it has no non-manifold edges or vertices, **closed** when it
//!   has no boundary edges, **oriented** when no edge is inconsistently oriented, and
//!   **watertight** when it has at least one face, no face repeats a vertex, and it is closed,
//!   manifold and oriented (it then bounds a volume, and [`crate::measure::signed_volume`] is
//!   meaningful). The two extra conditions matter: a mesh with no faces is vacuously closed
//!   and manifold, and a face such as `[1, 2, 1, 3]` or `[1, 1, 1]` passes the edge tests
//!   while bounding nothing (the half-edge structure refuses it too). The genus is likewise
//!   only defined when no face repeats a vertex.
//!
//! # Cost
//! Every query takes O(n log n) time in the number of corners n, whatever the input (one huge
//! polygon, a face that repeats a vertex thousands of times, a vertex on thousands of boundary
//! edges), and linear memory. Edges are found by bucketing each face side under its smaller
//! vertex index (a counting sort) and sorting each bucket (the crate's `connectivity` module); fans and
//! components use union-find. Boundary loops are chained through per-fan lists, so a vertex
//! with many boundary sides costs no more than its sides. Duplicate faces bring each face to
//! its canonical reading once, in time linear in its size (the least rotation of the cycle
//! and of its reverse, by the two-pointer minimum-rotation algorithm: Y. Zhou, as in Booth,
//! "Lexicographically least circular substrings", 1980), then sort hashes of those readings.
//! Per-face sums and the sort run in parallel (rayon) and give the same result for any number
//! of threads.
//!
//! A [`PolyMesh`] is valid by construction, so no query fails or panics.
//!
//! # Example
//! ```
//! use luxel_geometry::{topology, PolyMesh};
//! use luxel_math::Point3;
//!
//! // Two triangles sharing an edge: a square with one boundary loop.
//! let p = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(|[x, y]| Point3::new(x, y, 0.0));
//! let square = PolyMesh::from_polygons(p.to_vec(), &[[0u32, 1, 2], [0, 2, 3]]).unwrap();
//! let report = topology::analyze(&square);
//! assert_eq!(report.num_edges, 5);
//! assert_eq!(report.boundary_loops, vec![vec![0, 1, 2, 3]]);
//! assert_eq!((report.euler_characteristic, report.genus), (1, Some(0)));
//! assert!(report.is_manifold && report.is_oriented && !report.is_closed);
//! assert_eq!(report.area, 1.0);
//! ```

use rayon::iter::{IntoParallelIterator, ParallelIterator};
use rayon::slice::ParallelSliceMut;

use crate::connectivity::{entry_corner, EdgeTable, UnionFind, Wedges};
use crate::measure;
use crate::mesh::{idx, PolyMesh};

/// A face is degenerate when twice its area is at most this times its longest edge squared,
/// that is when its height relative to its longest edge is below `f32` precision.
pub const DEGENERATE_RELATIVE_HEIGHT: f64 = 1e-7;

/// Everything [`analyze`] finds out about a mesh. Plain data, ready to be serialised.
///
/// Vertex and face indices are `u32`, as in [`PolyMesh`]. Lists are sorted as described per
/// field, so two runs on the same mesh give equal reports.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshReport {
    /// Number of positions, referenced or not.
    pub num_vertices: usize,
    /// Number of positions used by at least one face corner.
    pub num_referenced_vertices: usize,
    /// Number of faces.
    pub num_faces: usize,
    /// Number of face corners (the sum of the face sizes).
    pub num_corners: usize,
    /// Number of unique undirected edges.
    pub num_edges: usize,
    /// Positions that no face uses (lines and points do not count as uses), ascending.
    pub unreferenced_vertices: Vec<u32>,
    /// Edges used by exactly one face, as `[from, to]` in that face's direction, sorted by
    /// their smaller then larger vertex index.
    pub boundary_edges: Vec<[u32; 2]>,
    /// Boundary loops as vertex lists in face direction (see the module docs).
    pub boundary_loops: Vec<Vec<u32>>,
    /// Edges used by more than two faces, as `[smaller, larger]`, sorted.
    pub non_manifold_edges: Vec<[u32; 2]>,
    /// Edges used by two faces in the same direction, as `[from, to]` in that direction,
    /// sorted by their smaller then larger vertex index.
    pub inconsistently_oriented_edges: Vec<[u32; 2]>,
    /// Vertices with more than one fan or on a non-manifold edge, ascending.
    pub non_manifold_vertices: Vec<u32>,
    /// Faces that repeat a vertex or have (nearly) zero area (see
    /// [`DEGENERATE_RELATIVE_HEIGHT`]), ascending.
    pub degenerate_faces: Vec<u32>,
    /// Faces that use one vertex at more than one corner, ascending (a subset of
    /// `degenerate_faces`).
    pub repeated_vertex_faces: Vec<u32>,
    /// Faces with the same cycle of vertices as an earlier face (up to rotation and
    /// reversal); the first copy is not listed. Ascending.
    pub duplicate_faces: Vec<u32>,
    /// Number of vertex-connected components of the faces.
    pub num_components: usize,
    /// χ = V − E + F over referenced vertices.
    pub euler_characteristic: i64,
    /// Total genus `(2C − χ − B) / 2`; `None` unless the mesh is manifold and oriented and
    /// no face repeats a vertex.
    pub genus: Option<i64>,
    /// No non-manifold edges and no non-manifold vertices.
    pub is_manifold: bool,
    /// No boundary edges.
    pub is_closed: bool,
    /// No inconsistently oriented edges.
    pub is_oriented: bool,
    /// At least one face, no face repeating a vertex, closed, manifold and oriented.
    pub is_watertight: bool,
    /// Surface area ([`crate::measure::surface_area`]), in squared position units.
    pub area: f64,
    /// Signed volume ([`crate::measure::signed_volume`]), in cubed position units; meaningful
    /// only when the mesh is watertight.
    pub signed_volume: f64,
    /// Bounding box of all positions as `[min, max]`, or `None` without positions.
    pub bbox: Option<[[f32; 3]; 2]>,
}

/// Analyses the topology and measures of `mesh` in one pass structure: one edge table, one
/// union-find over corners for fans, one over vertices for components, one parallel pass over
/// the faces for area, volume and degeneracy ([`crate::measure`]), one sort for duplicates.
///
/// Takes O(n log n) time and linear memory.
#[must_use]
pub fn analyze(mesh: &PolyMesh) -> MeshReport {
    let table = EdgeTable::new(mesh);
    let edges = classify_edges(mesh, &table);
    let mut wedges = Wedges::new(mesh, &table);
    let non_manifold_vertices = non_manifold_vertices_from(mesh, &edges, &mut wedges);
    let boundary_loops = boundary_loops_from(mesh, &table, &mut wedges);
    let (num_components, _) = components_from(mesh);
    let referenced = referenced_mask(mesh);
    let num_referenced_vertices = referenced.iter().filter(|&&r| r).count();
    let unreferenced_vertices = (0..mesh.num_vertices())
        .filter(|&v| !referenced[v])
        .map(idx)
        .collect();
    let euler_characteristic = euler(num_referenced_vertices, edges.num_edges, mesh.num_faces());
    let summary = measure::summarize(mesh, DEGENERATE_RELATIVE_HEIGHT);
    let is_manifold = edges.non_manifold.is_empty() && non_manifold_vertices.is_empty();
    let is_closed = edges.boundary.is_empty();
    let is_oriented = edges.inconsistent.is_empty();
    let simple_faces = summary.repeated_vertex_faces.is_empty();
    let genus = genus_from(
        is_manifold && is_oriented && simple_faces,
        num_components,
        euler_characteristic,
        boundary_loops.len(),
    );
    MeshReport {
        num_vertices: mesh.num_vertices(),
        num_referenced_vertices,
        num_faces: mesh.num_faces(),
        num_corners: mesh.num_corners(),
        num_edges: edges.num_edges,
        unreferenced_vertices,
        boundary_edges: edges.boundary,
        boundary_loops,
        non_manifold_edges: edges.non_manifold,
        inconsistently_oriented_edges: edges.inconsistent,
        non_manifold_vertices,
        degenerate_faces: summary.degenerate_faces,
        duplicate_faces: duplicate_faces(mesh),
        num_components,
        euler_characteristic,
        genus,
        is_manifold,
        is_closed,
        is_oriented,
        is_watertight: mesh.num_faces() > 0
            && simple_faces
            && is_closed
            && is_manifold
            && is_oriented,
        repeated_vertex_faces: summary.repeated_vertex_faces,
        area: summary.area,
        signed_volume: summary.signed_volume,
        bbox: summary
            .bounds
            .map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
    }
}

/// Number of positions that at least one face corner uses.
#[must_use]
pub fn referenced_vertex_count(mesh: &PolyMesh) -> usize {
    referenced_mask(mesh).iter().filter(|&&r| r).count()
}

/// Positions that no face uses, ascending (positions used only by lines or points are
/// included).
#[must_use]
pub fn unreferenced_vertices(mesh: &PolyMesh) -> Vec<u32> {
    let referenced = referenced_mask(mesh);
    (0..mesh.num_vertices())
        .filter(|&v| !referenced[v])
        .map(idx)
        .collect()
}

/// Number of unique undirected edges (self-loops excluded).
#[must_use]
pub fn edge_count(mesh: &PolyMesh) -> usize {
    let table = EdgeTable::new(mesh);
    let mut n = 0;
    table.for_each_edge(|_, _, _| n += 1);
    n
}

/// The unique undirected edges as `[smaller, larger]`, sorted.
#[must_use]
pub fn edges(mesh: &PolyMesh) -> Vec<[u32; 2]> {
    let table = EdgeTable::new(mesh);
    let mut out = Vec::with_capacity(table.num_sides() / 2 + 1);
    table.for_each_edge(|v, w, _| out.push([v, w]));
    out
}

/// Edges used by exactly one face, as `[from, to]` in that face's direction, sorted by their
/// smaller then larger vertex index.
#[must_use]
pub fn boundary_edges(mesh: &PolyMesh) -> Vec<[u32; 2]> {
    classify_edges(mesh, &EdgeTable::new(mesh)).boundary
}

/// Boundary loops as vertex lists in face direction; see the module docs for how loops that
/// touch at a vertex are separated.
#[must_use]
pub fn boundary_loops(mesh: &PolyMesh) -> Vec<Vec<u32>> {
    let table = EdgeTable::new(mesh);
    let mut wedges = Wedges::new(mesh, &table);
    boundary_loops_from(mesh, &table, &mut wedges)
}

/// Edges used by more than two faces, as `[smaller, larger]`, sorted.
#[must_use]
pub fn non_manifold_edges(mesh: &PolyMesh) -> Vec<[u32; 2]> {
    classify_edges(mesh, &EdgeTable::new(mesh)).non_manifold
}

/// Edges used by exactly two faces in the same direction, as `[from, to]` in that direction,
/// sorted by their smaller then larger vertex index.
#[must_use]
pub fn inconsistently_oriented_edges(mesh: &PolyMesh) -> Vec<[u32; 2]> {
    classify_edges(mesh, &EdgeTable::new(mesh)).inconsistent
}

/// Vertices whose corners form more than one fan, or that lie on a non-manifold edge,
/// ascending.
#[must_use]
pub fn non_manifold_vertices(mesh: &PolyMesh) -> Vec<u32> {
    let table = EdgeTable::new(mesh);
    let edges = classify_edges(mesh, &table);
    let mut wedges = Wedges::new(mesh, &table);
    non_manifold_vertices_from(mesh, &edges, &mut wedges)
}

/// The number of fans of faces around each vertex (0 for a vertex no face uses). A manifold
/// vertex has one.
#[must_use]
pub fn vertex_fan_counts(mesh: &PolyMesh) -> Vec<u32> {
    let table = EdgeTable::new(mesh);
    let mut wedges = Wedges::new(mesh, &table);
    wedges.fan_counts(mesh.num_vertices(), mesh.corner_positions())
}

/// Number of vertex-connected components of the faces (see the module docs).
#[must_use]
pub fn num_components(mesh: &PolyMesh) -> usize {
    components_from(mesh).0
}

/// The component of each face: labels `0..n` numbered in order of each component's first
/// face. Faces are connected when they share a vertex.
#[must_use]
pub fn face_components(mesh: &PolyMesh) -> Vec<u32> {
    components_from(mesh).1
}

/// χ = V − E + F with V the referenced vertices and E the unique edges.
#[must_use]
pub fn euler_characteristic(mesh: &PolyMesh) -> i64 {
    euler(
        referenced_vertex_count(mesh),
        edge_count(mesh),
        mesh.num_faces(),
    )
}

/// Total genus `(2C − χ − B) / 2` (summed over the components) of a manifold, consistently
/// oriented mesh whose faces repeat no vertex; `None` otherwise, or when the formula does not
/// give a non-negative integer.
#[must_use]
pub fn genus(mesh: &PolyMesh) -> Option<i64> {
    analyze(mesh).genus
}

/// No non-manifold edges and no non-manifold vertices.
#[must_use]
pub fn is_manifold(mesh: &PolyMesh) -> bool {
    let table = EdgeTable::new(mesh);
    let edges = classify_edges(mesh, &table);
    if !edges.non_manifold.is_empty() {
        return false;
    }
    let mut wedges = Wedges::new(mesh, &table);
    non_manifold_vertices_from(mesh, &edges, &mut wedges).is_empty()
}

/// No boundary edges (every edge is used at least twice).
#[must_use]
pub fn is_closed(mesh: &PolyMesh) -> bool {
    let table = EdgeTable::new(mesh);
    let mut closed = true;
    table.for_each_edge(|_, _, e| closed &= e.len() != 1);
    closed
}

/// Every edge used by two faces is used once in each direction.
#[must_use]
pub fn is_oriented(mesh: &PolyMesh) -> bool {
    classify_edges(mesh, &EdgeTable::new(mesh))
        .inconsistent
        .is_empty()
}

/// At least one face, no face repeating a vertex, closed, manifold and oriented: the mesh
/// bounds a volume (see the module docs).
#[must_use]
pub fn is_watertight(mesh: &PolyMesh) -> bool {
    if mesh.num_faces() == 0 || !repeated_vertex_faces(mesh).is_empty() {
        return false;
    }
    let table = EdgeTable::new(mesh);
    let edges = classify_edges(mesh, &table);
    if !edges.boundary.is_empty()
        || !edges.inconsistent.is_empty()
        || !edges.non_manifold.is_empty()
    {
        return false;
    }
    let mut wedges = Wedges::new(mesh, &table);
    non_manifold_vertices_from(mesh, &edges, &mut wedges).is_empty()
}

/// Faces that use one vertex at more than one corner, ascending.
#[must_use]
pub fn repeated_vertex_faces(mesh: &PolyMesh) -> Vec<u32> {
    let mut scratch = Vec::new();
    (0..mesh.num_faces())
        .filter(|&f| crate::connectivity::has_repeated_vertex(mesh.face(f), &mut scratch).is_some())
        .map(idx)
        .collect()
}

/// Faces that repeat a vertex index or whose area is (nearly) zero: twice the area is at most
/// [`DEGENERATE_RELATIVE_HEIGHT`] times the longest edge squared. Ascending.
#[must_use]
pub fn degenerate_faces(mesh: &PolyMesh) -> Vec<u32> {
    degenerate_faces_with_tolerance(mesh, DEGENERATE_RELATIVE_HEIGHT)
}

/// [`degenerate_faces`] with the relative height `tolerance` given (`0` finds only faces of
/// exactly zero area and faces that repeat a vertex).
#[must_use]
pub fn degenerate_faces_with_tolerance(mesh: &PolyMesh, tolerance: f64) -> Vec<u32> {
    measure::summarize(mesh, tolerance).degenerate_faces
}

/// Faces whose cycle of vertices equals that of an earlier face, up to rotation and reversal
/// (so `[0, 1, 2]`, `[1, 2, 0]` and `[2, 1, 0]` are copies of each other, while `[0, 1, 2, 3]`
/// and `[0, 2, 1, 3]` are not). The first copy is not listed. Ascending.
///
/// Each face's canonical reading is found once, in linear time (least rotation), so the
/// whole query is O(n log n) in the corners, however often a face repeats a vertex.
#[must_use]
pub fn duplicate_faces(mesh: &PolyMesh) -> Vec<u32> {
    // Each face's canonical reading, found once (linear time), and a 32-bit hash of it. Faces
    // are sorted by hash, the face index in the low bits; readings are compared exactly only
    // within runs of equal hashes.
    let readings: Vec<(usize, bool)> = (0..mesh.num_faces())
        .into_par_iter()
        .map(|f| canonical_reading(mesh.face(f)))
        .collect();
    let reading_of = |f: u32| {
        let face = mesh.face(f as usize);
        (face.len(), cycle(face, readings[f as usize]))
    };
    let mut keys: Vec<u64> = (0..mesh.num_faces())
        .into_par_iter()
        .map(|f| {
            let face = mesh.face(f);
            (u64::from(hash_cycle(face.len(), cycle(face, readings[f]))) << 32) | f as u64
        })
        .collect();
    keys.par_sort_unstable();
    let same = |a: u32, b: u32| {
        let ((la, ra), (lb, rb)) = (reading_of(a), reading_of(b));
        la == lb && ra.eq(rb)
    };
    let mut out = Vec::new();
    let mut run: Vec<u32> = Vec::new();
    let mut i = 0;
    while i < keys.len() {
        let mut j = i + 1;
        while j < keys.len() && keys[j] >> 32 == keys[i] >> 32 {
            j += 1;
        }
        if j - i > 1 {
            run.clear();
            run.extend(keys[i..j].iter().map(|&k| entry_corner(k)));
            // Equal readings end up adjacent, lowest face first.
            run.sort_unstable_by(|&a, &b| {
                let ((la, ra), (lb, rb)) = (reading_of(a), reading_of(b));
                la.cmp(&lb).then_with(|| ra.cmp(rb)).then(a.cmp(&b))
            });
            for w in run.windows(2) {
                if same(w[0], w[1]) {
                    out.push(w[1]);
                }
            }
        }
        i = j;
    }
    out.sort_unstable();
    out
}

// ---------------------------------------------------------------------------------------------
// Internals.

#[allow(clippy::cast_possible_wrap)] // Counts of a mesh in memory fit in i64.
fn euler(v: usize, e: usize, f: usize) -> i64 {
    v as i64 - e as i64 + f as i64
}

#[allow(clippy::cast_possible_wrap)]
fn genus_from(defined: bool, components: usize, chi: i64, loops: usize) -> Option<i64> {
    if !defined {
        return None;
    }
    let twice = 2 * components as i64 - chi - loops as i64;
    (twice >= 0 && twice % 2 == 0).then_some(twice / 2)
}

fn referenced_mask(mesh: &PolyMesh) -> Vec<bool> {
    let mut referenced = vec![false; mesh.num_vertices()];
    for &v in mesh.corner_positions() {
        referenced[v as usize] = true;
    }
    referenced
}

/// The start of the lexicographically least rotation of the cyclic sequence
/// `at(0), ..., at(k - 1)`, in O(k) time and O(1) memory: two candidate starts `i < j` are
/// compared over a common length `l`; at the first difference the larger candidate and the
/// `l` starts after it are ruled out (none of them can start a smaller rotation), so the
/// candidates advance by `l + 1` and the total work is at most `3k` comparisons.
fn least_rotation(k: usize, at: impl Fn(usize) -> u32) -> usize {
    let (mut i, mut j, mut l) = (0usize, 1usize, 0usize);
    while i < k && j < k && l < k {
        let (a, b) = (at((i + l) % k), at((j + l) % k));
        if a == b {
            l += 1;
            continue;
        }
        if a > b {
            i += l + 1;
        } else {
            j += l + 1;
        }
        if i == j {
            j += 1;
        }
        l = 0;
    }
    i.min(j)
}

/// Where the canonical reading of the cyclic sequence `face` starts and whether it goes
/// forward: the lexicographically smallest of all rotations and their reversals (forward on a
/// tie). O(k) for a face of k corners.
fn canonical_reading(face: &[u32]) -> (usize, bool) {
    let k = face.len();
    if k == 0 {
        return (0, true);
    }
    // The usual case: the smallest vertex occurs once, so the reading starts there, in the
    // direction of its smaller neighbour (equal neighbours need the general comparison).
    let (mut min, mut at, mut count) = (face[0], 0, 1);
    for (i, &v) in face.iter().enumerate().skip(1) {
        if v < min {
            (min, at, count) = (v, i, 1);
        } else if v == min {
            count += 1;
        }
    }
    if count == 1 {
        let (next, prev) = (face[(at + 1) % k], face[(at + k - 1) % k]);
        if next != prev {
            return (at, next < prev);
        }
        let backward = (at, false);
        return if cycle(face, backward).lt(cycle(face, (at, true))) {
            backward
        } else {
            (at, true)
        };
    }
    let forward = least_rotation(k, |i| face[i]);
    // The reversed sequence r(i) = face[k - 1 - i]; its rotation by s reads face backwards
    // from index k - 1 - s.
    let s = least_rotation(k, |i| face[k - 1 - i]);
    let backward = (k - 1 - s, false);
    if cycle(face, backward).lt(cycle(face, (forward, true))) {
        backward
    } else {
        (forward, true)
    }
}

/// The cyclic sequence `face` read from `start`, forward or backward.
fn cycle(face: &[u32], (start, forward): (usize, bool)) -> impl Iterator<Item = u32> + '_ {
    let k = face.len();
    (0..k).map(move |j| {
        // start < k and j < k: one subtraction replaces the modulo.
        let i = if forward { start + j } else { start + k - j };
        face[if i >= k { i - k } else { i }]
    })
}

/// A 32-bit hash of a sequence of `len` words (FxHash-style mixing, then the high half of a
/// 64-bit finaliser). Only speeds up the search: equal hashes are compared exactly.
fn hash_cycle(len: usize, words: impl Iterator<Item = u32>) -> u32 {
    let mut h = len as u64;
    for v in words {
        h = (h.rotate_left(5) ^ u64::from(v)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    // splitmix64's finaliser spreads the bits.
    h ^= h >> 30;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    (h >> 32) as u32
}

struct EdgeClasses {
    num_edges: usize,
    boundary: Vec<[u32; 2]>,
    non_manifold: Vec<[u32; 2]>,
    inconsistent: Vec<[u32; 2]>,
}

fn classify_edges(mesh: &PolyMesh, table: &EdgeTable) -> EdgeClasses {
    let cp = mesh.corner_positions();
    let mut out = EdgeClasses {
        num_edges: 0,
        boundary: Vec::new(),
        non_manifold: Vec::new(),
        inconsistent: Vec::new(),
    };
    table.for_each_edge(|v, w, sides| {
        out.num_edges += 1;
        match sides.len() {
            1 => {
                let c = entry_corner(sides[0]) as usize;
                let a = cp[c];
                out.boundary.push([a, if a == v { w } else { v }]);
            }
            2 => {
                let a0 = cp[entry_corner(sides[0]) as usize];
                let a1 = cp[entry_corner(sides[1]) as usize];
                if a0 == a1 {
                    out.inconsistent.push([a0, if a0 == v { w } else { v }]);
                }
            }
            _ => out.non_manifold.push([v, w]),
        }
    });
    out
}

fn non_manifold_vertices_from(
    mesh: &PolyMesh,
    edges: &EdgeClasses,
    wedges: &mut Wedges,
) -> Vec<u32> {
    let counts = wedges.fan_counts(mesh.num_vertices(), mesh.corner_positions());
    let mut bad: Vec<bool> = counts.iter().map(|&n| n > 1).collect();
    for &[a, b] in &edges.non_manifold {
        bad[a as usize] = true;
        bad[b as usize] = true;
    }
    (0..mesh.num_vertices())
        .filter(|&v| bad[v])
        .map(idx)
        .collect()
}

/// One boundary side: from corner `c` (vertex `a`) to corner `next[c]` (vertex `b`), with the
/// fans of those corners.
#[derive(Clone, Copy)]
struct BoundarySide {
    a: u32,
    b: u32,
    fan_a: u32,
    fan_b: u32,
}

/// Lists of side indices grouped by a key (a fan or a vertex), each list ascending, with a
/// cursor per list that skips sides already used: finding the first unused side of a list
/// costs O(log n) plus the used sides skipped, each skipped once.
struct SideLists {
    /// `(key << 32) | side`, sorted.
    entries: Vec<u64>,
    /// Per entry that starts a list: the position of the list's first possibly unused entry.
    cursor: Vec<u32>,
}

impl SideLists {
    fn new(mut entries: Vec<u64>) -> Self {
        entries.sort_unstable();
        let cursor = (0..idx(entries.len())).collect();
        Self { entries, cursor }
    }

    /// The lowest unused side in the list of `key`.
    fn first_unused(&mut self, key: u32, used: &[bool]) -> Option<usize> {
        let k = u64::from(key);
        let start = self.entries.partition_point(|&e| e >> 32 < k);
        if self.entries.get(start).is_none_or(|&e| e >> 32 != k) {
            return None;
        }
        let mut i = self.cursor[start] as usize;
        while let Some(&e) = self.entries.get(i) {
            if e >> 32 != k {
                break;
            }
            let side = entry_corner(e) as usize;
            if !used[side] {
                self.cursor[start] = idx(i);
                return Some(side);
            }
            i += 1;
        }
        self.cursor[start] = idx(i);
        None
    }
}

/// Chains the boundary sides into loops (see the module docs). At each vertex the next side
/// is, in order of preference: an unused side leaving the vertex in the fan we arrived in, one
/// arriving in that fan (a misoriented neighbour), one leaving in another fan, one arriving in
/// another fan; among equals the lowest side. O(B log B) for B boundary sides.
fn boundary_loops_from(mesh: &PolyMesh, table: &EdgeTable, wedges: &mut Wedges) -> Vec<Vec<u32>> {
    let cp = mesh.corner_positions();
    let mut sides: Vec<BoundarySide> = Vec::new();
    table.for_each_edge(|_, _, s| {
        if s.len() == 1 {
            let c = entry_corner(s[0]);
            let n = table.next[c as usize];
            sides.push(BoundarySide {
                a: cp[c as usize],
                b: cp[n as usize],
                fan_a: wedges.root(c),
                fan_b: wedges.root(n),
            });
        }
    });
    if sides.is_empty() {
        return Vec::new();
    }
    let keyed = |key: fn(&BoundarySide) -> u32| {
        SideLists::new(
            sides
                .iter()
                .enumerate()
                .map(|(i, s)| (u64::from(key(s)) << 32) | i as u64)
                .collect(),
        )
    };
    // A fan's root is a corner at the fan's vertex, so a fan key also fixes the vertex.
    let mut out_of_fan = keyed(|s| s.fan_a);
    let mut into_fan = keyed(|s| s.fan_b);
    let mut out_of_vertex = keyed(|s| s.a);
    let mut into_vertex = keyed(|s| s.b);

    let mut used = vec![false; sides.len()];
    let mut loops = Vec::new();
    for e0 in 0..sides.len() {
        if used[e0] {
            continue;
        }
        used[e0] = true;
        let start = sides[e0];
        let mut verts = vec![start.a];
        let (mut cur, mut fan) = (start.b, start.fan_b);
        loop {
            // Continue in the fan we arrived in, along the face direction; that closes the loop
            // when it leads back to the first side.
            if start.a == cur && start.fan_a == fan {
                break;
            }
            let same_fan = out_of_fan
                .first_unused(fan, &used)
                .or_else(|| into_fan.first_unused(fan, &used));
            let next = match same_fan {
                Some(i) => i,
                // Back at the start vertex without a continuation in the same fan: close.
                None if cur == start.a => break,
                None => match out_of_vertex
                    .first_unused(cur, &used)
                    .or_else(|| into_vertex.first_unused(cur, &used))
                {
                    Some(i) => i,
                    // A dead end (only in broken boundaries): end the chain here.
                    None => {
                        verts.push(cur);
                        break;
                    }
                },
            };
            used[next] = true;
            verts.push(cur);
            let s = sides[next];
            (cur, fan) = if s.a == cur {
                (s.b, s.fan_b)
            } else {
                (s.a, s.fan_a)
            };
        }
        loops.push(verts);
    }
    loops
}

fn components_from(mesh: &PolyMesh) -> (usize, Vec<u32>) {
    let mut uf = UnionFind::new(mesh.num_vertices());
    for face in mesh.faces() {
        for &v in &face[1..] {
            uf.union(face[0], v);
        }
    }
    // Label roots in order of first face.
    let mut label = vec![u32::MAX; mesh.num_vertices()];
    let mut labels = Vec::with_capacity(mesh.num_faces());
    let mut n = 0u32;
    for face in mesh.faces() {
        let r = uf.find(face[0]) as usize;
        if label[r] == u32::MAX {
            label[r] = n;
            n += 1;
        }
        labels.push(label[r]);
    }
    (n as usize, labels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point3;

    fn mesh(positions: usize, faces: &[&[u32]]) -> PolyMesh {
        let p = (0..positions)
            .map(|i| {
                #[allow(clippy::cast_precision_loss)]
                let x = i as f32;
                Point3::new(x, (x * 0.7).sin(), (x * 1.3).cos())
            })
            .collect();
        PolyMesh::from_polygons(p, faces).unwrap()
    }

    #[test]
    fn cube_is_a_watertight_sphere() {
        let r = analyze(&crate::shapes::unit_cube());
        assert_eq!(r.num_edges, 12);
        assert_eq!(r.euler_characteristic, 2);
        assert_eq!(r.genus, Some(0));
        assert!(r.is_watertight && r.is_closed && r.is_manifold && r.is_oriented);
        assert!((r.area - 6.0).abs() < 1e-12);
        assert!((r.signed_volume - 1.0).abs() < 1e-12);
        assert_eq!(r.bbox, Some([[0.0; 3], [1.0; 3]]));
        assert_eq!(r.num_components, 1);
        assert!(r.boundary_loops.is_empty());
    }

    #[test]
    fn single_triangle_has_one_loop_in_face_direction() {
        let m = mesh(3, &[&[0, 1, 2]]);
        assert_eq!(boundary_edges(&m), vec![[0, 1], [2, 0], [1, 2]]);
        assert_eq!(boundary_loops(&m), vec![vec![0, 1, 2]]);
        assert_eq!(euler_characteristic(&m), 1);
        assert_eq!(genus(&m), Some(0));
    }

    #[test]
    fn edge_shared_by_three_faces_is_non_manifold() {
        let m = mesh(5, &[&[0, 1, 2], &[1, 0, 3], &[0, 1, 4]]);
        assert_eq!(non_manifold_edges(&m), vec![[0, 1]]);
        assert_eq!(non_manifold_vertices(&m), vec![0, 1]);
        assert!(!is_manifold(&m));
        assert_eq!(genus(&m), None);
    }

    #[test]
    fn flipped_face_is_an_orientation_problem_not_a_manifold_one() {
        // Both faces run from 2 to 0.
        let m = mesh(4, &[&[0, 1, 2], &[0, 3, 2]]);
        assert_eq!(inconsistently_oriented_edges(&m), vec![[2, 0]]);
        assert!(non_manifold_edges(&m).is_empty());
        assert!(is_manifold(&m));
        assert!(!is_oriented(&m));
    }

    #[test]
    fn bowtie_vertex_has_two_fans_and_two_loops_touch_there() {
        // Two triangles sharing only vertex 0.
        let m = mesh(5, &[&[0, 1, 2], &[0, 3, 4]]);
        assert_eq!(non_manifold_vertices(&m), vec![0]);
        assert_eq!(vertex_fan_counts(&m)[0], 2);
        let loops = boundary_loops(&m);
        assert_eq!(loops.len(), 2, "{loops:?}");
        assert!(loops.iter().all(|l| l.len() == 3));
        assert_eq!(num_components(&m), 1);
        assert_eq!(face_components(&m), vec![0, 0]);
    }

    #[test]
    fn components_unreferenced_and_degenerate() {
        let m = mesh(8, &[&[0, 1, 2], &[3, 4, 5], &[3, 5, 5]]);
        assert_eq!(num_components(&m), 2);
        assert_eq!(unreferenced_vertices(&m), vec![6, 7]);
        assert_eq!(referenced_vertex_count(&m), 6);
        assert_eq!(degenerate_faces(&m), vec![2]);
    }

    #[test]
    fn collinear_triangle_is_degenerate() {
        let p = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 1.0),
            Point3::new(3.0, 3.0, 3.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let m = PolyMesh::from_polygons(p, &[[0u32, 1, 2], [0, 1, 3]]).unwrap();
        assert_eq!(degenerate_faces(&m), vec![0]);
    }

    #[test]
    fn duplicates_up_to_rotation_and_reversal() {
        let m = mesh(
            6,
            &[
                &[0, 1, 2],
                &[1, 2, 0],
                &[2, 1, 0],
                &[0, 1, 2, 3],
                &[0, 2, 1, 3],
                &[3, 2, 1, 0],
                &[4, 5, 0],
            ],
        );
        assert_eq!(duplicate_faces(&m), vec![1, 2, 5]);
    }

    fn canon(f: &[u32]) -> Vec<u32> {
        cycle(f, canonical_reading(f)).collect()
    }

    /// All 2k readings of a cycle, by brute force.
    fn brute_canon(f: &[u32]) -> Vec<u32> {
        let k = f.len();
        (0..k)
            .flat_map(|s| [(s, true), (s, false)])
            .map(|r| cycle(f, r).collect::<Vec<u32>>())
            .min()
            .unwrap_or_default()
    }

    #[test]
    fn canonical_reading_handles_repeated_minimum() {
        assert_eq!(canon(&[3, 0, 5, 0, 4, 9]), [0, 3, 9, 4, 0, 5]);
        assert_eq!(canon(&[0, 5, 3, 9, 4, 0]), [0, 0, 4, 9, 3, 5]);
        assert_eq!(canon(&[2, 1, 0]), [0, 1, 2]);
        assert_eq!(canon(&[1, 1, 1]), [1, 1, 1]);
        assert_eq!(canon(&[1, 0, 1, 0]), [0, 1, 0, 1]);
    }

    proptest::proptest! {
        /// The linear-time canonical reading equals the smallest of all 2k readings.
        #[test]
        fn canonical_reading_is_the_least_reading(
            f in proptest::collection::vec(0u32..4, 1..24),
        ) {
            proptest::prop_assert_eq!(canon(&f), brute_canon(&f));
        }
    }

    /// The review's reproduction: `f` with three vertices and then 40 000 corners on the
    /// smallest vertex made the canonical-rotation search quadratic (11 s for an 80 KB file).
    /// Each face is now canonicalised once in linear time.
    #[test]
    fn face_repeating_its_smallest_vertex_is_linear_not_quadratic() {
        let mut big = vec![1u32, 2, 3];
        big.extend(std::iter::repeat_n(0, 40_000));
        let mut rotated = big.clone();
        rotated.rotate_left(7_000);
        rotated.reverse();
        let m = mesh(4, &[&big, &rotated, &[0, 1, 2]]);
        assert_eq!(duplicate_faces(&m), vec![1]);
        let r = analyze(&m);
        assert_eq!(r.duplicate_faces, vec![1]);
        assert_eq!(r.repeated_vertex_faces, vec![0, 1]);
        assert!(!r.is_watertight);
        assert_eq!(r.genus, None);
        let mut expected = vec![0u32; 40_000];
        expected.extend([1, 2, 3]);
        assert_eq!(canon(&big), expected);
    }

    /// A vertex on many boundary sides (a bowtie of many triangles) made loop chaining scan
    /// all sides at the vertex on every visit (0.8 s for 20 000 triangles, quadratic); the
    /// per-fan lists make it O(B log B). The hub has the largest index, so that loops start
    /// away from it and pass through it.
    #[test]
    fn vertex_on_many_boundary_edges_chains_in_n_log_n() {
        let n = 20_000u32;
        let hub = 2 * n;
        let faces: Vec<Vec<u32>> = (0..n).map(|i| vec![hub, 2 * i, 2 * i + 1]).collect();
        let refs: Vec<&[u32]> = faces.iter().map(Vec::as_slice).collect();
        let m = mesh(1 + 2 * n as usize, &refs);
        let loops = boundary_loops(&m);
        assert_eq!(loops.len(), n as usize);
        for (i, l) in loops.iter().enumerate() {
            let i = u32::try_from(i).unwrap();
            // Each loop starts at its smallest edge (2i, 2i + 1), in face direction.
            assert_eq!(l, &[2 * i, 2 * i + 1, hub]);
        }
        assert_eq!(non_manifold_vertices(&m), vec![hub]);
        assert_eq!(vertex_fan_counts(&m)[hub as usize], n);
    }

    /// `f 1 2 1 3` and `f 1 1 1` pass the edge tests (every edge used twice in opposite
    /// directions, or no edges at all) but bound nothing: not watertight, no genus.
    #[test]
    fn face_repeating_a_vertex_is_not_watertight() {
        for face in [&[0u32, 1, 0, 2][..], &[0, 0, 0]] {
            let r = analyze(&mesh(3, &[face]));
            assert!(r.is_closed && r.is_oriented, "{face:?}");
            assert!(!r.is_watertight, "{face:?}");
            assert_eq!(r.genus, None, "{face:?}");
            assert_eq!(r.repeated_vertex_faces, vec![0]);
            assert!(!is_watertight(&mesh(3, &[face])));
        }
    }

    #[test]
    fn mesh_without_faces_is_not_watertight() {
        let r = analyze(&PolyMesh::new());
        assert!(r.is_closed && r.is_manifold && r.is_oriented);
        assert!(!r.is_watertight);
        assert!(!is_watertight(&PolyMesh::new()));
        let points_only =
            PolyMesh::from_polygons(vec![luxel_math::Point3::ZERO; 4], &[] as &[[u32; 3]]).unwrap();
        assert!(!analyze(&points_only).is_watertight);
    }

    #[test]
    fn quad_strip_counts() {
        // 2x1 quads: 6 vertices, 7 edges, 2 faces, one loop of 6.
        let m = mesh(6, &[&[0, 1, 4, 3], &[1, 2, 5, 4]]);
        let r = analyze(&m);
        assert_eq!(r.num_edges, 7);
        assert_eq!(r.euler_characteristic, 1);
        assert_eq!(r.boundary_loops, vec![vec![0, 1, 2, 5, 4, 3]]);
        assert_eq!(r.genus, Some(0));
        assert!(!r.is_closed && r.is_manifold && r.is_oriented && !r.is_watertight);
        assert_eq!(edges(&m).len(), edge_count(&m));
    }

    #[test]
    fn empty_mesh() {
        let r = analyze(&PolyMesh::new());
        assert_eq!(r.num_faces, 0);
        assert_eq!(r.euler_characteristic, 0);
        assert_eq!(r.bbox, None);
        // χ = 0 with no components: genus (2·0 − 0 − 0) / 2.
        assert_eq!(r.genus, Some(0));
        assert!(!r.is_watertight);
    }
}
