//! The same seed gives the same image, bit for bit, on any number of threads; another seed
//! gives another image.

use luxel_scene::builtin::cornell_box;
use luxel_trace::{render, RenderOptions};

fn render_on(threads: usize, seed: u64) -> Vec<luxel_math::Rgb> {
    let scene = cornell_box().with_spp(2).expect("valid spp");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a pool");
    let (image, stats) = pool
        .install(|| {
            render(
                &scene,
                &RenderOptions {
                    seed,
                    ..Default::default()
                },
                &|_, _| {},
            )
        })
        .expect("renders");
    assert_eq!(stats.non_finite, 0);
    assert_eq!(stats.samples, 256 * 256 * 2);
    image.pixels
}

#[test]
fn one_thread_and_three_threads_give_the_same_bits() {
    let a = render_on(1, 5);
    let b = render_on(3, 5);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
    let c = render_on(2, 6);
    assert_ne!(a, c, "another seed, another image");
}

#[test]
fn progress_counts_every_sample_once_tile_by_tile() {
    use std::sync::atomic::{AtomicU64, Ordering};
    // 256 tiles of 16 x 16 pixels; 2 spp in one pass.
    let scene = cornell_box().with_spp(2).expect("valid spp");
    let calls = AtomicU64::new(0);
    let max = AtomicU64::new(0);
    let total_samples = 256 * 256 * 2;
    render(&scene, &RenderOptions::default(), &|done, total| {
        calls.fetch_add(1, Ordering::Relaxed);
        max.fetch_max(done, Ordering::Relaxed);
        assert_eq!(total, total_samples);
    })
    .expect("renders");
    assert_eq!(calls.load(Ordering::Relaxed), 256);
    assert_eq!(max.load(Ordering::Relaxed), total_samples);
}

#[test]
fn a_render_stopped_early_keeps_whole_passes_and_says_so() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    // Cancelled before it starts: no samples, every pixel black, and the stop reported.
    let scene = cornell_box().with_spp(4).expect("valid spp");
    let flag = Arc::new(AtomicBool::new(true));
    let (img, stats) = render(
        &scene,
        &RenderOptions {
            cancel: Some(flag),
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .expect("renders");
    assert_eq!(stats.samples, 0);
    assert!(!stats.complete);
    assert_eq!(stats.stopped, Some(luxel_trace::Stop::Cancelled));
    assert!(img.pixels.iter().all(|p| *p == luxel_math::Rgb::BLACK));
    // A time limit of zero stops after the first tile of the first pass at the latest.
    let (_, stats) = render(
        &scene,
        &RenderOptions {
            time_limit: Some(std::time::Duration::ZERO),
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .expect("renders");
    assert_eq!(stats.stopped, Some(luxel_trace::Stop::TimeLimit));
    assert_eq!(stats.min_spp, 0);
    // No limit: complete.
    let (_, stats) = render(&scene, &RenderOptions::default(), &|_, _| {}).expect("renders");
    assert!(stats.complete && stats.stopped.is_none() && stats.min_spp == 4);
    assert_eq!(stats.samples, 256 * 256 * 4);
}

/// The Cornell box with a glass sphere, an emitting mirror disk, a spherical light, a point
/// light, a sun, a sky and a Gaussian filter: every emitter and shape kind, rendered by each
/// integrator, is the same on one thread and on three.
#[test]
fn every_light_shape_filter_and_integrator_is_deterministic() {
    use luxel_math::{Point3, Rgb, Transform, Vector3};
    use luxel_scene::{
        Dielectric, DirectSettings, Filter, Geometry, Integrator, Light, Material, Mirror,
        PathSettings, Scene, Shape, WhittedSettings,
    };
    let mut parts = cornell_box().into_parts();
    parts.film.width = 64;
    parts.film.height = 48;
    parts.film.filter = Filter::Gaussian { stddev: 0.5 };
    parts.spp = 3;
    let glass = parts.materials.len();
    parts
        .materials
        .push(Material::Dielectric(Dielectric::default()));
    parts.materials.push(Material::Mirror(Mirror::default()));
    let shape = |geometry, to_world, material, emission| Shape {
        geometry,
        to_world,
        material,
        emission,
        flip_normals: false,
        two_sided: true,
    };
    parts.shapes.push(shape(
        Geometry::Sphere,
        Transform::translate(Vector3::new(-0.3, 0.2, 0.3)) * Transform::scale_uniform(0.2),
        glass,
        None,
    ));
    parts.shapes.push(shape(
        Geometry::Disk,
        Transform::translate(Vector3::new(0.4, 0.5, -0.9)) * Transform::scale_uniform(0.2),
        glass + 1,
        Some(Rgb::splat(0.5)),
    ));
    parts.shapes.push(shape(
        Geometry::Sphere,
        Transform::translate(Vector3::new(0.5, -0.5, 0.5)) * Transform::scale_uniform(0.1),
        0,
        Some(Rgb::new(2.0, 1.0, 0.5)),
    ));
    parts.lights = vec![
        Light::Point {
            position: Point3::new(0.0, 0.8, 0.5),
            intensity: Rgb::splat(0.7),
        },
        Light::Directional {
            direction: Vector3::new(0.1, -1.0, -0.2),
            irradiance: Rgb::splat(0.3),
        },
    ];
    parts.environment = Some(Rgb::new(0.1, 0.2, 0.3));
    for integrator in [
        Integrator::Path(PathSettings::default()),
        Integrator::Direct(DirectSettings {
            emitter_samples: 2,
            bsdf_samples: 1,
        }),
        Integrator::Whitted(WhittedSettings::default()),
    ] {
        let mut p = parts.clone();
        p.integrator = integrator;
        let scene = Scene::new(p).expect("valid");
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool")
                .install(|| render(&scene, &RenderOptions::default(), &|_, _| {}))
                .expect("renders")
        };
        let (a, sa) = on(1);
        let (b, sb) = on(3);
        assert_eq!(sa.non_finite, 0, "{integrator:?}");
        assert_eq!(sa, sb);
        assert!(
            a.pixels
                .iter()
                .zip(&b.pixels)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)),
            "{integrator:?}"
        );
    }
}
