//! luxel's meshes.
pub mod halfedge;
pub mod measure;
pub mod mesh;
pub mod normals;
pub mod topology;
pub mod triangulate;
pub mod unify;
pub mod weld;

pub use mesh::{to_u32, FaceRange, MeshError, PolyMesh, TriMesh, NO_INDEX};
