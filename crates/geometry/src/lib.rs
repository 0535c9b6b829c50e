//! luxel's meshes.
pub mod mesh;

pub use mesh::{to_u32, FaceRange, MeshError, PolyMesh, TriMesh, NO_INDEX};
