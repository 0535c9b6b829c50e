//! Measures of a [`PolyMesh`]: face vector areas and normals, surface area, signed volume and
//! bounding box. Computed in `f64` from the `f32` positions.
//!
//! The *vector area* of a polygon is half the sum of the cross products of consecutive
//! corners, Newell's method (M. E. Newell, as described by Sutherland, Sproull and Schumacker,
//! "A Characterization of Ten Hidden-Surface Algorithms", ACM Computing Surveys 1974; see also
//! F. Tampieri, "Newell's Method for Computing the Plane Equation of a Polygon", Graphics
//! Gems III, 1992). It is evaluated relative to the first corner,
//! `½ Σ (pᵢ − p₀) × (pᵢ₊₁ − p₀)`, which is the same sum with less cancellation. Its direction
//! is the polygon's normal (by the right-hand rule over the corner order) and its length is
//! the polygon's area, exactly for any planar polygon, convex or not. For a non-planar
//! polygon its length is the area of the polygon's projection onto the plane that maximises
//! that area, which is no more than the area of any surface spanning the polygon.
//!
//! Surface area sums the faces' vector-area lengths. Signed volume uses the divergence
//! theorem: each face is fanned from its first corner, and each fan triangle `(a, b, c)` adds
//! the signed volume `a · (b × c) / 6` of the tetrahedron it forms with a reference point.
//!
//! Sums over faces run in parallel (rayon) over fixed chunks of faces and are combined in
//! order, so the result does not depend on the number of threads.
//!
//! # Example
//! ```
//! use luxel_geometry::{measure, PolyMesh};
//! use luxel_math::Point3;
//!
//! // The corner tetrahedron of the unit cube, faces wound outward.
//! let p = vec![
//!     Point3::ZERO,
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(0.0, 1.0, 0.0),
//!     Point3::new(0.0, 0.0, 1.0),
//! ];
//! let tet = PolyMesh::from_polygons(p, &[[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap();
//! assert!((measure::signed_volume(&tet) - 1.0 / 6.0).abs() < 1e-12);
//! assert_eq!(measure::bounding_box(&tet), Some((Point3::ZERO, Point3::new(1.0, 1.0, 1.0))));
//! ```

use luxel_math::{Normal3, Point3, Point3d, Vector3d};
use rayon::iter::{IntoParallelIterator, ParallelIterator};

use crate::mesh::{idx, PolyMesh};

/// The vector area of face `f` (Newell's method): its direction is the face normal, its
/// length the face area. Zero for a degenerate face. Panics if `f >= mesh.num_faces()`.
#[must_use]
pub fn face_vector_area(mesh: &PolyMesh, f: usize) -> Vector3d {
    let face = mesh.face(f);
    let p0 = mesh.positions()[face[0] as usize].as_f64();
    let mut sum = Vector3d::ZERO;
    let mut prev = mesh.positions()[face[1] as usize].as_f64() - p0;
    for &i in &face[2..] {
        let cur = mesh.positions()[i as usize].as_f64() - p0;
        sum += prev.cross(cur);
        prev = cur;
    }
    sum * 0.5
}

/// The vector area (Newell's method) of a polygon given by its corners in order; zero for
/// fewer than three corners.
#[must_use]
pub fn polygon_vector_area(points: &[luxel_math::Point3d]) -> Vector3d {
    let Some((&p0, rest)) = points.split_first() else {
        return Vector3d::ZERO;
    };
    let mut sum = Vector3d::ZERO;
    for w in rest.windows(2) {
        sum += (w[0] - p0).cross(w[1] - p0);
    }
    sum * 0.5
}

/// The area of face `f`: the length of its vector area. Panics if `f >= mesh.num_faces()`.
#[must_use]
pub fn face_area(mesh: &PolyMesh, f: usize) -> f64 {
    face_vector_area(mesh, f).length()
}

/// The area of every face, in face order.
#[must_use]
pub fn face_areas(mesh: &PolyMesh) -> Vec<f64> {
    (0..mesh.num_faces()).map(|f| face_area(mesh, f)).collect()
}

/// The unit normal of every face (its normalised vector area), in face order; `(0, 0, 0)`
/// for a face of zero area.
#[must_use]
pub fn face_normals(mesh: &PolyMesh) -> Vec<Normal3> {
    (0..mesh.num_faces())
        .map(|f| {
            face_vector_area(mesh, f)
                .try_normalize()
                .map_or(Normal3::ZERO, |n| Normal3::from(n.as_f32()))
        })
        .collect()
}

