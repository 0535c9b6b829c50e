//! Peak heap while reading an OBJ is at most about twice the finished mesh.
//!
//! A counting global allocator records the high-water mark of live heap bytes during
//! `read_obj`; the input bytes are allocated before the measurement starts (a file is
//! memory-mapped by `read_mesh`, so it is not on the heap in real use either).
#![allow(clippy::print_stderr)] // a test/bench reports its measurements

use luxel_testkit::alloc;

#[global_allocator]
static GLOBAL: luxel_testkit::CountingAllocator = luxel_testkit::CountingAllocator;

fn grid_obj(n: usize) -> Vec<u8> {
    use std::fmt::Write;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            writeln!(
                s,
                "v {:.6} {:.6} 0.5",
                i as f64 / n as f64,
                j as f64 / n as f64
            )
            .unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            writeln!(
                s,
                "f {a} {} {}\nf {a} {} {}",
                a + 1,
                a + n + 2,
                a + n + 2,
                a + n + 1
            )
            .unwrap();
        }
    }
    s.into_bytes()
}

fn mesh_heap_bytes(m: &luxel_geometry::PolyMesh) -> usize {
    m.positions().len() * 12 + m.corner_positions().len() * 4 + m.face_starts().len() * 4
}

#[test]
fn peak_heap_is_at_most_about_twice_the_mesh() {
    // 320k triangles; 1 MiB chunks give several chunks, parsed in parallel.
    let bytes = grid_obj(400);
    for parallel in [false, true] {
        let opts = luxel_io::ObjReadOptions {
            parallel,
            ..Default::default()
        };
        // Warm up rayon's pool so its own allocations are not counted.
        let _ = luxel_io::read_obj_with(b"v 0 0 0\n", &opts);
        let base = alloc::reset_peak();
        let d = luxel_io::read_obj_with(&bytes, &opts).unwrap();
        let peak = alloc::peak_bytes() - base;
        let mesh = mesh_heap_bytes(&d.mesh);
        let ratio = peak as f64 / mesh as f64;
        eprintln!("parallel={parallel}: peak heap {peak} bytes = {ratio:.2} x mesh {mesh} bytes");
        assert!(
            ratio <= 2.2,
            "parallel={parallel}: peak heap {peak} bytes is {ratio:.2} x the mesh's {mesh} bytes"
        );
    }
}
