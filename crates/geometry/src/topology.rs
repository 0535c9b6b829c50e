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
//!   **watertight** when it is closed, manifold and oriented (it then bounds a volume, and
//!   [`crate::measure::signed_volume`] is meaningful).
//!
//! # Cost
//! Edges are found by bucketing each face side under its smaller vertex index (a counting
//! sort) and sorting each small bucket, so the edge table is built in O(n) time and linear
//! memory; fans and components use union-find. Duplicate faces sort hashes of canonical face
//! forms, in O(n log n). Per-face sums and the sort run in parallel (rayon) and give the same
//! result for any number of threads.
//!
//! Every function requires a mesh whose indices are in range ([`PolyMesh::validate`]); it
//! panics on an index past the end of `positions`.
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

use crate::measure;
use crate::mesh::PolyMesh;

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
    /// Faces with the same cycle of vertices as an earlier face (up to rotation and
    /// reversal); the first copy is not listed. Ascending.
    pub duplicate_faces: Vec<u32>,
    /// Number of vertex-connected components of the faces.
    pub num_components: usize,
    /// χ = V − E + F over referenced vertices.
    pub euler_characteristic: i64,
    /// Total genus `(2C − χ − B) / 2`; `None` unless the mesh is manifold and oriented.
    pub genus: Option<i64>,
    /// No non-manifold edges and no non-manifold vertices.
    pub is_manifold: bool,
    /// No boundary edges.
    pub is_closed: bool,
    /// No inconsistently oriented edges.
    pub is_oriented: bool,
    /// Closed, manifold and oriented.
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
/// the faces for area, volume and degeneracy, one sort for duplicates.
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
        .map(crate::mesh::to_u32)
        .collect();
    let euler_characteristic = euler(num_referenced_vertices, edges.num_edges, mesh.num_faces());
    let is_manifold = edges.non_manifold.is_empty() && non_manifold_vertices.is_empty();
    let is_closed = edges.boundary.is_empty();
    let is_oriented = edges.inconsistent.is_empty();
    let genus = genus_from(
        is_manifold && is_oriented,
        num_components,
        euler_characteristic,
        boundary_loops.len(),
    );
    // One parallel pass over the faces for area, volume and degeneracy, summed as
    // `measure::surface_area` and `measure::signed_volume` sum (same chunks, same order).
    let bounds = measure::bounding_box(mesh);
    let centre = measure::volume_centre(bounds);
    let parts = measure::chunked(mesh.num_faces(), |faces| {
        let (mut area, mut six_v, mut degenerate) = (0.0, 0.0, Vec::new());
        let mut scratch = Vec::new();
        for f in faces {
            let a = measure::face_area(mesh, f);
            area += a;
            six_v += measure::face_six_volume(mesh, f, centre);
            if is_degenerate(mesh, f, 2.0 * a, DEGENERATE_RELATIVE_HEIGHT, &mut scratch) {
                degenerate.push(crate::mesh::to_u32(f));
            }
        }
        (area, six_v, degenerate)
    });
    let area = parts.iter().fold(0.0, |s, p| s + p.0);
    let signed_volume = parts.iter().fold(0.0, |s, p| s + p.1) / 6.0;
    let degenerate_faces = parts.into_iter().flat_map(|p| p.2).collect();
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
        degenerate_faces,
        duplicate_faces: duplicate_faces(mesh),
        num_components,
        euler_characteristic,
        genus,
        is_manifold,
        is_closed,
        is_oriented,
        is_watertight: is_closed && is_manifold && is_oriented,
        area,
        signed_volume,
        bbox: bounds.map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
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
        .map(crate::mesh::to_u32)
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
    let mut out = Vec::with_capacity(table.entries.len() / 2 + 1);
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
    wedges.fan_counts(mesh)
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
/// oriented mesh; `None` when the mesh is not manifold, not oriented, or the formula does not
/// give a non-negative integer.
#[must_use]
pub fn genus(mesh: &PolyMesh) -> Option<i64> {
    let table = EdgeTable::new(mesh);
    let edges = classify_edges(mesh, &table);
    let mut wedges = Wedges::new(mesh, &table);
    let non_manifold_vertices = non_manifold_vertices_from(mesh, &edges, &mut wedges);
    let loops = boundary_loops_from(mesh, &table, &mut wedges);
    let chi = euler(
        referenced_vertex_count(mesh),
        edges.num_edges,
        mesh.num_faces(),
    );
    genus_from(
        edges.non_manifold.is_empty()
            && non_manifold_vertices.is_empty()
            && edges.inconsistent.is_empty(),
        num_components(mesh),
        chi,
        loops.len(),
    )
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

/// Closed, manifold and oriented: the mesh bounds a volume.
#[must_use]
pub fn is_watertight(mesh: &PolyMesh) -> bool {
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
    let parts = measure::chunked(mesh.num_faces(), |faces| {
        let mut scratch = Vec::new();
        faces
            .filter(|&f| {
                let twice_area = 2.0 * measure::face_area(mesh, f);
                is_degenerate(mesh, f, twice_area, tolerance, &mut scratch)
            })
            .map(crate::mesh::to_u32)
            .collect::<Vec<u32>>()
    });
    parts.concat()
}

/// Whether face `f`, of area `twice_area / 2`, repeats a vertex or is flat within `tolerance`.
fn is_degenerate(
    mesh: &PolyMesh,
    f: usize,
    twice_area: f64,
    tolerance: f64,
    scratch: &mut Vec<u32>,
) -> bool {
    let face = mesh.face(f);
    if has_repeated_vertex(face, scratch).is_some() {
        return true;
    }
    let mut longest2 = 0.0f64;
    let mut prev = mesh.positions[face[face.len() - 1] as usize].as_f64();
    for &v in face {
        let p = mesh.positions[v as usize].as_f64();
        longest2 = longest2.max((p - prev).length_squared());
        prev = p;
    }
    // A NaN area (from NaN coordinates) counts as degenerate.
    twice_area.is_nan() || twice_area <= tolerance * longest2
}

/// Faces whose cycle of vertices equals that of an earlier face, up to rotation and reversal
/// (so `[0, 1, 2]`, `[1, 2, 0]` and `[2, 1, 0]` are copies of each other, while `[0, 1, 2, 3]`
/// and `[0, 2, 1, 3]` are not). The first copy is not listed. Ascending.
#[must_use]
pub fn duplicate_faces(mesh: &PolyMesh) -> Vec<u32> {
    // Sort faces by a 32-bit hash of their canonical form (rotated to start at the smallest
    // vertex, read in the direction that is lexicographically smaller), the face index in the
    // low bits; then compare canonical forms exactly within runs of equal hashes.
    let nf = mesh.num_faces();
    let mut keys: Vec<u64> = (0..nf)
        .into_par_iter()
        .map(|f| {
            let face = mesh.face(f);
            let hash = cycle_hash(face, canonical_reading(face));
            (u64::from(hash) << 32) | f as u64
        })
        .collect();
    keys.par_sort_unstable();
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
            let canon = |f: u32| {
                let face = mesh.face(f as usize);
                (face.len(), canonical_iter(face, canonical_reading(face)))
            };
            // Equal forms end up adjacent, lowest face first.
            run.sort_by(|&a, &b| {
                let ((la, ia), (lb, ib)) = (canon(a), canon(b));
                la.cmp(&lb).then_with(|| ia.cmp(ib)).then(a.cmp(&b))
            });
            for w in run.windows(2) {
                let ((la, ia), (lb, ib)) = (canon(w[0]), canon(w[1]));
                if la == lb && ia.eq(ib) {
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
// Internals shared with `halfedge`.

#[allow(clippy::cast_possible_wrap)] // Counts of a mesh in memory fit in i64.
fn euler(v: usize, e: usize, f: usize) -> i64 {
    v as i64 - e as i64 + f as i64
}

#[allow(clippy::cast_possible_wrap)]
fn genus_from(manifold_oriented: bool, components: usize, chi: i64, loops: usize) -> Option<i64> {
    if !manifold_oriented {
        return None;
    }
    let twice = 2 * components as i64 - chi - loops as i64;
    (twice >= 0 && twice % 2 == 0).then_some(twice / 2)
}

fn referenced_mask(mesh: &PolyMesh) -> Vec<bool> {
    let mut referenced = vec![false; mesh.num_vertices()];
    for &v in &mesh.corner_positions {
        referenced[v as usize] = true;
    }
    referenced
}

/// The first vertex that occurs twice in `face`, if any. `scratch` is reused between calls so
/// that large faces are checked by sorting without a fresh allocation.
pub(crate) fn has_repeated_vertex(face: &[u32], scratch: &mut Vec<u32>) -> Option<u32> {
    if face.len() <= 16 {
        for (i, &a) in face.iter().enumerate() {
            if face[i + 1..].contains(&a) {
                return Some(a);
            }
        }
        None
    } else {
        scratch.clear();
        scratch.extend_from_slice(face);
        scratch.sort_unstable();
        scratch.windows(2).find(|w| w[0] == w[1]).map(|w| w[0])
    }
}

/// Where the canonical reading of the cyclic sequence `face` starts and whether it goes
/// forward: the lexicographically smallest of all rotations and their reversals (it starts at
/// an occurrence of the smallest vertex).
fn canonical_reading(face: &[u32]) -> (usize, bool) {
    let Some(&m) = face.iter().min() else {
        return (0, true);
    };
    let mut best = (0, true);
    let mut found = false;
    for start in (0..face.len()).filter(|&i| face[i] == m) {
        for forward in [true, false] {
            let better = !found
                || canonical_iter(face, (start, forward))
                    .cmp(canonical_iter(face, best))
                    .is_lt();
            if better {
                best = (start, forward);
                found = true;
            }
        }
    }
    best
}

/// The cyclic sequence `face` read from `start`, forward or backward.
fn canonical_iter(face: &[u32], (start, forward): (usize, bool)) -> impl Iterator<Item = u32> + '_ {
    let k = face.len();
    (0..k).map(move |j| {
        if forward {
            face[(start + j) % k]
        } else {
            face[(start + k - j) % k]
        }
    })
}

/// A 32-bit hash of a face's canonical reading (FxHash-style mixing, then the high half of a
/// 64-bit finaliser).
fn cycle_hash(face: &[u32], reading: (usize, bool)) -> u32 {
    let mut h = face.len() as u64;
    for v in canonical_iter(face, reading) {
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

/// All face sides of a mesh, bucketed under their smaller vertex index and sorted by the
/// larger one, so that the sides on one undirected edge are adjacent.
///
/// Entry layout: `(larger vertex << 32) | corner`, where the side runs from corner `corner`
/// to `next[corner]`. Self-loops (a side whose two corners use the same position) are left
/// out.
pub(crate) struct EdgeTable {
    /// Bucket of vertex `v`: `entries[starts[v]..starts[v + 1]]`.
    starts: Vec<u32>,
    entries: Vec<u64>,
    /// The next corner of the same face, per corner.
    pub(crate) next: Vec<u32>,
}

impl EdgeTable {
    pub(crate) fn new(mesh: &PolyMesh) -> Self {
        Self::from_faces(
            mesh.num_vertices(),
            &mesh.face_starts,
            &mesh.corner_positions,
        )
    }

    /// Builds the table from CSR faces: `face_starts` (faces + 1 offsets) into `corners`
    /// (position indices below `num_vertices`).
    pub(crate) fn from_faces(num_vertices: usize, face_starts: &[u32], corners: &[u32]) -> Self {
        let nc = corners.len();
        let mut next = vec![0u32; nc];
        // Count the sides per bucket (shifted by one for the prefix sum).
        let mut starts = vec![0u32; num_vertices + 1];
        for w in face_starts.windows(2) {
            let (s, e) = (w[0] as usize, w[1] as usize);
            for c in s..e {
                let n = if c + 1 == e { s } else { c + 1 };
                next[c] = crate::mesh::to_u32(n);
                let (a, b) = (corners[c], corners[n]);
                if a != b {
                    starts[a.min(b) as usize + 1] += 1;
                }
            }
        }
        for v in 0..num_vertices {
            starts[v + 1] += starts[v];
        }
        // Scatter, then sort each bucket (buckets hold ~6 entries on a triangle mesh).
        let mut fill = starts.clone();
        let mut entries = vec![0u64; starts[num_vertices] as usize];
        for (c, &n) in next.iter().enumerate() {
            let (a, b) = (corners[c], corners[n as usize]);
            if a != b {
                let slot = &mut fill[a.min(b) as usize];
                entries[*slot as usize] = (u64::from(a.max(b)) << 32) | c as u64;
                *slot += 1;
            }
        }
        drop(fill);
        for v in 0..num_vertices {
            entries[starts[v] as usize..starts[v + 1] as usize].sort_unstable();
        }
        Self {
            starts,
            entries,
            next,
        }
    }

    /// Calls `f(v, w, sides)` for every undirected edge `v < w`, in ascending `(v, w)` order,
    /// with the entries of its sides (decode with [`entry_corner`]), sorted by corner.
    pub(crate) fn for_each_edge(&self, mut f: impl FnMut(u32, u32, &[u64])) {
        for v in 0..self.starts.len() - 1 {
            let bucket = &self.entries[self.starts[v] as usize..self.starts[v + 1] as usize];
            let mut i = 0;
            while i < bucket.len() {
                let w = (bucket[i] >> 32) as u32;
                let mut j = i + 1;
                while j < bucket.len() && (bucket[j] >> 32) as u32 == w {
                    j += 1;
                }
                f(crate::mesh::to_u32(v), w, &bucket[i..j]);
                i = j;
            }
        }
    }
}

/// The corner a table entry starts at.
#[inline]
#[allow(clippy::cast_possible_truncation)] // The low 32 bits hold the corner.
pub(crate) fn entry_corner(e: u64) -> u32 {
    e as u32
}

/// The face that contains corner `c`.
pub(crate) fn face_of_corner(face_starts: &[u32], c: u32) -> u32 {
    crate::mesh::to_u32(face_starts.partition_point(|&s| s <= c) - 1)
}

struct EdgeClasses {
    num_edges: usize,
    boundary: Vec<[u32; 2]>,
    non_manifold: Vec<[u32; 2]>,
    inconsistent: Vec<[u32; 2]>,
}

fn classify_edges(mesh: &PolyMesh, table: &EdgeTable) -> EdgeClasses {
    let cp = &mesh.corner_positions;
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

/// Minimal union-find (disjoint-set forest) with path halving and union by rank.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    rank: Vec<u8>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            parent: (0..crate::mesh::to_u32(n)).collect(),
            rank: vec![0; n],
        }
    }

    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            let gp = self.parent[p as usize];
            self.parent[x as usize] = gp;
            x = gp;
        }
        x
    }

    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (ka, kb) = (self.rank[ra as usize], self.rank[rb as usize]);
        if ka < kb {
            self.parent[ra as usize] = rb;
        } else {
            self.parent[rb as usize] = ra;
            if ka == kb {
                self.rank[ra as usize] += 1;
            }
        }
    }
}

