//! The path tracer (Mitsuba 3's `path` integrator, written from its description).
//!
//! From the camera, a path bounces from surface to surface. At each vertex `x` it
//!
//! 1. adds the radiance `x` emits towards the previous vertex, weighted by multiple
//!    importance sampling against emitter sampling (the power heuristic; weight 1 for the
//!    camera ray and after a Dirac delta), when `x` lies on the front of an area light;
//! 2. stops if the path has `max_depth` segments;
//! 3. samples one emitter (see [`crate::lights`]) and adds `f(x) · L_e / p` times the power
//!    heuristic's weight (1 for point and directional lights) when the light is visible;
//! 4. samples the BSDF for the next direction and multiplies the path's throughput by the
//!    sample's weight `f cos / p`;
//! 5. from `rr_depth` segments on, continues with probability `q = min(max throughput ·
//!    η², 0.95)` and divides the throughput by `q` (Russian roulette, unbiased).
//!
//! A path that leaves the scene sees the environment, weighted against the environment's
//! own sampling. Path length counts segments: `max_depth = 1` shows the emitters seen
//! directly, 2 adds direct lighting, as in Mitsuba. Materials are one-sided unless their
//! shape is `two_sided`: a path that reaches the back of a one-sided surface gets nothing
//! there, and emitters emit from their front only.

use crate::geometry::{RenderGeometry, ShapeInfo};
use luxel_accel::{
    spawn_ray, Accel, Primitives, Ray, RayQuery, Shapes, SurfaceHit, Triangles, WideBvh,
};
use luxel_math::{Frame, Normal3, Point3, Rgb, Rng, Vector3};
use luxel_scene::{Material, PathSettings};

/// A scene ready to trace: its geometry, the triangles and analytic shapes and their BVHs.
#[derive(Debug)]
pub struct Tracer<'g> {
    pub(crate) geometry: &'g RenderGeometry,
    pub(crate) tris: Triangles<'g>,
    pub(crate) bvh: WideBvh<Triangles<'g>>,
    pub(crate) shapes: Shapes<'g>,
    pub(crate) shape_bvh: Option<WideBvh<Shapes<'g>>>,
}

/// A ray's closest hit, with what shading needs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interaction {
    /// The hit point and its error; `normal` is the geometric normal of the front side.
    pub hit: SurfaceHit,
    /// The shading normal, on the front side.
    pub shading: Normal3,
    /// The scene shape hit.
    pub shape: u32,
    /// The ray parameter of the hit.
    pub t: f32,
}

/// The power heuristic with exponent 2 for a sample from the strategy of density `a`
/// against one of density `b`.
#[inline]
pub(crate) fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 {
        a2 / (a2 + b2)
    } else {
        0.0
    }
}

