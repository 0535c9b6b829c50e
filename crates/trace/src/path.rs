//! The path tracer (Mitsuba 3's `path` integrator, written from its description).
//!
//! From the camera, a path bounces from surface to surface. At each vertex `x` it
//!
//! 1. adds the radiance `x` emits towards the previous vertex, weighted by multiple
//!    importance sampling against emitter sampling (the power heuristic; weight 1 for the
//!    camera ray), when `x` lies on the front of an area light;
//! 2. stops if the path has `max_depth` segments;
//! 3. samples a point `y` on the emitters (a triangle in proportion to its area, then a
//!    uniform point on it: density `1 / A` per unit area, `d² / (A cos θ_y)` per unit solid
//!    angle at `x`), and adds `f(x) · L_e(y) / p` times the power heuristic's weight when
//!    `y` is visible from `x` and faces it;
//! 4. samples the BSDF for the next direction and multiplies the path's throughput by the
//!    sample's weight `f cos / p`;
//! 5. from `rr_depth` segments on, continues with probability `q = min(max throughput,
//!    0.95)` and divides the throughput by `q` (Russian roulette, unbiased).
//!
//! Path length counts segments: `max_depth = 1` shows the emitters seen directly, 2 adds
//! direct lighting, as in Mitsuba. Materials are one-sided: a path that reaches the back of
//! a surface ends there, and emitters emit from their front only.

use crate::geometry::RenderGeometry;
use luxel_accel::{
    spawn_ray, spawn_ray_between, Accel, Primitives, Ray, RayQuery, SurfaceHit, Triangles, WideBvh,
};
use luxel_math::sampling::sample_uniform_triangle;
use luxel_math::{Frame, Point2, Point3, Rgb, Rng, Vector3};
use luxel_scene::PathSettings;

/// A scene ready to trace: its geometry, the triangles and their BVH.
#[derive(Debug)]
pub struct Tracer<'g> {
    pub(crate) geometry: &'g RenderGeometry,
    pub(crate) tris: Triangles<'g>,
    pub(crate) bvh: WideBvh<Triangles<'g>>,
}

/// A point sampled on the emitters.
struct LightSample {
    hit: SurfaceHit,
    radiance: Rgb,
    /// Density per unit area.
    pdf_area: f32,
}

/// The power heuristic with exponent 2 for a sample from the strategy of density `a`
/// against one of density `b`.
#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 {
        a2 / (a2 + b2)
    } else {
        0.0
    }
}

