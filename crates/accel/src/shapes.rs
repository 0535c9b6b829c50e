//! Analytic shapes as accelerator primitives: [`Shape`] (a closed set, dispatched by `match`)
//! and [`Shapes`], a borrowed slice of them implementing [`Primitives`], so that a path
//! tracer can put spheres, disks, rectangles, triangles and boxes into the same accelerators
//! as triangle meshes.
//!
//! The `(u, v)` that [`Primitives::intersect`] reports, and that [`Primitives::surface`]
//! takes back, are each shape's own surface coordinates (see [`crate::intersect`]):
//!
//! | shape | `(u, v)` |
//! |---|---|
//! | sphere | `(phi / 2 pi, theta / pi)` ([`crate::intersect::ray_sphere`]) |
//! | disk | `(phi / 2 pi, rho / radius)` ([`crate::intersect::ray_plane`]) |
//! | rectangle | `point = corner + u edge_u + v edge_v` |
//! | triangle | barycentrics of vertices 1 and 2, as for [`crate::Triangles`] |
//! | box | `v` and the face coordinate `s` of [`crate::intersect::ray_box`], with the face in `u = (face + 0.05 + 0.9 s) / 6` |
//!
//! All lie in `[0, 1]`. The box packs its face index into `u` (each face owns a sixth of
//! `[0, 1]`, with a margin of 5% on each side, so the face decodes without ambiguity), at a
//! cost of about 3 bits of the face coordinate's precision.

use crate::error::AccelError;
use crate::hit::{PrimHit, SurfaceHit};
use crate::intersect::ray_box::{box_surface_at_uv, intersect_box_prepared};
use crate::intersect::ray_plane::{
    disk_surface_at_uv, intersect_disk, intersect_rectangle, rectangle_surface_at_uv,
};
use crate::intersect::ray_sphere::{intersect_sphere, sphere_surface_at_uv};
use crate::intersect::ray_triangle::{intersect_triangle, triangle_surface};
use crate::intersect::rounding::{round_bounds_outward, EPS64};
use crate::primitives::Primitives;
use crate::ray::PreparedRay;
use luxel_math::{Bounds3, Normal3, Point2, Point3, Vector3, Vector3d};

/// Why a shape cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// A coordinate is NaN or infinite.
    #[error("{shape}: the {what} is not finite")]
    NonFinite {
        /// The kind of shape.
        shape: &'static str,
        /// Which input.
        what: &'static str,
    },
    /// A radius that is not `> 0`.
    #[error("{shape}: radius {radius} is not > 0")]
    NonPositiveRadius {
        /// The kind of shape.
        shape: &'static str,
        /// The radius given.
        radius: f32,
    },
    /// A shape of zero area or volume, or whose normal cannot be computed.
    #[error("{shape} is degenerate: {why}")]
    Degenerate {
        /// The kind of shape.
        shape: &'static str,
        /// What is wrong.
        why: &'static str,
    },
}

/// An analytic shape.
///
/// Make shapes with the checked constructors ([`Shape::sphere`], ...). A shape built
/// directly from its fields that they would reject (a NaN, a zero radius, a flat box) is
/// allowed: its bounds are [`Bounds3::EMPTY`], so accelerators skip it, and
/// [`Shape::surface`] gives `None`. [`Shape::intersect`] itself does not re-check (it is on
/// the hot path): it misses such shapes wherever the test for them is undefined, but may hit
/// one that is only rejected for its `f32` normal overflowing (a triangle with edges beyond
/// about `1e19`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// The sphere `|x - center| = radius`; its normal points outward.
    Sphere {
        /// Centre.
        center: Point3,
        /// Radius, `> 0`.
        radius: f32,
    },
    /// The disk of points of the plane through `center` with normal `normal` at distance at
    /// most `radius` from the centre; two-sided, reported normal `normal`.
    Disk {
        /// Centre.
        center: Point3,
        /// Unit normal.
        normal: Normal3,
        /// Radius, `> 0`.
        radius: f32,
    },
    /// The parallelogram `corner + u edge_u + v edge_v`, `(u, v)` in `[0, 1]^2` (a rectangle
    /// when the edges are perpendicular); two-sided, normal `edge_u x edge_v`, normalized.
    Rectangle {
        /// The corner at `(u, v) = (0, 0)`.
        corner: Point3,
        /// The edge along `u`.
        edge_u: Vector3,
        /// The edge along `v`.
        edge_v: Vector3,
    },
    /// A triangle, two-sided, with normal `(p1 - p0) x (p2 - p0)`, tested watertight.
    Triangle([Point3; 3]),
    /// A solid axis-aligned box of nonzero volume; normals point outward.
    Box(Bounds3),
}

