//! Subdivision surfaces: Loop's scheme for triangle meshes and Catmull-Clark's for any polygon
//! mesh, with boundaries, sharp and semi-sharp creases and corners, and attributes carried
//! through.
//!
//! [`subdivide`] refines a [`PolyMesh`] `levels` times with a [`Scheme`]:
//!
//! - **Loop** ([`Scheme::Loop`]): each triangle splits into four. The point on an interior
//!   edge AB with opposite vertices C and D is 3/8·(A+B) + 1/8·(C+D); an old vertex of valence
//!   n moves to (1 − n·β)·p + β·Σ neighbours, with Warren's β (3/16 for n = 3, else 3/(8n), the
//!   default, as libigl and Open3D) or Loop's original β = (5/8 − (3/8 + cos(2π/n)/4)²)/n (as
//!   OpenSubdiv, OpenMesh and MeshLab); see [`LoopWeights`].
//! - **Catmull-Clark** ([`Scheme::CatmullClark`]): a face point at each face's centroid; an
//!   edge point at the mean of the edge's two ends and its two face points; an old vertex moves
//!   to (Q + 2R + (n − 3)·S)/n, Q the mean of its faces' points, R the mean of its edges'
//!   midpoints, S its position. After one level every face is a quad.
//!
//! **Boundaries and creases** (both schemes; the rules are in `rules.rs`, OpenSubdiv's uniform
//! crease method). A boundary edge is infinitely sharp: its point is its midpoint. An edge
//! tagged with sharpness `s` ([`PolyMesh::edge_sharpness`], OBJ `t crease`, or every edge whose
//! dihedral angle exceeds [`SubdivisionOptions::crease_angle`]) follows the sharp rule while
//! `s ≥ 1` and blends sharp and smooth rules for `0 < s < 1`; each level takes 1 from it. A
//! vertex with one sharp edge is a dart and moves smoothly, with two it follows the crease
//! rule 3/4·p + 1/8·(a + b), with three or more, or a corner tag
//! ([`PolyMesh::vertex_sharpness`], OBJ `t corner`), it stays put. A boundary vertex with a
//! single face is a corner by default ([`SubdivisionOptions::boundary_corners`], OpenSubdiv's
//! default boundary rule). The output carries the creases and corners that are still sharp.
//!
//! **Attributes.** Per-vertex data (weights, colours, alphas, and uvs and normals stored per
//! vertex) is subdivided like the positions; per-corner uvs and normals are interpolated
//! linearly within faces, so seams stay where they were (see `attributes.rs`). Normals are
//! renormalized. Face ranges (objects, groups, materials) cover the children of their faces;
//! lines and points keep their vertices, which keep their indices: old vertices come first,
//! then one per edge (then, for Catmull-Clark, one per face).
//!
//! **What is refused** (an error naming the face or edge, 0-based): non-manifold edges (more
//! than two faces), faces that repeat a vertex, a face twice, polygons given
//! to Loop, a crease tag on two vertices without an edge between them, and a level whose
//! output would exceed [`SubdivisionOptions::memory_limit`] or 32-bit indices (the estimate is
//! made before any work). **What is accepted**: isolated vertices stay where they are;
//! non-manifold vertices, where separate fans of faces touch, are subdivided fan by fan with
//! the shared vertex held in place (as OpenSubdiv does); open boundaries; meshes whose faces
//! disagree in orientation; faces of zero area with distinct corners (collinear corners, as
//! in `ogre.obj`: the rules need no normal; for the crease angle such a face has none, and
//! its edges stay smooth).
//!
//! **Cost.** Each level takes time linear in the mesh (the edges are found by a counting sort
//! on their smaller vertex); positions are computed in parallel. The whole runs in `f64`.
//!
//! # Example
//! ```
//! use luxel_geometry::subdivision::{subdivide, Scheme, SubdivisionOptions};
//! use luxel_geometry::{analyze, shapes};
//!
//! let cube = shapes::unit_cube(); // six quads
//! let out = subdivide(&cube, Scheme::CatmullClark, 2, &SubdivisionOptions::default())?;
//! assert_eq!(out.mesh.num_faces(), 6 * 4 * 4);
//! assert!(analyze(&out.mesh).is_watertight);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod attributes;
mod catmull_clark;
#[path = "loop.rs"]
mod loop_scheme;
mod rules;
pub(crate) mod topology;

