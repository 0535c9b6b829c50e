//! Whitted-style ray tracing (Whitted 1980), as the course derives it: at each surface the
//! camera sees, the light of every emitter reaching it directly through one shadow ray each
//! (one point sampled per area light, so area lights give soft shadows as samples add up),
//! plus, recursively up to `max_depth` segments, the ideal mirror reflection and the
//! refraction of specular materials: a mirror or a smooth conductor follows its reflection,
//! a smooth dielectric follows both its reflection and its refraction, weighted by the
//! Fresnel reflectance `F` and `1 − F`. Rough materials and diffuse ones end the recursion
//! (no indirect light), and rays that leave the scene see the environment. A sample traces
//! at most [`MAX_WHITTED_RAYS`] rays: glass inside glass doubles the rays at every level,
//! and a deep `max_depth` must not make one sample run for ever.

use crate::path::Tracer;
use luxel_accel::{spawn_ray, Ray};
use luxel_math::{Point2, Rgb, Rng, Vector3};
use luxel_scene::materials::dielectric::fresnel_dielectric;
use luxel_scene::{Material, WhittedSettings};

/// The most camera, reflection and refraction rays one Whitted sample traces.
pub const MAX_WHITTED_RAYS: u32 = 4096;

impl Tracer<'_> {
    /// One Whitted sample of the radiance arriving along `ray` (its direction a unit vector).
    #[must_use]
    pub fn whitted(&self, ray: Ray, settings: WhittedSettings, rng: &mut Rng) -> Rgb {
        let mut budget = MAX_WHITTED_RAYS;
        self.whitted_at(ray, settings.max_depth, 1, rng, &mut budget)
    }

    fn whitted_at(
        &self,
        ray: Ray,
        max_depth: u32,
        depth: u32,
        rng: &mut Rng,
        budget: &mut u32,
    ) -> Rgb {
        if *budget == 0 {
            return Rgb::BLACK;
        }
        *budget -= 1;
        let g = self.geometry;
        let Some(mut it) = self.intersect(ray, f32::INFINITY) else {
            return g.environment.map_or(Rgb::BLACK, |(env, _)| env);
        };
        let info = *self.shape(it.shape);
        let wi_world = -ray.dir.normalize();
        let cos_front = wi_world.dot_normal(it.hit.normal);
        let mut result = Rgb::BLACK;
        if let Some(le) = info.emission {
            if cos_front > 0.0 {
                result += le;
            }
        }
        if depth >= max_depth {
            return result;
        }
        let (material, frame, wi) = self.shade(&mut it, &info, wi_world);
        let material = *material;
        // Direct light from every emitter, one shadow ray each.
        if !material.is_delta() {
            for e in 0..g.emitters.len() {
                let u_rest = rng.uniform_f32();
                let u = rng.uniform_2d();
                let Some(ls) = self.sample_one_emitter(e, 1.0, &it.hit, u_rest, u) else {
                    continue;
                };
                let f = material.eval(wi, frame.to_local(ls.wi));
                if f != Rgb::BLACK && !self.occluded(ls.shadow, ls.t_max) {
                    result += f * ls.radiance * (1.0 / ls.pdf);
                }
            }
        }
        // Specular recursion.
        let mut follow = |wo: Vector3, weight: Rgb, rng: &mut Rng| {
            if weight == Rgb::BLACK {
                return Rgb::BLACK;
            }
            let next = spawn_ray(&it.hit, frame.from_local(wo).normalize());
            weight * self.whitted_at(next, max_depth, depth + 1, rng, budget)
        };
        match material {
            Material::Dielectric(d) => {
                let (f, cos_t, eta_ti) = fresnel_dielectric(wi.z, d.eta());
                let reflected = Vector3::new(-wi.x, -wi.y, wi.z);
                result += follow(reflected, Rgb::splat(f), rng);
                if f < 1.0 {
                    let refracted = Vector3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_t);
                    result += follow(refracted, Rgb::splat((1.0 - f) * eta_ti * eta_ti), rng);
                }
            }
            m if m.is_delta() => {
                if let Some(s) = m.sample(wi, 0.5, Point2::new(0.5, 0.5)) {
                    result += follow(s.wo, s.weight, rng);
                }
            }
            _ => {}
        }
        result
    }
}