/// The kind of a shape, for error messages.
fn kind(s: &Shape) -> &'static str {
    match s {
        Shape::Sphere { .. } => "sphere",
        Shape::Disk { .. } => "disk",
        Shape::Rectangle { .. } => "rectangle",
        Shape::Triangle(_) => "triangle",
        Shape::Box(_) => "box",
    }
}

/// Encodes face `face` and face coordinate `s` of a box into one coordinate in `[0, 1]`.
#[inline]
fn encode_box_u(face: usize, s: f32) -> f32 {
    #[allow(clippy::cast_precision_loss)]
    let f = face as f32;
    (f + 0.05 + 0.9 * s.clamp(0.0, 1.0)) / 6.0
}

/// The inverse of [`encode_box_u`].
#[inline]
fn decode_box_u(u: f32) -> (usize, f32) {
    let x = (u * 6.0).clamp(0.0, 5.999_999);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let face = x.floor() as usize;
    #[allow(clippy::cast_precision_loss)]
    let s = ((x - face as f32) - 0.05) / 0.9;
    (face, s.clamp(0.0, 1.0))
}

impl Shape {
    /// The sphere of `center` and `radius`.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`] for a non-finite centre or radius,
    /// [`ShapeError::NonPositiveRadius`] for `radius <= 0`.
    pub fn sphere(center: Point3, radius: f32) -> Result<Self, ShapeError> {
        let s = Shape::Sphere { center, radius };
        s.validate()?;
        Ok(s)
    }

    /// The disk of `center`, `normal` (any nonzero length; stored normalized) and `radius`.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], [`ShapeError::NonPositiveRadius`], or
    /// [`ShapeError::Degenerate`] for a zero normal.
    pub fn disk(center: Point3, normal: Normal3, radius: f32) -> Result<Self, ShapeError> {
        let shape = "disk";
        if !normal.is_finite() {
            return Err(ShapeError::NonFinite {
                shape,
                what: "normal",
            });
        }
        let Some(n) = crate::intersect::rounding::unit_f32(normal.to_vector().as_f64()) else {
            return Err(ShapeError::Degenerate {
                shape,
                why: "the normal is zero",
            });
        };
        let s = Shape::Disk {
            center,
            normal: Normal3::new(n.x, n.y, n.z),
            radius,
        };
        s.validate()?;
        Ok(s)
    }

    /// The parallelogram `corner + u edge_u + v edge_v`, `(u, v)` in `[0, 1]^2`.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], or [`ShapeError::Degenerate`] for parallel or zero edges.
    pub fn rectangle(corner: Point3, edge_u: Vector3, edge_v: Vector3) -> Result<Self, ShapeError> {
        let s = Shape::Rectangle {
            corner,
            edge_u,
            edge_v,
        };
        s.validate()?;
        Ok(s)
    }

    /// The triangle `p0, p1, p2`.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], or [`ShapeError::Degenerate`] for a triangle of zero area
    /// (or one whose `f32` normal over- or underflows).
    pub fn triangle(p0: Point3, p1: Point3, p2: Point3) -> Result<Self, ShapeError> {
        let s = Shape::Triangle([p0, p1, p2]);
        s.validate()?;
        Ok(s)
    }

