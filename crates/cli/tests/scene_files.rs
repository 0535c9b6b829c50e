//! luxel's TOML scene files: the shipped scenes read, the Cornell box file is the built-in
//! scene bit for bit, and every kind of mistake is an error naming the file and the line.

use luxel_io::scene_toml::{parse_scene, read_scene};
use luxel_trace::{render, RenderOptions};
use std::path::{Path, PathBuf};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn the_cornell_box_file_renders_exactly_the_built_in_scene() {
    let file = read_scene(&scenes().join("cornell-box.toml")).expect("reads");
    let built_in = luxel_scene::builtin::cornell_box();
    let go = |s: luxel_scene::Scene| {
        let s = s.with_spp(2).unwrap();
        render(
            &s,
            &RenderOptions {
                seed: 9,
                ..Default::default()
            },
            &|_, _| {},
        )
        .unwrap()
        .0
        .pixels
    };
    let (a, b) = (go(file), go(built_in));
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)));
}

#[test]
fn every_shipped_scene_reads() {
    for entry in std::fs::read_dir(scenes()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            read_scene(&path).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}

const MINIMAL: &str = r#"
[camera]
look_at = { eye = [0, 0, 5], target = [0, 0, 0] }

[materials.grey]
type = "diffuse"

[[shapes]]
type = "cube"
material = "grey"
"#;

fn error_of(text: &str) -> String {
    parse_scene(text, Path::new("s.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn a_minimal_scene_takes_the_documented_defaults() {
    let s = parse_scene(MINIMAL, Path::new("s.toml")).expect("valid");
    assert_eq!((s.film().width, s.film().height, s.spp()), (256, 256, 64));
    assert_eq!(
        s.integrator(),
        luxel_scene::Integrator::Path(luxel_scene::PathSettings {
            max_depth: 8,
            rr_depth: 5
        })
    );
    assert_eq!(
        s.film().filter,
        luxel_scene::Filter::Gaussian { stddev: 0.5 }
    );
    assert!(s.lights().is_empty());
    assert_eq!(s.environment(), None);
    // look_at: +z towards the target.
    let (o, d) = s
        .camera()
        .ray(128.0, 128.0, 256, 256, luxel_math::Point2::new(0.5, 0.5));
    assert!((o.z - 5.0).abs() < 1e-6 && d.z < -0.999);
    // Image left is world -x when looking down -z with y up (Mitsuba's look-at).
    let (_, left) = s
        .camera()
        .ray(0.0, 128.0, 256, 256, luxel_math::Point2::new(0.5, 0.5));
    assert!(left.x < 0.0);
}

#[test]
fn mistakes_name_the_file_the_line_and_the_reason() {
    // An unknown field, on line 5.
    let e = error_of(&MINIMAL.replace(
        "type = \"diffuse\"",
        "type = \"diffuse\"\ncolour = [1, 0, 0]",
    ));
    assert!(e.starts_with("s.toml:"), "{e}");
    assert!(e.contains("colour"), "{e}");
    // An undefined material: the shape's line.
    let e = error_of(&MINIMAL.replace("material = \"grey\"", "material = \"gray\""));
    assert!(
        e.contains("s.toml:8") && e.contains("\"gray\" is not defined"),
        "{e}"
    );
    // An unknown shape type.
    let e = error_of(&MINIMAL.replace("type = \"cube\"", "type = \"teapot\""));
    assert!(e.contains("teapot"), "{e}");
    // Out of range values, checked by the scene.
    let e = error_of(&format!("{MINIMAL}\n[sampler]\nspp = 0\n"));
    assert!(e.contains("samples per pixel"), "{e}");
    let e = error_of(&format!("{MINIMAL}\n[film]\nwidth = 0\n"));
    assert!(e.contains("film"), "{e}");
    let e = error_of(&MINIMAL.replace(
        "material = \"grey\"",
        "material = \"grey\"\nemission = [-1, 0, 0]",
    ));
    assert!(e.contains("s.toml:8") && e.contains("radiance"), "{e}");
    // A transform step with two operations, a singular scale, a short matrix.
    for bad in [
        "transform = [{ scale = [1, 1, 1], translate = [0, 0, 0] }]",
        "transform = [{ scale = [1, 0, 1] }]",
        "transform = [{ matrix = [1, 0, 0] }]",
        "transform = [{ rotate = { axis = [0, 0, 0], angle = 30 } }]",
    ] {
        let e = error_of(&MINIMAL.replace(
            "material = \"grey\"",
            &format!("material = \"grey\"\n{bad}"),
        ));
        assert!(
            e.contains("s.toml:8") && e.contains("transform"),
            "{bad}: {e}"
        );
    }
    // The camera: both placements, an unknown type, a lens without focus, eye == target.
    let e = error_of(&MINIMAL.replace(
        "[camera]",
        "[camera]\ntransform = [{ translate = [0, 0, 1] }]",
    ));
    assert!(e.contains("not both") && e.starts_with("s.toml:"), "{e}");
    let e = error_of(&MINIMAL.replace("[camera]", "[camera]\ntype = \"fisheye\""));
    assert!(e.contains("fisheye"), "{e}");
    let e = error_of(&MINIMAL.replace(
        "[camera]",
        "[camera]\ntype = \"thinlens\"\naperture_radius = 0.1",
    ));
    assert!(e.contains("focus_distance"), "{e}");
    let e = error_of(&MINIMAL.replace("target = [0, 0, 0]", "target = [0, 0, 5]"));
    assert!(e.contains("same point"), "{e}");
    // Not TOML at all.
    let e = error_of("[camera\nfov = 3");
    assert!(e.starts_with("s.toml:1"), "{e}");
}

#[test]
fn files_that_are_not_scenes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_scene(dir.path()).unwrap_err().to_string();
    assert!(e.contains("folder"), "{e}");
    let big = dir.path().join("big.toml");
    std::fs::write(
        &big,
        vec![b'#'; (luxel_io::scene_toml::MAX_SCENE_BYTES + 1) as usize],
    )
    .unwrap();
    let e = read_scene(&big).unwrap_err().to_string();
    assert!(e.contains("at most"), "{e}");
    let bin = dir.path().join("bin.toml");
    std::fs::write(&bin, [0xff, 0xfe, 0x00]).unwrap();
    let e = read_scene(&bin).unwrap_err().to_string();
    assert!(e.contains("UTF-8"), "{e}");
    let e = read_scene(&dir.path().join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
}

#[test]
fn a_file_of_many_shapes_reads_and_names_the_last_ones_line() {
    // ~900 KB, 20,000 shapes: line numbers come from one index of the file, not a scan per
    // shape (which made such a file quadratic: minutes).
    let mut text = MINIMAL.to_string();
    let n = 20_000;
    for _ in 0..n {
        text.push_str("[[shapes]]\ntype = \"cube\"\nmaterial = \"grey\"\n");
    }
    let s = parse_scene(&text, Path::new("s.toml")).expect("valid");
    assert_eq!(s.shapes().len(), n + 1);
    text.push_str("[[shapes]]\ntype = \"cube\"\nmaterial = \"nope\"\n");
    let last = text.lines().count() - 2;
    let e = error_of(&text);
    assert!(e.starts_with(&format!("s.toml:{last}:")), "{e}");
}

#[test]
fn extreme_transforms_render_finite_pixels() {
    for step in [
        "{ scale = [1e30, 1e30, 1e30] }",
        "{ scale = [1e-30, 1e-30, 1e-30] }",
        "{ translate = [3e38, 0, 0] }",
        "{ scale = [1e19, 1e-19, 1] }",
    ] {
        let text = format!(
            "{MINIMAL}transform = [{step}]\nemission = [1e30, 1e30, 1e30]\n[environment]\nradiance = [1, 1, 1]\n[film]\nwidth = 8\nheight = 8\n[sampler]\nspp = 2\n"
        );
        let Ok(scene) = parse_scene(&text, Path::new("s.toml")) else {
            continue; // refused (singular or not finite): also fine
        };
        let (img, _) = render(&scene, &RenderOptions::default(), &|_, _| {}).expect("renders");
        assert!(img.pixels.iter().all(|p| p.is_finite()), "{step}");
    }
}

#[test]
fn mesh_paths_stay_in_the_scene_folder_and_must_be_regular_mesh_files() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let scene = |file: &str| {
        format!(
            "[camera]\nlook_at = {{ eye = [0, 0, 3], target = [0, 0, 0] }}\n\
             [materials.m]\ntype = \"diffuse\"\n\
             [[shapes]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"{file}\"\n"
        )
    };
    let path = dir.path().join("s.toml");
    let read = |file: &str| {
        std::fs::write(&path, scene(file)).unwrap();
        read_scene(&path)
    };
    let s = read("tri.obj").expect("a mesh next to the scene reads");
    assert_eq!(s.shapes()[0].num_triangles(), 1);
    for (file, why) in [
        ("../tri.obj", "climbs out"),
        ("/etc/passwd", "absolute"),
        ("/dev/zero", "absolute"),
        ("missing.obj", "missing.obj"),
        ("tri.txt", ".obj or .ply"),
    ] {
        let e = read(file).expect_err(file).to_string();
        assert!(e.contains(why), "{file}: {e}");
    }
    // A FIFO inside the folder is refused without blocking.
    #[cfg(unix)]
    {
        let fifo = dir.path().join("pipe.obj");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path in our own temporary folder.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read("pipe.obj").expect_err("a FIFO").to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    // A malformed mesh names the mesh file and its line.
    std::fs::write(dir.path().join("bad.obj"), "v 0 0 0\nf 1 2\n").unwrap();
    let e = read("bad.obj").expect_err("malformed").to_string();
    assert!(e.contains("bad.obj:2"), "{e}");
}