/// The fans ("wedges") of the corners: a union-find over corners in which two corners at the
/// same vertex are joined when their faces share an edge at that vertex.
pub(crate) struct Wedges {
    uf: UnionFind,
}

impl Wedges {
    pub(crate) fn new(mesh: &PolyMesh, table: &EdgeTable) -> Self {
        Self::from_faces(&mesh.corner_positions, table)
    }

    pub(crate) fn from_faces(corners: &[u32], table: &EdgeTable) -> Self {
        let mut uf = UnionFind::new(corners.len());
        table.for_each_edge(|v, _, sides| {
            // The corners of this edge's sides at `v` form one fan, and so do those at `w`.
            let (mut first_v, mut first_w) = (None, None);
            for &e in sides {
                let c = entry_corner(e);
                let n = table.next[c as usize];
                let (cv, cw) = if corners[c as usize] == v {
                    (c, n)
                } else {
                    (n, c)
                };
                match first_v {
                    None => first_v = Some(cv),
                    Some(f) => uf.union(f, cv),
                }
                match first_w {
                    None => first_w = Some(cw),
                    Some(f) => uf.union(f, cw),
                }
            }
        });
        // A self-loop side joins its two corners, which sit at the same vertex.
        for (c, &n) in table.next.iter().enumerate() {
            if corners[c] == corners[n as usize] {
                uf.union(crate::mesh::to_u32(c), n);
            }
        }
        Self { uf }
    }

