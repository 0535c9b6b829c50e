//! `luxel raycast` and `luxel bench accel`: ray queries against a mesh from the command line.

use crate::{usage, warn, Stdout};
use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use luxel_accel::{Accel, AccelKind, AnyAccel, Hit, Ray, RayQuery, Triangles};
use luxel_io::npy::{NpyArray, NpyData};
use luxel_io::MeshReadOptions;
use luxel_math::{Bounds3, Point3, Vector3};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The `--accel` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum AccelArg {
    /// Binary BVH, binned SAH.
    Bvh,
    /// 8-wide BVH (the fastest).
    WideBvh,
    /// SAH KD-tree.
    Kdtree,
    /// Uniform grid, 3D-DDA.
    Grid,
    /// Octree.
    Octree,
    /// Every ray against every triangle.
    Brute,
}

impl From<AccelArg> for AccelKind {
    fn from(a: AccelArg) -> Self {
        match a {
            AccelArg::Bvh => AccelKind::Bvh,
            AccelArg::WideBvh => AccelKind::WideBvh,
            AccelArg::Kdtree => AccelKind::KdTree,
            AccelArg::Grid => AccelKind::Grid,
            AccelArg::Octree => AccelKind::Octree,
            AccelArg::Brute => AccelKind::Brute,
        }
    }
}

#[derive(Args, Debug)]
pub(crate) struct RaycastArgs {
    /// The mesh (.obj or .ply); polygons are triangulated in face order.
    mesh: PathBuf,
    /// Rays: an N×6 (origin, direction) or N×8 (..., t_min, t_max) float32 .npy array.
    rays: PathBuf,
    /// Output .npz with arrays t (float32, inf on a miss), prim (int64, -1 on a miss), u, v
    /// (float32 barycentrics of the triangle's second and third vertices).
    #[arg(short, long)]
    output: PathBuf,
    /// The acceleration structure.
    #[arg(long, value_enum, default_value = "wide-bvh")]
    accel: AccelArg,
    /// Report whichever hit is found first (occlusion), not the closest.
    #[arg(long)]
    any_hit: bool,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
}

/// The kinds of ray sets `bench accel` casts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum RayKind {
    /// Pinhole camera rays framing the mesh (coherent), closest hit.
    Camera,
    /// Origins uniform in the bounding box, directions uniform (incoherent), closest hit.
    Random,
    /// From surface points to a light above the mesh, any hit (occlusion).
    Shadow,
}

#[derive(Args, Debug)]
pub(crate) struct BenchAccelArgs {
    /// The mesh (.obj or .ply).
    mesh: PathBuf,
    /// Number of rays.
    #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    rays: u64,
    /// Which rays to cast.
    #[arg(long, value_enum, default_value = "camera")]
    kind: RayKind,
    /// Threads for the all-threads measurement (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// Accelerators to measure (comma-separated; default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    accel: Vec<AccelArg>,
    /// Runs of each measurement; the median is reported. Runs go in rounds (each round
    /// builds or casts every accelerator once), so that the accelerators' ratios hold on a
    /// noisy machine.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    repeat: u32,
    /// Seed of the ray set.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON: one object per accelerator.
    #[arg(long)]
    json: bool,
    /// Also write the rays cast as an N×8 float32 .npy (origin, direction, t_min, t_max), for
    /// casting the same rays with other tools.
    #[arg(long, value_name = "RAYS.npy")]
    write_rays: Option<PathBuf>,
}

/// Brute force casts at most this many rays in `bench accel` (it is O(n) per ray).
const BRUTE_RAY_CAP: usize = 10_000;

/// The mesh as triangles: positions and index triples in face order (polygons triangulated).
fn load_triangles(
    path: &Path,
    read: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<(Vec<Point3>, Vec<[u32; 3]>)> {
    let (_, file) = crate::load(path, read, quiet)?;
    let mesh = luxel_geometry::triangulate(&file.mesh)?;
    let indices: Vec<[u32; 3]> = mesh
        .corner_positions()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Ok((mesh.positions().to_vec(), indices))
}

/// A pool of `threads` workers (all cores when `None`).
fn pool(threads: Option<u16>) -> anyhow::Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(usize::from(t));
    }
    b.build().context("cannot start worker threads")
}

