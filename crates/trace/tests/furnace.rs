//! Analytic scenes whose radiance is known everywhere: white furnaces (a lossless material in
//! a unit environment reflects exactly 1) and pbrt-v4's emitting, reflecting enclosure.

#![allow(clippy::print_stderr)] // the enclosure test reports what it measured

use luxel_math::{Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Dielectric, Diffuse, Film, Filter, FovAxis, Geometry, Integrator, Material, Mirror,
    PathSettings, Scene, SceneParts, Shape,
};
use luxel_trace::{render, RenderOptions};

const SIDE: u32 = 24;

fn camera_at(z: f32) -> Camera {
    // Mitsuba's convention: local +z forward; this looks down world -z from (0, 0, z).
    Camera::Perspective {
        to_world: Transform::translate(Vector3::new(0.0, 0.0, z))
            * Transform::scale(-1.0, 1.0, -1.0),
        fov_degrees: 60.0,
        fov_axis: FovAxis::X,
    }
}

fn scene(
    material: Material,
    shape: Shape,
    camera: Camera,
    env: Option<Rgb>,
    spp: u32,
    depth: PathSettings,
) -> Scene {
    Scene::new(SceneParts {
        camera,
        film: Film {
            width: SIDE,
            height: SIDE,
            filter: Filter::Box,
        },
        integrator: Integrator::Path(depth),
        spp,
        materials: vec![material],
        shapes: vec![shape],
        lights: Vec::new(),
        environment: env,
    })
    .expect("a valid test scene")
}

fn cube(to_world: Transform, emission: Option<Rgb>, flip_normals: bool) -> Shape {
    Shape {
        geometry: Geometry::Cube,
        to_world,
        material: 0,
        emission,
        flip_normals,
        two_sided: false,
    }
}

fn pixels(s: &Scene) -> Vec<Rgb> {
    let (image, stats) = render(
        s,
        &RenderOptions {
            seed: 3,
            ..Default::default()
        },
        &|_, _| {},
    )
    .expect("renders");
    assert_eq!(stats.non_finite, 0, "no NaN or infinite sample");
    image.pixels
}

/// A lossless material in a unit environment converges to 1 (no Russian roulette, and
/// paths long enough to leave the convex cube). For a Dirac-delta material the environment
/// is reached by BSDF sampling alone, so every sample is exactly 1; otherwise emitter and
/// BSDF samples of the environment are combined by MIS, and the mean over all pixels is 1
/// within its standard error.
fn furnace(material: Material) {
    let no_rr = PathSettings {
        max_depth: 512,
        rr_depth: 512,
    };
    let spp = if material.is_delta() { 4 } else { 64 };
    let s = scene(
        material,
        cube(Transform::scale_uniform(0.5), None, false),
        camera_at(3.0),
        Some(Rgb::WHITE),
        spp,
        no_rr,
    );
    let px = pixels(&s);
    if material.is_delta() {
        for (i, p) in px.into_iter().enumerate() {
            for c in p.to_array() {
                assert!((c - 1.0).abs() < 1e-4, "{material:?}: pixel {i} is {c}");
            }
        }
        return;
    }
    let values: Vec<f64> = px.iter().map(|p| f64::from(p.g)).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let se = (var / n).sqrt();
    eprintln!("{material:?}: furnace mean {mean:.5} +- {se:.5}");
    assert!(
        (mean - 1.0).abs() < 4.0 * se + 1e-4,
        "{material:?}: mean {mean} +- {se}"
    );
    assert!(se < 0.01, "the estimate is that precise");
}

#[test]
fn white_furnace_diffuse() {
    furnace(Material::Diffuse(Diffuse {
        reflectance: Rgb::WHITE,
    }));
}

#[test]
fn white_furnace_mirror() {
    furnace(Material::Mirror(Mirror::default()));
}

#[test]
fn white_furnace_dielectric() {
    furnace(Material::Dielectric(Dielectric::default()));
}

