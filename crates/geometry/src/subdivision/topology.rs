//! Edge connectivity for subdivision: the edges of a polygon mesh with the one or two
//! half-edges on each, built in linear time, and the checks subdivision needs on its input
//! (degenerate and duplicate faces, non-manifold edges and vertices).
//!
//! A half-edge is a face corner `h`: it runs from the corner's vertex to the next corner's.
//! Edges are numbered in order of (smaller vertex, larger vertex), so the numbering depends
//! on the mesh only.

use super::SubdivisionError;
use crate::connectivity::{
    bucket_order, entry_corner, face_of_corner, has_repeated_vertex, EdgeTable, Wedges,
};
use crate::mesh::NO_INDEX;

/// The edges of a mesh whose edges each have one or two faces.
pub(crate) struct Topology {
    /// The next corner of each corner's face (the half-edge's end is its vertex).
    pub next: Vec<u32>,
    /// The edge of each half-edge.
    pub he_edge: Vec<u32>,
    /// Each edge's vertices: the start and end of its first half-edge.
    pub edges: Vec<[u32; 2]>,
    /// Each edge's half-edges, the second [`NO_INDEX`] on a boundary edge.
    pub edge_he: Vec<[u32; 2]>,
    /// The face sides bucketed by smaller vertex, where the edges were found from the faces
    /// (not on a refinement); edge `e` is the `e`-th edge in (smaller, larger) vertex order.
    table: Option<EdgeTable>,
}

impl Topology {
    /// The edges of the faces `face_starts` / `corners` over `nv` vertices, from the crate's
    /// [`EdgeTable`] (a counting sort of the face sides on their smaller vertex): linear
    /// time. Every face must have distinct vertices (see [`check_faces`]).
    ///
    /// # Errors
    /// [`SubdivisionError::NonManifoldEdge`] for an edge with more than two faces.
    pub fn build(
        face_starts: &[u32],
        corners: &[u32],
        nv: usize,
    ) -> Result<Self, SubdivisionError> {
        let table = EdgeTable::from_faces(nv, face_starts, corners);
        let nc = corners.len();
        let mut he_edge = vec![0u32; nc];
        let mut edges = Vec::with_capacity(nc / 2 + 1);
        let mut edge_he = Vec::with_capacity(nc / 2 + 1);
        let mut bad = None;
        table.for_each_edge(|lo, hi, sides| {
            if sides.len() > 2 {
                if bad.is_none() {
                    let faces = sides
                        .iter()
                        .map(|&e| face_of_corner(face_starts, entry_corner(e)) as usize)
                        .collect();
                    bad = Some(SubdivisionError::NonManifoldEdge {
                        vertices: [lo, hi],
                        faces,
                    });
                }
                return;
            }
            let e = edges.len() as u32;
            let h0 = entry_corner(sides[0]);
            let h1 = sides.get(1).map_or(NO_INDEX, |&s| entry_corner(s));
            for &s in sides {
                he_edge[entry_corner(s) as usize] = e;
            }
            edges.push([
                corners[h0 as usize],
                corners[table.next[h0 as usize] as usize],
            ]);
            edge_he.push([h0, h1]);
        });
        if let Some(e) = bad {
            return Err(e);
        }
        let next = table.next.clone();
        Ok(Self {
            next,
            he_edge,
            edges,
            edge_he,
            table: Some(table),
        })
    }

    /// Edges made elsewhere (a refinement), without the table [`Self::find_edge`] needs.
    pub fn from_parts(
        next: Vec<u32>,
        he_edge: Vec<u32>,
        edges: Vec<[u32; 2]>,
        edge_he: Vec<[u32; 2]>,
    ) -> Self {
        Self {
            next,
            he_edge,
            edges,
            edge_he,
            table: None,
        }
    }

