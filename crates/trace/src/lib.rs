//! luxel's path tracer.
//!
//! [`render`] turns a [`luxel_scene::Scene`] into an image: the scene's shapes become
//! world-space triangles in luxel's 8-wide BVH, the image is cut into 16 x 16 tiles rendered
//! in parallel (rayon), and each sample of each pixel draws its random numbers from its own
//! counter-based stream (`Rng::for_sample(seed, pixel, sample)`), so that the image is the
//! same bit for bit whatever the number of threads or the order of the tiles.
//!
//! The integrator is the path tracer of Mitsuba 3's `path` (see [`path`]): emitter sampling
//! at every vertex and one BSDF-sampled continuation, combined by multiple importance
//! sampling with the power heuristic, and Russian roulette from `rr_depth` on.

pub mod aov;
mod error;
mod geometry;
pub mod path;

pub use error::TraceError;
pub use geometry::RenderGeometry;

use luxel_math::{Rgb, Rng};
use luxel_scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// The side of a square render tile in pixels.
pub const TILE: u32 = 16;

/// A rendered image: linear RGB, row by row from the top-left corner.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels.
    pub pixels: Vec<Rgb>,
}

/// What a render did besides the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Samples traced.
    pub samples: u64,
    /// Samples whose value was not finite (NaN or infinite) and were left out of their pixel,
    /// which then averages the others. A correct integrator never makes one; tests check
    /// that this stays 0.
    pub non_finite: u64,
}

/// How to render.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// Seed of the random streams.
    pub seed: u64,
    /// What each sample computes.
    pub mode: Mode,
}

/// What each sample computes: the path-traced radiance, or one of the debug images of
/// [`aov`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// The path tracer (the scene's `[integrator]`).
    #[default]
    Path,
    /// The front-facing unit geometric normal at the first hit, raw (`-1` to `1` per
    /// component); black where the ray meets nothing.
    Normals,
    /// The first hit's material albedo (diffuse and mirror reflectance; 1 for glass).
    Albedo,
    /// The distance to the first hit, in every channel; 0 where the ray meets nothing.
    Depth,
    /// Ambient occlusion at the first hit: the fraction of cosine-weighted directions above
    /// the surface that meet nothing (pbrt's `ambientocclusion`, unbounded distance).
    Ao,
}

/// The pixels `x0..x1` by `y0..y1` of tile `tile` (row-major, `tiles_x` tiles per row) of a
/// `w` x `h` film.
fn tile_rect(tile: usize, tiles_x: u32, w: u32, h: u32) -> (u32, u32, u32, u32) {
    let tiles_x = tiles_x as usize;
    let (x0, y0) = (
        (tile % tiles_x) as u32 * TILE,
        (tile / tiles_x) as u32 * TILE,
    );
    (x0, y0, (x0 + TILE).min(w), (y0 + TILE).min(h))
}

/// Renders `scene` with the scene's own sample count; `progress` is called after each tile
/// with the numbers of tiles done and in all (from worker threads, in any order).
///
/// # Errors
/// [`TraceError`] when the scene's geometry cannot be built (more triangles than the
/// accelerator indexes).
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Image, RenderStats), TraceError> {
    let geometry = RenderGeometry::new(scene);
    let tracer = geometry.tracer()?;
    let film = scene.film();
    let (w, h) = (film.width, film.height);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let total = u64::from(tiles_x) * u64::from(tiles_y);
    let done = AtomicU64::new(0);
    let spp = scene.spp();
    let tiles: Vec<(Vec<Rgb>, RenderStats)> = (0..total as usize)
        .into_par_iter()
        .with_max_len(1)
        .map(|tile| {
            let (x0, y0, x1, y1) = tile_rect(tile, tiles_x, w, h);
            let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            let mut stats = RenderStats::default();
            for y in y0..y1 {
                for x in x0..x1 {
                    let pixel = u64::from(y) * u64::from(w) + u64::from(x);
                    let mut sum = [0.0f64; 3];
                    let mut n = 0u64;
                    for s in 0..spp {
                        let mut rng = Rng::for_sample(options.seed, pixel, u64::from(s));
                        let fx = x as f32 + rng.uniform_f32();
                        let fy = y as f32 + rng.uniform_f32();
                        let lens = rng.uniform_2d();
                        let (o, d) = scene.camera().ray(fx, fy, w, h, lens);
                        let l = match options.mode {
                            Mode::Path => tracer.radiance(
                                o,
                                d,
                                scene.integrator(),
                                scene.environment(),
                                &mut rng,
                            ),
                            mode => tracer.aov(o, d, mode, &mut rng),
                        };
                        stats.samples += 1;
                        if l.is_finite() {
                            sum[0] += f64::from(l.r);
                            sum[1] += f64::from(l.g);
                            sum[2] += f64::from(l.b);
                            n += 1;
                        } else {
                            stats.non_finite += 1;
                        }
                    }
                    let inv = if n > 0 { 1.0 / n as f64 } else { 0.0 };
                    out.push(Rgb::new(
                        (sum[0] * inv) as f32,
                        (sum[1] * inv) as f32,
                        (sum[2] * inv) as f32,
                    ));
                }
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            (out, stats)
        })
        .collect();
    let mut pixels = vec![Rgb::BLACK; w as usize * h as usize];
    let mut stats = RenderStats::default();
    for (tile, (values, s)) in tiles.into_iter().enumerate() {
        let (x0, y0, x1, _) = tile_rect(tile, tiles_x, w, h);
        let tw = (x1 - x0) as usize;
        for (i, v) in values.into_iter().enumerate() {
            let (x, y) = (x0 as usize + i % tw, y0 as usize + i / tw);
            pixels[y * w as usize + x] = v;
        }
        stats.samples += s.samples;
        stats.non_finite += s.non_finite;
    }
    Ok((
        Image {
            width: w,
            height: h,
            pixels,
        },
        stats,
    ))
}
