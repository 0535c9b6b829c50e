//! Fresnel reflectance: the fraction of light a smooth boundary reflects, for dielectrics
//! (real index of refraction), conductors (complex index `η + ik`) and Schlick's
//! approximation of either.
//!
//! | function | what |
//! |---|---|
//! | [`fresnel_conductor`] | the exact unpolarized reflectance of a conductor with complex index `η + ik` (relative to the outside) |
//! | [`fresnel_conductor_normal`] | the same at normal incidence, `((η − 1)² + k²) / ((η + 1)² + k²)` |
//! | [`fresnel_schlick`] | Schlick's approximation `F0 + (1 − F0)(1 − cos θ)⁵` |
//! | [`fresnel_diffuse_reflectance`] | the cosine-weighted hemispherical average of the dielectric reflectance (`F_dr`) |
//! | [`super::dielectric::fresnel_dielectric`] | the exact reflectance of a dielectric boundary, with the refracted cosine |
//!
//! Materials with a Fresnel term choose between the exact formula and Schlick's with a
//! [`FresnelModel`]. Everything is computed in `f64` and rounded at the end.

use super::dielectric::fresnel_dielectric;
use luxel_math::Rgb;

/// Which Fresnel reflectance a material uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FresnelModel {
    /// The exact unpolarized Fresnel equations (the default, as in Mitsuba).
    #[default]
    Exact,
    /// Schlick's approximation `F0 + (1 − F0)(1 − cos θ)⁵`, with `F0` the exact reflectance
    /// at normal incidence. For a dielectric seen from its denser side, `cos θ` is the cosine
    /// on the less dense side (the refracted direction's), and beyond the critical angle the
    /// reflectance is 1, so that the approximation is the same from both sides.
    Schlick,
}

impl FresnelModel {
    /// The reflectance of a dielectric boundary for a direction with cosine `cos_i` (positive
    /// outside) and relative index `eta = η_inside / η_outside`: `(F, cos_t, eta_ti)` as
    /// [`fresnel_dielectric`] returns them, with `F` from this model. `cos_t` and `eta_ti` are
    /// always the exact refraction's (Snell's law does not depend on the model).
    #[must_use]
    pub fn dielectric(self, cos_i: f32, eta: f32) -> (f32, f32, f32) {
        let (f, cos_t, eta_ti) = fresnel_dielectric(cos_i, eta);
        match self {
            FresnelModel::Exact => (f, cos_t, eta_ti),
            FresnelModel::Schlick => {
                if cos_t == 0.0 {
                    // Total internal reflection (or grazing): everything is reflected.
                    return (1.0, cos_t, eta_ti);
                }
                // The cosine on the less dense side: Schlick's formula is symmetric there.
                let cos = if eta_ti > 1.0 {
                    cos_t.abs()
                } else {
                    cos_i.abs()
                };
                let f0 = dielectric_f0(f64::from(eta));
                (narrow(schlick64(f64::from(cos), f0)), cos_t, eta_ti)
            }
        }
    }

    /// The reflectance of a conductor with complex index `eta + i k` (per channel, relative
    /// to the outside) for a direction with cosine `cos_i` to the normal.
    #[must_use]
    pub fn conductor(self, cos_i: f32, eta: Rgb, k: Rgb) -> Rgb {
        let f = self.conductor64(f64::from(cos_i), eta, k);
        Rgb::new(narrow(f[0]), narrow(f[1]), narrow(f[2]))
    }

    /// [`Self::conductor`] in `f64`, for the materials' internal use.
    pub(crate) fn conductor64(self, cos_i: f64, eta: Rgb, k: Rgb) -> [f64; 3] {
        let (e, k) = (eta.to_array(), k.to_array());
        std::array::from_fn(|c| {
            let (ec, kc) = (f64::from(e[c]), f64::from(k[c]));
            match self {
                FresnelModel::Exact => conductor64(cos_i, ec, kc),
                FresnelModel::Schlick => schlick64(cos_i.abs(), conductor_normal64(ec, kc)),
            }
        })
    }
}

