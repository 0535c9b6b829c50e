//! Built-in scenes.

use crate::{
    Camera, Diffuse, Film, Filter, FovAxis, Geometry, Integrator, Material, PathSettings, Scene,
    SceneParts, Shape,
};
use luxel_math::{Rgb, Transform};

/// A transform from a matrix written row by row (as Mitsuba's XML writes it), or `None`
/// when it is singular or not finite.
#[must_use]
pub fn transform_from_rows(rows: [f32; 16]) -> Option<Transform> {
    Transform::from_matrix(glam::Mat4::from_cols_array(&rows).transpose())
}

/// Mitsuba 3's Cornell box (`mi.cornell_box()`), with exactly the parameters of
/// `cornell-box.xml` in luxel's shared reference data: 256 x 256 pixels, a 39.3077° field
/// of view across the smaller side, 64 samples per pixel, `path` with `max_depth` 8 and
/// `rr_depth` 5, three diffuse materials, a rectangular area light under the ceiling, and
/// two rotated boxes.
#[must_use]
#[allow(clippy::missing_panics_doc)]
// The reference file's digits, kept verbatim (they round to the same f32).
#[allow(clippy::excessive_precision)]
pub fn cornell_box() -> Scene {
    // The matrices are copied from the reference file (row by row); each is invertible, so
    // `transform_from_rows` cannot fail on them.
    let t = |rows: [f32; 16]| transform_from_rows(rows).expect("a valid built-in transform");
    let camera = Camera::Perspective {
        to_world: t([
            -1.0,
            0.0,
            0.0,
            0.0, //
            0.0,
            0.99999994,
            0.0,
            0.0, //
            0.0,
            0.0,
            -0.99999994,
            3.9000001, //
            0.0,
            0.0,
            0.0,
            1.0,
        ]),
        fov_degrees: 39.3077,
        fov_axis: FovAxis::Smaller,
    };
    let diffuse = |r: f32, g: f32, b: f32| {
        Material::Diffuse(Diffuse {
            reflectance: Rgb::new(r, g, b),
        })
    };
    let materials = vec![
        diffuse(0.885809, 0.698859, 0.666422),
        diffuse(0.105421, 0.37798, 0.076425),
        diffuse(0.570068, 0.0430135, 0.0443706),
    ];
    let (white, green, red) = (0, 1, 2);
    let shape = |geometry: Geometry, rows: [f32; 16], material: usize| Shape {
        geometry,
        to_world: t(rows),
        material,
        emission: None,
        flip_normals: false,
        two_sided: false,
    };
    let mut light = shape(
        Geometry::Rectangle,
        [
            0.229999989,
            0.0,
            0.0,
            0.0, //
            0.0,
            -8.30516367e-09,
            -0.189999998,
            0.99000001, //
            0.0,
            0.189999998,
            -8.30516367e-09,
            0.00999999978, //
            0.0,
            0.0,
            0.0,
            1.0,
        ],
        white,
    );
    light.emission = Some(Rgb::new(18.387, 13.9873, 6.75357));
    let shapes = vec![
        light,
        // Floor.
        shape(
            Geometry::Rectangle,
            [
                0.99999994,
                0.0,
                0.0,
                0.0, //
                0.0,
                -4.37113883e-08,
                1.0,
                -1.0, //
                0.0,
                -1.0,
                -4.37113883e-08,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            white,
        ),
        // Ceiling.
        shape(
            Geometry::Rectangle,
            [
                0.99999994,
                0.0,
                0.0,
                0.0, //
                0.0,
                -4.37113883e-08,
                -1.0,
                1.0, //
                0.0,
                1.0,
                -4.37113883e-08,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            white,
        ),
        // Back wall.
        shape(
            Geometry::Rectangle,
            [
                1.0, 0.0, 0.0, 0.0, //
                0.0, 1.0, 0.0, 0.0, //
                0.0, 0.0, 1.0, -1.0, //
                0.0, 0.0, 0.0, 1.0,
            ],
            white,
        ),
        // Green wall (right).
        shape(
            Geometry::Rectangle,
            [
                -4.37113883e-08,
                0.0,
                -1.0,
                1.0, //
                0.0,
                0.99999994,
                0.0,
                0.0, //
                1.0,
                0.0,
                -4.37113883e-08,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            green,
        ),
        // Red wall (left).
        shape(
            Geometry::Rectangle,
            [
                -4.37113883e-08,
                0.0,
                1.0,
                -1.0, //
                0.0,
                0.99999994,
                0.0,
                0.0, //
                -1.0,
                0.0,
                -4.37113883e-08,
                0.0, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            red,
        ),
        // Small box.
        shape(
            Geometry::Cube,
            [
                0.28689146,
                0.0,
                -0.087711513,
                0.335000008, //
                0.0,
                0.300000012,
                0.0,
                -0.699999988, //
                0.087711513,
                0.0,
                0.28689146,
                0.379999995, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            white,
        ),
        // Large box.
        shape(
            Geometry::Cube,
            [
                0.284909755,
                0.0,
                0.0939491391,
                -0.330000013, //
                0.0,
                0.610000014,
                0.0,
                -0.400000006, //
                -0.0939491391,
                0.0,
                0.284909755,
                -0.280000001, //
                0.0,
                0.0,
                0.0,
                1.0,
            ],
            white,
        ),
    ];
    Scene::new(SceneParts {
        camera,
        film: Film {
            width: 256,
            height: 256,
            filter: Filter::Box,
        },
        integrator: Integrator::Path(PathSettings {
            max_depth: 8,
            rr_depth: 5,
        }),
        spp: 64,
        materials,
        shapes,
        lights: Vec::new(),
        environment: None,
    })
    .expect("the built-in Cornell box is a valid scene")
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point2;

    #[test]
    fn the_cornell_box_light_faces_down_and_the_walls_face_inward() {
        let s = cornell_box();
        let tris: Vec<_> = s.shapes().iter().map(Shape::triangles).collect();
        let n = |t: &[luxel_math::Point3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        // Light: facing -y, area 4 * 0.23 * 0.19.
        let light = &tris[0];
        let area: f32 = light
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length())
            .sum();
        assert!((area - 4.0 * 0.23 * 0.19).abs() < 1e-5, "{area}");
        assert!(n(&light[0]).y < -0.999);
        assert!(n(&tris[1][0]).y > 0.999, "floor faces up");
        assert!(n(&tris[2][0]).y < -0.999, "ceiling faces down");
        assert!(n(&tris[3][0]).z > 0.999, "back wall faces the camera");
        assert!(n(&tris[4][0]).x < -0.999, "green wall at x = 1 faces -x");
        assert!(n(&tris[5][0]).x > 0.999, "red wall at x = -1 faces +x");
    }

    #[test]
    fn the_camera_sits_at_z_3_9_and_looks_down_minus_z_with_red_on_the_left() {
        let s = cornell_box();
        let (o, d) = s
            .camera()
            .ray(128.0, 128.0, 256, 256, Point2::new(0.5, 0.5));
        assert!((o.z - 3.9).abs() < 1e-5 && o.x.abs() < 1e-6 && o.y.abs() < 1e-6);
        assert!(d.z < -0.999);
        // The left edge of the image looks towards -x (the red wall).
        let (_, left) = s.camera().ray(0.0, 128.0, 256, 256, Point2::new(0.5, 0.5));
        assert!(left.x < 0.0);
        let (_, top) = s.camera().ray(128.0, 0.0, 256, 256, Point2::new(0.5, 0.5));
        assert!(top.y > 0.0);
        // Half the field of view at the edge: tan(19.65385°).
        let half = (left.x / left.z).abs();
        assert!((half - (39.3077f32 / 2.0).to_radians().tan()).abs() < 1e-5);
    }
}
