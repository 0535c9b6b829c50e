//! Vertex normals from face geometry: each vertex gets the normalised, weighted sum of the
//! normals of the faces around it.
//!
//! - [`NormalWeighting::Area`]: each face adds its vector area (Newell's method, see
//!   [`crate::measure`]), that is its unit normal times its area. Cheap, and large faces
//!   dominate.
//! - [`NormalWeighting::Angle`]: each face adds its unit normal times the interior angle of the
//!   face at the vertex: G. Thürrner and C. A. Wüthrich, "Computing Vertex Normals from
//!   Polygonal Facets", Journal of Graphics Tools 3(1), 1998. The result does not change when a
//!   face is split into more triangles, so it depends on the shape, not on the tessellation.
//!   Reflex corners of concave polygons count with their interior angle (more than π).
//!
//! Sums are formed in `f64`. A vertex that no face uses, or whose weighted normals cancel or
//! have zero weight, gets the zero normal `(0, 0, 0)` (never NaN); callers that need a unit
//! vector must check for it.
//!
//! # Example
//! ```
//! use luxel_geometry::normals::{vertex_normals, NormalWeighting};
//! use luxel_geometry::PolyMesh;
//! use luxel_math::{Normal3, Point3};
//!
//! let p = vec![Point3::ZERO, Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
//! let tri = PolyMesh::from_polygons(p, &[[0u32, 1, 2]]).unwrap();
//! let n = vertex_normals(&tri, NormalWeighting::Angle);
//! assert_eq!(n, vec![Normal3::new(0.0, 0.0, 1.0); 3]);
//! ```

use luxel_math::{Normal3, Point3d, Vector3d};

use crate::measure::face_vector_area;
use crate::mesh::{PolyMesh, TriMesh};

/// How face normals are weighted when summed at a vertex.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NormalWeighting {
    /// By face area.
    Area,
    /// By the face's interior angle at the vertex (Thürrner and Wüthrich 1998); the default.
    #[default]
    Angle,
}

/// One unit normal per position of `mesh` (`(0, 0, 0)` where none is defined, see the module
/// docs). Faces wind counter-clockwise around their normal. Linear time.
#[must_use]
pub fn vertex_normals(mesh: &PolyMesh, weighting: NormalWeighting) -> Vec<Normal3> {
    let mut sums = vec![Vector3d::ZERO; mesh.num_vertices()];
    let p = |i: u32| mesh.positions()[i as usize].as_f64();
    for f in 0..mesh.num_faces() {
        let face = mesh.face(f);
        let area = face_vector_area(mesh, f);
        match weighting {
            NormalWeighting::Area => {
                for &v in face {
                    sums[v as usize] += area;
                }
            }
            NormalWeighting::Angle => {
                let Some(n) = area.try_normalize() else {
                    continue;
                };
                let k = face.len();
                for i in 0..k {
                    let (a, b, c) = (face[(i + k - 1) % k], face[i], face[(i + 1) % k]);
                    sums[b as usize] += n * interior_angle(p(a), p(b), p(c), n);
                }
            }
        }
    }
    sums.into_iter().map(unit_or_zero).collect()
}

/// One unit normal per vertex of a triangle mesh, whose triangles wind counter-clockwise
/// around their normal. Linear time.
#[must_use]
pub fn triangle_vertex_normals(mesh: &TriMesh, weighting: NormalWeighting) -> Vec<Normal3> {
    let positions = mesh.positions();
    let mut sums = vec![Vector3d::ZERO; positions.len()];
    for t in mesh.indices() {
        let [a, b, c] = t.map(|i| positions[i as usize].as_f64());
        let twice_area = (b - a).cross(c - a);
        match weighting {
            NormalWeighting::Area => {
                for &v in t {
                    sums[v as usize] += twice_area;
                }
            }
            NormalWeighting::Angle => {
                let Some(n) = twice_area.try_normalize() else {
                    continue;
                };
                sums[t[0] as usize] += n * interior_angle(c, a, b, n);
                sums[t[1] as usize] += n * interior_angle(a, b, c, n);
                sums[t[2] as usize] += n * interior_angle(b, c, a, n);
            }
        }
    }
    sums.into_iter().map(unit_or_zero).collect()
}

