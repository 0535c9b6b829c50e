//! Smooth plastic: a diffuse base under a smooth dielectric coating, such as varnished
//! wood, glossy paint or plastic (Mitsuba's `plastic`).
//!
//! The coating reflects the fraction `F(cos θ_i)` (the exact dielectric Fresnel reflectance
//! of the relative index `η = int_ior / ext_ior`) into the mirror direction, scaled by
//! `specular_reflectance`: a Dirac delta. The rest enters, scatters diffusely in the base,
//! bounces between the base and the underside of the coating, and leaves with the BSDF
//! (Mitsuba's model; the coating and the base are infinitely thin, nothing is absorbed in
//! between):
//!
//! `f(wi, wo) = ρ' (1 − F(cos θ_i)) (1 − F(cos θ_o)) / (η² π)`, with
//! `ρ' = ρ / (1 − F_dr)` (the default), or `ρ' = ρ / (1 − ρ F_dr)` with `nonlinear`,
//!
//! where `ρ` is `diffuse_reflectance` and `F_dr` is the coating's diffuse reflectance seen
//! from inside (the cosine-weighted average of its Fresnel reflectance,
//! [`super::fresnel::fresnel_diffuse_reflectance`]`(1 / η)`). The default keeps `ρ`'s hue (a
//! texture looks as painted); `nonlinear` accounts for the light that bounces several times
//! inside, which saturates and darkens colours (a wet look). Luxel computes `F_dr` exactly in
//! closed form; Mitsuba uses a polynomial fit (Egan and Hilgeman 1973), so luxel's diffuse
//! part differs from Mitsuba's by about 0.1 % (0.12 % at the default indices). With `ρ = 1`
//! and `specular_reflectance = 1` the material conserves energy exactly (both forms agree
//! there).
//!
//! Sampling picks the specular reflection with probability `F w_s / (F w_s + (1 − F)(1 −
//! w_s))`, `w_s = s / (s + d)` with `s` and `d` the means of the specular and diffuse
//! reflectances' channels (Mitsuba's rule), else a cosine-distributed diffuse direction.
//! [`super::Material::eval`] and [`super::Material::pdf`] cover the diffuse part only (the
//! pdf scaled by the diffuse choice's probability); a specular sample is marked
//! `BsdfSample::delta`. One-sided: nothing is reflected from below the surface.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `diffuse_reflectance` | 0.5 grey | `ρ`, linear RGB, each channel finite and `>= 0` (with `nonlinear`, `ρ F_dr < 1`) |
//! | `specular_reflectance` | 1 (white) | linear RGB scale of the coating's reflection, each channel finite and `>= 0` (1 for physical realism) |
//! | `int_ior` | 1.49 (polypropylene) | index of refraction of the coating, finite, `> 0` |
//! | `ext_ior` | 1.000277 (air) | index of refraction outside, finite, `> 0` |
//! | `nonlinear` | `false` | account for the colour shift of internal scattering (`ρ / (1 − ρ F_dr)`) |

use super::fresnel::{dielectric64, diffuse_reflectance64, narrow};
use super::BsdfSample;
use luxel_math::sampling::sample_cosine_hemisphere;
use luxel_math::{Point2, Rgb, Vector3};
use std::f64::consts::FRAC_1_PI;

/// Smooth plastic. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plastic {
    /// The base's reflectance `ρ`.
    pub diffuse_reflectance: Rgb,
    /// Scale of the coating's reflection.
    pub specular_reflectance: Rgb,
    /// Index of refraction of the coating.
    pub int_ior: f32,
    /// Index of refraction outside.
    pub ext_ior: f32,
    /// Whether to account for the colour shift of internal scattering.
    pub nonlinear: bool,
}

impl Default for Plastic {
    fn default() -> Self {
        Self {
            diffuse_reflectance: Rgb::splat(0.5),
            specular_reflectance: Rgb::WHITE,
            int_ior: 1.49,
            ext_ior: 1.000_277,
            nonlinear: false,
        }
    }
}

/// The mean of a colour's channels, in `f64`.
fn mean(c: Rgb) -> f64 {
    (f64::from(c.r) + f64::from(c.g) + f64::from(c.b)) / 3.0
}