    /// The edge between vertices `a` and `b`, if there is one (on edges from
    /// [`Self::build`]): the half-edge found in the table names it.
    pub fn find_edge(&self, a: u32, b: u32) -> Option<u32> {
        let table = self.table.as_ref()?;
        let side = table.find_side(a, b)?;
        Some(self.he_edge[side as usize])
    }

    /// The number of edges.
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// Whether edge `e` has a single face.
    #[inline]
    pub fn is_boundary(&self, e: usize) -> bool {
        self.edge_he[e][1] == NO_INDEX
    }

    /// The vertices with more than one fan of faces (separate fans that touch at the
    /// vertex), from the crate's [`Wedges`]; all `false` on a refinement.
    pub fn non_manifold_vertices(&self, corners: &[u32], nv: usize) -> Vec<bool> {
        match &self.table {
            Some(table) => Wedges::from_faces(corners, table)
                .fan_counts(nv, corners)
                .iter()
                .map(|&n| n > 1)
                .collect(),
            None => vec![false; nv],
        }
    }
}

/// Checks that no face repeats a vertex or has the same vertices as an earlier face.
/// O(C log C) for C corners.
///
/// Faces with zero area but distinct vertices (collinear corners, as four faces of
/// `ogre.obj` have) are accepted: the subdivision rules need no face normal.
///
/// # Errors
/// [`SubdivisionError::DegenerateFace`] or [`SubdivisionError::DuplicateFace`].
pub(crate) fn check_faces(face_starts: &[u32], corners: &[u32]) -> Result<(), SubdivisionError> {
    let nf = face_starts.len() - 1;
    if corners.len() == 3 * nf {
        return check_triangles(corners);
    }
    let mut sorted = corners.to_vec();
    let mut scratch = Vec::new();
    for f in 0..nf {
        let (s, e) = (face_starts[f] as usize, face_starts[f + 1] as usize);
        if let Some(v) = has_repeated_vertex(&corners[s..e], &mut scratch) {
            return Err(SubdivisionError::DegenerateFace {
                face: f,
                vertices: corners[s..e].to_vec(),
                reason: format!("it uses vertex {v} twice"),
            });
        }
        sorted[s..e].sort_unstable();
    }
    // Duplicates: faces sorted by their sorted vertex lists; equal neighbours are the same
    // face twice (in any order or orientation).
    let mut order: Vec<u32> = (0..nf as u32).collect();
    let face =
        |f: u32| &sorted[face_starts[f as usize] as usize..face_starts[f as usize + 1] as usize];
    order.sort_unstable_by(|&a, &b| face(a).cmp(face(b)).then(a.cmp(&b)));
    for w in order.windows(2) {
        if face(w[0]) == face(w[1]) {
            let f = w[1] as usize;
            let (s, e) = (face_starts[f] as usize, face_starts[f + 1] as usize);
            return Err(SubdivisionError::DuplicateFace {
                face: f,
                first: w[0] as usize,
                vertices: corners[s..e].to_vec(),
            });
        }
    }
    Ok(())
}

