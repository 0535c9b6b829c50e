//! `luxel mesh subdivide`: Loop and Catmull-Clark subdivision.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use luxel_geometry::subdivision::{
    subdivide_with_progress, LoopWeights, Scheme, SubdivisionOptions,
};
use luxel_io::ply::{PlyColorType, PlyFormat, PlyWriteOptions};
use luxel_io::{MeshReadOptions, MeshWriteOptions};

use crate::{load, output_target, usage, warn, write_output, FormatArg, Stdout};

#[derive(Args, Debug)]
pub(crate) struct SubdivideArgs {
    /// Input mesh (.obj or .ply), or '-' for standard input.
    input: PathBuf,
    /// Output mesh (.obj or .ply), or '-' for standard output (then give --to).
    output: PathBuf,
    /// The scheme (default: loop for a triangle mesh, catmull-clark otherwise).
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// How many times to subdivide (each level makes 4 times as many faces).
    #[arg(long, default_value_t = 1)]
    levels: u32,
    /// Loop's vertex weights: warren (libigl, Open3D) or loop (OpenSubdiv, MeshLab).
    #[arg(long, value_enum, default_value = "warren")]
    weights: WeightsArg,
    /// Also make every edge whose faces meet at more than DEG degrees sharp (default: only
    /// the file's own `t crease` tags and the boundaries are sharp).
    #[arg(long, value_name = "DEG")]
    crease_angle: Option<f64>,
    /// Move boundary vertices that have a single face by the boundary rule, instead of
    /// keeping them in place as corners (OpenSubdiv's default).
    #[arg(long)]
    smooth_corners: bool,
    /// Print a JSON summary (faces_before, faces_after, vertices_after, levels, seconds)
    /// to standard output.
    #[arg(long)]
    json: bool,
    /// Output format, whatever the output's extension; needed for standard output.
    #[arg(long, value_enum)]
    to: Option<FormatArg>,
    /// Input format, whatever the input's extension.
    #[arg(long, value_enum)]
    pub(crate) from: Option<FormatArg>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SchemeArg {
    Loop,
    CatmullClark,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum WeightsArg {
    Warren,
    Loop,
}

/// The memory subdivision may use: what the system reports available, else 8 GiB.
fn memory_limit() -> u64 {
    luxel_io::available_memory().unwrap_or(8 << 30)
}

pub(crate) fn subdivide(
    a: &SubdivideArgs,
    read: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    if let Some(deg) = a.crease_angle {
        if !(0.0..=180.0).contains(&deg) {
            return Err(usage(format!(
                "--crease-angle must be between 0 and 180 degrees, not {deg}"
            )));
        }
    }
    let target = output_target(&a.output, a.to)?;
    let (name, file) = load(&a.input, read, quiet)?;
    let mesh = file.mesh;
    let scheme = match a.scheme {
        Some(SchemeArg::Loop) => Scheme::Loop,
        Some(SchemeArg::CatmullClark) => Scheme::CatmullClark,
        None if mesh.is_triangle_mesh() => Scheme::Loop,
        None => Scheme::CatmullClark,
    };
    let options = SubdivisionOptions {
        weights: match a.weights {
            WeightsArg::Warren => LoopWeights::Warren,
            WeightsArg::Loop => LoopWeights::Loop,
        },
        crease_angle: a.crease_angle,
        boundary_corners: !a.smooth_corners,
        memory_limit: memory_limit(),
    };
    let show = !quiet && std::io::stderr().is_terminal() && a.levels > 0;
    let start = Instant::now();
    let mut progress = |l: u32| {
        if show {
            let _ = write!(
                std::io::stderr(),
                "\rsubdivide: level {l} of {} ({:.1} s) ",
                a.levels,
                start.elapsed().as_secs_f64()
            );
        }
    };
    let result = subdivide_with_progress(&mesh, scheme, a.levels, &options, &mut progress);
    if show {
        let _ = write!(std::io::stderr(), "\r\x1b[K");
    }
    let out = result.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let seconds = start.elapsed().as_secs_f64();
    if !out.non_manifold_vertices.is_empty() {
        let shown: Vec<String> = out
            .non_manifold_vertices
            .iter()
            .take(5)
            .map(|v| (v + 1).to_string())
            .collect();
        warn(
            quiet,
            &format!(
                "{name}: {} vertices where separate fans of faces touch (vertex {}{}, counting \
                 from 1) were subdivided fan by fan and kept in place",
                out.non_manifold_vertices.len(),
                shown.join(", "),
                if out.non_manifold_vertices.len() > 5 {
                    ", ..."
                } else {
                    ""
                }
            ),
        );
    }
    if out.isolated_vertices > 0 {
        warn(
            quiet,
            &format!(
                "{name}: {} vertices belong to no face; they are kept where they are",
                out.isolated_vertices
            ),
        );
    }
    let options = MeshWriteOptions {
        ply: PlyWriteOptions {
            format: PlyFormat::BinaryLittleEndian,
            color_type: PlyColorType::Uchar,
        },
    };
    write_output(&out.mesh, &a.output, &target, &options, quiet)?;
    if a.json {
        let mut o = Stdout::new();
        writeln!(
            o,
            "{{\"scheme\": \"{}\", \"levels\": {}, \"faces_before\": {}, \"faces_after\": {}, \
             \"vertices_after\": {}, \"automatic_creases\": {}, \"non_manifold_vertices\": {}, \
             \"seconds\": {seconds:.6}}}",
            match scheme {
                Scheme::Loop => "loop",
                Scheme::CatmullClark => "catmull-clark",
            },
            a.levels,
            mesh.num_faces(),
            out.mesh.num_faces(),
            out.mesh.num_vertices(),
            out.automatic_creases,
            out.non_manifold_vertices.len(),
        )?;
        o.flush()?;
    }
    Ok(())
}