/// [`fresnel_dielectric`] in `f64`: `(F, cos_t, eta_ti)` for a direction with cosine
/// `cos_i` (positive outside) and `eta = η_inside / η_outside`. A NaN cosine or index gives
/// `F = 0` and `cos_t = 0`.
pub(crate) fn dielectric64(cos_i: f64, eta: f64) -> (f64, f64, f64) {
    let outside = cos_i >= 0.0;
    let eta_it = if outside { eta } else { 1.0 / eta };
    let eta_ti = 1.0 / eta_it;
    let cos_t_sqr = 1.0 - eta_ti * eta_ti * (1.0 - cos_i * cos_i).max(0.0);
    if cos_t_sqr.is_nan() {
        return (0.0, 0.0, eta_ti);
    }
    if cos_t_sqr <= 0.0 {
        // Total internal reflection.
        return (1.0, 0.0, eta_ti);
    }
    let ci = cos_i.abs().min(1.0);
    let ct = cos_t_sqr.sqrt();
    let a_s = (ci - eta_it * ct) / (ci + eta_it * ct);
    let a_p = (eta_it * ci - ct) / (eta_it * ci + ct);
    let f = 0.5 * (a_s * a_s + a_p * a_p);
    let cos_t = if outside { -ct } else { ct };
    (
        if f.is_nan() { 0.0 } else { f.clamp(0.0, 1.0) },
        cos_t,
        eta_ti,
    )
}

/// `f64` to `f32`, the materials' one rounding step.
#[allow(clippy::cast_possible_truncation)]
pub(crate) fn narrow(v: f64) -> f32 {
    v as f32
}

/// Schlick's approximation `F0 + (1 − F0)(1 − cos)⁵` for a direction with cosine `cos`
/// (its absolute value; clamped to `[0, 1]`; NaN gives 0) and reflectance `f0` at normal
/// incidence.
#[must_use]
pub fn fresnel_schlick(cos: f32, f0: f32) -> f32 {
    narrow(schlick64(f64::from(cos.abs()), f64::from(f0)))
}

fn schlick64(cos: f64, f0: f64) -> f64 {
    if cos.is_nan() {
        return 0.0;
    }
    let c = 1.0 - cos.clamp(0.0, 1.0);
    let c2 = c * c;
    f0 + (1.0 - f0) * (c2 * c2 * c)
}

/// The reflectance of a dielectric boundary of relative index `eta` at normal incidence,
/// `((η − 1) / (η + 1))²` (the same from both sides).
fn dielectric_f0(eta: f64) -> f64 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// The exact unpolarized reflectance at normal incidence of a conductor with complex index
/// `eta + i k`: `((η − 1)² + k²) / ((η + 1)² + k²)`.
#[must_use]
pub fn fresnel_conductor_normal(eta: f32, k: f32) -> f32 {
    narrow(conductor_normal64(f64::from(eta), f64::from(k)))
}

fn conductor_normal64(eta: f64, k: f64) -> f64 {
    let k2 = k * k;
    let den = (eta + 1.0) * (eta + 1.0) + k2;
    if !super::positive(den) {
        return 1.0;
    }
    (((eta - 1.0) * (eta - 1.0) + k2) / den).clamp(0.0, 1.0)
}

