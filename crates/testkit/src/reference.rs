//! Brute-force topology of a polygon mesh: the counts and lists that
//! `luxel_geometry::topology` computes, recomputed from the face lists alone with ordered maps
//! and breadth-first searches, sharing no code with the library (no edge table, no
//! union-find), so that tests can compare the two.
//!
//! Slow (O(n log n) with large constants, and quadratic in the degree of a vertex for fans),
//! and meant for test meshes only.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use luxel_geometry::topology::MeshReport;
use luxel_geometry::PolyMesh;

/// A directed face side: from, to, face, position of `from` in the face.
type Side = (u32, u32, usize, usize);

/// What [`topology`] finds. Lists are sorted like the library's.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    /// Positions used by at least one face corner.
    pub num_referenced_vertices: usize,
    /// Unique undirected edges (a side from a vertex to itself is not an edge).
    pub num_edges: usize,
    /// Edges with one side, as `[from, to]` in the face's direction, sorted by (min, max).
    pub boundary_edges: Vec<[u32; 2]>,
    /// Edges with more than two sides, as `[min, max]`, sorted.
    pub non_manifold_edges: Vec<[u32; 2]>,
    /// Edges with two sides in the same direction, as `[from, to]`, sorted by (min, max).
    pub inconsistent_edges: Vec<[u32; 2]>,
    /// Vertices whose corners form several fans, or on a non-manifold edge.
    pub non_manifold_vertices: Vec<u32>,
    /// Faces that use a vertex at two corners.
    pub repeated_vertex_faces: Vec<u32>,
    /// Components of faces connected through shared vertices.
    pub num_components: usize,
    /// χ = V − E + F over referenced vertices.
    pub euler_characteristic: i64,
    /// The number of boundary loops, counted by following each boundary edge to the unique
    /// boundary edge leaving its end; `None` where that is not unique (a pinched or broken
    /// boundary).
    pub boundary_loops: Option<usize>,
    /// `(2C − χ − B) / 2` when manifold, oriented, with simple faces and a countable boundary.
    pub genus: Option<i64>,
}

