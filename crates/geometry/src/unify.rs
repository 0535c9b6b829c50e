//! [`unify_corner_attributes`]: gives every corner one index for its position, texture
//! coordinate and normal, splitting vertices along uv and normal seams, as PLY files and GPU
//! vertex buffers need.

use std::collections::HashMap;

use luxel_math::{Normal3, Point2};

use crate::mesh::{
    checked_u32, idx, Attribute, EdgeSharpness, MeshError, PolyMesh, PolyMeshParts,
    VertexSharpness, NO_INDEX,
};

/// True when `mesh` already has the form [`unify_corner_attributes`] returns: its uvs and its
/// normals are each [`Attribute::None`] or [`Attribute::PerVertex`].
#[must_use]
pub fn corner_attributes_are_unified(mesh: &PolyMesh) -> bool {
    let unified = |per_corner: bool| !per_corner;
    unified(matches!(mesh.uvs(), Attribute::PerCorner { .. }))
        && unified(matches!(mesh.normals(), Attribute::PerCorner { .. }))
}

/// Returns a copy of `mesh` whose uvs and normals are per vertex ([`Attribute::PerVertex`])
/// or absent, so that every corner's uv and normal is found through its position index.
///
/// Each distinct (position, uv index, normal index) triple used by a corner becomes one
/// vertex. The first triple met for a position (in corner order) keeps that position's index,
/// so a mesh without seams keeps its vertex order; every further triple becomes a new vertex
/// appended after the original positions, in the order the corners first use it. The result
/// is deterministic, and applying the function twice gives the same mesh as applying it once.
///
/// * Weights, colours and alphas are copied to each vertex from its position.
/// * A corner whose uv index is [`NO_INDEX`] is a distinct triple and gets the uv `(0, 0)`; a
///   corner without a normal gets the zero normal `(0, 0, 0)`, which callers can treat as "no
///   normal" and recompute.
/// * Per-corner uv and normal values that no corner selects are dropped (there is no vertex to
///   carry them).
/// * Positions that no face uses keep their index and data (their uv is `(0, 0)` and their
///   normal zero unless the attribute was per vertex), so lines and points, which reference
///   positions, stay valid and are copied unchanged.
/// * Faces keep their order and sizes; object, group, smoothing-group and material ranges
///   and material libraries are copied.
/// * Crease tags hold on every face edge between copies of their two positions, corner tags
///   on every copy of their vertex.
///
/// If `mesh` is already unified (see [`corner_attributes_are_unified`]), this is a clone.
/// Takes expected linear time (the seam table is a hash map with std's randomly keyed hasher).
///
/// # Errors
/// [`MeshError::TooLarge`] when splitting would make more than
/// [`MAX_ELEMENTS`](crate::MAX_ELEMENTS) vertices.
pub fn unify_corner_attributes(mesh: &PolyMesh) -> Result<PolyMesh, MeshError> {
    if corner_attributes_are_unified(mesh) {
        return Ok(mesh.clone());
    }
    let np = mesh.num_vertices();
    let nc = mesh.num_corners();
    let cp = mesh.corner_positions();
    // The attribute index that corner `c` selects, NO_INDEX for none.
    let uv_index = |c: usize| mesh.corner_uv_index(c).unwrap_or(NO_INDEX);
    let normal_index = |c: usize| mesh.corner_normal_index(c).unwrap_or(NO_INDEX);
    let identity = |a: bool| -> Vec<u32> {
        if a {
            (0..idx(np)).collect()
        } else {
            vec![NO_INDEX; np]
        }
    };

    // Output vertex v is position source[v] with uv index uv_of[v] and normal index
    // normal_of[v]. The first np vertices are the original positions.
    let mut source: Vec<u32> = identity(true);
    let mut uv_of = identity(matches!(mesh.uvs(), Attribute::PerVertex(_)));
    let mut normal_of = identity(matches!(mesh.normals(), Attribute::PerVertex(_)));
    let mut claimed = vec![false; np];
    let mut splits: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut corners = Vec::with_capacity(nc);
    for (c, &p) in cp.iter().enumerate() {
        let pi = p as usize;
        let (t, n) = (uv_index(c), normal_index(c));
        let v = if !claimed[pi] {
            claimed[pi] = true;
            uv_of[pi] = t;
            normal_of[pi] = n;
            p
        } else if uv_of[pi] == t && normal_of[pi] == n {
            p
        } else if let Some(&v) = splits.get(&(p, t, n)) {
            v
        } else {
            let v = checked_u32(source.len(), "vertices after splitting seams")?;
            splits.insert((p, t, n), v);
            source.push(p);
            uv_of.push(t);
            normal_of.push(n);
            v
        };
        corners.push(v);
    }

    let (edge_sharpness, vertex_sharpness) = split_sharpness(mesh, &source, &corners);
    fn gather<T: Copy>(source: &[u32], values: &[T]) -> Vec<T> {
        source.iter().map(|&p| values[p as usize]).collect()
    }
    let parts = PolyMeshParts {
        edge_sharpness,
        vertex_sharpness,
        positions: gather(&source, mesh.positions()),
        weights: mesh.weights().map(|w| gather(&source, w)),
        colors: mesh.colors().map(|c| gather(&source, c)),
        alphas: mesh.alphas().map(|a| gather(&source, a)),
        uvs: per_vertex(mesh.uvs(), &uv_of, Point2::new(0.0, 0.0)),
        normals: per_vertex(mesh.normals(), &normal_of, Normal3::ZERO),
        corner_positions: corners,
        ..mesh.clone().into_parts()
    };
    Ok(PolyMesh::from_parts_unchecked(parts))
}

