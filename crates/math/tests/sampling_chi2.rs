//! Chi-square goodness-of-fit tests of every warp in `luxel_math::sampling` against its pdf
//! (the method of Mitsuba 3's `test_chi2` and pbrt-v3's `Chi2Test`).
//!
//! Each test draws [`SAMPLES`] samples from the luxel [`Rng`] with a fixed seed, bins them on
//! a grid whose cells have exactly known measure, and compares the counts with the pdf
//! integrated over each cell. The family-wise significance is [`ALPHA`] over the
//! [`NUM_TESTS`] tests that should pass (Šidák correction). The negative tests at the end
//! prove that the test can fail: a wrong pdf must be rejected at the same level.

use core::f64::consts::TAU;

use luxel_math::sampling::{
    cosine_hemisphere_pdf, sample_cosine_hemisphere, sample_uniform_disk_concentric,
    sample_uniform_hemisphere, sample_uniform_sphere, sample_uniform_triangle, uniform_disk_pdf,
    uniform_hemisphere_pdf, uniform_sphere_pdf, uniform_triangle_pdf,
};
use luxel_math::{Point2, Rng, Vector3};
use luxel_testkit::{Chi2Result, DirectionHistogram, Histogram2d, SphereDomain};

/// Samples per test: enough to reject a wrong pdf decisively, few enough for a fast debug
/// build.
const SAMPLES: u32 = 1_000_000;
/// Family-wise significance level.
const ALPHA: f64 = 0.01;
/// Tests in this file that must pass: sphere, hemisphere, cosine hemisphere, disk, triangle.
const NUM_TESTS: usize = 5;
/// Seed of every test; each test uses its own stream.
const SEED: u64 = 0x5eed;
/// Grid resolution in `cos theta` and `phi` for directions (800 cells, ~1250 samples each).
const N_COS_THETA: usize = 20;
const N_PHI: usize = 40;

fn draws(stream: u64) -> impl Iterator<Item = Point2> {
    let mut rng = Rng::new(SEED, stream);
    (0..SAMPLES).map(move |_| rng.uniform_2d())
}

fn dir64(d: Vector3) -> [f64; 3] {
    [f64::from(d.x), f64::from(d.y), f64::from(d.z)]
}

fn direction_test(
    domain: SphereDomain,
    stream: u64,
    warp: fn(Point2) -> Vector3,
    pdf: impl Fn([f64; 3]) -> f64,
) -> Chi2Result {
    let mut hist = DirectionHistogram::new(domain, N_COS_THETA, N_PHI);
    for u in draws(stream) {
        hist.add(dir64(warp(u)));
    }
    let expected = hist.expected_counts(pdf);
    hist.chi2_test(&expected, ALPHA, NUM_TESTS)
}

#[test]
fn uniform_sphere_matches_its_pdf() {
    let pdf = f64::from(uniform_sphere_pdf());
    direction_test(SphereDomain::Sphere, 1, sample_uniform_sphere, |_| pdf)
        .verdict()
        .unwrap();
}

#[test]
fn uniform_hemisphere_matches_its_pdf() {
    let pdf = f64::from(uniform_hemisphere_pdf());
    direction_test(
        SphereDomain::Hemisphere,
        2,
        sample_uniform_hemisphere,
        |_| pdf,
    )
    .verdict()
    .unwrap();
}

/// The cosine pdf evaluated through the luxel function, in `f64` for the integrator.
fn cosine_pdf(d: [f64; 3]) -> f64 {
    #[allow(clippy::cast_possible_truncation)]
    let cos_theta = d[2] as f32;
    f64::from(cosine_hemisphere_pdf(cos_theta))
}

#[test]
fn cosine_hemisphere_matches_its_pdf() {
    direction_test(
        SphereDomain::Hemisphere,
        3,
        sample_cosine_hemisphere,
        cosine_pdf,
    )
    .verdict()
    .unwrap();
}

/// Polar coordinates `(r, phi)` of a disk point, `phi` in `[0, 2 pi)`.
fn polar(p: Point2) -> (f64, f64) {
    let (x, y) = (f64::from(p.x), f64::from(p.y));
    let mut phi = y.atan2(x);
    if phi < 0.0 {
        phi += TAU;
    }
    if phi >= TAU {
        phi = 0.0;
    }
    (x.hypot(y), phi)
}

fn disk_histogram(stream: u64, warp: impl Fn(Point2) -> Point2) -> Histogram2d {
    // A polar grid: 20 rings by 40 sectors. Points outside the unit disk fall outside it.
    let mut hist = Histogram2d::new(20, 40, [0.0, 1.0], [0.0, TAU]);
    for u in draws(stream) {
        let (r, phi) = polar(warp(u));
        hist.add(r, phi);
    }
    hist
}

#[test]
fn concentric_disk_matches_its_pdf() {
    let hist = disk_histogram(4, sample_uniform_disk_concentric);
    // The ring sector [r0, r1] x [phi0, phi1] has area (r1^2 - r0^2) / 2 * (phi1 - phi0).
    let pdf = f64::from(uniform_disk_pdf());
    let expected =
        hist.expected_counts(|r, phi| pdf * (r[1] * r[1] - r[0] * r[0]) / 2.0 * (phi[1] - phi[0]));
    hist.chi2_test(&expected, ALPHA, NUM_TESTS)
        .verdict()
        .unwrap();
}

