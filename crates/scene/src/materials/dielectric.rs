//! An ideal dielectric: smooth glass or water (Mitsuba's `dielectric`).
//!
//! At the boundary between the outside (index `ext_ior`) and the inside (`int_ior`), light
//! is reflected with the exact unpolarized Fresnel reflectance `F` and refracted by Snell's
//! law `η_i sin θ_i = η_t sin θ_t` with probability `1 - F`; beyond the critical angle (from
//! the denser side) all of it is reflected (total internal reflection). Sampling picks
//! reflection with probability `F`, so both outcomes have weight 1, times `(η_i / η_t)²` for
//! a refraction (radiance is compressed into the smaller solid angle of the denser side).
//! Both sides of the surface are handled: the normal points to the outside. The BSDF is a
//! pair of Dirac deltas: `eval` and `pdf` are 0 everywhere; only `sample` finds the two
//! directions.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `int_ior` | 1.5046 (BK7 glass) | index of refraction inside, finite, `> 0` |
//! | `ext_ior` | 1.000277 (air) | index of refraction outside, finite, `> 0` |
//! | `fresnel` | `Exact` | [`FresnelModel::Exact`], or [`FresnelModel::Schlick`] (`F0 + (1 − F0)(1 − cos θ)⁵` with the cosine on the less dense side, 1 beyond the critical angle) |
//! | `specular_reflectance`, `specular_transmittance` | 1 | not yet: always 1 (lossless) |

use super::fresnel::{dielectric64, narrow, FresnelModel};
use super::BsdfSample;
use luxel_math::{Rgb, Vector3};

/// An ideal dielectric boundary. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// Index of refraction inside.
    pub int_ior: f32,
    /// Index of refraction outside.
    pub ext_ior: f32,
    /// Exact Fresnel equations or Schlick's approximation.
    pub fresnel: FresnelModel,
}

impl Default for Dielectric {
    fn default() -> Self {
        Self {
            int_ior: 1.5046,
            ext_ior: 1.000_277,
            fresnel: FresnelModel::Exact,
        }
    }
}

/// The exact unpolarized Fresnel reflectance of a dielectric boundary for a direction whose
/// cosine with the normal is `cos_i` (positive outside), with `eta = η_inside / η_outside`:
/// `(F, cos_t, eta_ti)` with `cos_t` the refracted direction's cosine (opposite in sign to
/// `cos_i`, 0 under total internal reflection, where `F = 1`) and `eta_ti = η_i / η_t`.
#[must_use]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> (f32, f32, f32) {
    let (f, cos_t, eta_ti) = dielectric64(f64::from(cos_i), f64::from(eta));
    (narrow(f), narrow(cos_t), narrow(eta_ti))
}

impl Dielectric {
    pub(crate) fn check(&self) -> Result<(), String> {
        for (name, v) in [("int_ior", self.int_ior), ("ext_ior", self.ext_ior)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("dielectric {name} {v} must be finite and > 0"));
            }
        }
        Ok(())
    }

    /// The relative index `η_inside / η_outside`.
    #[must_use]
    pub fn eta(&self) -> f32 {
        self.int_ior / self.ext_ior
    }

    /// Reflection with probability `F` (the uniform number `u`), else refraction; `None`
    /// for a direction that is not finite.
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: f32) -> Option<BsdfSample> {
        if !wi.is_finite() {
            return None;
        }
        let (f, cos_t, eta_ti) = self.fresnel.dielectric(wi.z, self.eta());
        if u < f {
            return Some(BsdfSample {
                wo: Vector3::new(-wi.x, -wi.y, wi.z),
                weight: Rgb::WHITE,
                pdf: 0.0,
                delta: true,
                eta: 1.0,
            });
        }
        let wo = Vector3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_t);
        Some(BsdfSample {
            wo,
            weight: Rgb::splat(eta_ti * eta_ti),
            pdf: 0.0,
            delta: true,
            eta: 1.0 / eta_ti,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_reflects_the_squared_ratio() {
        let (f, cos_t, _) = fresnel_dielectric(1.0, 1.5);
        assert!((f - 0.04).abs() < 1e-6, "{f}");
        assert!((cos_t + 1.0).abs() < 1e-6);
        // The same from inside.
        let (f, cos_t, _) = fresnel_dielectric(-1.0, 1.5);
        assert!((f - 0.04).abs() < 1e-6);
        assert!((cos_t - 1.0).abs() < 1e-6);
    }

    #[test]
    fn beyond_the_critical_angle_from_inside_all_is_reflected() {
        let critical = (1.0f32 / 1.5).asin();
        let just_beyond = -(critical + 0.01).cos();
        assert_eq!(fresnel_dielectric(just_beyond, 1.5).0, 1.0);
        let just_within = -(critical - 0.01).cos();
        assert!(fresnel_dielectric(just_within, 1.5).0 < 1.0);
        // Grazing from outside: everything reflected in the limit.
        assert!(fresnel_dielectric(1e-4, 1.5).0 > 0.99);
    }

    #[test]
    fn refraction_obeys_snells_law_and_weights_by_the_squared_index_ratio() {
        let d = Dielectric::default();
        let eta = d.eta();
        for k in 1..20 {
            let theta = k as f32 * 0.07;
            let wi = Vector3::new(theta.sin(), 0.0, theta.cos());
            // u = 1 never reflects (F < 1 here).
            let s = d.sample(wi, 0.999_999).unwrap();
            assert!(s.wo.z < 0.0, "refracted into the inside");
            let sin_t = (s.wo.x * s.wo.x + s.wo.y * s.wo.y).sqrt();
            assert!((theta.sin() - eta * sin_t).abs() < 1e-5, "Snell");
            assert!((s.wo.length() - 1.0).abs() < 1e-5, "unit");
            assert!((s.weight.r - 1.0 / (eta * eta)).abs() < 1e-6);
            let r = d.sample(wi, 0.0).unwrap();
            assert_eq!(r.wo, Vector3::new(-wi.x, -wi.y, wi.z));
        }
    }
}
