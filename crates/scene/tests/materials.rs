//! Every material's sampling against its own pdf (chi-square), its weights against eval/pdf,
//! its energy against the analytic albedo (white furnaces), reciprocity, and its values
//! against Mitsuba 3's (tests/data/mitsuba_bsdf.txt).

use luxel_math::sampling::sample_uniform_hemisphere;
use luxel_math::{Point2, Rgb, Rng, Vector3};
use luxel_scene::{
    metal, Conductor, Dielectric, Diffuse, Distribution, FresnelModel, Material, Microfacet,
    Mirror, Plastic, RoughConductor, RoughDielectric, METAL_NAMES,
};
use luxel_testkit::{DirectionHistogram, SphereDomain};

const SAMPLES: u32 = 500_000;
const ALPHA: f64 = 0.01;
/// Chi-square tests of the rough conductor: 2 distributions × (isotropic, anisotropic) × 3
/// roughness values × 3 incident angles.
const CHI2_ROUGH_CONDUCTOR: usize = 36;
/// Chi-square tests of the rough dielectric on each side (the same grid).
const CHI2_ROUGH_DIELECTRIC_SIDE: usize = 36;
/// Chi-square tests of plastic: 2 plastics × 3 incident angles.
const CHI2_PLASTIC: usize = 6;
/// Chi-square tests in this file that must pass: the diffuse one per incident angle (3), the
/// rough materials', plastic's, and the positive control of the negative tests (1).
const NUM_TESTS: usize =
    3 + CHI2_ROUGH_CONDUCTOR + 2 * CHI2_ROUGH_DIELECTRIC_SIDE + CHI2_PLASTIC + 1;

fn dir64(d: Vector3) -> [f64; 3] {
    [f64::from(d.x), f64::from(d.y), f64::from(d.z)]
}

fn incident(cos_theta: f32) -> Vector3 {
    let s = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vector3::new(s, 0.0, cos_theta)
}

fn diffuse() -> Material {
    Material::Diffuse(Diffuse {
        reflectance: Rgb::new(0.8, 0.5, 0.2),
    })
}

#[test]
fn diffuse_sampling_follows_its_pdf_at_every_incident_angle() {
    let m = diffuse();
    for (stream, cos_i) in [(1u64, 1.0f32), (2, 0.5), (3, 0.05)] {
        let wi = incident(cos_i);
        let mut rng = Rng::new(7, stream);
        let mut hist = DirectionHistogram::new(SphereDomain::Sphere, 20, 40);
        for _ in 0..SAMPLES {
            if let Some(s) = m.sample(wi, 0.5, rng.uniform_2d()) {
                hist.add(dir64(s.wo));
            }
        }
        let expected = hist.expected_counts(|d| {
            #[allow(clippy::cast_possible_truncation)]
            let wo = Vector3::new(d[0] as f32, d[1] as f32, d[2] as f32);
            f64::from(m.pdf(wi, wo))
        });
        hist.histogram()
            .chi2_test(&expected, ALPHA, NUM_TESTS)
            .verdict()
            .unwrap();
    }
}

#[test]
fn diffuse_sample_weights_are_eval_over_pdf() {
    let m = diffuse();
    let mut rng = Rng::new(7, 10);
    for _ in 0..10_000 {
        let wi = incident(0.05 + 0.95 * rng.uniform_f32());
        let s = m
            .sample(wi, 0.5, rng.uniform_2d())
            .expect("above the surface");
        let f = m.eval(wi, s.wo);
        for (w, f) in s.weight.to_array().into_iter().zip(f.to_array()) {
            let expect = f / s.pdf;
            assert!(
                (w - expect).abs() <= 1e-5 * expect.max(1.0),
                "{w} vs {expect}"
            );
        }
        assert!((s.pdf - m.pdf(wi, s.wo)).abs() <= 1e-6 * s.pdf.max(1.0));
    }
}

#[test]
fn diffuse_reflects_its_reflectance_and_nothing_from_below() {
    // Albedo = ∫ eval(wi, wo) dω over the hemisphere = ρ, estimated with uniform directions
    // (independent of the material's own sampling).
    let m = diffuse();
    let wi = incident(0.7);
    let mut rng = Rng::new(7, 11);
    let n = 400_000;
    let mut sum = [0.0f64; 3];
    for _ in 0..n {
        let wo = sample_uniform_hemisphere(rng.uniform_2d());
        let f = m.eval(wi, wo).to_array();
        for c in 0..3 {
            sum[c] += f64::from(f[c]) * 2.0 * std::f64::consts::PI;
        }
    }
    for (c, rho) in [0.8f64, 0.5, 0.2].into_iter().enumerate() {
        let albedo = sum[c] / f64::from(n);
        // Standard error of the estimate: below 0.2 % here.
        assert!(
            (albedo - rho).abs() < 0.005,
            "channel {c}: {albedo} vs {rho}"
        );
    }
    // One-sided: below the surface on either side, nothing.
    let below = Vector3::new(0.0, 0.0, -1.0);
    assert_eq!(m.eval(below, Vector3::new(0.0, 0.0, 1.0)), Rgb::BLACK);
    assert_eq!(m.eval(Vector3::new(0.0, 0.0, 1.0), below), Rgb::BLACK);
    assert!(m.sample(below, 0.5, Point2::new(0.3, 0.3)).is_none());
}

