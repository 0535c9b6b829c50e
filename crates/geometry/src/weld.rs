//! Welding: merging positions that lie within a distance `eps` of each other, as needed for
//! meshes whose patches or triangles were written with their own copies of shared vertices
//! (the Utah teapot's patch seams, STL files).
//!
//! # Which vertices merge
//! Vertices are visited in index order. A vertex becomes a *representative* unless some
//! earlier representative lies within `eps` of it (Euclidean distance `≤ eps`, computed in
//! `f64`); then it maps to the lowest-index such representative. The rule is deterministic and
//! does not chain: every vertex is within `eps` of its representative, so a cluster is at most
//! `2 eps` across, and a row of points spaced a little under `eps` merges in pairs rather than
//! collapsing into one point. With `eps = 0` exactly equal positions merge (`-0.0` equals
//! `0.0`). (A [`PolyMesh`] holds only finite positions; [`weld_positions`] on a raw slice
//! never merges a position with a NaN or infinite coordinate.)
//!
//! Candidates are found with a uniform hash grid of cell size `4 eps`: the representatives
//! within `eps` of a point lie in the at most 2 × 2 × 2 cells its `eps` box overlaps. Cell keys are exact
//! (`floor(x / 2 eps)` kept as a float, never saturated), so the cell stays `2 eps` wide for
//! any `eps`, and a cell holds a bounded number of representatives because they are more than
//! `eps` apart: the weld takes linear expected time for every input, whatever `eps` (a tiny
//! one, `1e-30`, included) and however crowded the points. With `eps = 0` positions are sorted
//! instead (O(n log n)).
//!
//! # What happens to the elements
//! The welded mesh keeps one position per representative, in index order (unreferenced
//! positions stay, unless merged); per-vertex weights, colours and alphas, and per-vertex uvs
//! and normals, are the representative's. Corners, line vertices and points are remapped. In each face, runs of
//! corners that now share a position collapse to their first corner (also across the wrap from
//! the last corner to the first), and faces left with fewer than 3 corners are removed, with
//! the face ranges remapped; a face that merely repeats a position at non-adjacent corners is
//! kept, and faces that became copies of each other are kept (see
//! [`crate::topology::duplicate_faces`]). In lines, consecutive repeats collapse and lines
//! left with fewer than 2 vertices are removed. Per-corner texture coordinates and normals
//! keep their values and follow their corners.
//!
//! # Example
//! ```
//! use luxel_geometry::{weld::weld, PolyMesh};
//! use luxel_math::Point3;
//!
//! // Two triangles written with their own copies of the shared edge, one off by 1e-6.
//! let p = vec![
//!     Point3::new(0.0, 0.0, 0.0),
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(0.0, 1.0, 0.0),
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(1.0, 1.0, 0.0),
//!     Point3::new(0.0, 1.0 + 1e-6, 0.0),
//! ];
//! let soup = PolyMesh::from_polygons(p, &[[0u32, 1, 2], [3, 4, 5]]).unwrap();
//! let welded = weld(&soup, 1e-5).unwrap();
//! assert_eq!(welded.num_vertices(), 4);
//! assert_eq!(welded.face(1), &[1, 3, 2]);
//! assert!(weld(&soup, -1.0).is_err());
//! ```

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use luxel_math::Point3;

use crate::mesh::{
    idx, remap_ranges, Attribute, EdgeSharpness, FaceRange, PolyMesh, PolyMeshParts,
    VertexSharpness, MAX_ELEMENTS,
};

/// Why [`weld`] refused to run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WeldError {
    /// The weld distance is negative, NaN or infinite.
    #[error("weld distance must be a finite number >= 0, got {eps}")]
    InvalidDistance {
        /// The distance given.
        eps: f32,
    },
    /// More points than 32-bit indices can address.
    #[error(
        "cannot weld {count} points: at most {} (32-bit indices)",
        MAX_ELEMENTS
    )]
    TooManyPoints {
        /// How many were given.
        count: usize,
    },
}