use luxel_math::{Normal3, Point2, Point3, Rgb};
use rayon::prelude::*;

use crate::mesh::{
    Attribute, EdgeSharpness, FaceRange, PolyMesh, PolyMeshParts, VertexSharpness, MAX_ELEMENTS,
    NO_INDEX,
};
use attributes::CornerAttribute;
use topology::Topology;

/// The most `f64`s of per-vertex data: position 3, weight 1, colour 3, alpha 1, uv 2,
/// normal 3.
const MAX_STRIDE: usize = 13;

/// The subdivision scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// Loop's scheme, for triangle meshes.
    Loop,
    /// Catmull-Clark's scheme, for any polygon mesh (quads after one level).
    CatmullClark,
}

/// The vertex weights of Loop subdivision.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LoopWeights {
    /// Warren's β: 3/16 at valence 3, 3/(8n) otherwise (libigl, Open3D).
    #[default]
    Warren,
    /// Loop's original β = (5/8 − (3/8 + cos(2π/n)/4)²)/n (OpenSubdiv, OpenMesh, MeshLab).
    Loop,
}

/// Options of [`subdivide`].
#[derive(Clone, Debug, PartialEq)]
pub struct SubdivisionOptions {
    /// Loop's vertex weights (ignored by Catmull-Clark). Default [`LoopWeights::Warren`].
    pub weights: LoopWeights,
    /// Tag every interior edge whose faces' normals differ by more than this many degrees
    /// (in `[0, 180]`) as infinitely sharp, beside the mesh's own tags. Default `None`: no
    /// automatic creases.
    pub crease_angle: Option<f64>,
    /// A boundary vertex with a single face is a corner and stays put. Default `true`
    /// (OpenSubdiv's default boundary rule); `false` moves it by the boundary crease rule.
    pub boundary_corners: bool,
    /// The most bytes the work may take, estimated before it starts. Default 8 GiB.
    pub memory_limit: u64,
}

impl Default for SubdivisionOptions {
    fn default() -> Self {
        Self {
            weights: LoopWeights::Warren,
            crease_angle: None,
            boundary_corners: true,
            memory_limit: 8 << 30,
        }
    }
}

/// The result of [`subdivide`]: the mesh and notes about the input.
#[derive(Clone, Debug, PartialEq)]
pub struct Subdivision {
    /// The subdivided mesh.
    pub mesh: PolyMesh,
    /// Vertices where separate fans of faces touch: each was held in place.
    pub non_manifold_vertices: Vec<u32>,
    /// Vertices no face uses: kept where they were.
    pub isolated_vertices: usize,
    /// Edges tagged sharp by [`SubdivisionOptions::crease_angle`].
    pub automatic_creases: usize,
}

/// The size of a subdivided mesh, from [`estimate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Vertices of the output.
    pub vertices: u64,
    /// Faces of the output.
    pub faces: u64,
    /// The most memory the work takes, in bytes (approximate).
    pub bytes: u64,
}

