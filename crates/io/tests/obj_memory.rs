//! Peak heap while reading an OBJ is at most about twice the finished mesh.
//!
//! A counting global allocator records the high-water mark of live heap bytes during
//! `read_obj`; the input bytes are allocated before the measurement starts (a file is
//! memory-mapped by `read_mesh`, so it is not on the heap in real use either).
#![allow(clippy::print_stderr)] // a test/bench reports its measurements

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator and only adds bookkeeping.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                let now = LIVE.fetch_add(new_size - layout.size(), Ordering::Relaxed) + new_size
                    - layout.size();
                // A moving realloc briefly holds both blocks.
                PEAK.fetch_max(now + layout.size().min(new_size), Ordering::Relaxed);
            } else {
                LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    m.positions.capacity() * 12 + m.corner_positions.capacity() * 4 + m.face_starts.capacity() * 4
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
        let base = LIVE.load(Ordering::SeqCst);
        PEAK.store(base, Ordering::SeqCst);
        let d = luxel_io::read_obj_with(&bytes, &opts).unwrap();
        let peak = PEAK.load(Ordering::SeqCst) - base;
        let mesh = mesh_heap_bytes(&d.mesh);
        let ratio = peak as f64 / mesh as f64;
        eprintln!("parallel={parallel}: peak heap {peak} bytes = {ratio:.2} x mesh {mesh} bytes");
        assert!(
            ratio <= 2.2,
            "parallel={parallel}: peak heap {peak} bytes is {ratio:.2} x the mesh's {mesh} bytes"
        );
    }
}