/// Cells of the triangle histogram along each barycentric axis.
const N_TRI: usize = 30;

fn triangle_histogram(stream: u64, warp: impl Fn(Point2) -> [f32; 3]) -> Histogram2d {
    // Barycentrics (b0, b1) of a uniform point on any triangle are uniform on the reference
    // triangle b0, b1 >= 0, b0 + b1 <= 1, because barycentric coordinates are affine.
    let mut hist = Histogram2d::new(N_TRI, N_TRI, [0.0, 1.0], [0.0, 1.0]);
    for u in draws(stream) {
        let b = warp(u);
        hist.add(f64::from(b[0]), f64::from(b[1]));
    }
    hist
}

/// Expected counts of a uniform density over the reference triangle, exact: the diagonal
/// `b0 + b1 = 1` passes through grid vertices, so each cell is inside (full area), cut in
/// half along its diagonal, or outside.
fn triangle_expected(hist: &Histogram2d) -> Vec<f64> {
    // The reference triangle has area 1/2.
    let pdf = f64::from(uniform_triangle_pdf(0.5));
    let n = f64::from(SAMPLES);
    let h = 1.0 / f64::from(u32::try_from(N_TRI).unwrap_or(1));
    assert_eq!(hist.nx(), N_TRI);
    let mut expected = Vec::with_capacity(N_TRI * N_TRI);
    for j in 0..N_TRI {
        for i in 0..N_TRI {
            let area = match (i + j + 1).cmp(&N_TRI) {
                std::cmp::Ordering::Less => h * h,
                std::cmp::Ordering::Equal => h * h / 2.0,
                std::cmp::Ordering::Greater => 0.0,
            };
            expected.push(n * pdf * area);
        }
    }
    expected
}

#[test]
fn uniform_triangle_matches_its_pdf() {
    let hist = triangle_histogram(5, sample_uniform_triangle);
    let expected = triangle_expected(&hist);
    assert!((expected.iter().sum::<f64>() - f64::from(SAMPLES)).abs() < 1e-6);
    hist.chi2_test(&expected, ALPHA, NUM_TESTS)
        .verdict()
        .unwrap();
}

/// The total probability a histogram assigns to a pdf: the sum of its expected counts for
/// a single sample.
fn total_probability(domain: SphereDomain, pdf: impl Fn([f64; 3]) -> f64) -> f64 {
    let mut hist = DirectionHistogram::new(domain, N_COS_THETA, N_PHI);
    hist.add([0.0, 0.0, 1.0]);
    hist.expected_counts(pdf).iter().sum()
}

#[test]
fn pdfs_integrate_to_one_over_their_domain() {
    // A check of the harness itself, and of the pdf functions' normalization.
    let sphere = f64::from(uniform_sphere_pdf());
    let hemisphere = f64::from(uniform_hemisphere_pdf());
    for (name, total) in [
        (
            "sphere",
            total_probability(SphereDomain::Sphere, |_| sphere),
        ),
        (
            "hemisphere",
            total_probability(SphereDomain::Hemisphere, |_| hemisphere),
        ),
        (
            "cosine",
            total_probability(SphereDomain::Hemisphere, cosine_pdf),
        ),
    ] {
        assert!((total - 1.0).abs() < 1e-6, "{name}: {total}");
    }
}

// Negative tests: the chi-square test must be able to reject.

#[test]
fn uniform_hemisphere_is_rejected_as_cosine_distributed() {
    let result = direction_test(
        SphereDomain::Hemisphere,
        6,
        sample_uniform_hemisphere,
        cosine_pdf,
    );
    let msg = result.verdict().unwrap_err();
    assert!(msg.contains("rejected"), "{msg}");
}

#[test]
fn naive_triangle_map_is_rejected_as_uniform() {
    // (b0, b1) = (u.x, (1 - u.x) u.y) crowds samples towards b0 = 1, a classic mistake.
    let naive = |u: Point2| [u.x, (1.0 - u.x) * u.y, (1.0 - u.x) * (1.0 - u.y)];
    let hist = triangle_histogram(7, naive);
    let msg = hist
        .chi2_test(&triangle_expected(&hist), ALPHA, NUM_TESTS)
        .verdict()
        .unwrap_err();
    assert!(msg.contains("rejected"), "{msg}");
}

#[test]
fn naive_disk_map_is_rejected_as_uniform() {
    // r = u.x without the square root puts too many samples near the centre.
    let naive = |u: Point2| {
        let (s, c) = (core::f32::consts::TAU * u.y).sin_cos();
        Point2::new(u.x * c, u.x * s)
    };
    let hist = disk_histogram(8, naive);
    let pdf = f64::from(uniform_disk_pdf());
    let expected =
        hist.expected_counts(|r, phi| pdf * (r[1] * r[1] - r[0] * r[0]) / 2.0 * (phi[1] - phi[0]));
    assert!(hist
        .chi2_test(&expected, ALPHA, NUM_TESTS)
        .verdict()
        .is_err());
}
