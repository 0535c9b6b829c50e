//! Materials (BSDFs). Each works in a local shading frame whose `z` axis is the surface
//! normal on the side the material faces; `wi` points towards where light arrives from the
//! path's previous vertex (the camera side), `wo` the other way, both unit vectors.
//!
//! Conventions follow Mitsuba 3: [`Material::eval`] returns the BSDF times the cosine of
//! `wo` with the normal, [`Material::sample`] returns that quantity divided by the density
//! of the sampled direction, and materials are one-sided unless said otherwise: a direction
//! below the surface reflects nothing.

pub mod dielectric;
pub mod diffuse;
pub mod mirror;

pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use mirror::Mirror;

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
}

impl Material {
    pub(crate) fn check(&self) -> Result<(), String> {
        match self {
            Material::Diffuse(d) => d.check(),
            Material::Mirror(m) => m.check(),
            Material::Dielectric(d) => d.check(),
        }
    }

    /// Whether the material scatters only into Dirac deltas (its `eval` and `pdf` are 0
    /// everywhere): light sampling cannot help at it.
    #[must_use]
    pub fn is_delta(&self) -> bool {
        matches!(self, Material::Mirror(_) | Material::Dielectric(_))
    }

    /// The BSDF times `|cos θ_o|` for the pair of local directions.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        match self {
            Material::Diffuse(d) => d.eval(wi, wo),
            Material::Mirror(_) | Material::Dielectric(_) => Rgb::BLACK,
        }
    }

    /// The density with which [`Self::sample`] picks `wo` given `wi`.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        match self {
            Material::Diffuse(d) => d.pdf(wi, wo),
            Material::Mirror(_) | Material::Dielectric(_) => 0.0,
        }
    }

    /// A direction `wo` for `wi` from the uniform samples `u` (a lobe choice) and `u2` (a
    /// direction), or `None` where the material scatters nothing (a one-sided material seen
    /// from below).
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: f32, u2: Point2) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(d) => d.sample(wi, u2),
            Material::Mirror(m) => m.sample(wi),
            Material::Dielectric(d) => d.sample(wi, u),
        }
    }
}
