//! Microfacet distributions: the statistics of a rough surface's tiny mirror facets, shared
//! by the rough materials ([`super::RoughConductor`], [`super::RoughDielectric`]).
//!
//! A surface is modelled as a height field of facets whose normals `m` have the density
//! `D(m)` (per unit solid angle, normalised by projected area: `∫ D(m) cos θ_m dω_m = 1`).
//! Facets hide each other: Smith's masking function `G1(v, m) = 1 / (1 + Λ(v))` is the
//! fraction of facets of normal `m` seen from `v` (0 for a facet seen from behind), and
//! light is masked and shadowed independently, `G(wi, wo, m) = G1(wi, m) G1(wo, m)` (the
//! separable form, as Mitsuba uses). Directions are sampled by the distribution of visible
//! normals `D_wi(m) = G1(wi, m) max(0, wi · m) D(m) / cos θ_i` (Heitz and d'Eon, *Importance
//! Sampling Microfacet-Based BSDFs using the Distribution of Visible Normals*, EGSR 2014),
//! which integrates to 1 over `m` for every `wi`.
//!
//! Both distributions are anisotropic: `alpha_u` is the roughness along the local `x` axis
//! (Mitsuba's `u` tangent), `alpha_v` along `y`. With Mitsuba's convention, `alpha` is the
//! roughness parameter of the formulas below (for Beckmann, `√2` times the RMS slope). As a
//! guide (Mitsuba's): 0.001–0.01 is a smooth surface with slight imperfections, 0.1
//! relatively rough, 0.3–0.7 extremely rough. Values below `1e-4` are
//! treated as `1e-4`, as Mitsuba does (below that the lobes are not resolvable in `f32`).
//!
//! - **GGX** (Trowbridge–Reitz; Walter et al., *Microfacet Models for Refraction through
//!   Rough Surfaces*, EGSR 2007): `D(m) = 1 / (π α_u α_v (x²/α_u² + y²/α_v² + z²)²)`,
//!   exact `Λ(v) = (√(1 + α²tan²θ) − 1) / 2` (with `α²tan²θ = (α_u² v_x² + α_v² v_y²) /
//!   v_z²`); visible normals sampled exactly by Heitz, *Sampling the GGX Distribution of
//!   Visible Normals*, JCGT 7(4), 2018. Long tails: a glow around highlights.
//! - **Beckmann** (Gaussian slopes): `D(m) = exp(−(x²/α_u² + y²/α_v²) / z²) / (π α_u α_v
//!   z⁴)`, exact `Λ = (erf(a) − 1) / 2 + exp(−a²) / (2a√π)` with `a = 1 / (α tan θ)` (Mitsuba
//!   uses Walter's rational approximation, within 0.32 % of this); visible normals sampled
//!   exactly by inverting the conditional slope distribution (Jakob, *An Improved Visible
//!   Normal Sampling Routine for the Beckmann Distribution*, 2014), with a safeguarded Halley
//!   iteration in `f64`.
//!
//! | parameter | default | meaning |
//! |---|---|---|
//! | `distribution` | `Ggx` | [`Distribution::Ggx`] or [`Distribution::Beckmann`] (Mitsuba's rough materials default to Beckmann) |
//! | `alpha_u` | 0.1 | roughness along the local `x` axis, finite, in `(0, 10]` |
//! | `alpha_v` | 0.1 | roughness along the local `y` axis, finite, in `(0, 10]`; equal to `alpha_u` for an isotropic surface |

use luxel_math::{Point2, Vector3, Vector3d};
use std::f64::consts::PI;

use super::fresnel::narrow;

/// The smallest roughness used (Mitsuba's clamp); smaller values are raised to it.
pub const MIN_ALPHA: f32 = 1e-4;
/// The largest roughness [`Microfacet`]'s check accepts.
pub const MAX_ALPHA: f32 = 10.0;

/// `1 / √π`.
const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_3;

/// Which distribution of facet normals. See the [module documentation](self).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Distribution {
    /// Trowbridge–Reitz (GGX): long tails.
    #[default]
    Ggx,
    /// Beckmann: Gaussian slopes, short tails.
    Beckmann,
}