/// Merges positions within `eps` of each other (see the module docs for the rule and what
/// happens to faces, lines and points).
///
/// Takes O(n log n) time for `eps = 0` and expected linear time otherwise (see the module
/// docs), and linear memory.
///
/// # Errors
/// [`WeldError::InvalidDistance`] when `eps` is negative, NaN or infinite.
pub fn weld(mesh: &PolyMesh, eps: f32) -> Result<PolyMesh, WeldError> {
    let rep = weld_positions(mesh.positions(), eps)?;

    // New index of each representative; merged vertices take their representative's.
    let nv = mesh.num_vertices();
    let mut new_index = vec![0u32; nv];
    let mut kept = Vec::new();
    for v in 0..nv {
        if rep[v] as usize == v {
            new_index[v] = idx(kept.len());
            kept.push(v);
        } else {
            new_index[v] = new_index[rep[v] as usize];
        }
    }
    let pick = |attr: Option<&[f32]>| attr.map(|a| kept.iter().map(|&v| a[v]).collect());
    let mut out = PolyMeshParts {
        positions: kept.iter().map(|&v| mesh.positions()[v]).collect(),
        weights: pick(mesh.weights()),
        alphas: pick(mesh.alphas()),
        colors: mesh.colors().map(|c| kept.iter().map(|&v| c[v]).collect()),
        material_libs: mesh.material_libs().to_vec(),
        points: mesh
            .points()
            .iter()
            .map(|&v| new_index[v as usize])
            .collect(),
        ..PolyMeshParts::default()
    };
    // Per-vertex uvs and normals follow their representative; per-corner ones their corner.
    let (uv_values, mut uv_indices) =
        split_attribute(mesh.uvs(), |v| kept.iter().map(|&k| v[k]).collect());
    let (normal_values, mut normal_indices) =
        split_attribute(mesh.normals(), |v| kept.iter().map(|&k| v[k]).collect());
    let uv_in = mesh.uvs().corner_indices();
    let normal_in = mesh.normals().corner_indices();

    // Faces: collapse runs of corners on one position, drop faces with < 3 corners.
    out.corner_positions.reserve(mesh.num_corners());
    let nf = mesh.num_faces();
    // New index of each old face (the number of faces kept before it).
    let mut faces_before = Vec::with_capacity(nf + 1);
    faces_before.push(0u32);
    let cp = &mut out.corner_positions;
    for f in 0..nf {
        let begin = cp.len();
        for c in mesh.face_corners(f) {
            let p = new_index[mesh.corner_positions()[c] as usize];
            if cp.len() > begin && cp.last() == Some(&p) {
                continue;
            }
            cp.push(p);
            if let (Some(o), Some(i)) = (&mut uv_indices, uv_in) {
                o.push(i[c]);
            }
            if let (Some(o), Some(i)) = (&mut normal_indices, normal_in) {
                o.push(i[c]);
            }
        }
        while cp.len() > begin + 1 && cp.last() == cp.get(begin) {
            cp.pop();
            if let Some(o) = &mut uv_indices {
                o.pop();
            }
            if let Some(o) = &mut normal_indices {
                o.pop();
            }
        }
        if cp.len() - begin < 3 {
            cp.truncate(begin);
            if let Some(o) = &mut uv_indices {
                o.truncate(begin);
            }
            if let Some(o) = &mut normal_indices {
                o.truncate(begin);
            }
        } else {
            out.face_starts.push(idx(cp.len()));
        }
        faces_before.push(idx(out.face_starts.len() - 1));
    }
    let remap = |ranges: &[FaceRange]| remap_ranges(ranges, &faces_before);
    out.objects = remap(mesh.objects());
    out.groups = remap(mesh.groups());
    out.smoothing_groups = remap(mesh.smoothing_groups());
    out.materials = remap(mesh.materials());
    // Sharpness tags follow their vertices; a crease whose ends merge is dropped.
    out.edge_sharpness = mesh
        .edge_sharpness()
        .iter()
        .map(|e| EdgeSharpness {
            vertices: e.vertices.map(|v| new_index[v as usize]),
            ..*e
        })
        .filter(|e| e.vertices[0] != e.vertices[1])
        .collect();
    out.vertex_sharpness = mesh
        .vertex_sharpness()
        .iter()
        .map(|c| VertexSharpness {
            vertex: new_index[c.vertex as usize],
            ..*c
        })
        .collect();
    out.uvs = join_attribute(mesh.uvs(), uv_values, uv_indices);
    out.normals = join_attribute(mesh.normals(), normal_values, normal_indices);

    // Lines: collapse consecutive repeats, drop lines with < 2 vertices.
    for l in 0..mesh.num_lines() {
        let begin = out.line_vertices.len();
        for &v in mesh.line(l) {
            let p = new_index[v as usize];
            if out.line_vertices.len() == begin || out.line_vertices.last() != Some(&p) {
                out.line_vertices.push(p);
            }
        }
        if out.line_vertices.len() - begin < 2 {
            out.line_vertices.truncate(begin);
        } else {
            out.line_starts.push(idx(out.line_vertices.len()));
        }
    }
    Ok(PolyMesh::from_parts_unchecked(out))
}

