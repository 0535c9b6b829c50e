//! Emitters and how the integrators sample them.
//!
//! Every emitter is one entry: an area light per emitting shape, each point and directional
//! light, and the constant environment. A light sample first picks an emitter uniformly (as
//! Mitsuba 3 does), then a point or direction on it:
//!
//! - triangles (rectangles, cubes, meshes): a triangle in proportion to its area, then a
//!   uniform point on it: density `1 / A` per unit area, converted to solid angle at the
//!   shading point `x` by `dω = dA cos θ′ / |x′ − x|²`;
//! - rectangles (whose `to_world` keeps right angles): uniformly in the solid angle they
//!   subtend (Ureña, Fajardo and King 2013), density `1 / Ω`, falling back to area sampling
//!   where `Ω` is too small to compute accurately;
//! - spheres: uniformly in the cone of directions they subtend from outside (density
//!   `1 / (2π (1 − cos θ_max))`), by area from inside;
//! - disks: by area;
//! - point lights: their one point, `I / d²`; directional lights: their one direction;
//! - the environment: a uniform direction on the sphere, density `1 / 4π`.
//!
//! Area lights emit from their front side only.

use crate::path::Tracer;
use luxel_accel::float::gamma;
use luxel_accel::{spawn_ray, spawn_ray_between, spawn_ray_to, Ray, SurfaceHit};
use luxel_math::sampling::{
    sample_uniform_disk_concentric, sample_uniform_sphere, sample_uniform_triangle,
};
use luxel_math::{Frame, Normal3, Point2, Point3, Rgb, Vector3};
use std::f32::consts::{PI, TAU};

/// How points are drawn on an area light.
#[derive(Clone, Copy, Debug)]
pub(crate) enum AreaSampler {
    /// Triangles `light_tris[first..end]` of the geometry, of total area `area`.
    Triangles { first: u32, end: u32, area: f32 },
    /// A rectangle `corner + s·ex + t·ey`, `(s, t)` in `[0, 1]²`, with right angles, whose
    /// front faces `normal`, made of triangles `light_tris[first..end]` (used where the
    /// solid angle is too small to sample).
    Rectangle {
        corner: Point3,
        ex: Vector3,
        ey: Vector3,
        normal: Vector3,
        first: u32,
        end: u32,
        area: f32,
    },
    /// An analytic sphere; its front faces inward if `inward`.
    Sphere {
        center: Point3,
        radius: f32,
        inward: bool,
    },
    /// An analytic disk facing `normal`.
    Disk {
        center: Point3,
        normal: Normal3,
        radius: f32,
    },
}

impl AreaSampler {
    /// The light's area.
    pub(crate) fn area(&self) -> f32 {
        match *self {
            AreaSampler::Triangles { area, .. } | AreaSampler::Rectangle { area, .. } => area,
            AreaSampler::Sphere { radius, .. } => 4.0 * PI * radius * radius,
            AreaSampler::Disk { radius, .. } => PI * radius * radius,
        }
    }
}

/// One emitter.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Emitter {
    /// An emitting shape.
    Area { radiance: Rgb, sampler: AreaSampler },
    /// A point light.
    Point { position: Point3, intensity: Rgb },
    /// A directional light, arriving from the unit direction `to_light`.
    Directional { to_light: Vector3, irradiance: Rgb },
    /// The constant environment.
    Environment { radiance: Rgb },
}

/// A sampled light contribution at a shading point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightSample {
    /// Unit direction from the shading point towards the light.
    pub wi: Vector3,
    /// The radiance arriving along `wi` (for point and directional lights the irradiance
    /// `I / d²` or `E`, to be divided by `pdf` like the others).
    pub radiance: Rgb,
    /// The density of `wi` per unit solid angle, times the probability of picking the
    /// emitter; for a point or directional light only that probability.
    pub pdf: f32,
    /// A point or directional light, which no BSDF sample can hit.
    pub delta: bool,
    /// The visibility test: the light is seen if nothing meets `shadow` within `[0, t_max]`.
    pub shadow: Ray,
    pub t_max: f32,
}

/// Below this solid angle (steradians) a rectangle is sampled by area: the spherical
/// rectangle's formulas lose their precision to cancellation.
const MIN_RECT_SOLID_ANGLE: f32 = 1e-3;

/// Surface data of a point sampled on an analytic shape, with a conservative error bound.
fn analytic_hit(point: Point3, normal: Normal3, scale: f32) -> SurfaceHit {
    let e = (point.x.abs().max(point.y.abs()).max(point.z.abs()) + scale) * 8.0 * f32::EPSILON;
    SurfaceHit {
        point,
        error: Vector3::splat(e),
        normal,
        uv: Point2::new(0.0, 0.0),
    }
}