    pub(crate) fn root(&mut self, corner: u32) -> u32 {
        self.uf.find(corner)
    }

    /// The number of distinct fans at each vertex.
    pub(crate) fn fan_counts(&mut self, mesh: &PolyMesh) -> Vec<u32> {
        fan_counts_of(&mut self.uf, mesh.num_vertices(), &mesh.corner_positions)
    }
}

/// Counts the distinct union-find roots among the corners of each vertex. The first root of
/// each vertex is kept in an array; the rare further roots are collected as (vertex, root)
/// pairs and deduplicated by sorting, so no list per vertex is built.
fn fan_counts_of(uf: &mut UnionFind, num_vertices: usize, corners: &[u32]) -> Vec<u32> {
    let mut first = vec![u32::MAX; num_vertices];
    let mut counts = vec![0u32; num_vertices];
    let mut extra: Vec<u64> = Vec::new();
    for (c, &v) in corners.iter().enumerate() {
        let r = uf.find(crate::mesh::to_u32(c));
        let slot = &mut first[v as usize];
        if *slot == u32::MAX {
            *slot = r;
            counts[v as usize] = 1;
        } else if *slot != r {
            extra.push((u64::from(v) << 32) | u64::from(r));
        }
    }
    // Vertices with more than one fan are rare: count their other roots exactly.
    extra.sort_unstable();
    extra.dedup();
    for e in extra {
        counts[(e >> 32) as usize] += 1;
    }
    counts
}