/// An anisotropic microfacet distribution. See the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Microfacet {
    /// The distribution of normals.
    pub distribution: Distribution,
    /// Roughness along the local `x` axis, `(0, 10]`.
    pub alpha_u: f32,
    /// Roughness along the local `y` axis, `(0, 10]`.
    pub alpha_v: f32,
}

impl Default for Microfacet {
    fn default() -> Self {
        Self::isotropic(Distribution::Ggx, 0.1)
    }
}

impl Microfacet {
    /// The isotropic distribution of roughness `alpha`.
    #[must_use]
    pub fn isotropic(distribution: Distribution, alpha: f32) -> Self {
        Self {
            distribution,
            alpha_u: alpha,
            alpha_v: alpha,
        }
    }

    /// Both roughness values finite and in `(0, MAX_ALPHA]`; `what` names the material.
    pub(crate) fn check(&self, what: &str) -> Result<(), String> {
        for (name, a) in [("alpha_u", self.alpha_u), ("alpha_v", self.alpha_v)] {
            if !(a > 0.0 && a <= MAX_ALPHA) {
                return Err(format!(
                    "{what} {name} {a} must be finite and in (0, {MAX_ALPHA}]"
                ));
            }
        }
        Ok(())
    }

    /// `(α_u, α_v)` in `f64`, raised to [`MIN_ALPHA`] (and NaN to it too).
    fn alphas(&self) -> (f64, f64) {
        let clamp = |a: f32| f64::from(a.max(MIN_ALPHA));
        (clamp(self.alpha_u), clamp(self.alpha_v))
    }

    /// The density of facet normals `D(m)` for a unit `m` (0 below the surface).
    #[must_use]
    pub fn d(&self, m: Vector3) -> f32 {
        narrow(self.d64(m.as_f64()))
    }

    /// Smith's masking function `G1(v, m)` for a unit direction `v` and facet normal `m`: 0
    /// when the facet is seen from behind (`v · m` and `v_z` of opposite signs or zero).
    #[must_use]
    pub fn g1(&self, v: Vector3, m: Vector3) -> f32 {
        narrow(self.g1_64(v.as_f64(), m.as_f64()))
    }

    /// Smith's `Λ(v)`, with `G1 = 1 / (1 + Λ)` for facets facing `v`: `∞` for a direction in
    /// the surface's plane.
    #[must_use]
    pub fn lambda(&self, v: Vector3) -> f32 {
        narrow(self.lambda64(v.as_f64()))
    }

    /// The separable masking–shadowing function `G1(wi, m) G1(wo, m)`.
    #[must_use]
    pub fn g(&self, wi: Vector3, wo: Vector3, m: Vector3) -> f32 {
        let m = m.as_f64();
        narrow(self.g1_64(wi.as_f64(), m) * self.g1_64(wo.as_f64(), m))
    }

    /// The density of visible normals `D_wi(m) = G1(wi, m) max(0, wi · m) D(m) / cos θ_i`
    /// for `wi` above the surface (0 otherwise).
    #[must_use]
    pub fn pdf_visible(&self, wi: Vector3, m: Vector3) -> f32 {
        narrow(self.pdf_visible64(wi.as_f64(), m.as_f64()))
    }

    /// A facet normal drawn from [`Self::pdf_visible`] for `wi` above the surface, from the
    /// uniform sample `u`; `None` for `wi` below or in the surface or not finite.
    #[must_use]
    pub fn sample_visible(&self, wi: Vector3, u: Point2) -> Option<Vector3> {
        self.sample_visible64(wi.as_f64(), u).map(Vector3d::as_f32)
    }

    pub(crate) fn d64(&self, m: Vector3d) -> f64 {
        let (au, av) = self.alphas();
        let z = m.z;
        if !super::positive(z) {
            return 0.0;
        }
        let (x, y) = (m.x / au, m.y / av);
        let d = match self.distribution {
            Distribution::Ggx => {
                let t = x * x + y * y + z * z;
                1.0 / (PI * au * av * t * t)
            }
            Distribution::Beckmann => {
                let z2 = z * z;
                (-(x * x + y * y) / z2).exp() / (PI * au * av * z2 * z2)
            }
        };
        if d.is_finite() {
            d
        } else {
            0.0
        }
    }