/// The spherical rectangle seen from `o` (Ureña et al. 2013), in the rectangle's frame.
struct SphericalRect {
    o: Point3,
    x: Vector3,
    y: Vector3,
    z: Vector3,
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    b0: f32,
    b1: f32,
    k: f32,
    solid_angle: f32,
}

impl SphericalRect {
    fn new(o: Point3, corner: Point3, ex: Vector3, ey: Vector3) -> Option<Self> {
        let (exl, eyl) = (ex.length(), ey.length());
        let x = ex / exl;
        let y = ey / eyl;
        let mut z = x.cross(y);
        let d = corner - o;
        let x0 = d.dot(x);
        let y0 = d.dot(y);
        let mut z0 = d.dot(z);
        if z0 > 0.0 {
            z0 = -z0;
            z = -z;
        }
        if z0 == 0.0 {
            return None;
        }
        let (x1, y1) = (x0 + exl, y0 + eyl);
        let v00 = Vector3::new(x0, y0, z0);
        let v01 = Vector3::new(x0, y1, z0);
        let v10 = Vector3::new(x1, y0, z0);
        let v11 = Vector3::new(x1, y1, z0);
        let n0 = v00.cross(v10).try_normalize()?;
        let n1 = v10.cross(v11).try_normalize()?;
        let n2 = v11.cross(v01).try_normalize()?;
        let n3 = v01.cross(v00).try_normalize()?;
        let angle = |a: Vector3, b: Vector3| (-a.dot(b)).clamp(-1.0, 1.0).acos();
        let g0 = angle(n0, n1);
        let g1 = angle(n1, n2);
        let g2 = angle(n2, n3);
        let g3 = angle(n3, n0);
        let k = TAU - g2 - g3;
        let solid_angle = g0 + g1 - k;
        (solid_angle.is_finite() && solid_angle >= MIN_RECT_SOLID_ANGLE).then_some(Self {
            o,
            x,
            y,
            z,
            x0,
            x1,
            y0,
            y1,
            z0,
            b0: n0.z,
            b1: n2.z,
            k,
            solid_angle,
        })
    }

    /// The point of the rectangle in the direction of the uniform sample `u`.
    fn sample(&self, u: Point2) -> Point3 {
        let au = u.x * self.solid_angle + self.k;
        let fu = (au.cos() * self.b0 - self.b1) / au.sin();
        let cu = (1.0 / (fu * fu + self.b0 * self.b0).sqrt())
            .copysign(fu)
            .clamp(-1.0, 1.0);
        let xu = (-(cu * self.z0) / (1.0 - cu * cu).max(1e-12).sqrt()).clamp(self.x0, self.x1);
        let d = (xu * xu + self.z0 * self.z0).sqrt();
        let h0 = self.y0 / (d * d + self.y0 * self.y0).sqrt();
        let h1 = self.y1 / (d * d + self.y1 * self.y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-6 {
            (hv * d / (1.0 - hv2).sqrt()).clamp(self.y0, self.y1)
        } else {
            self.y1
        };
        self.o + self.x * xu + self.y * yv + self.z * self.z0
    }
}

impl Tracer<'_> {
    /// The probability of picking any one emitter.
    #[inline]
    fn pick_probability(&self) -> f32 {
        1.0 / self.geometry.emitters.len() as f32
    }

    /// A light sample for the shading point `at` from the uniform numbers `u_pick` (the
    /// emitter, then a triangle) and `u` (a point or direction), or `None` where the
    /// sampled light cannot reach `at` (behind it, or of zero density).
    pub(crate) fn sample_emitter(
        &self,
        at: &SurfaceHit,
        u_pick: f32,
        u: Point2,
    ) -> Option<LightSample> {
        let g = self.geometry;
        let n = g.emitters.len();
        if n == 0 {
            return None;
        }
        let scaled = u_pick * n as f32;
        let index = (scaled as usize).min(n - 1);
        let u_rest = (scaled - index as f32).clamp(0.0, 1.0);
        self.sample_one_emitter(index, self.pick_probability(), at, u_rest, u)
    }