/// Total surface area: the sum of the face areas (see the module docs for non-planar faces).
#[must_use]
pub fn surface_area(mesh: &PolyMesh) -> f64 {
    let parts = chunked(mesh.num_faces(), |faces| {
        let mut area = 0.0;
        for f in faces {
            area += face_area(mesh, f);
        }
        area
    });
    parts.iter().fold(0.0, |s, a| s + a)
}

/// Signed enclosed volume by the divergence theorem: positive when the faces of a closed mesh
/// wind counter-clockwise seen from outside (outward normals), negative for an inside-out
/// mesh.
///
/// For a closed mesh the value does not depend on the reference point of the tetrahedra; it
/// is taken at the centre of the bounding box to limit cancellation. For an open mesh the
/// value is that of the cone from this centre over the surface, which has no meaning beyond
/// that. Non-planar polygons are fanned from their first corner.
#[must_use]
pub fn signed_volume(mesh: &PolyMesh) -> f64 {
    let centre = volume_centre(bounding_box(mesh));
    let parts = chunked(mesh.num_faces(), |faces| {
        let mut six_v = 0.0;
        for f in faces {
            six_v += face_six_volume(mesh, f, centre);
        }
        six_v
    });
    parts.iter().fold(0.0, |s, v| s + v) / 6.0
}

/// The reference point of [`signed_volume`]: the centre of the bounding box.
pub(crate) fn volume_centre(bounds: Option<(Point3, Point3)>) -> Point3d {
    bounds.map_or(Point3d::ZERO, |(lo, hi)| lo.as_f64().midpoint(hi.as_f64()))
}

/// Six times the signed volume of the cone from `centre` over face `f`, fanned from its first
/// corner.
pub(crate) fn face_six_volume(mesh: &PolyMesh, f: usize, centre: Point3d) -> f64 {
    let face = mesh.face(f);
    let p = |i: u32| mesh.positions()[i as usize].as_f64() - centre;
    let a = p(face[0]);
    let mut b = p(face[1]);
    let mut six_v = 0.0;
    for &i in &face[2..] {
        let c = p(i);
        six_v += a.dot(b.cross(c));
        b = c;
    }
    six_v
}

/// Faces per parallel work item. Sums are formed per chunk in face order, then over the
/// chunks in order, so results do not depend on the number of threads.
pub(crate) const CHUNK: usize = 4096;

/// `work` applied to consecutive ranges of [`CHUNK`] faces in parallel, results in order.
pub(crate) fn chunked<T: Send>(
    num_faces: usize,
    work: impl Fn(core::ops::Range<usize>) -> T + Sync,
) -> Vec<T> {
    (0..num_faces.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| work(c * CHUNK..((c + 1) * CHUNK).min(num_faces)))
        .collect()
}

/// What [`summarize`] finds in one pass over the faces.
pub(crate) struct Summary {
    /// Sum of the face areas.
    pub(crate) area: f64,
    /// Signed volume (see [`signed_volume`]).
    pub(crate) signed_volume: f64,
    /// Faces that repeat a vertex or are flat within the tolerance, ascending.
    pub(crate) degenerate_faces: Vec<u32>,
    /// Faces that repeat a vertex, ascending.
    pub(crate) repeated_vertex_faces: Vec<u32>,
    /// The bounding box of all positions ([`bounding_box`]).
    pub(crate) bounds: Option<(Point3, Point3)>,
}

/// Area, signed volume and degenerate faces in one parallel pass, summed as
/// [`surface_area`] and [`signed_volume`] sum them (same chunks, same order). A face is
/// degenerate when it repeats a vertex or when twice its area is at most `tolerance` times
/// its longest edge squared.
pub(crate) fn summarize(mesh: &PolyMesh, tolerance: f64) -> Summary {
    let bounds = bounding_box(mesh);
    let centre = volume_centre(bounds);
    let parts = chunked(mesh.num_faces(), |faces| {
        let (mut area, mut six_v) = (0.0, 0.0);
        let (mut degenerate, mut repeated) = (Vec::new(), Vec::new());
        let mut scratch = Vec::new();
        for f in faces {
            let a = face_area(mesh, f);
            area += a;
            six_v += face_six_volume(mesh, f, centre);
            let face = mesh.face(f);
            if crate::connectivity::has_repeated_vertex(face, &mut scratch).is_some() {
                repeated.push(idx(f));
                degenerate.push(idx(f));
            } else if is_flat(mesh, face, 2.0 * a, tolerance) {
                degenerate.push(idx(f));
            }
        }
        (area, six_v, degenerate, repeated)
    });
    let area = parts.iter().fold(0.0, |s, p| s + p.0);
    let signed_volume = parts.iter().fold(0.0, |s, p| s + p.1) / 6.0;
    let (mut degenerate_faces, mut repeated_vertex_faces) = (Vec::new(), Vec::new());
    for (_, _, d, r) in parts {
        degenerate_faces.extend(d);
        repeated_vertex_faces.extend(r);
    }
    Summary {
        area,
        signed_volume,
        degenerate_faces,
        repeated_vertex_faces,
        bounds,
    }
}

