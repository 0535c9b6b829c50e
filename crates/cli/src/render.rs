//! `luxel render` and `luxel img diff`.

use crate::{check_output_folder, usage, Stdout};
use anyhow::Context;
use clap::Args;
use luxel_io::image::{read_image, relative_mse, relative_squared_error, write_image, LinearImage};
use luxel_io::scene_mesh::SceneReadOptions;
use luxel_math::Rgb;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The most samples one render may take (about a day at a million samples per second):
/// larger requests are refused up front with the estimate, not started.
const MAX_SAMPLES: u64 = 100_000_000_000;

#[derive(Args, Debug)]
pub(crate) struct RenderArgs {
    /// A scene file: luxel TOML (.toml) or Mitsuba 3 XML (.xml); without one, the built-in
    /// Cornell box.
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
    /// What to render (default: the scene's integrator): an integrator, or a debug image of
    /// the first hits.
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Stop after this many seconds and write the samples taken so far (every pixel gets
    /// the same number, save for the last pass); exit status 0.
    #[arg(long, value_name = "SECONDS", value_parser = crate::parse_positive_seconds)]
    time_limit: Option<f64>,
    /// Scale the image by 2^EV before writing it (PNG and EXR alike).
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = parse_exposure)]
    exposure: f32,
    /// Let paths inside the scene file (meshes) point outside its folder.
    #[arg(long)]
    allow_outside_paths: bool,
    /// How rectangular area lights are sampled: by area (cheapest), or uniformly in the
    /// solid angle they subtend (less noise close to them).
    #[arg(long, value_enum, default_value = "area")]
    rectangle_sampling: RectangleSamplingArg,
}

/// `--rectangle-sampling`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum RectangleSamplingArg {
    /// A uniform point by area.
    Area,
    /// Uniformly in the subtended solid angle.
    SolidAngle,
}

/// `--exposure`: a finite number of stops within +-64.
fn parse_exposure(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v.abs() <= 64.0 => Ok(v),
        _ => Err(format!("must be a number of stops from -64 to 64, got {s}")),
    }
}

/// `--integrator`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum IntegratorArg {
    /// The path tracer (the scene's settings if it has them, else max_depth 8).
    Path,
    /// Direct lighting only (one light and one BSDF sample, combined by MIS).
    Direct,
    /// Whitted-style: mirror and glass recursion with shadow rays.
    Whitted,
    /// The geometric normal at the first hit (raw, -1 to 1; write EXR).
    Normals,
    /// The first hit's material albedo.
    Albedo,
    /// The distance to the first hit (write EXR).
    Depth,
    /// Ambient occlusion at the first hit.
    Ao,
}

/// The scene's integrator replaced by `arg`'s, keeping the depth where both have one.
fn with_integrator(
    scene: luxel_scene::Scene,
    arg: IntegratorArg,
) -> anyhow::Result<(luxel_scene::Scene, luxel_trace::Mode)> {
    use luxel_scene::{DirectSettings, Integrator, PathSettings, WhittedSettings};
    use luxel_trace::Mode;
    let depth = match scene.integrator() {
        Integrator::Path(p) => Some(p.max_depth),
        Integrator::Whitted(w) => Some(w.max_depth),
        Integrator::Direct(_) => None,
    };
    let integrator = match (arg, scene.integrator()) {
        (IntegratorArg::Path, i @ Integrator::Path(_))
        | (IntegratorArg::Direct, i @ Integrator::Direct(_))
        | (IntegratorArg::Whitted, i @ Integrator::Whitted(_)) => i,
        (IntegratorArg::Path, _) => Integrator::Path(PathSettings {
            max_depth: depth.unwrap_or(PathSettings::default().max_depth),
            ..PathSettings::default()
        }),
        (IntegratorArg::Direct, _) => Integrator::Direct(DirectSettings::default()),
        (IntegratorArg::Whitted, _) => Integrator::Whitted(WhittedSettings {
            max_depth: depth.unwrap_or(WhittedSettings::default().max_depth),
        }),
        (other, _) => {
            let mode = match other {
                IntegratorArg::Normals => Mode::Normals,
                IntegratorArg::Albedo => Mode::Albedo,
                IntegratorArg::Depth => Mode::Depth,
                _ => Mode::Ao,
            };
            return Ok((scene, mode));
        }
    };
    Ok((scene.with_integrator(integrator)?, Mode::Scene))
}

/// Reads the scene file by its extension.
fn read_scene(path: &Path, options: &SceneReadOptions) -> anyhow::Result<luxel_scene::Scene> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("xml") => luxel_io::scene_xml::read_xml_scene(path, options)?,
        _ => luxel_io::scene_toml::read_scene_with(path, options)?,
    })
}