/// The interior angle at `b` of a polygon going `a → b → c` counter-clockwise around the unit
/// normal `n`, in `[0, 2π)`: more than π at a reflex corner. Zero when an edge has zero length.
fn interior_angle(a: Point3d, b: Point3d, c: Point3d, n: Vector3d) -> f64 {
    let (to_next, to_prev) = (c - b, a - b);
    let sin = to_next.cross(to_prev).dot(n);
    let cos = to_next.dot(to_prev);
    let angle = sin.atan2(cos);
    if angle < 0.0 {
        angle + core::f64::consts::TAU
    } else {
        angle
    }
}

fn unit_or_zero(v: Vector3d) -> Normal3 {
    v.try_normalize()
        .map_or(Normal3::ZERO, |u| Normal3::from(u.as_f32()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point3;

    fn assert_cube_corners(m: &PolyMesh, normals: &[Normal3]) {
        let s = 1.0 / 3f32.sqrt();
        for (p, n) in m.positions().iter().zip(normals) {
            let expected = Normal3::new(
                if p.x > 0.5 { s } else { -s },
                if p.y > 0.5 { s } else { -s },
                if p.z > 0.5 { s } else { -s },
            );
            assert!((*n - expected).length() < 1e-6, "{p:?}: {n:?}");
        }
    }

    #[test]
    fn cube_corners_point_along_diagonals() {
        let m = crate::shapes::unit_cube();
        for w in [NormalWeighting::Area, NormalWeighting::Angle] {
            assert_cube_corners(&m, &vertex_normals(&m, w));
        }
        // Split into triangles, only angle weighting stays symmetric.
        let tri: Vec<[u32; 3]> = m
            .faces()
            .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])
            .collect();
        let t = TriMesh::new(m.positions().to_vec(), tri).unwrap();
        let n = triangle_vertex_normals(&t, NormalWeighting::Angle);
        assert_cube_corners(&m, &n);
        let area = triangle_vertex_normals(&t, NormalWeighting::Area);
        assert!(area.iter().all(|n| (n.length() - 1.0).abs() < 1e-6));
        assert!(area.iter().zip(&n).any(|(a, b)| (*a - *b).length() > 1e-3));
    }

    #[test]
    fn flat_grid_points_up_and_isolated_vertex_is_zero() {
        let mut p = Vec::new();
        for j in 0..4u8 {
            for i in 0..4u8 {
                p.push(Point3::new(f32::from(i), f32::from(j) * 0.5, 2.0));
            }
        }
        p.push(Point3::new(9.0, 9.0, 9.0));
        let mut faces = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                let a = j * 4 + i;
                faces.push(vec![a, a + 1, a + 5]);
                faces.push(vec![a, a + 5, a + 4]);
            }
        }
        let m = PolyMesh::from_polygons(p, &faces).unwrap();
        for w in [NormalWeighting::Area, NormalWeighting::Angle] {
            let n = vertex_normals(&m, w);
            assert!(n[..16].iter().all(|&n| n == Normal3::new(0.0, 0.0, 1.0)));
            assert_eq!(n[16], Normal3::ZERO);
        }
    }

    #[test]
    fn reflex_corner_gets_its_interior_angle() {
        let n = Vector3d::Z;
        let (a, b, c) = (
            Point3d::new(0.0, 1.0, 0.0),
            Point3d::ZERO,
            Point3d::new(1.0, 0.0, 0.0),
        );
        let right = core::f64::consts::FRAC_PI_2;
        assert!((interior_angle(a, b, c, n) - right).abs() < 1e-12);
        assert!((interior_angle(c, b, a, n) - 3.0 * right).abs() < 1e-12);
        assert_eq!(interior_angle(b, b, c, n), 0.0);
    }
}