/// [`check_faces`] for triangles. Duplicates: triangles with the same sorted vertices are
/// the same face twice (in any order or orientation). They go into buckets by their smallest
/// vertex (a counting sort), and each bucket sorts by the other two: linear time but for the
/// buckets' sorts, O(n log n) at worst (every face on one vertex).
fn check_triangles(corners: &[u32]) -> Result<(), SubdivisionError> {
    let nf = corners.len() / 3;
    let mut sorted = Vec::with_capacity(nf);
    for (f, t) in corners.chunks_exact(3).enumerate() {
        let (a, b, c) = (t[0], t[1], t[2]);
        if a == b || a == c || b == c {
            return Err(SubdivisionError::DegenerateFace {
                face: f,
                vertices: t.to_vec(),
                reason: format!(
                    "it uses vertex {} twice",
                    if a == b || a == c { a } else { b }
                ),
            });
        }
        let (lo, hi) = (a.min(b), a.max(b));
        sorted.push(if c < lo {
            [c, lo, hi]
        } else if c < hi {
            [lo, c, hi]
        } else {
            [lo, hi, c]
        });
    }
    let nv = corners.iter().max().map_or(0, |&v| v as usize + 1);
    let smallest: Vec<u32> = sorted.iter().map(|t| t[0]).collect();
    let (order, bounds) = bucket_order(&smallest, nv);
    let mut keys: Vec<(u64, u32)> = order
        .iter()
        .map(|&f| {
            let t = sorted[f as usize];
            ((u64::from(t[1]) << 32) | u64::from(t[2]), f)
        })
        .collect();
    for w in bounds.windows(2) {
        let bucket = &mut keys[w[0] as usize..w[1] as usize];
        if bucket.len() < 2 {
            continue;
        }
        bucket.sort_unstable();
        if let Some(p) = bucket.windows(2).find(|p| p[0].0 == p[1].0) {
            let (first, f) = (p[0].1 as usize, p[1].1 as usize);
            return Err(SubdivisionError::DuplicateFace {
                face: f,
                first,
                vertices: corners[3 * f..3 * f + 3].to_vec(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sorted3(t: &[u32]) -> [u32; 3] {
        let mut s = [t[0], t[1], t[2]];
        s.sort_unstable();
        s
    }

    proptest! {
        /// The bucketed triangle check finds a duplicate exactly when brute force does, and
        /// names a real pair, earlier face first.
        #[test]
        fn triangle_duplicates_match_brute_force(
            tris in prop::collection::vec((0u32..6, 0u32..6, 0u32..6), 1..40)
        ) {
            let tris: Vec<[u32; 3]> = tris
                .into_iter()
                .filter(|&(a, b, c)| a != b && a != c && b != c)
                .map(|(a, b, c)| [a, b, c])
                .collect();
            let corners: Vec<u32> = tris.iter().flatten().copied().collect();
            let starts: Vec<u32> = (0..=tris.len() as u32).map(|f| 3 * f).collect();
            let brute = (0..tris.len())
                .any(|i| (0..i).any(|j| sorted3(&tris[i]) == sorted3(&tris[j])));
            match check_faces(&starts, &corners) {
                Ok(()) => prop_assert!(!brute),
                Err(SubdivisionError::DuplicateFace { face, first, vertices }) => {
                    prop_assert!(brute);
                    prop_assert!(first < face);
                    prop_assert_eq!(sorted3(&tris[face]), sorted3(&tris[first]));
                    prop_assert_eq!(vertices, tris[face].to_vec());
                }
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }

    #[test]
    fn a_triangle_repeating_a_vertex_is_named() {
        for (t, v) in [([4, 4, 5], 4), ([4, 5, 4], 4), ([5, 4, 4], 4)] {
            let corners = [[0, 1, 2], t].concat();
            let e = check_faces(&[0, 3, 6], &corners).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!(
                    "face 1 (vertices {}, {}, {}) is degenerate: it uses vertex {v} twice",
                    t[0], t[1], t[2]
                )
            );
        }
    }

    #[test]
    fn a_fan_of_every_face_on_one_vertex_is_checked() {
        // The worst case for the buckets: one bucket of all faces (O(n log n)).
        let n = 200_000u32;
        let corners: Vec<u32> = (0..n).flat_map(|i| [0, i + 1, i + 2]).collect();
        let starts: Vec<u32> = (0..=n).map(|f| 3 * f).collect();
        assert!(check_faces(&starts, &corners).is_ok());
        let mut dup = corners.clone();
        dup.extend_from_slice(&[n, 0, n + 1]);
        let starts: Vec<u32> = (0..=n + 1).map(|f| 3 * f).collect();
        let Err(SubdivisionError::DuplicateFace { face, first, .. }) = check_faces(&starts, &dup)
        else {
            panic!("the repeated face was not found")
        };
        assert_eq!((face, first), (n as usize, n as usize - 1));
    }
}
