//! Materials (BSDFs). Each works in a local shading frame whose `z` axis is the surface
//! normal on the side the material faces; `wi` points towards where light arrives from the
//! path's previous vertex (the camera side), `wo` the other way, both unit vectors.
//!
//! Conventions follow Mitsuba 3: [`Material::eval`] returns the BSDF times the cosine of
//! `wo` with the normal, [`Material::sample`] returns that quantity divided by the density
//! of the sampled direction, and materials are one-sided unless said otherwise: a direction
//! below the surface reflects nothing. The dielectrics ([`Dielectric`], [`RoughDielectric`])
//! handle both sides.
//!
//! | material | file | kind |
//! |---|---|---|
//! | [`Diffuse`] | `diffuse.rs` | Lambertian reflection |
//! | [`Mirror`] | `mirror.rs` | ideal mirror (Dirac delta) |
//! | [`Dielectric`] | `dielectric.rs` | smooth glass (Dirac deltas) |
//! | [`Conductor`] | `conductor.rs` | smooth metal (Dirac delta), named metals |
//! | [`RoughConductor`] | `roughconductor.rs` | microfacet metal |
//! | [`RoughDielectric`] | `roughdielectric.rs` | microfacet glass |
//! | [`Plastic`] | `plastic.rs` | diffuse base under a smooth coating |
//!
//! [`microfacet`] holds the facet distributions (GGX, Beckmann) the rough materials share,
//! [`fresnel`] the Fresnel reflectances. Every method is total: directions that are not
//! finite, lie in the surface's plane or make no valid configuration give black, 0 or
//! `None`, never NaN.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod microfacet;
pub mod mirror;
pub mod plastic;
pub mod roughconductor;
pub mod roughdielectric;

pub use conductor::{metal, Conductor, METAL_NAMES};
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use fresnel::FresnelModel;
pub use microfacet::{Distribution, Microfacet};
pub use mirror::Mirror;
pub use plastic::Plastic;
pub use roughconductor::RoughConductor;
pub use roughdielectric::RoughDielectric;

use luxel_math::{Point2, Rgb, Vector3};

/// A sampled outgoing direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The direction, in the local frame.
    pub wo: Vector3,
    /// `eval(wi, wo) / pdf`.
    pub weight: Rgb,
    /// The density of `wo` (per unit solid angle); 0 for a direction from a Dirac delta
    /// (`delta`).
    pub pdf: f32,
    /// Whether `wo` is the one direction of a Dirac delta (a mirror or a refraction), which
    /// no other sampling strategy can find.
    pub delta: bool,
    /// The relative index of refraction crossed (`η_t / η_i`; 1 for a reflection).
    pub eta: f32,
}

/// `x > 0`, false for NaN: the materials' guard against degenerate input, written as a
/// call so that `!positive(x)` reads as "not positive" (NaN included).
pub(crate) fn positive<T: PartialOrd + Default + Copy>(x: T) -> bool {
    x > T::default()
}

/// Finite and non-negative in every channel.
pub(crate) fn check_colour(name: &str, c: Rgb) -> Result<(), String> {
    if !(c.is_finite() && c.r >= 0.0 && c.g >= 0.0 && c.b >= 0.0) {
        return Err(format!(
            "{name} ({}, {}, {}) must be finite and non-negative",
            c.r, c.g, c.b
        ));
    }
    Ok(())
}

/// A material. A closed set, so that the render loop dispatches statically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Lambertian diffuse reflection.
    Diffuse(Diffuse),
    /// An ideal mirror.
    Mirror(Mirror),
    /// An ideal dielectric (glass).
    Dielectric(Dielectric),
    /// A smooth conductor (polished metal).
    Conductor(Conductor),
    /// A rough conductor (microfacet metal).
    RoughConductor(RoughConductor),
    /// A rough dielectric (frosted glass).
    RoughDielectric(RoughDielectric),
    /// Smooth plastic: a diffuse base under a dielectric coating.
    Plastic(Plastic),
}

impl Material {
    pub(crate) fn check(&self) -> Result<(), String> {
        match self {
            Material::Diffuse(d) => d.check(),
            Material::Mirror(m) => m.check(),
            Material::Dielectric(d) => d.check(),
            Material::Conductor(c) => c.check(),
            Material::RoughConductor(c) => c.check(),
            Material::RoughDielectric(d) => d.check(),
            Material::Plastic(p) => p.check(),
        }
    }

    /// Whether the material scatters only into Dirac deltas (its `eval` and `pdf` are 0
    /// everywhere): light sampling cannot help at it. True for the mirror, the smooth
    /// dielectric and the smooth conductor; false for plastic, whose diffuse part light
    /// sampling does reach (its specular samples are marked [`BsdfSample::delta`]).
    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(
            self,
            Material::Mirror(_) | Material::Dielectric(_) | Material::Conductor(_)
        )
    }

    /// A representative colour, for the debug albedo image: the diffuse reflectance of
    /// diffuse and plastic materials, the reflectance of the mirror, the specular
    /// reflectance of conductors, and white for the (lossless) dielectrics.
    #[must_use]
    pub fn albedo(&self) -> Rgb {
        match self {
            Material::Diffuse(d) => d.reflectance,
            Material::Mirror(m) => m.reflectance,
            Material::Dielectric(_) | Material::RoughDielectric(_) => Rgb::WHITE,
            Material::Conductor(c) => c.specular_reflectance,
            Material::RoughConductor(c) => c.specular_reflectance,
            Material::Plastic(p) => p.diffuse_reflectance,
        }
    }

    /// The BSDF times `|cos θ_o|` for the pair of local directions (for plastic, its diffuse
    /// part only).
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        match self {
            Material::Diffuse(d) => d.eval(wi, wo),
            Material::RoughConductor(c) => c.eval(wi, wo),
            Material::RoughDielectric(d) => d.eval(wi, wo),
            Material::Plastic(p) => p.eval(wi, wo),
            Material::Mirror(_) | Material::Dielectric(_) | Material::Conductor(_) => Rgb::BLACK,
        }
    }

    /// The density with which [`Self::sample`] picks `wo` given `wi` (for plastic, that of
    /// its diffuse part, including the probability of choosing it).
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        match self {
            Material::Diffuse(d) => d.pdf(wi, wo),
            Material::RoughConductor(c) => c.pdf(wi, wo),
            Material::RoughDielectric(d) => d.pdf(wi, wo),
            Material::Plastic(p) => p.pdf(wi, wo),
            Material::Mirror(_) | Material::Dielectric(_) | Material::Conductor(_) => 0.0,
        }
    }

    /// A direction `wo` for `wi` from the uniform samples `u` (a lobe choice) and `u2` (a
    /// direction), or `None` where the material scatters nothing (a one-sided material seen
    /// from below, a rough reflection that would leave below the surface).
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: f32, u2: Point2) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(d) => d.sample(wi, u2),
            Material::Mirror(m) => m.sample(wi),
            Material::Dielectric(d) => d.sample(wi, u),
            Material::Conductor(c) => c.sample(wi),
            Material::RoughConductor(c) => c.sample(wi, u2),
            Material::RoughDielectric(d) => d.sample(wi, u, u2),
            Material::Plastic(p) => p.sample(wi, u, u2),
        }
    }
}
