//! Mesh processing on a generated closed mesh (a torus of quads, or its triangulation):
//! topology analysis, half-edge construction, vertex normals, welding, triangulation and
//! subdivision (Loop and Catmull-Clark, three levels) and simplification.
//!
//! Run: `cargo bench -p luxel-geometry --bench mesh_ops`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use luxel_geometry::simplify::{simplify, SimplifyOptions, SimplifyTarget};
use luxel_geometry::subdivision::{subdivide, Scheme, SubdivisionOptions};
use luxel_geometry::{
    analyze, triangulate, vertex_normals, weld, HalfEdgeMesh, NormalWeighting, PolyMesh,
};
use luxel_math::Point3;
use std::hint::black_box;

/// An `n` x `m` quad torus (closed, genus 1): n*m vertices and faces.
fn torus(n: usize, m: usize) -> PolyMesh {
    let mut positions = Vec::with_capacity(n * m);
    for i in 0..n {
        for j in 0..m {
            let (u, v) = (
                i as f32 / n as f32 * std::f32::consts::TAU,
                j as f32 / m as f32 * std::f32::consts::TAU,
            );
            let r = 1.0 + 0.3 * v.cos();
            positions.push(Point3::new(r * u.cos(), 0.3 * v.sin(), r * u.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % n) * m + (j % m)) as u32;
    let faces: Vec<[u32; 4]> = (0..n)
        .flat_map(|i| (0..m).map(move |j| [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]))
        .collect();
    PolyMesh::from_polygons(positions, &faces).unwrap()
}

fn bench(c: &mut Criterion) {
    let quads = torus(500, 500); // 250k quads
    let tris = triangulate(&quads).unwrap(); // 500k triangles
    let mut g = c.benchmark_group("mesh_ops");
    g.sample_size(10);
    for (name, mesh) in [("torus-250k-quads", &quads), ("torus-500k-tris", &tris)] {
        g.throughput(Throughput::Elements(mesh.num_faces() as u64));
        g.bench_with_input(BenchmarkId::new("analyze", name), mesh, |b, m| {
            b.iter(|| black_box(analyze(m)));
        });
        g.bench_with_input(BenchmarkId::new("halfedge", name), mesh, |b, m| {
            b.iter(|| black_box(HalfEdgeMesh::from_poly(m).unwrap()));
        });
        g.bench_with_input(BenchmarkId::new("normals_angle", name), mesh, |b, m| {
            b.iter(|| black_box(vertex_normals(m, NormalWeighting::Angle)));
        });
        g.bench_with_input(BenchmarkId::new("weld_1e-6", name), mesh, |b, m| {
            b.iter(|| black_box(weld(m, 1e-6).unwrap()));
        });
    }
    g.throughput(Throughput::Elements(quads.num_faces() as u64));
    g.bench_function(BenchmarkId::new("triangulate", "torus-250k-quads"), |b| {
        b.iter(|| black_box(triangulate(&quads).unwrap()));
    });
    g.finish();

    // Subdivision, three levels: Loop on 45k triangles (2.9M out), Catmull-Clark on 22.5k
    // quads (1.4M out); throughput in output faces.
    let small = torus(150, 150);
    let small_tris = triangulate(&small).unwrap();
    let mut g = c.benchmark_group("subdivide");
    g.sample_size(10);
    let options = SubdivisionOptions::default();
    for (name, mesh, scheme) in [
        ("loop3-torus-45k-tris", &small_tris, Scheme::Loop),
        (
            "catmull-clark3-torus-22k-quads",
            &small,
            Scheme::CatmullClark,
        ),
    ] {
        let out = subdivide(mesh, scheme, 3, &options)
            .unwrap()
            .mesh
            .num_faces();
        g.throughput(Throughput::Elements(out as u64));
        g.bench_with_input(BenchmarkId::new("levels3", name), mesh, |b, m| {
            b.iter(|| black_box(subdivide(m, scheme, 3, &options).unwrap()));
        });
    }
    g.finish();

    // Simplification of the 45k-triangle torus to 10 % and 1 % (throughput in input faces).
    let mut g = c.benchmark_group("simplify");
    g.sample_size(10);
    g.throughput(Throughput::Elements(small_tris.num_faces() as u64));
    for ratio in [0.1, 0.01] {
        let options = SimplifyOptions::new(SimplifyTarget::Ratio(ratio));
        g.bench_with_input(
            BenchmarkId::new(format!("ratio{ratio}"), "torus-45k-tris"),
            &small_tris,
            |b, m| {
                b.iter(|| black_box(simplify(m, &options).unwrap()));
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
