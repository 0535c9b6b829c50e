//! The Mitsuba XML scene reader: every supported element and parameter with its default,
//! every kind of error with its line, hostile documents, meshes, and Mitsuba 3's own rays
//! and bounds for the same files.

use luxel_io::scene_mesh::SceneReadOptions;
use luxel_io::scene_toml::SceneReadError;
use luxel_io::scene_xml::{parse_xml_scene, read_xml_scene, MAX_XML_DEPTH};
use luxel_math::{Point3, Rgb, Transform, Vector3};
use luxel_scene::{
    Camera, Conductor, Dielectric, Diffuse, DirectSettings, Distribution, Film, Filter, FovAxis,
    FresnelModel, Geometry, Integrator, Light, Material, Microfacet, Mirror, PathSettings, Plastic,
    RoughConductor, RoughDielectric, Scene, MAX_PATH_DEPTH,
};
use std::path::Path;

fn parse(xml: &str) -> Result<Scene, SceneReadError> {
    parse_xml_scene(xml, Path::new("scene.xml"), &SceneReadOptions::default())
}

/// A document: `<scene>` on line 1, a default sensor on line 2, `body` from line 3.
fn doc(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n<sensor type=\"perspective\"/>\n{body}\n</scene>\n")
}

/// A document whose sensor holds `inner`, from line 3.
fn sensor_doc(kind: &str, inner: &str) -> String {
    format!("<scene version=\"3.0.0\">\n<sensor type=\"{kind}\">\n{inner}\n</sensor>\n</scene>\n")
}

fn ok(xml: &str) -> Scene {
    parse(xml).unwrap_or_else(|e| panic!("{e}\n{xml}"))
}

fn ok_body(body: &str) -> Scene {
    ok(&doc(body))
}

