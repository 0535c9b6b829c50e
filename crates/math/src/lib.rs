//! luxel's mathematical foundation: geometry types, transforms, colour, random numbers and
//! sampling warps. It knows nothing of meshes or scenes.
//!
//! - [`Point3`], [`Vector3`] and [`Normal3`] (with `f64` forms [`Point3d`], [`Vector3d`],
//!   [`Normal3d`], and [`Point2`]): distinct types over glam, so that mixing them is a type
//!   error.
//! - [`Transform`]: a 4x4 matrix with its inverse, named by direction (`world_from_object`).
//! - [`Bounds3`] / [`Bounds3d`]: axis-aligned boxes with the ray-box slab test.
//! - [`Frame`]: an orthonormal basis around a normal, for shading space.
//! - [`Rgb`]: linear colour, with sRGB encoding ([`srgb_encode`], [`Rgb::to_srgb8`]).
//! - [`Rng`]: a counter-based generator keyed by `(seed, pixel, sample)`.
//! - [`sampling`]: warps from `[0, 1)^2` to the sphere, hemisphere, disk and triangle, with
//!   their pdfs.
//!
//! # Example
//! Cosine-sample a direction around a surface normal and bring it to world space:
//! ```
//! use luxel_math::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
//! use luxel_math::{Frame, Normal3, Point3, Rng, Transform, Vector3};
//!
//! let world_from_object = Transform::translate(Vector3::new(0.0, 1.0, 0.0))
//!     * Transform::rotate_x(core::f32::consts::FRAC_PI_2);
//! let normal = world_from_object
//!     .transform_normal(Normal3::new(0.0, 0.0, 1.0))
//!     .normalize();
//! let hit_point = world_from_object.transform_point(Point3::ORIGIN);
//! assert!((hit_point.y - 1.0).abs() < 1e-6);
//!
//! let mut rng = Rng::for_sample(42, 7, 0);
//! let local = sample_cosine_hemisphere(rng.uniform_2d());
//! let pdf = cosine_hemisphere_pdf(local.z);
//! let world = Frame::from_normal(normal).from_local(local);
//!
//! assert!(world.dot_normal(normal) >= 0.0 && pdf >= 0.0);
//! assert!((world.length() - 1.0).abs() < 1e-5);
//! ```

#![warn(missing_docs)]

pub mod bounds;
pub mod color;
pub mod frame;
pub mod rng;
pub mod sampling;
pub mod transform;
pub mod vector;

pub use bounds::{Bounds3, Bounds3d};
pub use color::{srgb_decode, srgb_encode, Rgb};
pub use frame::Frame;
pub use rng::Rng;
pub use transform::Transform;
pub use vector::{Normal3, Normal3d, Point2, Point3, Point3d, Vector3, Vector3d};

/// The floating-point type of rendering: positions, directions, radiance.
pub type Float = f32;

/// `pi`.
pub const PI: Float = core::f32::consts::PI;
/// `1 / pi`.
pub const INV_PI: Float = core::f32::consts::FRAC_1_PI;
/// `1 / (2 pi)`.
pub const INV_2PI: Float = 0.5 * core::f32::consts::FRAC_1_PI;
/// `1 / (4 pi)`.
pub const INV_4PI: Float = 0.25 * core::f32::consts::FRAC_1_PI;
/// `pi / 2`.
pub const PI_OVER_2: Float = core::f32::consts::FRAC_PI_2;
/// `pi / 4`.
pub const PI_OVER_4: Float = core::f32::consts::FRAC_PI_4;
