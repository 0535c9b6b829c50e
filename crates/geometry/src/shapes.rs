//! Small meshes and polygons with known answers, for examples, tests and scenes.

use crate::mesh::{PolyMesh, PolyMeshParts};
use luxel_math::{Point3, Point3d};

/// The unit cube `[0, 1]^3` as six outward-facing quads.
///
/// Vertex `i` is at `(i & 1, (i >> 1) & 1, (i >> 2) & 1)`, so the faces are, in order:
/// z = 0, z = 1, y = 0, y = 1, x = 0, x = 1. Area 6, volume 1, χ = 2.
///
/// # Example
/// ```
/// let cube = luxel_geometry::shapes::unit_cube();
/// assert_eq!((cube.num_vertices(), cube.num_faces()), (8, 6));
/// assert!((luxel_geometry::measure::signed_volume(&cube) - 1.0).abs() < 1e-12);
/// ```
#[must_use]
pub fn unit_cube() -> PolyMesh {
    let bit = |i: u32, b: u32| f32::from(u8::from(i & b != 0));
    let mut parts = PolyMeshParts {
        positions: (0..8)
            .map(|i| Point3::new(bit(i, 1), bit(i, 2), bit(i, 4)))
            .collect(),
        ..PolyMeshParts::default()
    };
    for f in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        parts.push_face(&f);
    }
    PolyMesh::from_parts_unchecked(parts)
}

/// An L-shaped hexagon in the plane z = 0, counter-clockwise seen from +z: corners
/// `(0,0) (2,0) (2,1) (1,1) (1,2) (0,2)`. Its area is 3 (a 2 × 2 square less a unit square)
/// and corner 3, at `(1, 1)`, is its only reflex corner, so an ear clipper must not cut it
/// off.
///
/// # Example
/// ```
/// let l = luxel_geometry::shapes::l_polygon();
/// let area = luxel_geometry::measure::polygon_vector_area(&l);
/// assert_eq!(area.z, 3.0);
/// ```
#[must_use]
pub fn l_polygon() -> [Point3d; 6] {
    [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ]
    .map(|[x, y]| Point3d::new(x, y, 0.0))
}
