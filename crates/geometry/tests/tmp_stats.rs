#![allow(clippy::print_stderr, missing_docs)]
use std::time::{Duration, Instant};
include!("corpus_loader_tmp.rs");
use luxel_geometry::topology as t;
fn best<T>(f: impl Fn() -> T) -> Duration {
    (0..15)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(f());
            t0.elapsed()
        })
        .min()
        .unwrap()
}
#[test]
fn stats() {
    for f in ["ogre.obj"] {
        let m = load(f);
        let a = best(|| t::analyze(&m));
        for _ in 0..30 {
            std::hint::black_box(t::analyze(&m));
        }
        let e = best(|| t::edge_count(&m));
        let nmv = best(|| t::non_manifold_vertices(&m));
        let bl = best(|| t::boundary_loops(&m));
        let c = best(|| t::num_components(&m));
        let d = best(|| t::degenerate_faces(&m));
        let du = best(|| t::duplicate_faces(&m));
        let ar = best(|| luxel_geometry::measure::surface_area(&m));
        let tri = best(|| luxel_geometry::triangulate::triangulate(&m));
        let w = best(|| luxel_geometry::weld::weld(&m, 1e-4));
        let h = best(|| luxel_geometry::halfedge::HalfEdgeMesh::from_poly(&m));
        let n = best(|| {
            luxel_geometry::normals::vertex_normals(
                &m,
                luxel_geometry::normals::NormalWeighting::Angle,
            )
        });
        eprintln!("{f}: analyze {a:?} edges {e:?} nmv {nmv:?} loops {bl:?} comps {c:?} degen {d:?} dup {du:?} area {ar:?} | tri {tri:?} weld {w:?} he {h:?} normals {n:?}");
    }
}
