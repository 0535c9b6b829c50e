//! Surface distance against known answers: identical meshes, parallel squares, a lifted
//! vertex (exact maxima and means, and a brute-force closest point over the same samples),
//! concentric icospheres (bounded by the tessellation), a small patch over a big square;
//! determinism across thread counts, exact power-of-two scaling, every error, and random
//! triangle soups.

use luxel_accel::closest::closest_point_on_triangle;
use luxel_accel::distance::MAX_SAMPLES;
use luxel_accel::{
    sample_surface, surface_distance, AccelError, DistanceError, DistanceOptions, DistanceStats,
    MeshId, SurfaceDistance,
};
use luxel_math::Point3;
use proptest::prelude::*;
use std::collections::HashMap;

type Mesh = (Vec<Point3>, Vec<[u32; 3]>);

fn opts(samples: usize, seed: u64) -> DistanceOptions {
    DistanceOptions { samples, seed }
}

/// The unit square `[0, 1]^2` at height `z`, as two triangles.
fn square(z: f32) -> Mesh {
    rect(0.0, 1.0, z)
}

/// The square `[lo, hi]^2` at height `z`, as two triangles.
fn rect(lo: f32, hi: f32, z: f32) -> Mesh {
    let pos = vec![
        Point3::new(lo, lo, z),
        Point3::new(hi, lo, z),
        Point3::new(hi, hi, z),
        Point3::new(lo, hi, z),
    ];
    (pos, vec![[0, 1, 2], [0, 2, 3]])
}

fn scaled((pos, tris): &Mesh, s: f32) -> Mesh {
    (
        pos.iter()
            .map(|p| Point3::new(p.x * s, p.y * s, p.z * s))
            .collect(),
        tris.clone(),
    )
}

/// An icosphere of radius `r`: the icosahedron with each triangle split in four `level`
/// times, vertices pushed onto the sphere (in f64).
fn icosphere(level: u32, r: f64) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    };
    for p in &mut v {
        *p = unit(*p);
    }
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<[f64; 3]>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (v[a as usize], v[b as usize]);
                v.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                (v.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    let pos = v
        .iter()
        .map(|p| Point3::new((p[0] * r) as f32, (p[1] * r) as f32, (p[2] * r) as f32))
        .collect();
    (pos, f)
}

fn distance(a: &Mesh, b: &Mesh, o: &DistanceOptions) -> SurfaceDistance {
    surface_distance(&a.0, &a.1, &b.0, &b.1, o).expect("valid meshes")
}

/// The directed statistics from `points` to mesh `to`, each closest point by looping over
/// all triangles; distances in f64 from the f32 points, as `surface_distance` computes them.
fn brute_stats(points: &[Point3], to: &Mesh) -> DistanceStats {
    let (mut sum, mut sum_sq, mut max) = (0.0f64, 0.0f64, 0.0f64);
    for &p in points {
        let mut best: Option<(f32, Point3)> = None;
        for &[a, b, c] in &to.1 {
            let [a, b, c] = [a, b, c].map(|i| to.0[i as usize]);
            let (q, _) = closest_point_on_triangle(p, a, b, c).expect("finite");
            let d2 = q.distance_squared(p);
            if best.is_none_or(|(b2, _)| d2 < b2) {
                best = Some((d2, q));
            }
        }
        let d = (best.expect("triangles").1.as_f64() - p.as_f64()).length();
        sum += d;
        sum_sq += d * d;
        max = max.max(d);
    }
    let n = points.len() as f64;
    DistanceStats {
        hausdorff: max,
        mean: sum / n,
        rms: (sum_sq / n).sqrt(),
        samples: points.len(),
    }
}

fn assert_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tolerance {tol})"
    );
}