/// The exact unpolarized Fresnel reflectance of a conductor (or any absorbing medium) with
/// complex index of refraction `η̂ = eta + i k` relative to the outside, for light arriving
/// from the outside with cosine `cos_i` to the normal (its absolute value is used; clamped
/// to `[0, 1]`).
///
/// The reflectance is the mean of the squared magnitudes of the amplitude coefficients
/// `r_s = (cos θ_i − w) / (cos θ_i + w)` and `r_p = (η̂² cos θ_i − w) / (η̂² cos θ_i + w)`,
/// where `w = η̂ cos θ_t = sqrt(η̂² − sin² θ_i)` is the complex square root with a
/// non-negative real part (Born and Wolf, *Principles of Optics*, §14.2; written with `w`
/// so that `η̂ = 0` needs no division). `k = 0` is the dielectric formula; `η = 0, k = 1`
/// reflects everything at every angle (Mitsuba's ideal mirror).
///
/// A NaN cosine gives 0. `eta` and `k` are meant finite and `>= 0` (a material's `check`
/// refuses others); outside that domain the result is still in `[0, 1]` or 0.
#[must_use]
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    narrow(conductor64(f64::from(cos_i), f64::from(eta), f64::from(k)))
}

pub(crate) fn conductor64(cos_i: f64, eta: f64, k: f64) -> f64 {
    let c = cos_i.abs().min(1.0);
    if c.is_nan() {
        return 0.0;
    }
    let s2 = (1.0 - c * c).max(0.0);
    // η̂² = (η² − k²) + 2ηk i.
    let n2 = Complex::new(eta * eta - k * k, 2.0 * eta * k);
    let w = (n2 - Complex::real(s2)).sqrt();
    let rs = ratio_sqr(Complex::real(c) - w, Complex::real(c) + w);
    let n2c = n2.scale(c);
    let rp = ratio_sqr(n2c - w, n2c + w);
    let f = 0.5 * (rs + rp);
    if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// `|a / b|²`, 1 where both vanish (the grazing limit, where every boundary reflects all).
fn ratio_sqr(a: Complex, b: Complex) -> f64 {
    let den = b.norm_sqr();
    if den > 0.0 {
        a.norm_sqr() / den
    } else {
        1.0
    }
}

/// The Fresnel reflectance of a dielectric boundary averaged over the hemisphere with cosine
/// weighting, `F_dr(η) = ∫₀¹ F(μ, η) 2μ dμ`, for light arriving from the side where the
/// relative index (the other side's over this side's) is `eta`.
///
/// Exact, in closed form: for `η > 1` the integral of the Fresnel equations given by Walsh
/// (1926) and quoted by d'Eon and Irving (2011); for `η < 1` the reciprocity relation
/// `1 − F_dr(η) = η² (1 − F_dr(1 / η))` (what enters from all directions on one side leaves
/// into all directions on the other). `F_dr(1) = 0`. Not finite or `<= 0`: NaN.
#[must_use]
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    narrow(diffuse_reflectance64(f64::from(eta)))
}

pub(crate) fn diffuse_reflectance64(eta: f64) -> f64 {
    if !(eta.is_finite() && eta > 0.0) {
        return f64::NAN;
    }
    if eta < 1.0 {
        return 1.0 - eta * eta * (1.0 - diffuse_reflectance_dense(1.0 / eta));
    }
    diffuse_reflectance_dense(eta)
}

/// `F_dr(n)` for `n >= 1`.
fn diffuse_reflectance_dense(n: f64) -> f64 {
    // Near n = 1 the closed form cancels catastrophically (its terms grow like
    // 1 / (n⁴ − 1)²; at n = 1 + 1e-4 it still has about 9 correct digits). Below that,
    // F_dr(n) ≈ (n − 1) / 3 is linear: interpolate between F_dr(1) = 0 and the closed form
    // at 1 + 1e-4 (an absolute error below 1e-8).
    const LINEAR_BELOW: f64 = 1e-4;
    if n - 1.0 < LINEAR_BELOW {
        return (n - 1.0) / LINEAR_BELOW * walsh(1.0 + LINEAR_BELOW);
    }
    walsh(n)
}