/// The values of an attribute for the welded mesh (per-vertex values picked by `pick`,
/// per-corner values copied) and, for a per-corner attribute, an empty index list to fill.
fn split_attribute<T: Clone>(
    a: &Attribute<T>,
    pick: impl Fn(&[T]) -> Vec<T>,
) -> (Vec<T>, Option<Vec<u32>>) {
    match a {
        Attribute::None => (Vec::new(), None),
        Attribute::PerVertex(v) => (pick(v), None),
        Attribute::PerCorner { values, indices } => {
            (values.clone(), Some(Vec::with_capacity(indices.len())))
        }
    }
}

fn join_attribute<T>(
    like: &Attribute<T>,
    values: Vec<T>,
    indices: Option<Vec<u32>>,
) -> Attribute<T> {
    match (like, indices) {
        (Attribute::None, _) => Attribute::None,
        (Attribute::PerVertex(_), _) => Attribute::PerVertex(values),
        (Attribute::PerCorner { .. }, indices) => Attribute::PerCorner {
            values,
            indices: indices.unwrap_or_default(),
        },
    }
}

/// For each position, the index of its representative (itself if it is one) under the rule of
/// the module docs. Representatives satisfy `rep[r] == r`, and `rep[v] <= v`. Positions with
/// a NaN or infinite coordinate are their own representatives.
///
/// # Errors
/// [`WeldError::InvalidDistance`] when `eps` is negative, NaN or infinite;
/// [`WeldError::TooManyPoints`] for more than [`MAX_ELEMENTS`] points.
pub fn weld_positions(positions: &[Point3], eps: f32) -> Result<Vec<u32>, WeldError> {
    if eps < 0.0 || !eps.is_finite() {
        return Err(WeldError::InvalidDistance { eps });
    }
    if positions.len() > MAX_ELEMENTS {
        return Err(WeldError::TooManyPoints {
            count: positions.len(),
        });
    }
    if eps == 0.0 {
        Ok(exact_duplicates(positions))
    } else {
        Ok(grid_weld(positions, f64::from(eps)))
    }
}

