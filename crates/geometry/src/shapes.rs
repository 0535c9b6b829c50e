//! Small meshes with known answers, for examples, tests and scenes.

use crate::mesh::PolyMesh;
use luxel_math::Point3;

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
    let positions = (0..8)
        .map(|i| Point3::new(bit(i, 1), bit(i, 2), bit(i, 4)))
        .collect();
    let faces: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut m = PolyMesh::new();
    m.positions = positions;
    for f in &faces {
        m.push_face(f);
    }
    m
}