/// `xml` is refused with a message on `line` that contains `part`.
#[track_caller]
fn fails(xml: &str, line: usize, part: &str) {
    let e = match parse(xml) {
        Ok(_) => panic!("accepted, but should fail with {part:?}:\n{xml}"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.starts_with(&format!("scene.xml:{line}: ")),
        "{e}\nexpected line {line}"
    );
    assert!(e.contains(part), "{e}\nexpected {part:?}");
}

#[track_caller]
fn fails_body(body: &str, line: usize, part: &str) {
    fails(&doc(body), line, part);
}

/// The one material of a scene of one shape.
fn material_of(body: &str) -> Material {
    let s = ok_body(&format!("<shape type=\"rectangle\">{body}</shape>"));
    s.materials()[s.shapes()[0].material]
}

fn rgb(r: f32, g: f32, b: f32) -> Rgb {
    Rgb::new(r, g, b)
}

fn camera_of(kind: &str, inner: &str) -> Camera {
    *ok(&sensor_doc(kind, inner)).camera()
}

fn perspective(fov_degrees: f32, fov_axis: FovAxis) -> Camera {
    Camera::Perspective {
        to_world: Transform::IDENTITY,
        fov_degrees,
        fov_axis,
    }
}

fn to_world_of(ops: &str) -> Transform {
    let s = ok_body(&format!(
        "<shape type=\"cube\"><transform name=\"to_world\">{ops}</transform></shape>"
    ));
    s.shapes()[0].to_world
}

#[track_caller]
fn assert_maps(t: &Transform, from: [f32; 3], to: [f32; 3]) {
    let p = t.transform_point(Point3::new(from[0], from[1], from[2]));
    let d = (p - Point3::new(to[0], to[1], to[2])).length();
    assert!(d < 1e-5, "{from:?} maps to {p:?}, expected {to:?}");
}

// ---------------------------------------------------------------------------------------
// The sensor, its film and sampler, and the integrator.

#[test]
fn an_empty_sensor_has_mitsubas_defaults() {
    let s = ok("<scene version=\"3.0.0\"><sensor type=\"perspective\"/></scene>");
    assert_eq!(
        s.film(),
        Film {
            width: 768,
            height: 576,
            filter: Filter::Gaussian { stddev: 0.5 }
        }
    );
    assert_eq!(s.spp(), 4);
    assert_eq!(
        s.integrator(),
        Integrator::Path(PathSettings {
            max_depth: MAX_PATH_DEPTH,
            rr_depth: 5
        })
    );
    // focal_length 50mm: a diagonal field of view of 2 atan(43.27 / 100) = 46.79°, which
    // Mitsuba 3.9.1 reports as x_fov = 38.18484° for 768 x 576.
    let Camera::Perspective {
        to_world,
        fov_degrees,
        fov_axis,
    } = *s.camera()
    else {
        panic!("{:?}", s.camera());
    };
    assert_eq!(
        (to_world, fov_axis),
        (Transform::IDENTITY, FovAxis::Diagonal)
    );
    assert!((fov_degrees - 46.792_7).abs() < 1e-3, "{fov_degrees}");
    let (tx, _) = s.camera().half_tangents(768, 576);
    assert!((tx - (38.184_84f32 / 2.0).to_radians().tan()).abs() < 1e-6);
    assert!(s.materials().is_empty() && s.shapes().is_empty() && s.lights().is_empty());
    assert_eq!(s.environment(), None);
}

#[test]
fn fov_and_each_fov_axis() {
    for (name, axis) in [
        ("x", FovAxis::X),
        ("y", FovAxis::Y),
        ("diagonal", FovAxis::Diagonal),
        ("smaller", FovAxis::Smaller),
        ("larger", FovAxis::Larger),
        ("Y", FovAxis::Y),
    ] {
        let c = camera_of(
            "perspective",
            &format!(
                "<float name=\"fov\" value=\"30\"/><string name=\"fov_axis\" value=\"{name}\"/>"
            ),
        );
        assert_eq!(c, perspective(30.0, axis), "{name}");
    }
    // Without fov_axis: x. An integer is a float.
    assert_eq!(
        camera_of("perspective", "<integer name=\"fov\" value=\"30\"/>"),
        perspective(30.0, FovAxis::X)
    );
    fails(
        &sensor_doc(
            "perspective",
            "<float name=\"fov\" value=\"30\"/>\n<string name=\"fov_axis\" value=\"z\"/>",
        ),
        4,
        "fov_axis \"z\" is not x, y, diagonal, smaller or larger",
    );
    for bad in ["0", "180", "-5"] {
        fails(
            &sensor_doc(
                "perspective",
                &format!("<float name=\"fov\" value=\"{bad}\"/>"),
            ),
            3,
            "must be strictly between 0 and 180",
        );
    }
}

#[test]
fn focal_length_gives_a_diagonal_field_of_view() {
    // 2 atan(√(36² + 24²) / 70) = 63.44°; Mitsuba 3.9.1 reports x_fov = 52.62254° at 768 x 576.
    for f in ["35mm", "35", " 35mm "] {
        let c = camera_of(
            "perspective",
            &format!("<string name=\"focal_length\" value=\"{f}\"/>"),
        );
        let Camera::Perspective {
            fov_degrees,
            fov_axis,
            ..
        } = c
        else {
            panic!()
        };
        assert_eq!(fov_axis, FovAxis::Diagonal);
        assert!((fov_degrees - 63.440_5).abs() < 1e-3, "{fov_degrees}");
        let (tx, _) = c.half_tangents(768, 576);
        assert!((tx - (52.622_54f32 / 2.0).to_radians().tan()).abs() < 1e-6);
    }
    let both = "<float name=\"fov\" value=\"30\"/>\n<string name=\"focal_length\" value=\"35mm\"/>";
    fails(
        &sensor_doc("perspective", both),
        4,
        "give fov or focal_length, not both",
    );
    fails(
        &sensor_doc("perspective", "<string name=\"focal_length\" value=\"35mm\"/>\n<string name=\"fov_axis\" value=\"y\"/>"),
        4,
        "fov_axis goes with fov",
    );
    for bad in ["abc", "-5mm", "0mm", "35 mm x"] {
        fails(
            &sensor_doc(
                "perspective",
                &format!("<string name=\"focal_length\" value=\"{bad}\"/>"),
            ),
            3,
            "is not a positive length",
        );
    }
    // Mitsuba wants a string here.
    fails(
        &sensor_doc("perspective", "<float name=\"focal_length\" value=\"35\"/>"),
        3,
        "focal_length of <sensor type=\"perspective\"> is a <string>, not <float>",
    );
}

#[test]
fn near_and_far_clip_are_accepted_and_checked() {
    let c = camera_of(
        "perspective",
        "<float name=\"fov\" value=\"40\"/><float name=\"near_clip\" value=\"0.5\"/><float name=\"far_clip\" value=\"50\"/>",
    );
    assert_eq!(c, perspective(40.0, FovAxis::X));
    for (near, far) in [("0", "10"), ("1", "1"), ("5", "2"), ("-1", "10")] {
        fails(
            &sensor_doc(
                "perspective",
                &format!("<float name=\"near_clip\" value=\"{near}\"/><float name=\"far_clip\" value=\"{far}\"/>"),
            ),
            2,
            "need 0 < near_clip < far_clip",
        );
    }
}

#[test]
fn a_camera_to_world_may_rotate_and_translate_but_not_scale() {
    let c = camera_of(
        "perspective",
        "<transform name=\"to_world\"><rotate y=\"1\" angle=\"90\"/><translate x=\"2\"/></transform>",
    );
    let Camera::Perspective { to_world, .. } = c else {
        panic!()
    };
    assert_maps(&to_world, [0.0, 0.0, 1.0], [3.0, 0.0, 0.0]);
    for ops in [
        "<scale value=\"2\"/>",
        "<scale x=\"1.01\"/>",
        "<matrix value=\"1 0.1 0 0 0 1 0 0 0 0 1 0 0 0 0 1\"/>",
        "<rotate z=\"2\" angle=\"30\"/>",
    ] {
        fails(
            &sensor_doc(
                "perspective",
                &format!("<transform name=\"to_world\">\n{ops}\n</transform>"),
            ),
            3,
            "a camera's to_world must be a rotation and translation",
        );
    }
    // A mirror keeps lengths: Mitsuba accepts it, and so does luxel.
    camera_of(
        "perspective",
        "<transform name=\"to_world\"><scale x=\"-1\"/></transform>",
    );
}

#[test]
fn thinlens_parameters_and_defaults() {
    let c = camera_of(
        "thinlens",
        "<float name=\"fov\" value=\"35\"/><string name=\"fov_axis\" value=\"smaller\"/>\
         <float name=\"aperture_radius\" value=\"0.2\"/><float name=\"focus_distance\" value=\"3\"/>",
    );
    assert_eq!(
        c,
        Camera::ThinLens {
            to_world: Transform::IDENTITY,
            fov_degrees: 35.0,
            fov_axis: FovAxis::Smaller,
            aperture_radius: 0.2,
            focus_distance: 3.0
        }
    );
    // focus_distance defaults to far_clip, as in Mitsuba.
    let c = camera_of(
        "thinlens",
        "<float name=\"aperture_radius\" value=\"0\"/><float name=\"far_clip\" value=\"250\"/>",
    );
    assert!(
        matches!(c, Camera::ThinLens { focus_distance, aperture_radius, .. } if focus_distance == 250.0 && aperture_radius == 0.0)
    );
    fails(
        &sensor_doc("thinlens", ""),
        2,
        "aperture_radius is required",
    );
    fails(
        &sensor_doc("thinlens", "<float name=\"aperture_radius\" value=\"-1\"/>"),
        2,
        "aperture_radius -1: must be finite and >= 0",
    );
    fails(
        &sensor_doc("perspective", "<float name=\"aperture_radius\" value=\"0.1\"/>"),
        3,
        "<float name=\"aperture_radius\">: <sensor type=\"perspective\"> has no parameter \"aperture_radius\"",
    );
    fails(
        &sensor_doc("orthographic", ""),
        2,
        "<sensor type=\"orthographic\">: not supported (supported: perspective, thinlens)",
    );
}

#[test]
fn film_and_reconstruction_filters() {
    let film = |inner: &str| {
        ok(&sensor_doc(
            "perspective",
            &format!("<film type=\"hdrfilm\">{inner}</film>"),
        ))
        .film()
    };
    assert_eq!(
        film("<integer name=\"width\" value=\"320\"/><integer name=\"height\" value=\"200\"/>"),
        Film {
            width: 320,
            height: 200,
            filter: Filter::Gaussian { stddev: 0.5 }
        }
    );
    assert_eq!(film("<integer name=\"width\" value=\"10\"/>").height, 576);
    for f in ["rgb", "rgba", "RGB"] {
        film(&format!("<string name=\"pixel_format\" value=\"{f}\"/>"));
    }
    assert_eq!(film("<rfilter type=\"box\"/>").filter, Filter::Box);
    assert_eq!(
        film("<rfilter type=\"tent\"/>").filter,
        Filter::Tent { radius: 1.0 }
    );
    assert_eq!(
        film("<rfilter type=\"tent\"><float name=\"radius\" value=\"2\"/></rfilter>").filter,
        Filter::Tent { radius: 2.0 }
    );
    assert_eq!(
        film("<rfilter type=\"gaussian\"/>").filter,
        Filter::Gaussian { stddev: 0.5 }
    );
    assert_eq!(
        film("<rfilter type=\"gaussian\"><float name=\"stddev\" value=\"0.3\"/></rfilter>").filter,
        Filter::Gaussian { stddev: 0.3 }
    );
    let bad = |inner: &str, line: usize, part: &str| {
        fails(
            &sensor_doc(
                "perspective",
                &format!("<film type=\"hdrfilm\">\n{inner}\n</film>"),
            ),
            line,
            part,
        );
    };
    bad(
        "<string name=\"pixel_format\" value=\"luminance\"/>",
        4,
        "pixel_format \"luminance\" is not supported",
    );
    bad(
        "<rfilter type=\"mitchell\"/>",
        4,
        "<rfilter type=\"mitchell\">: not supported (supported: box, tent, gaussian)",
    );
    bad(
        "<rfilter type=\"box\"/><rfilter type=\"box\"/>",
        4,
        "only one <rfilter>",
    );
    bad(
        "<integer name=\"width\" value=\"0\"/>",
        4,
        "0 is out of range (1 to 65536)",
    );
    bad(
        "<integer name=\"height\" value=\"-3\"/>",
        4,
        "-3 is out of range",
    );
    bad(
        "<float name=\"width\" value=\"64\"/>",
        4,
        "width of <film type=\"hdrfilm\"> is an <integer>, not <float>",
    );
    bad(
        "<rfilter type=\"tent\">\n<float name=\"radius\" value=\"100\"/></rfilter>",
        4,
        "film filter: radius 100",
    );
    bad(
        "<integer name=\"crop_width\" value=\"3\"/>",
        4,
        "has no parameter \"crop_width\"",
    );
    fails(
        &sensor_doc("perspective", "<film type=\"specfilm\"/>"),
        3,
        "<film type=\"specfilm\">: not supported (supported: hdrfilm)",
    );
    fails(
        &sensor_doc(
            "perspective",
            "<film type=\"hdrfilm\"/>\n<film type=\"hdrfilm\"/>",
        ),
        4,
        "only one <film>",
    );
    // Too many pixels: Scene::new's check, on the film's line.
    fails(
        &sensor_doc(
            "perspective",
            "<film type=\"hdrfilm\"><integer name=\"width\" value=\"65536\"/><integer name=\"height\" value=\"65536\"/></film>",
        ),
        3,
        "film is 65536x65536",
    );
}

#[test]
fn the_independent_sampler() {
    let s = ok(&sensor_doc(
        "perspective",
        "<sampler type=\"independent\"><integer name=\"sample_count\" value=\"16\"/><integer name=\"seed\" value=\"7\"/></sampler>",
    ));
    assert_eq!(s.spp(), 16);
    assert_eq!(
        ok(&sensor_doc(
            "perspective",
            "<sampler type=\"independent\"/>"
        ))
        .spp(),
        4
    );
    fails(
        &sensor_doc("perspective", "<sampler type=\"stratified\"/>"),
        3,
        "<sampler type=\"stratified\">: not supported (supported: independent)",
    );
    fails(
        &sensor_doc("perspective", "<sampler type=\"independent\">\n<integer name=\"sample_count\" value=\"0\"/></sampler>"),
        4,
        "0 is out of range",
    );
    fails(
        &sensor_doc(
            "perspective",
            "<sampler type=\"independent\">\n<float name=\"sample_count\" value=\"4\"/></sampler>",
        ),
        4,
        "is an <integer>, not <float>",
    );
}

#[test]
fn the_path_integrator() {
    let path = |inner: &str| {
        ok_body(&format!("<integrator type=\"path\">{inner}</integrator>")).integrator()
    };
    let p = |max_depth, rr_depth| {
        Integrator::Path(PathSettings {
            max_depth,
            rr_depth,
        })
    };
    assert_eq!(path(""), p(MAX_PATH_DEPTH, 5));
    assert_eq!(
        path("<integer name=\"max_depth\" value=\"-1\"/>"),
        p(MAX_PATH_DEPTH, 5)
    );
    assert_eq!(
        path("<integer name=\"max_depth\" value=\"8\"/><integer name=\"rr_depth\" value=\"3\"/>"),
        p(8, 3)
    );
    assert_eq!(
        path("<boolean name=\"hide_emitters\" value=\"false\"/>"),
        p(MAX_PATH_DEPTH, 5)
    );
    let bad = |inner: &str, part: &str| {
        fails_body(
            &format!("<integrator type=\"path\">\n{inner}\n</integrator>"),
            4,
            part,
        );
    };
    bad(
        "<integer name=\"max_depth\" value=\"0\"/>",
        "must be -1 (unbounded) or 1 to 1024",
    );
    bad(
        "<integer name=\"max_depth\" value=\"-2\"/>",
        "must be -1 (unbounded) or 1 to 1024",
    );
    bad(
        "<integer name=\"max_depth\" value=\"2000\"/>",
        "must be -1 (unbounded) or 1 to 1024",
    );
    bad(
        "<integer name=\"rr_depth\" value=\"0\"/>",
        "0 is out of range",
    );
    bad(
        "<boolean name=\"hide_emitters\" value=\"true\"/>",
        "hide_emitters = true is not supported",
    );
    bad(
        "<integer name=\"samples_per_pass\" value=\"1\"/>",
        "has no parameter \"samples_per_pass\"",
    );
    fails_body(
        "<integrator type=\"volpath\"/>",
        3,
        "<integrator type=\"volpath\">: not supported (supported: path, direct)",
    );
    fails_body(
        "<integrator type=\"path\"/>\n<integrator type=\"path\"/>",
        4,
        "only one integrator",
    );
}

#[test]
fn the_direct_integrator() {
    let direct = |inner: &str| {
        ok_body(&format!("<integrator type=\"direct\">{inner}</integrator>")).integrator()
    };
    let d = |emitter_samples, bsdf_samples| {
        Integrator::Direct(DirectSettings {
            emitter_samples,
            bsdf_samples,
        })
    };
    assert_eq!(direct(""), d(1, 1));
    assert_eq!(
        direct("<integer name=\"emitter_samples\" value=\"2\"/><integer name=\"bsdf_samples\" value=\"0\"/>"),
        d(2, 0)
    );
    assert_eq!(
        direct("<integer name=\"shading_samples\" value=\"3\"/>"),
        d(3, 3)
    );
    fails_body(
        "<integrator type=\"direct\">\n<integer name=\"shading_samples\" value=\"3\"/><integer name=\"emitter_samples\" value=\"2\"/></integrator>",
        4,
        "give shading_samples or emitter_samples and bsdf_samples, not both",
    );
    // Scene::new's check, on the integrator's line.
    fails_body(
        "<integrator type=\"direct\"><integer name=\"emitter_samples\" value=\"0\"/><integer name=\"bsdf_samples\" value=\"0\"/></integrator>",
        3,
        "cannot both be 0",
    );
}

#[test]
fn one_sensor_is_required_and_one_is_the_most() {
    fails(
        "<scene version=\"3.0.0\">\n</scene>",
        1,
        "there is no <sensor>",
    );
    fails_body("<sensor type=\"perspective\"/>", 3, "only one sensor");
}

#[test]
fn the_cornell_box_file_is_the_builtin_cornell_box() {
    let Some(path) = luxel_testkit::shared_data("ref/cornell-box.xml") else {
        return;
    };
    let scene = read_xml_scene(&path, &SceneReadOptions::default()).unwrap();
    assert_eq!(scene, luxel_scene::builtin::cornell_box());
}

/// The world bounds of a shape as luxel places it: its triangles' corners, or the analytic
/// sphere's or disk's exact box.
fn world_bounds(s: &luxel_scene::Shape) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    let mut add = |p: [f32; 3], r: [f32; 3]| {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i] - r[i]);
            hi[i] = hi[i].max(p[i] + r[i]);
        }
    };
    match s.analytic().unwrap() {
        Some(luxel_scene::Analytic::Sphere { center, radius, .. }) => {
            add([center.x, center.y, center.z], [radius; 3]);
        }
        Some(luxel_scene::Analytic::Disk {
            center,
            normal,
            radius,
        }) => {
            let n = [normal.x, normal.y, normal.z];
            add(
                [center.x, center.y, center.z],
                n.map(|c| radius * (1.0 - c * c).max(0.0).sqrt()),
            );
        }
        None => {
            for t in s.triangles() {
                for p in t {
                    add([p.x, p.y, p.z], [0.0; 3]);
                }
            }
        }
    }
    (lo, hi)
}

