//! A rough conductor: brushed or sand-blasted metal (Mitsuba's `roughconductor`).
//!
//! A microfacet BRDF (Cook and Torrance; Walter et al., *Microfacet Models for Refraction
//! through Rough Surfaces*, EGSR 2007) over the facet distribution of [`Microfacet`]:
//!
//! `f(wi, wo) = F(wi · m) G(wi, wo, m) D(m) / (4 cos θ_i cos θ_o)`, `m = (wi + wo) / |wi + wo|`,
//!
//! with `F` the conductor's Fresnel reflectance for its complex index `η + ik` (per RGB
//! channel; see [`super::Conductor`]), times `specular_reflectance`. Directions are sampled
//! by drawing a visible facet normal from `D_wi` and reflecting `wi` about it, so a sample
//! has the density `D_wi(m) / (4 |wo · m|)` and the weight `F · G1(wo, m) ·
//! specular_reflectance`; a reflection that leaves below the surface is lost (`sample`
//! returns `None`). One-sided: nothing is reflected from below the surface.
//!
//! Only single scattering between facets is modelled, so energy is lost, the more the
//! rougher the surface: light that would bounce between facets, or leave a steep facet
//! below the horizon, is dropped. A perfect reflector (`η = 0, k = 1`) at normal incidence
//! returns 99 % (GGX) and 100 % (Beckmann) of the light at `α = 0.1`, 88 % and 100 % at
//! `α = 0.3`, and 31 % and 46 % at `α = 1` (GGX's long tails lose more; Mitsuba's
//! `roughconductor` gives the same).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `microfacet` | GGX, `α = 0.1` | the facet distribution and its roughness `alpha_u`, `alpha_v`, see [`Microfacet`] (Mitsuba's default distribution is Beckmann) |
//! | `eta` | 0 | real part `η` of the complex index of refraction, linear RGB, each channel finite and `>= 0`; [`super::conductor::metal`] gives named metals |
//! | `k` | 1 | imaginary part `k`, linear RGB, each channel finite and `>= 0` (the default `η = 0, k = 1` reflects everything, Mitsuba's `none`) |
//! | `specular_reflectance` | 1 (white) | linear RGB scale of the reflection, each channel finite and `>= 0` |
//! | `fresnel` | `Exact` | [`FresnelModel::Exact`], or [`FresnelModel::Schlick`] with the exact `F0` |

use super::conductor::check_complex_ior;
use super::fresnel::{narrow, FresnelModel};
use super::microfacet::Microfacet;
use super::BsdfSample;
use luxel_math::{Point2, Rgb, Vector3, Vector3d};

/// A rough conductor. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughConductor {
    /// The facet distribution.
    pub microfacet: Microfacet,
    /// Real part of the complex index of refraction.
    pub eta: Rgb,
    /// Imaginary part of the complex index of refraction (absorption).
    pub k: Rgb,
    /// Scale of the reflected light.
    pub specular_reflectance: Rgb,
    /// Exact Fresnel equations or Schlick's approximation.
    pub fresnel: FresnelModel,
}

impl Default for RoughConductor {
    fn default() -> Self {
        Self {
            microfacet: Microfacet::default(),
            eta: Rgb::BLACK,
            k: Rgb::WHITE,
            specular_reflectance: Rgb::WHITE,
            fresnel: FresnelModel::Exact,
        }
    }
}

/// Each channel of `f` (per-channel factors in `f64`) times `s`, rounded; black unless all
/// are finite and non-negative.
pub(crate) fn scaled_rgb(f: [f64; 3], scale: Rgb, s: f64) -> Rgb {
    let sc = scale.to_array();
    let c: [f32; 3] = std::array::from_fn(|i| narrow(f[i] * f64::from(sc[i]) * s));
    let rgb = Rgb::from(c);
    if rgb.is_finite() && c.iter().all(|&v| v >= 0.0) {
        rgb
    } else {
        Rgb::BLACK
    }
}

/// The mirror image of `wi` about the unit `m`.
pub(crate) fn reflect(wi: Vector3d, m: Vector3d) -> Vector3d {
    m * (2.0 * wi.dot(m)) - wi
}

impl RoughConductor {
    pub(crate) fn check(&self) -> Result<(), String> {
        self.microfacet.check("roughconductor")?;
        check_complex_ior("roughconductor", self.eta, self.k)?;
        super::check_colour(
            "roughconductor specular_reflectance",
            self.specular_reflectance,
        )
    }

