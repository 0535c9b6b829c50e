//! `luxel mesh simplify`: quadric error edge collapse.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use luxel_geometry::simplify::{simplify_with_progress, SimplifyOptions, SimplifyTarget, Stop};
use luxel_io::ply::{PlyColorType, PlyFormat, PlyWriteOptions};
use luxel_io::{MeshReadOptions, MeshWriteOptions};

use crate::{load, output_target, usage, warn, write_output, FormatArg, Stdout};

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("target").required(true).args(["ratio", "faces", "max_error"])))]
pub(crate) struct SimplifyArgs {
    /// Input mesh (.obj or .ply), or '-' for standard input.
    input: PathBuf,
    /// Output mesh (.obj or .ply), or '-' for standard output (then give --to).
    output: PathBuf,
    /// Keep this fraction of the faces, in (0, 1].
    #[arg(long, value_name = "R")]
    ratio: Option<f64>,
    /// Keep at most this many faces.
    #[arg(long, value_name = "N")]
    faces: Option<usize>,
    /// Collapse while the cheapest collapse moves the surface by at most E (model units).
    #[arg(long, value_name = "E")]
    max_error: Option<f64>,
    /// Keep every boundary vertex where it is.
    #[arg(long)]
    lock_boundary: bool,
    /// The weight of the planes that hold open boundaries in place, relative to face planes
    /// of the same area (larger keeps boundaries closer, at some cost elsewhere).
    #[arg(long, value_name = "W", default_value_t = 1.0)]
    boundary_weight: f64,
    /// The most a face's normal may turn in one collapse, in degrees.
    #[arg(long, value_name = "DEG", default_value_t = 75.0)]
    max_normal_change: f64,
    /// Print faces_before, faces_after, error_max, error_max_relative and seconds as JSON to
    /// standard output.
    #[arg(long)]
    json: bool,
    /// Output format, whatever the output's extension; needed for standard output.
    #[arg(long, value_enum)]
    to: Option<FormatArg>,
    /// Input format, whatever the input's extension.
    #[arg(long, value_enum)]
    pub(crate) from: Option<FormatArg>,
}

pub(crate) fn simplify(
    a: &SimplifyArgs,
    read: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    let target = match (a.ratio, a.faces, a.max_error) {
        (Some(r), _, _) if !(r > 0.0 && r <= 1.0) => {
            return Err(usage(format!("--ratio must be in (0, 1], not {r}")))
        }
        (Some(r), _, _) => SimplifyTarget::Ratio(r),
        (_, Some(n), _) => SimplifyTarget::Faces(n),
        (_, _, Some(e)) if !(e >= 0.0 && e.is_finite()) => {
            return Err(usage(format!(
                "--max-error must be a distance of at least 0, not {e}"
            )))
        }
        (_, _, Some(e)) => SimplifyTarget::MaxError(e),
        _ => return Err(usage("give --ratio, --faces or --max-error")),
    };
    if !(a.boundary_weight >= 0.0 && a.boundary_weight.is_finite()) {
        return Err(usage(format!(
            "--boundary-weight must be finite and at least 0, not {}",
            a.boundary_weight
        )));
    }
    if !(a.max_normal_change > 0.0 && a.max_normal_change <= 180.0) {
        return Err(usage(format!(
            "--max-normal-change must be in (0, 180] degrees, not {}",
            a.max_normal_change
        )));
    }
    let out_target = output_target(&a.output, a.to)?;
    let (name, file) = load(&a.input, read, quiet)?;
    let mut mesh = file.mesh;
    if !mesh.is_triangle_mesh() {
        warn(
            quiet,
            &format!("{name}: polygons are split into triangles first"),
        );
        mesh = luxel_geometry::triangulate(&mesh)?;
    }
    let options = SimplifyOptions {
        lock_boundary: a.lock_boundary,
        boundary_weight: a.boundary_weight,
        max_normal_change: a.max_normal_change,
        ..SimplifyOptions::new(target)
    };
    let start = Instant::now();
    let show = !quiet && std::io::stderr().is_terminal();
    let before = mesh.num_faces();
    let mut progress = |faces: usize| {
        if show && start.elapsed().as_secs_f64() > 0.5 {
            let _ = write!(
                std::io::stderr(),
                "\rsimplify: {faces} of {before} faces left ({:.1} s) ",
                start.elapsed().as_secs_f64()
            );
        }
    };
    let result = simplify_with_progress(&mesh, &options, &mut progress);
    if show {
        let _ = write!(std::io::stderr(), "\r\x1b[K");
    }
    let r = result.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let seconds = start.elapsed().as_secs_f64();
    if r.stopped == Stop::NoValidCollapse && !matches!(target, SimplifyTarget::MaxError(_)) {
        warn(
            quiet,
            &format!(
                "{name}: stopped at {} faces: no collapse is left that keeps the mesh manifold \
                 and unfolded",
                r.faces_after
            ),
        );
    }
    if r.dropped_isolated_vertices > 0 {
        warn(
            quiet,
            &format!(
                "{name}: {} vertices that no face used are not in the output",
                r.dropped_isolated_vertices
            ),
        );
    }
    let options = MeshWriteOptions {
        ply: PlyWriteOptions {
            format: PlyFormat::BinaryLittleEndian,
            color_type: PlyColorType::Uchar,
        },
    };
    write_output(&r.mesh, &a.output, &out_target, &options, quiet)?;
    if a.json {
        let mut o = Stdout::new();
        writeln!(
            o,
            "{{\"faces_before\": {}, \"faces_after\": {}, \"error_max\": {:e}, \
             \"error_max_relative\": {:e}, \"seconds\": {seconds:.6}}}",
            r.faces_before, r.faces_after, r.error_max, r.error_max_relative
        )?;
        o.flush()?;
    }
    Ok(())
}