#[test]
fn an_absorbing_material_in_the_furnace_is_darker() {
    let s = scene(
        Material::Diffuse(Diffuse {
            reflectance: Rgb::splat(0.5),
        }),
        cube(Transform::scale_uniform(0.5), None, false),
        camera_at(3.0),
        Some(Rgb::WHITE),
        4,
        PathSettings::default(),
    );
    let px = pixels(&s);
    // The cube's face towards the camera: the 6 x 6 pixels around the centre, 4 spp each;
    // each sample's standard deviation is below 0.5, so the mean's is below 0.05.
    let mut sum = 0.0;
    for y in SIDE / 2 - 3..SIDE / 2 + 3 {
        for x in SIDE / 2 - 3..SIDE / 2 + 3 {
            sum += px[(y * SIDE + x) as usize].r;
        }
    }
    let centre = sum / 36.0;
    assert!(
        (centre - 0.5).abs() < 0.05,
        "the cube reflects half: {centre:?}"
    );
    assert!(
        (px[0].r - 1.0).abs() < 1e-6,
        "the corner sees the environment"
    );
}

/// pbrt-v4's analytic test: inside a closed enclosure whose walls have diffuse reflectance
/// 1/2 and emit 1/2, the radiance is `L = L_e + ρ L`, so 1 in every direction. It exercises
/// emitter sampling, the solid-angle conversion of its pdf, the MIS weights and Russian
/// roulette together.
#[test]
fn inside_an_emitting_reflecting_box_the_radiance_is_one_everywhere() {
    let s = scene(
        Material::Diffuse(Diffuse {
            reflectance: Rgb::splat(0.5),
        }),
        cube(Transform::IDENTITY, Some(Rgb::splat(0.5)), true),
        camera_at(0.0),
        None,
        64,
        PathSettings {
            max_depth: 64,
            rr_depth: 5,
        },
    );
    let px = pixels(&s);
    let n = px.len() as f64;
    let mean: f64 = px.iter().map(|p| f64::from(p.g)).sum::<f64>() / n;
    // The truncation at 64 segments loses 2^-64; the rest is noise: per pixel (64 samples)
    // its standard deviation is about 0.05 here, so the mean over 576 pixels is within 0.01.
    eprintln!("enclosure: mean radiance {mean:.5} over {n} pixels");
    assert!((mean - 1.0).abs() < 0.01, "mean radiance {mean}");
    for (i, p) in px.iter().enumerate() {
        assert!((p.g - 1.0).abs() < 0.35, "pixel {i}: {}", p.g);
    }
}

/// Microfacet materials lose the light that scatters more than once between facets, so in
/// the furnace they stay at or below 1; at low roughness the loss is below 2 %.
#[test]
fn rough_materials_in_the_furnace_stay_at_or_below_one_and_near_it_when_smooth() {
    use luxel_scene::{Distribution, Microfacet, RoughConductor, RoughDielectric};
    let no_rr = PathSettings {
        max_depth: 256,
        rr_depth: 256,
    };
    let cases = [
        Material::RoughDielectric(RoughDielectric {
            microfacet: Microfacet::isotropic(Distribution::Ggx, 0.05),
            ..RoughDielectric::default()
        }),
        Material::RoughDielectric(RoughDielectric {
            microfacet: Microfacet::isotropic(Distribution::Beckmann, 0.05),
            ..RoughDielectric::default()
        }),
        // Mitsuba's `none`: eta 0, k 1 reflects everything at every angle.
        Material::RoughConductor(RoughConductor {
            microfacet: Microfacet::isotropic(Distribution::Ggx, 0.05),
            ..RoughConductor::default()
        }),
    ];
    for material in cases {
        let s = scene(
            material,
            cube(Transform::scale_uniform(0.5), None, false),
            camera_at(3.0),
            Some(Rgb::WHITE),
            64,
            no_rr,
        );
        let px = pixels(&s);
        let n = px.len() as f64;
        let mean = px.iter().map(|p| f64::from(p.g)).sum::<f64>() / n;
        let var = px
            .iter()
            .map(|p| (f64::from(p.g) - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0);
        let se = (var / n).sqrt();
        eprintln!("{material:?}: furnace mean {mean:.5} +- {se:.5}");
        assert!(
            mean <= 1.0 + 4.0 * se,
            "{material:?} creates energy: {mean}"
        );
        assert!(
            mean >= 0.98 - 4.0 * se,
            "{material:?} loses too much: {mean}"
        );
    }
}
