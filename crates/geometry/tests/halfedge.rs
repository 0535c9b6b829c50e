//! The half-edge structure on small meshes with known one-rings and boundaries, its
//! invariants checked by the shared checker of `luxel-testkit`.

use luxel_geometry::halfedge::HalfEdgeMesh;
use luxel_geometry::{topology, PolyMesh, TriMesh};
use luxel_math::Point3;
use luxel_testkit::check_half_edge_mesh;

fn grid(n: u32) -> PolyMesh {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            #[allow(clippy::cast_precision_loss)]
            p.push(Point3::new(i as f32, j as f32, 0.0));
        }
    }
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            faces.push([a, a + 1, a + n + 2, a + n + 1]);
        }
    }
    PolyMesh::from_polygons(p, &faces).unwrap()
}

#[test]
fn grid_invariants_one_ring_and_boundary() {
    let poly = grid(3);
    let m = HalfEdgeMesh::from_poly(&poly).unwrap();
    check_half_edge_mesh(&m, &m.to_poly()).unwrap();
    assert_eq!(m.num_faces(), 9);
    assert_eq!(m.num_edges(), 24);
    assert_eq!(m.euler_characteristic(), 1);
    assert_eq!(m.to_poly(), poly);
    // Interior vertex 5 = (1, 1): neighbours counter-clockwise.
    let ring: Vec<u32> = m.vertex_neighbors(5).collect();
    assert_eq!(ring.len(), 4);
    let angle = |v: u32| {
        let d = m.positions()[v as usize] - m.positions()[5];
        f64::from(d.y).atan2(f64::from(d.x))
    };
    let start = ring.iter().position(|&v| v == 6).unwrap();
    let rotated: Vec<u32> = ring[start..]
        .iter()
        .chain(&ring[..start])
        .copied()
        .collect();
    assert_eq!(rotated, vec![6, 9, 4, 1]);
    assert!(angle(9) > angle(6));
    assert!(!m.is_boundary_vertex(5));
    // Boundary vertex 1 = (1, 0): from one boundary neighbour to the other.
    assert!(m.is_boundary_vertex(1));
    assert_eq!(m.vertex_neighbors(1).collect::<Vec<_>>(), vec![2, 5, 0]);
    assert_eq!(m.valence(1), 3);
    assert_eq!(m.vertex_faces(1).collect::<Vec<_>>(), vec![1, 0]);
    // Corner vertex 0.
    assert_eq!(m.vertex_neighbors(0).collect::<Vec<_>>(), vec![1, 4]);
    let loops = m.boundary_loops();
    assert_eq!(loops, vec![vec![0, 1, 2, 3, 7, 11, 15, 14, 13, 12, 8, 4]]);
    assert_eq!(loops, topology::boundary_loops(&poly));
    assert_eq!(m.face_vertices(4).collect::<Vec<_>>(), vec![5, 6, 10, 9]);
    assert_eq!(m.face_size(4), 4);
}

#[test]
fn tetrahedron_from_tri() {
    let t = TriMesh::new(
        vec![
            Point3::ZERO,
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let m = HalfEdgeMesh::from_tri(&t).unwrap();
    check_half_edge_mesh(&m, &m.to_poly()).unwrap();
    assert_eq!(m.num_half_edges(), 12);
    assert_eq!(m.euler_characteristic(), 2);
    assert!(m.boundary_loops().is_empty());
    assert_eq!(m.valence(0), 3);
    assert_eq!(m.to_poly(), t.to_poly());
}

#[test]
fn isolated_vertex_has_no_half_edge() {
    let p = vec![Point3::ZERO; 4];
    let m = HalfEdgeMesh::from_poly(&PolyMesh::from_polygons(p, &[[0u32, 1, 2]]).unwrap()).unwrap();
    check_half_edge_mesh(&m, &m.to_poly()).unwrap();
    assert_eq!(m.vertex_half_edge(3), None);
    assert_eq!(m.vertex_neighbors(3).count(), 0);
    assert_eq!(m.euler_characteristic(), 1);
    assert_eq!(m.boundary_loops(), vec![vec![0, 1, 2]]);
}

/// The checker itself fails on a mesh that breaks an invariant: a half-edge mesh of one face
/// checked against a source whose face is read in another order.
#[test]
fn checker_rejects_a_face_that_differs_from_its_source() {
    let p = vec![
        Point3::ZERO,
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
    ];
    let m = HalfEdgeMesh::from_poly(&PolyMesh::from_polygons(p.clone(), &[[0u32, 1, 2]]).unwrap())
        .unwrap();
    let other = PolyMesh::from_polygons(p, &[[0u32, 2, 1]]).unwrap();
    let e = check_half_edge_mesh(&m, &other).unwrap_err();
    assert!(e.starts_with("face 0: vertices [0, 1, 2]"), "{e}");
}
