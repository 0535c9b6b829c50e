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
//! `0.0`). Positions with a NaN or infinite coordinate never merge.
//!
//! Candidates are found with a uniform hash grid of cell size `2 eps`: the representatives
//! within `eps` of a point lie in the 2 × 2 × 2 cells nearest to it. With `eps = 0` positions
//! are sorted instead. Both take about linear time for meshes whose vertices are not crowded
//! within `eps`.
//!
//! # What happens to the elements
//! The welded mesh keeps one position per representative, in index order (unreferenced
//! positions stay, unless merged); per-vertex weights, colours and alphas are the
//! representative's. Corners, line vertices and points are remapped. In each face, runs of
//! corners that now share a position collapse to their first corner (also across the wrap from
//! the last corner to the first), and faces left with fewer than 3 corners are removed, with
//! the face ranges remapped; a face that merely repeats a position at non-adjacent corners is
//! kept, and faces that became copies of each other are kept (see
//! [`crate::topology::duplicate_faces`]). In lines, consecutive repeats collapse and lines
//! left with fewer than 2 vertices are removed. Texture coordinates and normals are not
//! welded.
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

use crate::mesh::{to_u32, FaceRange, PolyMesh};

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
}

/// Merges positions within `eps` of each other (see the module docs for the rule and what
/// happens to faces, lines and points).
///
/// # Errors
/// [`WeldError::InvalidDistance`] when `eps` is negative, NaN or infinite.
pub fn weld(mesh: &PolyMesh, eps: f32) -> Result<PolyMesh, WeldError> {
    let rep = weld_positions(&mesh.positions, eps)?;

    // New index of each representative; merged vertices take their representative's.
    let nv = mesh.num_vertices();
    let mut new_index = vec![0u32; nv];
    let mut kept = Vec::new();
    for v in 0..nv {
        if rep[v] as usize == v {
            new_index[v] = to_u32(kept.len());
            kept.push(v);
        } else {
            new_index[v] = new_index[rep[v] as usize];
        }
    }
    let pick = |attr: &[_]| -> Vec<_> {
        if attr.is_empty() {
            Vec::new()
        } else {
            kept.iter().map(|&v| attr[v]).collect()
        }
    };
    let mut out = PolyMesh::new();
    out.positions = kept.iter().map(|&v| mesh.positions[v]).collect();
    out.weights = pick(&mesh.weights);
    out.alphas = pick(&mesh.alphas);
    out.colors = if mesh.colors.is_empty() {
        Vec::new()
    } else {
        kept.iter().map(|&v| mesh.colors[v]).collect()
    };
    out.uvs.clone_from(&mesh.uvs);
    out.normals.clone_from(&mesh.normals);
    out.material_libs.clone_from(&mesh.material_libs);
    out.points = mesh.points.iter().map(|&v| new_index[v as usize]).collect();

    // Faces: collapse runs of corners on one position, drop faces with < 3 corners.
    let has_uv = !mesh.corner_uvs.is_empty();
    let has_n = !mesh.corner_normals.is_empty();
    out.corner_positions.reserve(mesh.num_corners());
    let nf = mesh.num_faces();
    // New index of each old face (the number of faces kept before it).
    let mut faces_before = Vec::with_capacity(nf + 1);
    faces_before.push(0u32);
    for f in 0..nf {
        let begin = out.corner_positions.len();
        for c in mesh.face_corners(f) {
            let p = new_index[mesh.corner_positions[c] as usize];
            if out.corner_positions.len() > begin && out.corner_positions.last() == Some(&p) {
                continue;
            }
            out.corner_positions.push(p);
            if has_uv {
                out.corner_uvs.push(mesh.corner_uvs[c]);
            }
            if has_n {
                out.corner_normals.push(mesh.corner_normals[c]);
            }
        }
        while out.corner_positions.len() > begin + 1
            && out.corner_positions.last() == out.corner_positions.get(begin)
        {
            out.corner_positions.pop();
            if has_uv {
                out.corner_uvs.pop();
            }
            if has_n {
                out.corner_normals.pop();
            }
        }
        if out.corner_positions.len() - begin < 3 {
            out.corner_positions.truncate(begin);
            out.corner_uvs.truncate(if has_uv { begin } else { 0 });
            out.corner_normals.truncate(if has_n { begin } else { 0 });
        } else {
            out.face_starts.push(to_u32(out.corner_positions.len()));
        }
        faces_before.push(to_u32(out.face_starts.len() - 1));
    }
    let remap = |ranges: &[FaceRange]| -> Vec<FaceRange> {
        ranges
            .iter()
            .map(|r| FaceRange {
                name: r.name.clone(),
                start: faces_before[(r.start as usize).min(nf)],
            })
            .collect()
    };
    out.objects = remap(&mesh.objects);
    out.groups = remap(&mesh.groups);
    out.smoothing_groups = remap(&mesh.smoothing_groups);
    out.materials = remap(&mesh.materials);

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
            out.line_starts.push(to_u32(out.line_vertices.len()));
        }
    }
    Ok(out)
}

