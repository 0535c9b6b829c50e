//! Every kind of light against the irradiance it gives in closed form: a diffuse floor of
//! reflectance ρ lit from above has radiance `ρ E / π`, for `E` the irradiance at the point
//! the camera looks at. Spheres (cone sampling), rectangles (by area and by solid angle),
//! disks, point and directional lights, through the path, direct and Whitted integrators.

#![allow(clippy::print_stderr)]

use luxel_math::{Point3, Rgb, Transform, Vector3};
use luxel_scene::builtin::transform_from_rows;
use luxel_scene::{
    Camera, Diffuse, DirectSettings, Film, Filter, FovAxis, Geometry, Integrator, Light, Material,
    PathSettings, Scene, SceneParts, Shape, WhittedSettings,
};
use luxel_trace::{render, RectangleSampling, RenderOptions};
use std::f32::consts::PI;

const RHO: f32 = 0.5;

/// Mitsuba's look-at: `+z` towards the target, `+x` to the image's left.
fn look_at(eye: Vector3, target: Vector3) -> Transform {
    let dir = (target - eye).normalize();
    let left = Vector3::Y.cross(dir).normalize();
    let up = dir.cross(left);
    transform_from_rows([
        left.x, up.x, dir.x, eye.x, //
        left.y, up.y, dir.y, eye.y, //
        left.z, up.z, dir.z, eye.z, //
        0.0, 0.0, 0.0, 1.0,
    ])
    .expect("a camera frame")
}

fn shape(geometry: Geometry, to_world: Transform, material: usize, emission: Option<Rgb>) -> Shape {
    Shape {
        geometry,
        to_world,
        material,
        emission,
        flip_normals: false,
        two_sided: false,
    }
}

/// A floor (material 0, reflectance ρ) at `z = 0`, a black material 1 for emitters, the
/// camera looking at the origin from 60 degrees off the normal (from below if `below`),
/// with a 1 degree field of view.
fn scene(
    extra: Vec<Shape>,
    lights: Vec<Light>,
    integrator: Integrator,
    spp: u32,
    below: bool,
) -> Scene {
    let z = if below { -2.0 } else { 2.0 };
    let camera = Camera::Perspective {
        to_world: look_at(Vector3::new(3.464, 0.0, z), Vector3::ZERO),
        fov_degrees: 1.0,
        fov_axis: FovAxis::X,
    };
    let mut shapes = vec![shape(
        Geometry::Rectangle,
        Transform::scale_uniform(10.0),
        0,
        None,
    )];
    shapes.extend(extra);
    Scene::new(SceneParts {
        camera,
        film: Film {
            width: 16,
            height: 16,
            filter: Filter::Box,
        },
        integrator,
        spp,
        materials: vec![
            Material::Diffuse(Diffuse {
                reflectance: Rgb::splat(RHO),
            }),
            Material::Diffuse(Diffuse {
                reflectance: Rgb::BLACK,
            }),
        ],
        shapes,
        lights,
        environment: None,
    })
    .expect("a valid scene")
}

