//! luxel's meshes and what can be asked of them.
//!
//! The principal type is [`PolyMesh`]: a polygon mesh that keeps what an OBJ file holds
//! (positions, uvs, normals and colours, faces of any size with per-corner indices, lines,
//! points, groups and material ranges). [`TriMesh`] is the indexed triangle mesh that
//! renderers consume, and [`HalfEdgeMesh`] gives constant-time adjacency on manifold meshes
//! and refuses anything else with an error naming the offending edge or vertex. Meshes keep
//! their fields private and are checked when built ([`PolyMesh::from_parts`] from
//! [`PolyMeshParts`]), so every function here can rely on a valid mesh and none panics on one.
//!
//! - [`topology`]: counts, boundary edges and loops, non-manifold edges and vertices,
//!   components, Euler characteristic and genus, manifold/closed/watertight tests, degenerate
//!   and duplicate faces; [`analyze`] computes all of them at once into a [`MeshReport`].
//! - [`measure`]: surface area, signed volume, bounding box, face normals.
//! - [`normals`]: area- and angle-weighted vertex normals.
//! - [`triangulate`](mod@triangulate): ear clipping, right for concave polygons.
//! - [`weld`](mod@weld): merging vertices closer than a distance.
//! - [`subdivision`]: Loop and Catmull-Clark subdivision with creases and attributes.
//! - [`simplify`](mod@simplify): quadric error edge collapse (Garland and Heckbert).
//! - [`shapes`]: small meshes with known answers ([`shapes::unit_cube`]).
//! - [`unify`]: one index per vertex for all attributes (as PLY and GPUs need);
//!   [`TriMesh::from_poly`] triangulates and unifies in one call.
//!
//! Geometry processing computes in `f64`; meshes store `f32`.
//!
//! # Example
//! ```
//! use luxel_geometry::{analyze, HalfEdgeMesh, PolyMesh};
//! use luxel_math::Point3;
//!
//! // A unit cube made of six quads, outward facing.
//! let p = |x, y, z| Point3::new(x, y, z);
//! let positions = vec![
//!     p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(1.0, 1.0, 0.0), p(0.0, 1.0, 0.0),
//!     p(0.0, 0.0, 1.0), p(1.0, 0.0, 1.0), p(1.0, 1.0, 1.0), p(0.0, 1.0, 1.0),
//! ];
//! let faces = [
//!     [0u32, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4],
//!     [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3],
//! ];
//! let cube = PolyMesh::from_polygons(positions, &faces)?;
//!
//! let report = analyze(&cube);
//! assert_eq!(report.euler_characteristic, 2);
//! assert_eq!(report.genus, Some(0));
//! assert!(report.is_watertight);
//! assert!((report.area - 6.0).abs() < 1e-12);
//! assert!((report.signed_volume - 1.0).abs() < 1e-12);
//!
//! let he = HalfEdgeMesh::from_poly(&cube)?;
//! assert_eq!(he.valence(0), 3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

mod connectivity;
pub mod halfedge;
pub mod measure;
pub mod mesh;
pub mod normals;
pub mod shapes;
pub mod simplify;
pub mod subdivision;
pub mod topology;
pub mod triangulate;
pub mod unify;
pub mod weld;

pub use halfedge::{HalfEdgeError, HalfEdgeMesh};
pub use mesh::{
    Attribute, EdgeSharpness, FaceRange, MeshError, PolyMesh, PolyMeshParts, TriMesh,
    VertexSharpness, MAX_ELEMENTS, NO_INDEX,
};
pub use normals::{vertex_normals, NormalWeighting};
pub use topology::{analyze, MeshReport};
pub use triangulate::triangulate;
pub use unify::unify_corner_attributes;
pub use weld::{weld, WeldError};