fn assert_stats_close(what: &str, got: &DistanceStats, want: &DistanceStats, tol: f64) {
    assert_close(
        &format!("{what} hausdorff"),
        got.hausdorff,
        want.hausdorff,
        tol,
    );
    assert_close(&format!("{what} mean"), got.mean, want.mean, tol);
    assert_close(&format!("{what} rms"), got.rms, want.rms, tol);
    assert_eq!(got.samples, want.samples, "{what} samples");
}

/// The relations every result satisfies: `0 <= mean <= rms <= hausdorff` in each direction,
/// the pooled values from the directed ones.
fn check_consistent(d: &SurfaceDistance, samples: usize) {
    for s in [&d.a_to_b, &d.b_to_a] {
        assert_eq!(s.samples, samples);
        assert!(s.hausdorff.is_finite() && s.mean >= 0.0, "{d:?}");
        // Mean <= RMS <= max, up to the rounding of the sums.
        assert!(s.mean <= s.rms * (1.0 + 1e-12) + 1e-300, "{d:?}");
        assert!(s.rms <= s.hausdorff * (1.0 + 1e-12) + 1e-300, "{d:?}");
    }
    assert_eq!(d.hausdorff, d.a_to_b.hausdorff.max(d.b_to_a.hausdorff));
    let (lo, hi) = (
        d.a_to_b.mean.min(d.b_to_a.mean),
        d.a_to_b.mean.max(d.b_to_a.mean),
    );
    assert!(
        d.mean >= lo * (1.0 - 1e-12) && d.mean <= hi * (1.0 + 1e-12),
        "{d:?}"
    );
    let pooled_rms = ((d.a_to_b.rms.powi(2) + d.b_to_a.rms.powi(2)) / 2.0).sqrt();
    assert!(
        (d.rms - pooled_rms).abs() <= 1e-12 * pooled_rms.max(1e-300),
        "{d:?}"
    );
}

#[test]
fn identical_meshes_are_at_distance_zero() {
    for mesh in [
        square(0.0),
        icosphere(3, 1.0),
        scaled(&icosphere(2, 1.0), 250.0),
    ] {
        let extent = mesh.0.iter().fold(0.0f32, |m, p| {
            m.max(p.x.abs()).max(p.y.abs()).max(p.z.abs())
        });
        let d = distance(&mesh, &mesh, &opts(20_000, 3));
        check_consistent(&d, 20_000);
        // f32 rounding of the sample and of its projection, relative to the mesh's size.
        let tol = 1e-6 * f64::from(extent);
        assert!(d.hausdorff < tol, "{d:?}");
        assert!(d.mean < tol && d.rms < tol, "{d:?}");
    }
}

#[test]
fn parallel_squares_are_at_their_separation_everywhere() {
    for (dz, samples) in [(0.25f32, 10_000), (3.0, 1), (1e-3, 5000)] {
        let d = distance(&square(0.0), &square(dz), &opts(samples, 11));
        check_consistent(&d, samples);
        let dz = f64::from(dz);
        for (what, v) in [
            ("hausdorff", d.hausdorff),
            ("mean", d.mean),
            ("rms", d.rms),
            ("a_to_b hausdorff", d.a_to_b.hausdorff),
            ("a_to_b mean", d.a_to_b.mean),
            ("b_to_a rms", d.b_to_a.rms),
        ] {
            assert_close(what, v, dz, 1e-5 * dz.max(1.0));
        }
    }
}

