//! A rough dielectric: frosted glass, etched or ground (Mitsuba's `roughdielectric`).
//!
//! The microfacet model of Walter et al., *Microfacet Models for Refraction through Rough
//! Surfaces*, EGSR 2007, over the facet distribution of [`Microfacet`]. Each facet is a
//! smooth dielectric boundary (see [`super::Dielectric`]): it reflects with the exact
//! Fresnel reflectance `F(wi · m)` and refracts the rest. With `η = η_t / η_i` the relative
//! index across the boundary as seen from `wi`'s side (`int_ior / ext_ior` from outside, its
//! inverse from inside), the facet normal of a pair of directions is the generalized half
//! vector `m ∝ wi + wo` for a reflection and `m ∝ wi + η wo` for a refraction (turned to the
//! outside), and
//!
//! - reflection: `f cos θ_o = F G D / (4 |cos θ_i|)`,
//! - refraction: `f cos θ_o = (η_i/η_t)² · η² (1 − F) G D |wi · m| |wo · m| / (|cos θ_i|
//!   (wi · m + η wo · m)²)`,
//!
//! where the factor `(η_i / η_t)²` is the radiance scaling of the smooth dielectric (the
//! light is compressed into the denser side's smaller solid angle; Walter et al. leave it
//! out), so that the `η²` cancels. Sampling draws a visible facet normal from `D_wi` (for
//! `wi` turned above the surface), then reflection with probability `F(wi · m)` or
//! refraction with `1 − F`: the weight is `G1(wo, m)`, times `(η_i / η_t)²` for a
//! refraction. `BsdfSample::eta` is `η_t / η_i` after a refraction (1 after a reflection).
//! Both sides are handled: the normal points to the outside (index `ext_ior`).
//!
//! Only single scattering between facets is modelled: a little energy is lost at high
//! roughness and grazing angles (none at low roughness away from grazing).
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `microfacet` | GGX, `α = 0.1` | the facet distribution and its roughness, see [`Microfacet`] (Mitsuba's default distribution is Beckmann) |
//! | `int_ior` | 1.5046 (BK7 glass) | index of refraction inside, finite, `> 0` |
//! | `ext_ior` | 1.000277 (air) | index of refraction outside, finite, `> 0`, different from `int_ior` (an index-matched boundary refracts without deviation: a Dirac delta this model cannot represent) |
//! | `specular_reflectance`, `specular_transmittance` | 1 | not yet: always 1 (lossless facets) |

use super::fresnel::{dielectric64, narrow};
use super::microfacet::Microfacet;
use super::roughconductor::reflect;
use super::BsdfSample;
use luxel_math::{Point2, Rgb, Vector3, Vector3d};

/// A rough dielectric boundary. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    /// The facet distribution.
    pub microfacet: Microfacet,
    /// Index of refraction inside.
    pub int_ior: f32,
    /// Index of refraction outside.
    pub ext_ior: f32,
}

impl Default for RoughDielectric {
    fn default() -> Self {
        Self {
            microfacet: Microfacet::default(),
            int_ior: 1.5046,
            ext_ior: 1.000_277,
        }
    }
}

/// A pair of directions resolved into the facet that connects them.
struct Facet {
    /// The facet normal, above the surface.
    m: Vector3d,
    /// Whether `wo` is on `wi`'s side (a reflection).
    reflect: bool,
    /// `η_t / η_i` as seen from `wi` (1 is never used for a reflection).
    eta: f64,
}