fn close(a: &[f32], b: &[f32], tol: f32) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

/// Mitsuba 3.9.1's rays and bounds for the `ref_*.xml` files (written by
/// `data/xml/gen_mitsuba_rays.py`): luxel's camera and shapes, read from the same files,
/// agree within 1e-4. Mitsuba starts rays on the near plane, so luxel's origin is moved
/// along its ray by `near_clip / cos` (the direction's local `z`) before comparing.
#[test]
fn cameras_and_transforms_agree_with_mitsuba() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/xml");
    let text = std::fs::read_to_string(dir.join("mitsuba_rays.txt")).unwrap();
    let mut scene: Option<Scene> = None;
    let (mut w, mut h, mut near) = (0u32, 0u32, 0f32);
    let (mut rays, mut boxes) = (0, 0);
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let f: Vec<&str> = line.split_whitespace().collect();
        let nums =
            |from: usize| -> Vec<f32> { f[from..].iter().map(|v| v.parse().unwrap()).collect() };
        match f[0] {
            "scene" => {
                let s = read_xml_scene(&dir.join(f[1]), &SceneReadOptions::default())
                    .unwrap_or_else(|e| panic!("{e}"));
                let n = nums(2);
                (w, h, near) = (n[0] as u32, n[1] as u32, n[2]);
                assert_eq!((s.film().width, s.film().height), (w, h), "{}", f[1]);
                scene = Some(s);
            }
            "ray" => {
                let s = scene.as_ref().unwrap();
                let n = nums(1);
                let cam = s.camera();
                let (o, d) = cam.ray(
                    n[0] * w as f32,
                    n[1] * h as f32,
                    w,
                    h,
                    luxel_math::Point2::new(n[2], n[3]),
                );
                let to_world = match *cam {
                    luxel_scene::Camera::Perspective { to_world, .. }
                    | luxel_scene::Camera::ThinLens { to_world, .. } => to_world,
                };
                let forward = to_world
                    .transform_vector(luxel_math::Vector3::Z)
                    .normalize();
                let o = o + d * (near / d.dot(forward));
                assert!(
                    close(&[d.x, d.y, d.z], &n[7..10], 1e-4),
                    "{line}: direction {d:?}"
                );
                assert!(
                    close(&[o.x, o.y, o.z], &n[4..7], 1e-4),
                    "{line}: origin {o:?}"
                );
                rays += 1;
            }
            "bbox" => {
                let s = scene.as_ref().unwrap();
                let i: usize = f[1].trim_start_matches('s').parse().unwrap();
                let (lo, hi) = world_bounds(&s.shapes()[i]);
                let n = nums(2);
                assert!(
                    close(&lo, &n[0..3], 1e-4) && close(&hi, &n[3..6], 1e-4),
                    "{line}: luxel {lo:?} {hi:?}"
                );
                boxes += 1;
            }
            other => panic!("unknown record {other}"),
        }
    }
    assert!(rays >= 60 && boxes >= 7, "{rays} rays, {boxes} boxes");
}

// ---------------------------------------------------------------------------------------
// Property values.