/// The unit square at z = 0 (A) and the same square with its corner (1, 1) lifted to
/// height `h` (B), split along the diagonal through that corner. A point `(x, y, 0)` with
/// `y <= x` is at distance `h y / √(1 + h²)` from B's plane through the x axis, its foot
/// inside that triangle; a point `(x, y, h y)` of B is at distance `h y` from A. So the
/// directed maxima, at the corner, are `h / √(1 + h²)` and `h`, and with `y` distributed as
/// on the triangle `0 <= y <= x <= 1` (mean 1/3, mean square 1/6) the means are
/// `h / (3 √(1 + h²))` and `h / 3`, the RMS values `h / √(6 (1 + h²))` and `h / √6`.
#[test]
fn lifted_vertex_matches_the_exact_distances_and_brute_force() {
    let h = 0.3f64;
    let a = square(0.0);
    let mut b = square(0.0);
    b.0[2].z = h as f32;
    let n = 200_000;
    let o = opts(n, 5);
    let d = distance(&a, &b, &o);
    check_consistent(&d, n);

    // Same samples, closest points by brute force: the same numbers up to rounding.
    let from_a = sample_surface(&a.0, &a.1, MeshId::A, &o).unwrap();
    let from_b = sample_surface(&b.0, &b.1, MeshId::B, &o).unwrap();
    assert_eq!((from_a.len(), from_b.len()), (n, n));
    assert_stats_close("a_to_b", &d.a_to_b, &brute_stats(&from_a, &b), 1e-7);
    assert_stats_close("b_to_a", &d.b_to_a, &brute_stats(&from_b, &a), 1e-7);

    // The exact values. The sampled maximum is below the true one, and above it by no more
    // than rounding; no sample within 0.01 of the corner has probability exp(-n 0.01²).
    let k = (1.0 + h * h).sqrt();
    let max_ab = h / k;
    assert!(d.a_to_b.hausdorff <= max_ab + 1e-6 && d.a_to_b.hausdorff >= max_ab * 0.99);
    assert!(d.b_to_a.hausdorff <= h + 1e-6 && d.b_to_a.hausdorff >= h * 0.99);
    assert_eq!(d.hausdorff, d.b_to_a.hausdorff);
    // The means within five standard errors of the (unstratified) estimator: the standard
    // deviation of h y is h √(1/6 - 1/9).
    let se = 5.0 * h * (1.0f64 / 18.0).sqrt() / (n as f64).sqrt();
    assert_close("a_to_b mean", d.a_to_b.mean, h / (3.0 * k), se);
    assert_close("b_to_a mean", d.b_to_a.mean, h / 3.0, se);
    assert_close("a_to_b rms", d.a_to_b.rms, h / (6.0f64.sqrt() * k), se);
    assert_close("b_to_a rms", d.b_to_a.rms, h / 6.0f64.sqrt(), se);
    assert_close("mean", d.mean, (h / (3.0 * k) + h / 3.0) / 2.0, se);
}

/// Icospheres of radii 1 and 1.5 (the same tessellation scaled): every point of either
/// surface lies between the inscribed sphere of its polytope (radius `r c`, `c` the least
/// distance of a face plane from the centre over the circumradius) and the circumscribed one
/// (`r`), so every distance lies in `[1.5 c - 1, 1.5 - c]`.
#[test]
fn concentric_icospheres_are_at_the_radius_difference() {
    let (r1, r2) = (1.0, 1.5);
    let (inner, outer) = (icosphere(4, r1), icosphere(4, r2));
    let c = outer
        .1
        .iter()
        .map(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| outer.0[i as usize].as_f64());
            let n = (b - a).cross(c - a);
            (a - luxel_math::Point3d::ORIGIN).dot(n).abs() / n.length() / r2
        })
        .fold(1.0f64, f64::min);
    assert!(c > 0.998 && c < 1.0, "{c}");
    let (lo, hi) = (r2 * c - r1 - 1e-5, r2 - r1 * c + 1e-5);
    let d = distance(&inner, &outer, &opts(50_000, 2));
    check_consistent(&d, 50_000);
    for s in [&d.a_to_b, &d.b_to_a] {
        assert!(s.hausdorff <= hi, "{s:?} above {hi}");
        assert!(s.mean >= lo && s.rms <= hi, "{s:?} outside [{lo}, {hi}]");
    }
    assert_close("mean", d.mean, r2 - r1, hi - lo);
}

