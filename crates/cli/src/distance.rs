//! `luxel mesh distance`: symmetric surface distance between two meshes.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use luxel_accel::{surface_distance, DistanceOptions, DistanceStats};
use luxel_geometry::TriMesh;
use luxel_io::MeshReadOptions;

use crate::{load, usage, Stdout};

#[derive(Args, Debug)]
pub(crate) struct DistanceArgs {
    /// The first mesh (.obj or .ply).
    a: PathBuf,
    /// The second mesh (.obj or .ply).
    b: PathBuf,
    /// Sample points on each surface (area-uniform, stratified).
    #[arg(long, default_value_t = 1_000_000, value_name = "N")]
    samples: usize,
    /// Seed of the sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON: hausdorff, mean, rms, and the same for a_to_b and b_to_a.
    #[arg(long)]
    json: bool,
}

fn stats_json(s: &DistanceStats) -> String {
    format!(
        "{{\"hausdorff\": {:e}, \"mean\": {:e}, \"rms\": {:e}, \"samples\": {}}}",
        s.hausdorff, s.mean, s.rms, s.samples
    )
}

pub(crate) fn distance(
    a: &DistanceArgs,
    read: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    if a.samples == 0 || a.samples as u64 > luxel_accel::distance::MAX_SAMPLES {
        return Err(usage(format!(
            "--samples must be between 1 and {}, not {}",
            luxel_accel::distance::MAX_SAMPLES,
            a.samples
        )));
    }
    let (name_a, file_a) = load(&a.a, read, quiet)?;
    let (name_b, file_b) = load(&a.b, read, quiet)?;
    let tri = |name: &str, m: &luxel_geometry::PolyMesh| {
        TriMesh::from_poly(m).map_err(|e| anyhow::anyhow!("{name}: {e}"))
    };
    let (ta, tb) = (tri(&name_a, &file_a.mesh)?, tri(&name_b, &file_b.mesh)?);
    let show = !quiet && std::io::stderr().is_terminal();
    if show {
        let _ = write!(
            std::io::stderr(),
            "distance: measuring {} samples on each mesh... ",
            a.samples
        );
    }
    let start = Instant::now();
    let options = DistanceOptions {
        samples: a.samples,
        seed: a.seed,
    };
    let d = surface_distance(
        ta.positions(),
        ta.indices(),
        tb.positions(),
        tb.indices(),
        &options,
    )
    .map_err(|e| {
        let s = e.to_string();
        let s = s
            .replacen("mesh A", &name_a, 1)
            .replacen("mesh B", &name_b, 1);
        anyhow::anyhow!("{s}")
    })?;
    if show {
        let _ = writeln!(std::io::stderr(), "{:.2} s", start.elapsed().as_secs_f64());
    }
    let mut o = Stdout::new();
    if a.json {
        writeln!(
            o,
            "{{\"hausdorff\": {:e}, \"mean\": {:e}, \"rms\": {:e}, \"a_to_b\": {}, \"b_to_a\": {}}}",
            d.hausdorff,
            d.mean,
            d.rms,
            stats_json(&d.a_to_b),
            stats_json(&d.b_to_a)
        )?;
    } else {
        writeln!(
            o,
            "{:<10} {:>14} {:>14} {:>14}",
            "", "hausdorff", "mean", "rms"
        )?;
        for (label, s) in [("a to b", &d.a_to_b), ("b to a", &d.b_to_a)] {
            writeln!(
                o,
                "{label:<10} {:>14.6e} {:>14.6e} {:>14.6e}",
                s.hausdorff, s.mean, s.rms
            )?;
        }
        writeln!(
            o,
            "{:<10} {:>14.6e} {:>14.6e} {:>14.6e}",
            "both", d.hausdorff, d.mean, d.rms
        )?;
    }
    o.flush()?;
    Ok(())
}
