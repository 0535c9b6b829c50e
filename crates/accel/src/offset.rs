//! Starting secondary rays without re-hitting their own surface.
//!
//! A computed hit point is off the true surface by rounding error. A fixed epsilon either
//! fails at large coordinates or leaks light at small ones; instead, as pbrt-v4 does
//! (Pharr, Jakob and Humphreys, *Physically Based Rendering*, 4th ed., section 6.8.6), luxel
//! moves the origin along the normal just past the box `point ± error` that surely contains
//! the exact point, then rounds each coordinate away from the surface.

use crate::float::{next_float_down, next_float_up};
use crate::hit::SurfaceHit;
use crate::ray::Ray;
use luxel_math::{Normal3, Point3, Vector3};

/// The origin for a ray leaving a surface point `p` (with per-coordinate error bound
/// `error` and geometric normal `n`) in direction `w`: offset along `n` to the side `w`
/// points to, far enough that the exact surface lies behind it.
#[must_use]
pub fn offset_ray_origin(p: Point3, error: Vector3, n: Normal3, w: Vector3) -> Point3 {
    // Distance along the normal that clears the error box: the support of the box in n.
    let d = n.x.abs() * error.x + n.y.abs() * error.y + n.z.abs() * error.z;
    let mut offset = Vector3::new(n.x, n.y, n.z) * d;
    if w.dot_normal(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    // Round away from p so that the offset survives the addition's own rounding.
    for axis in 0..3 {
        if offset[axis] > 0.0 {
            po[axis] = next_float_up(po[axis]);
        } else if offset[axis] < 0.0 {
            po[axis] = next_float_down(po[axis]);
        }
    }
    po
}

/// A ray leaving `hit` in direction `w`, from an origin that cannot re-hit `hit`'s surface.
#[must_use]
pub fn spawn_ray(hit: &SurfaceHit, w: Vector3) -> Ray {
    Ray::new(offset_ray_origin(hit.point, hit.error, hit.normal, w), w)
}

/// A ray from `hit` towards the point `target` (for shadow rays): its direction is
/// `target - origin`, so `t = 1` reaches the target; query it over `[0, 1 - shadow_epsilon]`
/// or offset the target too with [`spawn_ray_between`].
#[must_use]
pub fn spawn_ray_to(hit: &SurfaceHit, target: Point3) -> Ray {
    let o = offset_ray_origin(hit.point, hit.error, hit.normal, target - hit.point);
    Ray::new(o, target - o)
}

/// A ray between two surface points, both offset off their surfaces: `t` in `[0, 1]` spans
/// the segment between the offset points, so an occlusion query over `[0, 1]` tests
/// visibility without hitting either end.
#[must_use]
pub fn spawn_ray_between(from: &SurfaceHit, to: &SurfaceHit) -> Ray {
    let o = offset_ray_origin(from.point, from.error, from.normal, to.point - from.point);
    let target = offset_ray_origin(to.point, to.error, to.normal, o - to.point);
    Ray::new(o, target - o)
}
