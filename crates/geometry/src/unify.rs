//! [`unify_corner_attributes`]: gives every corner one index for its position, texture
//! coordinate and normal, splitting vertices along uv and normal seams, as PLY files and GPU
//! vertex buffers need.

use std::collections::HashMap;

use luxel_math::{Normal3, Point2};

use crate::mesh::{to_u32, PolyMesh, NO_INDEX};

/// How one corner attribute (uvs or normals) of a mesh is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// The mesh has no values for it: nothing to keep.
    Absent,
    /// One value per position and no corner indices: the value of corner `c` is
    /// `values[corner_positions[c]]`.
    PerVertex,
    /// Corner indices select the value.
    PerCorner,
}

fn mode(corners: &[u32], values: usize, positions: usize) -> Mode {
    if values == 0 {
        Mode::Absent
    } else if !corners.is_empty() {
        Mode::PerCorner
    } else if values == positions {
        Mode::PerVertex
    } else {
        Mode::Absent
    }
}

/// True when `mesh` already has the form [`unify_corner_attributes`] returns: for uvs and for
/// normals, either the values and the corner indices are both empty, or there is one value
/// per position and the corner indices equal `corner_positions`.
///
/// This is `O(corners)` and allocates nothing; writers use it to skip the copy.
#[must_use]
pub fn corner_attributes_are_unified(mesh: &PolyMesh) -> bool {
    let np = mesh.positions.len();
    let unified = |corners: &[u32], values: usize| {
        (values == 0 && corners.is_empty())
            || (values == np && corners == mesh.corner_positions.as_slice())
    };
    unified(&mesh.corner_uvs, mesh.uvs.len()) && unified(&mesh.corner_normals, mesh.normals.len())
}