/// Set by the Ctrl-C handler.
static INTERRUPTED: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();

/// The flag a Ctrl-C sets, with the handler installed on first use.
fn interrupt_flag() -> Arc<AtomicBool> {
    INTERRUPTED
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            let f = Arc::clone(&flag);
            // If no handler can be installed, Ctrl-C keeps its default (ending the process,
            // leaving no output file since output is written atomically).
            let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
            flag
        })
        .clone()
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
    let options = SceneReadOptions {
        allow_outside_paths: a.allow_outside_paths,
    };
    let mut scene = match &a.scene {
        Some(path) => read_scene(path, &options)?,
        None => luxel_scene::builtin::cornell_box(),
    };
    if let Some(spp) = a.spp {
        scene = scene.with_spp(spp)?;
    }
    let mut mode = luxel_trace::Mode::Scene;
    if let Some(arg) = a.integrator {
        (scene, mode) = with_integrator(scene, arg)?;
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = a.threads {
        pool = pool.num_threads(usize::from(t));
    }
    let pool = pool.build().context("cannot start worker threads")?;
    let film = scene.film();
    let samples = u64::from(film.width) * u64::from(film.height) * u64::from(scene.spp());
    if samples > MAX_SAMPLES && a.time_limit.is_none() {
        return Err(usage(format!(
            "{}x{} pixels at {} spp is {samples} samples, about {:.0} hours at 1 million samples \
             per second: at most {MAX_SAMPLES} are rendered in one run without --time-limit \
             (lower --spp or the film, or give a time limit)",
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
        let permille = done * 1000 / total.max(1);
        let Ok(mut last) = last.lock() else { return };
        if permille == *last && done != total {
            return;
        }
        *last = permille;
        let secs = start.elapsed().as_secs_f64();
        let rate = done as f64 / secs.max(1e-9);
        let eta = (total - done.min(total)) as f64 / rate.max(1e-9);
        let width = 30usize;
        let filled = (permille as usize * width / 1000).min(width);
        let _ = write!(
            std::io::stderr(),
            "\rrender [{}{}] {:5.1}% {:.2} Msamples/s, {} left ",
            "#".repeat(filled),
            " ".repeat(width - filled),
            permille as f64 / 10.0,
            rate / 1e6,
            format_seconds(eta)
        );
    };
    let cancel = interrupt_flag();
    let (image, stats) = pool.install(|| {
        luxel_trace::render(
            &scene,
            &luxel_trace::RenderOptions {
                seed: a.seed,
                mode,
                time_limit: a.time_limit.map(Duration::from_secs_f64),
                rectangle_sampling: match a.rectangle_sampling {
                    RectangleSamplingArg::Area => luxel_trace::RectangleSampling::Area,
                    RectangleSamplingArg::SolidAngle => luxel_trace::RectangleSampling::SolidAngle,
                },
                cancel: Some(Arc::clone(&cancel)),
            },
            &progress,
        )
    })?;
    let secs = start.elapsed().as_secs_f64();
    if show {
        let _ = writeln!(std::io::stderr());
    }
    let scale = a.exposure.exp2();
    let img = LinearImage {
        width: image.width,
        height: image.height,
        pixels: if a.exposure == 0.0 {
            image.pixels
        } else {
            image.pixels.into_iter().map(|p| p * scale).collect()
        },
    };
    write_image(&a.output, &img)?;
    if !quiet {
        let _ = writeln!(
            std::io::stderr(),
            "render: {}x{}, {} spp, {:.2} s, {:.2} Msamples/s on {} threads -> {}",
            film.width,
            film.height,
            if stats.complete {
                scene.spp().to_string()
            } else {
                format!("{} of {}", stats.min_spp, scene.spp())
            },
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
    match stats.stopped {
        Some(luxel_trace::Stop::Cancelled) => Err(anyhow::Error::new(crate::Interrupted(format!(
            "interrupted: wrote the partial image ({} of {} spp in every pixel) to {}",
            stats.min_spp,
            scene.spp(),
            a.output.display()
        )))),
        Some(luxel_trace::Stop::TimeLimit) => {
            if !quiet {
                let _ = writeln!(
                    std::io::stderr(),
                    "render: time limit reached after {} of {} spp per pixel",
                    stats.min_spp,
                    scene.spp()
                );
            }
            Ok(())
        }
        None => Ok(()),
    }
}

/// `s` seconds as `1h02m`, `3m05s` or `42s`.
fn format_seconds(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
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
