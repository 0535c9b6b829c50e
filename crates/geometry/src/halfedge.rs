//! [`HalfEdgeMesh`]: a half-edge (doubly connected edge list) representation of an oriented
//! 2-manifold polygon mesh, possibly with boundary, built from a [`PolyMesh`] or [`TriMesh`].
//!
//! The structure is the one of Mäntylä's half-edge data structure (M. Mäntylä, *An
//! Introduction to Solid Modeling*, 1988) as used by OpenMesh (Botsch et al., "OpenMesh – a
//! generic and efficient polygon mesh data structure", 2002): every edge is two opposite
//! half-edges, every half-edge knows its origin vertex, twin, next and previous half-edge and
//! its face, and the boundary is represented by explicit half-edges without a face, so that
//! boundary loops can be walked like faces.
//!
//! # Layout
//! Half-edges, vertices and faces are `u32` indices. Half-edge `c < num_corners` is the side
//! of the input face that starts at corner `c` (from that corner to the face's next corner),
//! so face half-edges keep the input's corner order. The boundary half-edges follow, one per
//! boundary edge, in the order of their edges' smaller then larger vertex index.
//!
//! # Invariants
//! For every half-edge `h` (checked by the tests of this module and of the mesh corpus):
//! - `next(prev(h)) == h` and `prev(next(h)) == h`;
//! - `twin(twin(h)) == h`, `twin(h) != h`, and `origin(twin(h)) == dest(h)` where
//!   `dest(h) == origin(next(h))`;
//! - `face(next(h)) == face(h)`; following `next` from a face's half-edge visits exactly as
//!   many half-edges as the face has corners; boundary half-edges (`face(h) == None`) form
//!   closed loops under `next` too, and the twin of a boundary half-edge has a face;
//! - `vertex_half_edge(v)` starts at `v`, is a boundary half-edge whenever `v` is on the
//!   boundary, and is `None` exactly for vertices no face uses;
//! - rotating around a vertex with `h → twin(prev(h))` visits all its outgoing half-edges (a
//!   vertex has one fan of faces).
//!
//! [`HalfEdgeMesh::from_poly`] refuses input that cannot satisfy these: an edge shared by more
//! than two faces, an edge used twice in the same direction (inconsistent orientation), a
//! vertex whose faces form several fans, a face that repeats a vertex.
//!
//! # Example
//! ```
//! use luxel_geometry::halfedge::HalfEdgeMesh;
//! use luxel_geometry::PolyMesh;
//! use luxel_math::Point3;
//!
//! // A fan of four triangles around vertex 0.
//! let p = vec![
//!     Point3::ZERO,
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(0.0, 1.0, 0.0),
//!     Point3::new(-1.0, 0.0, 0.0),
//!     Point3::new(0.0, -1.0, 0.0),
//! ];
//! let faces = [[0u32, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]];
//! let mesh = HalfEdgeMesh::from_poly(&PolyMesh::from_polygons(p, &faces).unwrap()).unwrap();
//! assert_eq!(mesh.valence(0), 4);
//! assert!(!mesh.is_boundary_vertex(0));
//! // Counter-clockwise from one boundary neighbour to the other.
//! assert_eq!(mesh.vertex_neighbors(1).collect::<Vec<_>>(), vec![2, 0, 4]);
//! assert_eq!(mesh.boundary_loops(), vec![vec![1, 2, 3, 4]]);
//! ```

use luxel_math::Point3;

use crate::connectivity::{entry_corner, face_of_corner, has_repeated_vertex, EdgeTable};
use crate::mesh::{idx as to_u32, PolyMesh, PolyMeshParts, TriMesh, NO_INDEX};

/// Why a mesh cannot be turned into a [`HalfEdgeMesh`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum HalfEdgeError {
    /// A face uses the same vertex at two corners.
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedVertex {
        /// Face index.
        face: u32,
        /// The repeated vertex.
        vertex: u32,
    },
    /// An edge is shared by more than two faces.
    #[error("edge ({}, {}) is shared by {} faces: {}", .edge[0], .edge[1], .faces.len(), join(.faces))]
    NonManifoldEdge {
        /// The edge's vertices, smaller first.
        edge: [u32; 2],
        /// The faces that use it, ascending (a face using it twice is listed twice).
        faces: Vec<u32>,
    },
    /// Two faces use an edge in the same direction.
    #[error(
        "edge ({}, {}) is used in the same direction by faces {} and {} (inconsistent orientation)",
        .edge[0], .edge[1], .faces[0], .faces[1]
    )]
    InconsistentOrientation {
        /// The edge as `[from, to]` in the direction both faces use.
        edge: [u32; 2],
        /// The two faces, ascending.
        faces: [u32; 2],
    },
    /// The faces around a vertex form more than one fan (a "bowtie" vertex).
    #[error("vertex {vertex} joins {fans} separate fans of faces")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
        /// How many fans meet there.
        fans: usize,
    },
}

