//! The built-in Cornell box against Mitsuba 3's reference image of the same scene.

#![allow(clippy::print_stderr)] // the test reports what it measured

use luxel_io::image::{read_image, relative_mse, LinearImage};
use luxel_scene::builtin::cornell_box;
use luxel_testkit::data::shared_data;
use luxel_trace::{render, RenderOptions};

#[test]
fn the_cornell_box_matches_mitsubas_reference_within_its_noise() {
    let Some(path) = shared_data("ref/cornell-box-mitsuba.exr") else {
        return;
    };
    let reference = read_image(&path).expect("the reference EXR reads");
    let spp = 64;
    let scene = cornell_box().with_spp(spp).expect("valid spp");
    let (image, stats) = render(
        &scene,
        &RenderOptions {
            seed: 1,
            ..Default::default()
        },
        &|_, _| {},
    )
    .expect("renders");
    assert_eq!(stats.non_finite, 0, "no NaN or infinite sample");
    let image = LinearImage {
        width: image.width,
        height: image.height,
        pixels: image.pixels,
    };
    let err = relative_mse(&image, &reference).expect("same size");
    // Mitsuba's own 64-spp render has a relative MSE of about 4.3e-3 to this reference
    // (README of the reference data); an unbiased render with the same sampling strategy
    // has the same expected error. A wrong camera, light or material gives errors of 0.05
    // and more.
    eprintln!("relative MSE at {spp} spp: {err:.3e}");
    assert!(err < 6e-3, "relative MSE {err:.3e} at {spp} spp");
}