    /// A light sample of emitter `index`, picked with probability `pick`; see
    /// [`Self::sample_emitter`].
    pub(crate) fn sample_one_emitter(
        &self,
        index: usize,
        pick: f32,
        at: &SurfaceHit,
        u_rest: f32,
        u: Point2,
    ) -> Option<LightSample> {
        match *self.geometry.emitters.get(index)? {
            Emitter::Point {
                position,
                intensity,
            } => {
                let to = position - at.point;
                let d2 = to.length_squared();
                if !(d2 > 0.0 && d2.is_finite()) {
                    return None;
                }
                Some(LightSample {
                    wi: to / d2.sqrt(),
                    radiance: intensity * (1.0 / d2),
                    pdf: pick,
                    delta: true,
                    shadow: spawn_ray_to(at, position),
                    t_max: 1.0 - f32::EPSILON,
                })
            }
            Emitter::Directional {
                to_light,
                irradiance,
            } => Some(LightSample {
                wi: to_light,
                radiance: irradiance,
                pdf: pick,
                delta: true,
                shadow: spawn_ray(at, to_light),
                t_max: f32::INFINITY,
            }),
            Emitter::Environment { radiance } => {
                let wi = sample_uniform_sphere(u);
                Some(LightSample {
                    wi,
                    radiance,
                    pdf: pick / (4.0 * PI),
                    delta: false,
                    shadow: spawn_ray(at, wi),
                    t_max: f32::INFINITY,
                })
            }
            Emitter::Area {
                radiance, sampler, ..
            } => {
                let (target, pdf_sa) = self.sample_area(&sampler, at.point, u_rest, u)?;
                let to = target.point - at.point;
                let d2 = to.length_squared();
                if !(d2 > 0.0 && d2.is_finite() && pdf_sa > 0.0 && pdf_sa.is_finite()) {
                    return None;
                }
                let wi = to / d2.sqrt();
                // Front side only.
                if wi.dot_normal(target.normal) >= 0.0 {
                    return None;
                }
                Some(LightSample {
                    wi,
                    radiance,
                    pdf: pick * pdf_sa,
                    delta: false,
                    shadow: spawn_ray_between(at, &target),
                    t_max: 1.0,
                })
            }
        }
    }

    /// A point on an area light seen from `from`, with its front normal, and the density of
    /// its direction per unit solid angle.
    fn sample_area(
        &self,
        sampler: &AreaSampler,
        from: Point3,
        u_pick: f32,
        u: Point2,
    ) -> Option<(SurfaceHit, f32)> {
        let by_area = |hit: SurfaceHit, area: f32| {
            let to = hit.point - from;
            let d2 = to.length_squared();
            let cos = (to.dot_normal(hit.normal) / d2.sqrt()).abs();
            (hit, d2 / (area * cos))
        };
        match *sampler {
            AreaSampler::Triangles { first, end, area } => {
                let hit = self.sample_triangles(first, end, area, u_pick, u)?;
                Some(by_area(hit, area))
            }
            AreaSampler::Rectangle {
                corner,
                ex,
                ey,
                normal,
                first,
                end,
                area,
            } => {
                if (from - corner).dot(normal) <= 0.0 {
                    // Behind the front: it cannot light `from`.
                    return None;
                }
                match SphericalRect::new(from, corner, ex, ey) {
                    Some(r) => {
                        let p = r.sample(u);
                        let n = Normal3::new(normal.x, normal.y, normal.z);
                        let hit = analytic_hit(p, n, ex.length() + ey.length());
                        Some((hit, 1.0 / r.solid_angle))
                    }
                    None => {
                        let hit = self.sample_triangles(first, end, area, u_pick, u)?;
                        Some(by_area(hit, area))
                    }
                }
            }
            AreaSampler::Sphere {
                center,
                radius,
                inward,
            } => {
                let to_center = center - from;
                let d2 = to_center.length_squared();
                let r2 = radius * radius;
                if inward || d2 <= r2 * 1.0001 {
                    // By area, uniformly over the sphere.
                    let w = sample_uniform_sphere(u);
                    let n = Normal3::new(w.x, w.y, w.z);
                    let p = center + w * radius;
                    let front = if inward { -n } else { n };
                    let hit = analytic_hit(p, front, radius);
                    return Some(by_area(hit, 4.0 * PI * r2));
                }
                // Uniformly in the cone (pbrt-v4's construction of the point from the angle).
                let sin2_max = r2 / d2;
                let sin_max = sin2_max.sqrt();
                let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
                let mut one_minus_cos_max = 1.0 - cos_max;
                let (cos_t, sin2_t) = if sin2_max < 0.000_685 {
                    // Small cones: avoid the cancellation in 1 - cos.
                    let s2 = sin2_max * u.x;
                    one_minus_cos_max = sin2_max / 2.0;
                    ((1.0 - s2).sqrt(), s2)
                } else {
                    let c = (1.0 - u.x) + u.x * cos_max;
                    (c, (1.0 - c * c).max(0.0))
                };
                let cos_alpha =
                    sin2_t / sin_max + cos_t * (1.0 - sin2_t / sin2_max).max(0.0).sqrt();
                let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
                let (sp, cp) = (TAU * u.y).sin_cos();
                let local = Vector3::new(sin_alpha * cp, sin_alpha * sp, cos_alpha);
                let frame = Frame::from_z(-to_center / d2.sqrt());
                let w = frame.from_local(local);
                let n = Normal3::new(w.x, w.y, w.z);
                let hit = analytic_hit(center + w * radius, n, radius);
                Some((hit, 1.0 / (TAU * one_minus_cos_max)))
            }
            AreaSampler::Disk {
                center,
                normal,
                radius,
            } => {
                let d = sample_uniform_disk_concentric(u);
                let frame = Frame::from_normal(normal);
                let p = center + frame.from_local(Vector3::new(d.x * radius, d.y * radius, 0.0));
                let hit = analytic_hit(p, normal, radius);
                Some(by_area(hit, PI * radius * radius))
            }
        }
    }