#[test]
fn colours_from_rgb_spectrum_float_and_integer() {
    let refl = |prop: &str| match material_of(&format!(r#"<bsdf type="diffuse">{prop}</bsdf>"#)) {
        Material::Diffuse(d) => d.reflectance,
        m => panic!("{m:?}"),
    };
    assert_eq!(
        refl(r#"<rgb name="reflectance" value="0.1, 0.2, 0.3"/>"#),
        rgb(0.1, 0.2, 0.3)
    );
    assert_eq!(
        refl(r#"<rgb name="reflectance" value="0.1 0.2 0.3"/>"#),
        rgb(0.1, 0.2, 0.3)
    );
    assert_eq!(
        refl(r#"<rgb name="reflectance" value=" 0.1,0.2 ,  0.3 "/>"#),
        rgb(0.1, 0.2, 0.3)
    );
    assert_eq!(
        refl(r#"<rgb name="reflectance" value="0.4"/>"#),
        Rgb::splat(0.4)
    );
    assert_eq!(
        refl(r#"<spectrum name="reflectance" value="0.25"/>"#),
        Rgb::splat(0.25)
    );
    assert_eq!(
        refl(r#"<float name="reflectance" value="0.3"/>"#),
        Rgb::splat(0.3)
    );
    assert_eq!(
        refl(r#"<integer name="reflectance" value="1"/>"#),
        Rgb::WHITE
    );
    assert_eq!(refl(""), Rgb::splat(0.5));
    let bad = |prop: &str, part: &str| {
        fails_body(
            &format!("<shape type=\"rectangle\"><bsdf type=\"diffuse\">\n{prop}</bsdf></shape>"),
            4,
            part,
        );
    };
    bad(
        r#"<rgb name="reflectance" value="0.1 0.2"/>"#,
        "an RGB value is one number or three, not 2",
    );
    bad(
        r#"<rgb name="reflectance" value="a b c"/>"#,
        r#"<rgb name="reflectance">: "a" is not a number"#,
    );
    bad(
        r#"<rgb name="reflectance" value="nan 0 0"/>"#,
        r#""nan" is not a finite number"#,
    );
    bad(r#"<rgb name="reflectance" value=""/>"#, "no numbers");
    bad(
        r#"<spectrum name="reflectance" value="400:0.1, 500:0.2"/>"#,
        "only a single uniform value is supported",
    );
    bad(
        r#"<spectrum name="reflectance" value="0.1 0.2"/>"#,
        "only a single uniform value is supported",
    );
    bad(
        r#"<spectrum name="reflectance" filename="x.spd"/>"#,
        r#"unexpected attribute "filename""#,
    );
    bad(
        r#"<string name="reflectance" value="red"/>"#,
        "is an <rgb>, <spectrum> or <float>, not <string>",
    );
    bad(
        r#"<rgb name="reflectance"/>"#,
        "the value attribute is missing",
    );
    bad(
        r#"<rgb value="1"/>"#,
        "<rgb>: the name attribute is missing",
    );
    // Scene::new refuses a negative reflectance, on the BSDF's line.
    fails_body(
        "<shape type=\"rectangle\">\n<bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"-1\"/></bsdf></shape>",
        4,
        r#"<bsdf type="diffuse">: material 0: diffuse reflectance (-1, -1, -1) must be finite and non-negative"#,
    );
}

#[test]
fn numbers_integers_and_booleans_are_well_formed() {
    let fov = |v: &str| {
        parse(&sensor_doc(
            "perspective",
            &format!(r#"<float name="fov" value="{v}"/>"#),
        ))
    };
    for (v, want) in [
        (" 30.5 ", 30.5),
        ("+10", 10.0),
        (".5e2", 50.0),
        ("10.", 10.0),
        ("1e1", 10.0),
    ] {
        assert_eq!(
            *fov(v).unwrap().camera(),
            perspective(want, FovAxis::X),
            "{v}"
        );
    }
    for v in ["nan", "NaN", "inf", "-infinity", "1e39"] {
        let e = fov(v).unwrap_err().to_string();
        assert!(
            e.starts_with("scene.xml:3: <float name=\"fov\">: ")
                && e.contains("is not a finite number"),
            "{e}"
        );
    }
    for v in ["0x10", "10f", "", "1,5", "1 2", "--1"] {
        let e = fov(v).unwrap_err().to_string();
        assert!(
            e.starts_with("scene.xml:3: <float name=\"fov\">: ") && e.contains("is not a number"),
            "{v}: {e}"
        );
    }
    let spp = |v: &str| {
        parse(&sensor_doc(
            "perspective",
            &format!(
                r#"<sampler type="independent"><integer name="sample_count" value="{v}"/></sampler>"#
            ),
        ))
    };
    assert_eq!(spp(" 8 ").unwrap().spp(), 8);
    for v in ["4.0", "+4", "0x10", "4e2", "", "-"] {
        let e = spp(v).unwrap_err().to_string();
        assert!(e.contains("is not a whole number"), "{v}: {e}");
    }
    let e = spp("99999999999999999999").unwrap_err().to_string();
    assert!(e.contains("is out of range"), "{e}");
    let flip = |v: &str| {
        parse(&doc(&format!(
            r#"<shape type="rectangle"><boolean name="flip_normals" value="{v}"/></shape>"#
        )))
    };
    for (v, want) in [("true", true), ("TRUE", true), ("False", false)] {
        assert_eq!(flip(v).unwrap().shapes()[0].flip_normals, want);
    }
    for v in ["1", "yes", ""] {
        assert!(
            flip(v)
                .unwrap_err()
                .to_string()
                .contains("is not true or false"),
            "{v}"
        );
    }
}

#[test]
fn parameters_must_be_known_used_once_and_of_the_right_type() {
    fails(
        &sensor_doc("perspective", r#"<float name="foo" value="1"/>"#),
        3,
        r#"<float name="foo">: <sensor type="perspective"> has no parameter "foo""#,
    );
    fails(
        &sensor_doc(
            "perspective",
            "<float name=\"fov\" value=\"30\"/>\n<float name=\"fov\" value=\"40\"/>",
        ),
        4,
        r#"parameter "fov" is given twice (first on line 3)"#,
    );
    fails(
        &sensor_doc("perspective", r#"<string name="fov" value="30"/>"#),
        3,
        r#"fov of <sensor type="perspective"> is a <float>, not <string>"#,
    );
    fails_body(
        "<shape type=\"rectangle\">\n<float name=\"flip_normals\" value=\"1\"/></shape>",
        4,
        "is a <boolean>, not <float>",
    );
    fails_body(
        "<shape type=\"sphere\">\n<vector name=\"radius\" value=\"1\"/></shape>",
        4,
        "is a <float>, not <vector>",
    );
    // An integer where a float goes is fine.
    let s = ok_body(r#"<shape type="sphere"><integer name="radius" value="2"/></shape>"#);
    assert!(
        matches!(s.shapes()[0].analytic(), Ok(Some(luxel_scene::Analytic::Sphere { radius, .. })) if (radius - 2.0).abs() < 1e-6)
    );
    fails_body(
        "<shape type=\"rectangle\" foo=\"1\"/>",
        3,
        r#"<shape>: unexpected attribute "foo" (allowed: type, id, name)"#,
    );
    fails_body(
        "<shape type=\"rectangle\">\n<float name=\"x\" value=\"1\" unit=\"m\"/></shape>",
        4,
        r#"unexpected attribute "unit""#,
    );
    fails_body(
        "<shape>\n</shape>",
        3,
        "<shape>: the type attribute is missing",
    );
    fails_body("<shape type=\"rectangle\">\n<float name=\"x\" value=\"1\"><float name=\"y\" value=\"2\"/></float></shape>", 4, "cannot hold <float>");
}

// ---------------------------------------------------------------------------------------
// Transforms.

#[test]
fn transform_operations() {
    // translate: x, y, z (missing ones 0) or value (one or three numbers).
    assert_maps(
        &to_world_of(r#"<translate x="1" z="3"/>"#),
        [0.0; 3],
        [1.0, 0.0, 3.0],
    );
    assert_maps(
        &to_world_of(r#"<translate value="1, 2, 3"/>"#),
        [0.0; 3],
        [1.0, 2.0, 3.0],
    );
    assert_maps(
        &to_world_of(r#"<translate value="2"/>"#),
        [0.0; 3],
        [2.0, 2.0, 2.0],
    );
    // scale: missing components 1.
    assert_maps(&to_world_of(r#"<scale x="2"/>"#), [1.0; 3], [2.0, 1.0, 1.0]);
    assert_maps(&to_world_of(r#"<scale value="3"/>"#), [1.0; 3], [3.0; 3]);
    assert_maps(
        &to_world_of(r#"<scale value="1 2 3"/>"#),
        [1.0; 3],
        [1.0, 2.0, 3.0],
    );
    // rotate: right-handed, degrees, the axis by attributes or value.
    assert_maps(
        &to_world_of(r#"<rotate z="1" angle="90"/>"#),
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    );
    assert_maps(
        &to_world_of(r#"<rotate value="1 0 0" angle="90"/>"#),
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    );
    assert_maps(
        &to_world_of(r#"<rotate y="1" angle="90"/>"#),
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
    );
    // As in Mitsuba, a longer axis scales too (|a|² along a, |a| across).
    assert_maps(
        &to_world_of(r#"<rotate z="2" angle="90"/>"#),
        [1.0, 0.0, 1.0],
        [0.0, 2.0, 4.0],
    );
    // matrix: 16 numbers or 9, row by row.
    assert_maps(
        &to_world_of(r#"<matrix value="1 0 0 5  0 2 0 6  0 0 3 7  0 0 0 1"/>"#),
        [1.0; 3],
        [6.0, 8.0, 10.0],
    );
    assert_maps(
        &to_world_of(r#"<matrix value="0 -1 0  1 0 0  0 0 1"/>"#),
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    );
    // lookat: +z toward the target, +y up, +x left (Mitsuba's).
    let t = to_world_of(r#"<lookat origin="1, 2, 3" target="1, 2, 10" up="0, 1, 0"/>"#);
    assert_maps(&t, [0.0, 0.0, 1.0], [1.0, 2.0, 4.0]);
    assert_maps(&t, [1.0, 0.0, 0.0], [2.0, 2.0, 3.0]);
    assert_maps(&t, [0.0, 1.0, 0.0], [1.0, 3.0, 3.0]);
    // Operations compose in order: translate, then scale.
    assert_maps(
        &to_world_of(r#"<translate x="1"/><scale value="2"/>"#),
        [0.0; 3],
        [2.0, 0.0, 0.0],
    );
    assert_maps(
        &to_world_of(r#"<scale value="2"/><translate x="1"/>"#),
        [0.0; 3],
        [1.0, 0.0, 0.0],
    );
    assert_maps(
        &to_world_of(r#"<rotate z="1" angle="90"/><translate x="1"/><rotate z="1" angle="90"/>"#),
        [1.0, 0.0, 0.0],
        [-1.0, 1.0, 0.0],
    );
    assert_eq!(to_world_of(""), Transform::IDENTITY);
}

#[test]
fn transform_errors_name_the_operation() {
    let bad = |ops: &str, part: &str| {
        fails_body(
            &format!(
                "<shape type=\"cube\"><transform name=\"to_world\">\n{ops}\n</transform></shape>"
            ),
            4,
            part,
        );
    };
    bad(
        r#"<translate x="1" value="1 2 3"/>"#,
        r#"<transform name="to_world">: <translate>: give value or x, y, z, not both"#,
    );
    bad(
        r#"<translate value="1 2"/>"#,
        "value is one number or three, not 2",
    );
    bad(
        r#"<translate w="1"/>"#,
        r#"<translate>: unexpected attribute "w""#,
    );
    bad(r#"<translate x="a"/>"#, r#""a" is not a number"#);
    bad(
        r#"<rotate x="1"/>"#,
        "the angle attribute (degrees) is missing",
    );
    bad(
        r#"<rotate angle="30"/>"#,
        "the rotation axis cannot be zero",
    );
    bad(
        r#"<rotate value="1 0" angle="30"/>"#,
        "the axis (value) is three numbers, not 2",
    );
    bad(
        r#"<matrix value="1 0 0 1 0 1 0 2 0 0 1 3"/>"#,
        "a matrix has 16 or 9 numbers (row by row), not 12",
    );
    bad(
        r#"<matrix value="0 0 0 0 0 0 0 0 0"/>"#,
        "the matrix is singular",
    );
    bad(r#"<matrix/>"#, "the value attribute is missing");
    // A singular or infinite product is the transform's fault, on its line.
    for ops in [
        r#"<scale x="0"/>"#,
        r#"<scale value="1e30"/><scale value="1e30"/>"#,
    ] {
        fails_body(
            &format!(
                "<shape type=\"cube\">\n<transform name=\"to_world\">{ops}</transform></shape>"
            ),
            4,
            "the transform is singular (a scale by 0?) or not finite",
        );
    }
    bad(
        r#"<lookat origin="0 0 0" target="0 0 0"/>"#,
        "origin and target are the same point",
    );
    bad(
        r#"<lookat origin="0 0 0" target="0 1 0" up="0 1 0"/>"#,
        "up is zero or parallel to the viewing direction",
    );
    bad(r#"<lookat origin="0 0 0"/>"#, "needs origin and target");
    bad(
        r#"<lookat origin="0 0" target="0 0 1"/>"#,
        "origin: \"0 0\" is not three numbers",
    );
    bad(
        r#"<skew value="1"/>"#,
        "<skew>: not a transform operation (translate, rotate, scale, matrix, lookat)",
    );
    bad(
        r#"<translate x="1"><scale x="2"/></translate>"#,
        "<translate> cannot hold <scale>",
    );
}

#[test]
fn lookat_without_up_picks_mitsubas_up() {
    // Mitsuba 3.9.1's to_world for these (its first basis vector around the direction).
    for (target, cols) in [
        (
            "0, 0, 1",
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        ),
        (
            "0, 1, 0",
            [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        ),
        (
            "0, -1, 0",
            [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
        ),
        (
            "1, 2, 3",
            [
                [0.079_286_5, -0.841_427, 0.534_522],
                [0.960_357, -0.079_286_5, -0.267_261],
                [0.267_261, 0.534_522, 0.801_784],
            ],
        ),
    ] {
        let t = to_world_of(&format!(r#"<lookat origin="0, 0, 0" target="{target}"/>"#));
        for (i, col) in cols.iter().enumerate() {
            let mut e = [0.0; 3];
            e[i] = 1.0;
            assert_maps(&t, e, *col);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Shapes.

#[test]
fn shapes_and_their_defaults() {
    let s = ok_body(
        r#"<shape type="rectangle"/>
<shape type="cube"><boolean name="flip_normals" value="true"/></shape>
<shape type="disk"><transform name="to_world"><scale value="2"/></transform></shape>
<shape type="sphere"><point name="center" value="1, 2, 3"/><float name="radius" value="0.5"/>
  <transform name="to_world"><translate x="1"/></transform></shape>
<shape type="sphere"/>
<shape type="rectangle"><emitter type="area"/></shape>
<shape type="cube"><emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
<shape type="cube"><emitter type="area"><float name="radiance" value="4"/></emitter></shape>"#,
    );
    let shapes = s.shapes();
    let kinds: Vec<_> = shapes.iter().map(|s| s.geometry.clone()).collect();
    assert_eq!(
        kinds,
        [
            Geometry::Rectangle,
            Geometry::Cube,
            Geometry::Disk,
            Geometry::Sphere,
            Geometry::Sphere,
            Geometry::Rectangle,
            Geometry::Cube,
            Geometry::Cube
        ]
    );
    assert!(!shapes[0].flip_normals && shapes[1].flip_normals);
    assert!(shapes.iter().all(|s| !s.two_sided));
    // Mitsuba's default BSDF: diffuse 0.5; black for a shape that emits.
    let grey = Material::Diffuse(Diffuse {
        reflectance: Rgb::splat(0.5),
    });
    let black = Material::Diffuse(Diffuse {
        reflectance: Rgb::BLACK,
    });
    assert_eq!(s.materials(), [grey, black]);
    let mats: Vec<usize> = shapes.iter().map(|s| s.material).collect();
    assert_eq!(mats, [0, 0, 0, 0, 0, 1, 1, 1]);
    let em: Vec<_> = shapes.iter().map(|s| s.emission).collect();
    assert_eq!(
        em,
        [
            None,
            None,
            None,
            None,
            None,
            Some(Rgb::WHITE),
            Some(rgb(1.0, 2.0, 3.0)),
            Some(Rgb::splat(4.0))
        ]
    );
    // The sphere is to_world · translate(center) · scale(radius) of the unit sphere.
    let Ok(Some(luxel_scene::Analytic::Sphere { center, radius, .. })) = shapes[3].analytic()
    else {
        panic!()
    };
    assert!((center - Point3::new(2.0, 2.0, 3.0)).length() < 1e-6 && (radius - 0.5).abs() < 1e-6);
    let Ok(Some(luxel_scene::Analytic::Sphere { center, radius, .. })) = shapes[4].analytic()
    else {
        panic!()
    };
    assert!(center == Point3::ORIGIN && radius == 1.0);
    let Ok(Some(luxel_scene::Analytic::Disk { radius, .. })) = shapes[2].analytic() else {
        panic!()
    };
    assert!((radius - 2.0).abs() < 1e-6);
}

#[test]
fn shape_errors() {
    fails_body(
        "<shape type=\"cylinder\"/>",
        3,
        "<shape type=\"cylinder\">: not supported (supported: rectangle, cube, sphere, disk, obj, ply)",
    );
    fails_body(
        "<shape type=\"cube\">\n<bsdf type=\"diffuse\"/><bsdf type=\"diffuse\"/></shape>",
        3,
        "only one <bsdf> or <ref> per shape",
    );
    fails_body(
        "<bsdf type=\"diffuse\" id=\"a\"/>\n<shape type=\"cube\"><bsdf type=\"diffuse\"/><ref id=\"a\"/></shape>",
        4,
        "only one <bsdf> or <ref> per shape",
    );
    fails_body(
        "<shape type=\"cube\"><emitter type=\"area\"/>\n<emitter type=\"area\"/></shape>",
        4,
        "only one <emitter> is allowed here",
    );
    fails_body(
        "<shape type=\"cube\">\n<emitter type=\"point\"/></shape>",
        4,
        "<emitter type=\"point\">: not supported inside a shape (only area)",
    );
    fails_body(
        "<shape type=\"cube\"><emitter type=\"area\">\n<rgb name=\"intensity\" value=\"1\"/></emitter></shape>",
        4,
        "<emitter type=\"area\"> has no parameter \"intensity\"",
    );
    fails_body(
        "<shape type=\"cube\">\n<sensor type=\"perspective\"/></shape>",
        4,
        "<sensor type=\"perspective\">: not allowed inside <shape type=\"cube\">",
    );
    for r in ["0", "-1"] {
        fails_body(
            &format!("<shape type=\"sphere\">\n<float name=\"radius\" value=\"{r}\"/></shape>"),
            4,
            "must be > 0",
        );
    }
    // Scene::new's checks, on the shape's line.
    fails_body(
        "<shape type=\"sphere\"><transform name=\"to_world\"><scale x=\"2\"/></transform></shape>",
        3,
        "an ellipsoid is not a sphere",
    );
    fails_body(
        "<shape type=\"disk\"><transform name=\"to_world\"><scale x=\"2\"/></transform></shape>",
        3,
        "an ellipse is not supported",
    );
    fails_body(
        "<shape type=\"cube\"><emitter type=\"area\"><rgb name=\"radiance\" value=\"-1\"/></emitter></shape>",
        3,
        "emitted radiance must be finite and non-negative",
    );
    fails_body(
        "<shape type=\"obj\"/>",
        3,
        "<shape type=\"obj\">: filename is required",
    );
    fails_body(
        "<shape type=\"rectangle\">\n<string name=\"filename\" value=\"x.obj\"/></shape>",
        4,
        "has no parameter \"filename\"",
    );
}

// ---------------------------------------------------------------------------------------
// BSDFs.

#[test]
fn dielectrics_and_named_indices_of_refraction() {
    let diel = |inner: &str| material_of(&format!(r#"<bsdf type="dielectric">{inner}</bsdf>"#));
    let d = |int_ior: f32, ext_ior: f32| {
        Material::Dielectric(Dielectric {
            int_ior,
            ext_ior,
            fresnel: FresnelModel::Exact,
        })
    };
    assert_eq!(diel(""), d(1.5046, 1.000_277));
    assert_eq!(
        diel(r#"<float name="int_ior" value="1.7"/><float name="ext_ior" value="1.1"/>"#),
        d(1.7, 1.1)
    );
    assert_eq!(
        diel(r#"<integer name="int_ior" value="2"/>"#),
        d(2.0, 1.000_277)
    );
    // Mitsuba's names (ior.h), any case.
    for (name, v) in [
        ("water", 1.333),
        ("Diamond", 2.419),
        ("acrylic glass", 1.49),
        ("fused quartz", 1.458),
        ("BK7", 1.5046),
        ("vacuum", 1.0),
        ("polypropylene", 1.49),
        ("pet", 1.575),
        ("carbon dioxide", 1.000_45),
    ] {
        assert_eq!(
            diel(&format!(
                r#"<string name="int_ior" value="{name}"/><string name="ext_ior" value="air"/>"#
            )),
            d(v, 1.000_277),
            "{name}"
        );
    }
    assert_eq!(
        diel(
            r#"<rgb name="specular_reflectance" value="1"/><float name="specular_transmittance" value="1"/>"#
        ),
        d(1.5046, 1.000_277)
    );
    let bad = |inner: &str, part: &str| {
        fails_body(
            &format!("<shape type=\"cube\"><bsdf type=\"dielectric\">\n{inner}</bsdf></shape>"),
            4,
            part,
        );
    };
    bad(
        r#"<string name="int_ior" value="glass"/>"#,
        r#"no index of refraction is named "glass" (known: vacuum, helium"#,
    );
    bad(
        r#"<rgb name="specular_reflectance" value="0.5"/>"#,
        "specular_reflectance other than 1 is not supported",
    );
    bad(
        r#"<float name="specular_transmittance" value="0.9"/>"#,
        "specular_transmittance other than 1 is not supported",
    );
    bad(
        r#"<rgb name="int_ior" value="1.5"/>"#,
        "is a <float> or <string>, not <rgb>",
    );
    // Scene::new refuses a negative index, on the BSDF's line.
    fails_body(
        "<shape type=\"cube\">\n<bsdf type=\"dielectric\"><float name=\"int_ior\" value=\"-1\"/></bsdf></shape>",
        4,
        "int_ior -1 must be finite and > 0",
    );
}

#[test]
fn conductors_and_the_default_mirror() {
    let cond = |inner: &str| material_of(&format!(r#"<bsdf type="conductor">{inner}</bsdf>"#));
    assert_eq!(
        cond(""),
        Material::Mirror(Mirror {
            reflectance: Rgb::WHITE
        })
    );
    assert_eq!(
        cond(
            r#"<string name="material" value="none"/><rgb name="specular_reflectance" value="0.8"/>"#
        ),
        Material::Mirror(Mirror {
            reflectance: Rgb::splat(0.8)
        })
    );
    // Gold as Mitsuba 3.9.1's scalar_rgb variant has it.
    let Material::Conductor(au) = cond(r#"<string name="material" value="Au"/>"#) else {
        panic!()
    };
    let (eta, k) = luxel_scene::metal("Au").unwrap();
    assert_eq!(
        au,
        Conductor {
            eta,
            k,
            specular_reflectance: Rgb::WHITE,
            fresnel: FresnelModel::Exact
        }
    );
    for (a, b) in [
        (eta, rgb(0.143_036, 0.375_307, 1.442_05)),
        (k, rgb(3.983, 2.385_56, 1.603_36)),
    ] {
        assert!(
            (a.r - b.r).abs() < 1e-4 && (a.g - b.g).abs() < 1e-4 && (a.b - b.b).abs() < 1e-4,
            "{a:?}"
        );
    }
    assert_eq!(
        cond(
            r#"<rgb name="eta" value="0.2, 0.3, 0.4"/><rgb name="k" value="3"/><float name="specular_reflectance" value="0.9"/>"#
        ),
        Material::Conductor(Conductor {
            eta: rgb(0.2, 0.3, 0.4),
            k: Rgb::splat(3.0),
            specular_reflectance: Rgb::splat(0.9),
            fresnel: FresnelModel::Exact
        })
    );
    assert_eq!(
        cond(r#"<rgb name="k" value="1, 2, 3"/>"#),
        Material::Conductor(Conductor {
            eta: Rgb::BLACK,
            k: rgb(1.0, 2.0, 3.0),
            ..Conductor::default()
        })
    );
    let bad = |inner: &str, line: usize, part: &str| {
        fails_body(
            &format!("<shape type=\"cube\"><bsdf type=\"conductor\">\n{inner}</bsdf></shape>"),
            line,
            part,
        );
    };
    bad(
        r#"<string name="material" value="Au"/><rgb name="eta" value="1"/>"#,
        4,
        "give material or eta and k, not both",
    );
    bad(
        r#"<string name="material" value="Unobtainium"/>"#,
        4,
        r#"no conductor is named "Unobtainium" (known: none, Ag, Al"#,
    );
    bad(
        r#"<string name="material" value="au"/>"#,
        4,
        r#"no conductor is named "au""#,
    );
    bad(
        r#"<float name="alpha" value="0.1"/>"#,
        4,
        "<bsdf type=\"conductor\"> has no parameter \"alpha\"",
    );
}

#[test]
fn rough_conductors() {
    let rough =
        |inner: &str| material_of(&format!(r#"<bsdf type="roughconductor">{inner}</bsdf>"#));
    let rc = |distribution, alpha_u, alpha_v, eta, k| {
        Material::RoughConductor(RoughConductor {
            microfacet: Microfacet {
                distribution,
                alpha_u,
                alpha_v,
            },
            eta,
            k,
            specular_reflectance: Rgb::WHITE,
            fresnel: FresnelModel::Exact,
        })
    };
    // Mitsuba's defaults: Beckmann, alpha 0.1, material none (eta 0, k 1).
    assert_eq!(
        rough(""),
        rc(Distribution::Beckmann, 0.1, 0.1, Rgb::BLACK, Rgb::WHITE)
    );
    assert_eq!(
        rough(r#"<string name="distribution" value="ggx"/><float name="alpha" value="0.3"/>"#),
        rc(Distribution::Ggx, 0.3, 0.3, Rgb::BLACK, Rgb::WHITE)
    );
    assert_eq!(
        rough(
            r#"<float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.4"/><boolean name="sample_visible" value="true"/>"#
        ),
        rc(Distribution::Beckmann, 0.1, 0.4, Rgb::BLACK, Rgb::WHITE)
    );
    let (eta, k) = luxel_scene::metal("Cu").unwrap();
    assert_eq!(
        rough(r#"<string name="material" value="Cu"/>"#),
        rc(Distribution::Beckmann, 0.1, 0.1, eta, k)
    );
    let Material::RoughConductor(r) = rough(r#"<rgb name="specular_reflectance" value="0.5"/>"#)
    else {
        panic!()
    };
    assert_eq!(r.specular_reflectance, Rgb::splat(0.5));
    let bad = |inner: &str, part: &str| {
        fails_body(
            &format!("<shape type=\"cube\">\n<bsdf type=\"roughconductor\">{inner}</bsdf></shape>"),
            4,
            part,
        );
    };
    bad(
        r#"<float name="alpha_u" value="0.2"/>"#,
        "give both alpha_u and alpha_v",
    );
    bad(
        r#"<float name="alpha" value="0.2"/><float name="alpha_u" value="0.2"/><float name="alpha_v" value="0.2"/>"#,
        "give alpha or alpha_u and alpha_v, not both",
    );
    bad(
        r#"<boolean name="sample_visible" value="false"/>"#,
        "sample_visible = false is not supported (only true)",
    );
    bad(
        r#"<string name="distribution" value="phong"/>"#,
        r#"distribution "phong" is not beckmann or ggx"#,
    );
    bad(
        r#"<float name="alpha" value="0"/>"#,
        "alpha_u 0 must be finite and in (0, 10]",
    );
}

#[test]
fn rough_dielectrics_and_plastic() {
    let m =
        |kind: &str, inner: &str| material_of(&format!(r#"<bsdf type="{kind}">{inner}</bsdf>"#));
    assert_eq!(
        m("roughdielectric", ""),
        Material::RoughDielectric(RoughDielectric {
            microfacet: Microfacet {
                distribution: Distribution::Beckmann,
                alpha_u: 0.1,
                alpha_v: 0.1
            },
            int_ior: 1.5046,
            ext_ior: 1.000_277
        })
    );
    assert_eq!(
        m(
            "roughdielectric",
            r#"<string name="distribution" value="GGX"/><float name="alpha_u" value="0.05"/><float name="alpha_v" value="0.2"/>
               <string name="int_ior" value="water"/><float name="ext_ior" value="1.2"/>"#
        ),
        Material::RoughDielectric(RoughDielectric {
            microfacet: Microfacet {
                distribution: Distribution::Ggx,
                alpha_u: 0.05,
                alpha_v: 0.2
            },
            int_ior: 1.333,
            ext_ior: 1.2
        })
    );
    fails_body(
        "<shape type=\"cube\">\n<bsdf type=\"roughdielectric\"><rgb name=\"specular_transmittance\" value=\"0.5\"/></bsdf></shape>",
        4,
        "specular_transmittance other than 1 is not supported",
    );
    assert_eq!(
        m("plastic", ""),
        Material::Plastic(Plastic {
            diffuse_reflectance: Rgb::splat(0.5),
            specular_reflectance: Rgb::WHITE,
            int_ior: 1.49,
            ext_ior: 1.000_277,
            nonlinear: false
        })
    );
    assert_eq!(
        m(
            "plastic",
            r#"<rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/><float name="specular_reflectance" value="0.7"/>
               <float name="int_ior" value="1.6"/><string name="ext_ior" value="water"/><boolean name="nonlinear" value="true"/>"#
        ),
        Material::Plastic(Plastic {
            diffuse_reflectance: rgb(0.1, 0.2, 0.3),
            specular_reflectance: Rgb::splat(0.7),
            int_ior: 1.6,
            ext_ior: 1.333,
            nonlinear: true
        })
    );
    fails_body(
        "<shape type=\"cube\"><bsdf type=\"plastic\">\n<float name=\"alpha\" value=\"0.1\"/></bsdf></shape>",
        4,
        "<bsdf type=\"plastic\"> has no parameter \"alpha\"",
    );
    fails_body(
        "<shape type=\"cube\">\n<bsdf type=\"roughplastic\"/></shape>",
        4,
        "<bsdf type=\"roughplastic\">: not supported (supported: diffuse, dielectric, conductor, roughconductor, roughdielectric, plastic, twosided)",
    );
}

#[test]
fn twosided_makes_its_shapes_two_sided_with_the_inner_material() {
    let s = ok_body(
        r#"<bsdf type="twosided" id="t"><bsdf type="diffuse"><rgb name="reflectance" value="0.2"/></bsdf></bsdf>
<bsdf type="diffuse" id="d"/>
<bsdf type="twosided" id="t2"><ref id="d"/></bsdf>
<shape type="rectangle"><ref id="t"/></shape>
<shape type="rectangle"><ref id="d"/></shape>
<shape type="rectangle"><ref id="t2"/></shape>
<shape type="rectangle"><bsdf type="twosided"><bsdf type="conductor"/><bsdf type="conductor"/></bsdf></shape>"#,
    );
    // The material list holds the inner models only, in document order.
    assert_eq!(
        s.materials(),
        [
            Material::Diffuse(Diffuse {
                reflectance: Rgb::splat(0.2)
            }),
            Material::Diffuse(Diffuse {
                reflectance: Rgb::splat(0.5)
            }),
            Material::Mirror(Mirror {
                reflectance: Rgb::WHITE
            }),
            Material::Mirror(Mirror {
                reflectance: Rgb::WHITE
            }),
        ]
    );
    let got: Vec<(usize, bool)> = s
        .shapes()
        .iter()
        .map(|s| (s.material, s.two_sided))
        .collect();
    assert_eq!(got, [(0, true), (1, false), (1, true), (2, true)]);
    let bad = |body: &str, line: usize, part: &str| fails_body(body, line, part);
    bad("<shape type=\"cube\">\n<bsdf type=\"twosided\"><bsdf type=\"diffuse\"/><bsdf type=\"conductor\"/></bsdf></shape>", 4, "two different inner BSDFs are not supported");
    bad(
        "<shape type=\"cube\">\n<bsdf type=\"twosided\"/></shape>",
        4,
        "needs one nested <bsdf> or <ref> (or two that are the same), not 0",
    );
    bad(
        "<shape type=\"cube\">\n<bsdf type=\"twosided\"><bsdf type=\"twosided\"><bsdf type=\"diffuse\"/></bsdf></bsdf></shape>",
        4,
        "a twosided BSDF inside a twosided BSDF is not supported",
    );
    bad(
        "<bsdf type=\"twosided\" id=\"loop\">\n<ref id=\"loop\"/></bsdf>",
        3,
        "<bsdf type=\"twosided\">: refers to itself",
    );
    bad(
        "<shape type=\"cube\"><bsdf type=\"twosided\">\n<float name=\"x\" value=\"1\"/><bsdf type=\"diffuse\"/></bsdf></shape>",
        4,
        "<bsdf type=\"twosided\"> has no parameter \"x\"",
    );
}

// ---------------------------------------------------------------------------------------
// Ids and references.

#[test]
fn ids_and_references() {
    // A reference may come before its BSDF, and may name a BSDF nested in another shape.
    let s = ok_body(
        r#"<shape type="rectangle"><ref id="late"/></shape>
<bsdf type="diffuse" id="late"><float name="reflectance" value="0.1"/></bsdf>
<shape type="cube" id="box"><bsdf type="dielectric" id="glass"/></shape>
<shape type="cube"><ref name="bsdf" id="glass"/></shape>
<emitter type="point" id="lamp"/>"#,
    );
    assert_eq!(s.shapes()[0].material, 0);
    assert_eq!(s.shapes()[1].material, s.shapes()[2].material);
    assert_eq!(s.materials().len(), 2);
    fails_body(
        "<shape type=\"cube\">\n<ref id=\"nope\"/></shape>",
        4,
        r#"<ref id="nope">: no element has id "nope""#,
    );
    fails_body(
        "<bsdf type=\"diffuse\" id=\"w\"/>\n<bsdf type=\"diffuse\" id=\"w\"/>",
        4,
        r#"duplicate id "w" (first on line 3)"#,
    );
    fails_body(
        "<bsdf type=\"diffuse\" id=\"w\"/>\n<shape type=\"cube\" id=\"w\"/>",
        4,
        r#"duplicate id "w" (first on line 3)"#,
    );
    fails_body(
        "<shape type=\"cube\" id=\"s\"/>\n<shape type=\"cube\"><ref id=\"s\"/></shape>",
        4,
        r#"<ref id="s">: refers to <shape type="cube"> on line 3, which is not a <bsdf>"#,
    );
    fails_body(
        "<bsdf type=\"diffuse\" id=\"w\"/>\n<ref id=\"w\"/>",
        4,
        "not allowed inside <scene>",
    );
    fails(
        &sensor_doc("perspective", "<ref id=\"w\"/>"),
        3,
        r#"<ref id="w">: not allowed inside <sensor type="perspective">"#,
    );
    fails_body("<bsdf type=\"diffuse\" id=\"\"/>", 3, "the id is empty");
    fails_body(
        "<shape type=\"cube\"><ref/></shape>",
        3,
        "<ref>: the id attribute is missing",
    );
}

// ---------------------------------------------------------------------------------------
// Emitters.

#[test]
fn point_directional_and_constant_emitters() {
    let lights = |body: &str| ok_body(body).lights().to_vec();
    assert_eq!(
        lights(r#"<emitter type="point"/>"#),
        [Light::Point {
            position: Point3::ORIGIN,
            intensity: Rgb::WHITE
        }]
    );
    assert_eq!(
        lights(
            r#"<emitter type="point"><point name="position" value="1, 2, 3"/><rgb name="intensity" value="2"/></emitter>"#
        ),
        [Light::Point {
            position: Point3::new(1.0, 2.0, 3.0),
            intensity: Rgb::splat(2.0)
        }]
    );
    assert_eq!(
        lights(
            r#"<emitter type="point"><transform name="to_world"><translate x="1"/></transform></emitter>"#
        ),
        [Light::Point {
            position: Point3::new(1.0, 0.0, 0.0),
            intensity: Rgb::WHITE
        }]
    );
    assert_eq!(
        lights(r#"<emitter type="directional"/>"#),
        [Light::Directional {
            direction: Vector3::Z,
            irradiance: Rgb::WHITE
        }]
    );
    assert_eq!(
        lights(
            r#"<emitter type="directional"><vector name="direction" value="0, -1, 0"/><rgb name="irradiance" value="3"/></emitter>"#
        ),
        [Light::Directional {
            direction: Vector3::new(0.0, -1.0, 0.0),
            irradiance: Rgb::splat(3.0)
        }]
    );
    // The light travels along to_world's +z (Mitsuba 3.9.1's sample_direction for
    // `rotate x 90` points toward +y, at a light travelling toward -y); -90° gives +y.
    let l = lights(
        r#"<emitter type="directional"><transform name="to_world"><rotate x="1" angle="-90"/></transform></emitter>"#,
    );
    let Light::Directional { direction, .. } = l[0] else {
        panic!()
    };
    assert!(
        (direction - Vector3::new(0.0, 1.0, 0.0)).length() < 1e-6,
        "{direction:?}"
    );
    let s = ok_body(r#"<emitter type="constant"/>"#);
    assert_eq!(s.environment(), Some(Rgb::WHITE));
    let s = ok_body(
        r#"<emitter type="constant"><rgb name="radiance" value="0.5, 0.6, 0.7"/></emitter>"#,
    );
    assert_eq!(s.environment(), Some(rgb(0.5, 0.6, 0.7)));
    fails_body(
        "<emitter type=\"point\">\n<point name=\"position\" value=\"1\"/><transform name=\"to_world\"/></emitter>",
        3,
        "give position or to_world, not both",
    );
    fails_body(
        "<emitter type=\"directional\"><vector name=\"direction\" value=\"1\"/><transform name=\"to_world\"/></emitter>",
        3,
        "give direction or to_world, not both",
    );
    fails_body(
        "<emitter type=\"constant\"/>\n<emitter type=\"constant\"/>",
        4,
        "only one constant emitter is supported",
    );
    fails_body(
        "<emitter type=\"area\"/>",
        3,
        "an area emitter belongs inside a <shape>",
    );
    fails_body(
        "<emitter type=\"spot\"/>",
        3,
        "<emitter type=\"spot\">: not supported (supported: area in a shape; point, directional, constant)",
    );
    fails_body(
        "<emitter type=\"point\">\n<float name=\"sampling_weight\" value=\"1\"/></emitter>",
        4,
        "has no parameter \"sampling_weight\"",
    );
    // Scene::new's checks, on the emitter's line.
    fails_body("<emitter type=\"point\"/>\n<emitter type=\"point\"><rgb name=\"intensity\" value=\"-1\"/></emitter>", 4, "light 1");
    fails_body(
        "<emitter type=\"directional\"><vector name=\"direction\" value=\"0\"/></emitter>",
        3,
        "light 0",
    );
    fails_body(
        "<emitter type=\"constant\"><rgb name=\"radiance\" value=\"-1\"/></emitter>",
        3,
        "environment: radiance",
    );
}

// ---------------------------------------------------------------------------------------
// The document: versions, parameters, and what is refused.

#[test]
fn scene_versions() {
    for v in ["3.0.0", "3.5.1", "2.1.0", "2.0.0"] {
        ok(&format!(
            r#"<scene version="{v}"><sensor type="perspective"/></scene>"#
        ));
    }
    for (v, part) in [
        ("4.0.0", "version 4.0.0 is not supported"),
        ("0.6.0", "version 0.6.0 is not supported"),
        ("1.0.0", "version 1.0.0 is not supported"),
        ("3", "a version is three numbers"),
        ("3.5", "a version is three numbers"),
        ("3.0.0.0", "a version is three numbers"),
        ("abc", "a version is three numbers"),
        ("3.x.0", "a version is three numbers"),
    ] {
        fails(
            &format!("<scene version=\"{v}\">\n<sensor type=\"perspective\"/></scene>"),
            1,
            part,
        );
    }
    fails(
        "\n<scene>\n<sensor type=\"perspective\"/></scene>",
        2,
        "<scene>: the version attribute is missing",
    );
    fails(
        "<bsdf type=\"diffuse\"/>",
        1,
        "<bsdf>: the root element must be <scene version=\"3.0.0\">",
    );
    fails_body(
        "<scene version=\"3.0.0\"/>",
        3,
        "only the root element may be a scene",
    );
}

#[test]
fn default_parameters_are_substituted_in_document_order() {
    let s = ok(r#"<scene version="3.0.0">
<default name="spp" value="32"/>
<default name="spp2" value="7"/>
<default name="kind" value="thinlens"/>
<sensor type="$kind">
  <float name="aperture_radius" value="0.$spp2"/>
  <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
</sensor>
</scene>"#);
    assert_eq!(s.spp(), 32);
    // "$spp2" is the parameter spp2, not "$spp" and "2".
    assert!(
        matches!(*s.camera(), Camera::ThinLens { aperture_radius, .. } if aperture_radius == 0.7)
    );
    // The first definition counts (as in Mitsuba); a default may sit inside an element, and
    // a default's value may use earlier ones.
    let s = ok(r#"<scene version="3.0.0">
<default name="n" value="8"/>
<default name="n" value="9"/>
<sensor type="perspective">
  <default name="m" value="$n$n"/>
  <sampler type="independent"><integer name="sample_count" value="$m"/></sampler>
</sensor>
</scene>"#);
    assert_eq!(s.spp(), 88);
    // A '$' that starts no name stays.
    fails(
        &sensor_doc(
            "perspective",
            r#"<film type="hdrfilm"><string name="pixel_format" value="rgb$"/></film>"#,
        ),
        3,
        r#"pixel_format "rgb$" is not supported"#,
    );
    fails(
        &sensor_doc("perspective", r#"<float name="fov" value="$fov"/>"#),
        3,
        r#"undefined parameter $fov (define it with <default name="fov" value="..."/> before this element)"#,
    );
    // A default counts only after it.
    fails(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\"><float name=\"fov\" value=\"$a\"/></sensor>\n<default name=\"a\" value=\"30\"/></scene>",
        2,
        "undefined parameter $a",
    );
    fails_body(
        "<default name=\"a b\" value=\"1\"/>",
        3,
        "a parameter name is letters, digits and _",
    );
    fails_body(
        "<default name=\"a\"/>",
        3,
        "<default>: needs a name and a value",
    );
    fails_body(
        "<default name=\"a\" value=\"1\" id=\"x\"/>",
        3,
        r#"<default>: unexpected attribute "id""#,
    );
}

#[test]
fn parameter_substitution_cannot_blow_up() {
    // Each default doubles the one before: 2^40 bytes if nothing stopped it.
    let mut xml =
        String::from("<scene version=\"3.0.0\">\n<default name=\"d0\" value=\"xxxxxxxx\"/>\n");
    for i in 1..=40 {
        xml.push_str(&format!(
            "<default name=\"d{i}\" value=\"$d{p}$d{p}\"/>\n",
            p = i - 1
        ));
    }
    xml.push_str("<sensor type=\"perspective\"/></scene>\n");
    let e = parse(&xml).unwrap_err().to_string();
    assert!(
        e.contains("parameter substitution makes the attribute values longer than 16777216 bytes"),
        "{e}"
    );
    // One long value used many times.
    let mut xml = format!(
        "<scene version=\"3.0.0\">\n<default name=\"v\" value=\"{}\"/>\n",
        "y".repeat(100_000)
    );
    for _ in 0..200 {
        xml.push_str("<default name=\"w\" value=\"$v\"/>\n");
    }
    xml.push_str("<sensor type=\"perspective\"/></scene>\n");
    let e = parse(&xml).unwrap_err().to_string();
    assert!(e.contains("longer than 16777216 bytes"), "{e}");
}

#[test]
fn include_is_refused() {
    fails_body(
        "<include filename=\"other.xml\"/>",
        3,
        "<include>: not supported (a scene cannot make luxel read other files than its meshes)",
    );
}

#[test]
fn dtds_and_entities_are_refused() {
    let laughs = r#"<?xml version="1.0"?>
<!DOCTYPE scene [
  <!ENTITY lol "lol">
  <!ENTITY lol1 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
  <!ENTITY lol2 "&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;&lol1;">
  <!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
  <!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">
]>
<scene version="3.0.0"><sensor type="perspective"><string name="x" value="&lol9;"/></sensor></scene>"#;
    fails(laughs, 2, "DTDs and entities are not supported");
    fails(
        "<!DOCTYPE scene>\n<scene version=\"3.0.0\"/>",
        1,
        "DTDs and entities are not supported",
    );
    fails_body(
        "<shape type=\"&cube;\"/>",
        3,
        "&cube;: DTDs and entities are not supported",
    );
    // XML's predefined entities and character references are plain XML.
    let s = ok_body(
        r#"<shape type="&#114;ectangle"><bsdf type="diffuse" id="a&amp;b"/></shape><shape type="cube"><ref id="a&amp;b"/></shape>"#,
    );
    assert_eq!(s.shapes()[1].material, 0);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 100_000;
    let mut xml = String::from("<scene version=\"3.0.0\">\n");
    xml.push_str(&"<shape type=\"cube\">".repeat(n));
    xml.push_str(&"</shape>".repeat(n));
    xml.push_str("</scene>");
    fails(&xml, 2, "elements are nested more than 64 levels deep");
    // Inside a transform, and with unknown elements.
    let mut xml = String::from(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\"><transform name=\"to_world\">",
    );
    xml.push_str(&"<translate x=\"1\">".repeat(n));
    xml.push_str(&"</translate>".repeat(n));
    xml.push_str("</transform></sensor></scene>");
    fails(&xml, 2, "<translate> cannot hold <translate>");
    // Exactly the limit is fine: the scene, then shapes and twosided BSDFs down to level 64.
    let nested = |levels: usize| {
        let mut xml = String::from("<scene version=\"3.0.0\"><sensor type=\"perspective\"/>");
        xml.push_str(&"<shape type=\"cube\">".repeat(levels - 1));
        xml.push_str(&"</shape>".repeat(levels - 1));
        xml.push_str("</scene>");
        parse(&xml)
    };
    let e = nested(MAX_XML_DEPTH).unwrap_err().to_string();
    assert!(e.contains("not allowed inside <shape"), "{e}");
    let e = nested(MAX_XML_DEPTH + 1).unwrap_err().to_string();
    assert!(e.contains("nested more than 64 levels"), "{e}");
}

#[test]
fn the_node_count_is_bounded() {
    let mut xml = String::from("<scene version=\"3.0.0\"><sensor type=\"perspective\"/>");
    xml.push_str(&"<!---->".repeat(1_000_001));
    xml.push_str("</scene>");
    let e = parse(&xml).unwrap_err().to_string();
    assert!(e.contains("more than 1000000 XML nodes"), "{e}");
}

#[test]
fn unknown_elements_text_namespaces_and_malformed_xml() {
    fails_body(
        "<shape type=\"cube\">\n<texture type=\"bitmap\" name=\"reflectance\"/></shape>",
        4,
        "<texture>: not supported (supported: sensor, film, rfilter, sampler, integrator, bsdf, shape, emitter, float, integer",
    );
    fails_body(
        "<medium type=\"homogeneous\"/>",
        3,
        "<medium>: not supported",
    );
    fails_body(
        "<shape type=\"cube\">\nhello</shape>",
        3,
        "<shape type=\"cube\">: unexpected text",
    );
    fails_body(
        "<shape type=\"cube\"><![CDATA[x]]></shape>",
        3,
        "unexpected text",
    );
    // Comments, processing instructions and whitespace are fine.
    ok_body("<!-- a comment -->\n<?pi x?>\n<shape type=\"cube\">\n  <!-- inside -->\n</shape>");
    fails(
        "<scene version=\"3.0.0\" xmlns:m=\"urn:x\">\n<sensor type=\"perspective\"/>\n<m:shape type=\"cube\"/></scene>",
        3,
        "<shape>: elements with a namespace are not supported",
    );
    fails(
        "<scene version=\"3.0.0\" xmlns:m=\"urn:x\">\n<sensor type=\"perspective\" m:fov=\"3\"/></scene>",
        2,
        r#"attribute "fov" has a namespace"#,
    );
    fails(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n</scene>",
        3,
        "malformed XML",
    );
    fails(
        "<scene version=\"3.0.0\">\n<shape type=\"cube\" type=\"cube\"/></scene>",
        2,
        "malformed XML",
    );
    fails("", 1, "malformed XML");
    fails_body(
        "<film type=\"hdrfilm\"/>",
        3,
        "<film type=\"hdrfilm\">: not allowed inside <scene>",
    );
    fails_body(
        "<float name=\"fov\" value=\"1\"/>",
        3,
        "<float name=\"fov\">: <scene> has no parameter \"fov\"",
    );
}

#[test]
fn reading_files() {
    let dir = tempfile::tempdir().unwrap();
    let opts = SceneReadOptions::default();
    let err = |p: &Path| read_xml_scene(p, &opts).unwrap_err().to_string();
    let missing = dir.path().join("missing.xml");
    assert_eq!(
        err(&missing),
        format!("{}: no such file or folder", missing.display())
    );
    assert!(err(dir.path()).ends_with("is a folder, not a scene file"));
    let big = dir.path().join("big.xml");
    std::fs::write(&big, vec![b' '; (1 << 20) + 1]).unwrap();
    assert!(err(&big).ends_with("1048577 bytes: a scene file is at most 1048576 bytes"));
    let latin = dir.path().join("latin.xml");
    std::fs::write(&latin, b"<scene version=\"3.0.0\">\xe9</scene>").unwrap();
    assert!(err(&latin).ends_with("not UTF-8 text (at byte 23)"));
    let good = dir.path().join("good.xml");
    std::fs::write(
        &good,
        "<scene version=\"3.0.0\"><sensor type=\"perspective\"/></scene>",
    )
    .unwrap();
    assert_eq!(read_xml_scene(&good, &opts).unwrap().spp(), 4);
    let bad = dir.path().join("bad.xml");
    std::fs::write(
        &bad,
        "<scene version=\"3.0.0\">\n\n<shape type=\"cone\"/></scene>",
    )
    .unwrap();
    assert_eq!(
        err(&bad),
        format!("{}:3: <shape type=\"cone\">: not supported (supported: rectangle, cube, sphere, disk, obj, ply)", bad.display())
    );
}

// ---------------------------------------------------------------------------------------
// Meshes.

const QUAD_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
const TRI_PLY: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n2 0 0\n0 2 0\n3 0 1 2\n";

/// A scene file in `dir` with one mesh shape of `inner`.
fn mesh_scene(
    dir: &Path,
    inner: &str,
    options: &SceneReadOptions,
) -> Result<Scene, SceneReadError> {
    let path = dir.join("scene.xml");
    std::fs::write(
        &path,
        format!("<scene version=\"3.0.0\">\n<sensor type=\"perspective\"/>\n{inner}\n</scene>\n"),
    )
    .unwrap();
    read_xml_scene(&path, options)
}

#[test]
fn obj_and_ply_meshes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("quad.obj"), QUAD_OBJ).unwrap();
    std::fs::create_dir(dir.path().join("meshes")).unwrap();
    std::fs::write(dir.path().join("meshes/tri.ply"), TRI_PLY).unwrap();
    let opts = SceneReadOptions::default();
    let s = mesh_scene(
        dir.path(),
        r#"<shape type="obj"><string name="filename" value="quad.obj"/>
  <transform name="to_world"><translate z="1"/></transform><bsdf type="diffuse"/></shape>
<shape type="obj"><string name="filename" value="quad.obj"/><boolean name="face_normals" value="true"/>
  <boolean name="flip_normals" value="true"/></shape>
<shape type="ply"><string name="filename" value="meshes\tri.ply"/></shape>"#,
        &opts,
    )
    .unwrap();
    let shapes = s.shapes();
    let Geometry::Mesh(quad) = &shapes[0].geometry else {
        panic!()
    };
    assert_eq!(quad.indices().len(), 2);
    assert_eq!(quad.positions().len(), 4);
    assert!(
        quad.normals().is_some(),
        "smooth shading: computed vertex normals"
    );
    assert_maps(&shapes[0].to_world, [0.0; 3], [0.0, 0.0, 1.0]);
    // One file read once per face_normals setting, and shared.
    let s2 = mesh_scene(
        dir.path(),
        r#"<shape type="obj"><string name="filename" value="quad.obj"/></shape>
<shape type="obj"><string name="filename" value="quad.obj"/></shape>"#,
        &opts,
    )
    .unwrap();
    let (Geometry::Mesh(a), Geometry::Mesh(b)) =
        (&s2.shapes()[0].geometry, &s2.shapes()[1].geometry)
    else {
        panic!()
    };
    assert!(std::sync::Arc::ptr_eq(a, b));
    let Geometry::Mesh(flat) = &shapes[1].geometry else {
        panic!()
    };
    assert!(flat.normals().is_none() && shapes[1].flip_normals);
    let Geometry::Mesh(tri) = &shapes[2].geometry else {
        panic!()
    };
    assert_eq!(tri.positions()[1], Point3::new(2.0, 0.0, 0.0));
    // The triangles face +z.
    let t = shapes[2].triangles()[0];
    assert!((t[1] - t[0]).cross(t[2] - t[0]).z > 0.0);
}

#[test]
fn mesh_paths_stay_inside_the_scene_folder_and_must_be_regular_files() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("scene");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(root.path().join("x.obj"), QUAD_OBJ).unwrap();
    let opts = SceneReadOptions::default();
    let allow = SceneReadOptions {
        allow_outside_paths: true,
    };
    let shape = |file: &str| {
        format!(r#"<shape type="obj"><string name="filename" value="{file}"/></shape>"#)
    };
    let err = |file: &str, o: &SceneReadOptions| {
        mesh_scene(&dir, &shape(file), o).unwrap_err().to_string()
    };
    let e = err("../x.obj", &opts);
    assert!(
        e.contains(":3: <shape type=\"obj\">: '../x.obj': its path climbs out with '..'")
            && e.contains("--allow-outside-paths"),
        "{e}"
    );
    assert!(mesh_scene(&dir, &shape("../x.obj"), &allow).is_ok());
    let e = err("/etc/passwd", &opts);
    assert!(e.contains("'/etc/passwd': it is an absolute path"), "{e}");
    let e = err("missing.obj", &opts);
    assert!(e.contains("missing.obj: no such file or folder"), "{e}");
    let e = err("", &opts);
    assert!(e.contains("the file name is empty"), "{e}");
    #[cfg(unix)]
    {
        // A device is refused before it is opened, even where outside paths are allowed.
        let e = err("/dev/zero", &allow);
        assert!(
            e.contains("/dev/zero: a mesh must be a .obj or .ply file"),
            "{e}"
        );
        std::os::unix::fs::symlink("/dev/zero", dir.join("zero.obj")).unwrap();
        let e = err("zero.obj", &allow);
        assert!(e.contains("zero.obj: not a regular file"), "{e}");
        let e = err("zero.obj", &opts);
        assert!(e.contains("it leads to /dev/zero"), "{e}");
        // A FIFO would block a reader forever: refused before it is opened.
        let fifo = dir.join("pipe.obj");
        if std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            let e = err("pipe.obj", &opts);
            assert!(e.contains("pipe.obj: not a regular file"), "{e}");
        }
    }
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let e = err("bad.obj", &opts);
    assert!(
        e.contains(":3: <shape type=\"obj\">: ") && e.contains("bad.obj:2"),
        "{e}"
    );
    std::fs::write(dir.join("mesh.stl"), "solid").unwrap();
    let e = err("mesh.stl", &opts);
    assert!(e.contains("a mesh must be a .obj or .ply file"), "{e}");
}

/// The fuzz target's seeds are valid scenes (a seed that fails early explores little).
#[test]
fn the_fuzz_seeds_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/scene_xml");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let fuzz_path = Path::new("/nonexistent-luxel-fuzz/fuzz.xml");
        parse_xml_scene(&text, fuzz_path, &SceneReadOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        n += 1;
    }
    assert!(n >= 4);
}

/// Many shapes referring to a BSDF defined after them, and one element with many
/// properties: every lookup is a scan of one element's own children, and ids are hashed,
/// so reading stays linear (a quadratic reader would take minutes here).
#[test]
fn many_shapes_and_many_parameters() {
    let n = 20_000;
    let mut body = String::new();
    for i in 0..n {
        body.push_str(&format!(
            "<shape type=\"cube\" id=\"s{i}\"><ref id=\"w\"/><transform name=\"to_world\"><translate x=\"{i}\"/></transform></shape>\n"
        ));
    }
    body.push_str("<bsdf type=\"diffuse\" id=\"w\"/>");
    let s = ok_body(&body);
    assert_eq!(s.shapes().len(), n);
    assert_eq!(s.materials().len(), 1);
    assert_maps(
        &s.shapes()[n - 1].to_world,
        [0.0; 3],
        [(n - 1) as f32, 0.0, 0.0],
    );
    // 20,000 parameters on one sensor: the first one the sensor does not know is named.
    let mut inner = String::new();
    for i in 0..n {
        inner.push_str(&format!("<float name=\"p{i}\" value=\"1\"/>\n"));
    }
    fails(
        &sensor_doc("perspective", &inner),
        3,
        "has no parameter \"p0\"",
    );
    // ... and a name given twice among them, on its own line.
    inner.push_str("<float name=\"p7\" value=\"2\"/>");
    fails(
        &sensor_doc("perspective", &inner),
        3 + n,
        "parameter \"p7\" is given twice (first on line 10)",
    );
}
