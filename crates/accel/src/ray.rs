//! Rays `r(t) = o + t d` and the per-ray data that intersection tests share.

use luxel_math::{Point3, Vector3};

/// The largest direction component a valid ray may have: `2^125`, so that its reciprocal is
/// a normal float.
pub const MAX_DIR_COMPONENT: f32 = 4.253_529_6e37;

/// A ray `r(t) = origin + t * dir`. `dir` need not be normalized: every `t` luxel reports is
/// in units of `dir`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ray {
    /// Where the ray starts (`t = 0`).
    pub origin: Point3,
    /// The direction; `t` is measured in units of its length.
    pub dir: Vector3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    #[must_use]
    pub const fn new(origin: Point3, dir: Vector3) -> Self {
        Self { origin, dir }
    }

    /// The point `origin + t * dir`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Point3 {
        self.origin + self.dir * t
    }

    /// Whether the ray can hit anything: a finite origin and a finite, nonzero direction.
    /// Queries treat any other ray as a miss. A direction whose largest component is
    /// subnormal (below `f32::MIN_POSITIVE`) counts as zero, since its reciprocal would
    /// overflow; one with a component beyond `MAX_DIR_COMPONENT` (2^125, about 4.3e37) is
    /// invalid too, since its reciprocal would be subnormal and slab distances would lose
    /// all precision. Scale such a direction (by a power of two, exactly) before casting.
    #[inline]
    #[must_use]
    pub fn is_valid(&self) -> bool {
        let m = self.dir.abs().max_component();
        self.origin.is_finite()
            && self.dir.is_finite()
            && (f32::MIN_POSITIVE..=MAX_DIR_COMPONENT).contains(&m)
    }
}

/// A ray with the parametric interval `[t_min, t_max]` (inclusive at both ends, as in
/// Embree) in which hits count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayQuery {
    /// The ray.
    pub ray: Ray,
    /// Smallest `t` that counts (inclusive).
    pub t_min: f32,
    /// Largest `t` that counts (inclusive); `f32::INFINITY` for no limit.
    pub t_max: f32,
}

impl RayQuery {
    /// A query over `[0, inf]`.
    #[must_use]
    pub const fn new(ray: Ray) -> Self {
        Self {
            ray,
            t_min: 0.0,
            t_max: f32::INFINITY,
        }
    }

    /// A query over `[t_min, t_max]`.
    #[must_use]
    pub const fn with_range(ray: Ray, t_min: f32, t_max: f32) -> Self {
        Self { ray, t_min, t_max }
    }

    /// Whether the query can have a hit: a valid ray and `t_min <= t_max` (neither NaN).
    #[inline]
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.ray.is_valid() && self.t_min <= self.t_max
    }
}

/// A ray prepared once for many primitive tests: its inverse direction for slab tests, and
/// the permutation and shear of the watertight triangle test (Woop, Benthin and Wald 2013).
///
/// Made only by [`PreparedRay::new`] from a valid ray, so every test may rely on a finite
/// origin and a finite, nonzero direction.
#[derive(Clone, Copy, Debug)]
pub struct PreparedRay {
    ray: Ray,
    inv_dir: Vector3,
    /// Axis indices: `kz` is the dominant axis of `dir`, `kx`, `ky` the other two.
    pub(crate) k: [usize; 3],
    /// Shear coefficients `(-d[kx] / d[kz], -d[ky] / d[kz], 1 / d[kz])`.
    pub(crate) shear: [f32; 3],
}

impl PreparedRay {
    /// Prepares `ray`, or `None` if it is not [valid](Ray::is_valid).
    #[must_use]
    #[inline(always)]
    pub fn new(ray: Ray) -> Option<Self> {
        if !ray.is_valid() {
            return None;
        }
        // On arrays, so that picking components by the per-ray axes is indexing, not
        // branching.
        let d = [ray.dir.x, ray.dir.y, ray.dir.z];
        let inv = [1.0 / d[0], 1.0 / d[1], 1.0 / d[2]];
        let inv_dir = Vector3::new(inv[0], inv[1], inv[2]);
        let [ax, ay, az] = d.map(f32::abs);
        // The largest component (the first on a tie), as `Vector3::max_dimension`.
        let kz = if ax >= ay && ax >= az {
            0
        } else if ay >= az {
            1
        } else {
            2
        };
        let kx = [1, 2, 0][kz];
        let ky = [2, 0, 1][kz];
        // From the reciprocal already computed: one division per ray, not four more. Any
        // consistent per-ray shear keeps the test watertight (edges shared by triangles see
        // the same transformed vertices).
        let inv_z = inv[kz];
        let shear = [-d[kx] * inv_z, -d[ky] * inv_z, inv_z];
        Some(Self {
            ray,
            inv_dir,
            k: [kx, ky, kz],
            shear,
        })
    }

    /// The ray.
    #[inline]
    #[must_use]
    pub fn ray(&self) -> &Ray {
        &self.ray
    }

    /// `(1 / dir.x, 1 / dir.y, 1 / dir.z)`, infinite on axes the ray is parallel to.
    #[inline]
    #[must_use]
    pub fn inv_dir(&self) -> Vector3 {
        self.inv_dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_direction_limits_are_powers_of_two_with_normal_reciprocals() {
        assert_eq!(MAX_DIR_COMPONENT, 2f32.powi(125));
        assert!((1.0 / MAX_DIR_COMPONENT).is_normal());
        assert!((1.0 / f32::MIN_POSITIVE).is_finite());
        let o = Point3::ORIGIN;
        assert!(Ray::new(o, Vector3::new(MAX_DIR_COMPONENT, 1.0, 0.0)).is_valid());
        assert!(!Ray::new(o, Vector3::new(-2.0 * MAX_DIR_COMPONENT, 1.0, 0.0)).is_valid());
        assert!(Ray::new(o, Vector3::new(f32::MIN_POSITIVE, 0.0, 0.0)).is_valid());
        assert!(!Ray::new(o, Vector3::new(f32::MIN_POSITIVE / 2.0, 0.0, 0.0)).is_valid());
        assert!(!Ray::new(o, Vector3::ZERO).is_valid());
        assert!(!Ray::new(Point3::new(f32::NAN, 0.0, 0.0), Vector3::X).is_valid());
    }
}