/// The sharpness tags of `mesh` for the split vertices: each face edge between copies of a
/// creased edge's two positions keeps its sharpness, and every copy of a corner vertex keeps
/// the corner's.
fn split_sharpness(
    mesh: &PolyMesh,
    source: &[u32],
    corners: &[u32],
) -> (Vec<EdgeSharpness>, Vec<VertexSharpness>) {
    if mesh.edge_sharpness().is_empty() && mesh.vertex_sharpness().is_empty() {
        return (Vec::new(), Vec::new());
    }
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let creased: HashMap<(u32, u32), f32> = mesh
        .edge_sharpness()
        .iter()
        .map(|e| (key(e.vertices[0], e.vertices[1]), e.sharpness))
        .collect();
    let mut edges = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for f in 0..mesh.num_faces() {
        let r = mesh.face_corners(f);
        let n = r.len();
        for k in 0..n {
            let (a, b) = (corners[r.start + k], corners[r.start + (k + 1) % n]);
            let (sa, sb) = (source[a as usize], source[b as usize]);
            if let Some(&sharpness) = creased.get(&key(sa, sb)) {
                if seen.insert(key(a, b)) {
                    edges.push(EdgeSharpness {
                        vertices: [a, b],
                        sharpness,
                    });
                }
            }
        }
    }
    let corner_of: HashMap<u32, f32> = mesh
        .vertex_sharpness()
        .iter()
        .map(|c| (c.vertex, c.sharpness))
        .collect();
    let vertices = (0..source.len())
        .filter_map(|v| {
            corner_of.get(&source[v]).map(|&sharpness| VertexSharpness {
                vertex: idx(v),
                sharpness,
            })
        })
        .collect();
    (edges, vertices)
}

