//! `luxel render` and `luxel img diff` from the outside: files written, exit codes, errors.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luxel"))
        .args(args)
        .output()
        .expect("luxel runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_writes_the_cornell_box_and_diff_compares_it() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("box.png");
    let exr = dir.path().join("box.exr");
    for (path, seed) in [(&png, "1"), (&exr, "1")] {
        let o = run(&[
            "render",
            "-o",
            path.to_str().unwrap(),
            "--spp",
            "2",
            "--seed",
            seed,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(path.is_file());
    }
    let img = luxel_io::image::read_image(&exr).unwrap();
    assert_eq!((img.width, img.height), (256, 256));
    // Against itself: 0; the diff image is written.
    let diff = dir.path().join("diff.png");
    let o = run(&[
        "img",
        "diff",
        exr.to_str().unwrap(),
        exr.to_str().unwrap(),
        "-o",
        diff.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "relative MSE 0.000000e0"
    );
    assert!(diff.is_file());
}

#[test]
fn render_refuses_bad_outputs_and_counts_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["render", "-o", dir.path().join("x.jpg").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(".png or .exr"));
    let o = run(&["render", "-o", "/nonexistent-folder/x.png", "--spp", "1"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let o = run(&["render", "--spp", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // 256 x 256 x 2^24 samples: refused with the estimate, before any work.
    let o = run(&[
        "render",
        "-o",
        dir.path().join("x.png").to_str().unwrap(),
        "--spp",
        "16777216",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("hours"), "{}", stderr(&o));
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn diff_refuses_images_of_different_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.exr");
    let b = dir.path().join("b.exr");
    let black = |w, h| luxel_io::image::LinearImage::new(w, h, luxel_math::Rgb::BLACK);
    luxel_io::image::write_image(&a, &black(4, 4)).unwrap();
    luxel_io::image::write_image(&b, &black(4, 5)).unwrap();
    let o = run(&["img", "diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("4x4"), "{}", stderr(&o));
}

#[test]
fn exposure_scales_the_image_by_powers_of_two() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.exr");
    let b = dir.path().join("b.exr");
    for (path, ev) in [(&a, "0"), (&b, "-1.5")] {
        let o = run(&[
            "render",
            "-o",
            path.to_str().unwrap(),
            "--spp",
            "1",
            "--exposure",
            ev,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (a, b) = (
        luxel_io::image::read_image(&a).unwrap(),
        luxel_io::image::read_image(&b).unwrap(),
    );
    let k = 2f32.powf(-1.5);
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        assert!(
            (x.g * k - y.g).abs() <= 1e-6 * x.g.abs().max(1.0),
            "{x:?} {y:?}"
        );
    }
    let o = run(&["render", "-o", "x.png", "--exposure", "nan"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn every_integrator_renders_the_cornell_box() {
    let dir = tempfile::tempdir().unwrap();
    for integrator in [
        "path", "direct", "whitted", "normals", "albedo", "depth", "ao",
    ] {
        let out = dir.path().join(format!("{integrator}.exr"));
        let o = run(&[
            "render",
            "-o",
            out.to_str().unwrap(),
            "--spp",
            "1",
            "--integrator",
            integrator,
        ]);
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let img = luxel_io::image::read_image(&out).unwrap();
        assert!(img.pixels.iter().all(|p| p.is_finite()));
        assert!(
            img.pixels.iter().any(|p| p.g > 0.0),
            "{integrator}: all black"
        );
    }
}

#[test]
fn a_time_limit_writes_what_is_done_and_succeeds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.exr");
    // 2^24 spp would take days; the limit stops it.
    let o = run(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--spp",
        "16777216",
        "--time-limit",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("time limit reached"), "{}", stderr(&o));
    assert!(out.is_file());
    // Without the limit the same request is refused up front, with the estimate.
    let o = run(&["render", "-o", out.to_str().unwrap(), "--spp", "16777216"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("hours"), "{}", stderr(&o));
    let o = run(&["render", "-o", "x.png", "--time-limit", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[cfg(unix)]
#[test]
fn ctrl_c_writes_the_partial_image_and_exits_130() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("partial.exr");
    let child = Command::new(env!("CARGO_BIN_EXE_luxel"))
        .args([
            "render",
            "-o",
            out.to_str().unwrap(),
            "--spp",
            "100000",
            "--time-limit",
            "600",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("luxel starts");
    // Let it start rendering, then interrupt it as a terminal's Ctrl-C would.
    std::thread::sleep(Duration::from_millis(1500));
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let start = Instant::now();
    let o = child.wait_with_output().expect("luxel ends");
    assert!(
        start.elapsed() < Duration::from_secs(60),
        "it stops promptly"
    );
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let img = luxel_io::image::read_image(&out).expect("the partial image is complete");
    assert_eq!((img.width, img.height), (256, 256));
}