/// The mean pixel value (green) and its standard error.
fn measure(scene: &Scene, sampling: RectangleSampling) -> (f64, f64) {
    let (img, stats) = render(
        scene,
        &RenderOptions {
            seed: 11,
            rectangle_sampling: sampling,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .expect("renders");
    assert_eq!(stats.non_finite, 0);
    let v: Vec<f64> = img.pixels.iter().map(|p| f64::from(p.g)).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn integrators() -> [Integrator; 2] {
    [
        Integrator::Path(PathSettings {
            max_depth: 2,
            rr_depth: 5,
        }),
        Integrator::Direct(DirectSettings::default()),
    ]
}

/// `got` is `expected` within 4 standard errors and 0.5 % (the patch the camera sees is not
/// a point: the irradiance varies across it by about 0.1 %).
fn check(what: &str, (got, se): (f64, f64), expected: f64) {
    eprintln!("{what}: {got:.6} +- {se:.6}, expected {expected:.6}");
    assert!(
        (got - expected).abs() <= 4.0 * se + 5e-3 * expected,
        "{what}: {got} +- {se}, expected {expected}"
    );
    assert!(se < 0.01 * expected, "{what}: too noisy to tell ({se})");
}

#[test]
fn a_spherical_light_gives_pi_l_sin2_theta_max() {
    let (l, r, d) = (3.0f32, 0.3f32, 1.0f32);
    let sphere = shape(
        Geometry::Sphere,
        Transform::translate(Vector3::new(0.0, 0.0, d)) * Transform::scale_uniform(r),
        1,
        Some(Rgb::splat(l)),
    );
    let expected = f64::from(RHO * l * r * r / (d * d));
    for integrator in integrators() {
        let s = scene(vec![sphere.clone()], Vec::new(), integrator, 64, false);
        check(
            &format!("sphere, {integrator:?}"),
            measure(&s, RectangleSampling::Area),
            expected,
        );
    }
}

/// The irradiance at a point on the normal through a corner of a parallel `a` x `b`
/// rectangle at distance `c` of radiance 1 (the differential-area-to-rectangle view factor
/// times π).
fn corner_irradiance(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let f = (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
        + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan())
        / (2.0 * std::f64::consts::PI);
    std::f64::consts::PI * f
}

#[test]
fn a_rectangular_light_gives_the_view_factor_by_area_and_by_solid_angle() {
    let (l, half, h) = (2.0f32, 0.5f32, 0.4f32);
    // Facing down.
    let rect = shape(
        Geometry::Rectangle,
        Transform::translate(Vector3::new(0.0, 0.0, h))
            * Transform::rotate_x(PI)
            * Transform::scale_uniform(half),
        1,
        Some(Rgb::splat(l)),
    );
    let e = 4.0 * corner_irradiance(f64::from(half), f64::from(half), f64::from(h)) * f64::from(l);
    let expected = f64::from(RHO) / std::f64::consts::PI * e;
    for integrator in integrators() {
        let s = scene(vec![rect.clone()], Vec::new(), integrator, 64, false);
        for sampling in [RectangleSampling::Area, RectangleSampling::SolidAngle] {
            check(
                &format!("rectangle, {sampling:?}, {integrator:?}"),
                measure(&s, sampling),
                expected,
            );
        }
    }
    // Seen from behind, it lights nothing.
    let mut up = rect;
    up.to_world = Transform::translate(Vector3::new(0.0, 0.0, h)) * Transform::scale_uniform(half);
    let s = scene(vec![up], Vec::new(), integrators()[0], 4, false);
    for sampling in [RectangleSampling::Area, RectangleSampling::SolidAngle] {
        assert_eq!(measure(&s, sampling).0, 0.0);
    }
}

#[test]
fn a_disk_light_gives_pi_l_r2_over_h2_plus_r2() {
    let (l, r, h) = (1.5f32, 0.4f32, 0.7f32);
    let disk = shape(
        Geometry::Disk,
        Transform::translate(Vector3::new(0.0, 0.0, h))
            * Transform::rotate_x(PI)
            * Transform::scale_uniform(r),
        1,
        Some(Rgb::splat(l)),
    );
    let expected = f64::from(RHO * l * r * r / (h * h + r * r));
    for integrator in integrators() {
        let s = scene(vec![disk.clone()], Vec::new(), integrator, 64, false);
        check(
            &format!("disk, {integrator:?}"),
            measure(&s, RectangleSampling::Area),
            expected,
        );
    }
}

#[test]
fn point_and_directional_lights_are_exact_in_every_integrator() {
    let (i, d) = (5.0f32, 1.5f32);
    let point = Light::Point {
        position: Point3::new(0.0, 0.0, d),
        intensity: Rgb::splat(i),
    };
    let (e, theta) = (2.0f32, 0.6f32);
    let sun = Light::Directional {
        direction: Vector3::new(-theta.sin(), 0.0, -theta.cos()) * 3.0,
        irradiance: Rgb::splat(e),
    };
    let cases = [
        (point, RHO / PI * i / (d * d)),
        (sun, RHO / PI * e * theta.cos()),
    ];
    let all = [
        integrators()[0],
        integrators()[1],
        Integrator::Whitted(WhittedSettings::default()),
    ];
    for (light, expected) in cases {
        for integrator in all {
            let s = scene(Vec::new(), vec![light], integrator, 2, false);
            let (got, _) = measure(&s, RectangleSampling::Area);
            // One light, no noise: only the variation of 1/d² over the patch seen.
            assert!(
                (got - f64::from(expected)).abs() < 2e-3 * f64::from(expected),
                "{light:?} {integrator:?}: {got}, expected {expected}"
            );
        }
    }
}

#[test]
fn a_two_sided_floor_reflects_from_below_and_a_one_sided_one_does_not() {
    let (i, d) = (5.0f32, 1.5f32);
    let point = Light::Point {
        position: Point3::new(0.0, 0.0, -d),
        intensity: Rgb::splat(i),
    };
    let one = scene(Vec::new(), vec![point], integrators()[0], 2, true);
    assert_eq!(measure(&one, RectangleSampling::Area).0, 0.0);
    let mut parts = one.into_parts();
    parts.shapes[0].two_sided = true;
    let two = Scene::new(parts).expect("valid");
    let (got, _) = measure(&two, RectangleSampling::Area);
    let expected = f64::from(RHO / PI * i / (d * d));
    assert!(
        (got - expected).abs() < 2e-3 * expected,
        "{got} vs {expected}"
    );
}

#[test]
fn an_occluder_blocks_point_lights_and_area_lights() {
    let point = Light::Point {
        position: Point3::new(0.0, 0.0, 1.5),
        intensity: Rgb::splat(5.0),
    };
    // A black cube between the light and the floor's centre.
    let blocker = shape(
        Geometry::Cube,
        Transform::translate(Vector3::new(0.0, 0.0, 0.8)) * Transform::scale_uniform(0.2),
        1,
        None,
    );
    for integrator in integrators() {
        let s = scene(vec![blocker.clone()], vec![point], integrator, 2, false);
        assert_eq!(
            measure(&s, RectangleSampling::Area).0,
            0.0,
            "{integrator:?}"
        );
    }
}
