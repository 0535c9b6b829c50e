//! The inclusive, conservative slab test that traversal uses.
//!
//! luxel-math's [`luxel_math::Bounds3::intersect_ray`] is strict (`t_enter < t_exit`), so it
//! never reports a box of zero thickness, such as the bounds of an axis-aligned quad. Inside
//! traversal a box is only a culling volume, and missing a flat one would lose its
//! primitives. This test is inclusive (`t_enter <= t_exit`) and widens `t_exit` by
//! `1 + 2 gamma(3)`, the bound pbrt-v4 derives for the rounding error of the slab distances
//! (section 6.8.2), so it never rejects a box the exact ray meets; a negative exit (a query
//! over negative `t`) is divided by that factor instead, which widens it too.

use crate::float::gamma;
use crate::ray::PreparedRay;
use luxel_math::Bounds3;

/// `t` moved away from zero by the relative factor `scale`: up for a positive exit, toward
/// zero for a negative one (a ray queried over negative `t`), so that the exit is
/// conservative on either side. Infinite and NaN values pass through.
#[inline(always)]
pub(crate) fn widen_exit(t: f32, scale: f32) -> f32 {
    let (a, b) = (t * scale, t * (1.0 / scale));
    if a > b {
        a
    } else {
        b
    }
}

/// Per-ray constants of the slab test.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SlabRay {
    pub(crate) origin: [f32; 3],
    pub(crate) inv: [f32; 3],
    /// 1 for a negative direction component (the near plane is `max`), else 0.
    pub(crate) neg: [usize; 3],
}

/// `1 + 2 gamma(3)`: the factor that makes `t_exit` conservative.
pub(crate) fn exit_scale() -> f32 {
    1.0 + 2.0 * gamma(3)
}

impl SlabRay {
    pub(crate) fn new(ray: &PreparedRay) -> Self {
        let o = ray.ray().origin;
        let inv = ray.inv_dir();
        Self {
            origin: [o.x, o.y, o.z],
            inv: [inv.x, inv.y, inv.z],
            neg: [
                usize::from(inv.x.is_sign_negative()),
                usize::from(inv.y.is_sign_negative()),
                usize::from(inv.z.is_sign_negative()),
            ],
        }
    }

    /// The ray's parameter interval inside `b` clipped to `[t_min, t_max]`, or `None`.
    /// An empty box never hits; a NaN slab distance (origin exactly on the plane of a slab
    /// the ray is parallel to) constrains nothing.
    #[inline]
    pub(crate) fn intersect(&self, b: &Bounds3, t_min: f32, t_max: f32) -> Option<(f32, f32)> {
        let lo = [b.min.x, b.min.y, b.min.z];
        let hi = [b.max.x, b.max.y, b.max.z];
        let scale = exit_scale();
        let mut t0 = t_min;
        let mut t1 = t_max;
        for axis in 0..3 {
            let (near, far) = if self.neg[axis] == 1 {
                (hi[axis], lo[axis])
            } else {
                (lo[axis], hi[axis])
            };
            let tn = (near - self.origin[axis]) * self.inv[axis];
            let tf = widen_exit((far - self.origin[axis]) * self.inv[axis], scale);
            // Comparisons, not min/max: a NaN distance leaves the interval as it was.
            if tn > t0 {
                t0 = tn;
            }
            if tf < t1 {
                t1 = tf;
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }
}