#[test]
fn results_are_identical_on_one_and_three_threads() {
    let a = icosphere(3, 1.0);
    let mut b = icosphere(2, 1.1);
    for p in &mut b.0 {
        p.x += 0.05 * p.y.sin();
    }
    // Several chunks of samples, and a last partial one.
    let o = opts(3 * 4096 + 123, 42);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (
                distance(&a, &b, &o),
                sample_surface(&b.0, &b.1, MeshId::B, &o),
            )
        })
    };
    let bits = |d: &SurfaceDistance| {
        [
            d.hausdorff,
            d.mean,
            d.rms,
            d.a_to_b.hausdorff,
            d.a_to_b.mean,
            d.a_to_b.rms,
            d.b_to_a.hausdorff,
            d.b_to_a.mean,
            d.b_to_a.rms,
        ]
        .map(f64::to_bits)
    };
    let (one, one_points) = run(1);
    let (three, three_points) = run(3);
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(one_points, three_points);
    check_consistent(&one, o.samples);
    // And another seed gives other samples.
    let other = distance(&a, &b, &opts(o.samples, 43));
    assert_ne!(bits(&one), bits(&other));
}

/// A small patch `[0.45, 0.55]^2` at height 0.01 over the unit square: every point of the
/// patch is 0.01 from the square, but the square's corners are `√(2 · 0.45² + 0.01²)` from the
/// patch.
#[test]
fn small_patch_over_big_square_is_asymmetric() {
    let patch = rect(0.45, 0.55, 0.01);
    let big = square(0.0);
    let o = opts(100_000, 8);
    let d = distance(&patch, &big, &o);
    check_consistent(&d, o.samples);
    for v in [d.a_to_b.hausdorff, d.a_to_b.mean, d.a_to_b.rms] {
        assert_close("a_to_b", v, 0.01, 1e-6);
    }
    let corner = (2.0 * 0.45f64 * 0.45 + 0.01 * 0.01).sqrt();
    assert!(d.b_to_a.hausdorff <= corner + 1e-6 && d.b_to_a.hausdorff >= corner - 0.01);
    assert_eq!(d.hausdorff, d.b_to_a.hausdorff);
    assert!(d.b_to_a.mean > 20.0 * d.a_to_b.mean, "{d:?}");
    let from_big = sample_surface(&big.0, &big.1, MeshId::B, &o).unwrap();
    assert_stats_close("b_to_a", &d.b_to_a, &brute_stats(&from_big, &patch), 1e-7);
}

/// Meshes spanning `2^±80` units are rescaled by an exact power of two before measuring:
/// the result is the unit-scale result times the scale, bit for bit.
#[test]
fn huge_and_tiny_meshes_scale_exactly() {
    let a = square(0.0);
    let mut b = square(0.1);
    b.0[2].z = 0.4;
    let o = opts(5000, 1);
    let unit = distance(&a, &b, &o);
    for k in [80, -80, 120, -120] {
        let s = 2f32.powi(k);
        let d = distance(&scaled(&a, s), &scaled(&b, s), &o);
        let s = f64::from(s);
        assert_eq!(d.hausdorff, unit.hausdorff * s, "2^{k}");
        assert_eq!(d.a_to_b.mean, unit.a_to_b.mean * s, "2^{k}");
        assert_eq!(d.b_to_a.rms, unit.b_to_a.rms * s, "2^{k}");
    }
}

/// A square `2^-40` wide at height `2^100` against the same square moved by half its width:
/// scaling the tiny extent up to unit size would take the height past `f32::MAX`, and
/// measuring as given underflows the `f32` closest-point test (a mean 40% off).
#[test]
fn tiny_mesh_far_from_the_origin_is_not_scaled_past_f32() {
    let (w, z) = (2f32.powi(-40), 2f32.powi(100));
    let a = rect(0.0, w, z);
    let mut b = a.clone();
    for p in &mut b.0 {
        p.x += w / 2.0;
    }
    let d = distance(&a, &b, &opts(20_000, 4));
    check_consistent(&d, 20_000);
    // Each square has a strip of width w / 2 beyond the other, at most w / 2 from it: the
    // maximum is approached from below; the mean is w / 8 (half of each square at mean
    // distance w / 4).
    let half = f64::from(w) / 2.0;
    for s in [&d.a_to_b, &d.b_to_a] {
        assert!(
            s.hausdorff <= half * (1.0 + 1e-6) && s.hausdorff >= half * 0.98,
            "{s:?}"
        );
        assert_close("mean", s.mean, half / 4.0, half * 0.01);
    }
}