/// For each position, the index of its representative (itself if it is one) under the rule of
/// the module docs. Representatives satisfy `rep[r] == r`, and `rep[v] <= v`.
///
/// # Errors
/// [`WeldError::InvalidDistance`] when `eps` is negative, NaN or infinite.
pub fn weld_positions(positions: &[Point3], eps: f32) -> Result<Vec<u32>, WeldError> {
    if eps < 0.0 || !eps.is_finite() {
        return Err(WeldError::InvalidDistance { eps });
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
    let mut order: Vec<u32> = (0..to_u32(positions.len()))
        .filter(|&v| positions[v as usize].is_finite())
        .collect();
    // Stable by index within equal keys, so the first of each run is the lowest index.
    order.sort_by_key(|&v| (key(positions[v as usize]), v));
    let mut rep: Vec<u32> = (0..to_u32(positions.len())).collect();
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

/// `eps > 0`: greedy representatives in index order, found through a hash grid of cell size
/// `2 eps` whose cells hold linked lists of representatives.
fn grid_weld(positions: &[Point3], eps: f64) -> Vec<u32> {
    const END: u32 = u32::MAX;
    let cell_size = 2.0 * eps;
    let eps2 = eps * eps;
    #[allow(clippy::cast_possible_truncation)] // Saturating casts; far cells only cost time.
    let cell = |x: f64| (x / cell_size).floor() as i64;
    let mut heads: HashMap<(i64, i64, i64), u32, BuildHasherDefault<CellHasher>> =
        HashMap::with_capacity_and_hasher(positions.len(), BuildHasherDefault::default());
    let mut next_in_cell = vec![END; positions.len()];
    let mut rep: Vec<u32> = (0..to_u32(positions.len())).collect();
    for (v, p) in positions.iter().enumerate() {
        let p = p.as_f64();
        if !p.is_finite() {
            continue;
        }
        // The cells overlapping [p - eps, p + eps] on each axis: lo and lo + 1.
        let lo = [p.x, p.y, p.z].map(|x| cell(x - eps));
        let mut best = END;
        for dz in 0..2 {
            for dy in 0..2 {
                for dx in 0..2 {
                    let key = (
                        lo[0].saturating_add(dx),
                        lo[1].saturating_add(dy),
                        lo[2].saturating_add(dz),
                    );
                    let Some(&head) = heads.get(&key) else {
                        continue;
                    };
                    let mut r = head;
                    while r != END {
                        if r < best && positions[r as usize].as_f64().distance_squared(p) <= eps2 {
                            best = r;
                        }
                        r = next_in_cell[r as usize];
                    }
                }
            }
        }
        if best == END {
            let key = (cell(p.x), cell(p.y), cell(p.z));
            let head = heads.entry(key).or_insert(END);
            next_in_cell[v] = *head;
            *head = to_u32(v);
        } else {
            rep[v] = best;
        }
    }
    rep
}

/// A fast hasher for grid cells (the multiply-rotate mix of rustc's `FxHasher`); cell keys are
/// not attacker-chosen in a way that matters for a one-off weld.
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    #[allow(clippy::cast_sign_loss)]
    fn write_i64(&mut self, i: i64) {
        self.write_u64(i as u64);
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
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
        w.validate().unwrap();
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
        let mut m = PolyMesh::from_polygons(
            positions,
            &[vec![0u32, 1, 2], vec![0, 3, 4], vec![0, 1, 4, 2, 3]],
        )
        .unwrap();
        m.corner_normals = (0..11).collect();
        m.normals = vec![luxel_math::Normal3::ZERO; 11];
        m.groups = vec![
            FaceRange {
                name: "a".into(),
                start: 0,
            },
            FaceRange {
                name: "b".into(),
                start: 2,
            },
        ];
        m.line_starts = vec![0, 2, 5];
        m.line_vertices = vec![0, 3, 1, 4, 2];
        m.points = vec![3, 5];
        m.validate().unwrap();
        let w = weld(&m, 0.0).unwrap();
        w.validate().unwrap();
        assert_eq!(w.num_vertices(), 4);
        // Face 1 collapses to an edge and goes; face 2 loses its doubled corners.
        assert_eq!(w.num_faces(), 2);
        assert_eq!(w.face(0), &[0, 1, 2]);
        assert_eq!(w.face(1), &[0, 1, 2]);
        assert_eq!(&w.corner_normals[3..], &[6, 7, 9]);
        assert_eq!(w.groups[1].start, 1);
        assert_eq!(w.num_lines(), 1);
        assert_eq!(w.line(0), &[1, 2]);
        assert_eq!(w.points, vec![0, 3]);
        assert_eq!(w.positions[3], p(5.0, 5.0, 5.0));
    }
}
