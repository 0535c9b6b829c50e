//! `luxel`: the command-line tool. This crate is the only one that prints; it parses
//! arguments with clap, validates them all before doing any work, and maps errors to exit
//! codes: 0 success, 1 bad input (a file that cannot be read, parsed or written), 2 bad usage.
//! A closed stdout (`luxel mesh info x.obj | head -1`) ends the program quietly with 0: every
//! byte of data goes through [`Stdout`], which notes a closed pipe however the error is
//! wrapped on its way up.

mod distance;
mod info;
mod raycast;
mod render;
mod simplify;
mod subdivide;

use anyhow::bail;
use clap::{Args, Parser, Subcommand, ValueEnum};
use luxel_geometry::PolyMesh;
use luxel_io::ply::{PlyColorType, PlyFormat, PlyWriteOptions};
use luxel_io::{MeshFormat, MeshReadOptions, MeshWriteOptions};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// luxel: a computer-graphics toolkit — meshes, ray tracing, rasterization, animation.
#[derive(Parser, Debug)]
#[command(name = "luxel", version, about, long_about = None, propagate_version = true)]
#[command(
    after_help = "Examples:\n  luxel mesh info bunny.obj\n  luxel mesh convert bunny.obj bunny.ply --weld 1e-6"
)]
struct Cli {
    /// Print no warnings, only errors.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Let paths inside input files (OBJ `mtllib`) point outside the input's folder: absolute
    /// paths, `..`, links that lead out. Without it such files are skipped with a warning.
    #[arg(long, global = true)]
    allow_outside_paths: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Inspect and convert polygon meshes (OBJ, PLY).
    #[command(subcommand)]
    #[command(
        after_help = "Examples:\n  luxel mesh info bunny.obj\n  luxel mesh convert bunny.obj bunny.ply"
    )]
    Mesh(MeshCommand),
    /// Cast rays from a .npy file at a mesh; write the hits as .npz.
    #[command(
        after_help = "Examples:\n  luxel raycast bunny.obj rays.npy -o hits.npz\n  luxel raycast bunny.obj shadow.npy -o occluded.npz --any-hit --accel kdtree"
    )]
    Raycast(raycast::RaycastArgs),
    /// Render a scene file (or the built-in Cornell box) with the path tracer.
    #[command(
        after_help = "Examples:\n  luxel render -o cornell-box.png\n  luxel render scenes/glass-and-mirror.toml -o glass.png\n  luxel render -o cornell.exr --spp 1024 --seed 7"
    )]
    Render(render::RenderArgs),
    /// Work with images.
    #[command(subcommand)]
    Img(ImgCommand),
    /// Measure luxel's speed.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand, Debug)]
enum ImgCommand {
    /// Print the relative MSE of an image against a reference; optionally write a
    /// false-colour error image.
    #[command(
        after_help = "Examples:\n  luxel img diff render.exr reference.exr\n  luxel img diff render.exr reference.exr -o error.png"
    )]
    Diff(render::DiffArgs),
}

#[derive(Subcommand, Debug)]
enum BenchCommand {
    /// Build time, memory and rays per second of every accelerator on a mesh.
    #[command(
        after_help = "Examples:\n  luxel bench accel bunny.obj\n  luxel bench accel ogre.obj --kind random --json\n  luxel bench accel bunny.obj --accel wide-bvh,kdtree --write-rays rays.npy"
    )]
    Accel(raycast::BenchAccelArgs),
}