#[test]
fn invalid_materials_are_refused_by_the_scene() {
    use luxel_scene::builtin::cornell_box;
    let mut parts = cornell_box().into_parts();
    parts.materials[0] = Material::Diffuse(Diffuse {
        reflectance: Rgb::new(f32::NAN, 0.5, 0.5),
    });
    let err = luxel_scene::Scene::new(parts.clone()).unwrap_err();
    assert!(err.to_string().contains("material 0"), "{err}");
    parts.materials.truncate(1);
    parts.materials[0] = Material::Diffuse(Diffuse::default());
    let err = luxel_scene::Scene::new(parts.clone()).unwrap_err();
    assert!(err.to_string().contains("does not exist"), "{err}");
    let mut p2 = cornell_box().into_parts();
    p2.film.width = 0;
    assert!(luxel_scene::Scene::new(p2).is_err());
    let mut p3 = cornell_box().into_parts();
    p3.shapes[0].emission = Some(Rgb::new(-1.0, 1.0, 1.0));
    assert!(luxel_scene::Scene::new(p3).is_err());
    assert!(cornell_box().with_spp(0).is_err());
}

// ---------------------------------------------------------------------------------------
// The physically based materials: rough conductor, rough dielectric, plastic, conductor.
// ---------------------------------------------------------------------------------------

/// Samples per chi-square test of a rough material (enough to reject a roughness off by
/// 10 %, see the negative tests, in reasonable time).
const ROUGH_SAMPLES: u32 = 200_000;
/// Roughness values tested: smooth, rough, very rough.
const ALPHAS: [f32; 3] = [0.1, 0.3, 0.8];
/// Incident angles tested (cosines): near-normal, 60°, grazing 85°.
const COS_INCIDENT: [f32; 3] = [0.999, 0.5, 0.087_155_74];
/// Azimuth of the incident directions: off the axes, so anisotropy is seen rotated.
const PHI_INCIDENT: f32 = 0.7;

fn incident_at(cos_theta: f32, phi: f32) -> Vector3 {
    let s = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), cos_theta)
}

fn to_f32(d: [f64; 3]) -> Vector3 {
    #[allow(clippy::cast_possible_truncation)]
    Vector3::new(d[0] as f32, d[1] as f32, d[2] as f32)
}

/// The distributions and `(alpha_u, alpha_v)` pairs the chi-square tests cover: every
/// roughness isotropic, and anisotropic with `alpha_v = 2.5 alpha_u`.
fn microfacets() -> Vec<Microfacet> {
    let mut out = Vec::new();
    for distribution in [Distribution::Ggx, Distribution::Beckmann] {
        for a in ALPHAS {
            for alpha_v in [a, 2.5 * a] {
                out.push(Microfacet {
                    distribution,
                    alpha_u: a,
                    alpha_v,
                });
            }
        }
    }
    out
}

/// Chi-square test of `m.sample` against `m.pdf` for `wi`: directions binned over the
/// sphere (or the upper hemisphere for a one-sided material), plus one cell for everything
/// that is not a direction with a density: samples `sample` refused (`None`, a reflection
/// below the horizon) and Dirac-delta samples (plastic's coating). That cell's expected
/// count is what the pdf leaves of the total, so a pdf that does not account for the lost
/// and delta samples fails as surely as one of the wrong shape.
fn chi2_of_material(
    m: &Material,
    wi: Vector3,
    domain: SphereDomain,
    samples: u32,
    stream: u64,
    pdf: &dyn Fn(Vector3, Vector3) -> f32,
) -> Result<(), String> {
    let mut rng = Rng::new(0x05ee_d4a7, stream);
    let n_cos = match domain {
        SphereDomain::Sphere => 40,
        SphereDomain::Hemisphere => 30,
    };
    let mut hist = DirectionHistogram::new(domain, n_cos, 40);
    let mut rest = 0u64;
    for _ in 0..samples {
        match m.sample(wi, rng.uniform_f32(), rng.uniform_2d()) {
            Some(s) if !s.delta => hist.add(dir64(s.wo)),
            _ => rest += 1,
        }
    }
    let h = hist.histogram();
    if h.outside() > 0 {
        return Err(format!("{} samples outside the domain", h.outside()));
    }
    let in_grid = h.total();
    if in_grid == 0 {
        return Err("no sample has a density".into());
    }
    // expected_counts multiplies by the samples in the grid; scale to all samples.
    #[allow(clippy::cast_precision_loss)]
    let scale = f64::from(samples) / in_grid as f64;
    let mut expected = h.expected_counts(|c, p| {
        scale * cell_integral(&|d| f64::from(pdf(wi, to_f32(d))).max(0.0), c, p)
    });
    let mut observed = h.counts().to_vec();
    let in_pdf: f64 = expected.iter().sum();
    observed.push(rest);
    expected.push((f64::from(samples) - in_pdf).max(0.0));
    luxel_testkit::chi2_test(&observed, &expected, ALPHA, NUM_TESTS).verdict()
}