/// Why a mesh cannot be subdivided.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SubdivisionError {
    /// Loop subdivision was given a polygon.
    #[error(
        "Loop subdivision needs triangles, but face {face} has {corners} corners: triangulate \
         first, or use catmull-clark"
    )]
    NotTriangles {
        /// The face (0-based).
        face: usize,
        /// Its corner count.
        corners: usize,
    },
    /// An edge has more than two faces.
    #[error(
        "edge ({}, {}) is shared by {} faces ({}); subdivision and simplification need at \
         most two faces per edge (vertex and face indices start at 0)",
        vertices[0], vertices[1], faces.len(), list(faces)
    )]
    NonManifoldEdge {
        /// The edge's vertices.
        vertices: [u32; 2],
        /// Its faces.
        faces: Vec<usize>,
    },
    /// A face repeats a vertex.
    #[error("face {face} (vertices {}) is degenerate: {reason}", list(vertices))]
    DegenerateFace {
        /// The face (0-based).
        face: usize,
        /// Its vertices.
        vertices: Vec<u32>,
        /// What is wrong with it.
        reason: String,
    },
    /// Two faces have the same vertices.
    #[error("face {face} (vertices {}) repeats face {first}", list(vertices))]
    DuplicateFace {
        /// The later face.
        face: usize,
        /// The earlier one.
        first: usize,
        /// Their vertices.
        vertices: Vec<u32>,
    },
    /// A crease tag names two vertices that no edge joins.
    #[error("crease tag {tag} is on vertices {} and {}, which no edge joins", vertices[0], vertices[1])]
    NoSuchEdge {
        /// The tag (0-based, in [`PolyMesh::edge_sharpness`]).
        tag: usize,
        /// Its vertices.
        vertices: [u32; 2],
    },
    /// The output would be too large.
    #[error(
        "{levels} levels would make {faces} faces and {vertices} vertices, taking about {} of \
         memory; the limit is {} faces or vertices and {} of memory",
        gib(*bytes), MAX_ELEMENTS, gib(*limit)
    )]
    TooLarge {
        /// The levels asked for.
        levels: u32,
        /// The output's faces.
        faces: u64,
        /// The output's vertices.
        vertices: u64,
        /// The estimated memory, in bytes.
        bytes: u64,
        /// The memory limit, in bytes.
        limit: u64,
    },
    /// An option is out of range.
    #[error("{0}")]
    InvalidOption(String),
}

fn list<T: std::fmt::Display>(v: &[T]) -> String {
    let shown: Vec<String> = v.iter().take(8).map(ToString::to_string).collect();
    let more = if v.len() > 8 { ", ..." } else { "" };
    format!("{}{more}", shown.join(", "))
}

fn gib(bytes: u64) -> String {
    format!("{:.2} GiB", bytes as f64 / f64::from(1u32 << 30))
}

/// An edge sharpness tag: the edge's vertices and its sharpness.
type Crease = ([u32; 2], f32);

/// Where each kind of per-vertex data sits in a vertex's row of `f64`s.
#[derive(Clone, Copy, Debug, Default)]
struct Layout {
    stride: usize,
    weight: Option<usize>,
    color: Option<usize>,
    alpha: Option<usize>,
    uv: Option<usize>,
    normal: Option<usize>,
}

/// One level of the mesh as subdivision works on it.
#[derive(Clone, Debug)]
struct Level {
    layout: Layout,
    /// Per-vertex data, `layout.stride` values per vertex (position first).
    data: Vec<f64>,
    face_starts: Vec<u32>,
    corners: Vec<u32>,
    /// Edge sharpness tags still above 0.
    creases: Vec<Crease>,
    /// Corner sharpness of each vertex.
    corner: Vec<f32>,
    /// Vertices held in place whatever the tags (non-manifold, boundary corners).
    pinned: Vec<bool>,
    uvs: Option<CornerAttribute<Point2>>,
    normals: Option<CornerAttribute<Normal3>>,
}

impl Level {
    fn num_vertices(&self) -> usize {
        self.data.len() / self.layout.stride
    }

    fn num_faces(&self) -> usize {
        self.face_starts.len() - 1
    }

    /// The corner sharpness rules use: infinite where pinned.
    fn corner_sharpness(&self, v: usize) -> f32 {
        if self.pinned[v] {
            f32::INFINITY
        } else {
            self.corner[v]
        }
    }