impl Tracer<'_> {
    /// The radiance arriving at `origin` from direction `-dir` (`dir` a unit vector): one
    /// path-traced sample, drawing from `rng`; rays that meet nothing see `environment`.
    #[must_use]
    pub fn radiance(
        &self,
        origin: Point3,
        dir: Vector3,
        settings: PathSettings,
        environment: Option<Rgb>,
        rng: &mut Rng,
    ) -> Rgb {
        let g = self.geometry;
        let mut result = Rgb::BLACK;
        let mut throughput = Rgb::WHITE;
        let mut ray = Ray::new(origin, dir);
        // Density of the BSDF sample that made `ray` (none for the camera ray).
        let mut prev_pdf: Option<f32> = None;
        let mut prev_point = origin;
        let mut segments = 1u32;
        // The product of the relative indices of refraction crossed (for Russian roulette).
        let mut eta = 1.0f32;
        loop {
            let Some(hit) = self.bvh.closest_hit(&RayQuery::new(ray)) else {
                // Escaped: the environment, reached by BSDF sampling only (it is not sampled
                // directly), so with weight 1.
                if let Some(env) = environment {
                    result += throughput * env;
                }
                break;
            };
            let prim = hit.prim as usize;
            let Some(surface) = self.tris.surface(prim, hit.u, hit.v) else {
                break;
            };
            let n = surface.normal;
            let wi_world = -ray.dir.normalize();
            let cos_front = wi_world.dot_normal(n);
            // 1. Emission, from the front only.
            if let Some(le) = g.emission[prim] {
                if cos_front > 0.0 {
                    let weight = match prev_pdf {
                        None => 1.0,
                        Some(pdf_bsdf) => {
                            let d2 = prev_point.distance_squared(surface.point);
                            let pdf_light = d2 / (g.light_area() * cos_front);
                            power_heuristic(pdf_bsdf, pdf_light)
                        }
                    };
                    result += throughput * le * weight;
                }
            }
            // 2. Path length.
            if segments >= settings.max_depth {
                break;
            }
            let frame = Frame::from_normal(n);
            let wi = frame.to_local(wi_world);
            let material = g.material[prim];
            // 3. Emitter sampling (useless at a Dirac delta, and at the back of a one-sided
            // material, where eval is 0 anyway).
            let u_pick = rng.uniform_f32();
            let u_point = rng.uniform_2d();
            let light = if material.is_delta() || cos_front <= 0.0 {
                None
            } else {
                self.sample_light(u_pick, u_point)
            };
            if let Some(ls) = light {
                let to_light = ls.hit.point - surface.point;
                let d2 = to_light.length_squared();
                if d2 > 0.0 {
                    let w_world = to_light / d2.sqrt();
                    let cos_light = -w_world.dot_normal(ls.hit.normal);
                    let wo = frame.to_local(w_world);
                    if cos_light > 0.0 && wo.z > 0.0 {
                        let f = material.eval(wi, wo);
                        if f != Rgb::BLACK {
                            let shadow = spawn_ray_between(&surface, &ls.hit);
                            let q = RayQuery {
                                ray: shadow,
                                t_min: 0.0,
                                t_max: 1.0,
                            };
                            if self.bvh.any_hit(&q).is_none() {
                                let pdf_light = ls.pdf_area * d2 / cos_light;
                                let pdf_bsdf = material.pdf(wi, wo);
                                let weight = power_heuristic(pdf_light, pdf_bsdf);
                                result += throughput * f * ls.radiance * (weight / pdf_light);
                            }
                        }
                    }
                }
            }
            // 4. BSDF sampling.
            let u_lobe = rng.uniform_f32();
            let Some(bs) = material.sample(wi, u_lobe, rng.uniform_2d()) else {
                break;
            };
            throughput = throughput * bs.weight;
            eta *= bs.eta;
            let next = frame.from_local(bs.wo);
            ray = spawn_ray(&surface, next);
            // After a Dirac delta no other strategy could have found the next vertex: an
            // emitter hit there counts fully.
            prev_pdf = (!bs.delta).then_some(bs.pdf);
            prev_point = surface.point;
            // 5. Russian roulette.
            let u_rr = rng.uniform_f32();
            if segments >= settings.rr_depth {
                // Mitsuba's survival probability: the throughput with the radiance scaling of
                // refractions undone.
                let q = (throughput.r.max(throughput.g).max(throughput.b) * eta * eta).min(0.95);
                // q > 0 here (a black throughput ended the path), so u_rr >= q is a plain
                // comparison.
                if u_rr >= q {
                    break;
                }
                throughput *= 1.0 / q;
            }
            if throughput == Rgb::BLACK {
                break;
            }
            segments += 1;
        }
        result
    }

    /// A point on the emitters: a triangle in proportion to its area (`u_pick`), then a
    /// uniform point on it (`u_point`).
    fn sample_light(&self, u_pick: f32, u_point: Point2) -> Option<LightSample> {
        let g = self.geometry;
        let total = g.light_area();
        if g.lights.is_empty() || total <= 0.0 {
            return None;
        }
        let target = u_pick * total;
        let i = g
            .light_cdf
            .partition_point(|&c| c <= target)
            .min(g.lights.len() - 1);
        let tri = g.lights[i] as usize;
        let [_, b1, b2] = sample_uniform_triangle(u_point);
        let hit = self.tris.surface(tri, b1, b2)?;
        Some(LightSample {
            hit,
            radiance: g.emission[tri]?,
            pdf_area: 1.0 / total,
        })
    }
}
