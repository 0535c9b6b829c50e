//! Lambertian diffuse reflection (Mitsuba's `diffuse`).
//!
//! The BSDF is `ρ / π` for both directions above the surface, 0 otherwise; `ρ` is the
//! reflectance (per channel, 0 to 1 for a physically plausible material). Directions are
//! sampled from the cosine-weighted hemisphere, density `cos θ_o / π`, so that a sample's
//! weight is `ρ` exactly.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `reflectance` | 0.5 grey | `ρ`, linear RGB, each channel finite and `>= 0` |

use super::BsdfSample;
use luxel_math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use luxel_math::{Point2, Rgb, Vector3};

/// Lambertian diffuse reflection. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse {
    /// The reflectance `ρ`.
    pub reflectance: Rgb,
}

impl Default for Diffuse {
    fn default() -> Self {
        Self {
            reflectance: Rgb::splat(0.5),
        }
    }
}

impl Diffuse {
    pub(crate) fn check(&self) -> Result<(), String> {
        super::check_colour("diffuse reflectance", self.reflectance)
    }

    /// `ρ / π · cos θ_o` above the surface, else black.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Rgb::BLACK;
        }
        self.reflectance * (wo.z * std::f32::consts::FRAC_1_PI)
    }

    /// `cos θ_o / π` above the surface, else 0.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        cosine_hemisphere_pdf(wo.z)
    }

    /// A cosine-distributed direction with weight `ρ`.
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: Point2) -> Option<BsdfSample> {
        if !super::positive(wi.z) {
            return None;
        }
        let wo = sample_cosine_hemisphere(u);
        let pdf = cosine_hemisphere_pdf(wo.z);
        (wo.z > 0.0 && pdf > 0.0).then_some(BsdfSample {
            wo,
            weight: self.reflectance,
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}