    /// The sharpness of each edge from the tags (the largest where several name one edge);
    /// boundary edges are infinite.
    fn edge_sharpness(&self, topo: &Topology) -> Result<Vec<f32>, SubdivisionError> {
        let mut s = vec![0f32; topo.num_edges()];
        for (tag, &([a, b], t)) in self.creases.iter().enumerate() {
            let e = topo.find_edge(a, b).ok_or(SubdivisionError::NoSuchEdge {
                tag,
                vertices: [a, b],
            })?;
            s[e as usize] = s[e as usize].max(t);
        }
        for (e, s) in s.iter_mut().enumerate() {
            if topo.is_boundary(e) {
                *s = f32::INFINITY;
            }
        }
        Ok(s)
    }

    /// What the vertex rules need about every vertex's edges.
    fn vertex_edges(&self, topo: &Topology, sharpness: &[f32]) -> Vec<rules::VertexEdges> {
        let mut ve = vec![rules::VertexEdges::default(); self.num_vertices()];
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let s = sharpness[e];
            ve[a as usize].add(s, b);
            ve[b as usize].add(s, a);
        }
        ve
    }

    /// The sum of every vertex's neighbours' data (stride `layout.stride`), over its edges.
    fn neighbour_sums(&self, topo: &Topology) -> Vec<f64> {
        let d = self.layout.stride;
        let mut sums = vec![0f64; self.data.len()];
        for &[a, b] in &topo.edges {
            let (a, b) = (a as usize * d, b as usize * d);
            for j in 0..d {
                sums[a + j] += self.data[b + j];
                sums[b + j] += self.data[a + j];
            }
        }
        sums
    }

    /// The tags, corners and pins of the child level, whose edge points are numbered from
    /// `num_vertices()` in edge order and whose other new vertices follow them.
    fn child_tags(
        &self,
        topo: &Topology,
        sharpness: &[f32],
        child_vertices: usize,
    ) -> (Vec<Crease>, Vec<f32>, Vec<bool>) {
        let nv = self.num_vertices() as u32;
        let mut creases = Vec::new();
        for (e, &[a, b]) in topo.edges.iter().enumerate() {
            let s = rules::child_sharpness(sharpness[e]);
            if s > 0.0 && !topo.is_boundary(e) {
                let m = nv + e as u32;
                creases.push(([a, m], s));
                creases.push(([m, b], s));
            }
        }
        let mut corner: Vec<f32> = self
            .corner
            .iter()
            .map(|&s| rules::child_sharpness(s))
            .collect();
        corner.resize(child_vertices, 0.0);
        let mut pinned = self.pinned.clone();
        pinned.resize(child_vertices, false);
        (creases, corner, pinned)
    }
}

/// Subdivides `mesh` `levels` times with `scheme` (0 levels: a copy). See the
/// [module docs](self) for the rules and what is refused.
///
/// # Errors
/// [`SubdivisionError`]: the first problem found, naming the face or edge.
pub fn subdivide(
    mesh: &PolyMesh,
    scheme: Scheme,
    levels: u32,
    options: &SubdivisionOptions,
) -> Result<Subdivision, SubdivisionError> {
    subdivide_with_progress(mesh, scheme, levels, options, &mut |_| {})
}

