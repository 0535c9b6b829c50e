//! Every material's sampling against its own pdf (chi-square), its weights against eval/pdf,
//! and its energy against the analytic albedo.

use luxel_math::sampling::sample_uniform_hemisphere;
use luxel_math::{Point2, Rgb, Rng, Vector3};
use luxel_scene::{Diffuse, Material};
use luxel_testkit::{DirectionHistogram, SphereDomain};

const SAMPLES: u32 = 500_000;
const ALPHA: f64 = 0.01;
/// Chi-square tests in this file that must pass (one per incident angle).
const NUM_TESTS: usize = 3;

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