/// Whether a face of area `twice_area / 2` is flat: twice its area is at most `tolerance`
/// times its longest edge squared (its height relative to its longest edge is below
/// `tolerance`).
fn is_flat(mesh: &PolyMesh, face: &[u32], twice_area: f64, tolerance: f64) -> bool {
    let p = mesh.positions();
    let mut longest2 = 0.0f64;
    let mut prev = p[face[face.len() - 1] as usize].as_f64();
    for &v in face {
        let q = p[v as usize].as_f64();
        longest2 = longest2.max((q - prev).length_squared());
        prev = q;
    }
    twice_area <= tolerance * longest2
}

/// The bounding box `(min, max)` of all positions (referenced or not), or `None` when the mesh
/// has none.
#[must_use]
pub fn bounding_box(mesh: &PolyMesh) -> Option<(Point3, Point3)> {
    points_bounding_box(mesh.positions())
}

/// The bounding box `(min, max)` of a set of points, or `None` when it is empty.
#[must_use]
pub fn points_bounding_box(points: &[Point3]) -> Option<(Point3, Point3)> {
    let (&first, rest) = points.split_first()?;
    Some(
        rest.iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(inside_out: bool) -> PolyMesh {
        let mut m = crate::shapes::unit_cube();
        if inside_out {
            m.reverse_faces();
        }
        m
    }

    #[test]
    fn unit_cube_area_volume_and_normals() {
        let m = cube(false);
        assert!((surface_area(&m) - 6.0).abs() < 1e-12);
        assert!((signed_volume(&m) - 1.0).abs() < 1e-12);
        assert!((signed_volume(&cube(true)) + 1.0).abs() < 1e-12);
        assert_eq!(face_normals(&m)[0], Normal3::new(0.0, 0.0, -1.0));
        assert_eq!(face_normals(&m)[5], Normal3::new(1.0, 0.0, 0.0));
        assert_eq!(
            bounding_box(&m),
            Some((Point3::ZERO, Point3::new(1.0, 1.0, 1.0)))
        );
    }

    #[test]
    fn volume_does_not_depend_on_translation() {
        let mut m = cube(false);
        m.map_positions(|p| Point3::new(p.x * 2.0 + 1000.0, p.y * 3.0 - 500.0, p.z + 7.0))
            .unwrap();
        assert!((signed_volume(&m) - 6.0).abs() < 1e-9);
        assert!((surface_area(&m) - 2.0 * (6.0 + 2.0 + 3.0)).abs() < 1e-9);
    }

    #[test]
    fn tetrahedron_volume_is_a_sixth() {
        let p = vec![
            Point3::ZERO,
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ];
        let m =
            PolyMesh::from_polygons(p, &[[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap();
        assert!((signed_volume(&m) - 1.0 / 6.0).abs() < 1e-12);
        let area = 1.5 + 3f64.sqrt() / 2.0;
        assert!((surface_area(&m) - area).abs() < 1e-7);
    }

    #[test]
    fn concave_polygon_area_is_exact() {
        // An L-shape of area 3, counter-clockwise in the xy plane.
        let l = crate::shapes::l_polygon();
        assert_eq!(polygon_vector_area(&l), Vector3d::new(0.0, 0.0, 3.0));
        assert_eq!(polygon_vector_area(&l[..2]), Vector3d::ZERO);
    }

    #[test]
    fn degenerate_face_normal_is_zero() {
        let p = vec![
            Point3::ZERO,
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
        ];
        let m = PolyMesh::from_polygons(p, &[[0u32, 1, 2]]).unwrap();
        assert_eq!(face_normals(&m), vec![Normal3::ZERO]);
        assert_eq!(face_areas(&m), vec![0.0]);
    }

    #[test]
    fn empty_mesh_has_no_box() {
        assert_eq!(bounding_box(&PolyMesh::new()), None);
        assert_eq!(signed_volume(&PolyMesh::new()), 0.0);
    }
}