/// [`subdivide`], calling `progress(l)` as level `l` (from 1) starts, for a progress display;
/// each level takes about four times as long as the one before.
///
/// # Errors
/// As [`subdivide`].
pub fn subdivide_with_progress(
    mesh: &PolyMesh,
    scheme: Scheme,
    levels: u32,
    options: &SubdivisionOptions,
    progress: &mut dyn FnMut(u32),
) -> Result<Subdivision, SubdivisionError> {
    if let Some(a) = options.crease_angle {
        if !(0.0..=180.0).contains(&a) {
            return Err(SubdivisionError::InvalidOption(format!(
                "the crease angle must be in [0, 180] degrees, not {a}"
            )));
        }
    }
    if scheme == Scheme::Loop {
        if let Some((face, f)) = mesh.faces().enumerate().find(|(_, f)| f.len() != 3) {
            return Err(SubdivisionError::NotTriangles {
                face,
                corners: f.len(),
            });
        }
    }
    let mut level = Level::from_mesh(mesh);
    let nv = level.num_vertices();
    topology::check_faces(&level.face_starts, &level.corners)?;
    let topo = Topology::build(&level.face_starts, &level.corners, nv)?;
    // The work's size before any of it.
    let est = estimate_from(
        scheme,
        levels,
        [nv, topo.num_edges(), level.num_faces(), level.corners.len()],
        &level,
    );
    if est.bytes > options.memory_limit
        || est.faces > MAX_ELEMENTS as u64
        || est.vertices > MAX_ELEMENTS as u64
        || corners_after(scheme, levels, level.corners.len(), level.num_faces())
            > MAX_ELEMENTS as u64
    {
        return Err(SubdivisionError::TooLarge {
            levels,
            faces: est.faces,
            vertices: est.vertices,
            bytes: est.bytes,
            limit: options.memory_limit,
        });
    }

    // Non-manifold vertices, isolated vertices and boundary corners.
    let bad = topo.non_manifold_vertices(&level.corners, nv);
    let non_manifold_vertices: Vec<u32> = (0..nv as u32).filter(|&v| bad[v as usize]).collect();
    let mut faces_at = vec![0u32; nv];
    for &v in &level.corners {
        faces_at[v as usize] += 1;
    }
    let isolated_vertices = faces_at.iter().filter(|&&n| n == 0).count();
    level.pinned = bad;
    if options.boundary_corners {
        for e in 0..topo.num_edges() {
            if topo.is_boundary(e) {
                for v in topo.edges[e] {
                    if faces_at[v as usize] == 1 {
                        level.pinned[v as usize] = true;
                    }
                }
            }
        }
    }
    let automatic_creases = match options.crease_angle {
        Some(angle) => tag_crease_angle(&mut level, &topo, angle),
        None => 0,
    };

    let face_map = FaceMap::new(scheme, &level.face_starts, levels);
    let mut sharpness = level.edge_sharpness(&topo)?;
    if levels == 0 {
        return Ok(Subdivision {
            mesh: mesh.clone(),
            non_manifold_vertices,
            isolated_vertices,
            automatic_creases: 0,
        });
    }
    let mut topo = topo;
    for l in 0..levels {
        progress(l + 1);
        let last = l + 1 == levels;
        let (child, refined) = match scheme {
            Scheme::Loop => loop_scheme::step(&level, &topo, &sharpness, options.weights, !last),
            Scheme::CatmullClark => (catmull_clark::step(&level, &topo, &sharpness), None),
        };
        level = child;
        if !last {
            (topo, sharpness) = match refined {
                Some(r) => r,
                None => {
                    let t =
                        Topology::build(&level.face_starts, &level.corners, level.num_vertices())?;
                    let s = level.edge_sharpness(&t)?;
                    (t, s)
                }
            };
        }
    }
    Ok(Subdivision {
        mesh: level.into_mesh(mesh, &face_map),
        non_manifold_vertices,
        isolated_vertices,
        automatic_creases,
    })
}

/// The size of `mesh` subdivided `levels` times with `scheme`, and the memory the work
/// takes: what [`subdivide`] checks against [`SubdivisionOptions::memory_limit`] before it
/// starts. Linear time (it counts the edges).
///
/// # Errors
/// As [`subdivide`]'s checks of the input (non-manifold edges; polygons given to Loop).
pub fn estimate(
    mesh: &PolyMesh,
    scheme: Scheme,
    levels: u32,
) -> Result<Estimate, SubdivisionError> {
    if scheme == Scheme::Loop {
        if let Some((face, f)) = mesh.faces().enumerate().find(|(_, f)| f.len() != 3) {
            return Err(SubdivisionError::NotTriangles {
                face,
                corners: f.len(),
            });
        }
    }
    let level = Level::from_mesh(mesh);
    let nv = level.num_vertices();
    let topo = Topology::build(&level.face_starts, &level.corners, nv)?;
    Ok(estimate_from(
        scheme,
        levels,
        [nv, topo.num_edges(), level.num_faces(), level.corners.len()],
        &level,
    ))
}