    pub(crate) fn lambda64(&self, v: Vector3d) -> f64 {
        let (au, av) = self.alphas();
        let xy = (au * v.x) * (au * v.x) + (av * v.y) * (av * v.y);
        if xy == 0.0 {
            return 0.0;
        }
        // α² tan² θ.
        let t2 = xy / (v.z * v.z);
        if t2.is_nan() {
            return f64::NAN;
        }
        match self.distribution {
            Distribution::Ggx => 0.5 * ((1.0 + t2).sqrt() - 1.0),
            Distribution::Beckmann => {
                let a = 1.0 / t2.sqrt();
                if a == 0.0 {
                    return f64::INFINITY;
                }
                if a > 26.0 {
                    // exp(−a²) underflows: no masking left.
                    return 0.0;
                }
                // (erf(a) − 1) / 2 + exp(−a²) / (2a√π), with erf(a) − 1 = −erfc(a) exactly.
                (0.5 * ((-a * a).exp() * FRAC_1_SQRT_PI / a - erfc(a))).max(0.0)
            }
        }
    }

    pub(crate) fn g1_64(&self, v: Vector3d, m: Vector3d) -> f64 {
        if !super::positive(v.dot(m) * v.z) {
            return 0.0;
        }
        let l = self.lambda64(v);
        if l.is_nan() {
            return 0.0;
        }
        1.0 / (1.0 + l)
    }

