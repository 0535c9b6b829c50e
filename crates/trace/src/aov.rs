//! Debug images ("arbitrary output variables"): what the first hit of each camera ray is,
//! rather than the light that reaches it. See [`crate::Mode`].

use crate::path::Tracer;
use crate::Mode;
use luxel_accel::{spawn_ray, Accel, Primitives, Ray, RayQuery};
use luxel_math::sampling::sample_cosine_hemisphere;
use luxel_math::{Frame, Point3, Rgb, Rng, Vector3};
use luxel_scene::Material;

impl Tracer<'_> {
    /// One sample of the debug image `mode` (not [`Mode::Path`], which is
    /// [`Tracer::radiance`]) for the camera ray from `origin` along the unit `dir`.
    #[must_use]
    pub fn aov(&self, origin: Point3, dir: Vector3, mode: Mode, rng: &mut Rng) -> Rgb {
        let ray = Ray::new(origin, dir);
        let Some(hit) = self.bvh.closest_hit(&RayQuery::new(ray)) else {
            return Rgb::BLACK;
        };
        let prim = hit.prim as usize;
        let Some(surface) = self.tris.surface(prim, hit.u, hit.v) else {
            return Rgb::BLACK;
        };
        let n = surface.normal;
        match mode {
            Mode::Path => Rgb::BLACK,
            Mode::Normals => Rgb::new(n.x, n.y, n.z),
            Mode::Depth => Rgb::splat(hit.t * dir.length()),
            Mode::Albedo => match self.geometry.material[prim] {
                Material::Diffuse(d) => d.reflectance,
                Material::Mirror(m) => m.reflectance,
                Material::Dielectric(_) => Rgb::WHITE,
            },
            Mode::Ao => {
                // Above the side the camera sees.
                let facing = if (-dir).dot_normal(n) >= 0.0 { n } else { -n };
                let frame = Frame::from_normal(facing);
                let w = frame.from_local(sample_cosine_hemisphere(rng.uniform_2d()));
                let mut s = surface;
                s.normal = facing;
                let probe = RayQuery::new(spawn_ray(&s, w));
                if self.bvh.any_hit(&probe).is_none() {
                    Rgb::WHITE
                } else {
                    Rgb::BLACK
                }
            }
        }
    }
}