/// Counts after one level: `[vertices, edges, faces, corners]`, exactly.
fn next_counts(scheme: Scheme, [v, e, f, c]: [f64; 4]) -> [f64; 4] {
    match scheme {
        Scheme::Loop => [v + e, 2.0 * e + 3.0 * f, 4.0 * f, 12.0 * f],
        Scheme::CatmullClark => [v + e + f, 2.0 * e + c, c, 4.0 * c],
    }
}

fn corners_after(scheme: Scheme, levels: u32, c: usize, f: usize) -> u64 {
    let mut n = [0.0, 0.0, f as f64, c as f64];
    for _ in 0..levels {
        n = next_counts(scheme, n);
        // Far past any limit: stop counting (a level count of billions must not take long).
        if n[3] > 1e30 {
            break;
        }
    }
    n[3].min(u64::MAX as f64) as u64
}

fn estimate_from(scheme: Scheme, levels: u32, counts: [usize; 4], level: &Level) -> Estimate {
    let mut n = counts.map(|c| c as f64);
    let mut prev = n;
    for _ in 0..levels {
        prev = n;
        n = next_counts(scheme, n);
        if n[3] > 1e30 {
            break;
        }
    }
    let d = level.layout.stride as f64;
    let attrs = f64::from(u8::from(level.uvs.is_some()) + u8::from(level.normals.is_some()));
    // One level in memory: f64 data, sharpness and pins per vertex; indices per corner and
    // face; per-corner attribute indices and values.
    let level = |[v, _, f, c]: [f64; 4]| v * (8.0 * d + 5.0) + 4.0 * (c + f) + attrs * 12.0 * c;
    // The edge tables: next, edge and a sort slot per corner; two vertices and two
    // half-edges per edge; offsets per vertex; the vertex rules' gather.
    let topo = |[v, e, _, c]: [f64; 4]| 16.0 * c + 16.0 * e + 44.0 * v;
    // The output mesh in f32.
    let out = |[v, _, f, c]: [f64; 4]| v * 4.0 * d + 4.0 * (c + f) + attrs * 12.0 * c;
    let bytes = if levels == 0 {
        out(n)
    } else {
        level(prev) + topo(prev) + level(n) + out(n)
    };
    let clamp = |x: f64| x.min(u64::MAX as f64) as u64;
    Estimate {
        vertices: clamp(n[0]),
        faces: clamp(n[2]),
        bytes: clamp(bytes),
    }
}

/// Tags every interior edge whose faces' normals differ by more than `angle` degrees as
/// infinitely sharp; returns how many.
fn tag_crease_angle(level: &mut Level, topo: &Topology, angle: f64) -> usize {
    let d = level.layout.stride;
    let nf = level.num_faces();
    let p = |v: u32| {
        let r = &level.data[v as usize * d..][..3];
        [r[0], r[1], r[2]]
    };
    let normals: Vec<[f64; 3]> = (0..nf)
        .into_par_iter()
        .map(|f| {
            let (s, e) = (
                level.face_starts[f] as usize,
                level.face_starts[f + 1] as usize,
            );
            let mut n = [0f64; 3];
            for k in s..e {
                let (a, b) = (
                    p(level.corners[k]),
                    p(level.corners[if k + 1 == e { s } else { k + 1 }]),
                );
                n[0] += (a[1] - b[1]) * (a[2] + b[2]);
                n[1] += (a[2] - b[2]) * (a[0] + b[0]);
                n[2] += (a[0] - b[0]) * (a[1] + b[1]);
            }
            // A face without area has no normal: NaN, which never exceeds the angle.
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n.map(|x| x / l)
        })
        .collect();
    let mut face_of_corner = vec![0u32; level.corners.len()];
    for f in 0..nf {
        for c in level.face_starts[f]..level.face_starts[f + 1] {
            face_of_corner[c as usize] = f as u32;
        }
    }
    let cos_limit = angle.to_radians().cos();
    let mut count = 0;
    for (e, &[h0, h1]) in topo.edge_he.iter().enumerate() {
        if h1 == NO_INDEX {
            continue;
        }
        let (n0, n1) = (
            normals[face_of_corner[h0 as usize] as usize],
            normals[face_of_corner[h1 as usize] as usize],
        );
        let mut cos = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
        // Faces that disagree in orientation traverse the edge the same way.
        if level.corners[h0 as usize] == level.corners[h1 as usize] {
            cos = -cos;
        }
        if cos < cos_limit {
            level.creases.push((topo.edges[e], f32::INFINITY));
            count += 1;
        }
    }
    count
}