/// The per-vertex values of an attribute: `values[index_of[v]]`, or `default` where a vertex
/// has none.
fn per_vertex<T: Copy>(a: &Attribute<T>, index_of: &[u32], default: T) -> Attribute<T> {
    if a.is_none() {
        return Attribute::None;
    }
    let values = a.values();
    Attribute::PerVertex(
        index_of
            .iter()
            .map(|&i| values.get(i as usize).copied().unwrap_or(default))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point3;

    /// Two quads side by side on a 3x2 grid of positions, sharing the edge 1-4, each with its
    /// own four uvs (a uv seam along the shared edge) and one shared normal.
    fn seamed_parts() -> PolyMeshParts {
        let mut p = PolyMeshParts::default();
        for y in 0..2 {
            for x in 0..3 {
                p.positions.push(Point3::new(x as f32, y as f32, 0.0));
            }
        }
        p.push_face(&[0, 1, 4, 3]);
        p.push_face(&[1, 2, 5, 4]);
        p.uvs = Attribute::PerCorner {
            values: (0..8).map(|i| Point2::new(i as f32 / 8.0, 0.5)).collect(),
            indices: (0..8).collect(),
        };
        p.normals = Attribute::PerCorner {
            values: vec![Normal3::new(0.0, 0.0, 1.0)],
            indices: vec![0; 8],
        };
        p
    }

    fn seamed_quads() -> PolyMesh {
        PolyMesh::from_parts(seamed_parts()).unwrap()
    }

    /// Per corner: the position, uv and normal it ends up with.
    fn corner_values(m: &PolyMesh) -> Vec<(Point3, Option<Point2>, Option<Normal3>)> {
        (0..m.num_corners())
            .map(|c| {
                let p = m.positions()[m.corner_positions()[c] as usize];
                (p, m.corner_uv(c), m.corner_normal(c))
            })
            .collect()
    }

    #[test]
    fn uv_seam_splits_shared_positions() {
        let m = seamed_quads();
        let u = unify_corner_attributes(&m).unwrap();
        // Positions 1 and 4 are used with two uvs each: 6 + 2 vertices.
        assert_eq!(u.num_vertices(), 8);
        assert_eq!(u.face(0), &[0, 1, 4, 3]);
        assert_eq!(u.face(1), &[6, 2, 5, 7]);
        assert_eq!(u.positions()[6], m.positions()[1]);
        assert_eq!(u.positions()[7], m.positions()[4]);
        assert!(matches!(u.uvs(), Attribute::PerVertex(v) if v.len() == 8));
        assert!(matches!(u.normals(), Attribute::PerVertex(v) if v.len() == 8));
        assert!(corner_attributes_are_unified(&u));
    }

    #[test]
    fn corner_geometry_is_unchanged() {
        let mut p = seamed_parts();
        p.colors = Some(
            (0..6)
                .map(|i| luxel_math::Rgb::splat(i as f32 / 5.0))
                .collect(),
        );
        let m = PolyMesh::from_parts(p).unwrap();
        let u = unify_corner_attributes(&m).unwrap();
        assert_eq!(corner_values(&u), corner_values(&m));
        assert_eq!(u.face_starts(), m.face_starts());
        for c in 0..m.num_corners() {
            let (a, b) = (m.corner_positions()[c], u.corner_positions()[c]);
            assert_eq!(
                u.colors().unwrap()[b as usize],
                m.colors().unwrap()[a as usize]
            );
        }
    }

    #[test]
    fn unify_is_idempotent_and_cheap_on_unified_meshes() {
        let u = unify_corner_attributes(&seamed_quads()).unwrap();
        assert_eq!(unify_corner_attributes(&u).unwrap(), u);
        let plain = PolyMesh::from_polygons(vec![Point3::ZERO; 3], &[[0u32, 1, 2]]).unwrap();
        assert!(corner_attributes_are_unified(&plain));
        assert_eq!(unify_corner_attributes(&plain).unwrap(), plain);
    }

    #[test]
    fn missing_uvs_get_origin_and_split() {
        let mut p = PolyMeshParts {
            positions: vec![
                Point3::ZERO,
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
            ..PolyMeshParts::default()
        };
        p.push_face(&[0, 1, 2]);
        p.push_face(&[0, 2, 1]);
        p.uvs = Attribute::PerCorner {
            values: vec![Point2::new(0.25, 0.75)],
            indices: vec![0, 0, 0, NO_INDEX, 0, 0],
        };
        let u = unify_corner_attributes(&PolyMesh::from_parts(p).unwrap()).unwrap();
        assert_eq!(u.num_vertices(), 4);
        assert_eq!(u.face(1), &[3, 2, 1]);
        assert_eq!(u.uvs().values()[3], Point2::new(0.0, 0.0));
        assert_eq!(u.uvs().values()[0], Point2::new(0.25, 0.75));
        assert!(u.normals().is_none());
    }

    #[test]
    fn unreferenced_positions_lines_and_ranges_are_kept() {
        let mut p = seamed_parts();
        p.positions.push(Point3::new(9.0, 9.0, 9.0));
        p.push_line(&[6, 0]);
        p.points = vec![6];
        p.groups.push(crate::FaceRange {
            name: "g".into(),
            start: 1,
        });
        p.material_libs.push("a.mtl".into());
        let m = PolyMesh::from_parts(p).unwrap();
        let u = unify_corner_attributes(&m).unwrap();
        assert_eq!(u.positions()[6], Point3::new(9.0, 9.0, 9.0));
        assert_eq!(u.uvs().values()[6], Point2::new(0.0, 0.0));
        assert_eq!(u.num_vertices(), 9);
        assert_eq!(u.line_vertices(), m.line_vertices());
        assert_eq!(u.points(), m.points());
        assert_eq!(u.groups(), m.groups());
        assert_eq!(u.material_libs(), m.material_libs());
    }

    #[test]
    fn per_vertex_values_are_kept_and_unused_corner_values_dropped() {
        let mut p = PolyMeshParts {
            positions: vec![Point3::ZERO; 3],
            ..PolyMeshParts::default()
        };
        p.push_face(&[0, 1, 2]);
        p.normals = Attribute::PerVertex(vec![Normal3::new(0.0, 1.0, 0.0); 3]);
        // A uv that no corner selects has no vertex to go to.
        p.uvs = Attribute::PerCorner {
            values: vec![Point2::new(0.5, 0.5)],
            indices: vec![NO_INDEX; 3],
        };
        let m = PolyMesh::from_parts(p).unwrap();
        let u = unify_corner_attributes(&m).unwrap();
        assert_eq!(u.normals(), m.normals());
        assert_eq!(
            u.uvs(),
            &Attribute::PerVertex(vec![Point2::new(0.0, 0.0); 3])
        );
        assert_eq!(u.num_vertices(), 3);
    }
}