fn check_output_path(path: &Path, ext: &str) -> anyhow::Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some(ext) {
        bail!(usage(format!(
            "{}: the output must be a .{ext} file",
            path.display()
        )));
    }
    crate::check_output_folder(path)
}

/// Rays from an N×6 or N×8 array of float32 (float64 is accepted and rounded).
fn rays_from_array(path: &Path, a: NpyArray) -> anyhow::Result<Vec<RayQuery>> {
    let (shape, data) = a.into_parts();
    let shape = &shape[..];
    let cols = match shape {
        [_, c @ (6 | 8)] => *c,
        _ => bail!(
            "{}: expected an N×6 (origin, direction) or N×8 (origin, direction, t_min, t_max) \
             array, found shape {shape:?}",
            path.display()
        ),
    };
    let values: Vec<f32> = match data {
        NpyData::F32(v) => v,
        NpyData::F64(v) => v.iter().map(|&x| x as f32).collect(),
        other => bail!(
            "{}: expected float32 rays, found {}",
            path.display(),
            other.dtype().name()
        ),
    };
    Ok(values
        .chunks_exact(cols)
        .map(|r| {
            let ray = Ray::new(
                Point3::new(r[0], r[1], r[2]),
                Vector3::new(r[3], r[4], r[5]),
            );
            if cols == 8 {
                RayQuery::with_range(ray, r[6], r[7])
            } else {
                RayQuery::new(ray)
            }
        })
        .collect())
}

/// Why a query can have no hit, for the warning about invalid rows.
fn invalid_reason(q: &RayQuery) -> Option<&'static str> {
    if !q.ray.origin.is_finite() {
        Some("the origin is not finite")
    } else if !q.ray.dir.is_finite() {
        Some("the direction is not finite")
    } else if q.ray.dir.abs().max_component() > luxel_accel::MAX_DIR_COMPONENT {
        Some("a direction component is beyond 2^125")
    } else if !q.ray.is_valid() {
        Some("the direction is zero")
    } else if q.t_min.is_nan() || q.t_max.is_nan() {
        Some("t_min or t_max is NaN")
    } else if q.t_min > q.t_max {
        Some("t_min > t_max")
    } else {
        None
    }
}

pub(crate) fn raycast(a: &RaycastArgs, read: &MeshReadOptions, quiet: bool) -> anyhow::Result<()> {
    check_output_path(&a.output, "npz")?;
    let pool = pool(a.threads)?;
    let array = luxel_io::npy::read_npy_file(&a.rays)?;
    let queries = rays_from_array(&a.rays, array)?;
    let invalid: Vec<(usize, &str)> = queries
        .iter()
        .enumerate()
        .filter_map(|(i, q)| invalid_reason(q).map(|r| (i, r)))
        .collect();
    if let Some(&(row, reason)) = invalid.first() {
        warn(
            quiet,
            &format!(
                "{}: {} of {} rays cannot hit anything and report misses (first: row {row}: \
                 {reason})",
                a.rays.display(),
                invalid.len(),
                queries.len()
            ),
        );
    }
    let (positions, indices) = load_triangles(&a.mesh, read, quiet)?;
    let tris = Triangles::new(&positions, &indices)?;
    let hits = pool.install(|| -> anyhow::Result<Vec<Option<Hit>>> {
        let accel = AnyAccel::build(a.accel.into(), tris)?;
        Ok(if a.any_hit {
            accel.any_hits(&queries)
        } else {
            accel.closest_hits(&queries)
        })
    })?;
    let n = hits.len();
    let mut t = Vec::with_capacity(n);
    let mut prim = Vec::with_capacity(n);
    let mut u = Vec::with_capacity(n);
    let mut v = Vec::with_capacity(n);
    for h in &hits {
        match h {
            Some(h) => {
                t.push(h.t);
                prim.push(i64::from(h.prim));
                u.push(h.u);
                v.push(h.v);
            }
            None => {
                t.push(f32::INFINITY);
                prim.push(-1);
                u.push(0.0);
                v.push(0.0);
            }
        }
    }
    let arr = |d: NpyData| NpyArray::new(vec![n], d);
    let (t, prim, u, v) = (
        arr(NpyData::F32(t))?,
        arr(NpyData::I64(prim))?,
        arr(NpyData::F32(u))?,
        arr(NpyData::F32(v))?,
    );
    luxel_io::npz::write_npz_file(
        &a.output,
        &[("t", &t), ("prim", &prim), ("u", &u), ("v", &v)],
    )?;
    Ok(())
}