#[test]
fn errors_name_the_mesh() {
    let good = square(0.0);
    let o = opts(100, 0);
    let run = |a: &Mesh, b: &Mesh, o: &DistanceOptions| {
        surface_distance(&a.0, &a.1, &b.0, &b.1, o).unwrap_err()
    };
    let empty: Mesh = (good.0.clone(), Vec::new());
    let none: Mesh = (Vec::new(), Vec::new());
    assert_eq!(
        run(&empty, &good, &o),
        DistanceError::NoTriangles { mesh: MeshId::A }
    );
    let e = run(&good, &none, &o);
    assert_eq!(e, DistanceError::NoTriangles { mesh: MeshId::B });
    assert_eq!(e.to_string(), "mesh B has no triangles");

    // All triangles degenerate: a point and a segment.
    let flat: Mesh = (
        vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 1.0, 1.0)],
        vec![[0, 0, 0], [0, 1, 1]],
    );
    assert_eq!(
        run(&flat, &good, &o),
        DistanceError::ZeroArea {
            mesh: MeshId::A,
            triangles: 2
        }
    );
    let e = run(&good, &flat, &o);
    assert_eq!(
        e,
        DistanceError::ZeroArea {
            mesh: MeshId::B,
            triangles: 2
        }
    );
    assert!(
        e.to_string().starts_with("mesh B has zero surface area"),
        "{e}"
    );

    let mut nan = square(0.0);
    nan.0[3].y = f32::NAN;
    let e = run(&nan, &good, &o);
    assert!(
        matches!(
            e,
            DistanceError::NonFinitePosition {
                mesh: MeshId::A,
                triangle: 1,
                vertex: 3,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("vertex 3"), "{e}");
    let mut inf = square(0.0);
    inf.0[0].z = f32::NEG_INFINITY;
    assert!(matches!(
        run(&good, &inf, &o),
        DistanceError::NonFinitePosition {
            mesh: MeshId::B,
            triangle: 0,
            vertex: 0,
            ..
        }
    ));
    // A NaN vertex no triangle uses is ignored.
    let mut unused = square(0.0);
    unused.0.push(Point3::new(f32::NAN, 0.0, 0.0));
    assert!(surface_distance(&unused.0, &unused.1, &good.0, &good.1, &o).is_ok());

    let mut out_of_range = square(0.0);
    out_of_range.1[1][2] = 9;
    let e = run(&good, &out_of_range, &o);
    assert_eq!(
        e,
        DistanceError::Mesh {
            mesh: MeshId::B,
            source: AccelError::IndexOutOfRange {
                triangle: 1,
                index: 9,
                count: 4
            }
        }
    );
    assert!(e.to_string().starts_with("mesh B: triangle 1"), "{e}");

    assert_eq!(
        run(&good, &good, &opts(0, 0)),
        DistanceError::InvalidSamples { samples: 0 }
    );
    if let Ok(too_many) = usize::try_from(MAX_SAMPLES + 1) {
        assert_eq!(
            run(&good, &good, &opts(too_many, 0)),
            DistanceError::InvalidSamples { samples: too_many }
        );
    }
    assert_eq!(
        sample_surface(&flat.0, &flat.1, MeshId::B, &o),
        Err(DistanceError::ZeroArea {
            mesh: MeshId::B,
            triangles: 2
        })
    );
}

/// Whether the test would call this mesh measurable: triangles, indices in range, the used
/// vertices finite, some triangle of positive area.
fn measurable((pos, tris): &Mesh) -> bool {
    let in_range = tris.iter().flatten().all(|&i| (i as usize) < pos.len());
    in_range
        && tris.iter().flatten().all(|&i| pos[i as usize].is_finite())
        && tris.iter().any(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| pos[i as usize].as_f64());
            (b - a).cross(c - a).length() > 0.0
        })
}

fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![20 => -4.0f32..4.0, 1 => Just(0.0f32), 1 => Just(f32::MAX)]
}

/// Three to eight finite vertices (in `[-4, 4]^3` scaled by 1, `1e-30`, `1e30` or `1e34`, with
/// zeros and `f32::MAX` now and then) and one to six triangles (mostly of three distinct
/// vertices); then one time in four a defect: an index out of range, a NaN or infinite
/// vertex, no triangles, or all vertices at one point.
fn soup() -> impl Strategy<Value = Mesh> {
    let vertices = prop::collection::vec((coordinate(), coordinate(), coordinate()), 3..9);
    let scale = prop_oneof![6 => Just(1.0f32), 1 => Just(1e-30), 1 => Just(1e30), 1 => Just(1e34)];
    let defect = (0..24u8, any::<prop::sample::Index>(), any::<usize>());
    (vertices, scale, defect).prop_flat_map(|(p, s, (defect, which, corner))| {
        let n = p.len() as u32;
        let pos: Vec<Point3> = p
            .into_iter()
            .map(|(x, y, z)| Point3::new(x * s, y * s, z * s).min(Point3::splat(f32::MAX)))
            .collect();
        let distinct = prop::sample::subsequence((0..n).collect::<Vec<_>>(), 3)
            .prop_map(|v| [v[0], v[1], v[2]]);
        let triangle = prop_oneof![3 => distinct, 1 => prop::array::uniform3(0..n)];
        let tris = prop::collection::vec(triangle, 1..7);
        (Just(pos), tris).prop_map(move |(mut pos, mut tris)| {
            let k = which.index(tris.len());
            let v = tris[k][corner % 3] as usize;
            match defect {
                0 => tris[k][corner % 3] = n,
                1 => tris[k][corner % 3] = u32::MAX,
                2 => pos[v].y = f32::NAN,
                3 => pos[v].z = f32::NEG_INFINITY,
                4 => tris.clear(),
                5 => pos.iter_mut().for_each(|p| *p = Point3::new(1.0, 2.0, 3.0)),
                _ => {}
            }
            (pos, tris)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random small soups, with huge, tiny and zero coordinates, some with a defect: a
    /// result exactly when both meshes are measurable, and then a consistent one; otherwise
    /// an error naming the first mesh that is not.
    #[test]
    fn random_soups_give_consistent_results_or_errors(
        a in soup(),
        b in soup(),
        samples in 1usize..300,
        seed in any::<u64>(),
    ) {
        let o = opts(samples, seed);
        match surface_distance(&a.0, &a.1, &b.0, &b.1, &o) {
            Ok(d) => {
                prop_assert!(measurable(&a) && measurable(&b));
                check_consistent(&d, samples);
                let points = sample_surface(&a.0, &a.1, MeshId::A, &o).unwrap();
                prop_assert!(points.iter().all(|p| p.is_finite()));
            }
            Err(e) => {
                prop_assert!(!(measurable(&a) && measurable(&b)), "{e}");
                let failing = if measurable(&a) { MeshId::B } else { MeshId::A };
                let named = match e {
                    DistanceError::Mesh { mesh, .. }
                    | DistanceError::NoTriangles { mesh }
                    | DistanceError::ZeroArea { mesh, .. }
                    | DistanceError::NonFinitePosition { mesh, .. } => mesh,
                    other => panic!("unexpected error {other:?}"),
                };
                prop_assert_eq!(named, failing);
            }
        }
    }
}
