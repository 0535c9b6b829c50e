//! Debug images ("arbitrary output variables"): what the first hit of each camera ray is,
//! rather than the light that reaches it. See [`crate::Mode`].

use crate::path::Tracer;
use crate::Mode;
use luxel_accel::{spawn_ray, Ray};
use luxel_math::sampling::sample_cosine_hemisphere;
use luxel_math::{Frame, Point3, Rgb, Rng, Vector3};

impl Tracer<'_> {
    /// One sample of the debug image `mode` (not [`Mode::Scene`], which is the scene's
    /// integrator) for the camera ray from `origin` along the unit `dir`.
    #[must_use]
    pub fn aov(&self, origin: Point3, dir: Vector3, mode: Mode, rng: &mut Rng) -> Rgb {
        let Some(it) = self.intersect(Ray::new(origin, dir), f32::INFINITY) else {
            return Rgb::BLACK;
        };
        let n = it.hit.normal;
        match mode {
            Mode::Scene => Rgb::BLACK,
            Mode::Normals => Rgb::new(n.x, n.y, n.z),
            Mode::Depth => Rgb::splat(it.t * dir.length()),
            Mode::Albedo => self.material(self.shape(it.shape)).albedo(),
            Mode::Ao => {
                // Above the side the camera sees.
                let facing = if (-dir).dot_normal(n) >= 0.0 { n } else { -n };
                let frame = Frame::from_normal(facing);
                let w = frame.from_local(sample_cosine_hemisphere(rng.uniform_2d()));
                let mut s = it.hit;
                s.normal = facing;
                if self.occluded(spawn_ray(&s, w), f32::INFINITY) {
                    Rgb::BLACK
                } else {
                    Rgb::WHITE
                }
            }
        }
    }
}