/// Walsh's closed form of `F_dr(n)`, `n > 1`.
fn walsh(n: f64) -> f64 {
    let n2 = n * n;
    let n4 = n2 * n2;
    let n41 = n4 - 1.0;
    let p = n2 + 1.0;
    let t2 = (n - 1.0) * (3.0 * n + 1.0) / (6.0 * (n + 1.0) * (n + 1.0));
    let t3 = n2 * (n2 - 1.0) * (n2 - 1.0) / (p * p * p) * ((n - 1.0) / (n + 1.0)).ln();
    let t4 = -2.0 * n2 * n * (n2 + 2.0 * n - 1.0) / (p * n41);
    let t5 = 8.0 * n4 * (n4 + 1.0) / (p * n41 * n41) * n.ln();
    (0.5 + t2 + t3 + t4 + t5).clamp(0.0, 1.0)
}

/// A complex number, just enough for the Fresnel equations.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    const fn real(re: f64) -> Self {
        Self { re, im: 0.0 }
    }

    fn scale(self, s: f64) -> Self {
        Self::new(self.re * s, self.im * s)
    }

    fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }

    /// The principal square root (non-negative real part), computed without cancellation:
    /// with `t = sqrt((|z| + |re|) / 2)`, the root is `t + i im / 2t` for `re >= 0` and
    /// `|im| / 2t ± i t` otherwise.
    fn sqrt(self) -> Self {
        let r = self.norm_sqr().sqrt();
        if r == 0.0 {
            return Self::real(0.0);
        }
        let t = (0.5 * (r + self.re.abs())).sqrt();
        if self.re >= 0.0 {
            Self::new(t, self.im / (2.0 * t))
        } else {
            Self::new(self.im.abs() / (2.0 * t), t.copysign(self.im))
        }
    }
}

impl std::ops::Add for Complex {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}

impl std::ops::Sub for Complex {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cosine-weighted average of the exact dielectric reflectance by the midpoint rule
    /// in `μ²` with many cells (independent of the closed form and of the quadrature).
    fn fdr_brute_force(eta: f32) -> f64 {
        let n = 200_000;
        let mut sum = 0.0;
        for i in 0..n {
            let t = (f64::from(i) + 0.5) / f64::from(n);
            sum += f64::from(fresnel_dielectric(narrow(t.sqrt()), eta).0);
        }
        sum / f64::from(n)
    }

    #[test]
    fn normal_incidence_is_the_textbook_ratio() {
        for (eta, k) in [
            (0.2f32, 3.9f32),
            (1.5, 0.0),
            (2.0, 1.0),
            (0.0, 1.0),
            (1.0, 0.0),
        ] {
            let (e, kk) = (f64::from(eta), f64::from(k));
            let want = ((e - 1.0).powi(2) + kk * kk) / ((e + 1.0).powi(2) + kk * kk);
            let got = f64::from(fresnel_conductor(1.0, eta, k));
            assert!((got - want).abs() < 1e-6, "{eta} {k}: {got} vs {want}");
            assert!((f64::from(fresnel_conductor_normal(eta, k)) - want).abs() < 1e-7);
        }
    }

