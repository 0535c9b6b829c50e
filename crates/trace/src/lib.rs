//! luxel's path tracer.
//!
//! [`render`] turns a [`luxel_scene::Scene`] into an image: the scene's triangles go into
//! luxel's 8-wide BVH (spheres and disks into their own), the image is cut into 16 x 16
//! tiles rendered in parallel (rayon), and each sample of each pixel draws its random
//! numbers from its own counter-based stream (`Rng::for_sample(seed, pixel, sample)`), so
//! that the image is the same bit for bit whatever the number of threads or the order of
//! the tiles. Samples are taken in passes over the whole image, so that a render stopped
//! early (a time limit, or a cancel flag set by Ctrl-C) still has every pixel sampled
//! evenly.
//!
//! The integrators: [`path`] (Mitsuba 3's `path`: emitter sampling at every vertex and one
//! BSDF-sampled continuation, combined by multiple importance sampling with the power
//! heuristic, and Russian roulette from `rr_depth` on), [`direct`] (direct lighting only)
//! and [`whitted`] (specular recursion with shadow rays), and the debug images of [`aov`].
//! Emitters are sampled as [`lights`] says; pixels are filtered as [`film`] says.

pub mod aov;
pub mod direct;
mod error;
pub mod film;
mod geometry;
pub mod lights;
pub mod path;
pub mod whitted;

pub use error::TraceError;
pub use geometry::RenderGeometry;

use film::FilterSampler;
use luxel_accel::Ray;
use luxel_math::{Rgb, Rng};
use luxel_scene::{Filter, Integrator, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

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
    /// Whether every pixel got all its samples (false when stopped by the time limit or the
    /// cancel flag).
    pub complete: bool,
    /// The fewest samples any pixel got.
    pub min_spp: u32,
    /// Why the render stopped early, if it did.
    pub stopped: Option<Stop>,
}

/// Why a render stopped before all its samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The time limit passed.
    TimeLimit,
    /// The cancel flag was set.
    Cancelled,
}

/// How rectangular area lights are sampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RectangleSampling {
    /// A uniform point by area (the default: cheapest per sample, and as good as the
    /// alternative except close to the light).
    #[default]
    Area,
    /// Uniformly in the solid angle the rectangle subtends (Ureña et al. 2013), for
    /// rectangles whose transform keeps right angles: less noise close to the light, about
    /// 10 % more work per sample.
    SolidAngle,
}

/// How to render.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// How rectangular lights are sampled.
    pub rectangle_sampling: RectangleSampling,
    /// Seed of the random streams.
    pub seed: u64,
    /// What each sample computes.
    pub mode: Mode,
    /// Stop starting tiles after this long, and return what is done.
    pub time_limit: Option<Duration>,
    /// Stop starting tiles once this is set (by a Ctrl-C handler, say), and return what is
    /// done.
    pub cancel: Option<Arc<AtomicBool>>,
}

/// What each sample computes: the scene's integrator, or one of the debug images of
/// [`aov`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// The scene's integrator (path, direct or Whitted).
    #[default]
    Scene,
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

/// A pixel's running sums.
#[derive(Clone, Copy, Debug, Default)]
struct Accum {
    sum: [f64; 3],
    /// Finite samples added.
    finite: u32,
    /// Samples taken.
    taken: u32,
}

/// Samples per pixel in one pass: passes of about four million samples, so that a stopped
/// render has every pixel sampled evenly, without a pass per sample on small images.
fn pass_spp(pixels: u64, spp: u32) -> u32 {
    let per = (1u64 << 22).div_ceil(pixels.max(1));
    per.clamp(1, u64::from(spp)) as u32
}