/// Returns a copy of `mesh` in which every corner's uv index and normal index equal its
/// position index, so that uvs and normals are per vertex (`uvs` and `normals` are empty or
/// have one entry per position, and `corner_uvs`/`corner_normals` are empty or equal to
/// `corner_positions`).
///
/// Each distinct (position, uv index, normal index) triple used by a corner becomes one
/// vertex. The first triple met for a position (in corner order) keeps that position's index,
/// so a mesh without seams keeps its vertex order; every further triple becomes a new vertex
/// appended after the original positions, in the order the corners first use it. The result
/// is deterministic, and applying the function twice gives the same mesh as applying it once.
///
/// * Weights, colours and alphas are copied to each vertex from its position (they are
///   dropped if their length is neither 0 nor the number of positions).
/// * A corner whose uv index is [`NO_INDEX`] in a mesh that has uvs is a distinct triple and
///   gets the uv `(0, 0)`; a corner without a normal gets the zero normal `(0, 0, 0)`, which
///   callers can treat as "no normal" and recompute.
/// * An attribute with one value per position and no corner indices is taken as per-vertex;
///   one with values but neither corner indices nor one value per position is dropped, as
///   are uv and normal values that no corner references (there is no vertex to carry them).
/// * Positions that no face uses keep their index and data (their uv is `(0, 0)` and their
///   normal zero unless the attribute was per-vertex), so lines and points, which reference
///   positions, stay valid and are copied unchanged.
/// * Faces keep their order and sizes; object, group, smoothing-group and material ranges
///   and material libraries are copied.
///
/// If `mesh` is already unified (see [`corner_attributes_are_unified`]), this is a clone.
///
/// # Panics
/// If a corner's position index is out of range (call [`PolyMesh::validate`] first on
/// untrusted meshes). Out-of-range uv or normal indices get the default values above.
#[must_use]
pub fn unify_corner_attributes(mesh: &PolyMesh) -> PolyMesh {
    if corner_attributes_are_unified(mesh) {
        return mesh.clone();
    }
    let np = mesh.positions.len();
    let nc = mesh.corner_positions.len();
    let uv_mode = mode(&mesh.corner_uvs, mesh.uvs.len(), np);
    let normal_mode = mode(&mesh.corner_normals, mesh.normals.len(), np);
    // The attribute index that corner `c` selects, NO_INDEX for none.
    let index_of = |mode: Mode, corners: &[u32], c: usize| match mode {
        Mode::Absent => NO_INDEX,
        Mode::PerVertex => mesh.corner_positions[c],
        Mode::PerCorner => corners.get(c).copied().unwrap_or(NO_INDEX),
    };
    let identity = |mode: Mode| -> Vec<u32> {
        if mode == Mode::PerVertex {
            (0..to_u32(np)).collect()
        } else {
            vec![NO_INDEX; np]
        }
    };

    // Output vertex v is position source[v] with uv index uv_of[v] and normal index
    // normal_of[v]. The first np vertices are the original positions.
    let mut source: Vec<u32> = (0..to_u32(np)).collect();
    let mut uv_of = identity(uv_mode);
    let mut normal_of = identity(normal_mode);
    let mut claimed = vec![false; np];
    let mut splits: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut corners = Vec::with_capacity(nc);
    for c in 0..nc {
        let p = mesh.corner_positions[c];
        let pi = p as usize;
        let t = index_of(uv_mode, &mesh.corner_uvs, c);
        let n = index_of(normal_mode, &mesh.corner_normals, c);
        let v = if !claimed[pi] {
            claimed[pi] = true;
            uv_of[pi] = t;
            normal_of[pi] = n;
            p
        } else if uv_of[pi] == t && normal_of[pi] == n {
            p
        } else {
            *splits.entry((p, t, n)).or_insert_with(|| {
                let v = to_u32(source.len());
                source.push(p);
                uv_of.push(t);
                normal_of.push(n);
                v
            })
        };
        corners.push(v);
    }

    let per_vertex = |len: usize| len == np;
    let mut out = mesh.clone();
    out.positions = source.iter().map(|&p| mesh.positions[p as usize]).collect();
    out.weights = if per_vertex(mesh.weights.len()) {
        source.iter().map(|&p| mesh.weights[p as usize]).collect()
    } else {
        Vec::new()
    };
    out.colors = if per_vertex(mesh.colors.len()) {
        source.iter().map(|&p| mesh.colors[p as usize]).collect()
    } else {
        Vec::new()
    };
    out.alphas = if per_vertex(mesh.alphas.len()) {
        source.iter().map(|&p| mesh.alphas[p as usize]).collect()
    } else {
        Vec::new()
    };
    if uv_mode == Mode::Absent {
        out.uvs = Vec::new();
        out.corner_uvs = Vec::new();
    } else {
        out.uvs = uv_of
            .iter()
            .map(|&t| {
                mesh.uvs
                    .get(t as usize)
                    .copied()
                    .unwrap_or(Point2::new(0.0, 0.0))
            })
            .collect();
        out.corner_uvs.clone_from(&corners);
    }
    if normal_mode == Mode::Absent {
        out.normals = Vec::new();
        out.corner_normals = Vec::new();
    } else {
        out.normals = normal_of
            .iter()
            .map(|&n| {
                mesh.normals
                    .get(n as usize)
                    .copied()
                    .unwrap_or(Normal3::ZERO)
            })
            .collect();
        out.corner_normals.clone_from(&corners);
    }
    out.corner_positions = corners;
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point3;

    /// Two quads side by side on a 3x2 grid of positions, sharing the edge 1-4, each with its
    /// own four uvs (a uv seam along the shared edge) and one shared normal.
    fn seamed_quads() -> PolyMesh {
        let mut m = PolyMesh::new();
        for y in 0..2 {
            for x in 0..3 {
                m.positions.push(Point3::new(x as f32, y as f32, 0.0));
            }
        }
        m.push_face(&[0, 1, 4, 3]);
        m.push_face(&[1, 2, 5, 4]);
        m.uvs = (0..8).map(|i| Point2::new(i as f32 / 8.0, 0.5)).collect();
        m.corner_uvs = (0..8).collect();
        m.normals = vec![Normal3::new(0.0, 0.0, 1.0)];
        m.corner_normals = vec![0; 8];
        m.validate().unwrap();
        m
    }

    /// Per corner: the position, uv and normal it ends up with.
    fn corner_values(m: &PolyMesh) -> Vec<(Point3, Option<Point2>, Option<Normal3>)> {
        (0..m.num_corners())
            .map(|c| {
                let uv = m.corner_uvs.get(c).map(|&t| m.uvs[t as usize]);
                let n = m.corner_normals.get(c).map(|&n| m.normals[n as usize]);
                (m.positions[m.corner_positions[c] as usize], uv, n)
            })
            .collect()
    }

    #[test]
    fn uv_seam_splits_shared_positions() {
        let m = seamed_quads();
        let u = unify_corner_attributes(&m);
        u.validate().unwrap();
        // Positions 1 and 4 are used with two uvs each: 6 + 2 vertices.
        assert_eq!(u.num_vertices(), 8);
        assert_eq!(u.face(0), &[0, 1, 4, 3]);
        assert_eq!(u.face(1), &[6, 2, 5, 7]);
        assert_eq!(u.positions[6], m.positions[1]);
        assert_eq!(u.positions[7], m.positions[4]);
        assert_eq!(u.corner_uvs, u.corner_positions);
        assert_eq!(u.corner_normals, u.corner_positions);
        assert_eq!(u.uvs.len(), 8);
        assert_eq!(u.normals.len(), 8);
        assert!(corner_attributes_are_unified(&u));
    }

    #[test]
    fn corner_geometry_is_unchanged() {
        let mut m = seamed_quads();
        m.colors = (0..6)
            .map(|i| luxel_math::Rgb::splat(i as f32 / 5.0))
            .collect();
        let u = unify_corner_attributes(&m);
        assert_eq!(corner_values(&u), corner_values(&m));
        assert_eq!(u.face_starts, m.face_starts);
        for c in 0..m.num_corners() {
            let (a, b) = (m.corner_positions[c], u.corner_positions[c]);
            assert_eq!(u.colors[b as usize], m.colors[a as usize]);
        }
    }

    #[test]
    fn unify_is_idempotent_and_cheap_on_unified_meshes() {
        let u = unify_corner_attributes(&seamed_quads());
        assert_eq!(unify_corner_attributes(&u), u);
        let plain = PolyMesh::from_polygons(vec![Point3::ZERO; 3], &[[0u32, 1, 2]]).unwrap();
        assert!(corner_attributes_are_unified(&plain));
        assert_eq!(unify_corner_attributes(&plain), plain);
    }

    #[test]
    fn missing_uvs_get_origin_and_split() {
        let mut m = PolyMesh::from_polygons(
            vec![
                Point3::ZERO,
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
            &[[0u32, 1, 2], [0, 2, 1]],
        )
        .unwrap();
        m.uvs = vec![Point2::new(0.25, 0.75)];
        m.corner_uvs = vec![0, 0, 0, NO_INDEX, 0, 0];
        let u = unify_corner_attributes(&m);
        assert_eq!(u.num_vertices(), 4);
        assert_eq!(u.face(1), &[3, 2, 1]);
        assert_eq!(u.uvs[3], Point2::new(0.0, 0.0));
        assert_eq!(u.uvs[0], Point2::new(0.25, 0.75));
        assert!(u.normals.is_empty() && u.corner_normals.is_empty());
    }

    #[test]
    fn unreferenced_positions_lines_and_ranges_are_kept() {
        let mut m = seamed_quads();
        m.positions.push(Point3::new(9.0, 9.0, 9.0));
        m.line_vertices = vec![6, 0];
        m.line_starts = vec![0, 2];
        m.points = vec![6];
        m.groups.push(crate::FaceRange {
            name: "g".into(),
            start: 1,
        });
        m.material_libs.push("a.mtl".into());
        m.validate().unwrap();
        let u = unify_corner_attributes(&m);
        u.validate().unwrap();
        assert_eq!(u.positions[6], Point3::new(9.0, 9.0, 9.0));
        assert_eq!(u.uvs[6], Point2::new(0.0, 0.0));
        assert_eq!(u.num_vertices(), 9);
        assert_eq!(u.line_vertices, m.line_vertices);
        assert_eq!(u.points, m.points);
        assert_eq!(u.groups, m.groups);
        assert_eq!(u.material_libs, m.material_libs);
    }

    #[test]
    fn per_vertex_values_without_corner_indices_are_kept() {
        let mut m = PolyMesh::from_polygons(vec![Point3::ZERO; 3], &[[0u32, 1, 2]]).unwrap();
        m.normals = vec![Normal3::new(0.0, 1.0, 0.0); 3];
        // uvs that no corner references and that are not one per position are dropped.
        m.uvs = vec![Point2::new(0.5, 0.5)];
        let u = unify_corner_attributes(&m);
        assert_eq!(u.normals, m.normals);
        assert_eq!(u.corner_normals, vec![0, 1, 2]);
        assert!(u.uvs.is_empty() && u.corner_uvs.is_empty());
        assert_eq!(u.num_vertices(), 3);
    }
}
