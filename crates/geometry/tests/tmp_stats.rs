#![allow(clippy::print_stderr, missing_docs)]
use std::time::Instant;
include!("corpus_loader_tmp.rs");
use luxel_geometry::topology as t;
#[test]
fn stats() {
    for f in ["stanford-bunny.obj", "ogre.obj", "stanford-bunny.obj"] {
        let m = load(f);
        for _ in 0..2 {
        let t0 = Instant::now();
        let _ = t::analyze(&m);
        let a = t0.elapsed();
        let t0 = Instant::now(); let _ = t::edge_count(&m); let e = t0.elapsed();
        let t0 = Instant::now(); let _ = t::non_manifold_vertices(&m); let nmv = t0.elapsed();
        let t0 = Instant::now(); let _ = t::boundary_loops(&m); let bl = t0.elapsed();
        let t0 = Instant::now(); let _ = t::num_components(&m); let c = t0.elapsed();
        let t0 = Instant::now(); let _ = t::degenerate_faces(&m); let d = t0.elapsed();
        let t0 = Instant::now(); let _ = t::duplicate_faces(&m); let du = t0.elapsed();
        let t0 = Instant::now(); let _ = luxel_geometry::measure::surface_area(&m); let ar = t0.elapsed();
        let t0 = Instant::now(); let _ = t::unreferenced_vertices(&m); let u = t0.elapsed();
        eprintln!("{f}: analyze {a:?} edges {e:?} nmv {nmv:?} loops {bl:?} comps {c:?} degen {d:?} dup {du:?} area {ar:?} unref {u:?}");
        }
    }
}
