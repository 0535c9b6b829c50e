//! Direct lighting (Mitsuba 3's `direct` integrator): light that reaches the first surface
//! the camera sees straight from an emitter, and nothing else.
//!
//! At the camera ray's hit `x`, the estimate is the emission of `x` towards the camera plus
//! `emitter_samples` light samples and `bsdf_samples` BSDF samples, combined by multiple
//! importance sampling with the power heuristic over the two sample counts: a light sample
//! of density `p_l` (whose direction the BSDF would pick with density `p_b`) has weight
//! `(n_l p_l)² / ((n_l p_l)² + (n_b p_b)²)`, and conversely for a BSDF sample that reaches an
//! emitter or the environment. A Dirac-delta BSDF (mirror, glass) is reached only by its
//! BSDF samples, a point or directional light only by light samples; each then has weight 1.

use crate::path::{power_heuristic, Tracer};
use luxel_accel::spawn_ray;
use luxel_math::{Point3, Rgb, Rng, Vector3};
use luxel_scene::DirectSettings;

impl Tracer<'_> {
    /// One direct-lighting sample of the radiance arriving at `origin` from `-dir`.
    #[must_use]
    pub fn direct(
        &self,
        origin: Point3,
        dir: Vector3,
        settings: DirectSettings,
        rng: &mut Rng,
    ) -> Rgb {
        let g = self.geometry;
        let Some(mut it) = self.intersect(luxel_accel::Ray::new(origin, dir), f32::INFINITY) else {
            return g.environment.map_or(Rgb::BLACK, |(env, _)| env);
        };
        let info = *self.shape(it.shape);
        let wi_world = -dir.normalize();
        let cos_front = wi_world.dot_normal(it.hit.normal);
        let mut result = Rgb::BLACK;
        if let Some(le) = info.emission {
            if cos_front > 0.0 {
                result += le;
            }
        }
        let (material, frame, wi) = self.shade(&mut it, &info, wi_world);
        let n_l = settings.emitter_samples as f32;
        let n_b = settings.bsdf_samples as f32;
        if !material.is_delta() {
            for _ in 0..settings.emitter_samples {
                let u_pick = rng.uniform_f32();
                let u = rng.uniform_2d();
                let Some(ls) = self.sample_emitter(&it.hit, u_pick, u) else {
                    continue;
                };
                let wo = frame.to_local(ls.wi);
                let f = material.eval(wi, wo);
                if f == Rgb::BLACK || self.occluded(ls.shadow, ls.t_max) {
                    continue;
                }
                let weight = if ls.delta {
                    1.0
                } else {
                    power_heuristic(n_l * ls.pdf, n_b * material.pdf(wi, wo))
                };
                result += f * ls.radiance * (weight / (ls.pdf * n_l));
            }
        }
        for _ in 0..settings.bsdf_samples {
            let u_lobe = rng.uniform_f32();
            let Some(bs) = material.sample(wi, u_lobe, rng.uniform_2d()) else {
                continue;
            };
            let w = frame.from_local(bs.wo);
            let ray = spawn_ray(&it.hit, w);
            // The light sampler's density for what this sample reaches (0 after a delta,
            // where light sampling cannot compete).
            let weight = |pdf_light: f32| {
                if bs.delta {
                    1.0
                } else {
                    power_heuristic(n_b * bs.pdf, n_l * pdf_light)
                }
            };
            match self.intersect(ray, f32::INFINITY) {
                None => {
                    if let Some((env, _)) = g.environment {
                        result += bs.weight * env * (weight(self.environment_pdf()) / n_b);
                    }
                }
                Some(next) => {
                    let ni = self.shape(next.shape);
                    if let Some(le) = ni.emission {
                        if (-w).dot_normal(next.hit.normal) > 0.0 {
                            let pdf_light = ni
                                .emitter
                                .map_or(0.0, |e| self.emitter_pdf(e, it.hit.point, &next.hit));
                            result += bs.weight * le * (weight(pdf_light) / n_b);
                        }
                    }
                }
            }
        }
        result
    }
}
