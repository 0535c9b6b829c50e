//! luxel's mathematical foundation.
pub mod color;
pub mod vector;

pub use color::Rgb;
pub use vector::{Normal3, Normal3d, Point2, Point3, Point3d, Vector3, Vector3d};