    #[test]
    fn without_absorption_the_conductor_formula_is_the_dielectric_one() {
        for eta in [0.6f32, 1.0 / 1.5, 1.33, 1.5, 2.4] {
            for i in 0..=50 {
                let cos = f64::from(i) / 50.0;
                let want = fresnel_dielectric(narrow(cos), eta).0;
                let got = fresnel_conductor(narrow(cos), eta, 0.0);
                assert!(
                    (got - want).abs() < 2e-6,
                    "eta {eta} cos {cos}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn grazing_incidence_reflects_everything_and_the_ideal_mirror_everywhere() {
        for (eta, k) in [
            (0.2f32, 3.9f32),
            (1.5, 0.0),
            (2.9, 3.0),
            (1.0, 0.0),
            (0.0, 0.0),
        ] {
            assert!(fresnel_conductor(0.0, eta, k) > 0.999_999, "{eta} {k}");
            if eta != 1.0 {
                // (An index-matched boundary reflects nothing until exactly grazing.)
                assert!(fresnel_conductor(1e-4, eta, k) > 0.99, "{eta} {k}");
            }
        }
        for i in 0..=20 {
            let cos = narrow(f64::from(i) / 20.0);
            assert!((fresnel_conductor(cos, 0.0, 1.0) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn schlick_equals_exact_at_normal_incidence_and_one_at_grazing() {
        let (eta, k) = (Rgb::new(0.2, 0.9, 1.1), Rgb::new(3.9, 2.5, 2.1));
        let exact = FresnelModel::Exact.conductor(1.0, eta, k);
        let schlick = FresnelModel::Schlick.conductor(1.0, eta, k);
        for (a, b) in exact.to_array().into_iter().zip(schlick.to_array()) {
            assert!((a - b).abs() < 1e-6);
        }
        assert_eq!(FresnelModel::Schlick.conductor(0.0, eta, k), Rgb::WHITE);
        assert!((fresnel_schlick(0.5, 0.04) - (0.04 + 0.96 * 0.5f32.powi(5))).abs() < 1e-7);
        // A dielectric: the same at normal incidence from both sides, total internal
        // reflection beyond the critical angle, and the exact refraction cosine.
        for cos in [1.0f32, -1.0] {
            let (f, ..) = FresnelModel::Schlick.dielectric(cos, 1.5);
            assert!((f - 0.04).abs() < 1e-6);
        }
        assert_eq!(FresnelModel::Schlick.dielectric(-0.5, 1.5).0, 1.0);
        let exact = fresnel_dielectric(0.7, 1.5);
        let schlick = FresnelModel::Schlick.dielectric(0.7, 1.5);
        assert_eq!((exact.1, exact.2), (schlick.1, schlick.2));
        // Symmetric: from inside at the refracted angle, the same reflectance.
        let inside = FresnelModel::Schlick.dielectric(exact.1, 1.5);
        assert!((inside.0 - schlick.0).abs() < 1e-6);
    }

    #[test]
    fn diffuse_reflectance_matches_brute_force_integration() {
        for eta in [
            1.000_05f32,
            1.0005,
            1.2,
            1.333,
            1.49,
            1.5,
            2.0,
            3.0,
            1.0 / 1.49,
            0.5,
        ] {
            let want = fdr_brute_force(eta);
            let got = f64::from(fresnel_diffuse_reflectance(eta));
            assert!((got - want).abs() < 2e-6, "eta {eta}: {got} vs {want}");
        }
        assert_eq!(fresnel_diffuse_reflectance(1.0), 0.0);
        assert!(fresnel_diffuse_reflectance(f32::NAN).is_nan());
        assert!(fresnel_diffuse_reflectance(0.0).is_nan());
    }

    #[test]
    fn complex_sqrt_has_the_principal_branch() {
        for (re, im) in [
            (4.0, 0.0),
            (-4.0, 0.0),
            (-4.0, -1e-300),
            (3.0, 4.0),
            (-3.0, -4.0),
        ] {
            let z = Complex::new(re, im);
            let r = z.sqrt();
            assert!(r.re >= 0.0);
            let back = Complex::new(r.re * r.re - r.im * r.im, 2.0 * r.re * r.im);
            assert!((back - z).norm_sqr().sqrt() < 1e-12, "{z:?}: {r:?}");
        }
    }

    #[test]
    fn non_finite_input_gives_finite_output() {
        for v in [f32::NAN, f32::INFINITY, -f32::INFINITY] {
            assert!((0.0..=1.0).contains(&fresnel_conductor(v, 0.2, 3.0)));
            assert!((0.0..=1.0).contains(&fresnel_schlick(v, 0.04)));
            for model in [FresnelModel::Exact, FresnelModel::Schlick] {
                let f = model.conductor(v, Rgb::splat(0.2), Rgb::splat(3.0));
                assert!(f.is_finite(), "{model:?} {v}");
            }
        }
        assert!((0.0..=1.0).contains(&fresnel_conductor(0.5, f32::NAN, f32::INFINITY)));
    }
}
