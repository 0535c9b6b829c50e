//! `luxel render` and `luxel img diff`.

use crate::{check_output_folder, usage, Stdout};
use anyhow::Context;
use clap::Args;
use luxel_io::image::{read_image, relative_mse, relative_squared_error, write_image, LinearImage};
use luxel_math::Rgb;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// The most samples one render may take (about a day at a million samples per second):
/// larger requests are refused up front with the estimate, not started.
const MAX_SAMPLES: u64 = 100_000_000_000;

#[derive(Args, Debug)]
pub(crate) struct RenderArgs {
    /// A luxel TOML scene file (see the README); without one, the built-in Cornell box.
    scene: Option<PathBuf>,
    /// Output image: .png (sRGB, 8 bits) or .exr (linear float).
    #[arg(short, long, default_value = "cornell-box.png")]
    output: PathBuf,
    /// Samples per pixel (default: the scene's; the built-in Cornell box has 64).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(luxel_scene::MAX_SPP)))]
    spp: Option<u32>,
    /// Seed of the random numbers: the same seed gives the same image, bit for bit, on any
    /// number of threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// What to render: the path-traced image, or a debug image of the first hits.
    #[arg(long, value_enum, default_value = "path")]
    integrator: IntegratorArg,
}

/// `--integrator`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum IntegratorArg {
    /// The path tracer (the scene's settings).
    Path,
    /// The geometric normal at the first hit (raw, -1 to 1; write EXR).
    Normals,
    /// The first hit's material albedo.
    Albedo,
    /// The distance to the first hit (write EXR).
    Depth,
    /// Ambient occlusion at the first hit.
    Ao,
}

impl From<IntegratorArg> for luxel_trace::Mode {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::Path => Self::Path,
            IntegratorArg::Normals => Self::Normals,
            IntegratorArg::Albedo => Self::Albedo,
            IntegratorArg::Depth => Self::Depth,
            IntegratorArg::Ao => Self::Ao,
        }
    }
}

#[derive(Args, Debug)]
pub(crate) struct DiffArgs {
    /// The image to measure (.png or .exr).
    image: PathBuf,
    /// The reference (.png or .exr), of the same size.
    reference: PathBuf,
    /// Also write a false-colour image of the per-pixel error (.png or .exr): blue where
    /// the relative squared error is 1e-6 or less, through green, to red at 1 or more.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

fn output_kind(path: &Path) -> anyhow::Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("png" | "exr") => Ok(()),
        _ => Err(usage(format!(
            "{}: the output must end in .png or .exr",
            path.display()
        ))),
    }
}

pub(crate) fn render(a: &RenderArgs, quiet: bool) -> anyhow::Result<()> {
    output_kind(&a.output)?;
    check_output_folder(&a.output)?;
    let mut scene = match &a.scene {
        Some(path) => luxel_io::scene_toml::read_scene(path)?,
        None => luxel_scene::builtin::cornell_box(),
    };
    if let Some(spp) = a.spp {
        scene = scene.with_spp(spp)?;
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = a.threads {
        pool = pool.num_threads(usize::from(t));
    }
    let pool = pool.build().context("cannot start worker threads")?;
    let film = scene.film();
    let samples = u64::from(film.width) * u64::from(film.height) * u64::from(scene.spp());
    if samples > MAX_SAMPLES {
        return Err(usage(format!(
            "{}x{} pixels at {} spp is {samples} samples, about {:.0} hours at 1 million samples              per second: at most {MAX_SAMPLES} are rendered in one run (lower --spp or the film)",
            film.width,
            film.height,
            scene.spp(),
            samples as f64 / 1e6 / 3600.0
        )));
    }
    let show = !quiet && std::io::stderr().is_terminal();
    let start = Instant::now();
    let last = Mutex::new(0u64);
    let progress = |done: u64, total: u64| {
        if !show {
            return;
        }
        let pct = done * 100 / total.max(1);
        let Ok(mut last) = last.lock() else { return };
        if pct == *last && done != total {
            return;
        }
        *last = pct;
        let secs = start.elapsed().as_secs_f64();
        let rate = samples as f64 * done as f64 / total as f64 / secs.max(1e-9);
        let eta = secs * (total - done) as f64 / done.max(1) as f64;
        let _ = write!(
            std::io::stderr(),
            "\rrender: {pct:3}% {:.2} Msamples/s, {eta:.0} s left ",
            rate / 1e6
        );
    };
    let (image, stats) = pool.install(|| {
        luxel_trace::render(
            &scene,
            &luxel_trace::RenderOptions {
                seed: a.seed,
                mode: a.integrator.into(),
            },
            &progress,
        )
    })?;
    let secs = start.elapsed().as_secs_f64();
    if show {
        let _ = writeln!(std::io::stderr());
    }
    let img = LinearImage {
        width: image.width,
        height: image.height,
        pixels: image.pixels,
    };
    write_image(&a.output, &img)?;
    if !quiet {
        let _ = writeln!(
            std::io::stderr(),
            "render: {}x{}, {} spp, {:.2} s, {:.2} Msamples/s on {} threads -> {}",
            film.width,
            film.height,
            scene.spp(),
            secs,
            stats.samples as f64 / secs.max(1e-9) / 1e6,
            pool.current_num_threads(),
            a.output.display()
        );
        if stats.non_finite > 0 {
            let _ = writeln!(
                std::io::stderr(),
                "warning: {} samples were not finite and were left out",
                stats.non_finite
            );
        }
    }
    Ok(())
}

/// Blue (small) through green to red (large) for `log10` of an error in `[-6, 0]`.
fn false_colour(e: f64) -> Rgb {
    let t = ((e.max(1e-12).log10() + 6.0) / 6.0).clamp(0.0, 1.0) as f32;
    if t < 0.5 {
        let s = t * 2.0;
        Rgb::new(0.0, s, 1.0 - s)
    } else {
        let s = (t - 0.5) * 2.0;
        Rgb::new(s, 1.0 - s, 0.0)
    }
}

pub(crate) fn diff(a: &DiffArgs) -> anyhow::Result<()> {
    if let Some(o) = &a.output {
        output_kind(o)?;
        check_output_folder(o)?;
    }
    let image = read_image(&a.image)?;
    let reference = read_image(&a.reference)?;
    let err = relative_mse(&image, &reference).ok_or_else(|| {
        anyhow::anyhow!(
            "{}: {}x{}, but the reference {} is {}x{}",
            a.image.display(),
            image.width,
            image.height,
            a.reference.display(),
            reference.width,
            reference.height
        )
    })?;
    if let Some(o) = &a.output {
        let pixels = image
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(&x, &r)| false_colour(relative_squared_error(x, r)))
            .collect();
        write_image(
            o,
            &LinearImage {
                width: image.width,
                height: image.height,
                pixels,
            },
        )?;
    }
    let mut out = Stdout::new();
    writeln!(out, "relative MSE {err:.6e}")?;
    out.flush()?;
    Ok(())
}