/// `∫ pdf dω` over the cell `cos θ ∈ c`, `φ ∈ p` (probability), by 5 × 5-point
/// Gauss–Legendre quadrature refined adaptively (at most 6 levels) to an absolute error of
/// about `1e-8` per cell (0.002 samples of the 200 000). The testkit's adaptive Simpson uses a relative
/// tolerance, which in the exponentially small tails of narrow Beckmann lobes is never met,
/// so it refines to its depth limit everywhere; and the narrow lobes (a grazing reflection
/// is about 2α cos θ_i wide in azimuth, a refraction at normal incidence α (1 − 1/η) wide)
/// need refinement where they are. The densities are smooth inside the cells: their
/// discontinuities (the horizon) lie on cell boundaries.
fn cell_integral(pdf: &dyn Fn([f64; 3]) -> f64, c: [f64; 2], p: [f64; 2]) -> f64 {
    let whole = gauss_legendre_cell(pdf, c, p);
    adaptive_cell(pdf, c, p, whole, 1e-8, 6)
}

fn adaptive_cell(
    pdf: &dyn Fn([f64; 3]) -> f64,
    c: [f64; 2],
    p: [f64; 2],
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let (cm, pm) = (0.5 * (c[0] + c[1]), 0.5 * (p[0] + p[1]));
    let quads = [
        ([c[0], cm], [p[0], pm]),
        ([cm, c[1]], [p[0], pm]),
        ([c[0], cm], [pm, p[1]]),
        ([cm, c[1]], [pm, p[1]]),
    ];
    let parts = quads.map(|(qc, qp)| gauss_legendre_cell(pdf, qc, qp));
    let sum: f64 = parts.iter().sum();
    if depth == 0 || (sum - whole).abs() <= tol {
        return sum;
    }
    quads
        .iter()
        .zip(parts)
        .map(|(&(qc, qp), part)| adaptive_cell(pdf, qc, qp, part, 0.25 * tol, depth - 1))
        .sum()
}