fn join(faces: &[u32]) -> String {
    faces
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Marks "no face" (boundary half-edge) and "no half-edge" (isolated vertex) internally.
const NONE: u32 = NO_INDEX;

/// A half-edge mesh; see the module docs for the layout and invariants.
#[derive(Clone, Debug, PartialEq)]
pub struct HalfEdgeMesh {
    positions: Vec<Point3>,
    origin: Vec<u32>,
    twin: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
    face: Vec<u32>,
    vertex_half_edge: Vec<u32>,
    face_half_edge: Vec<u32>,
    num_corners: u32,
}

impl HalfEdgeMesh {
    /// Builds the half-edge mesh of a polygon mesh (positions and faces; attributes, lines and
    /// points are not kept). Linear time (O(n log n) for faces of unbounded size).
    ///
    /// # Errors
    /// The first problem found, in this order: a face that repeats a vertex (lowest face), an
    /// edge shared by more than two faces or used twice in one direction (lowest edge), a
    /// vertex with several fans (lowest vertex).
    pub fn from_poly(mesh: &PolyMesh) -> Result<Self, HalfEdgeError> {
        Self::build(
            mesh.positions().to_vec(),
            mesh.face_starts(),
            mesh.corner_positions(),
        )
    }

    /// Builds the half-edge mesh of a triangle mesh (positions and triangles).
    ///
    /// # Errors
    /// As [`HalfEdgeMesh::from_poly`].
    pub fn from_tri(mesh: &TriMesh) -> Result<Self, HalfEdgeError> {
        let starts: Vec<u32> = (0..=mesh.num_triangles()).map(|f| to_u32(3 * f)).collect();
        Self::build(
            mesh.positions().to_vec(),
            &starts,
            mesh.indices().as_flattened(),
        )
    }

    fn build(
        positions: Vec<Point3>,
        face_starts: &[u32],
        corners: &[u32],
    ) -> Result<Self, HalfEdgeError> {
        let nv = positions.len();
        let nc = corners.len();
        let mut scratch = Vec::new();
        for (f, w) in face_starts.windows(2).enumerate() {
            let face = &corners[w[0] as usize..w[1] as usize];
            if let Some(vertex) = has_repeated_vertex(face, &mut scratch) {
                return Err(HalfEdgeError::RepeatedVertex {
                    face: to_u32(f),
                    vertex,
                });
            }
        }

        // Pair the two sides of every interior edge; remember the boundary sides.
        let table = EdgeTable::from_faces(nv, face_starts, corners);
        let mut twin = vec![NONE; nc];
        let mut boundary_sides: Vec<u32> = Vec::new();
        let mut error = None;
        table.for_each_edge(|v, w, sides| {
            if error.is_some() {
                return;
            }
            match *sides {
                [s] => boundary_sides.push(entry_corner(s)),
                [s0, s1] => {
                    let (c0, c1) = (entry_corner(s0), entry_corner(s1));
                    let a = corners[c0 as usize];
                    if a == corners[c1 as usize] {
                        error = Some(HalfEdgeError::InconsistentOrientation {
                            edge: [a, if a == v { w } else { v }],
                            faces: [
                                face_of_corner(face_starts, c0),
                                face_of_corner(face_starts, c1),
                            ],
                        });
                    } else {
                        twin[c0 as usize] = c1;
                        twin[c1 as usize] = c0;
                    }
                }
                _ => {
                    let mut faces: Vec<u32> = sides
                        .iter()
                        .map(|&s| face_of_corner(face_starts, entry_corner(s)))
                        .collect();
                    faces.sort_unstable();
                    error = Some(HalfEdgeError::NonManifoldEdge {
                        edge: [v, w],
                        faces,
                    });
                }
            }
        });
        if let Some(e) = error {
            return Err(e);
        }

        // Face half-edges are the corners; boundary half-edges follow.
        let nh = nc + boundary_sides.len();
        let mut origin = Vec::with_capacity(nh);
        origin.extend_from_slice(corners);
        let mut next = table.next;
        next.resize(nh, NONE);
        let mut face = Vec::with_capacity(nh);
        for (f, w) in face_starts.windows(2).enumerate() {
            face.extend(std::iter::repeat_n(to_u32(f), (w[1] - w[0]) as usize));
        }
        face.resize(nh, NONE);
        twin.resize(nh, NONE);
        for (i, &c) in boundary_sides.iter().enumerate() {
            let h = to_u32(nc + i);
            // The boundary half-edge runs against its face side: from the side's end to its
            // start.
            origin.push(corners[next[c as usize] as usize]);
            twin[c as usize] = h;
            twin[h as usize] = c;
        }

        // Count the fans at each vertex by rotating with h -> next(twin(h)) (the boundary's
        // `next` is not linked yet). Open fans start at a boundary half-edge and end at a face
        // half-edge whose twin is on the boundary; what is left are closed fans.
        let mut fans = vec![0u32; nv];
        let mut seen = vec![false; nh];
        for b in nc..nh {
            fans[origin[b] as usize] += 1;
            let mut h = b;
            seen[h] = true;
            loop {
                let t = twin[h] as usize;
                if face[t] == NONE {
                    break;
                }
                h = next[t] as usize;
                if seen[h] {
                    break;
                }
                seen[h] = true;
            }
        }
        for h0 in 0..nc {
            if seen[h0] {
                continue;
            }
            fans[origin[h0] as usize] += 1;
            let mut h = h0;
            loop {
                seen[h] = true;
                let t = twin[h] as usize;
                if face[t] == NONE {
                    break;
                }
                h = next[t] as usize;
                if seen[h] {
                    break;
                }
            }
        }
        if let Some(v) = fans.iter().position(|&n| n > 1) {
            return Err(HalfEdgeError::NonManifoldVertex {
                vertex: to_u32(v),
                fans: fans[v] as usize,
            });
        }
        drop(seen);

        // Each boundary vertex now has exactly one outgoing boundary half-edge: link the
        // boundary loops through them.
        let mut vertex_half_edge = vec![NONE; nv];
        for h in nc..nh {
            vertex_half_edge[origin[h] as usize] = to_u32(h);
        }
        for h in nc..nh {
            let dest = origin[twin[h] as usize];
            next[h] = vertex_half_edge[dest as usize];
        }
        let mut prev = vec![NONE; nh];
        for (h, &n) in next.iter().enumerate() {
            prev[n as usize] = to_u32(h);
        }
        for (c, &v) in corners.iter().enumerate() {
            if vertex_half_edge[v as usize] == NONE {
                vertex_half_edge[v as usize] = to_u32(c);
            }
        }
        let face_half_edge = face_starts[..face_starts.len() - 1].to_vec();
        Ok(Self {
            positions,
            origin,
            twin,
            next,
            prev,
            face,
            vertex_half_edge,
            face_half_edge,
            num_corners: to_u32(nc),
        })
    }

    /// The vertex positions, indexed like the input's.
    #[must_use]
    pub fn positions(&self) -> &[Point3] {
        &self.positions
    }

    /// Number of vertices, including vertices no face uses.
    #[must_use]
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    #[must_use]
    pub fn num_faces(&self) -> usize {
        self.face_half_edge.len()
    }

    /// Number of edges (half the number of half-edges).
    #[must_use]
    pub fn num_edges(&self) -> usize {
        self.origin.len() / 2
    }

    /// Number of half-edges, boundary half-edges included.
    #[must_use]
    pub fn num_half_edges(&self) -> usize {
        self.origin.len()
    }

    /// The vertex half-edge `h` starts at. Panics if `h` is out of range (as do all
    /// half-edge queries).
    #[must_use]
    pub fn origin(&self, h: u32) -> u32 {
        self.origin[h as usize]
    }

    /// The vertex half-edge `h` ends at.
    #[must_use]
    pub fn dest(&self, h: u32) -> u32 {
        self.origin[self.next[h as usize] as usize]
    }

    /// The opposite half-edge of the same edge (always exists: boundary edges have a boundary
    /// half-edge as twin).
    #[must_use]
    pub fn twin(&self, h: u32) -> u32 {
        self.twin[h as usize]
    }

    /// The next half-edge around the same face (or boundary loop).
    #[must_use]
    pub fn next(&self, h: u32) -> u32 {
        self.next[h as usize]
    }

    /// The previous half-edge around the same face (or boundary loop).
    #[must_use]
    pub fn prev(&self, h: u32) -> u32 {
        self.prev[h as usize]
    }

    /// The face of half-edge `h`, or `None` for a boundary half-edge.
    #[must_use]
    pub fn face(&self, h: u32) -> Option<u32> {
        let f = self.face[h as usize];
        (f != NONE).then_some(f)
    }

    /// True when `h` is a boundary half-edge (it has no face).
    #[must_use]
    pub fn is_boundary_half_edge(&self, h: u32) -> bool {
        self.face[h as usize] == NONE
    }

    /// True when `h`'s edge is on the boundary (`h` or its twin has no face).
    #[must_use]
    pub fn is_boundary_edge(&self, h: u32) -> bool {
        self.is_boundary_half_edge(h) || self.is_boundary_half_edge(self.twin(h))
    }

    /// One half-edge starting at `v` (a boundary half-edge if `v` is on the boundary), or
    /// `None` when no face uses `v`. Panics if `v` is out of range.
    #[must_use]
    pub fn vertex_half_edge(&self, v: u32) -> Option<u32> {
        let h = self.vertex_half_edge[v as usize];
        (h != NONE).then_some(h)
    }

    /// The first half-edge of face `f` (the one from its first corner to its second). Panics
    /// if `f` is out of range.
    #[must_use]
    pub fn face_half_edge(&self, f: u32) -> u32 {
        self.face_half_edge[f as usize]
    }

    /// The half-edges of face `f` in order.
    pub fn face_half_edges(&self, f: u32) -> impl Iterator<Item = u32> + '_ {
        self.cycle(Some(self.face_half_edge(f)), |h| self.next(h))
    }

    /// The vertices of face `f` in order, starting at its first corner.
    pub fn face_vertices(&self, f: u32) -> impl Iterator<Item = u32> + '_ {
        self.face_half_edges(f).map(|h| self.origin(h))
    }

    /// Number of corners of face `f`.
    #[must_use]
    pub fn face_size(&self, f: u32) -> usize {
        self.face_half_edges(f).count()
    }

    /// The half-edges starting at `v`, counter-clockwise around `v` (seen from the side the
    /// faces' counter-clockwise winding faces). For a boundary vertex the sequence starts
    /// after the boundary gap and ends with the boundary half-edge, so consecutive half-edges
    /// always share a face. Empty for a vertex no face uses.
    pub fn vertex_outgoing(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let start = self.vertex_half_edge(v).map(|h| {
            if self.is_boundary_half_edge(h) {
                self.twin(self.prev(h))
            } else {
                h
            }
        });
        self.cycle(start, |h| self.twin(self.prev(h)))
    }

    /// The one-ring of `v`: its neighbours in counter-clockwise order (see
    /// [`HalfEdgeMesh::vertex_outgoing`]; at a boundary vertex, from one boundary neighbour to
    /// the other).
    pub fn vertex_neighbors(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.vertex_outgoing(v).map(|h| self.dest(h))
    }

    /// The faces around `v`, counter-clockwise.
    pub fn vertex_faces(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        self.vertex_outgoing(v).filter_map(|h| self.face(h))
    }

    /// Number of edges at `v` (its number of neighbours).
    #[must_use]
    pub fn valence(&self, v: u32) -> usize {
        self.vertex_outgoing(v).count()
    }

    /// True when `v` is on the boundary.
    #[must_use]
    pub fn is_boundary_vertex(&self, v: u32) -> bool {
        self.vertex_half_edge(v)
            .is_some_and(|h| self.is_boundary_half_edge(h))
    }

    /// The boundary loops as vertex lists in face direction (the orientation the surface
    /// induces on its boundary, as [`crate::topology::boundary_loops`] lists them); each loop
    /// starts at the boundary edge with the smallest vertex pair.
    #[must_use]
    pub fn boundary_loops(&self) -> Vec<Vec<u32>> {
        let nc = self.num_corners as usize;
        let mut seen = vec![false; self.origin.len() - nc];
        let mut loops = Vec::new();
        for b in nc..self.origin.len() {
            if seen[b - nc] {
                continue;
            }
            let lp: Vec<u32> = self
                .cycle(Some(to_u32(b)), |h| self.prev(h))
                .map(|h| {
                    seen[h as usize - nc] = true;
                    self.origin(self.twin(h))
                })
                .collect();
            loops.push(lp);
        }
        loops
    }

    /// χ = V − E + F, counting only vertices that a face uses (as
    /// [`crate::topology::euler_characteristic`] does).
    #[must_use]
    #[allow(clippy::cast_possible_wrap)] // Counts of a mesh in memory fit in i64.
    pub fn euler_characteristic(&self) -> i64 {
        let v = self.vertex_half_edge.iter().filter(|&&h| h != NONE).count();
        v as i64 - self.num_edges() as i64 + self.num_faces() as i64
    }

    /// The polygon mesh with the same positions and faces, faces and corners in the order of
    /// the input.
    #[must_use]
    pub fn to_poly(&self) -> PolyMesh {
        let mut p = PolyMeshParts {
            positions: self.positions.clone(),
            ..PolyMeshParts::default()
        };
        p.corner_positions.reserve(self.num_corners as usize);
        p.face_starts.reserve(self.num_faces());
        for f in 0..to_u32(self.num_faces()) {
            p.corner_positions.extend(self.face_vertices(f));
            p.face_starts.push(to_u32(p.corner_positions.len()));
        }
        PolyMesh::from_parts_unchecked(p)
    }

    /// Iterates from `start` by `step` until it comes back to `start`.
    fn cycle<'a>(
        &'a self,
        start: Option<u32>,
        step: impl Fn(u32) -> u32 + 'a,
    ) -> impl Iterator<Item = u32> + 'a {
        let mut cur = start;
        // A bound on the walk guards against a loop that does not close, which the
        // invariants rule out.
        let mut budget = self.origin.len();
        core::iter::from_fn(move || {
            let h = cur?;
            budget = budget.checked_sub(1)?;
            let n = step(h);
            cur = (Some(n) != start).then_some(n);
            Some(h)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_edge_shared_by_three_faces() {
        let p = vec![Point3::ZERO; 5];
        let m = PolyMesh::from_polygons(p, &[[0u32, 1, 2], [1, 0, 3], [4, 0, 1]]).unwrap();
        let e = HalfEdgeMesh::from_poly(&m).unwrap_err();
        assert_eq!(e.to_string(), "edge (0, 1) is shared by 3 faces: 0, 1, 2");
    }

    #[test]
    fn refuses_inconsistent_orientation() {
        let p = vec![Point3::ZERO; 4];
        let m = PolyMesh::from_polygons(p, &[[0u32, 1, 2], [0, 3, 2]]).unwrap();
        let e = HalfEdgeMesh::from_poly(&m).unwrap_err();
        assert_eq!(
            e,
            HalfEdgeError::InconsistentOrientation {
                edge: [2, 0],
                faces: [0, 1]
            }
        );
        assert_eq!(
            e.to_string(),
            "edge (2, 0) is used in the same direction by faces 0 and 1 (inconsistent orientation)"
        );
    }

    #[test]
    fn refuses_bowtie_vertices() {
        // Open bowtie: two triangles touching at vertex 0.
        let p = vec![Point3::ZERO; 5];
        let m = PolyMesh::from_polygons(p.clone(), &[[0u32, 1, 2], [0, 3, 4]]).unwrap();
        let e = HalfEdgeMesh::from_poly(&m).unwrap_err();
        assert_eq!(e.to_string(), "vertex 0 joins 2 separate fans of faces");
        // Two closed tetrahedra sharing vertex 0.
        let mut faces = vec![[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        faces.extend([[0u32, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]]);
        let m = PolyMesh::from_polygons(vec![Point3::ZERO; 7], &faces).unwrap();
        let e = HalfEdgeMesh::from_poly(&m).unwrap_err();
        assert_eq!(e, HalfEdgeError::NonManifoldVertex { vertex: 0, fans: 2 });
    }

    #[test]
    fn refuses_repeated_vertex() {
        let p = vec![Point3::ZERO; 4];
        let m = PolyMesh::from_polygons(p, &[vec![0u32, 1, 2], vec![0, 3, 1, 3]]).unwrap();
        assert_eq!(
            HalfEdgeMesh::from_poly(&m).unwrap_err().to_string(),
            "face 1 uses vertex 3 more than once"
        );
    }
}