#[derive(Subcommand, Debug)]
enum MeshCommand {
    /// Print counts, topology, and measures of a mesh.
    #[command(
        after_help = "Examples:\n  luxel mesh info bunny.obj\n  luxel mesh info --json bunny.ply | jq .genus\n  cat cube.obj | luxel mesh info -\n  luxel mesh info --format obj scan.txt"
    )]
    Info(InfoArgs),
    /// Convert a mesh between OBJ and PLY (chosen by extension).
    #[command(
        after_help = "Examples:\n  luxel mesh convert bunny.obj bunny.ply\n  luxel mesh convert teapot.obj teapot-welded.obj --weld 1e-5 --triangulate\n  luxel mesh convert cube.ply - --to obj > cube.obj"
    )]
    Convert(ConvertArgs),
    /// Subdivide a mesh: Loop (triangles) or Catmull-Clark (any polygons).
    #[command(
        after_help = "Examples:\n  luxel mesh subdivide bunny.obj bunny-loop3.obj --levels 3\n  luxel mesh subdivide spot-quads.obj spot-cc.obj --scheme catmull-clark --levels 2\n  luxel mesh subdivide fandisk.obj fandisk-sharp.ply --crease-angle 40 --weights loop"
    )]
    Subdivide(subdivide::SubdivideArgs),
    /// Simplify a triangle mesh by quadric error edge collapse.
    #[command(
        after_help = "Examples:\n  luxel mesh simplify bunny.obj bunny-10.obj --ratio 0.1\n  luxel mesh simplify scan.ply scan-small.ply --faces 20000 --lock-boundary --json\n  luxel mesh simplify ogre.obj ogre-coarse.obj --max-error 0.01"
    )]
    Simplify(simplify::SimplifyArgs),
    /// Measure the symmetric Hausdorff, mean and RMS surface distance between two meshes.
    #[command(
        after_help = "Examples:\n  luxel mesh distance bunny.obj bunny-10.obj\n  luxel mesh distance scan.ply fit.ply --samples 200000 --json | jq .rms"
    )]
    Distance(distance::DistanceArgs),
}

#[derive(Args, Debug)]
struct InfoArgs {
    /// The mesh file (.obj or .ply), or '-' for standard input.
    file: PathBuf,
    /// Print JSON (stable keys, listed in the README) instead of a table.
    #[arg(long)]
    json: bool,
    /// Include the area- and angle-weighted vertex normals in the JSON output.
    #[arg(long, requires = "json")]
    normals: bool,
    /// Read the file as this format, whatever its extension (default: the extension; for
    /// standard input, detected from the content).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
}

#[derive(Args, Debug)]
struct ConvertArgs {
    /// Input mesh (.obj or .ply), or '-' for standard input.
    input: PathBuf,
    /// Output mesh (.obj or .ply), or '-' for standard output (then give --to).
    output: PathBuf,
    /// Split every polygon into triangles (ear clipping, right for concave polygons).
    #[arg(long)]
    triangulate: bool,
    /// Merge vertices closer than EPS (in model units, >= 0) before writing.
    #[arg(long, value_name = "EPS", value_parser = parse_eps)]
    weld: Option<f32>,
    /// Output format, whatever the output's extension; needed for standard output.
    #[arg(long, value_enum)]
    to: Option<FormatArg>,
    /// Input format, whatever the input's extension (default: the extension; for standard
    /// input, detected from the content).
    #[arg(long, value_enum)]
    from: Option<FormatArg>,
    /// PLY encoding.
    #[arg(long, value_enum, default_value = "binary")]
    ply_encoding: PlyEncodingArg,
    /// Store PLY vertex colours as float instead of uchar.
    #[arg(long)]
    ply_float_colors: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum FormatArg {
    Obj,
    Ply,
}

impl From<FormatArg> for MeshFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Obj => MeshFormat::Obj,
            FormatArg::Ply => MeshFormat::Ply,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PlyEncodingArg {
    /// binary_little_endian
    Binary,
    /// binary_big_endian
    BinaryBe,
    /// ascii
    Ascii,
}

fn parse_eps(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a finite number >= 0, got {s}"))
    }
}

/// An error that is the user's way of calling us, not their data: exit code 2.
#[derive(Debug)]
struct UsageError(String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A run stopped by Ctrl-C after writing what it had: exit code 130, as a shell reports a
/// process ended by SIGINT.
#[derive(Debug)]
pub(crate) struct Interrupted(pub(crate) String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// `--time-limit`: a finite number of seconds > 0.
pub(crate) fn parse_positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(format!("must be a number of seconds > 0, got {s}")),
    }
}

pub(crate) fn usage(msg: impl Into<String>) -> anyhow::Error {
    UsageError(msg.into()).into()
}