    /// The solid box `bounds`.
    ///
    /// # Errors
    /// [`ShapeError::NonFinite`], or [`ShapeError::Degenerate`] for an empty box or one of
    /// zero thickness along some axis (use a rectangle for that).
    pub fn aabb(bounds: Bounds3) -> Result<Self, ShapeError> {
        let s = Shape::Box(bounds);
        s.validate()?;
        Ok(s)
    }

    /// Checks what the constructors check.
    ///
    /// # Errors
    /// The constructor's error for this shape.
    pub fn validate(&self) -> Result<(), ShapeError> {
        let shape = kind(self);
        let non_finite = |what| Err(ShapeError::NonFinite { shape, what });
        let degenerate = |why| Err(ShapeError::Degenerate { shape, why });
        match *self {
            Shape::Sphere { center, radius } | Shape::Disk { center, radius, .. } => {
                if !center.is_finite() {
                    return non_finite("centre");
                }
                if !radius.is_finite() {
                    return non_finite("radius");
                }
                if !(radius > 0.0) {
                    return Err(ShapeError::NonPositiveRadius { shape, radius });
                }
                if let Shape::Disk { normal, .. } = *self {
                    if !normal.is_finite() {
                        return non_finite("normal");
                    }
                    let len = normal.to_vector().as_f64().length();
                    if !(len > 0.0) {
                        return degenerate("the normal is zero");
                    }
                }
                Ok(())
            }
            Shape::Rectangle {
                corner,
                edge_u,
                edge_v,
            } => {
                if !(corner.is_finite() && edge_u.is_finite() && edge_v.is_finite()) {
                    return non_finite("corner or an edge");
                }
                if rectangle_surface_at_uv(corner, edge_u, edge_v, Point2::new(0.5, 0.5)).is_none()
                {
                    return degenerate("the edges are parallel or zero");
                }
                Ok(())
            }
            Shape::Triangle([a, b, c]) => {
                if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                    return non_finite("vertex");
                }
                let third = 1.0 / 3.0;
                if triangle_surface(a, b, c, [third; 3]).is_none() {
                    return degenerate("zero area, or a normal beyond the f32 range");
                }
                Ok(())
            }
            Shape::Box(b) => {
                if b.is_empty() {
                    return degenerate("the box is empty");
                }
                if !(b.min.is_finite() && b.max.is_finite()) {
                    return non_finite("bounds");
                }
                let d = b.max - b.min;
                if !(d.x > 0.0 && d.y > 0.0 && d.z > 0.0) {
                    return degenerate("zero thickness along an axis");
                }
                Ok(())
            }
        }
    }

    /// A closed box holding every point of the shape, rounded outward to `f32`;
    /// [`Bounds3::EMPTY`] for an invalid shape.
    #[must_use]
    pub fn bounds(&self) -> Bounds3 {
        if self.validate().is_err() {
            return Bounds3::EMPTY;
        }
        match *self {
            Shape::Sphere { center, radius } => {
                let c = center.as_f64();
                let r = Vector3d::splat(f64::from(radius));
                round_bounds_outward(c - r, c + r)
            }
            Shape::Disk {
                center,
                normal,
                radius,
            } => {
                // The disk's extent along axis i is r sqrt(1 - n_i^2) for the unit normal n:
                // the length of the projection of the axis onto the disk's plane. A margin of
                // a few f64 roundings covers their computation.
                let c = center.as_f64();
                let n = normal.to_vector().as_f64();
                let n = n / n.length();
                let r = f64::from(radius);
                let half = |ni: f64, ci: f64| {
                    r * (1.0 - ni * ni).max(0.0).sqrt() + 8.0 * EPS64 * (ci.abs() + r)
                };
                let h = Vector3d::new(half(n.x, c.x), half(n.y, c.y), half(n.z, c.z));
                round_bounds_outward(c - h, c + h)
            }
            Shape::Rectangle {
                corner,
                edge_u,
                edge_v,
            } => {
                let c = corner.as_f64();
                let (eu, ev) = (edge_u.as_f64(), edge_v.as_f64());
                // Each corner sum is exact or off by one f64 rounding; pad by that.
                let pts = [c, c + eu, c + ev, c + eu + ev];
                let mut lo = pts[0];
                let mut hi = pts[0];
                for p in pts {
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
                let pad = Vector3d::splat(
                    4.0 * EPS64
                        * (hi.to_vector().abs().max_component()
                            + lo.to_vector().abs().max_component()),
                );
                round_bounds_outward(lo - pad, hi + pad)
            }
            Shape::Triangle([a, b, c]) => Bounds3::from_point(a).union_point(b).union_point(c),
            Shape::Box(b) => b,
        }
    }

    /// The intersection of `ray` with the shape with `t_min <= t <= t_max`, as `t` and the
    /// shape's `(u, v)` (see the module documentation).
    #[must_use]
    pub fn intersect(&self, ray: &PreparedRay, t_min: f32, t_max: f32) -> Option<PrimHit> {
        let r = ray.ray();
        let (t, uv) = match *self {
            Shape::Sphere { center, radius } => {
                let h = intersect_sphere(r, center, radius, t_min, t_max)?;
                (h.t, h.surface.uv)
            }
            Shape::Disk {
                center,
                normal,
                radius,
            } => {
                let h = intersect_disk(r, center, normal, radius, t_min, t_max)?;
                (h.t, h.surface.uv)
            }
            Shape::Rectangle {
                corner,
                edge_u,
                edge_v,
            } => {
                let h = intersect_rectangle(r, corner, edge_u, edge_v, t_min, t_max)?;
                (h.t, h.surface.uv)
            }
            Shape::Triangle([a, b, c]) => {
                let h = intersect_triangle(ray, a, b, c, t_min, t_max)?;
                (h.t, Point2::new(h.b1, h.b2))
            }
            Shape::Box(b) => {
                if self.validate().is_err() {
                    return None;
                }
                let h = intersect_box_prepared(ray, b, t_min, t_max)?;
                let uv = h.surface.uv;
                (h.t, Point2::new(encode_box_u(h.face, uv.x), uv.y))
            }
        };
        Some(PrimHit {
            t,
            u: uv.x,
            v: uv.y,
        })
    }

    /// The surface at the shape's coordinates `(u, v)`, as [`Self::intersect`] reports them:
    /// point (with its error bound), normal, and `uv = (u, v)`. `None` for an invalid shape
    /// or non-finite coordinates.
    #[must_use]
    pub fn surface(&self, u: f32, v: f32) -> Option<SurfaceHit> {
        if !(u.is_finite() && v.is_finite()) || self.validate().is_err() {
            return None;
        }
        let uv = Point2::new(u, v);
        let mut s = match *self {
            Shape::Sphere { center, radius } => sphere_surface_at_uv(center, radius, uv),
            Shape::Disk {
                center,
                normal,
                radius,
            } => disk_surface_at_uv(center, normal, radius, uv),
            Shape::Rectangle {
                corner,
                edge_u,
                edge_v,
            } => rectangle_surface_at_uv(corner, edge_u, edge_v, uv),
            Shape::Triangle([a, b, c]) => triangle_surface(a, b, c, [1.0 - u - v, u, v]),
            Shape::Box(b) => {
                let (face, s) = decode_box_u(u);
                box_surface_at_uv(b, face, Point2::new(s, v))
            }
        }?;
        s.uv = uv;
        Some(s)
    }
}