/// Renders `scene` with the scene's own sample count; `progress` is called after each tile
/// with the numbers of samples done and in all (from worker threads, in any order).
///
/// # Errors
/// [`TraceError`] when the scene's geometry cannot be built (more triangles than the
/// accelerator indexes).
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Image, RenderStats), TraceError> {
    let start = Instant::now();
    let geometry = RenderGeometry::with_sampling(scene, options.rectangle_sampling);
    let tracer = geometry.tracer()?;
    let film = scene.film();
    let (w, h) = (film.width, film.height);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let num_tiles = (u64::from(tiles_x) * u64::from(tiles_y)) as usize;
    let pixels = u64::from(w) * u64::from(h);
    let spp = scene.spp();
    let total = pixels * u64::from(spp);
    let done = AtomicU64::new(0);
    let filter = FilterSampler::new(film.filter);
    let camera = scene.camera().film_rays(w, h);
    let is_box = film.filter == Filter::Box;
    let stop_reason = || -> Option<Stop> {
        if options
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
        {
            return Some(Stop::Cancelled);
        }
        if options.time_limit.is_some_and(|l| start.elapsed() >= l) {
            return Some(Stop::TimeLimit);
        }
        None
    };
    // Per tile, its pixels' sums.
    let mut tiles: Vec<Vec<Accum>> = (0..num_tiles)
        .map(|t| {
            let (x0, y0, x1, y1) = tile_rect(t, tiles_x, w, h);
            vec![Accum::default(); ((x1 - x0) * (y1 - y0)) as usize]
        })
        .collect();
    let per_pass = pass_spp(pixels, spp);
    let mut stopped = None;
    let mut s0 = 0u32;
    let mut non_finite = 0u64;
    while s0 < spp && stopped.is_none() {
        let s1 = s0.saturating_add(per_pass).min(spp);
        let bad: u64 = tiles
            .par_iter_mut()
            .with_max_len(1)
            .enumerate()
            .map(|(tile, acc)| {
                if stop_reason().is_some() {
                    return 0;
                }
                let (x0, y0, x1, _) = tile_rect(tile, tiles_x, w, h);
                let tw = x1 - x0;
                let mut bad = 0u64;
                for (i, a) in acc.iter_mut().enumerate() {
                    let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
                    let pixel = u64::from(y) * u64::from(w) + u64::from(x);
                    for s in s0..s1 {
                        let mut rng = Rng::for_sample(options.seed, pixel, u64::from(s));
                        let (ux, uy) = (rng.uniform_f32(), rng.uniform_f32());
                        let (fx, fy) = if is_box {
                            (x as f32 + ux, y as f32 + uy)
                        } else {
                            (
                                x as f32 + 0.5 + filter.offset(ux),
                                y as f32 + 0.5 + filter.offset(uy),
                            )
                        };
                        let lens = rng.uniform_2d();
                        let (o, d) = camera.ray(fx, fy, lens);
                        let l = sample(&tracer, scene, options.mode, o, d, &mut rng);
                        a.taken += 1;
                        if l.is_finite() {
                            a.sum[0] += f64::from(l.r);
                            a.sum[1] += f64::from(l.g);
                            a.sum[2] += f64::from(l.b);
                            a.finite += 1;
                        } else {
                            bad += 1;
                        }
                    }
                }
                let n = acc.len() as u64 * u64::from(s1 - s0);
                progress(done.fetch_add(n, Ordering::Relaxed) + n, total);
                bad
            })
            .sum();
        non_finite += bad;
        stopped = stop_reason();
        s0 = s1;
    }
    let mut image = vec![Rgb::BLACK; pixels as usize];
    let mut stats = RenderStats {
        non_finite,
        min_spp: u32::MAX,
        ..RenderStats::default()
    };
    for (tile, acc) in tiles.iter().enumerate() {
        let (x0, y0, x1, _) = tile_rect(tile, tiles_x, w, h);
        let tw = (x1 - x0) as usize;
        for (i, a) in acc.iter().enumerate() {
            let (x, y) = (x0 as usize + i % tw, y0 as usize + i / tw);
            let inv = if a.finite > 0 {
                1.0 / f64::from(a.finite)
            } else {
                0.0
            };
            image[y * w as usize + x] = Rgb::new(
                (a.sum[0] * inv) as f32,
                (a.sum[1] * inv) as f32,
                (a.sum[2] * inv) as f32,
            );
            stats.samples += u64::from(a.taken);
            stats.min_spp = stats.min_spp.min(a.taken);
        }
    }
    stats.complete = stats.min_spp == spp;
    stats.stopped = if stats.complete { None } else { stopped };
    Ok((
        Image {
            width: w,
            height: h,
            pixels: image,
        },
        stats,
    ))
}

/// One sample of `mode` for the camera ray `(o, d)`.
fn sample(
    tracer: &path::Tracer<'_>,
    scene: &Scene,
    mode: Mode,
    o: luxel_math::Point3,
    d: luxel_math::Vector3,
    rng: &mut Rng,
) -> Rgb {
    match mode {
        Mode::Scene => match scene.integrator() {
            Integrator::Path(p) => tracer.radiance(o, d, p, rng),
            Integrator::Direct(s) => tracer.direct(o, d, s, rng),
            Integrator::Whitted(s) => tracer.whitted(Ray::new(o, d), s, rng),
        },
        m => tracer.aov(o, d, m, rng),
    }
}
