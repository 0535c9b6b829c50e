//! Edge connectivity for subdivision: the edges of a polygon mesh with the one or two
//! half-edges on each, built in linear time, and the checks subdivision needs on its input
//! (degenerate and duplicate faces, non-manifold edges and vertices).
//!
//! A half-edge is a face corner `h`: it runs from the corner's vertex to the next corner's.
//! Edges are numbered in order of (smaller vertex, larger vertex), so the numbering depends
//! on the mesh only.

use super::SubdivisionError;
use crate::mesh::NO_INDEX;

/// The edges of a mesh whose edges each have one or two faces.
#[derive(Clone, Debug)]
pub(crate) struct Topology {
    /// The next corner of each corner's face (the half-edge's end is its vertex).
    pub next: Vec<u32>,
    /// The edge of each half-edge.
    pub he_edge: Vec<u32>,
    /// Each edge's vertices: the start and end of its first half-edge.
    pub edges: Vec<[u32; 2]>,
    /// Each edge's half-edges, the second [`NO_INDEX`] on a boundary edge.
    pub edge_he: Vec<[u32; 2]>,
    /// The edges whose smaller vertex is `v` are `first_edge[v]..first_edge[v + 1]`, sorted
    /// by the larger vertex.
    first_edge: Vec<u32>,
}

impl Topology {
    /// The edges of the faces `face_starts` / `corners` over `nv` vertices. Every face must
    /// have distinct vertices (see [`check_faces`]).
    ///
    /// Linear time: the half-edges are bucketed by their smaller vertex (a counting sort),
    /// then each bucket, a vertex's few edges, is sorted on its own.
    ///
    /// # Errors
    /// [`SubdivisionError::NonManifoldEdge`] for an edge with more than two faces.
    pub fn build(
        face_starts: &[u32],
        corners: &[u32],
        nv: usize,
    ) -> Result<Self, SubdivisionError> {
        let nc = corners.len();
        let mut next = vec![0u32; nc];
        for w in face_starts.windows(2) {
            let (s, e) = (w[0], w[1]);
            for h in s..e {
                next[h as usize] = if h + 1 == e { s } else { h + 1 };
            }
        }
        let key = |h: usize| {
            let (v, w) = (corners[h], corners[next[h] as usize]);
            (v.min(w), v.max(w))
        };
        let mut offset = vec![0u32; nv + 1];
        for h in 0..nc {
            offset[key(h).0 as usize + 1] += 1;
        }
        for v in 0..nv {
            offset[v + 1] += offset[v];
        }
        let mut cursor = offset.clone();
        let mut slots = vec![(0u32, 0u32); nc];
        for h in 0..nc {
            let (lo, hi) = key(h);
            let c = &mut cursor[lo as usize];
            slots[*c as usize] = (hi, h as u32);
            *c += 1;
        }
        let mut he_edge = vec![0u32; nc];
        let mut edges = Vec::with_capacity(nc / 2 + 1);
        let mut edge_he = Vec::with_capacity(nc / 2 + 1);
        let mut first_edge = Vec::with_capacity(nv + 1);
        for lo in 0..nv {
            first_edge.push(edges.len() as u32);
            let bucket = &mut slots[offset[lo] as usize..offset[lo + 1] as usize];
            bucket.sort_unstable();
            let mut i = 0;
            while i < bucket.len() {
                let hi = bucket[i].0;
                let mut j = i + 1;
                while j < bucket.len() && bucket[j].0 == hi {
                    j += 1;
                }
                if j - i > 2 {
                    let faces: Vec<usize> = bucket[i..j]
                        .iter()
                        .map(|&(_, h)| face_of(face_starts, h as usize))
                        .collect();
                    return Err(SubdivisionError::NonManifoldEdge {
                        vertices: [lo as u32, hi],
                        faces,
                    });
                }
                let e = edges.len() as u32;
                let h0 = bucket[i].1;
                let h1 = if j - i == 2 {
                    bucket[i + 1].1
                } else {
                    NO_INDEX
                };
                for &(_, h) in &bucket[i..j] {
                    he_edge[h as usize] = e;
                }
                edges.push([corners[h0 as usize], corners[next[h0 as usize] as usize]]);
                edge_he.push([h0, h1]);
                i = j;
            }
        }
        first_edge.push(edges.len() as u32);
        Ok(Self {
            next,
            he_edge,
            edges,
            edge_he,
            first_edge,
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
            first_edge: Vec::new(),
        }
    }

    /// The edge between vertices `a` and `b`, if there is one (on edges from
    /// [`Self::build`]).
    pub fn find_edge(&self, a: u32, b: u32) -> Option<u32> {
        let (lo, hi) = (a.min(b) as usize, a.max(b));
        let range = *self.first_edge.get(lo)? as usize..*self.first_edge.get(lo + 1)? as usize;
        let list = &self.edges[range.clone()];
        list.binary_search_by_key(&hi, |e| e[0].max(e[1]))
            .ok()
            .map(|i| (range.start + i) as u32)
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
    /// vertex): union-find over the corners, joining the two corners at each end of every
    /// interior edge. Near-linear time.
    pub fn non_manifold_vertices(&self, corners: &[u32], nv: usize) -> Vec<bool> {
        let mut parent: Vec<u32> = (0..corners.len() as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[parent[x as usize] as usize];
                parent[x as usize] = p;
                x = p;
            }
            x
        }
        let union = |parent: &mut Vec<u32>, a: u32, b: u32| {
            let (ra, rb) = (find(parent, a), find(parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        };
        for &[h0, h1] in &self.edge_he {
            if h1 == NO_INDEX {
                continue;
            }
            let (n0, n1) = (self.next[h0 as usize], self.next[h1 as usize]);
            if corners[h0 as usize] == corners[h1 as usize] {
                union(&mut parent, h0, h1);
                union(&mut parent, n0, n1);
            } else {
                union(&mut parent, h0, n1);
                union(&mut parent, n0, h1);
            }
        }
        // A vertex is non-manifold when its corners have more than one root.
        let mut root_of = vec![NO_INDEX; nv];
        let mut bad = vec![false; nv];
        for h in 0..corners.len() as u32 {
            let v = corners[h as usize] as usize;
            let r = find(&mut parent, h);
            if root_of[v] == NO_INDEX {
                root_of[v] = r;
            } else if root_of[v] != r {
                bad[v] = true;
            }
        }
        bad
    }
}

/// The face holding corner `c`.
pub(crate) fn face_of(face_starts: &[u32], c: usize) -> usize {
    face_starts.partition_point(|&s| s as usize <= c) - 1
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
    let mut sorted = corners.to_vec();
    for f in 0..nf {
        let (s, e) = (face_starts[f] as usize, face_starts[f + 1] as usize);
        let face = &mut sorted[s..e];
        face.sort_unstable();
        if let Some(w) = face.windows(2).find(|w| w[0] == w[1]) {
            return Err(SubdivisionError::DegenerateFace {
                face: f,
                vertices: corners[s..e].to_vec(),
                reason: format!("it uses vertex {} twice", w[0]),
            });
        }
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