/// Set once a write to standard output finds the pipe closed.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Standard output, the only way data leaves the program. A write that finds the reader gone
/// (`BrokenPipe`) is remembered in [`STDOUT_CLOSED`], so that `main` ends quietly with 0 however
/// the error was wrapped on its way up (serde, a format writer, anyhow); any other error is
/// given a message that names `<stdout>` in the format of every other error.
pub(crate) struct Stdout(io::StdoutLock<'static>);

impl Stdout {
    fn new() -> Self {
        Self(io::stdout().lock())
    }

    fn note(e: io::Error) -> io::Error {
        if e.kind() == io::ErrorKind::BrokenPipe {
            STDOUT_CLOSED.store(true, Ordering::SeqCst);
            e
        } else {
            io::Error::new(
                e.kind(),
                format!(
                    "<stdout>: cannot write: {}",
                    luxel_io::describe_io_error(&e)
                ),
            )
        }
    }
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf).map_err(Self::note)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.0.write_all(buf).map_err(Self::note)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.0.flush().map_err(Self::note)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // --help and --version are not errors; clap prints them to stdout.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = run(&cli);
    if STDOUT_CLOSED.load(Ordering::SeqCst) || result.as_ref().is_err_and(is_broken_pipe) {
        // The reader has all it wanted (`| head`, also through `/dev/stdout`): not an error.
        return ExitCode::SUCCESS;
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(io::stderr(), "error: {e}");
            if e.downcast_ref::<UsageError>().is_some() {
                ExitCode::from(2)
            } else if e.downcast_ref::<Interrupted>().is_some() {
                ExitCode::from(130)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// A closed pipe anywhere in the error's chain (an output path such as `/dev/stdout` or a FIFO
/// whose reader went away).
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
    })
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    let read = |format: Option<FormatArg>| MeshReadOptions {
        format: format.map(Into::into),
        allow_outside_paths: cli.allow_outside_paths,
        ..MeshReadOptions::default()
    };
    match &cli.command {
        Command::Mesh(MeshCommand::Info(a)) => {
            let (name, file) = load(&a.file, &read(a.format), cli.quiet)?;
            let mut out = Stdout::new();
            if a.json {
                info::write_json(&mut out, &name, &file, a.normals)?;
            } else {
                info::write_table(&mut out, &name, &file)?;
            }
            out.flush()?;
            Ok(())
        }
        Command::Mesh(MeshCommand::Convert(a)) => convert(a, &read(a.from), cli.quiet),
        Command::Mesh(MeshCommand::Distance(a)) => distance::distance(a, &read(None), cli.quiet),
        Command::Mesh(MeshCommand::Simplify(a)) => simplify::simplify(a, &read(a.from), cli.quiet),
        Command::Mesh(MeshCommand::Subdivide(a)) => {
            subdivide::subdivide(a, &read(a.from), cli.quiet)
        }
        Command::Raycast(a) => raycast::raycast(a, &read(None), cli.quiet),
        Command::Render(a) => render::render(a, cli.quiet),
        Command::Img(ImgCommand::Diff(a)) => render::diff(a),
        Command::Bench(BenchCommand::Accel(a)) => raycast::bench_accel(a, &read(None), cli.quiet),
    }
}

/// Refuses, before any work, an output path whose folder does not exist or that is a folder.
pub(crate) fn check_output_folder(path: &Path) -> anyhow::Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        bail!(
            "{}: cannot write: the folder '{}' does not exist",
            path.display(),
            folder.display()
        );
    }
    if path.is_dir() {
        bail!("{}: cannot write: it is a folder", path.display());
    }
    Ok(())
}

fn is_stdio(p: &Path) -> bool {
    p.as_os_str() == "-"
}

pub(crate) fn warn(quiet: bool, message: &str) {
    if !quiet {
        let _ = writeln!(io::stderr().lock(), "warning: {message}");
    }
}

