//! Cameras: the thin lens focuses every ray of a film point on one point of the focal plane,
//! and reduces to the pinhole at aperture 0.

use luxel_math::{Point2, Point3, Rng, Transform, Vector3};
use luxel_scene::{Camera, FovAxis};

fn rotated() -> Transform {
    Transform::translate(Vector3::new(1.0, -2.0, 3.0))
        * Transform::rotate(Vector3::new(1.0, 2.0, 0.5), 0.7)
}

#[test]
fn a_thin_lens_focuses_every_lens_sample_on_one_point_of_the_focal_plane() {
    let to_world = rotated();
    let focus = 4.0;
    let cam = Camera::ThinLens {
        to_world,
        fov_degrees: 45.0,
        fov_axis: FovAxis::X,
        aperture_radius: 0.3,
        focus_distance: focus,
    };
    let pinhole = Camera::Perspective {
        to_world,
        fov_degrees: 45.0,
        fov_axis: FovAxis::X,
    };
    let mut rng = Rng::new(1, 1);
    for _ in 0..200 {
        let (x, y) = (rng.uniform_f32() * 64.0, rng.uniform_f32() * 48.0);
        // The pinhole ray's point at depth `focus` (camera z), in world space.
        let (po, pd) = pinhole.ray(x, y, 64, 48, Point2::new(0.5, 0.5));
        let forward = to_world
            .transform_vector(Vector3::new(0.0, 0.0, 1.0))
            .normalize();
        let t = focus / pd.dot(forward);
        let target = po + pd * t;
        let mut spread = 0.0f32;
        for _ in 0..8 {
            let (o, d) = cam.ray(x, y, 64, 48, rng.uniform_2d());
            assert!((d.length() - 1.0).abs() < 1e-5);
            // The origin lies on the lens disk: in the plane through the camera centre.
            assert!((o - po).dot(forward).abs() < 1e-4);
            assert!((o - po).length() <= 0.3 + 1e-5);
            let t = (target - o).dot(forward) / d.dot(forward);
            let p: Point3 = o + d * t;
            spread = spread.max(p.distance(target));
        }
        assert!(
            spread < 1e-4,
            "rays of one film point meet in focus: spread {spread}"
        );
    }
}

#[test]
fn a_thin_lens_of_aperture_zero_is_the_pinhole() {
    let to_world = rotated();
    let lens = Camera::ThinLens {
        to_world,
        fov_degrees: 30.0,
        fov_axis: FovAxis::Y,
        aperture_radius: 0.0,
        focus_distance: 2.0,
    };
    let pinhole = Camera::Perspective {
        to_world,
        fov_degrees: 30.0,
        fov_axis: FovAxis::Y,
    };
    let (a, da) = lens.ray(10.0, 20.0, 40, 30, Point2::new(0.9, 0.1));
    let (b, db) = pinhole.ray(10.0, 20.0, 40, 30, Point2::new(0.2, 0.7));
    assert!(a.distance(b) < 1e-5 && (da - db).length() < 1e-5);
}

#[test]
fn bad_lenses_are_refused() {
    let mut parts = luxel_scene::builtin::cornell_box().into_parts();
    for (aperture, focus) in [
        (-0.1, 1.0),
        (f32::NAN, 1.0),
        (0.1, 0.0),
        (0.1, f32::INFINITY),
    ] {
        parts.camera = Camera::ThinLens {
            to_world: Transform::IDENTITY,
            fov_degrees: 40.0,
            fov_axis: FovAxis::X,
            aperture_radius: aperture,
            focus_distance: focus,
        };
        let err = luxel_scene::Scene::new(parts.clone()).unwrap_err();
        assert!(err.to_string().starts_with("camera:"), "{err}");
    }
}