impl RoughDielectric {
    pub(crate) fn check(&self) -> Result<(), String> {
        self.microfacet.check("roughdielectric")?;
        for (name, v) in [("int_ior", self.int_ior), ("ext_ior", self.ext_ior)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("roughdielectric {name} {v} must be finite and > 0"));
            }
        }
        if self.int_ior == self.ext_ior {
            return Err(format!(
                "roughdielectric int_ior and ext_ior are both {}: an index-matched boundary \
                 refracts without deviation (use no boundary, or a smooth dielectric)",
                self.int_ior
            ));
        }
        Ok(())
    }

    /// The relative index `η_inside / η_outside`, in `f64`.
    fn eta64(&self) -> f64 {
        f64::from(self.int_ior) / f64::from(self.ext_ior)
    }

    /// The relative index `η_inside / η_outside`.
    #[must_use]
    pub fn eta(&self) -> f32 {
        narrow(self.eta64())
    }

    /// The facet connecting `wi` and `wo`, with both facing it from the sides they are on;
    /// `None` for a pair in the surface's plane, a degenerate half vector or a facet one of
    /// them sees from behind.
    fn facet(&self, wi: Vector3d, wo: Vector3d) -> Option<Facet> {
        let (ci, co) = (wi.z, wo.z);
        if !(ci != 0.0 && co != 0.0) {
            return None;
        }
        let reflect = (ci > 0.0) == (co > 0.0);
        let eta = if ci > 0.0 {
            self.eta64()
        } else {
            1.0 / self.eta64()
        };
        let h = if reflect { wi + wo } else { wi + wo * eta };
        let mut m = h.try_normalize()?;
        if !m.is_finite() {
            return None;
        }
        if m.z < 0.0 {
            m = -m;
        }
        // Each direction must see the facet from its own side of the surface.
        if !(wi.dot(m) * ci > 0.0 && wo.dot(m) * co > 0.0) {
            return None;
        }
        Some(Facet { m, reflect, eta })
    }

    /// The BSDF times `|cos θ_o|`, on either side; black for degenerate directions.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        let (wi, wo) = (wi.as_f64(), wo.as_f64());
        let Some(Facet { m, reflect, eta }) = self.facet(wi, wo) else {
            return Rgb::BLACK;
        };
        let mf = &self.microfacet;
        let d = mf.d64(m);
        let g = mf.g1_64(wi, m) * mf.g1_64(wo, m);
        let (im, om) = (wi.dot(m), wo.dot(m));
        let f = dielectric64(im, self.eta64()).0;
        let value = if reflect {
            f * d * g / (4.0 * wi.z.abs())
        } else {
            let den = im + eta * om;
            // The η² of Walter's formula cancels against the radiance scaling 1 / η².
            (1.0 - f) * d * g * (im * om).abs() / (wi.z.abs() * den * den)
        };
        let v = narrow(value);
        if v.is_finite() && v >= 0.0 {
            Rgb::splat(v)
        } else {
            Rgb::BLACK
        }
    }

    /// The density of [`Self::sample`]: `F D_wi(m) / (4 |wo · m|)` for a reflection,
    /// `(1 − F) D_wi(m) η² |wo · m| / (wi · m + η wo · m)²` for a refraction.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        let (wi, wo) = (wi.as_f64(), wo.as_f64());
        let Some(Facet { m, reflect, eta }) = self.facet(wi, wo) else {
            return 0.0;
        };
        let up = if wi.z > 0.0 { wi } else { -wi };
        let dvis = self.microfacet.pdf_visible64(up, m);
        let (im, om) = (wi.dot(m), wo.dot(m));
        let f = dielectric64(im, self.eta64()).0;
        let p = if reflect {
            f * dvis / (4.0 * om.abs())
        } else {
            let den = im + eta * om;
            (1.0 - f) * dvis * eta * eta * om.abs() / (den * den)
        };
        let p = narrow(p);
        if p.is_finite() && p > 0.0 {
            p
        } else {
            0.0
        }
    }

    /// A visible facet normal from `u2`, then reflection (`u < F`) or refraction.
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: f32, u2: Point2) -> Option<BsdfSample> {
        let wi = wi.as_f64();
        let ci = wi.z;
        if !(ci != 0.0 && wi.is_finite()) {
            return None;
        }
        let up = if ci > 0.0 { wi } else { -wi };
        let mf = &self.microfacet;
        let m = mf.sample_visible64(up, u2)?;
        let dvis = mf.pdf_visible64(up, m);
        let im = wi.dot(m);
        let (f, cos_t, eta_ti) = dielectric64(im, self.eta64());
        let (wo, pdf, weight, eta) = if f64::from(u) < f {
            let wo = reflect(wi, m);
            if !super::positive(wo.z * ci) {
                return None;
            }
            let om = wo.dot(m);
            (wo, f * dvis / (4.0 * om.abs()), mf.g1_64(wo, m), 1.0)
        } else {
            // Refraction about m: the tangential part scaled by η_i / η_t, the normal part
            // the refracted cosine (signed by fresnel_dielectric to the far side of m).
            let wo = m * (eta_ti * im + cos_t) - wi * eta_ti;
            if !super::positive(-(wo.z * ci)) {
                return None;
            }
            let wo = wo.try_normalize()?;
            let eta = 1.0 / eta_ti;
            let om = wo.dot(m);
            let den = im + eta * om;
            let pdf = (1.0 - f) * dvis * eta * eta * om.abs() / (den * den);
            (wo, pdf, mf.g1_64(wo, m) * eta_ti * eta_ti, eta)
        };
        let (wo, pdf, weight) = (wo.as_f32(), narrow(pdf), narrow(weight));
        let ok = wo.is_finite() && pdf.is_finite() && pdf > 0.0 && weight.is_finite();
        ok.then_some(BsdfSample {
            wo,
            weight: Rgb::splat(weight.max(0.0)),
            pdf,
            delta: false,
            eta: narrow(eta),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::microfacet::Distribution;
    use luxel_math::Rng;

    #[test]
    fn refraction_obeys_snells_law_about_the_facet() {
        let d = RoughDielectric {
            microfacet: Microfacet::isotropic(Distribution::Beckmann, 0.4),
            ..RoughDielectric::default()
        };
        let mut rng = Rng::new(3, 4);
        let mut refracted = 0;
        for k in 0..4000 {
            let z = if k % 2 == 0 { 0.7f32 } else { -0.7 };
            let wi = Vector3::new(0.714_142_8, 0.0, z);
            let Some(s) = d.sample(wi, 0.999_999, rng.uniform_2d()) else {
                continue;
            };
            if s.wo.z * z >= 0.0 {
                continue; // total internal reflection at this facet
            }
            refracted += 1;
            // The facet is the generalized half vector; Snell's law holds about it.
            let (wi64, wo64) = (wi.as_f64(), s.wo.as_f64());
            let eta = f64::from(s.eta);
            let m = (wi64 + wo64 * eta).normalize();
            let sin_i = wi64.cross(m).length();
            let sin_o = wo64.cross(m).length();
            assert!(
                (sin_i - eta * sin_o).abs() < 1e-5,
                "{sin_i} vs {eta} {sin_o}"
            );
            let expect_eta = if z > 0.0 { d.eta() } else { 1.0 / d.eta() };
            assert!((s.eta - expect_eta).abs() < 1e-6);
            assert!((s.wo.length() - 1.0).abs() < 1e-5);
        }
        assert!(refracted > 1000, "{refracted}");
    }

    #[test]
    fn check_refuses_bad_indices() {
        assert!(RoughDielectric::default().check().is_ok());
        let matched = RoughDielectric {
            int_ior: 1.3,
            ext_ior: 1.3,
            ..RoughDielectric::default()
        };
        assert!(matched.check().unwrap_err().contains("index-matched"));
        let bad = RoughDielectric {
            int_ior: -1.0,
            ..RoughDielectric::default()
        };
        assert!(bad.check().unwrap_err().contains("int_ior"));
    }

    #[test]
    fn degenerate_and_non_finite_input_gives_nothing() {
        let d = RoughDielectric {
            int_ior: 1.0,
            ext_ior: 1.0,
            ..RoughDielectric::default()
        };
        let wi = Vector3::new(0.6, 0.0, 0.8);
        // Index-matched (refused by check, but the methods stay finite): straight through
        // has no half vector.
        assert_eq!(d.eval(wi, -wi), Rgb::BLACK);
        assert_eq!(d.pdf(wi, -wi), 0.0);
        let mut rng = Rng::new(9, 9);
        for _ in 0..1000 {
            if let Some(s) = d.sample(wi, rng.uniform_f32(), rng.uniform_2d()) {
                assert!(s.pdf.is_finite() && s.weight.is_finite());
            }
        }
        let g = RoughDielectric::default();
        for bad in [
            Vector3::new(f32::NAN, 0.0, 1.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(f32::INFINITY, 0.0, -1.0),
        ] {
            assert_eq!(g.eval(bad, wi), Rgb::BLACK);
            assert_eq!(g.eval(wi, bad), Rgb::BLACK);
            assert_eq!(g.pdf(bad, wi), 0.0);
            assert!(g.sample(bad, 0.5, Point2::new(0.5, 0.5)).is_none());
        }
    }
}
