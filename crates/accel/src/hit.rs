//! What a ray query returns: the compact [`Hit`] of traversal, and the full [`SurfaceHit`]
//! computed once for the closest one.

use luxel_math::{Normal3, Point2, Point3, Vector3};

/// A ray–primitive intersection as accelerators report it: the ray parameter, the
/// primitive's index, and two surface coordinates.
///
/// For triangles `(u, v)` are the barycentric weights of the triangle's second and third
/// vertices (the first has `1 - u - v`), as in Embree, embreex and trimesh. For analytic
/// shapes they are the shape's own `(u, v)` parameters in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter, in units of the ray's direction.
    pub t: f32,
    /// Index of the primitive hit, in the order the primitives were given.
    pub prim: u32,
    /// First surface coordinate.
    pub u: f32,
    /// Second surface coordinate.
    pub v: f32,
}

/// The intersection of a ray with one primitive, before the accelerator adds its index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimHit {
    /// Ray parameter.
    pub t: f32,
    /// First surface coordinate.
    pub u: f32,
    /// Second surface coordinate.
    pub v: f32,
}

impl PrimHit {
    /// This hit on primitive `prim`.
    #[inline]
    #[must_use]
    pub fn on(self, prim: u32) -> Hit {
        Hit {
            t: self.t,
            prim,
            u: self.u,
            v: self.v,
        }
    }
}

/// The geometry at a hit point: what shading and secondary rays need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The hit point, reconstructed on the surface (not `o + t d`, which carries the error of
    /// `t`).
    pub point: Point3,
    /// A conservative bound on the absolute rounding error of each coordinate of `point`:
    /// the exact surface point lies in `point ± error`. [`crate::offset_ray_origin`] uses it
    /// to start secondary rays outside that box.
    pub error: Vector3,
    /// The unit geometric normal (for triangles from the winding: `(p1 - p0) x (p2 - p0)`;
    /// for closed shapes pointing outward).
    pub normal: Normal3,
    /// Surface coordinates (triangles: barycentrics of vertices 1 and 2).
    pub uv: Point2,
}
