//! An ideal mirror (Mitsuba's `conductor` with its default, a perfect reflector, scaled by
//! `specular_reflectance`).
//!
//! Light arriving from `wi` leaves only in the mirror direction `(-wi.x, -wi.y, wi.z)`, scaled
//! by the reflectance. The BSDF is a Dirac delta: [`super::Material::eval`] and
//! [`super::Material::pdf`] are 0 for every pair of directions, and only [`Mirror::sample`]
//! finds the reflection (weight = the reflectance). One-sided: nothing is reflected from below the surface.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `reflectance` | 1 (white) | linear RGB scale of the reflection, each channel finite and `>= 0` |

use super::BsdfSample;
use luxel_math::{Rgb, Vector3};

/// An ideal mirror. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Scale of the reflected light.
    pub reflectance: Rgb,
}

impl Default for Mirror {
    fn default() -> Self {
        Self {
            reflectance: Rgb::WHITE,
        }
    }
}

impl Mirror {
    pub(crate) fn check(&self) -> Result<(), String> {
        super::check_colour("mirror reflectance", self.reflectance)
    }

    /// The mirror direction of `wi` about the normal, with the reflectance as weight; `None`
    /// below the surface or for a direction that is not finite.
    #[must_use]
    pub fn sample(&self, wi: Vector3) -> Option<BsdfSample> {
        if !(wi.z > 0.0 && wi.is_finite()) {
            return None;
        }
        Some(BsdfSample {
            wo: Vector3::new(-wi.x, -wi.y, wi.z),
            weight: self.reflectance,
            pdf: 0.0,
            delta: true,
            eta: 1.0,
        })
    }
}
