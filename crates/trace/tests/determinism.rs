//! The same seed gives the same image, bit for bit, on any number of threads; another seed
//! gives another image.

use luxel_scene::builtin::cornell_box;
use luxel_trace::{render, RenderOptions};

fn render_on(threads: usize, seed: u64) -> Vec<luxel_math::Rgb> {
    let scene = cornell_box().with_spp(2).expect("valid spp");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a pool");
    let (image, stats) = pool
        .install(|| {
            render(
                &scene,
                &RenderOptions {
                    seed,
                    ..Default::default()
                },
                &|_, _| {},
            )
        })
        .expect("renders");
    assert_eq!(stats.non_finite, 0);
    assert_eq!(stats.samples, 256 * 256 * 2);
    image.pixels
}

#[test]
fn one_thread_and_three_threads_give_the_same_bits() {
    let a = render_on(1, 5);
    let b = render_on(3, 5);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
    let c = render_on(2, 6);
    assert_ne!(a, c, "another seed, another image");
}

#[test]
fn progress_reports_every_tile_once() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let scene = cornell_box().with_spp(1).expect("valid spp");
    let calls = AtomicU64::new(0);
    let max = AtomicU64::new(0);
    render(&scene, &RenderOptions::default(), &|done, total| {
        calls.fetch_add(1, Ordering::Relaxed);
        max.fetch_max(done, Ordering::Relaxed);
        assert_eq!(total, 256);
    })
    .expect("renders");
    assert_eq!(calls.load(Ordering::Relaxed), 256);
    assert_eq!(max.load(Ordering::Relaxed), 256);
}
