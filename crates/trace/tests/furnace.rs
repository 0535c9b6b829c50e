//! Analytic scenes whose radiance is known everywhere: white furnaces (a lossless material in
//! a unit environment reflects exactly 1) and pbrt-v4's emitting, reflecting enclosure.

#![allow(clippy::print_stderr)] // the enclosure test reports what it measured

use luxel_math::{Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Dielectric, Diffuse, Film, FovAxis, Geometry, Material, Mirror, PathSettings, Scene,
    SceneParts, Shape,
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
        },
        integrator: depth,
        spp,
        materials: vec![material],
        shapes: vec![shape],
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

/// A lossless material in a unit environment: every sample is 1 (no Russian roulette, and
/// paths long enough to leave the convex cube).
fn furnace(material: Material) {
    let no_rr = PathSettings {
        max_depth: 512,
        rr_depth: 512,
    };
    let s = scene(
        material,
        cube(Transform::scale_uniform(0.5), None, false),
        camera_at(3.0),
        Some(Rgb::WHITE),
        4,
        no_rr,
    );
    for (i, p) in pixels(&s).into_iter().enumerate() {
        for c in p.to_array() {
            assert!((c - 1.0).abs() < 1e-4, "{material:?}: pixel {i} is {c}");
        }
    }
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
    let centre = px[(SIDE / 2 * SIDE + SIDE / 2) as usize];
    assert!(
        (centre.r - 0.5).abs() < 1e-4,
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
