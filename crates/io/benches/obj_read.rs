//! OBJ reading: luxel against the tobj crate, on the Stanford bunny (from ../shared/data, if
//! present) and on a generated OBJ of 2,000,000 triangles. Both parsers read from the same
//! in-memory bytes; throughput is reported in bytes (MB/s); triangles per second follow from
//! the time and the triangle count printed below.
//!
//! Run: `cargo bench -p luxel-io --bench obj_read`
#![allow(clippy::print_stderr)] // a test/bench reports its measurements

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::fmt::Write as _;
use std::hint::black_box;
use std::io::BufReader;

/// A (n+1) x (n+1) grid bent into a wavy sheet: 2 n^2 triangles, coordinates written with six
/// decimals as most exporters do.
fn generated_obj(n: usize) -> String {
    let mut s = String::with_capacity(n * n * 70);
    s.push_str("# generated: wavy grid\no sheet\n");
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                i as f64 / n as f64 * 2.0 - 1.0,
                j as f64 / n as f64 * 2.0 - 1.0,
            );
            let y = 0.1 * (7.0 * x).sin() * (5.0 * z).cos();
            writeln!(s, "v {x:.6} {y:.6} {z:.6}").unwrap();
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i + 1;
            let (b, c, d) = (a + 1, a + row + 1, a + row);
            writeln!(s, "f {a} {b} {c}\nf {a} {c} {d}").unwrap();
        }
    }
    s
}

fn tobj_read(bytes: &[u8]) -> usize {
    let mut r = BufReader::new(bytes);
    let (models, _) = tobj::load_obj_buf(&mut r, &tobj::LoadOptions::default(), |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .unwrap();
    models.iter().map(|m| m.mesh.indices.len()).sum()
}

fn luxel_read(bytes: &[u8]) -> usize {
    luxel_io::read_obj(bytes).unwrap().mesh.num_corners()
}

fn bench(c: &mut Criterion) {
    let mut inputs: Vec<(String, Vec<u8>)> = Vec::new();
    if let Some(p) = luxel_testkit::shared_data("meshes/stanford-bunny.obj") {
        inputs.push(("bunny".into(), std::fs::read(p).unwrap()));
    }
    inputs.push(("grid-2M".into(), generated_obj(1000).into_bytes()));
    let mut group = c.benchmark_group("obj_read");
    group.sample_size(10);
    for (name, bytes) in &inputs {
        let tris = luxel_read(bytes) / 3;
        assert_eq!(
            tobj_read(bytes),
            luxel_read(bytes),
            "both read the same corners"
        );
        eprintln!("{name}: {} bytes, {tris} triangles", bytes.len());
        group.throughput(Throughput::Bytes(bytes.len() as u64));
        group.bench_with_input(BenchmarkId::new("luxel", name), bytes, |b, bytes| {
            b.iter(|| black_box(luxel_read(black_box(bytes))));
        });
        group.bench_with_input(
            BenchmarkId::new("luxel-1thread", name),
            bytes,
            |b, bytes| {
                let opts = luxel_io::ObjReadOptions {
                    parallel: false,
                    ..Default::default()
                };
                b.iter(|| {
                    black_box(
                        luxel_io::read_obj_with(black_box(bytes), &opts)
                            .unwrap()
                            .mesh
                            .num_corners(),
                    )
                });
            },
        );
        group.bench_with_input(BenchmarkId::new("tobj", name), bytes, |b, bytes| {
            b.iter(|| black_box(tobj_read(black_box(bytes))));
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