/// A borrowed slice of shapes as accelerator [`Primitives`].
#[derive(Clone, Copy, Debug)]
pub struct Shapes<'a> {
    shapes: &'a [Shape],
}

impl<'a> Shapes<'a> {
    /// The shapes of `shapes`, primitive `i` being `shapes[i]`.
    ///
    /// # Errors
    /// [`AccelError::TooManyPrimitives`] beyond `u32::MAX` shapes.
    pub fn new(shapes: &'a [Shape]) -> Result<Self, AccelError> {
        if u32::try_from(shapes.len()).is_err() {
            return Err(AccelError::TooManyPrimitives {
                count: shapes.len(),
            });
        }
        Ok(Self { shapes })
    }

    /// The shapes.
    #[must_use]
    pub fn shapes(&self) -> &'a [Shape] {
        self.shapes
    }
}

impl Primitives for Shapes<'_> {
    type Leaf = Shape;
    /// Up to four shapes (missing lanes are `None`).
    type Packet = [Option<Shape>; 4];

    #[inline]
    fn len(&self) -> usize {
        self.shapes.len()
    }

    fn bounds(&self, index: usize) -> Bounds3 {
        self.shapes.get(index).map_or(Bounds3::EMPTY, Shape::bounds)
    }

    #[inline]
    fn leaf(&self, index: usize) -> Shape {
        self.shapes[index]
    }

    #[inline]
    fn intersect_leaf(
        &self,
        leaf: &Shape,
        ray: &PreparedRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<PrimHit> {
        leaf.intersect(ray, t_min, t_max)
    }

    fn pack(&self, leaves: &[Shape]) -> [Option<Shape>; 4] {
        let mut p = [None; 4];
        for (slot, s) in p.iter_mut().zip(leaves) {
            *slot = Some(*s);
        }
        p
    }

    fn intersect_packet(
        &self,
        packet: &[Option<Shape>; 4],
        count: usize,
        ray: &PreparedRay,
        t_min: f32,
        t_max: &mut f32,
        any: bool,
    ) -> Option<(usize, PrimHit)> {
        let mut best = None;
        for (lane, shape) in packet.iter().take(count).enumerate() {
            if let Some(h) = shape.as_ref().and_then(|s| s.intersect(ray, t_min, *t_max)) {
                *t_max = h.t;
                best = Some((lane, h));
                if any {
                    break;
                }
            }
        }
        best
    }

    #[inline]
    fn intersect(
        &self,
        index: usize,
        ray: &PreparedRay,
        t_min: f32,
        t_max: f32,
    ) -> Option<PrimHit> {
        self.shapes.get(index)?.intersect(ray, t_min, t_max)
    }

    fn surface(&self, index: usize, u: f32, v: f32) -> Option<SurfaceHit> {
        self.shapes.get(index)?.surface(u, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brute::BruteForce;
    use crate::query::Accel;
    use crate::ray::{Ray, RayQuery};
    use luxel_math::Rng;

    const INF: f32 = f32::INFINITY;

    fn p(x: f32, y: f32, z: f32) -> Point3 {
        Point3::new(x, y, z)
    }

    fn scene() -> Vec<Shape> {
        vec![
            Shape::sphere(p(0.0, 0.0, 0.0), 1.0).unwrap(),
            Shape::disk(p(3.0, 0.0, 0.0), Normal3::new(1.0, 1.0, 0.0), 0.75).unwrap(),
            Shape::rectangle(
                p(-3.0, -1.0, -1.0),
                Vector3::new(0.0, 2.0, 0.0),
                Vector3::new(0.5, 0.0, 2.0),
            )
            .unwrap(),
            Shape::triangle(p(0.0, 3.0, 0.0), p(1.0, 3.5, 0.0), p(0.0, 3.0, 1.0)).unwrap(),
            Shape::aabb(Bounds3::new(p(-1.0, -4.0, -1.0), p(1.0, -3.0, 2.0))).unwrap(),
        ]
    }

    #[test]
    fn constructors_reject_invalid_shapes() {
        let nan = f32::NAN;
        assert!(matches!(
            Shape::sphere(p(0.0, 0.0, 0.0), 0.0),
            Err(ShapeError::NonPositiveRadius { .. })
        ));
        assert!(matches!(
            Shape::sphere(p(0.0, 0.0, 0.0), -1.0),
            Err(ShapeError::NonPositiveRadius { .. })
        ));
        assert!(matches!(
            Shape::sphere(p(0.0, nan, 0.0), 1.0),
            Err(ShapeError::NonFinite { .. })
        ));
        assert!(matches!(
            Shape::sphere(p(0.0, 0.0, 0.0), INF),
            Err(ShapeError::NonFinite { .. })
        ));
        assert!(matches!(
            Shape::disk(p(0.0, 0.0, 0.0), Normal3::ZERO, 1.0),
            Err(ShapeError::Degenerate { .. })
        ));
        assert!(Shape::disk(p(0.0, 0.0, 0.0), Normal3::new(nan, 0.0, 1.0), 1.0).is_err());
        assert!(Shape::disk(p(0.0, 0.0, 0.0), Normal3::new(0.0, 0.0, 1.0), nan).is_err());
        let x = Vector3::X;
        assert!(matches!(
            Shape::rectangle(p(0.0, 0.0, 0.0), x, x * -3.0),
            Err(ShapeError::Degenerate { .. })
        ));
        assert!(Shape::rectangle(p(0.0, 0.0, 0.0), x, Vector3::ZERO).is_err());
        assert!(Shape::rectangle(p(0.0, 0.0, INF), x, Vector3::Y).is_err());
        // Collinear and repeated vertices.
        assert!(Shape::triangle(p(0.0, 0.0, 0.0), p(1.0, 1.0, 1.0), p(2.0, 2.0, 2.0)).is_err());
        assert!(Shape::triangle(p(0.0, 0.0, 0.0), p(0.0, 0.0, 0.0), p(0.0, 1.0, 0.0)).is_err());
        assert!(Shape::triangle(p(0.0, 0.0, 0.0), p(nan, 0.0, 0.0), p(0.0, 1.0, 0.0)).is_err());
        assert!(Shape::aabb(Bounds3::EMPTY).is_err());
        assert!(Shape::aabb(Bounds3::new(p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0))).is_err());
        assert!(Shape::aabb(Bounds3::new(p(0.0, 0.0, 0.0), p(1.0, INF, 1.0))).is_err());
        // A disk's normal is stored normalized.
        let Shape::Disk { normal, .. } =
            Shape::disk(p(0.0, 0.0, 0.0), Normal3::new(0.0, 3.0, 4.0), 1.0).unwrap()
        else {
            unreachable!()
        };
        assert!((normal.y - 0.6).abs() < 1e-7 && (normal.z - 0.8).abs() < 1e-7);
        // Invalid shapes built from their fields are skipped and never hit.
        let bad = [
            Shape::Sphere {
                center: p(0.0, 0.0, 0.0),
                radius: -1.0,
            },
            Shape::Box(Bounds3::new(p(0.0, 0.0, 0.0), p(1.0, 0.0, 1.0))),
            Shape::Triangle([p(0.0, 0.0, 0.0); 3]),
        ];
        let r = PreparedRay::new(Ray::new(p(0.5, -1.0, 0.5), Vector3::Y)).unwrap();
        for s in bad {
            assert_eq!(s.bounds(), Bounds3::EMPTY);
            assert!(s.intersect(&r, 0.0, INF).is_none());
            assert!(s.surface(0.5, 0.5).is_none());
        }
        let msg = Shape::sphere(p(0.0, 0.0, 0.0), -2.0)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("sphere") && msg.contains("-2"), "{msg}");
    }

    #[test]
    fn box_face_coordinate_encoding_round_trips() {
        for face in 0..6 {
            for s in [0.0, 1e-7, 0.25, 0.5, 0.999_999, 1.0] {
                let u = encode_box_u(face, s);
                assert!((0.0..=1.0).contains(&u));
                let (f, back) = decode_box_u(u);
                assert_eq!(f, face, "s = {s}");
                assert!((back - s).abs() < 1e-6, "face {face}: {s} -> {back}");
            }
        }
    }

    /// Random rays (from a box around the scene toward random points in it).
    fn rays(n: usize, seed: u64) -> Vec<Ray> {
        let mut rng = Rng::new(seed, 0);
        let mut coord = |s: f32| (rng.uniform_f32() * 2.0 - 1.0) * s;
        (0..n)
            .map(|_| {
                let o = p(coord(6.0), coord(6.0), coord(6.0));
                let target = p(coord(4.0), coord(4.5), coord(2.5));
                Ray::new(o, target - o)
            })
            .filter(|r| r.is_valid())
            .collect()
    }

    #[test]
    fn surfaces_reconstruct_the_hit_and_bounds_hold_it() {
        let shapes = scene();
        let mut hits = [0_usize; 5];
        for ray in rays(20_000, 1) {
            let prepared = PreparedRay::new(ray).unwrap();
            for (i, s) in shapes.iter().enumerate() {
                let Some(h) = s.intersect(&prepared, 0.0, INF) else {
                    continue;
                };
                hits[i] += 1;
                assert!(
                    (0.0..=1.0).contains(&h.u) && (0.0..=1.0).contains(&h.v),
                    "{s:?}: {h:?}"
                );
                let surf = s.surface(h.u, h.v).unwrap();
                assert_eq!(surf.uv, Point2::new(h.u, h.v));
                // The surface point from (u, v) is the ray's point at t (the scene is of
                // unit scale: 1e-4 covers the f32 rounding of t and of (u, v)).
                let q = ray.at(h.t);
                assert!(
                    surf.point.distance(q) < 1e-4,
                    "{s:?}: {:?} vs {q:?}",
                    surf.point
                );
                // The bounds hold it, and the accelerators' inclusive slab test sees it.
                let b = s.bounds();
                assert!(
                    b.contains(surf.point),
                    "{s:?}: {:?} outside {b:?}",
                    surf.point
                );
                assert!(crate::intersect::ray_box::box_overlaps_interval(
                    b, &prepared, h.t, h.t
                ));
                // Unit normal.
                assert!((surf.normal.to_vector().length() - 1.0).abs() < 1e-6);
            }
        }
        // Every shape was hit a fair number of times.
        assert!(hits.iter().all(|&n| n > 50), "{hits:?}");
    }

    #[test]
    fn normals_match_the_analytic_ones() {
        let shapes = scene();
        // Sphere: radial. Disk: (1, 1, 0) / sqrt 2. Rectangle: e_u x e_v = (4, 0, -1) / sqrt 17.
        // Triangle: (1, 0.5, 0) x (0, 0, 1) = (0.5, -1, 0) / |.|. Box top face: +z.
        let s = shapes[0].surface(0.125, 0.25).unwrap();
        let radial = s.point.to_vector().normalize();
        assert!((s.normal.to_vector() - radial).length() < 1e-6);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let n = shapes[1].surface(0.3, 0.5).unwrap().normal;
        assert!((n.x - h).abs() < 1e-6 && (n.y - h).abs() < 1e-6 && n.z.abs() < 1e-7);
        let n = shapes[2].surface(0.3, 0.5).unwrap().normal.to_vector();
        assert!((n - Vector3::new(4.0, 0.0, -1.0) / 17.0_f32.sqrt()).length() < 1e-6);
        let n = shapes[3].surface(0.2, 0.3).unwrap().normal.to_vector();
        assert!((n - Vector3::new(0.5, -1.0, 0.0) / 1.25_f32.sqrt()).length() < 1e-6);
        let top = shapes[4].surface(encode_box_u(5, 0.5), 0.5).unwrap();
        assert_eq!(top.normal, Normal3::new(0.0, 0.0, 1.0));
        assert_eq!(top.point, p(0.0, -3.5, 2.0));
    }

    #[test]
    fn brute_force_over_shapes_finds_the_nearest() {
        let shapes = scene();
        let accel = BruteForce::build(Shapes::new(&shapes).unwrap());
        assert_eq!(accel.stats().primitives, 5);
        let mut found = 0;
        for ray in rays(5_000, 2) {
            let q = RayQuery::new(ray);
            let got = accel.closest_hit(&q);
            // Reference: each shape's own nearest hit, the smallest t wins.
            let prepared = PreparedRay::new(ray).unwrap();
            let want = shapes
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.intersect(&prepared, 0.0, INF).map(|h| (h.t, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match (got, want) {
                (Some(g), Some((t, _))) => {
                    assert_eq!(g.t, t);
                    found += 1;
                }
                (None, None) => {}
                other => panic!("{other:?}"),
            }
        }
        assert!(found > 1000, "{found}");
        // A specific one: along +x from (-10, 0, 0) the rectangle at x in [-3, -2.5] comes
        // first: the plane through (-3, -1, -1) with normal (4, 0, -1) at y = 0, z = 0 has
        // 4 (x + 3) - (z + 1) = 0, so x = -2.75: t = 7.25.
        let hit = accel
            .closest_hit(&RayQuery::new(Ray::new(p(-10.0, 0.0, 0.0), Vector3::X)))
            .unwrap();
        assert_eq!(hit.prim, 2);
        assert!((hit.t - 7.25).abs() < 1e-6, "{}", hit.t);
        let surf = accel
            .primitives()
            .surface(hit.prim as usize, hit.u, hit.v)
            .unwrap();
        assert!(surf.point.distance(p(-2.75, 0.0, 0.0)) < 1e-6);
        assert!(accel.primitives().surface(99, 0.0, 0.0).is_none());
    }

    #[test]
    fn bounds_are_tight_and_hold_sampled_surface_points() {
        let shapes = scene();
        let mut rng = Rng::new(3, 0);
        for s in &shapes {
            let b = s.bounds();
            let mut seen = Bounds3::EMPTY;
            for _ in 0..20_000 {
                let (u, v) = (rng.uniform_f32(), rng.uniform_f32());
                let u = if let Shape::Box(_) = s {
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let face = (rng.uniform_f32() * 6.0) as usize;
                    encode_box_u(face, u)
                } else {
                    u
                };
                let Some(surf) = s.surface(u, v) else {
                    continue;
                };
                assert!(b.contains(surf.point), "{s:?}: {:?}", surf.point);
                seen = seen.union_point(surf.point);
            }
            // Sampling comes within 2% of the bounds on every side (they are not loose).
            let slack = b.diagonal().max_component() * 0.02;
            for a in 0..3 {
                assert!(
                    seen.min[a] - b.min[a] <= slack && b.max[a] - seen.max[a] <= slack,
                    "{s:?}: {seen:?} vs {b:?}"
                );
            }
        }
        // The exact extents of a tilted disk: normal (1, 1, 0) / sqrt 2, radius 0.75: half
        // extents 0.75 / sqrt 2 in x and y, 0.75 in z.
        let b = shapes[1].bounds();
        let hx = 0.75 * std::f32::consts::FRAC_1_SQRT_2;
        assert!((b.max.x - 3.0 - hx).abs() < 1e-6 && (b.max.z - 0.75).abs() < 1e-6);
        // Exact for the unit sphere: [-1, 1]^3.
        assert_eq!(
            shapes[0].bounds(),
            Bounds3::new(p(-1.0, -1.0, -1.0), p(1.0, 1.0, 1.0))
        );
    }
}
