//! The Mitsuba XML scene reader must never panic, and a scene it accepts must render (at one
//! sample on a small film) without a panic and with finite pixels. Non-finite samples are
//! dropped and counted by the renderer, as documented; they are not a failure here. The
//! scene's folder does not exist, so no mesh is ever read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_scene::Integrator;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("/nonexistent-luxel-fuzz/fuzz.xml");
    let options = luxel_io::scene_mesh::SceneReadOptions::default();
    let Ok(scene) = luxel_io::scene_xml::parse_xml_scene(text, path, &options) else {
        return;
    };
    // Keep each run short: a tiny film, one sample, short paths, few shapes.
    let mut parts = scene.into_parts();
    parts.film.width = parts.film.width.min(4);
    parts.film.height = parts.film.height.min(4);
    parts.spp = 1;
    match &mut parts.integrator {
        Integrator::Path(p) => p.max_depth = p.max_depth.min(8),
        Integrator::Direct(d) => {
            d.emitter_samples = d.emitter_samples.min(4);
            d.bsdf_samples = d.bsdf_samples.min(4);
        }
        Integrator::Whitted(w) => w.max_depth = w.max_depth.min(8),
    }
    parts.shapes.truncate(16);
    let Ok(scene) = luxel_scene::Scene::new(parts) else {
        return;
    };
    if let Ok((image, _stats)) =
        luxel_trace::render(&scene, &luxel_trace::RenderOptions::default(), &|_, _| {})
    {
        assert!(image.pixels.iter().all(|p| p.is_finite()));
    }
});
