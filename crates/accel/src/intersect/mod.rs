//! Pairwise ray–shape intersection tests, one shape per file (`ray_<shape>.rs`).
//!
//! Each test takes a ray and an interval `[t_min, t_max]` (inclusive) and returns the hit's
//! `t` with what the shape needs to reconstruct the surface; none panics on any input.

pub mod ray_box;
pub mod ray_implicit;
pub mod ray_plane;
pub mod ray_sphere;
pub mod ray_triangle;
pub(crate) mod rounding;

pub use ray_box::{box_overlaps_interval, box_surface_at_uv, intersect_box, BoxHit};
pub use ray_implicit::{
    find_root, find_root_interval, sphere_trace, ImplicitHit, IntervalOptions, RootOptions,
    SphereTraceOptions,
};
pub use ray_plane::{
    disk_surface_at_uv, intersect_disk, intersect_plane, intersect_rectangle,
    rectangle_surface_at_uv, PlaneHit,
};
pub use ray_sphere::{
    intersect_sphere, sphere_roots, sphere_surface, sphere_surface_at_uv, SphereHit,
};
pub use ray_triangle::{
    intersect_triangle, intersect_triangle_moller_trumbore, triangle_surface, TriangleHit,
};