/// Reads a mesh from a path or stdin, printing its warnings to stderr.
pub(crate) fn load(
    path: &Path,
    options: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<(String, luxel_io::MeshFile)> {
    let (name, file) = if is_stdio(path) {
        let mut bytes = Vec::new();
        io::stdin().lock().read_to_end(&mut bytes).map_err(|e| {
            anyhow::anyhow!("<stdin>: cannot read: {}", luxel_io::describe_io_error(&e))
        })?;
        let format = options.format.unwrap_or_else(|| MeshFormat::sniff(&bytes));
        let file = luxel_io::parse_mesh(&bytes, format, Path::new("<stdin>"))?;
        if !file.mesh.material_libs().is_empty() {
            warn(
                quiet,
                "<stdin>: material libraries (mtllib) are not read from standard input: there \
                 is no folder to find them in",
            );
        }
        ("<stdin>".to_string(), file)
    } else {
        if options.format.is_none() && MeshFormat::from_path(path).is_none() && !path.is_dir() {
            bail!(usage(format!(
                "{}: unknown mesh format: expected a .obj or .ply file (or give the format \
                 with --format/--from)",
                path.display()
            )));
        }
        (
            path.display().to_string(),
            luxel_io::read_mesh_with(path, options)?,
        )
    };
    for w in &file.warnings {
        warn(quiet, w);
    }
    Ok((name, file))
}

/// The format and display name of an output mesh path (or `-` with `--to`), checked before
/// any work.
pub(crate) fn output_target(
    output: &Path,
    to: Option<FormatArg>,
) -> anyhow::Result<(MeshFormat, String)> {
    let format: MeshFormat = match (to, is_stdio(output)) {
        (Some(f), _) => f.into(),
        (None, true) => bail!(usage(
            "writing to standard output needs --to obj or --to ply"
        )),
        (None, false) => MeshFormat::from_path(output).ok_or_else(|| {
            usage(format!(
                "{}: unknown output format: use a .obj or .ply extension, or --to",
                output.display()
            ))
        })?,
    };
    if is_stdio(output) {
        return Ok((format, "<stdout>".to_string()));
    }
    check_output_folder(output)?;
    Ok((format, output.display().to_string()))
}

/// Writes `mesh` to `output` (atomically for a file) or standard output, warning about what
/// the format cannot hold.
pub(crate) fn write_output(
    mesh: &PolyMesh,
    output: &Path,
    (format, name): &(MeshFormat, String),
    options: &MeshWriteOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    if *format == MeshFormat::Obj {
        luxel_io::obj::check_obj_names(mesh).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    }
    let lost = luxel_io::unsupported_by(mesh, *format);
    if !lost.is_empty() {
        warn(
            quiet,
            &format!(
                "{name}: {} has no place for {}; they are not written",
                format.name(),
                lost.join(", ")
            ),
        );
    }
    if is_stdio(output) {
        let mut out = Stdout::new();
        luxel_io::encode_mesh(&mut out, mesh, *format, options)?;
        out.flush()?;
    } else {
        luxel_io::write_mesh(output, mesh, *format, options)?;
    }
    Ok(())
}

fn convert(a: &ConvertArgs, read: &MeshReadOptions, quiet: bool) -> anyhow::Result<()> {
    // Validate everything about the output before reading the input.
    let target = output_target(&a.output, a.to)?;
    let (_, file) = load(&a.input, read, quiet)?;
    let mut mesh: PolyMesh = file.mesh;
    if let Some(eps) = a.weld {
        mesh = luxel_geometry::weld::weld(&mesh, eps)?;
    }
    if a.triangulate {
        mesh = luxel_geometry::triangulate::triangulate(&mesh)?;
    }
    let options = MeshWriteOptions {
        ply: PlyWriteOptions {
            format: match a.ply_encoding {
                PlyEncodingArg::Binary => PlyFormat::BinaryLittleEndian,
                PlyEncodingArg::BinaryBe => PlyFormat::BinaryBigEndian,
                PlyEncodingArg::Ascii => PlyFormat::Ascii,
            },
            color_type: if a.ply_float_colors {
                PlyColorType::Float
            } else {
                PlyColorType::Uchar
            },
        },
    };
    write_output(&mesh, &a.output, &target, &options, quiet)
}