/// The 5-point Gauss–Legendre rule on `[-1, 1]`: nodes and weights (exact closed forms).
fn gauss_legendre_5() -> [(f64, f64); 5] {
    let a = (5.0f64 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let b = (5.0f64 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0;
    let wa = (322.0 + 13.0 * 70.0f64.sqrt()) / 900.0;
    let wb = (322.0 - 13.0 * 70.0f64.sqrt()) / 900.0;
    [(-b, wb), (-a, wa), (0.0, 128.0 / 225.0), (a, wa), (b, wb)]
}

/// The 5 × 5-point Gauss–Legendre estimate of `∫ pdf dω` over a cell.
fn gauss_legendre_cell(pdf: &dyn Fn([f64; 3]) -> f64, c: [f64; 2], p: [f64; 2]) -> f64 {
    let (hc, hp) = (c[1] - c[0], p[1] - p[0]);
    let mut sum = 0.0;
    for (x, wx) in gauss_legendre_5() {
        for (y, wy) in gauss_legendre_5() {
            let cos = c[0] + 0.5 * hc * (x + 1.0);
            let phi = p[0] + 0.5 * hp * (y + 1.0);
            let d = luxel_testkit::histogram::direction_from_cos_theta_phi(cos, phi);
            sum += wx * wy * pdf(d);
        }
    }
    sum * 0.25 * hc * hp
}

fn rough_conductor(microfacet: Microfacet) -> Material {
    let (eta, k) = metal("Cu").expect("Mitsuba names copper");
    Material::RoughConductor(RoughConductor {
        microfacet,
        eta,
        k,
        ..RoughConductor::default()
    })
}

fn rough_dielectric(microfacet: Microfacet) -> Material {
    Material::RoughDielectric(RoughDielectric {
        microfacet,
        int_ior: 1.5,
        ext_ior: 1.0,
    })
}

fn plastics() -> [Material; 2] {
    [
        Material::Plastic(Plastic {
            diffuse_reflectance: Rgb::new(0.8, 0.3, 0.1),
            ..Plastic::default()
        }),
        Material::Plastic(Plastic {
            diffuse_reflectance: Rgb::new(0.1, 0.2, 0.9),
            specular_reflectance: Rgb::splat(0.5),
            int_ior: 1.7,
            ext_ior: 1.0,
            nonlinear: true,
        }),
    ]
}

fn run_chi2_suite(cases: &[(Material, Vector3)], domain: SphereDomain, first_stream: u64) {
    let mut failures = Vec::new();
    for (i, (m, wi)) in cases.iter().enumerate() {
        let stream = first_stream + i as u64;
        let pdf = |a: Vector3, b: Vector3| m.pdf(a, b);
        if let Err(e) = chi2_of_material(m, *wi, domain, ROUGH_SAMPLES, stream, &pdf) {
            failures.push(format!("{m:?} at wi {wi:?}: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn rough_conductor_sampling_follows_its_pdf() {
    let mut cases = Vec::new();
    for mf in microfacets() {
        for cos in COS_INCIDENT {
            cases.push((rough_conductor(mf), incident_at(cos, PHI_INCIDENT)));
        }
    }
    assert_eq!(cases.len(), CHI2_ROUGH_CONDUCTOR);
    run_chi2_suite(&cases, SphereDomain::Hemisphere, 100);
}

#[test]
fn rough_dielectric_sampling_follows_its_pdf_from_outside() {
    let mut cases = Vec::new();
    for mf in microfacets() {
        for cos in COS_INCIDENT {
            cases.push((rough_dielectric(mf), incident_at(cos, PHI_INCIDENT)));
        }
    }
    assert_eq!(cases.len(), CHI2_ROUGH_DIELECTRIC_SIDE);
    run_chi2_suite(&cases, SphereDomain::Sphere, 200);
}

#[test]
fn rough_dielectric_sampling_follows_its_pdf_from_inside() {
    let mut cases = Vec::new();
    for mf in microfacets() {
        for cos in COS_INCIDENT {
            cases.push((rough_dielectric(mf), incident_at(-cos, PHI_INCIDENT)));
        }
    }
    assert_eq!(cases.len(), CHI2_ROUGH_DIELECTRIC_SIDE);
    run_chi2_suite(&cases, SphereDomain::Sphere, 300);
}

#[test]
fn plastic_diffuse_sampling_follows_its_pdf() {
    let mut cases = Vec::new();
    for m in plastics() {
        for cos in COS_INCIDENT {
            cases.push((m, incident_at(cos, PHI_INCIDENT)));
        }
    }
    assert_eq!(cases.len(), CHI2_PLASTIC);
    run_chi2_suite(&cases, SphereDomain::Hemisphere, 400);
}

#[test]
fn a_wrong_pdf_is_rejected() {
    // The same tests must fail for a pdf of a slightly different roughness (10 %), of the
    // other distribution, of another index of refraction, and for plastic's pdf without the
    // probability of choosing the diffuse part.
    let wi = incident_at(0.5, PHI_INCIDENT);
    let wrong = |m: Material, other: Material, domain| {
        let pdf = |a: Vector3, b: Vector3| other.pdf(a, b);
        chi2_of_material(&m, wi, domain, ROUGH_SAMPLES, 500, &pdf).is_err()
    };
    let ggx = Microfacet::isotropic(Distribution::Ggx, 0.3);
    let ggx_rougher = Microfacet::isotropic(Distribution::Ggx, 0.33);
    let beckmann = Microfacet::isotropic(Distribution::Beckmann, 0.3);
    let h = SphereDomain::Hemisphere;
    assert!(wrong(rough_conductor(ggx), rough_conductor(ggx_rougher), h));
    assert!(wrong(rough_conductor(ggx), rough_conductor(beckmann), h));
    let glass = rough_dielectric(beckmann);
    let other_glass = Material::RoughDielectric(RoughDielectric {
        microfacet: beckmann,
        int_ior: 1.6,
        ext_ior: 1.0,
    });
    assert!(wrong(glass, other_glass, SphereDomain::Sphere));
    // The right pdf passes at the same point (the negative results are not an artefact).
    assert!(!wrong(glass, glass, SphereDomain::Sphere));
    let [plastic, _] = plastics();
    let no_lobe_choice = |a: Vector3, b: Vector3| {
        // cos θ_o / π alone: the diffuse pdf as if the diffuse part were always chosen.
        if a.z > 0.0 && b.z > 0.0 {
            b.z * std::f32::consts::FRAC_1_PI
        } else {
            0.0
        }
    };
    assert!(chi2_of_material(&plastic, wi, h, ROUGH_SAMPLES, 501, &no_lobe_choice).is_err());
}

/// Every material with a density, at a few roughness values and random directions.
fn materials_with_density() -> Vec<Material> {
    let mut out: Vec<Material> = Vec::new();
    for mf in [
        Microfacet::isotropic(Distribution::Ggx, 0.1),
        Microfacet {
            distribution: Distribution::Beckmann,
            alpha_u: 0.3,
            alpha_v: 0.8,
        },
        Microfacet::isotropic(Distribution::Beckmann, 0.8),
        Microfacet {
            distribution: Distribution::Ggx,
            alpha_u: 0.6,
            alpha_v: 0.15,
        },
    ] {
        out.push(rough_conductor(mf));
        out.push(rough_dielectric(mf));
        out.push(Material::RoughConductor(RoughConductor {
            microfacet: mf,
            eta: Rgb::new(0.2, 0.9, 1.1),
            k: Rgb::new(3.9, 2.4, 2.1),
            fresnel: FresnelModel::Schlick,
            ..RoughConductor::default()
        }));
    }
    out.extend(plastics());
    out
}

fn random_direction(rng: &mut Rng) -> Vector3 {
    luxel_math::sampling::sample_uniform_sphere(rng.uniform_2d())
}

#[test]
fn rough_sample_weights_are_eval_over_pdf() {
    let mut rng = Rng::new(7, 20);
    for m in materials_with_density() {
        let mut checked = 0;
        for _ in 0..20_000 {
            let wi = random_direction(&mut rng);
            let Some(s) = m.sample(wi, rng.uniform_f32(), rng.uniform_2d()) else {
                continue;
            };
            assert!(s.weight.is_finite() && s.pdf.is_finite(), "{m:?}: {s:?}");
            if s.delta {
                assert_eq!(s.pdf, 0.0);
                continue;
            }
            // A reflection straight back at grazing has a half vector of tiny length, which
            // the rounding of wo to f32 moves by more than these tolerances.
            if (wi + s.wo).length() < 0.05 {
                continue;
            }
            checked += 1;
            let pdf = m.pdf(wi, s.wo);
            // (Refractions near the critical angle are sensitive to the rounding of wo.)
            assert!(
                (s.pdf - pdf).abs() <= 1e-3 * pdf,
                "{m:?} wi {wi:?} wo {:?}: sampled pdf {} vs pdf {pdf}",
                s.wo,
                s.pdf
            );
            let f = m.eval(wi, s.wo);
            for (w, f) in s.weight.to_array().into_iter().zip(f.to_array()) {
                let expect = f / s.pdf;
                assert!(
                    (w - expect).abs() <= 1e-3 * expect.max(1e-3),
                    "{m:?} wi {wi:?} wo {:?}: weight {w} vs eval / pdf {expect}",
                    s.wo
                );
            }
        }
        assert!(
            checked > 5000,
            "{m:?}: only {checked} samples with a density"
        );
    }
}

/// `∫ pdf(wi, ·) dω` over the sphere, integrated cell by cell like the chi-square tests.
fn pdf_integral(m: &Material, wi: Vector3) -> f64 {
    let mut hist = DirectionHistogram::new(SphereDomain::Sphere, 40, 40);
    hist.add([0.0, 0.0, 1.0]);
    hist.histogram()
        .expected_counts(|c, p| cell_integral(&|d| f64::from(m.pdf(wi, to_f32(d))), c, p))
        .iter()
        .sum()
}

#[test]
fn rough_pdfs_integrate_to_one_less_the_lost_and_delta_samples() {
    // ∫ pdf dω ≤ 1; what is missing is the probability of a sample without a density: a
    // rough reflection below the horizon (`None`), plastic's specular reflection (delta),
    // estimated here by sampling.
    let mut rng = Rng::new(7, 22);
    for m in materials_with_density() {
        for cos in [0.999f32, 0.7, 0.2, -0.4, -0.9] {
            let wi = incident_at(cos, 0.3);
            let total = pdf_integral(&m, wi);
            let n = 50_000u32;
            let mut without = 0u32;
            for _ in 0..n {
                match m.sample(wi, rng.uniform_f32(), rng.uniform_2d()) {
                    Some(s) if !s.delta => {}
                    _ => without += 1,
                }
            }
            let p = f64::from(without) / f64::from(n);
            let se = (p * (1.0 - p) / f64::from(n)).sqrt();
            assert!(total <= 1.0 + 1e-4, "{m:?} at cos {cos}: {total}");
            assert!(
                (total + p - 1.0).abs() < 4.0 * se + 2e-4,
                "{m:?} at cos {cos}: ∫ pdf = {total}, P(no density) = {p} ± {se}"
            );
            if cos < 0.0 && !matches!(m, Material::RoughDielectric(_)) {
                assert_eq!(total, 0.0, "one-sided");
            }
        }
    }
    // At normal incidence the visible normals are D(m) cos θ_m, and the reflection of the
    // normal about m leaves below the horizon exactly when θ_m > 45°: the pdf integrates to
    // P(tan θ_m < 1), which is 1 / (1 + α²) for GGX (its long tails lose 1 % at α = 0.1)
    // and 1 − exp(−1 / α²) for Beckmann (1 to double precision at α = 0.1).
    for alpha in [0.1f32, 0.3] {
        let a2 = f64::from(alpha) * f64::from(alpha);
        for (d, want) in [
            (Distribution::Ggx, 1.0 / (1.0 + a2)),
            (Distribution::Beckmann, 1.0 - (-1.0 / a2).exp()),
        ] {
            let m = rough_conductor(Microfacet::isotropic(d, alpha));
            let total = pdf_integral(&m, Vector3::Z);
            assert!(
                (total - want).abs() < 1e-4,
                "{d:?} α {alpha}: {total} vs {want}"
            );
        }
    }
}

#[test]
fn rough_materials_are_reciprocal() {
    let mut rng = Rng::new(7, 21);
    for m in materials_with_density() {
        let mut nonzero = 0;
        for _ in 0..5000 {
            let wi = random_direction(&mut rng);
            let Some(s) = m.sample(wi, rng.uniform_f32(), rng.uniform_2d()) else {
                continue;
            };
            let wo = s.wo;
            // Reciprocity holds for reflections (a refraction scales radiance by 1 / η²).
            if s.delta || wi.z * wo.z <= 0.0 {
                continue;
            }
            let a = m.eval(wi, wo).to_array().map(|v| v / wo.z.abs());
            let b = m.eval(wo, wi).to_array().map(|v| v / wi.z.abs());
            for (x, y) in a.into_iter().zip(b) {
                assert!(
                    (x - y).abs() <= 1e-4 * x.max(y).max(1e-6),
                    "{m:?}: f(wi, wo) {x} vs f(wo, wi) {y} at {wi:?} {wo:?}"
                );
            }
            nonzero += 1;
        }
        assert!(nonzero > 1000, "{m:?}: {nonzero}");
    }
}

/// The directional albedo by Monte Carlo: the mean sample weight, with the radiance
/// scaling of refractions (the weight's `1 / η²`) undone so that it measures energy.
/// Returns the mean (of the luminance-free channel mean) and its standard error.
fn albedo(m: &Material, wi: Vector3, n: u32, stream: u64) -> (f64, f64) {
    let mut rng = Rng::new(0x00a1_bed0, stream);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        if let Some(s) = m.sample(wi, rng.uniform_f32(), rng.uniform_2d()) {
            let w = s.weight.to_array();
            let e = f64::from(s.eta);
            let v = (f64::from(w[0]) + f64::from(w[1]) + f64::from(w[2])) / 3.0 * e * e;
            sum += v;
            sum2 += v * v;
        }
    }
    let mean = sum / f64::from(n);
    let var = (sum2 / f64::from(n) - mean * mean).max(0.0);
    (mean, (var / f64::from(n)).sqrt())
}

#[test]
fn white_furnace_smooth_and_rough_dielectrics() {
    // Lossless facets: the albedo is 1 up to the single-scattering loss, which is negligible
    // at α = 0.05 away from grazing (every sample's energy is G1(wo) <= 1).
    let smooth = Material::Dielectric(Dielectric {
        int_ior: 1.5,
        ext_ior: 1.0,
        ..Dielectric::default()
    });
    let schlick = Material::Dielectric(Dielectric {
        int_ior: 1.5,
        ext_ior: 1.0,
        fresnel: FresnelModel::Schlick,
    });
    for (i, m) in [
        smooth,
        schlick,
        rough_dielectric(Microfacet::isotropic(Distribution::Ggx, 0.05)),
        rough_dielectric(Microfacet::isotropic(Distribution::Beckmann, 0.05)),
    ]
    .into_iter()
    .enumerate()
    {
        for cos in [1.0f32, 0.7, 0.5, 0.087, -1.0, -0.7, -0.5, -0.087] {
            let (a, se) = albedo(&m, incident_at(cos, 0.2), 100_000, 10 + i as u64);
            assert!(a <= 1.0 + 3.0 * se + 1e-6, "{m:?} at {cos}: {a} ± {se}");
            if cos.abs() >= 0.5 {
                assert!((a - 1.0).abs() < 1e-2, "{m:?} at {cos}: {a} ± {se}");
            }
        }
    }
}

#[test]
fn white_furnace_rough_conductor_loses_only_multiple_scattering() {
    // A perfect reflector (η = 0, k = 1, Mitsuba's `none`): F = 1 at every angle, so the
    // albedo is the mean of G1(wo), the light that leaves without hitting another facet.
    for d in [Distribution::Ggx, Distribution::Beckmann] {
        let smooth = rough_perfect(d, 0.1);
        let rough = rough_perfect(d, 1.0);
        for cos in [1.0f32, 0.7, 0.5, 0.087] {
            let wi = incident_at(cos, 0.4);
            let (a, se) = albedo(&smooth, wi, 100_000, 20);
            assert!(a <= 1.0 + 1e-6, "{d:?} α 0.1 at {cos}: {a}");
            if cos >= 0.5 {
                assert!(a >= 0.9, "{d:?} α 0.1 at {cos}: {a} ± {se}");
            }
            // Rougher loses more, except towards grazing, where the smooth surface's
            // reflections graze too and are masked as much.
            let (b, _) = albedo(&rough, wi, 100_000, 21);
            assert!(b <= 1.0 + 1e-6, "{d:?} α 1 at {cos}: {b}");
            if cos >= 0.5 {
                assert!(b < a, "{d:?} α 1 at {cos}: {b} vs {a}");
            }
        }
    }
}

fn rough_perfect(d: Distribution, alpha: f32) -> Material {
    Material::RoughConductor(RoughConductor {
        microfacet: Microfacet::isotropic(d, alpha),
        ..RoughConductor::default()
    })
}

#[test]
fn white_furnace_plastic() {
    // A white base under a lossless coating conserves energy exactly; a grey one less.
    let white = Material::Plastic(Plastic {
        diffuse_reflectance: Rgb::WHITE,
        ..Plastic::default()
    });
    let grey = Material::Plastic(Plastic::default());
    for cos in [1.0f32, 0.5, 0.087] {
        let wi = incident_at(cos, 0.0);
        let (a, se) = albedo(&white, wi, 200_000, 30);
        assert!(
            a <= 1.0 + 3.0 * se && (a - 1.0).abs() < 5.0 * se + 1e-4,
            "{cos}: {a} ± {se}"
        );
        let (b, _) = albedo(&grey, wi, 200_000, 31);
        assert!(b < a, "{cos}: {b} vs {a}");
    }
}

#[test]
fn delta_and_lobe_flags() {
    assert!(Material::Conductor(Conductor::default()).is_delta());
    assert!(Material::Mirror(Mirror::default()).is_delta());
    assert!(Material::Dielectric(Dielectric::default()).is_delta());
    assert!(!Material::Plastic(Plastic::default()).is_delta());
    assert!(!Material::RoughConductor(RoughConductor::default()).is_delta());
    assert!(!Material::RoughDielectric(RoughDielectric::default()).is_delta());
    // Plastic: both kinds of samples occur, and only the diffuse ones have a density.
    let m = Material::Plastic(Plastic::default());
    let wi = incident_at(0.3, 0.0);
    let mut rng = Rng::new(3, 3);
    let (mut delta, mut diffuse) = (0, 0);
    for _ in 0..1000 {
        let s = m.sample(wi, rng.uniform_f32(), rng.uniform_2d()).unwrap();
        if s.delta {
            delta += 1;
            assert_eq!(s.wo, Vector3::new(-wi.x, -wi.y, wi.z));
            assert_eq!(s.pdf, 0.0);
        } else {
            diffuse += 1;
            assert!(s.pdf > 0.0);
        }
    }
    assert!(delta > 50 && diffuse > 50, "{delta} {diffuse}");
    assert_eq!(m.albedo(), Rgb::splat(0.5));
    let gold = Material::Conductor(Conductor {
        specular_reflectance: Rgb::new(0.9, 0.8, 0.7),
        ..Conductor::named("Au").unwrap()
    });
    assert_eq!(gold.albedo(), Rgb::new(0.9, 0.8, 0.7));
    assert_eq!(
        Material::RoughDielectric(RoughDielectric::default()).albedo(),
        Rgb::WHITE
    );
}

#[test]
fn every_method_is_total_on_bad_directions() {
    let bad = [
        Vector3::new(f32::NAN, 0.0, 1.0),
        Vector3::new(0.0, f32::NAN, -1.0),
        Vector3::new(0.0, 0.0, f32::NAN),
        Vector3::new(f32::INFINITY, 0.0, 1.0),
        Vector3::new(0.0, f32::NEG_INFINITY, -1.0),
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(1e30, 1e30, 1e-30),
    ];
    let good = [incident_at(0.6, 0.1), incident_at(-0.6, 0.1)];
    let mut all = materials_with_density();
    all.extend([
        Material::Conductor(Conductor::named("Cu").unwrap()),
        Material::Dielectric(Dielectric::default()),
        Material::Mirror(Mirror::default()),
        diffuse(),
    ]);
    for m in &all {
        for a in bad {
            for b in bad.iter().chain(&good) {
                for (x, y) in [(a, *b), (*b, a)] {
                    let f = m.eval(x, y);
                    let ok = f.is_finite() && f.r >= 0.0 && f.g >= 0.0 && f.b >= 0.0;
                    assert!(ok, "{m:?} {x:?} {y:?}: {f:?}");
                    let p = m.pdf(x, y);
                    assert!(p.is_finite() && p >= 0.0, "{m:?} {x:?} {y:?}: {p}");
                }
            }
            for u in [0.0, 0.5, 0.999_999_9, f32::NAN] {
                if let Some(s) = m.sample(a, u, Point2::new(u, 0.5)) {
                    assert!(s.wo.is_finite() && s.weight.is_finite() && s.pdf.is_finite());
                    // A direction that is not finite has no sample (the Lambertian one does
                    // not look at wi beyond its z).
                    let lambertian = matches!(m, Material::Diffuse(_));
                    assert!(
                        a.is_finite() || lambertian,
                        "{m:?} sampled from {a:?}: {s:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn invalid_physically_based_materials_are_refused() {
    use luxel_scene::builtin::cornell_box;
    let bad = [
        Material::RoughConductor(RoughConductor {
            microfacet: Microfacet::isotropic(Distribution::Ggx, 0.0),
            ..RoughConductor::default()
        }),
        Material::RoughConductor(RoughConductor {
            k: Rgb::new(1.0, -1.0, 1.0),
            ..RoughConductor::default()
        }),
        Material::RoughDielectric(RoughDielectric {
            microfacet: Microfacet::isotropic(Distribution::Beckmann, 11.0),
            ..RoughDielectric::default()
        }),
        Material::RoughDielectric(RoughDielectric {
            int_ior: 1.2,
            ext_ior: 1.2,
            ..RoughDielectric::default()
        }),
        Material::Conductor(Conductor {
            eta: Rgb::new(f32::INFINITY, 1.0, 1.0),
            ..Conductor::default()
        }),
        Material::Plastic(Plastic {
            ext_ior: f32::NAN,
            ..Plastic::default()
        }),
        Material::Dielectric(Dielectric {
            int_ior: 0.0,
            ..Dielectric::default()
        }),
    ];
    for m in bad {
        let mut parts = cornell_box().into_parts();
        parts.materials[0] = m;
        let err = luxel_scene::Scene::new(parts).unwrap_err().to_string();
        assert!(err.contains("material 0"), "{m:?}: {err}");
    }
    let mut parts = cornell_box().into_parts();
    parts.materials[0] = Material::RoughConductor(RoughConductor {
        microfacet: Microfacet::isotropic(Distribution::Beckmann, 10.0),
        ..RoughConductor::default()
    });
    assert!(luxel_scene::Scene::new(parts).is_ok());
}

// ---------------------------------------------------------------------------------------
// Mitsuba 3 as the outside reference (tests/data/mitsuba_bsdf.txt, written by
// tests/data/gen_mitsuba_bsdf.py from Mitsuba 3.9.1's scalar_rgb variant).
// ---------------------------------------------------------------------------------------

const MITSUBA: &str = include_str!("data/mitsuba_bsdf.txt");

fn floats(s: &str) -> Vec<f32> {
    s.split(',').map(|v| v.parse().expect("a number")).collect()
}

fn rgb_param(s: &str) -> Rgb {
    match floats(s).as_slice() {
        [v] => Rgb::splat(*v),
        [r, g, b] => Rgb::new(*r, *g, *b),
        other => panic!("not a colour: {other:?}"),
    }
}

/// A luxel material from a `material` line's Mitsuba parameters.
fn material_from_params(params: &[&str]) -> Material {
    let kv: std::collections::HashMap<&str, &str> = params
        .iter()
        .map(|p| p.split_once('=').expect("key=value"))
        .collect();
    let f = |k: &str| -> f32 { kv[k].parse().expect("a number") };
    let microfacet = || Microfacet {
        distribution: match kv["distribution"] {
            "ggx" => Distribution::Ggx,
            "beckmann" => Distribution::Beckmann,
            other => panic!("distribution {other}"),
        },
        alpha_u: f("alpha_u"),
        alpha_v: f("alpha_v"),
    };
    let eta_k = || match kv.get("material") {
        Some(name) => metal(name).expect("a Mitsuba metal"),
        None => (rgb_param(kv["eta"]), rgb_param(kv["k"])),
    };
    let spec = kv
        .get("specular_reflectance")
        .map_or(Rgb::WHITE, |s| rgb_param(s));
    match kv["type"] {
        "roughconductor" => {
            let (eta, k) = eta_k();
            Material::RoughConductor(RoughConductor {
                microfacet: microfacet(),
                eta,
                k,
                specular_reflectance: spec,
                fresnel: FresnelModel::Exact,
            })
        }
        "conductor" => {
            let (eta, k) = eta_k();
            Material::Conductor(Conductor {
                eta,
                k,
                specular_reflectance: spec,
                fresnel: FresnelModel::Exact,
            })
        }
        "roughdielectric" => Material::RoughDielectric(RoughDielectric {
            microfacet: microfacet(),
            int_ior: f("int_ior"),
            ext_ior: f("ext_ior"),
        }),
        "plastic" => Material::Plastic(Plastic {
            diffuse_reflectance: rgb_param(kv["diffuse_reflectance"]),
            specular_reflectance: spec,
            int_ior: f("int_ior"),
            ext_ior: f("ext_ior"),
            nonlinear: kv["nonlinear"] == "true",
        }),
        other => panic!("material type {other}"),
    }
}

fn vec3(v: &[f32]) -> Vector3 {
    Vector3::new(v[0], v[1], v[2])
}

fn close(got: f32, want: f64, rel: f64) -> bool {
    (f64::from(got) - want).abs() <= rel * want.abs().max(1e-6)
}

#[test]
fn materials_agree_with_mitsuba() {
    let mut materials = std::collections::HashMap::new();
    let (mut evals, mut deltas, mut metals) = (0, 0, Vec::new());
    let mut kinds = std::collections::HashSet::new();
    for line in MITSUBA.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            [] => {}
            ["material", id, params @ ..] => {
                materials.insert(*id, material_from_params(params));
            }
            ["eval", id, rest @ ..] => {
                let m = materials[id];
                let v: Vec<f64> = rest.iter().map(|x| x.parse().unwrap()).collect();
                #[allow(clippy::cast_possible_truncation)]
                let dirs: Vec<f32> = v[..6].iter().map(|&x| x as f32).collect();
                let (wi, wo) = (vec3(&dirs[..3]), vec3(&dirs[3..6]));
                let (mitsuba, corr, pdf, pdf_corr) = (&v[6..9], &v[9..12], v[12], v[13]);
                let f = m.eval(wi, wo).to_array();
                for c in 0..3 {
                    // Within 1e-4 of Mitsuba once the known differences (exact Beckmann
                    // masking, exact F_dr) are applied (the largest seen is 2e-5, plastic's),
                    // and within 1 % without them (Beckmann's masking differs by up to
                    // 0.6 %, plastic's F_dr by 0.12 %).
                    let want = mitsuba[c] * corr[c];
                    assert!(
                        close(f[c], want, 1e-4) && close(f[c], mitsuba[c], 1e-2),
                        "{id} eval channel {c} at wi {wi:?} wo {wo:?}: luxel {}, Mitsuba {} \
                         (corrected {want})",
                        f[c],
                        mitsuba[c]
                    );
                }
                let p = m.pdf(wi, wo);
                assert!(
                    close(p, pdf * pdf_corr, 1e-4) && close(p, pdf, 1e-2),
                    "{id} pdf at wi {wi:?} wo {wo:?}: luxel {p}, Mitsuba {pdf} (x {pdf_corr})"
                );
                kinds.insert(id.split('_').next().unwrap_or_default().to_owned());
                evals += 1;
            }
            ["delta", id, rest @ ..] => {
                let m = materials[id];
                let v: Vec<f32> = rest.iter().map(|x| x.parse().unwrap()).collect();
                let (wi, wo, w) = (vec3(&v[..3]), vec3(&v[3..6]), &v[6..9]);
                // u = 0 picks plastic's specular reflection, as Mitsuba's sample1 = 0 did.
                let s = m
                    .sample(wi, 0.0, Point2::new(0.5, 0.5))
                    .expect("a reflection");
                assert!(s.delta, "{id}");
                assert!((s.wo - wo).length() < 1e-6, "{id}: {:?} vs {wo:?}", s.wo);
                for (got, want) in s.weight.to_array().into_iter().zip(w) {
                    assert!(
                        close(got, f64::from(*want), 1e-4),
                        "{id} delta weight at {wi:?}: luxel {got}, Mitsuba {want}"
                    );
                }
                deltas += 1;
            }
            ["metal", name, rest @ ..] => {
                let v: Vec<f32> = rest.iter().map(|x| x.parse().unwrap()).collect();
                let (eta, k) = metal(name).unwrap_or_else(|| panic!("metal {name} missing"));
                assert_eq!(eta, Rgb::new(v[0], v[1], v[2]), "{name} eta");
                assert_eq!(k, Rgb::new(v[3], v[4], v[5]), "{name} k");
                metals.push((*name).to_owned());
            }
            other => panic!("unexpected line {other:?}"),
        }
    }
    assert!(
        evals >= 100 && deltas >= 16,
        "{evals} evals, {deltas} deltas"
    );
    for kind in ["rc", "rd", "plastic"] {
        assert!(kinds.contains(kind), "no {kind} values");
    }
    // The table of named metals is exactly Mitsuba's list.
    assert_eq!(metals, METAL_NAMES.to_vec());
}
