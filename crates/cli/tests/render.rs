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