/// A per-corner attribute's values and indices, if it is one.
fn corner_attribute<T: Clone>(a: &Attribute<T>) -> Option<CornerAttribute<T>> {
    match a {
        Attribute::PerCorner { values, indices } => Some(CornerAttribute {
            values: values.clone(),
            indices: indices.clone(),
        }),
        _ => None,
    }
}

/// Where each input face's children start in the output.
struct FaceMap {
    /// The first child of each input face at level 1 (Loop: 4f; Catmull-Clark: the face's
    /// first corner, one quad per corner).
    first: Vec<u64>,
    /// Children per level-1 face at the last level: 4^(levels − 1).
    scale: u64,
    levels: u32,
}

impl FaceMap {
    fn new(scheme: Scheme, face_starts: &[u32], levels: u32) -> Self {
        let nf = face_starts.len() - 1;
        let first = match scheme {
            Scheme::Loop => (0..=nf as u64).map(|f| 4 * f).collect(),
            Scheme::CatmullClark => face_starts.iter().map(|&c| u64::from(c)).collect(),
        };
        Self {
            first,
            scale: 4u64.saturating_pow(levels.saturating_sub(1)),
            levels,
        }
    }

    fn map(&self, f: u32) -> u32 {
        if self.levels == 0 {
            return f;
        }
        (self.first[f as usize] * self.scale) as u32
    }
}

impl Level {
    fn from_mesh(mesh: &PolyMesh) -> Self {
        let mut layout = Layout {
            stride: 3,
            ..Layout::default()
        };
        let mut take = |n: usize, on: bool| {
            on.then(|| {
                let at = layout.stride;
                layout.stride += n;
                at
            })
        };
        layout.weight = take(1, mesh.weights().is_some());
        layout.color = take(3, mesh.colors().is_some());
        layout.alpha = take(1, mesh.alphas().is_some());
        layout.uv = take(2, mesh.uvs().per_vertex().is_some());
        layout.normal = take(3, mesh.normals().per_vertex().is_some());
        let d = layout.stride;
        let nv = mesh.num_vertices();
        let mut data = vec![0f64; nv * d];
        data.par_chunks_mut(d).enumerate().for_each(|(v, r)| {
            let p = mesh.positions()[v];
            r[..3].copy_from_slice(&[p.x, p.y, p.z].map(f64::from));
            if let (Some(o), Some(w)) = (layout.weight, mesh.weights()) {
                r[o] = f64::from(w[v]);
            }
            if let (Some(o), Some(c)) = (layout.color, mesh.colors()) {
                r[o..o + 3].copy_from_slice(&[c[v].r, c[v].g, c[v].b].map(f64::from));
            }
            if let (Some(o), Some(a)) = (layout.alpha, mesh.alphas()) {
                r[o] = f64::from(a[v]);
            }
            if let (Some(o), Some(t)) = (layout.uv, mesh.uvs().per_vertex()) {
                r[o..o + 2].copy_from_slice(&[t[v].x, t[v].y].map(f64::from));
            }
            if let (Some(o), Some(n)) = (layout.normal, mesh.normals().per_vertex()) {
                r[o..o + 3].copy_from_slice(&[n[v].x, n[v].y, n[v].z].map(f64::from));
            }
        });
        let mut corner = vec![0f32; nv];
        for c in mesh.vertex_sharpness() {
            let s = &mut corner[c.vertex as usize];
            *s = s.max(c.sharpness);
        }
        Self {
            layout,
            data,
            face_starts: mesh.face_starts().to_vec(),
            corners: mesh.corner_positions().to_vec(),
            creases: mesh
                .edge_sharpness()
                .iter()
                .map(|e| (e.vertices, e.sharpness))
                .collect(),
            corner,
            pinned: vec![false; nv],
            uvs: corner_attribute(mesh.uvs()),
            normals: corner_attribute(mesh.normals()),
        }
    }