/// The brute-force topology of `mesh` (see the module docs).
#[must_use]
#[allow(clippy::cast_possible_wrap, clippy::missing_panics_doc)]
pub fn topology(mesh: &PolyMesh) -> Topology {
    let nv = mesh.num_vertices();
    let faces: Vec<&[u32]> = mesh.faces().collect();
    // Directed sides per undirected edge, with the face and the corner positions in it.
    let mut sides: BTreeMap<(u32, u32), Vec<Side>> = BTreeMap::new();
    let mut repeated_vertex_faces = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        let k = face.len();
        let distinct: BTreeSet<u32> = face.iter().copied().collect();
        if distinct.len() != k {
            repeated_vertex_faces.push(u32::try_from(f).unwrap());
        }
        for i in 0..k {
            let (a, b) = (face[i], face[(i + 1) % k]);
            if a != b {
                sides
                    .entry((a.min(b), a.max(b)))
                    .or_default()
                    .push((a, b, f, i));
            }
        }
    }
    let mut boundary_edges = Vec::new();
    let mut non_manifold_edges = Vec::new();
    let mut inconsistent_edges = Vec::new();
    for (&(lo, hi), s) in &sides {
        match s.len() {
            1 => boundary_edges.push([s[0].0, s[0].1]),
            2 if s[0].0 == s[1].0 => inconsistent_edges.push([s[0].0, s[0].1]),
            2 => {}
            _ => non_manifold_edges.push([lo, hi]),
        }
    }
    let mut referenced = vec![false; nv];
    for face in &faces {
        for &v in *face {
            referenced[v as usize] = true;
        }
    }
    let num_referenced_vertices = referenced.iter().filter(|&&r| r).count();
    let euler_characteristic =
        num_referenced_vertices as i64 - sides.len() as i64 + faces.len() as i64;

    // Components: breadth-first search over faces that share a vertex.
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); nv];
    for (f, face) in faces.iter().enumerate() {
        for &v in *face {
            faces_of[v as usize].push(f);
        }
    }
    let mut seen = vec![false; faces.len()];
    let mut num_components = 0;
    for f0 in 0..faces.len() {
        if seen[f0] {
            continue;
        }
        num_components += 1;
        seen[f0] = true;
        let mut queue = VecDeque::from([f0]);
        while let Some(f) = queue.pop_front() {
            for &v in faces[f] {
                for &g in &faces_of[v as usize] {
                    if !seen[g] {
                        seen[g] = true;
                        queue.push_back(g);
                    }
                }
            }
        }
    }

    // Fans: corners (face, position in face) at a vertex, joined when their faces have a side
    // on a common edge through the vertex and the corners are that side's ends at the vertex.
    let mut corners_at: BTreeMap<u32, Vec<(usize, usize)>> = BTreeMap::new();
    for (f, face) in faces.iter().enumerate() {
        for (i, &v) in face.iter().enumerate() {
            corners_at.entry(v).or_default().push((f, i));
        }
    }
    // The edges at each vertex.
    let mut edges_at: BTreeMap<u32, Vec<(u32, u32)>> = BTreeMap::new();
    for &(lo, hi) in sides.keys() {
        edges_at.entry(lo).or_default().push((lo, hi));
        edges_at.entry(hi).or_default().push((lo, hi));
    }
    let mut bad = vec![false; nv];
    for &[a, b] in &non_manifold_edges {
        bad[a as usize] = true;
        bad[b as usize] = true;
    }
    for (&v, corners) in &corners_at {
        // The corner at `v` of each side touching `v`, grouped by edge.
        let corner_at_v = |&(a, _b, f, i): &Side| {
            let k = faces[f].len();
            if a == v {
                (f, i)
            } else {
                (f, (i + 1) % k)
            }
        };
        let mut adjacency: BTreeMap<(usize, usize), Vec<(usize, usize)>> = BTreeMap::new();
        for key in edges_at.get(&v).into_iter().flatten() {
            let at_v: Vec<(usize, usize)> = sides[key].iter().map(corner_at_v).collect();
            for w in at_v.windows(2) {
                adjacency.entry(w[0]).or_default().push(w[1]);
                adjacency.entry(w[1]).or_default().push(w[0]);
            }
        }
        // A side from v to v (a repeated corner) joins its two corners.
        for &(f, i) in corners {
            let k = faces[f].len();
            let j = (i + 1) % k;
            if faces[f][j] == v {
                adjacency.entry((f, i)).or_default().push((f, j));
                adjacency.entry((f, j)).or_default().push((f, i));
            }
        }
        let mut visited: BTreeSet<(usize, usize)> = BTreeSet::new();
        let mut fans = 0;
        for &c in corners {
            if !visited.insert(c) {
                continue;
            }
            fans += 1;
            let mut queue = VecDeque::from([c]);
            while let Some(x) = queue.pop_front() {
                for &y in adjacency.get(&x).into_iter().flatten() {
                    if visited.insert(y) {
                        queue.push_back(y);
                    }
                }
            }
        }
        if fans > 1 {
            bad[v as usize] = true;
        }
    }
    let non_manifold_vertices: Vec<u32> = (0..nv)
        .filter(|&v| bad[v])
        .map(|v| u32::try_from(v).unwrap())
        .collect();

    // Boundary loops: follow from -> to where each vertex has one outgoing boundary edge.
    let mut succ: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for &[a, b] in &boundary_edges {
        succ.entry(a).or_default().push(b);
    }
    // Each boundary vertex must have exactly one boundary edge out and one in: then the
    // boundary is a union of cycles.
    let targets: BTreeSet<u32> = boundary_edges.iter().map(|e| e[1]).collect();
    let unique = succ.values().all(|s| s.len() == 1)
        && targets.len() == boundary_edges.len()
        && targets.iter().eq(succ.keys());
    let boundary_loops = unique.then(|| {
        let mut done: BTreeSet<u32> = BTreeSet::new();
        let mut loops = 0;
        for &[a, _] in &boundary_edges {
            if done.contains(&a) {
                continue;
            }
            loops += 1;
            let mut v = a;
            while done.insert(v) {
                v = succ[&v][0];
            }
        }
        loops
    });
    let genus = match boundary_loops {
        Some(b)
            if non_manifold_edges.is_empty()
                && non_manifold_vertices.is_empty()
                && inconsistent_edges.is_empty()
                && repeated_vertex_faces.is_empty() =>
        {
            let twice = 2 * num_components as i64 - euler_characteristic - b as i64;
            (twice >= 0 && twice % 2 == 0).then_some(twice / 2)
        }
        _ => None,
    };
    Topology {
        num_referenced_vertices,
        num_edges: sides.len(),
        boundary_edges,
        non_manifold_edges,
        inconsistent_edges,
        non_manifold_vertices,
        repeated_vertex_faces,
        num_components,
        euler_characteristic,
        boundary_loops,
        genus,
    }
}

/// Compares a [`MeshReport`] of `mesh` with the brute-force [`topology`]: every count and list
/// the reference computes, and the genus and loop count where the boundary is a union of
/// cycles.
///
/// # Errors
/// The first field that differs, with both values.
pub fn check_report(mesh: &PolyMesh, r: &MeshReport) -> Result<(), String> {
    let t = topology(mesh);
    macro_rules! same {
        ($got:expr, $want:expr) => {
            if $got != $want {
                return Err(format!(
                    "{}: analyze gives {:?}, the reference {:?}",
                    stringify!($got),
                    $got,
                    $want
                ));
            }
        };
    }
    same!(r.num_referenced_vertices, t.num_referenced_vertices);
    same!(r.num_edges, t.num_edges);
    same!(r.boundary_edges, t.boundary_edges);
    same!(r.non_manifold_edges, t.non_manifold_edges);
    same!(r.inconsistently_oriented_edges, t.inconsistent_edges);
    same!(r.non_manifold_vertices, t.non_manifold_vertices);
    same!(r.repeated_vertex_faces, t.repeated_vertex_faces);
    same!(r.num_components, t.num_components);
    same!(r.euler_characteristic, t.euler_characteristic);
    if let Some(loops) = t.boundary_loops {
        same!(r.boundary_loops.len(), loops);
        same!(r.genus, t.genus);
    }
    Ok(())
}
