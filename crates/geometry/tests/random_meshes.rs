//! Property tests over random meshes: the algorithms never panic, keep the mesh valid, and
//! the half-edge builder agrees with the topology queries about which meshes are manifold.

use luxel_geometry::halfedge::HalfEdgeMesh;
use luxel_geometry::normals::{vertex_normals, NormalWeighting};
use luxel_geometry::topology::{analyze, duplicate_faces};
use luxel_geometry::triangulate::triangulate;
use luxel_geometry::weld::weld;
use luxel_geometry::{PolyMesh, PolyMeshParts, TriMesh};
use luxel_math::Point3;
use luxel_testkit::{check_half_edge_mesh, reference};
use proptest::prelude::*;

/// A torus of `n × m` quads with the faces where `keep` is false removed, the others split
/// into triangles where `split` is true. Removing faces makes holes, pinched boundaries
/// (bowtie vertices) and separate pieces, while the rest stays consistently oriented.
fn holey_torus(n: u32, m: u32, keep: &[bool], split: &[bool]) -> PolyMesh {
    let mut p = Vec::new();
    for i in 0..n {
        for j in 0..m {
            #[allow(clippy::cast_precision_loss)]
            let (u, v) = (
                i as f32 / n as f32 * core::f32::consts::TAU,
                j as f32 / m as f32 * core::f32::consts::TAU,
            );
            let r = 2.0 + 0.5 * v.cos();
            p.push(Point3::new(r * u.cos(), r * u.sin(), 0.5 * v.sin()));
        }
    }
    let idx = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut mesh = PolyMeshParts {
        positions: p,
        ..PolyMeshParts::default()
    };
    for i in 0..n {
        for j in 0..m {
            let f = (i * m + j) as usize;
            if !keep[f] {
                continue;
            }
            let q = [idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)];
            if split[f] {
                mesh.push_face(&[q[0], q[1], q[2]]);
                mesh.push_face(&[q[0], q[2], q[3]]);
            } else {
                mesh.push_face(&q);
            }
        }
    }
    PolyMesh::from_parts(mesh).unwrap()
}

fn check_everything_runs(m: &PolyMesh) {
    let r = analyze(m);
    assert_eq!(r.num_faces, m.num_faces());
    reference::check_report(m, &r).unwrap();
    let t = triangulate(m).unwrap();
    assert_eq!(t.num_faces(), m.num_corners() - 2 * m.num_faces());
    let tri = TriMesh::from_poly(m).unwrap();
    assert_eq!(tri.num_triangles(), t.num_faces());
    for eps in [0.0, 0.3, 10.0] {
        let w = weld(m, eps).unwrap();
        assert!(w.num_vertices() <= m.num_vertices());
    }
    for w in [NormalWeighting::Area, NormalWeighting::Angle] {
        let n = vertex_normals(m, w);
        assert!(n.iter().all(|n| n.is_finite()));
    }
    let dups = duplicate_faces(m);
    assert!(dups.windows(2).all(|w| w[0] < w[1]));
    match HalfEdgeMesh::from_poly(m) {
        Ok(h) => {
            assert!(r.is_manifold && r.is_oriented, "{r:?}");
            check_half_edge_mesh(&h, m).unwrap();
            let t = reference::topology(m);
            assert_eq!(h.euler_characteristic(), t.euler_characteristic);
            assert_eq!(Some(h.boundary_loops().len()), t.boundary_loops);
            assert_eq!(h.boundary_loops(), r.boundary_loops);
        }
        Err(e) => {
            // Refused only for a reason the topology queries also see.
            let repeated = m
                .faces()
                .any(|f| f.iter().enumerate().any(|(i, v)| f[i + 1..].contains(v)));
            assert!(
                !r.is_manifold || !r.is_oriented || repeated,
                "refused a manifold mesh: {e}"
            );
        }
    }
}

proptest! {
    #[test]
    fn holey_tori(
        keep in proptest::collection::vec(proptest::bool::weighted(0.7), 30),
        split in proptest::collection::vec(any::<bool>(), 30),
    ) {
        let m = holey_torus(6, 5, &keep, &split);
        let r = analyze(&m);
        // Oriented and edge-manifold by construction.
        prop_assert!(r.is_oriented && r.non_manifold_edges.is_empty());
        // Every boundary edge is in exactly one loop.
        let total: usize = r.boundary_loops.iter().map(Vec::len).sum();
        prop_assert_eq!(total, r.boundary_edges.len());
        let built = HalfEdgeMesh::from_poly(&m).is_ok();
        prop_assert_eq!(built, r.non_manifold_vertices.is_empty());
        if built {
            // The genus of the brute-force reference (components by breadth-first search,
            // loops by following boundary edges); a torus with holes has genus 0 or 1.
            let expected = reference::topology(&m).genus;
            prop_assert!(expected.is_some());
            prop_assert_eq!(r.genus, expected);
        }
        check_everything_runs(&m);
    }

    #[test]
    fn random_polygon_soups(
        coords in proptest::collection::vec((0u8..3, 0u8..3, 0u8..2), 3..10),
        faces in proptest::collection::vec(proptest::collection::vec(0usize..10, 3..7), 1..10),
    ) {
        let positions: Vec<Point3> = coords
            .iter()
            .map(|&(x, y, z)| Point3::new(f32::from(x), f32::from(y), f32::from(z)))
            .collect();
        let n = positions.len();
        let faces: Vec<Vec<u32>> = faces
            .iter()
            .map(|f| f.iter().map(|&i| u32::try_from(i % n).unwrap()).collect())
            .collect();
        let m = PolyMesh::from_polygons(positions, &faces).unwrap();
        check_everything_runs(&m);
    }
}