    /// A uniform point on the triangles `light_tris[first..end]` of total area `area`.
    fn sample_triangles(
        &self,
        first: u32,
        end: u32,
        area: f32,
        u_pick: f32,
        u: Point2,
    ) -> Option<SurfaceHit> {
        let g = self.geometry;
        let (first, end) = (first as usize, end as usize);
        let cdf = &g.light_cdf[first..end];
        let target = u_pick * area;
        let i = cdf.partition_point(|&c| c <= target).min(cdf.len() - 1);
        let t = g.light_tris[first + i];
        let [b0, b1, b2] = sample_uniform_triangle(u);
        let [p0, p1, p2] = t.corners;
        // As luxel-accel's triangle_surface, with the normal known.
        let (x0, x1, x2) = (b0 * p0.x, b1 * p1.x, b2 * p2.x);
        let (y0, y1, y2) = (b0 * p0.y, b1 * p1.y, b2 * p2.y);
        let (z0, z1, z2) = (b0 * p0.z, b1 * p1.z, b2 * p2.z);
        let g7 = gamma(7);
        let error = Vector3::new(
            g7 * (x0.abs() + x1.abs() + x2.abs()),
            g7 * (y0.abs() + y1.abs() + y2.abs()),
            g7 * (z0.abs() + z1.abs() + z2.abs()),
        );
        error.is_finite().then_some(SurfaceHit {
            point: Point3::new(x0 + x1 + x2, y0 + y1 + y2, z0 + z1 + z2),
            error,
            normal: t.normal,
            uv: Point2::new(b1, b2),
        })
    }

    /// The density per unit solid angle (times the pick probability) with which
    /// [`Self::sample_emitter`] would choose the point `hit` (with front normal `hit.normal`)
    /// on the area light `emitter` from `from`: for multiple importance sampling when a BSDF
    /// sample reaches an emitter.
    pub(crate) fn emitter_pdf(&self, emitter: u32, from: Point3, hit: &SurfaceHit) -> f32 {
        let g = self.geometry;
        let pick = self.pick_probability();
        let Some(&Emitter::Area { sampler, .. }) = g.emitters.get(emitter as usize) else {
            return 0.0;
        };
        let to = hit.point - from;
        let d2 = to.length_squared();
        let cos = (to.dot_normal(hit.normal) / d2.sqrt()).abs();
        let by_area = |area: f32| pick * d2 / (area * cos);
        match sampler {
            AreaSampler::Triangles { area, .. } => by_area(area),
            AreaSampler::Rectangle {
                corner,
                ex,
                ey,
                normal,
                area,
                ..
            } => {
                if (from - corner).dot(normal) <= 0.0 {
                    return 0.0;
                }
                match SphericalRect::new(from, corner, ex, ey) {
                    Some(r) => pick / r.solid_angle,
                    None => by_area(area),
                }
            }
            AreaSampler::Sphere {
                center,
                radius,
                inward,
            } => {
                let d2c = (center - from).length_squared();
                let r2 = radius * radius;
                if inward || d2c <= r2 * 1.0001 {
                    return by_area(4.0 * PI * r2);
                }
                let sin2_max = r2 / d2c;
                let one_minus_cos_max = if sin2_max < 0.000_685 {
                    sin2_max / 2.0
                } else {
                    1.0 - (1.0 - sin2_max).max(0.0).sqrt()
                };
                pick / (TAU * one_minus_cos_max)
            }
            AreaSampler::Disk { radius, .. } => by_area(PI * radius * radius),
        }
    }

    /// The density (times the pick probability) of the environment direction `w` under
    /// emitter sampling.
    pub(crate) fn environment_pdf(&self) -> f32 {
        self.pick_probability() / (4.0 * PI)
    }
}
