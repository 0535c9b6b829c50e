//! luxel's file formats.
pub mod error;
pub mod ply;

pub use error::Location;