/// `eps = 0`: group equal finite positions by sorting their bit patterns.
fn exact_duplicates(positions: &[Point3]) -> Vec<u32> {
    // Adding 0.0 turns -0.0 into +0.0, so both have one bit pattern.
    let key = |p: Point3| [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
    let mut order: Vec<u32> = (0..idx(positions.len()))
        .filter(|&v| positions[v as usize].is_finite())
        .collect();
    // Stable by index within equal keys, so the first of each run is the lowest index.
    order.sort_by_key(|&v| (key(positions[v as usize]), v));
    let mut rep: Vec<u32> = (0..idx(positions.len())).collect();
    let mut i = 0;
    while i < order.len() {
        let k = key(positions[order[i] as usize]);
        let first = order[i];
        let mut j = i + 1;
        while j < order.len() && key(positions[order[j] as usize]) == k {
            rep[order[j] as usize] = first;
            j += 1;
        }
        i = j;
    }
    rep
}

/// The grid cell of coordinate `y` on one axis: `floor(y / cell)` (as `y` times the inverse
/// cell size, which is as monotone in `y`), kept as an `f64` (never converted to an integer,
/// so no key saturates however small the cell), with `-0` made `+0`.
#[inline]
fn cell_key(y: f64, inv_cell: f64) -> f64 {
    (y * inv_cell).floor() + 0.0
}

/// The next cell key after `k`: `k + 1` while keys are exact integers, else the next `f64`
/// (beyond 2^53 consecutive keys are consecutive doubles).
#[inline]
fn next_key(k: f64) -> f64 {
    let up = k + 1.0;
    if up > k {
        up
    } else if k > 0.0 {
        f64::from_bits(k.to_bits() + 1)
    } else {
        f64::from_bits(k.to_bits() - 1)
    }
}

/// `eps > 0`: greedy representatives in index order, found through a hash grid of cell size
/// `4 eps` whose cells hold linked lists of representatives.
///
/// Correctness: a representative `r` within `eps` of `p` satisfies `p - eps <= r <= p + eps`
/// on each axis; rounding is monotone and `r` is representable, so the computed
/// `p - eps <= r <= p + eps` still holds, and the monotone key function puts `r`'s cell
/// between the keys of `p - eps` and `p + eps`, all of which are visited. Cost: since the cell
/// is `4 eps` wide, those keys are 1 or 2 per axis (a few more only where `|p| / eps` is beyond
/// 2^50 and rounding widens the range), and a cell holds a bounded number of representatives
/// (at most 125), because representatives are more than `eps` apart. So the weld takes
/// linear time for any `eps`, including one far below the coordinates' precision (which
/// earlier put every point into one saturated cell and took quadratic time).
///
/// Cell keys are hashed with a seed drawn per call (a folded multiply, as `foldhash` and
/// `ahash` do), so crafted coordinates cannot force hash collisions; the result does not
/// depend on the seed.
fn grid_weld(positions: &[Point3], eps: f64) -> Vec<u32> {
    const END: u32 = u32::MAX;
    // Cells 4 eps wide: the range [p - eps, p + eps] covers one cell on an axis half the time
    // (two otherwise), so a query looks at 3.4 cells on average instead of 8.
    let inv_cell = 0.25 / eps;
    let eps2 = eps * eps;
    let seed = CellSeed::new();
    // Keyed by the cell's seeded 64-bit hash. Two cells that share one (with odds of about
    // n^2 / 2^64, and no way to aim for it without the seed) only share a list: every
    // candidate's distance is checked, so the result cannot change.
    let mut heads: HashMap<u64, u32, BuildHasherDefault<HashedKey>> =
        HashMap::with_capacity_and_hasher(positions.len(), BuildHasherDefault::default());
    let mut next_in_cell = vec![END; positions.len()];
    let mut rep: Vec<u32> = (0..idx(positions.len())).collect();
    for (v, p) in positions.iter().enumerate() {
        let p = p.as_f64();
        if !p.is_finite() {
            continue;
        }
        let c = [p.x, p.y, p.z];
        let lo = c.map(|x| cell_key(x - eps, inv_cell));
        let hi = c.map(|x| cell_key(x + eps, inv_cell));
        let mut best = END;
        let mut kz = lo[2];
        while kz <= hi[2] {
            let mut ky = lo[1];
            while ky <= hi[1] {
                let mut kx = lo[0];
                while kx <= hi[0] {
                    if let Some(&head) = heads.get(&seed.hash([kx, ky, kz])) {
                        let mut r = head;
                        while r != END {
                            if r < best
                                && positions[r as usize].as_f64().distance_squared(p) <= eps2
                            {
                                best = r;
                            }
                            r = next_in_cell[r as usize];
                        }
                    }
                    kx = next_key(kx);
                }
                ky = next_key(ky);
            }
            kz = next_key(kz);
        }
        if best == END {
            let key = seed.hash(c.map(|x| cell_key(x, inv_cell)));
            let head = heads.entry(key).or_insert(END);
            next_in_cell[v] = *head;
            *head = idx(v);
        } else {
            rep[v] = best;
        }
    }
    rep
}

/// The hash of grid cells: folded 64 x 64 -> 128-bit multiplies over the bits of the three
/// axis keys, keyed by a seed that std's `RandomState` draws per call (as `foldhash` and
/// `ahash` do), so that crafted coordinates cannot aim for collisions.
#[derive(Clone, Copy)]
struct CellSeed([u64; 3]);

impl CellSeed {
    fn new() -> Self {
        use std::hash::BuildHasher;
        let s = std::collections::hash_map::RandomState::new();
        Self([s.hash_one(1u8), s.hash_one(2u8), s.hash_one(3u8) | 1])
    }

    #[inline]
    fn hash(self, k: [f64; 3]) -> u64 {
        let [a, b, c] = k.map(f64::to_bits);
        let h = folded_multiply(a ^ self.0[0], b ^ self.0[1]);
        folded_multiply(h ^ c, self.0[2])
    }
}

#[inline]
fn folded_multiply(a: u64, b: u64) -> u64 {
    let r = u128::from(a) * u128::from(b);
    #[allow(clippy::cast_possible_truncation)] // the two halves, folded
    let (lo, hi) = (r as u64, (r >> 64) as u64);
    lo ^ hi
}

/// A hasher for keys that are already seeded hashes: it passes them through.
#[derive(Default)]
struct HashedKey(u64);

impl Hasher for HashedKey {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        // Only `u64` keys are hashed with it; fold any other bytes in all the same.
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ u64::from(b);
        }
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = i;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f32, y: f32, z: f32) -> Point3 {
        Point3::new(x, y, z)
    }

    /// Two unit quads side by side, written with separate copies of the shared edge (as patch
    /// seams of the teapot are), the copies off by up to `off`.
    fn split_quads(off: f32) -> PolyMesh {
        let positions = vec![
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(1.0, 1.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(1.0 + off, 0.0, 0.0),
            p(2.0, 0.0, 0.0),
            p(2.0, 1.0, 0.0),
            p(1.0, 1.0 - off, off),
        ];
        PolyMesh::from_polygons(positions, &[[0u32, 1, 2, 3], [4, 5, 6, 7]]).unwrap()
    }

    #[test]
    fn seams_weld_and_boundary_shrinks() {
        let m = split_quads(1e-4);
        assert_eq!(crate::topology::boundary_edges(&m).len(), 8);
        let w = weld(&m, 1e-3).unwrap();
        assert_eq!(w.num_vertices(), 6);
        assert_eq!(w.face(1), &[1, 4, 5, 2]);
        assert_eq!(crate::topology::boundary_edges(&w).len(), 6);
        assert_eq!(crate::topology::edge_count(&w), 7);
        // Too small a distance merges nothing; zero merges exact copies only.
        assert_eq!(weld(&m, 1e-5).unwrap().num_vertices(), 8);
        assert_eq!(weld(&m, 0.0).unwrap().num_vertices(), 8);
        assert_eq!(weld(&split_quads(0.0), 0.0).unwrap().num_vertices(), 6);
    }

    #[test]
    fn rejects_bad_distances() {
        let m = split_quads(0.0);
        for eps in [-1.0, f32::NAN, f32::INFINITY] {
            let e = weld(&m, eps).unwrap_err();
            assert!(matches!(e, WeldError::InvalidDistance { .. }));
        }
        assert_eq!(
            weld(&m, -0.5).unwrap_err().to_string(),
            "weld distance must be a finite number >= 0, got -0.5"
        );
    }

    #[test]
    fn lowest_representative_and_no_chaining() {
        let pts = [
            p(0.0, 0.0, 0.0),
            p(0.8, 0.0, 0.0),
            p(1.6, 0.0, 0.0),
            p(2.4, 0.0, 0.0),
            p(0.0, 0.0, 0.0),
            p(-0.0, 0.5, 0.0),
            p(f32::NAN, 0.0, 0.0),
            p(f32::NAN, 0.0, 0.0),
        ];
        // 0 represents 1, 4 and 5; 2 is 1.6 from 0, so it starts a cluster with 3.
        assert_eq!(
            weld_positions(&pts, 1.0).unwrap(),
            vec![0, 0, 2, 2, 0, 0, 6, 7]
        );
        assert_eq!(
            weld_positions(&pts, 0.0).unwrap(),
            vec![0, 1, 2, 3, 0, 5, 6, 7]
        );
        let signed = [p(0.0, 1.0, 0.0), p(-0.0, 1.0, -0.0)];
        assert_eq!(weld_positions(&signed, 0.0).unwrap(), vec![0, 0]);
    }

    #[test]
    fn collapsed_faces_are_dropped_and_ranges_remapped() {
        let positions = vec![
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(5.0, 5.0, 5.0),
        ];
        let mut parts = PolyMeshParts {
            positions,
            ..PolyMeshParts::default()
        };
        for f in [&[0u32, 1, 2][..], &[0, 3, 4], &[0, 1, 4, 2, 3]] {
            parts.push_face(f);
        }
        parts.normals = Attribute::PerCorner {
            values: vec![luxel_math::Normal3::ZERO; 11],
            indices: (0..11).collect(),
        };
        let range = |name: &str, start| FaceRange {
            name: name.into(),
            start,
        };
        parts.groups = vec![range("a", 0), range("b", 2)];
        parts.push_line(&[0, 3]);
        parts.push_line(&[1, 4, 2]);
        parts.points = vec![3, 5];
        let m = PolyMesh::from_parts(parts).unwrap();
        let w = weld(&m, 0.0).unwrap();
        assert_eq!(w.num_vertices(), 4);
        // Face 1 collapses to an edge and goes; face 2 loses its doubled corners.
        assert_eq!(w.num_faces(), 2);
        assert_eq!(w.face(0), &[0, 1, 2]);
        assert_eq!(w.face(1), &[0, 1, 2]);
        let normal_indices: Vec<u32> = (3..6).map(|c| w.corner_normal_index(c).unwrap()).collect();
        assert_eq!(normal_indices, vec![6, 7, 9]);
        assert_eq!(w.groups()[1].start, 1);
        assert_eq!(w.num_lines(), 1);
        assert_eq!(w.line(0), &[1, 2]);
        assert_eq!(w.points(), &[0, 3]);
        assert_eq!(w.positions()[3], p(5.0, 5.0, 5.0));
    }

    /// Brute force of the rule in the module docs: in index order, each point joins the
    /// lowest earlier representative within `eps`, else becomes one.
    fn brute_force(points: &[Point3], eps: f32) -> Vec<u32> {
        let eps2 = f64::from(eps) * f64::from(eps);
        let mut rep: Vec<u32> = Vec::with_capacity(points.len());
        for (v, q) in points.iter().enumerate() {
            let r = (0..v)
                .find(|&r| {
                    rep[r] as usize == r
                        && q.is_finite()
                        && points[r].as_f64().distance_squared(q.as_f64()) <= eps2
                })
                .unwrap_or(v);
            rep.push(idx(r));
        }
        rep
    }

    /// The review's reproduction: a 300 x 300 grid welded with eps = 1e-30 put every point
    /// into one saturated grid cell and took 25 s. The keys no longer saturate: nothing
    /// merges (the points are 1 apart), and the grid stays linear.
    #[test]
    fn tiny_eps_does_not_put_every_point_in_one_cell() {
        let grid: Vec<Point3> = (0..300 * 300)
            .map(|i| p((i % 300) as f32, (i / 300) as f32, 0.0))
            .collect();
        let rep = weld_positions(&grid, 1e-30).unwrap();
        assert!(rep.iter().enumerate().all(|(v, &r)| r as usize == v));
        // Exact copies still merge with a tiny eps.
        let mut twice = grid[..1000].to_vec();
        twice.extend_from_slice(&grid[..1000]);
        let rep = weld_positions(&twice, 1e-30).unwrap();
        assert_eq!(rep[1000..], rep[..1000]);
        // Keys beyond 2^53 (|x| / eps ~ 1e32) and a cluster near zero at the eps scale, next
        // to a far outlier, agree with brute force.
        let mut crowd: Vec<Point3> = (0..200)
            .map(|i| p(i as f32 * 3e-30, (i % 7) as f32 * 1e-30, 0.0))
            .collect();
        crowd.push(p(3e8, -2e8, 1e8));
        crowd.push(p(3e8, -2e8, 1e8));
        for eps in [1e-30f32, 2e-30, 5e-30, 1e-29] {
            assert_eq!(
                weld_positions(&crowd, eps).unwrap(),
                brute_force(&crowd, eps),
                "eps {eps}"
            );
        }
    }

    proptest::proptest! {
        /// The grid finds exactly what brute force finds, for points on a coarse lattice (so
        /// that distances equal to eps happen) at random scales.
        #[test]
        fn grid_weld_agrees_with_brute_force(
            coords in proptest::collection::vec((0i8..6, 0i8..6, 0i8..3), 1..60),
            scale_exp in -40i32..30,
            eps_steps in 1u8..8,
        ) {
            let scale = 2f32.powi(scale_exp);
            let points: Vec<Point3> = coords
                .iter()
                .map(|&(x, y, z)| p(f32::from(x) * scale, f32::from(y) * scale, f32::from(z) * scale))
                .collect();
            let eps = f32::from(eps_steps) * 0.5 * scale;
            proptest::prop_assert_eq!(weld_positions(&points, eps).unwrap(), brute_force(&points, eps));
        }
    }
}
