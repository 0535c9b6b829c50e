//! Connectivity building blocks shared by [`crate::topology`] and [`crate::halfedge`]: the
//! edge table that pairs face sides on the same undirected edge, a union-find, and the fans
//! ("wedges") of corners around each vertex.
//!
//! Everything here works on CSR faces (`face_starts` offsets into `corners`, position indices
//! below `num_vertices`), as a valid [`PolyMesh`] stores them, and takes linear time and
//! memory (each edge bucket is sorted, and buckets hold about six entries on a triangle mesh;
//! a bucket is at most as large as the number of sides at its vertex, so the whole table sorts
//! in O(n log n) in the worst case).

use crate::mesh::{idx, PolyMesh};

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
            mesh.face_starts(),
            mesh.corner_positions(),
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
                next[c] = idx(n);
                let (a, b) = (corners[c], corners[n]);
                if a != b {
                    starts[a.min(b) as usize + 1] += 1;
                }
            }
        }
        for v in 0..num_vertices {
            starts[v + 1] += starts[v];
        }
        // Scatter, then sort each bucket.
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
                f(idx(v), w, &bucket[i..j]);
                i = j;
            }
        }
    }

    /// A face side on the edge between `a` and `b` (the lowest corner), if there is one:
    /// a binary search in the smaller vertex's bucket.
    pub(crate) fn find_side(&self, a: u32, b: u32) -> Option<u32> {
        let (lo, hi) = (a.min(b) as usize, u64::from(a.max(b)));
        let bucket =
            &self.entries[*self.starts.get(lo)? as usize..*self.starts.get(lo + 1)? as usize];
        let i = bucket.partition_point(|&e| (e >> 32) < hi);
        bucket
            .get(i)
            .filter(|&&e| e >> 32 == hi)
            .map(|&e| entry_corner(e))
    }

    /// Number of side entries (face sides that are not self-loops).
    pub(crate) fn num_sides(&self) -> usize {
        self.entries.len()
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
    idx(crate::mesh::face_of_corner(face_starts, c as usize))
}

/// Minimal union-find (disjoint-set forest) with path halving and union by rank.
pub(crate) struct UnionFind {
    parent: Vec<u32>,
    rank: Vec<u8>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            parent: (0..idx(n)).collect(),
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

    /// Back to `n` singletons, keeping the allocations (for reuse over many small sets).
    pub(crate) fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..idx(n));
        self.rank.clear();
        self.rank.resize(n, 0);
    }

    /// Joins the sets of `a` and `b`; whether they were apart.
    pub(crate) fn union(&mut self, a: u32, b: u32) -> bool {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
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
        true
    }
}

/// A stable counting sort of items `0..keys.len()` by `keys` (each below `buckets`): the
/// items in key order, and where each key's run starts (`buckets + 1` entries, the last the
/// item count). Linear time.
pub(crate) fn bucket_order(keys: &[u32], buckets: usize) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; buckets + 1];
    for &k in keys {
        starts[k as usize + 1] += 1;
    }
    for i in 0..buckets {
        starts[i + 1] += starts[i];
    }
    let mut at = starts.clone();
    let mut order = vec![0u32; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        order[at[k as usize] as usize] = idx(i);
        at[k as usize] += 1;
    }
    (order, starts)
}

/// The fans ("wedges") of the corners: a union-find over corners in which two corners at the
/// same vertex are joined when their faces share an edge at that vertex. Every set holds
/// corners of one vertex only, so a set's root (a corner) also names its vertex.
pub(crate) struct Wedges {
    uf: UnionFind,
}

impl Wedges {
    pub(crate) fn new(mesh: &PolyMesh, table: &EdgeTable) -> Self {
        Self::from_faces(mesh.corner_positions(), table)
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
                    Some(f) => {
                        uf.union(f, cv);
                    }
                }
                match first_w {
                    None => first_w = Some(cw),
                    Some(f) => {
                        uf.union(f, cw);
                    }
                }
            }
        });
        // A self-loop side joins its two corners, which sit at the same vertex.
        for (c, &n) in table.next.iter().enumerate() {
            if corners[c] == corners[n as usize] {
                uf.union(idx(c), n);
            }
        }
        Self { uf }
    }

    /// The fan (a representative corner) of `corner`.
    pub(crate) fn root(&mut self, corner: u32) -> u32 {
        self.uf.find(corner)
    }

    /// The number of distinct fans at each vertex. The first root of each vertex is kept in
    /// an array; the rare further roots are collected as (vertex, root) pairs and
    /// deduplicated by sorting, so no list per vertex is built.
    pub(crate) fn fan_counts(&mut self, num_vertices: usize, corners: &[u32]) -> Vec<u32> {
        let mut first = vec![u32::MAX; num_vertices];
        let mut counts = vec![0u32; num_vertices];
        let mut extra: Vec<u64> = Vec::new();
        for (c, &v) in corners.iter().enumerate() {
            let r = self.uf.find(idx(c));
            let slot = &mut first[v as usize];
            if *slot == u32::MAX {
                *slot = r;
                counts[v as usize] = 1;
            } else if *slot != r {
                extra.push((u64::from(v) << 32) | u64::from(r));
            }
        }
        extra.sort_unstable();
        extra.dedup();
        for e in extra {
            counts[(e >> 32) as usize] += 1;
        }
        counts
    }
}

/// The first vertex that occurs twice in `face`, if any. `scratch` is reused between calls so
/// that large faces are checked by sorting (O(k log k)) without a fresh allocation.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_table_pairs_the_sides_of_each_edge() {
        // Two triangles sharing edge (0, 2); face 1 repeats nothing.
        let starts = [0, 3, 6];
        let corners = [0, 1, 2, 0, 2, 3];
        let t = EdgeTable::from_faces(4, &starts, &corners);
        let mut edges = Vec::new();
        t.for_each_edge(|v, w, sides| {
            edges.push((
                v,
                w,
                sides.iter().map(|&e| entry_corner(e)).collect::<Vec<_>>(),
            ));
        });
        // Sides: c0 0->1, c1 1->2, c2 2->0, c3 0->2, c4 2->3, c5 3->0.
        assert_eq!(
            edges,
            vec![
                (0, 1, vec![0]),
                (0, 2, vec![2, 3]),
                (0, 3, vec![5]),
                (1, 2, vec![1]),
                (2, 3, vec![4]),
            ]
        );
        assert_eq!(t.num_sides(), 6);
        assert_eq!(face_of_corner(&starts, 4), 1);
    }

    #[test]
    fn self_loops_are_not_sides_but_join_fans() {
        let starts = [0, 4];
        let corners = [0, 1, 1, 2];
        let t = EdgeTable::from_faces(3, &starts, &corners);
        assert_eq!(t.num_sides(), 3);
        let mut w = Wedges::from_faces(&corners, &t);
        assert_eq!(w.root(1), w.root(2));
        assert_eq!(w.fan_counts(3, &corners), vec![1, 1, 1]);
    }

    #[test]
    fn repeated_vertices_small_and_large() {
        let mut scratch = Vec::new();
        assert_eq!(has_repeated_vertex(&[1, 2, 3], &mut scratch), None);
        assert_eq!(has_repeated_vertex(&[1, 2, 1, 3], &mut scratch), Some(1));
        let mut big: Vec<u32> = (0..100).collect();
        assert_eq!(has_repeated_vertex(&big, &mut scratch), None);
        big.push(42);
        assert_eq!(has_repeated_vertex(&big, &mut scratch), Some(42));
    }
}