    /// The level as a mesh, with what `input` holds beyond faces and vertices.
    fn into_mesh(self, input: &PolyMesh, faces: &FaceMap) -> PolyMesh {
        let l = self.layout;
        let d = l.stride;
        let rows = self.data.par_chunks(d);
        let f = |x: f64| x as f32;
        let positions: Vec<Point3> = rows
            .clone()
            .map(|r| Point3::new(f(r[0]), f(r[1]), f(r[2])))
            .collect();
        let scalar =
            |o: Option<usize>| o.map(|o| rows.clone().map(|r| f(r[o])).collect::<Vec<f32>>());
        let colors = l.color.map(|o| {
            rows.clone()
                .map(|r| Rgb::new(f(r[o]), f(r[o + 1]), f(r[o + 2])))
                .collect()
        });
        let uvs = match (l.uv, self.uvs) {
            (Some(o), _) => Attribute::PerVertex(
                rows.clone()
                    .map(|r| Point2::new(f(r[o]), f(r[o + 1])))
                    .collect(),
            ),
            (None, Some(a)) => Attribute::PerCorner {
                values: a.values,
                indices: a.indices,
            },
            (None, None) => Attribute::None,
        };
        let normals = match (l.normal, self.normals) {
            (Some(o), _) => Attribute::PerVertex(
                rows.clone()
                    .map(|r| {
                        let n = [r[o], r[o + 1], r[o + 2]];
                        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                        let s = if len > 0.0 { 1.0 / len } else { 0.0 };
                        Normal3::new(f(n[0] * s), f(n[1] * s), f(n[2] * s))
                    })
                    .collect(),
            ),
            (None, Some(a)) => Attribute::PerCorner {
                values: a.values,
                indices: a.indices,
            },
            (None, None) => Attribute::None,
        };
        let ranges = |r: &[FaceRange]| {
            r.iter()
                .map(|r| FaceRange {
                    name: r.name.clone(),
                    start: faces.map(r.start),
                })
                .collect()
        };
        let parts = PolyMeshParts {
            positions,
            weights: scalar(l.weight),
            colors,
            alphas: scalar(l.alpha),
            uvs,
            normals,
            face_starts: self.face_starts,
            corner_positions: self.corners,
            line_starts: input.line_starts().to_vec(),
            line_vertices: input.line_vertices().to_vec(),
            points: input.points().to_vec(),
            objects: ranges(input.objects()),
            groups: ranges(input.groups()),
            smoothing_groups: ranges(input.smoothing_groups()),
            materials: ranges(input.materials()),
            material_libs: input.material_libs().to_vec(),
            edge_sharpness: self
                .creases
                .iter()
                .map(|&(vertices, sharpness)| EdgeSharpness {
                    vertices,
                    sharpness,
                })
                .collect(),
            vertex_sharpness: self
                .corner
                .iter()
                .enumerate()
                .filter(|(_, &s)| s > 0.0)
                .map(|(v, &sharpness)| VertexSharpness {
                    vertex: v as u32,
                    sharpness,
                })
                .collect(),
        };
        PolyMesh::from_parts_unchecked(parts)
    }
}