impl Plastic {
    pub(crate) fn check(&self) -> Result<(), String> {
        super::check_colour("plastic diffuse_reflectance", self.diffuse_reflectance)?;
        super::check_colour("plastic specular_reflectance", self.specular_reflectance)?;
        for (name, v) in [("int_ior", self.int_ior), ("ext_ior", self.ext_ior)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("plastic {name} {v} must be finite and > 0"));
            }
        }
        if self.nonlinear {
            let fdr = self.fdr_int();
            let rho = self.diffuse_reflectance;
            let most = rho.r.max(rho.g).max(rho.b);
            if f64::from(most) * fdr >= 1.0 {
                return Err(format!(
                    "plastic diffuse_reflectance {most} times the coating's internal diffuse \
                     reflectance {fdr:.4} must be < 1 with nonlinear (it is the fraction of \
                     light returned at every internal bounce)"
                ));
            }
        }
        Ok(())
    }

    /// The relative index `η = int_ior / ext_ior`, in `f64`.
    fn eta64(&self) -> f64 {
        f64::from(self.int_ior) / f64::from(self.ext_ior)
    }

    /// The coating's diffuse reflectance seen from inside, `F_dr(1 / η)`.
    fn fdr_int(&self) -> f64 {
        diffuse_reflectance64(1.0 / self.eta64())
    }

    /// The probability of sampling the specular reflection for a direction whose coating
    /// reflectance is `f_i`.
    fn specular_probability(&self, f_i: f64) -> f64 {
        let (s, d) = (
            mean(self.specular_reflectance),
            mean(self.diffuse_reflectance),
        );
        let w = if s + d > 0.0 { s / (s + d) } else { 0.5 };
        let (ps, pd) = (f_i * w, (1.0 - f_i) * (1.0 - w));
        if ps + pd > 0.0 {
            ps / (ps + pd)
        } else {
            0.5
        }
    }

    /// `ρ'` per channel: the base's reflectance with the internal bounces.
    fn base(&self, scale: f64) -> Rgb {
        let fdr = self.fdr_int();
        let rho = self.diffuse_reflectance.to_array();
        let c: [f32; 3] = std::array::from_fn(|i| {
            let r = f64::from(rho[i]);
            let den = if self.nonlinear {
                1.0 - r * fdr
            } else {
                1.0 - fdr
            };
            narrow(r / den * scale)
        });
        let rgb = Rgb::from(c);
        if rgb.is_finite() && c.iter().all(|&v| v >= 0.0) {
            rgb
        } else {
            Rgb::BLACK
        }
    }

    /// The diffuse part times `cos θ_o` above the surface, else black.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        if !(wi.z > 0.0 && wo.z > 0.0 && wi.is_finite() && wo.is_finite()) {
            return Rgb::BLACK;
        }
        let eta = self.eta64();
        let (ci, co) = (f64::from(wi.z), f64::from(wo.z));
        let (fi, fo) = (dielectric64(ci, eta).0, dielectric64(co, eta).0);
        self.base((1.0 - fi) * (1.0 - fo) / (eta * eta) * co * FRAC_1_PI)
    }

    /// The density of a diffuse sample: `cos θ_o / π` times the probability of choosing
    /// the diffuse part; 0 below the surface.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        if !(wi.z > 0.0 && wo.z > 0.0 && wi.is_finite() && wo.is_finite()) {
            return 0.0;
        }
        let fi = dielectric64(f64::from(wi.z), self.eta64()).0;
        let pd = 1.0 - self.specular_probability(fi);
        let p = narrow(pd * f64::from(wo.z) * FRAC_1_PI);
        if p.is_finite() && p > 0.0 {
            p
        } else {
            0.0
        }
    }

    /// The specular reflection (`u` below its probability; a Dirac delta) or a
    /// cosine-distributed diffuse direction from `u2`.
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: f32, u2: Point2) -> Option<BsdfSample> {
        if !(wi.z > 0.0 && wi.is_finite()) {
            return None;
        }
        let eta = self.eta64();
        let fi = dielectric64(f64::from(wi.z), eta).0;
        let ps = self.specular_probability(fi);
        if f64::from(u) < ps {
            let s = self.specular_reflectance.to_array();
            let weight = Rgb::from(s.map(|c| narrow(f64::from(c) * fi / ps)));
            return weight.is_finite().then_some(BsdfSample {
                wo: Vector3::new(-wi.x, -wi.y, wi.z),
                weight,
                pdf: 0.0,
                delta: true,
                eta: 1.0,
            });
        }
        let wo = sample_cosine_hemisphere(u2);
        if !super::positive(wo.z) {
            return None;
        }
        let pd = 1.0 - ps;
        let co = f64::from(wo.z);
        let pdf = narrow(pd * co * FRAC_1_PI);
        let fo = dielectric64(co, eta).0;
        let weight = self.base((1.0 - fi) * (1.0 - fo) / (eta * eta * pd));
        (pdf.is_finite() && pdf > 0.0).then_some(BsdfSample {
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
    use crate::materials::dielectric::fresnel_dielectric;

    #[test]
    fn a_white_base_under_a_lossless_coating_conserves_energy() {
        // F(wi) + (1 − F(wi)) ∫ (1 − F(wo)) cos θ_o / π dω_o / (η² (1 − F_dr_int)) = 1,
        // because ∫ (1 − F) cos / π = 1 − F_dr(η) = η² (1 − F_dr(1 / η)). Integrated here by
        // the midpoint rule in cos² θ_o (d(cos²θ) / 2 · 2π / π = d(cos²θ)).
        for nonlinear in [false, true] {
            let p = Plastic {
                diffuse_reflectance: Rgb::WHITE,
                nonlinear,
                ..Plastic::default()
            };
            for ci in [1.0f32, 0.5, 0.05] {
                let wi = Vector3::new((1.0 - ci * ci).sqrt(), 0.0, ci);
                let n = 100_000;
                let mut diffuse = 0.0;
                for i in 0..n {
                    let t = (f64::from(i) + 0.5) / f64::from(n);
                    let co = narrow(t.sqrt());
                    let wo = Vector3::new((1.0 - co * co).sqrt(), 0.0, co);
                    // eval / cos θ_o · π = the integrand of d(cos² θ).
                    diffuse += f64::from(p.eval(wi, wo).r) / f64::from(co) * std::f64::consts::PI
                        / f64::from(n);
                }
                let spec = f64::from(fresnel_dielectric(ci, p.int_ior / p.ext_ior).0);
                let total = spec + diffuse;
                assert!((total - 1.0).abs() < 1e-4, "{nonlinear} {ci}: {total}");
            }
        }
    }

    #[test]
    fn nonlinear_darkens_and_saturates_colours() {
        let lin = Plastic {
            diffuse_reflectance: Rgb::new(0.8, 0.4, 0.1),
            ..Plastic::default()
        };
        let non = Plastic {
            nonlinear: true,
            ..lin
        };
        let (wi, wo) = (Vector3::Z, Vector3::new(0.6, 0.0, 0.8));
        let (a, b) = (lin.eval(wi, wo), non.eval(wi, wo));
        assert!(b.r < a.r && b.g < a.g && b.b < a.b);
        assert!(b.r / b.b > a.r / a.b, "more saturated");
    }

    #[test]
    fn check_refuses_bad_parameters() {
        assert!(Plastic::default().check().is_ok());
        let bad = Plastic {
            int_ior: 0.0,
            ..Plastic::default()
        };
        assert!(bad.check().unwrap_err().contains("int_ior"));
        let bad = Plastic {
            diffuse_reflectance: Rgb::new(3.0, 0.5, 0.5),
            nonlinear: true,
            ..Plastic::default()
        };
        assert!(bad.check().unwrap_err().contains("nonlinear"));
        let bad = Plastic {
            specular_reflectance: Rgb::new(f32::NAN, 0.5, 0.5),
            ..Plastic::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn below_or_non_finite_gives_nothing() {
        let p = Plastic::default();
        let up = Vector3::new(0.0, 0.6, 0.8);
        let down = Vector3::new(0.0, 0.6, -0.8);
        let nan = Vector3::new(f32::NAN, 0.0, 1.0);
        for (a, b) in [(up, down), (down, up), (nan, up), (up, nan)] {
            assert_eq!(p.eval(a, b), Rgb::BLACK);
            assert_eq!(p.pdf(a, b), 0.0);
        }
        assert!(p.sample(down, 0.1, Point2::new(0.5, 0.5)).is_none());
        assert!(p.sample(nan, 0.9, Point2::new(0.5, 0.5)).is_none());
        let black = Plastic {
            diffuse_reflectance: Rgb::BLACK,
            specular_reflectance: Rgb::BLACK,
            ..Plastic::default()
        };
        for u in [0.0, 0.5, 0.99] {
            if let Some(s) = black.sample(up, u, Point2::new(0.3, 0.3)) {
                assert_eq!(s.weight, Rgb::BLACK);
            }
        }
    }
}
