//! [`Transform`]: a 4x4 matrix stored with its inverse, mapping points, vectors, normals and
//! boxes from one space to another (pbrt-v4's `Transform`).
//!
//! Transforms are named by direction, destination first: `world_from_object` maps
//! object-space coordinates to world space, and its [`inverse`](Transform::inverse) is
//! `object_from_world`. With that naming composition reads right to left and the inner names
//! cancel: `world_from_camera = world_from_object * object_from_camera`.
//!
//! Conventions are luxel's: right-handed coordinates with y up, angles in radians, column
//! vectors (`p' = M p`), and cameras that look down their local `-z` axis.

use core::ops::Mul;

use glam::{Mat4, Vec3, Vec4};

use crate::bounds::Bounds3;
use crate::vector::{Normal3, Point3, Vector3};

/// An invertible 4x4 transform stored together with its inverse, so that inverting is free
/// and normals can be mapped by the inverse transpose without a matrix inversion.
///
/// **Invariant:** `inverse_matrix()` is the inverse of `matrix()` (up to rounding), except for
/// [`Transform::scale`] by zero, whose documented inverse is infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    m: Mat4,
    m_inv: Mat4,
}

impl Default for Transform {
    /// The identity.
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        m: Mat4::IDENTITY,
        m_inv: Mat4::IDENTITY,
    };

    /// The transform with matrix `m` (column vectors: `p' = m p`), or `None` when `m` is
    /// singular or not finite, or when its computed inverse is not finite.
    #[must_use]
    pub fn from_matrix(m: Mat4) -> Option<Self> {
        if !m.is_finite() {
            return None;
        }
        let det = m.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let m_inv = m.inverse();
        m_inv.is_finite().then_some(Self { m, m_inv })
    }

    /// Translation by `delta`: maps the origin to `delta`. Vectors and normals are unchanged.
    #[must_use]
    pub fn translate(delta: Vector3) -> Self {
        Self {
            m: Mat4::from_translation(delta.to_glam()),
            m_inv: Mat4::from_translation(-delta.to_glam()),
        }
    }

    /// Scaling by `x`, `y`, `z` along the axes. A zero factor makes the transform singular; it
    /// is accepted (flattening a model is legitimate) but its inverse then has infinite
    /// entries, and normals map to infinite or NaN values.
    #[must_use]
    pub fn scale(x: f32, y: f32, z: f32) -> Self {
        Self {
            m: Mat4::from_scale(Vec3::new(x, y, z)),
            m_inv: Mat4::from_scale(Vec3::new(1.0 / x, 1.0 / y, 1.0 / z)),
        }
    }

    /// Uniform scaling by `s`; see [`Transform::scale`].
    #[must_use]
    pub fn scale_uniform(s: f32) -> Self {
        Self::scale(s, s, s)
    }

    /// Rotation by `radians` about `axis` through the origin, counterclockwise when looking
    /// from the tip of `axis` towards the origin (right-hand rule). `axis` need not be unit
    /// length; a zero or non-finite axis gives the identity.
    #[must_use]
    pub fn rotate(axis: Vector3, radians: f32) -> Self {
        let Some(axis) = axis.try_normalize() else {
            return Self::IDENTITY;
        };
        Self::rotation(Mat4::from_axis_angle(axis.to_glam(), radians))
    }

    /// Rotation by `radians` about the x axis (y towards z).
    #[must_use]
    pub fn rotate_x(radians: f32) -> Self {
        Self::rotation(Mat4::from_rotation_x(radians))
    }

    /// Rotation by `radians` about the y axis (z towards x).
    #[must_use]
    pub fn rotate_y(radians: f32) -> Self {
        Self::rotation(Mat4::from_rotation_y(radians))
    }

    /// Rotation by `radians` about the z axis (x towards y).
    #[must_use]
    pub fn rotate_z(radians: f32) -> Self {
        Self::rotation(Mat4::from_rotation_z(radians))
    }

    /// A rotation matrix is orthogonal, so its inverse is its transpose.
    fn rotation(m: Mat4) -> Self {
        Self {
            m,
            m_inv: m.transpose(),
        }
    }

    /// The viewing transform `camera_from_world` of a camera at `eye` looking at `target`,
    /// right-handed with y up: the camera looks down its `-z` axis, `+y` is the projection of
    /// `up`, and `+x` points to the right of the image (glam's `look_at_rh`, OpenGL's
    /// `gluLookAt`). Its inverse, `world_from_camera`, places a camera in a scene.
    ///
    /// Returns `None` when `eye == target`, `up` is zero, or `up` is parallel to the viewing
    /// direction, since the orientation is then undefined.
    #[must_use]
    pub fn look_at(eye: Point3, target: Point3, up: Vector3) -> Option<Self> {
        // Build the camera's orthonormal basis in world space: forward, right, true up.
        let forward = (target - eye).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let true_up = right.cross(forward);
        // world_from_camera has the basis as columns (camera -z is forward) and eye as
        // translation; camera_from_world is its rigid-motion inverse: R^T and -R^T eye.
        let world_from_camera = Mat4::from_cols(
            right.to_glam().extend(0.0),
            true_up.to_glam().extend(0.0),
            (-forward).to_glam().extend(0.0),
            eye.to_glam().extend(1.0),
        );
        let e = eye.to_vector();
        let camera_from_world = Mat4::from_cols(
            Vec4::new(right.x, true_up.x, -forward.x, 0.0),
            Vec4::new(right.y, true_up.y, -forward.y, 0.0),
            Vec4::new(right.z, true_up.z, -forward.z, 0.0),
            Vec4::new(-right.dot(e), -true_up.dot(e), forward.dot(e), 1.0),
        );
        Some(Self {
            m: camera_from_world,
            m_inv: world_from_camera,
        })
    }

    /// The perspective projection `ndc_from_camera` for a camera looking down `-z` (as built
    /// by [`Transform::look_at`]): `fov_y` is the full vertical field of view in radians,
    /// `aspect` is width over height, `near` and `far` are the positive distances of the clip
    /// planes. After the homogeneous divide of [`Transform::transform_point`], points inside
    /// the view frustum have `x` and `y` in `[-1, 1]` (`+y` up) and depth `z` from 0 at
    /// `near` to 1 at `far` (glam's `perspective_rh`, Vulkan/Direct3D depth range).
    ///
    /// Returns `None` unless `0 < fov_y < pi`, `aspect > 0` and `0 < near < far`, all finite.
    #[must_use]
    pub fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Option<Self> {
        let valid = fov_y > 0.0
            && fov_y < core::f32::consts::PI
            && aspect > 0.0
            && aspect.is_finite()
            && near > 0.0
            && near < far
            && far.is_finite();
        if !valid {
            return None;
        }
        let m = Mat4::perspective_rh(fov_y, aspect, near, far);
        // The matrix maps (x, y, z, 1) to (w x, h y, r z + r n, -z) with r = f / (n - f);
        // solving for the input gives the inverse in closed form, more accurately than a
        // general 4x4 inversion would.
        let (w, h, r) = (m.x_axis.x, m.y_axis.y, m.z_axis.z);
        let m_inv = Mat4::from_cols(
            Vec4::new(1.0 / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0 / h, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 0.0, 1.0 / (r * near)),
            Vec4::new(0.0, 0.0, -1.0, 1.0 / near),
        );
        (m.is_finite() && m_inv.is_finite()).then_some(Self { m, m_inv })
    }

    /// The matrix (column vectors: `p' = m p`).
    #[must_use]
    pub fn matrix(&self) -> Mat4 {
        self.m
    }

    /// The inverse matrix.
    #[must_use]
    pub fn inverse_matrix(&self) -> Mat4 {
        self.m_inv
    }

    /// The inverse transform (`object_from_world` for `world_from_object`); free, since the
    /// inverse is stored.
    #[must_use]
    pub fn inverse(&self) -> Self {
        Self {
            m: self.m_inv,
            m_inv: self.m,
        }
    }

    /// True when the matrix is exactly the identity.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }

    /// True when the transform turns right-handed frames into left-handed ones (negative
    /// determinant of the upper 3x3 part); triangle winding and shading normals must then be
    /// flipped.
    #[must_use]
    pub fn swaps_handedness(&self) -> bool {
        glam::Mat3::from_mat4(self.m).determinant() < 0.0
    }

    /// Maps a point, including the translation and, for projective transforms, the
    /// homogeneous divide by `w`. A point mapped to `w = 0` (on a projection's eye plane)
    /// gives infinite or NaN coordinates.
    #[must_use]
    pub fn transform_point(&self, p: Point3) -> Point3 {
        let v = self.m * p.to_glam().extend(1.0);
        if v.w == 1.0 {
            Point3::new(v.x, v.y, v.z)
        } else {
            let inv_w = 1.0 / v.w;
            Point3::new(v.x * inv_w, v.y * inv_w, v.z * inv_w)
        }
    }

    /// Maps a vector (a displacement): the upper 3x3 part only, no translation, no divide.
    #[must_use]
    pub fn transform_vector(&self, v: Vector3) -> Vector3 {
        Vector3::from_glam(self.m.transform_vector3(v.to_glam()))
    }

    /// Maps a normal by the inverse transpose of the upper 3x3 part, so that it stays
    /// perpendicular to transformed tangent vectors under non-uniform scale and shear
    /// (pbrt-v4, section 3.10.3). The result is not renormalized.
    #[must_use]
    pub fn transform_normal(&self, n: Normal3) -> Normal3 {
        // Row i of the inverse transpose is column i of the inverse.
        let n = n.to_glam();
        Normal3::new(
            self.m_inv.x_axis.truncate().dot(n),
            self.m_inv.y_axis.truncate().dot(n),
            self.m_inv.z_axis.truncate().dot(n),
        )
    }

    /// The bounding box of a transformed box: the union of its eight transformed corners. It
    /// holds every transformed point of `b` (for projective transforms, as long as the box
    /// does not straddle the eye plane). An empty box stays empty.
    #[must_use]
    pub fn transform_bounds(&self, b: Bounds3) -> Bounds3 {
        if b.is_empty() {
            return Bounds3::EMPTY;
        }
        Bounds3::from_points(b.corners().map(|c| self.transform_point(c)))
    }
}