    /// The half vector of a pair above the surface, or `None`.
    fn half(wi: Vector3d, wo: Vector3d) -> Option<Vector3d> {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return None;
        }
        let m = (wi + wo).try_normalize()?;
        m.is_finite().then_some(m)
    }

    /// `f · cos θ_o = F G D / (4 cos θ_i)` above the surface, else black.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        let (wi, wo) = (wi.as_f64(), wo.as_f64());
        let Some(m) = Self::half(wi, wo) else {
            return Rgb::BLACK;
        };
        let mf = &self.microfacet;
        let d = mf.d64(m);
        if d == 0.0 {
            return Rgb::BLACK;
        }
        let g = mf.g1_64(wi, m) * mf.g1_64(wo, m);
        let f = self.fresnel.conductor64(wi.dot(m), self.eta, self.k);
        scaled_rgb(f, self.specular_reflectance, d * g / (4.0 * wi.z))
    }

    /// `D_wi(m) / (4 |wo · m|) = G1(wi, m) D(m) / (4 cos θ_i)` above the surface, else 0.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        let (wi, wo) = (wi.as_f64(), wo.as_f64());
        let Some(m) = Self::half(wi, wo) else {
            return 0.0;
        };
        let p = self.microfacet.pdf_visible64(wi, m) / (4.0 * wo.dot(m));
        let p = narrow(p);
        if p.is_finite() && p > 0.0 {
            p
        } else {
            0.0
        }
    }

    /// A reflection about a visible facet normal drawn with `u`; `None` below the surface,
    /// or where the reflection leaves below it.
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: Point2) -> Option<BsdfSample> {
        let wi = wi.as_f64();
        let mf = &self.microfacet;
        let m = mf.sample_visible64(wi, u)?;
        let wo = reflect(wi, m);
        let cos_m = wo.dot(m);
        if !(wo.z > 0.0 && cos_m > 0.0) {
            return None;
        }
        let pdf = narrow(mf.pdf_visible64(wi, m) / (4.0 * cos_m));
        let f = self.fresnel.conductor64(wi.dot(m), self.eta, self.k);
        let weight = scaled_rgb(f, self.specular_reflectance, mf.g1_64(wo, m));
        let wo = wo.as_f32();
        (pdf.is_finite() && pdf > 0.0 && wo.is_finite() && wo.z > 0.0).then_some(BsdfSample {
            wo,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::microfacet::Distribution;
    use luxel_math::Rng;

    #[test]
    fn eval_is_the_microfacet_formula_at_a_known_configuration() {
        // wi = wo = the normal: m = z, D(z) = 1 / (π α²), G = 1, F = F0.
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            let c = RoughConductor {
                microfacet: Microfacet::isotropic(d, 0.3),
                eta: Rgb::splat(0.2),
                k: Rgb::splat(3.0),
                ..RoughConductor::default()
            };
            let f0 = (0.8f64 * 0.8 + 9.0) / (1.2 * 1.2 + 9.0);
            let want = f0 / (std::f64::consts::PI * 0.09) / 4.0;
            let got = f64::from(c.eval(Vector3::Z, Vector3::Z).r);
            assert!((got - want).abs() < 1e-5 * want, "{d:?}: {got} vs {want}");
        }
    }

    #[test]
    fn nothing_below_and_nothing_non_finite() {
        let c = RoughConductor::default();
        let up = Vector3::new(0.0, 0.6, 0.8);
        let down = Vector3::new(0.0, 0.6, -0.8);
        assert_eq!(c.eval(down, up), Rgb::BLACK);
        assert_eq!(c.eval(up, down), Rgb::BLACK);
        assert_eq!(c.pdf(up, down), 0.0);
        assert!(c.sample(down, Point2::new(0.5, 0.5)).is_none());
        let nan = Vector3::new(f32::NAN, 0.0, 1.0);
        let inf = Vector3::new(f32::INFINITY, 0.0, 1.0);
        for bad in [nan, inf, Vector3::new(0.0, 0.0, 0.0)] {
            assert_eq!(c.eval(bad, up), Rgb::BLACK);
            assert_eq!(c.eval(up, bad), Rgb::BLACK);
            assert_eq!(c.pdf(bad, up), 0.0);
            assert_eq!(c.pdf(up, bad), 0.0);
            assert!(c.sample(bad, Point2::new(0.5, 0.5)).is_none());
        }
        // Opposite directions in the plane: no half vector.
        let x = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(c.eval(x, -x), Rgb::BLACK);
        let mut rng = Rng::new(1, 2);
        for _ in 0..1000 {
            let s = c.sample(up, rng.uniform_2d());
            if let Some(s) = s {
                assert!(s.weight.is_finite() && s.pdf > 0.0 && !s.delta);
            }
        }
    }
}