fn non_manifold_vertices_from(
    mesh: &PolyMesh,
    edges: &EdgeClasses,
    wedges: &mut Wedges,
) -> Vec<u32> {
    let counts = wedges.fan_counts(mesh);
    let mut bad = vec![false; mesh.num_vertices()];
    for (v, &n) in counts.iter().enumerate() {
        bad[v] = n > 1;
    }
    for &[a, b] in &edges.non_manifold {
        bad[a as usize] = true;
        bad[b as usize] = true;
    }
    (0..mesh.num_vertices())
        .filter(|&v| bad[v])
        .map(crate::mesh::to_u32)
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

fn boundary_loops_from(mesh: &PolyMesh, table: &EdgeTable, wedges: &mut Wedges) -> Vec<Vec<u32>> {
    let cp = &mesh.corner_positions;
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
    // Boundary sides incident to each vertex, as CSR.
    let nv = mesh.num_vertices();
    let mut inc_start = vec![0u32; nv + 1];
    for s in &sides {
        inc_start[s.a as usize + 1] += 1;
        inc_start[s.b as usize + 1] += 1;
    }
    for v in 0..nv {
        inc_start[v + 1] += inc_start[v];
    }
    let mut fill = inc_start.clone();
    let mut inc = vec![0u32; 2 * sides.len()];
    for (i, s) in sides.iter().enumerate() {
        for v in [s.a, s.b] {
            inc[fill[v as usize] as usize] = crate::mesh::to_u32(i);
            fill[v as usize] += 1;
        }
    }
    drop(fill);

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
            let candidates =
                &inc[inc_start[cur as usize] as usize..inc_start[cur as usize + 1] as usize];
            if start.a == cur && start.fan_a == fan {
                break;
            }
            let mut best: Option<(u8, usize)> = None;
            for &i in candidates {
                let i = i as usize;
                if used[i] {
                    continue;
                }
                let s = sides[i];
                let forward = s.a == cur;
                let same_fan = if forward {
                    s.fan_a == fan
                } else {
                    s.fan_b == fan
                };
                let rank = match (same_fan, forward) {
                    (true, true) => 0,
                    (true, false) => 1,
                    (false, true) => 2,
                    (false, false) => 3,
                };
                if best.is_none_or(|(r, _)| rank < r) {
                    best = Some((rank, i));
                }
            }
            let next = match best {
                Some((rank, i)) if rank <= 1 || cur != start.a => i,
                // Back at the start vertex without a continuation in the same fan: close.
                _ if cur == start.a => break,
                // A dead end (only in broken boundaries): end the chain here.
                _ => {
                    verts.push(cur);
                    break;
                }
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

    #[test]
    fn canonical_reading_handles_repeated_minimum() {
        let canon = |f: &[u32]| canonical_iter(f, canonical_reading(f)).collect::<Vec<_>>();
        assert_eq!(canon(&[3, 0, 5, 0, 4, 9]), [0, 3, 9, 4, 0, 5]);
        assert_eq!(canon(&[0, 5, 3, 9, 4, 0]), [0, 0, 4, 9, 3, 5]);
        assert_eq!(canon(&[2, 1, 0]), [0, 1, 2]);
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
        assert_eq!(r.genus, Some(0));
        assert!(r.is_watertight);
    }
}