impl Mul for Transform {
    type Output = Self;

    /// Composition: `a * b` applies `b` first, then `a`, so
    /// `world_from_object * object_from_camera = world_from_camera`.
    fn mul(self, rhs: Self) -> Self {
        Self {
            m: self.m * rhs.m,
            m_inv: rhs.m_inv * self.m_inv,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::{FRAC_PI_2, PI};
    use proptest::prelude::*;

    fn close_v(a: Vector3, b: Vector3, tol: f32) -> bool {
        (a - b).length() <= tol * (1.0 + b.length())
    }

    fn close_p(a: Point3, b: Point3, tol: f32) -> bool {
        close_v(a.to_vector(), b.to_vector(), tol)
    }

    #[test]
    fn rotation_by_90_degrees_maps_axes() {
        let tol = 1e-6;
        let z = Transform::rotate_z(FRAC_PI_2);
        assert!(close_v(z.transform_vector(Vector3::X), Vector3::Y, tol));
        assert!(close_v(z.transform_vector(Vector3::Y), -Vector3::X, tol));
        let x = Transform::rotate_x(FRAC_PI_2);
        assert!(close_v(x.transform_vector(Vector3::Y), Vector3::Z, tol));
        let y = Transform::rotate_y(FRAC_PI_2);
        assert!(close_v(y.transform_vector(Vector3::Z), Vector3::X, tol));
        // The general rotation agrees with the axis rotations; the axis need not be unit.
        let general = Transform::rotate(Vector3::new(0.0, 0.0, 3.0), FRAC_PI_2);
        assert!(close_v(
            general.transform_vector(Vector3::X),
            Vector3::Y,
            tol
        ));
        assert_eq!(Transform::rotate(Vector3::ZERO, 1.0), Transform::IDENTITY);
    }

    #[test]
    fn translation_moves_points_not_vectors_or_normals() {
        let t = Transform::translate(Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(
            t.transform_point(Point3::ORIGIN),
            Point3::new(1.0, 2.0, 3.0)
        );
        assert_eq!(t.transform_vector(Vector3::X), Vector3::X);
        assert_eq!(
            t.transform_normal(Normal3::new(0.0, 1.0, 0.0)),
            Normal3::new(0.0, 1.0, 0.0)
        );
        assert_eq!(
            t.inverse().transform_point(Point3::new(1.0, 2.0, 3.0)),
            Point3::ORIGIN
        );
    }

    #[test]
    fn composition_applies_the_right_operand_first() {
        let world_from_object = Transform::translate(Vector3::X);
        let object_from_camera = Transform::scale_uniform(2.0);
        let world_from_camera = world_from_object * object_from_camera;
        let p = Point3::new(1.0, 1.0, 1.0);
        assert_eq!(
            world_from_camera.transform_point(p),
            Point3::new(3.0, 2.0, 2.0)
        );
        assert_eq!(
            world_from_camera
                .inverse()
                .transform_point(Point3::new(3.0, 2.0, 2.0)),
            p
        );
    }

    #[test]
    fn from_matrix_rejects_singular_matrices() {
        assert!(Transform::from_matrix(Mat4::ZERO).is_none());
        let flat = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
        assert!(Transform::from_matrix(flat).is_none());
        let mut nan = Mat4::IDENTITY;
        nan.x_axis.y = f32::NAN;
        assert!(Transform::from_matrix(nan).is_none());
        let m = Mat4::from_cols_array(&[
            2.0, 0.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 4.0, 5.0, 6.0, 1.0,
        ]);
        let t = Transform::from_matrix(m).unwrap();
        assert!((t.matrix() * t.inverse_matrix()).abs_diff_eq(Mat4::IDENTITY, 1e-6));
    }

    #[test]
    fn handedness() {
        assert!(!Transform::rotate_x(1.0).swaps_handedness());
        assert!(Transform::scale(1.0, -1.0, 1.0).swaps_handedness());
        assert!(Transform::IDENTITY.is_identity());
        assert!(!Transform::rotate_x(1.0).is_identity());
    }

    #[test]
    fn look_at_puts_the_target_on_the_negative_z_axis() {
        let eye = Point3::new(1.0, 2.0, 3.0);
        let target = Point3::new(4.0, 2.0, -1.0);
        let camera_from_world = Transform::look_at(eye, target, Vector3::Y).unwrap();
        assert!(close_p(
            camera_from_world.transform_point(eye),
            Point3::ORIGIN,
            1e-6
        ));
        let t = camera_from_world.transform_point(target);
        assert!(close_p(t, Point3::new(0.0, 0.0, -5.0), 1e-6), "{t:?}");
        // World up stays up in the image, and the basis is right-handed.
        let up = camera_from_world.transform_vector(Vector3::Y);
        assert!(up.y > 0.99 && up.x.abs() < 1e-6);
        assert!(!camera_from_world.swaps_handedness());
        let m = camera_from_world.matrix() * camera_from_world.inverse_matrix();
        assert!(m.abs_diff_eq(Mat4::IDENTITY, 1e-6));
        // Agrees with glam's right-handed look-at.
        let g = Mat4::look_at_rh(eye.to_glam(), target.to_glam(), Vec3::Y);
        assert!(camera_from_world.matrix().abs_diff_eq(g, 1e-6));
        // Degenerate orientations.
        assert!(Transform::look_at(eye, eye, Vector3::Y).is_none());
        assert!(Transform::look_at(eye, eye + Vector3::Y, Vector3::Y).is_none());
        assert!(Transform::look_at(eye, target, Vector3::ZERO).is_none());
    }

    #[test]
    fn perspective_maps_the_frustum_to_ndc() {
        let (near, far) = (0.5, 100.0);
        let fov = PI / 3.0;
        let p = Transform::perspective(fov, 2.0, near, far).unwrap();
        let half_h = (fov / 2.0).tan();
        let on_near = p.transform_point(Point3::new(0.0, near * half_h, -near));
        assert!(
            close_p(on_near, Point3::new(0.0, 1.0, 0.0), 1e-5),
            "{on_near:?}"
        );
        let on_far = p.transform_point(Point3::new(2.0 * far * half_h, 0.0, -far));
        assert!(
            close_p(on_far, Point3::new(1.0, 0.0, 1.0), 1e-5),
            "{on_far:?}"
        );
        // The closed-form inverse undoes the projection.
        let q = Point3::new(0.3, -0.2, -7.0);
        let back = p.inverse().transform_point(p.transform_point(q));
        assert!(close_p(back, q, 1e-5), "{back:?}");
        assert!((p.matrix() * p.inverse_matrix()).abs_diff_eq(Mat4::IDENTITY, 1e-5));
        assert!(Transform::perspective(0.0, 1.0, near, far).is_none());
        assert!(Transform::perspective(fov, 1.0, 0.0, far).is_none());
        assert!(Transform::perspective(fov, 1.0, far, near).is_none());
        assert!(Transform::perspective(fov, f32::NAN, near, far).is_none());
    }

    #[test]
    fn bounds_hold_transformed_points() {
        let b = Bounds3::new(Point3::new(-1.0, 0.0, 2.0), Point3::new(1.0, 3.0, 4.0));
        let t = Transform::rotate(Vector3::new(1.0, 1.0, 0.0), 0.7)
            * Transform::translate(Vector3::new(0.0, -2.0, 1.0));
        let tb = t.transform_bounds(b);
        for i in 0..=10_u8 {
            let s = f32::from(i) / 10.0;
            let p = b.lerp(Point3::new(s, 1.0 - s, s * s));
            assert!(tb.expand(1e-5).contains(t.transform_point(p)));
        }
        assert_eq!(t.transform_bounds(Bounds3::EMPTY), Bounds3::EMPTY);
        // A rotation by 90 degrees about z swaps the x and y extents.
        let r = Transform::rotate_z(FRAC_PI_2).transform_bounds(b);
        assert!(close_p(r.min, Point3::new(-3.0, -1.0, 2.0), 1e-6));
        assert!(close_p(r.max, Point3::new(0.0, 1.0, 4.0), 1e-6));
    }

    /// A random transform built from translations, non-uniform scales and rotations.
    fn any_transform() -> impl Strategy<Value = Transform> {
        let v = || (-3.0_f32..3.0, -3.0_f32..3.0, -3.0_f32..3.0);
        let s = || prop_oneof![0.2_f32..4.0, -4.0_f32..-0.2];
        let step = prop_oneof![
            v().prop_map(|(x, y, z)| Transform::translate(Vector3::new(x, y, z))),
            (s(), s(), s()).prop_map(|(x, y, z)| Transform::scale(x, y, z)),
            (v(), -PI..PI).prop_map(|((x, y, z), a)| Transform::rotate(Vector3::new(x, y, z), a)),
        ];
        proptest::collection::vec(step, 1..5).prop_map(|steps| {
            steps
                .into_iter()
                .fold(Transform::IDENTITY, |acc, t| acc * t)
        })
    }

    fn any_vector() -> impl Strategy<Value = Vector3> {
        (-1.0_f32..1.0, -1.0_f32..1.0, -1.0_f32..1.0).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #[test]
        fn inverse_round_trips(t in any_transform(), v in any_vector()) {
            let p = Point3::ORIGIN + v * 5.0;
            let back = t.inverse().transform_point(t.transform_point(p));
            prop_assert!(close_p(back, p, 1e-4), "{back:?} vs {p:?}");
            let back = t.inverse().transform_vector(t.transform_vector(v));
            prop_assert!(close_v(back, v, 1e-4));
            prop_assert_eq!(t.inverse().inverse(), t);
        }

        #[test]
        fn normals_stay_perpendicular_to_tangents(t in any_transform(), a in any_vector(), b in any_vector()) {
            // Two tangents spanning a surface and its normal.
            let n = a.cross(b);
            prop_assume!(n.length() > 1e-2);
            let n_t = t.transform_normal(Normal3::from(n)).normalize();
            for tangent in [a, b] {
                let tt = t.transform_vector(tangent).normalize();
                prop_assert!(n_t.dot_vector(tt).abs() < 1e-4, "dot = {}", n_t.dot_vector(tt));
            }
        }
    }

    #[test]
    fn normals_under_non_uniform_scale() {
        // The plane x + y = 0 has normal (1, 1, 0) and tangent (1, -1, 0). Scaling x by 4
        // moves the tangent to (4, -1, 0); a normal mapped like a vector, (4, 1, 0), would no
        // longer be perpendicular, but the inverse transpose gives (1/4, 1, 0), which is.
        let t = Transform::scale(4.0, 1.0, 1.0);
        let n = t.transform_normal(Normal3::new(1.0, 1.0, 0.0));
        assert_eq!(n, Normal3::new(0.25, 1.0, 0.0));
        assert_eq!(
            n.dot_vector(t.transform_vector(Vector3::new(1.0, -1.0, 0.0))),
            0.0
        );
    }
}