/// One accelerator's measurements.
#[derive(Debug, serde::Serialize)]
struct BenchRow {
    accel: &'static str,
    build_ms: f64,
    memory_bytes: usize,
    mrays_1_thread: f64,
    mrays_all_threads: f64,
    threads: usize,
    rays: usize,
    hits: usize,
    nodes: usize,
    leaves: usize,
    max_depth: usize,
    references: usize,
    mean_leaf_size: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub(crate) fn bench_accel(
    a: &BenchAccelArgs,
    read: &MeshReadOptions,
    quiet: bool,
) -> anyhow::Result<()> {
    if let Some(p) = &a.write_rays {
        check_output_path(p, "npy")?;
    }
    let all = pool(a.threads)?;
    let one = pool(Some(1))?;
    let (positions, indices) = load_triangles(&a.mesh, read, quiet)?;
    let tris = Triangles::new(&positions, &indices)?;
    let bounds = positions
        .iter()
        .fold(Bounds3::EMPTY, |b, &p| b.union_point(p));
    let n = usize::try_from(a.rays).unwrap_or(usize::MAX);
    let queries = all.install(|| match a.kind {
        RayKind::Camera => luxel_accel::raygen::camera_rays(bounds, n, a.seed),
        RayKind::Random => luxel_accel::raygen::random_rays(bounds, n, a.seed),
        RayKind::Shadow => luxel_accel::raygen::shadow_rays(&tris, n, a.seed),
    });
    if queries.is_empty() {
        bail!(
            "{}: the mesh has no triangles to cast rays at",
            a.mesh.display()
        );
    }
    if let Some(p) = &a.write_rays {
        let flat: Vec<f32> = queries
            .iter()
            .flat_map(|q| {
                let (o, d) = (q.ray.origin, q.ray.dir);
                [o.x, o.y, o.z, d.x, d.y, d.z, q.t_min, q.t_max]
            })
            .collect();
        let arr = NpyArray::new(vec![queries.len(), 8], NpyData::F32(flat))?;
        luxel_io::npy::write_npy_file(p, &arr)?;
    }
    let kinds: Vec<AccelKind> = if a.accel.is_empty() {
        AccelKind::ALL.to_vec()
    } else {
        a.accel.iter().map(|&k| k.into()).collect()
    };
    let any = a.kind == RayKind::Shadow;
    // Builds and casts are interleaved in rounds (each round builds or casts every
    // accelerator once), so that a slow spell of the machine falls on all of them alike
    // and their ratios hold even where the absolute numbers move.
    let mut build_ms = vec![Vec::new(); kinds.len()];
    let mut accels: Vec<Option<AnyAccel<Triangles<'_>>>> = kinds.iter().map(|_| None).collect();
    for _ in 0..a.repeat {
        for (i, &kind) in kinds.iter().enumerate() {
            if !quiet {
                let _ = writeln!(std::io::stderr(), "bench: building {kind}...");
            }
            // The previous build is dropped first, so that only one copy is held.
            accels[i] = None;
            let start = Instant::now();
            let built = all.install(|| AnyAccel::build(kind, tris))?;
            build_ms[i].push(start.elapsed().as_secs_f64() * 1e3);
            accels[i] = Some(built);
        }
    }
    let accels: Vec<AnyAccel<Triangles<'_>>> = accels
        .into_iter()
        .map(|b| b.expect("repeat >= 1"))
        .collect();
    let rays_of = |kind: AccelKind| {
        if kind == AccelKind::Brute {
            &queries[..queries.len().min(BRUTE_RAY_CAP)]
        } else {
            &queries[..]
        }
    };
    // One result buffer for every run, so that runs time the queries, not the allocation
    // and first-touch page faults of a fresh 20 MB vector.
    let mut out = vec![None; queries.len()];
    let mut cast = |p: &rayon::ThreadPool, label: &str| -> Vec<(f64, usize)> {
        let mut times = vec![Vec::new(); kinds.len()];
        let mut hits = vec![0; kinds.len()];
        for _ in 0..a.repeat {
            for (i, (&kind, accel)) in kinds.iter().zip(&accels).enumerate() {
                if !quiet {
                    let _ = writeln!(std::io::stderr(), "bench: casting {kind} ({label})...");
                }
                let qs = rays_of(kind);
                let out = &mut out[..qs.len()];
                let start = Instant::now();
                p.install(|| {
                    if any {
                        accel.any_hits_into(qs, out);
                    } else {
                        accel.closest_hits_into(qs, out);
                    }
                });
                times[i].push(start.elapsed().as_secs_f64());
                hits[i] = out.iter().filter(|h| h.is_some()).count();
            }
        }
        times
            .into_iter()
            .zip(&kinds)
            .zip(hits)
            .map(|((t, &kind), h)| (rays_of(kind).len() as f64 / median(t) / 1e6, h))
            .collect()
    };
    let m1 = cast(&one, "1 thread");
    let mall = cast(&all, "all threads");
    let mut rows = Vec::new();
    for (i, (&kind, accel)) in kinds.iter().zip(&accels).enumerate() {
        let s = accel.stats();
        rows.push(BenchRow {
            accel: kind.name(),
            build_ms: median(build_ms[i].clone()),
            memory_bytes: s.memory_bytes,
            mrays_1_thread: m1[i].0,
            mrays_all_threads: mall[i].0,
            threads: all.current_num_threads(),
            rays: rays_of(kind).len(),
            hits: m1[i].1,
            nodes: s.nodes,
            leaves: s.leaves,
            max_depth: s.max_depth,
            references: s.references,
            mean_leaf_size: s.mean_leaf_size(),
        });
    }
    let mut out = Stdout::new();
    if a.json {
        serde_json::to_writer_pretty(&mut out, &rows)?;
        writeln!(out)?;
    } else {
        writeln!(
            out,
            "{}: {} triangles, {} {} rays{}",
            a.mesh.display(),
            indices.len(),
            queries.len(),
            match a.kind {
                RayKind::Camera => "camera",
                RayKind::Random => "random",
                RayKind::Shadow => "shadow (any hit)",
            },
            if kinds_has_brute(&rows) {
                format!(" (brute: the first {BRUTE_RAY_CAP})")
            } else {
                String::new()
            }
        )?;
        writeln!(
            out,
            "{:<9} {:>9} {:>10} {:>9} {:>6} {:>6} {:>10} {:>12}",
            "accel",
            "build ms",
            "memory MB",
            "nodes",
            "depth",
            "leaf",
            "Mrays/s 1t",
            format!("Mrays/s {}t", rows.first().map_or(0, |r| r.threads))
        )?;
        for r in &rows {
            writeln!(
                out,
                "{:<9} {:>9.1} {:>10.2} {:>9} {:>6} {:>6.2} {:>10.2} {:>12.2}",
                r.accel,
                r.build_ms,
                r.memory_bytes as f64 / 1e6,
                r.nodes,
                r.max_depth,
                r.mean_leaf_size,
                r.mrays_1_thread,
                r.mrays_all_threads
            )?;
        }
    }
    out.flush()?;
    Ok(())
}

fn kinds_has_brute(rows: &[BenchRow]) -> bool {
    rows.iter().any(|r| r.accel == "brute")
}
