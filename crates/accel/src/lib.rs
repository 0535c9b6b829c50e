//! Ray queries for luxel: exact ray–shape intersections and acceleration structures.
//!
//! A ray is `r(t) = o + t d` ([`Ray`]); a [`RayQuery`] adds the interval `[t_min, t_max]` in
//! which hits count. Accelerators are built over any [`Primitives`], such as [`Triangles`]
//! (borrowed slices of points and index triples), and answer through one interface,
//! [`Accel`]: the closest hit, any hit (occlusion), and parallel batches of either.
//!
//! - [`intersect`]: one file per shape (`ray_triangle.rs`, ...): the watertight triangle
//!   test of Woop, Benthin and Wald (the default) and Möller–Trumbore.
//! - [`BruteForce`]: the O(n) reference.
//! - [`offset_ray_origin`] / [`spawn_ray`]: secondary rays that never re-hit their own
//!   surface, by offsetting along the normal by the hit point's rounding-error bound.
//!
//! # Example
//! ```
//! use luxel_accel::{Accel, BruteForce, Ray, RayQuery, Triangles};
//! use luxel_math::{Point3, Vector3};
//!
//! let positions = [
//!     Point3::new(0.0, 0.0, 0.0),
//!     Point3::new(1.0, 0.0, 0.0),
//!     Point3::new(0.0, 1.0, 0.0),
//! ];
//! let indices = [[0, 1, 2]];
//! let tris = Triangles::new(&positions, &indices)?;
//! let accel = BruteForce::build(tris);
//! let ray = Ray::new(Point3::new(0.25, 0.25, 1.0), Vector3::new(0.0, 0.0, -1.0));
//! let hit = accel.closest_hit(&RayQuery::new(ray)).expect("the ray hits");
//! assert_eq!((hit.t, hit.prim, hit.u, hit.v), (1.0, 0, 0.25, 0.25));
//! # Ok::<(), luxel_accel::AccelError>(())
//! ```

#![warn(missing_docs)]
// `!(a <= b)` is how this crate says "not in range, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod any;
pub mod brute;
pub mod bvh;
pub mod closest;
pub mod distance;
pub mod error;
pub mod float;
pub mod grid;
pub mod hit;
pub mod intersect;
pub mod kdtree;
pub mod octree;
pub mod offset;
pub mod primitives;
pub mod query;
pub mod ray;
pub mod raygen;
pub mod shapes;
mod slab;
mod spatial;
mod stack;
pub mod wide_bvh;

pub use any::AnyAccel;
pub use brute::BruteForce;
pub use bvh::{Bvh, BvhOptions};
pub use closest::PointHit;
pub use distance::{
    sample_surface, surface_distance, DistanceError, DistanceOptions, DistanceStats, MeshId,
    SurfaceDistance,
};
pub use error::AccelError;
pub use grid::{Grid, GridOptions};
pub use hit::{Hit, PrimHit, SurfaceHit};
pub use kdtree::{KdTree, KdTreeOptions};
pub use octree::{Octree, OctreeOptions};
pub use offset::{offset_ray_origin, spawn_ray, spawn_ray_between, spawn_ray_to};
pub use primitives::{Primitives, TriangleTest, Triangles};
pub use query::{Accel, AccelKind, BuildStats, UnknownAccel};
pub use ray::{PreparedRay, Ray, RayQuery, MAX_DIR_COMPONENT};
pub use shapes::{Shape, ShapeError, Shapes};
pub use wide_bvh::WideBvh;