impl Tracer<'_> {
    /// The closest hit of `ray` within `[0, t_max]`.
    pub(crate) fn intersect(&self, ray: Ray, t_max: f32) -> Option<Interaction> {
        let q = RayQuery {
            ray,
            t_min: 0.0,
            t_max,
        };
        let tri = self.bvh.closest_hit(&q);
        if let Some(sb) = &self.shape_bvh {
            let q2 = RayQuery {
                t_max: tri.map_or(t_max, |h| h.t),
                ..q
            };
            if let Some(h) = sb.closest_hit(&q2) {
                if tri.is_none_or(|t| h.t < t.t) {
                    let i = h.prim as usize;
                    let mut hit = self.shapes.surface(i, h.u, h.v)?;
                    let shape = self.geometry.analytic_shape[i];
                    if self.geometry.shapes[shape as usize].inward {
                        hit.normal = -hit.normal;
                    }
                    return Some(Interaction {
                        hit,
                        shading: hit.normal,
                        shape,
                        t: h.t,
                    });
                }
            }
        }
        let h = tri?;
        let prim = h.prim as usize;
        let mut hit = self.tris.surface(prim, h.u, h.v)?;
        let g = self.geometry;
        let shape = g.tri_shape[prim];
        let mut shading = hit.normal;
        if g.shapes[shape as usize].smooth {
            let [a, b, c] = g.indices[prim];
            let (w1, w2) = (h.u, h.v);
            let w0 = 1.0 - w1 - w2;
            let [na, nb, nc] = [a, b, c].map(|i| g.normals[i as usize]);
            let n = Vector3::new(
                w0 * na.x + w1 * nb.x + w2 * nc.x,
                w0 * na.y + w1 * nb.y + w2 * nc.y,
                w0 * na.z + w1 * nb.z + w2 * nc.z,
            );
            if let Some(n) = n.try_normalize() {
                shading = Normal3::new(n.x, n.y, n.z);
                // The shading normal decides the front (as in pbrt-v4).
                if shading.dot_vector(hit.normal.to_vector()) < 0.0 {
                    hit.normal = -hit.normal;
                }
            }
        }
        Some(Interaction {
            hit,
            shading,
            shape,
            t: h.t,
        })
    }

    /// Whether anything meets `ray` within `[0, t_max]`.
    pub(crate) fn occluded(&self, ray: Ray, t_max: f32) -> bool {
        let q = RayQuery {
            ray,
            t_min: 0.0,
            t_max,
        };
        self.bvh.any_hit(&q).is_some()
            || self
                .shape_bvh
                .as_ref()
                .is_some_and(|b| b.any_hit(&q).is_some())
    }

    /// The shading frame at `it` for `material`: around the shading normal, its `x` axis
    /// along the shape's tangent for an anisotropic material (so that `alpha_u` runs along
    /// it), arbitrary (and cheaper) otherwise.
    #[inline]
    pub(crate) fn shading_frame(
        &self,
        it: &Interaction,
        info: &ShapeInfo,
        material: &Material,
    ) -> Frame {
        if is_anisotropic(material) {
            let n = it.shading.to_vector();
            let t = match info.sphere_center {
                Some(c) => info.tangent.cross(it.hit.point - c),
                None => info.tangent,
            };
            let mut x = t - n * t.dot(n);
            if x.length_squared() < 1e-12 * t.length_squared().max(1e-30) {
                // Along the normal: any other axis.
                let other = if n.x.abs() < 0.9 {
                    Vector3::X
                } else {
                    Vector3::Y
                };
                x = other - n * other.dot(n);
            }
            if let Some(x) = x.try_normalize() {
                return Frame::from_xz(x, n);
            }
        }
        Frame::from_normal(it.shading)
    }

    /// What shading at `it` needs, seen from the unit direction `wi_world` (towards the
    /// previous vertex): the material, the shading frame and `wi` in it. The back of a
    /// two-sided shape is turned to face `wi_world` first.
    #[inline]
    pub(crate) fn shade(
        &self,
        it: &mut Interaction,
        info: &ShapeInfo,
        wi_world: Vector3,
    ) -> (&Material, Frame, Vector3) {
        if info.two_sided && wi_world.dot_normal(it.hit.normal) < 0.0 {
            it.hit.normal = -it.hit.normal;
            it.shading = -it.shading;
        }
        let material = self.material(info);
        let frame = self.shading_frame(it, info, material);
        (material, frame, frame.to_local(wi_world))
    }

    /// The shape's information.
    pub(crate) fn shape(&self, shape: u32) -> &ShapeInfo {
        &self.geometry.shapes[shape as usize]
    }

    /// The material of a shape.
    pub(crate) fn material(&self, info: &ShapeInfo) -> &Material {
        &self.geometry.materials[info.material as usize]
    }

    /// The radiance arriving at `origin` from direction `-dir` (`dir` a unit vector): one
    /// path-traced sample, drawing from `rng`.
    #[must_use]
    pub fn radiance(
        &self,
        origin: Point3,
        dir: Vector3,
        settings: PathSettings,
        rng: &mut Rng,
    ) -> Rgb {
        let g = self.geometry;
        let mut result = Rgb::BLACK;
        let mut throughput = Rgb::WHITE;
        let mut ray = Ray::new(origin, dir);
        // Density of the BSDF sample that made `ray` (none for the camera ray and after a
        // Dirac delta).
        let mut prev_pdf: Option<f32> = None;
        let mut prev_point = origin;
        let mut segments = 1u32;
        // The product of the relative indices of refraction crossed (for Russian roulette).
        let mut eta = 1.0f32;
        loop {
            let Some(mut it) = self.intersect(ray, f32::INFINITY) else {
                if let Some((env, _)) = g.environment {
                    let weight =
                        prev_pdf.map_or(1.0, |p| power_heuristic(p, self.environment_pdf()));
                    result += throughput * env * weight;
                }
                break;
            };
            let info = *self.shape(it.shape);
            let wi_world = -ray.dir.normalize();
            let cos_front = wi_world.dot_normal(it.hit.normal);
            // 1. Emission, from the front only.
            if let Some(le) = info.emission {
                if cos_front > 0.0 {
                    let weight = match (prev_pdf, info.emitter) {
                        (Some(pdf_bsdf), Some(e)) => {
                            power_heuristic(pdf_bsdf, self.emitter_pdf(e, prev_point, &it.hit))
                        }
                        _ => 1.0,
                    };
                    result += throughput * le * weight;
                }
            }
            // 2. Path length.
            if segments >= settings.max_depth {
                break;
            }
            let (material, frame, wi) = self.shade(&mut it, &info, wi_world);
            // 3. Emitter sampling (useless at a Dirac delta).
            let u_pick = rng.uniform_f32();
            let u_point = rng.uniform_2d();
            if !material.is_delta() {
                if let Some(ls) = self.sample_emitter(&it.hit, u_pick, u_point) {
                    let wo = frame.to_local(ls.wi);
                    let f = material.eval(wi, wo);
                    if f != Rgb::BLACK && !self.occluded(ls.shadow, ls.t_max) {
                        let weight = if ls.delta {
                            1.0
                        } else {
                            power_heuristic(ls.pdf, material.pdf(wi, wo))
                        };
                        result += throughput * f * ls.radiance * (weight / ls.pdf);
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
            ray = spawn_ray(&it.hit, next);
            prev_pdf = (!bs.delta).then_some(bs.pdf);
            prev_point = it.hit.point;
            // 5. Russian roulette.
            let u_rr = rng.uniform_f32();
            if segments >= settings.rr_depth {
                // Mitsuba's survival probability: the throughput with the radiance scaling of
                // refractions undone.
                let q = (throughput.r.max(throughput.g).max(throughput.b) * eta * eta).min(0.95);
                if u_rr >= q {
                    break;
                }
                throughput *= 1.0 / q;
            }
            if throughput == Rgb::BLACK || !throughput.is_finite() {
                break;
            }
            segments += 1;
        }
        result
    }
}

/// Whether a material's roughness differs along its two tangent axes.
fn is_anisotropic(m: &Material) -> bool {
    match m {
        Material::RoughConductor(r) => r.microfacet.alpha_u != r.microfacet.alpha_v,
        Material::RoughDielectric(r) => r.microfacet.alpha_u != r.microfacet.alpha_v,
        _ => false,
    }
}
