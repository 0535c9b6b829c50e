//! Materials (BSDFs). Each works in a local shading frame whose `z` axis is the surface
//! normal on the side the material faces; `wi` points towards where light arrives from the
//! path's previous vertex (the camera side), `wo` the other way, both unit vectors.
//!
//! Conventions follow Mitsuba 3: [`Material::eval`] returns the BSDF times the cosine of
//! `wo` with the normal, [`Material::sample`] returns that quantity divided by the density
//! of the sampled direction, and materials are one-sided unless said otherwise: a direction
//! below the surface reflects nothing.

pub mod diffuse;

pub use diffuse::Diffuse;

use luxel_math::{Point2, Rgb, Vector3};

/// A sampled outgoing direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The direction, in the local frame.
    pub wo: Vector3,
    /// `eval(wi, wo) / pdf`.
    pub weight: Rgb,
    /// The density of `wo` (per unit solid angle).
    pub pdf: f32,
}

/// A material. A closed set, so that the render loop dispatches statically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Lambertian diffuse reflection.
    Diffuse(Diffuse),
}

impl Material {
    pub(crate) fn check(&self) -> Result<(), String> {
        match self {
            Material::Diffuse(d) => d.check(),
        }
    }

    /// The BSDF times `|cos θ_o|` for the pair of local directions.
    #[must_use]
    pub fn eval(&self, wi: Vector3, wo: Vector3) -> Rgb {
        match self {
            Material::Diffuse(d) => d.eval(wi, wo),
        }
    }

    /// The density with which [`Self::sample`] picks `wo` given `wi`.
    #[must_use]
    pub fn pdf(&self, wi: Vector3, wo: Vector3) -> f32 {
        match self {
            Material::Diffuse(d) => d.pdf(wi, wo),
        }
    }

    /// A direction `wo` for `wi` from the uniform sample `u`, or `None` where the material
    /// reflects nothing (`wi` below the surface).
    #[must_use]
    pub fn sample(&self, wi: Vector3, u: Point2) -> Option<BsdfSample> {
        match self {
            Material::Diffuse(d) => d.sample(wi, u),
        }
    }
}
