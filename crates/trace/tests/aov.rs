//! The debug images: normals, albedo, depth and ambient occlusion of a cube seen head on.

use luxel_math::{Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Diffuse, Film, Filter, FovAxis, Geometry, Integrator, Material, Scene, SceneParts,
    Shape,
};
use luxel_trace::{render, Mode, RenderOptions};

const SIDE: u32 = 32;

/// A cube of side 1 at the origin, the camera 3 away on +z looking at it.
fn scene() -> Scene {
    Scene::new(SceneParts {
        camera: Camera::Perspective {
            to_world: Transform::translate(Vector3::new(0.0, 0.0, 3.0))
                * Transform::scale(-1.0, 1.0, -1.0),
            fov_degrees: 40.0,
            fov_axis: FovAxis::X,
        },
        film: Film {
            width: SIDE,
            height: SIDE,
            filter: Filter::Box,
        },
        integrator: Integrator::default(),
        spp: 4,
        materials: vec![Material::Diffuse(Diffuse {
            reflectance: Rgb::new(0.2, 0.4, 0.6),
        })],
        shapes: vec![Shape {
            geometry: Geometry::Cube,
            to_world: Transform::scale_uniform(0.5),
            material: 0,
            emission: None,
            flip_normals: false,
            two_sided: false,
        }],
        lights: Vec::new(),
        environment: None,
    })
    .expect("valid")
}

fn image(mode: Mode) -> Vec<Rgb> {
    let (img, stats) = render(
        &scene(),
        &RenderOptions {
            seed: 1,
            mode,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(stats.non_finite, 0);
    img.pixels
}

fn centre(px: &[Rgb]) -> Rgb {
    px[(SIDE / 2 * SIDE + SIDE / 2) as usize]
}

#[test]
fn normals_depth_albedo_and_occlusion_of_the_face_towards_the_camera() {
    let n = image(Mode::Normals);
    assert_eq!(centre(&n), Rgb::new(0.0, 0.0, 1.0), "the +z face");
    assert_eq!(n[0], Rgb::BLACK, "a corner misses");
    let d = image(Mode::Depth);
    // 2.5 along the axis; the centre pixel's rays are within a pixel of it.
    assert!((centre(&d).r - 2.5).abs() < 2e-3, "{:?}", centre(&d));
    assert_eq!(d[0], Rgb::BLACK);
    let a = image(Mode::Albedo);
    assert_eq!(centre(&a), Rgb::new(0.2, 0.4, 0.6));
    // Alone in open space, a face of a convex shape sees nothing above it.
    let o = image(Mode::Ao);
    assert_eq!(centre(&o), Rgb::WHITE);
}

#[test]
fn ambient_occlusion_inside_a_closed_box_is_zero() {
    let mut parts = scene().into_parts();
    parts.shapes[0].to_world = Transform::scale_uniform(10.0);
    parts.shapes[0].flip_normals = true;
    let s = Scene::new(parts).unwrap();
    let (img, _) = render(
        &s,
        &RenderOptions {
            seed: 2,
            mode: Mode::Ao,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert!(img.pixels.iter().all(|p| *p == Rgb::BLACK));
}
