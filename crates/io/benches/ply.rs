//! PLY reading and writing of a generated 2,000,000-triangle mesh with normals, in binary
//! little-endian and ASCII.
//!
//! Run: `cargo bench -p luxel-io --bench ply`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use luxel_geometry::TriMesh;
use luxel_io::ply::{read_ply, write_ply, PlyFormat, PlyWriteOptions};
use luxel_math::{Normal3, Point3};
use std::hint::black_box;

fn grid(n: usize) -> luxel_geometry::PolyMesh {
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Point3::new(
                i as f32 / n as f32,
                (i * j) as f32 * 1e-6,
                j as f32 / n as f32,
            ));
        }
    }
    let r = (n + 1) as u32;
    let mut indices = Vec::with_capacity(2 * n * n);
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * r + i;
            indices.push([a, a + 1, a + r + 1]);
            indices.push([a, a + r + 1, a + r]);
        }
    }
    let n = positions.len();
    TriMesh::new(positions, indices)
        .and_then(|t| t.with_normals(vec![Normal3::new(0.0, 1.0, 0.0); n]))
        .unwrap()
        .to_poly()
}

fn bench(c: &mut Criterion) {
    let mesh = grid(1000);
    let mut g = c.benchmark_group("ply");
    g.sample_size(10);
    for (name, format) in [
        ("binary", PlyFormat::BinaryLittleEndian),
        ("ascii", PlyFormat::Ascii),
    ] {
        let opts = PlyWriteOptions {
            format,
            ..Default::default()
        };
        let mut bytes = Vec::new();
        write_ply(&mesh, &mut bytes, &opts).unwrap();
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_with_input(BenchmarkId::new("read", name), &bytes, |b, bytes| {
            b.iter(|| black_box(read_ply(black_box(bytes)).unwrap()));
        });
        g.bench_with_input(BenchmarkId::new("write", name), &mesh, |b, m| {
            b.iter(|| {
                let mut out = Vec::with_capacity(bytes.len());
                write_ply(m, &mut out, &opts).unwrap();
                black_box(out)
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