    pub(crate) fn pdf_visible64(&self, wi: Vector3d, m: Vector3d) -> f64 {
        if !super::positive(wi.z) {
            return 0.0;
        }
        let cos_m = wi.dot(m);
        if !super::positive(cos_m) {
            return 0.0;
        }
        let p = self.g1_64(wi, m) * cos_m * self.d64(m) / wi.z;
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    pub(crate) fn sample_visible64(&self, wi: Vector3d, u: Point2) -> Option<Vector3d> {
        if !(wi.z > 0.0 && wi.is_finite()) {
            return None;
        }
        let (u1, u2) = (f64::from(u.x), f64::from(u.y));
        if !(u1.is_finite() && u2.is_finite()) {
            return None;
        }
        let (u1, u2) = (u1.clamp(0.0, 1.0), u2.clamp(0.0, 1.0));
        let (au, av) = self.alphas();
        // Stretch the configuration so that the roughness is 1 (both samplers work there).
        let stretched = Vector3d::new(au * wi.x, av * wi.y, wi.z).try_normalize()?;
        let m = match self.distribution {
            Distribution::Ggx => {
                let n = sample_ggx_visible_11(stretched, u1, u2);
                // Unstretch the normal (normals transform by the inverse transpose).
                Vector3d::new(au * n.x, av * n.y, n.z.max(0.0))
            }
            Distribution::Beckmann => {
                let (sx, sy) = sample_beckmann_slopes_11(stretched, u1, u2);
                Vector3d::new(-sx * au, -sy * av, 1.0)
            }
        };
        let m = m.try_normalize()?;
        (m.is_finite() && m.z > 0.0).then_some(m)
    }
}

/// Heitz 2018: the visible normal of the roughness-1 GGX distribution (a hemisphere of unit
/// radius) for the unit `v` above the surface. The projected hemisphere seen from `v` is a
/// disk whose lower half is squashed by `cos θ_v`: sample the disk uniformly, warp it, and
/// lift the point onto the hemisphere.
fn sample_ggx_visible_11(v: Vector3d, u1: f64, u2: f64) -> Vector3d {
    // An orthonormal basis (t1, t2, v), t1 horizontal.
    let len2 = v.x * v.x + v.y * v.y;
    let t1 = if len2 > 0.0 {
        Vector3d::new(-v.y, v.x, 0.0) / len2.sqrt()
    } else {
        Vector3d::new(1.0, 0.0, 0.0)
    };
    let t2 = v.cross(t1);
    // A uniform point on the unit disk (polar map).
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let p1 = r * phi.cos();
    let mut p2 = r * phi.sin();
    // Squash the half of the disk that the hemisphere's lower rim covers.
    let s = 0.5 * (1.0 + v.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    // Lift onto the hemisphere.
    let p3 = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    t1 * p1 + t2 * p2 + v * p3
}

/// Jakob 2014 / Heitz–d'Eon 2014: the slopes `(x̃, ỹ)` (facet normal `∝ (−x̃, −ỹ, 1)`) of a
/// visible normal of the roughness-1 Beckmann distribution for the unit `v` above the
/// surface, from two uniform numbers.
///
/// In a frame where `v = (sin θ, 0, cos θ)`, the visible slopes have the density
/// `∝ (cos θ − x̃ sin θ) exp(−x̃² − ỹ²)` for `x̃ < cot θ`: `ỹ` is an independent Gaussian of
/// variance 1/2, and `x̃` has the cumulative distribution
/// `C(x̃) = (1 + erf(x̃) + tan θ exp(−x̃²) / √π) / (1 + erf(cot θ) + tan θ exp(−cot² θ) / √π)`,
/// inverted by Halley's method safeguarded by bisection. The slopes are then rotated to
/// `v`'s azimuth.
fn sample_beckmann_slopes_11(v: Vector3d, u1: f64, u2: f64) -> (f64, f64) {
    let sin_theta = (v.x * v.x + v.y * v.y).sqrt();
    let cos_theta = v.z;
    // The independent component: a Gaussian of variance 1/2, erfinv(2 u2 − 1).
    let sy = -erfc_inv(2.0 * u2);
    let sx = if sin_theta <= 1e-9 * cos_theta {
        // Normal incidence: both slopes are plain Gaussians.
        -erfc_inv(2.0 * u1)
    } else {
        let tan_theta = sin_theta / cos_theta;
        let cot_theta = cos_theta / sin_theta;
        invert_beckmann_cdf(tan_theta, cot_theta, u1)
    };
    // Rotate from the frame of v's azimuth into the local frame.
    let (cos_phi, sin_phi) = if sin_theta > 0.0 {
        (v.x / sin_theta, v.y / sin_theta)
    } else {
        (1.0, 0.0)
    };
    (cos_phi * sx - sin_phi * sy, sin_phi * sx + cos_phi * sy)
}

/// The `x̃ <= cot θ` with `C(x̃) = u` (see [`sample_beckmann_slopes_11`]).
fn invert_beckmann_cdf(tan_theta: f64, cot_theta: f64, u: f64) -> f64 {
    // Unnormalised CDF: 1 + erf(x) + tan θ exp(−x²) / √π, with 1 + erf(x) = erfc(−x)
    // computed without cancellation in the lower tail.
    let cdf = |x: f64, e: f64| erfc_with_gaussian(-x, e) + tan_theta * FRAC_1_SQRT_PI * e;
    let hi0 = cot_theta;
    let target = u * cdf(hi0, (-hi0 * hi0).exp());
    // Below −8 (in units of the slope deviation) lies less than 1e-28 of the mass, apart
    // from the tan θ term, which also vanishes there.
    let (mut lo, mut hi) = ((-8.0f64).min(hi0 - 1.0), hi0);
    if target <= cdf(lo, (-lo * lo).exp()) {
        return lo;
    }
    // Start from (an approximation of) the normal-incidence answer, close for small θ.
    let mut x = (-erfc_inv_guess(2.0 * u)).clamp(lo, hi);
    for _ in 0..100 {
        let e = (-x * x).exp();
        let value = cdf(x, e) - target;
        if value == 0.0 {
            return x;
        }
        if value > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        // Halley's step with the density C' = (2 / √π) e^{−x²} (1 − x tan θ) (>= 0 for
        // x <= cot θ) and its derivative C'' = (2 / √π) e^{−x²} (−2x (1 − x tan θ) − tan θ).
        let d1 = 2.0 * FRAC_1_SQRT_PI * e * (1.0 - x * tan_theta);
        let d2 = 2.0 * FRAC_1_SQRT_PI * e * (-2.0 * x * (1.0 - x * tan_theta) - tan_theta);
        let den = 2.0 * d1 * d1 - value * d2;
        // (No step where the density vanishes, at cot θ: there only bisection moves.)
        let next = if d1 > 0.0 && den > 0.0 {
            x - 2.0 * value * d1 / den
        } else {
            f64::NAN
        };
        // Converged when Newton's step |value / C'| is below 1e-9 (Halley's own step can be
        // tiny far from the root, where the density vanishes near cot θ); Halley converges
        // cubically, so the error is then far below f32's.
        if (value / d1).abs() <= 1e-9 * (1.0 + x.abs()) {
            return next.clamp(lo, hi);
        }
        // Outside the bracket (or a vanishing density at cot θ): bisect instead.
        x = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 1e-14 {
            break;
        }
    }
    x
}

/// The complementary error function `erfc(x) = 1 − erf(x)`, to about 1e-13 relative
/// accuracy (1e-15 away from 2): by the series `erf(x) = (2/√π) e^{−x²} Σ 2ⁿ x^{2n+1} /
/// (1·3·…·(2n+1))` (all terms positive) below 2, by the continued fraction
/// `erfc(x) = (e^{−x²}/√π) / (x + (1/2)/(x + 1/(x + (3/2)/(x + …))))` above (Abramowitz and
/// Stegun 7.1.6 and 7.1.14), and `erfc(−x) = 2 − erfc(x)`.
pub(crate) fn erfc(x: f64) -> f64 {
    erfc_with_gaussian(x, (-x * x).exp())
}

/// [`erfc`] given `e = exp(−x²)`, which the callers need too.
fn erfc_with_gaussian(x: f64, e: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc_with_gaussian(-x, e);
    }
    if x < 2.0 {
        let x2 = 2.0 * x * x;
        let mut term = x;
        let mut sum = x;
        for f in INV_ODD {
            term *= x2 * f;
            sum += term;
            if term <= 1e-17 * sum {
                break;
            }
        }
        return 1.0 - 2.0 * FRAC_1_SQRT_PI * e * sum;
    }
    if x > 27.0 {
        return 0.0;
    }
    // The continued fraction, evaluated from the tail, as deep as full precision needs.
    let levels: u32 = if x < 2.5 {
        56
    } else if x < 3.0 {
        40
    } else if x < 4.0 {
        24
    } else {
        16
    };
    let mut k = x;
    for n in (1..=levels).rev() {
        k = x + 0.5 * f64::from(n) / k;
    }
    e * FRAC_1_SQRT_PI / k
}

/// `1 / (2n + 1)` for `n = 1, 2, …`: the series of [`erfc`] needs at most 33 terms below 2.
const INV_ODD: [f64; 40] = {
    let mut t = [0.0; 40];
    let mut n = 0;
    while n < 40 {
        #[allow(clippy::cast_precision_loss)]
        let odd = (2 * n + 3) as f64;
        t[n] = 1.0 / odd;
        n += 1;
    }
    t
};

/// Winitzki's approximation (2008) of the inverse of [`erfc`], within about 2e-3 relative:
/// `erfinv(z) ≈ sgn(z) sqrt(sqrt(b² − L / a) − b)`, `b = 2 / (π a) + L / 2`,
/// `L = ln(1 − z²) = ln(p (2 − p))` for `z = 1 − p`, `a = 0.147`.
fn erfc_inv_guess(p: f64) -> f64 {
    const A: f64 = 0.147;
    let (q, sign) = if p > 1.0 { (2.0 - p, -1.0) } else { (p, 1.0) };
    let q = q.max(1e-300);
    let l = (q * (2.0 - q)).ln();
    let b = 2.0 / (PI * A) + 0.5 * l;
    sign * ((b * b - l / A).sqrt() - b).max(0.0).sqrt()
}

/// The inverse of [`erfc`]: the `x` with `erfc(x) = p` for `p` in `[0, 2]` (clamped to
/// `(1e-300, 2 − 1e-300)`, so the result stays finite), by Newton's method on `ln erfc`
/// from Winitzki's approximation of the inverse error function.
pub(crate) fn erfc_inv(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if p > 1.0 {
        return -erfc_inv(2.0 - p);
    }
    let p = p.max(1e-300);
    let mut x = erfc_inv_guess(p);
    let ln_p = p.ln();
    for _ in 0..20 {
        let g = (-x * x).exp();
        let e = erfc_with_gaussian(x, g);
        if !super::positive(e) {
            break;
        }
        // h(x) = ln erfc(x) − ln p, h'(x) = −(2/√π) e^{−x²} / erfc(x).
        let h = e.ln() - ln_p;
        let dh = -2.0 * FRAC_1_SQRT_PI * g / e;
        let step = h / dh;
        x -= step;
        if step.abs() <= 1e-13 * (1.0 + x.abs()) {
            break;
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Rng;
    use luxel_testkit::{DirectionHistogram, SphereDomain};

    fn dist(d: Distribution, au: f32, av: f32) -> Microfacet {
        Microfacet {
            distribution: d,
            alpha_u: au,
            alpha_v: av,
        }
    }

    /// `∫ f(m) dω` over the upper hemisphere, by the midpoint rule in `(cos θ, φ)` with
    /// `cos θ = 1 − s²` (cells concentrate near the pole, where the lobes are narrow).
    fn hemisphere_integral(f: impl Fn(Vector3d) -> f64, n: usize) -> f64 {
        let mut sum = 0.0;
        #[allow(clippy::cast_precision_loss)]
        let nf = n as f64;
        for i in 0..n {
            #[allow(clippy::cast_precision_loss)]
            let s = (i as f64 + 0.5) / nf;
            let cos = 1.0 - s * s;
            let sin = (1.0 - cos * cos).max(0.0).sqrt();
            // d(cos θ) = 2s ds.
            let w_theta = 2.0 * s / nf;
            for j in 0..2 * n {
                #[allow(clippy::cast_precision_loss)]
                let phi = (j as f64 + 0.5) / (2.0 * nf) * 2.0 * PI;
                let m = Vector3d::new(sin * phi.cos(), sin * phi.sin(), cos);
                sum += f(m) * w_theta * (PI / nf);
            }
        }
        sum
    }

    #[test]
    fn erfc_matches_reference_values() {
        // Values of erfc from Python's math.erfc (the C library's, correctly rounded to
        // about 1 ulp).
        let cases = [
            (0.0, 1.0),
            (0.1, 0.887_537_083_981_715_2),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (1.999, 0.004_698_443_348_629_488),
            (2.0, 0.004_677_734_981_047_265),
            (2.499, 0.000_409_135_755_744_605_4),
            (2.5, 0.000_406_952_017_444_958_9),
            (3.0, 2.209_049_699_858_543_8e-5),
            (5.0, 1.537_459_794_428_035_1e-12),
            (10.0, 2.088_487_583_762_545e-45),
            (-1.0, 1.842_700_792_949_715),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 3e-13,
                "erfc({x}) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn erfc_inv_inverts_erfc() {
        for p in [
            1e-300, 1e-30, 1e-8, 0.001, 0.1, 0.5, 0.999, 1.0, 1.3, 1.999_999, 2.0,
        ] {
            let x = erfc_inv(p);
            assert!(x.is_finite(), "{p}");
            if p > 1e-300 && p < 2.0 {
                let back = erfc(x);
                assert!(
                    ((back - p) / p).abs() < 1e-12,
                    "erfc(erfc_inv({p})) = {back}"
                );
            }
        }
        assert_eq!(erfc_inv(1.0), 0.0);
    }

    #[test]
    fn the_beckmann_slope_cdf_is_inverted_exactly() {
        for theta in [1e-6f64, 0.05, 0.38, 0.8, 0.85, 1.2, 1.29, 1.5, 1.570_6] {
            // tan and cot as the sampler computes them (their product is not exactly 1).
            let (tan, cot) = (theta.sin() / theta.cos(), theta.cos() / theta.sin());
            let cdf = |x: f64| {
                let num = erfc(-x) + tan * FRAC_1_SQRT_PI * (-x * x).exp();
                let den = erfc(-cot) + tan * FRAC_1_SQRT_PI * (-cot * cot).exp();
                num / den
            };
            for i in 0..=10_000 {
                let u = f64::from(i) / 10_000.0;
                let x = invert_beckmann_cdf(tan, cot, u);
                assert!(x <= cot && x >= -8.0, "θ {theta} u {u}: {x}");
                let back = cdf(x);
                assert!((back - u).abs() < 1e-9, "θ {theta} u {u}: C({x}) = {back}");
            }
        }
    }

    #[test]
    fn visible_normal_sampling_matches_its_density() {
        // Chi-square of the facet normals themselves (not the directions they reflect to)
        // over the hemisphere, against D_wi.
        const CASES: usize = 18;
        let mut rng = Rng::new(11, 0);
        let mut failures = Vec::new();
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            for (au, av) in [(0.1f32, 0.1f32), (0.3, 0.75), (0.8, 0.2)] {
                let mf = dist(d, au, av);
                for theta in [0.05f64, 1.0, 1.49] {
                    let (s, c) = (theta.sin(), theta.cos());
                    let wi = Vector3d::new(s * 0.7f64.cos(), s * 0.7f64.sin(), c);
                    let mut h = DirectionHistogram::new(SphereDomain::Hemisphere, 20, 40);
                    for _ in 0..100_000 {
                        let m = mf.sample_visible64(wi, rng.uniform_2d()).unwrap();
                        h.add([m.x, m.y, m.z]);
                    }
                    let e = h
                        .expected_counts(|m| mf.pdf_visible64(wi, Vector3d::new(m[0], m[1], m[2])));
                    if let Err(e) = h.chi2_test(&e, 0.01, CASES).verdict() {
                        failures.push(format!("{d:?} {au} {av} θ {theta}: {e}"));
                    }
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    }

    #[test]
    fn projected_area_of_the_facets_is_one() {
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            for (au, av) in [(0.1, 0.1), (0.3, 0.3), (0.8, 0.8), (0.1, 0.4), (0.7, 0.2)] {
                let mf = dist(d, au, av);
                let area = hemisphere_integral(|m| mf.d64(m) * m.z, 600);
                // GGX's tails beyond the grid's resolution are below this tolerance.
                assert!((area - 1.0).abs() < 3e-4, "{d:?} {au} {av}: {area}");
            }
        }
    }

    #[test]
    fn g1_is_the_visible_projected_area_ratio() {
        // For Smith's model, ∫ G1(v, m) max(0, v · m) D(m) dm = cos θ_v: the facets seen from
        // v cover the same projected area as the surface. So G1 = cos θ_v / ∫ max(0, v · m)
        // D(m) dm, integrated here by brute force.
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            for (au, av) in [(0.3, 0.3), (0.8, 0.8), (0.2, 0.6)] {
                let mf = dist(d, au, av);
                for (theta, phi) in [(0.3f64, 0.0f64), (1.0, 0.7), (1.4, 2.0)] {
                    let v = Vector3d::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    );
                    let visible = hemisphere_integral(|m| v.dot(m).max(0.0) * mf.d64(m), 600);
                    let want = v.z / visible;
                    let got = mf.g1_64(v, Vector3d::new(0.0, 0.0, 1.0));
                    assert!(
                        (got - want).abs() < 3e-4 * want,
                        "{d:?} {au} {av} θ {theta}: G1 {got}, brute force {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn g1_known_values() {
        // Isotropic GGX at α tan θ = 1: 2 / (1 + √2).
        let ggx = dist(Distribution::Ggx, 0.5, 0.5);
        let theta = 2.0f64.atan(); // tan θ = 2
        let v = Vector3d::new(theta.sin(), 0.0, theta.cos());
        let z = Vector3d::new(0.0, 0.0, 1.0);
        assert!((ggx.g1_64(v, z) - 2.0 / (1.0 + 2.0f64.sqrt())).abs() < 1e-12);
        // Beckmann at a = 1: Λ = (erf(1) − 1) / 2 + e⁻¹ / (2√π), erf(1) from tables.
        let beck = dist(Distribution::Beckmann, 0.5, 0.5);
        let erf1 = 0.842_700_792_949_714_9;
        let lambda = (erf1 - 1.0) / 2.0 + (-1.0f64).exp() / (2.0 * PI.sqrt());
        assert!((beck.g1_64(v, z) - 1.0 / (1.0 + lambda)).abs() < 1e-12);
        // Normal incidence: no masking; behind the facet: nothing.
        assert_eq!(beck.g1_64(z, z), 1.0);
        // A facet seen from behind (v · m < 0 with v above) masks everything.
        let away = Vector3d::new(-0.9, 0.0, 0.19f64.sqrt());
        let v = Vector3d::new(0.6, 0.0, 0.8);
        assert!(v.dot(away) < 0.0);
        assert_eq!(ggx.g1_64(v, away), 0.0);
        // From below, a facet that faces down relative to v (as in a refraction) is seen.
        let below = Vector3d::new(0.0, 0.6, -0.8);
        assert!(ggx.g1_64(below, z) > 0.0);
        assert_eq!(ggx.g1(Vector3::new(1.0, 0.0, 0.0), Vector3::Z), 0.0);
    }

    #[test]
    fn visible_normals_integrate_to_one_and_samples_stay_above() {
        let mut rng = Rng::new(5, 1);
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            for (au, av) in [(0.1, 0.1), (0.5, 0.2), (1.5, 1.5)] {
                let mf = dist(d, au, av);
                for theta in [0.0f64, 0.8, 1.45] {
                    let wi = Vector3d::new(theta.sin() * 0.6, theta.sin() * 0.8, theta.cos());
                    let total = hemisphere_integral(|m| mf.pdf_visible64(wi, m), 600);
                    assert!(
                        (total - 1.0).abs() < 3e-4,
                        "{d:?} {au} {av} {theta}: {total}"
                    );
                    for _ in 0..2000 {
                        let m = mf.sample_visible64(wi, rng.uniform_2d()).unwrap();
                        assert!(m.z > 0.0 && wi.dot(m) > -1e-9);
                        assert!((m.length() - 1.0).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn degenerate_input_is_refused_not_propagated() {
        let mf = Microfacet::default();
        let u = Point2::new(0.5, 0.5);
        for wi in [
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(f32::NAN, 0.0, 1.0),
            Vector3::new(f32::INFINITY, 0.0, 1.0),
        ] {
            assert!(mf.sample_visible(wi, u).is_none(), "{wi:?}");
            assert_eq!(mf.pdf_visible(wi, Vector3::Z), 0.0);
        }
        let beck = dist(Distribution::Beckmann, 0.3, 0.3);
        for u in [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.999_999_94, 1e-30),
        ] {
            for wi in [Vector3::Z, Vector3::new(0.999_6, 0.0, 0.028_3)] {
                let m = beck.sample_visible(wi, u).unwrap();
                assert!(m.is_finite() && m.z > 0.0, "{u:?}: {m:?}");
                // GGX at u = 1 (outside [0, 1)) lands on the horizon, which is refused.
                if let Some(m) = mf.sample_visible(wi, u) {
                    assert!(m.is_finite() && m.z > 0.0, "{u:?}: {m:?}");
                }
            }
        }
        assert!(beck
            .sample_visible(Vector3::Z, Point2::new(f32::NAN, 0.5))
            .is_none());
        assert_eq!(mf.d(Vector3::new(f32::NAN, 0.0, 1.0)), 0.0);
        assert_eq!(mf.g1(Vector3::new(f32::NAN, 0.0, 1.0), Vector3::Z), 0.0);
        // Tiny and NaN roughness are raised to the minimum: finite everywhere.
        let tiny = dist(Distribution::Beckmann, 1e-30, f32::NAN);
        assert!(tiny.d(Vector3::Z).is_finite() && tiny.d(Vector3::Z) > 0.0);
    }

    #[test]
    fn check_refuses_bad_roughness() {
        for a in [0.0, -0.1, 10.5, f32::NAN, f32::INFINITY] {
            let err = dist(Distribution::Ggx, a, 0.1)
                .check("roughconductor")
                .unwrap_err();
            assert!(err.contains("alpha_u") && err.contains("(0, 10]"), "{err}");
            assert!(dist(Distribution::Ggx, 0.1, a).check("x").is_err());
        }
        assert!(dist(Distribution::Beckmann, 10.0, 1e-6).check("x").is_ok());
    }
}
