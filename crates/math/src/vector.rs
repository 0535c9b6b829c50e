//! Points, vectors and normals: distinct types over glam, so that mixing them is a type error
//! (pbrt-v4's `Point3f` / `Vector3f` / `Normal3f`).
//!
//! Each type has an `f32` form for rendering (`Point3`, `Vector3`, `Normal3`) and an `f64` form
//! for geometry processing (`Point3d`, `Vector3d`, `Normal3d`). All are `#[repr(C)]` with fields
//! `x, y, z`, so a slice of them has the layout of a slice of `[T; 3]`.

use core::ops::{
    Add, AddAssign, Div, DivAssign, Index, IndexMut, Mul, MulAssign, Neg, Sub, SubAssign,
};

macro_rules! xyz_common {
    ($name:ident, $s:ty, $glam:ty) => {
        impl $name {
            /// All components zero.
            pub const ZERO: Self = Self::new(0.0, 0.0, 0.0);

            /// Builds the value from its three components.
            #[inline]
            #[must_use]
            pub const fn new(x: $s, y: $s, z: $s) -> Self {
                Self { x, y, z }
            }

            /// All three components set to `v`.
            #[inline]
            #[must_use]
            pub const fn splat(v: $s) -> Self {
                Self::new(v, v, v)
            }

            /// Builds the value from an array `[x, y, z]`.
            #[inline]
            #[must_use]
            pub const fn from_array(a: [$s; 3]) -> Self {
                Self::new(a[0], a[1], a[2])
            }

            /// The components as an array `[x, y, z]`.
            #[inline]
            #[must_use]
            pub const fn to_array(self) -> [$s; 3] {
                [self.x, self.y, self.z]
            }

            /// The same components as a glam vector.
            #[inline]
            #[must_use]
            pub const fn to_glam(self) -> $glam {
                <$glam>::new(self.x, self.y, self.z)
            }

            /// Builds the value from a glam vector.
            #[inline]
            #[must_use]
            pub const fn from_glam(v: $glam) -> Self {
                Self::new(v.x, v.y, v.z)
            }

            /// Component-wise minimum.
            #[inline]
            #[must_use]
            pub fn min(self, o: Self) -> Self {
                Self::from_glam(self.to_glam().min(o.to_glam()))
            }

            /// Component-wise maximum.
            #[inline]
            #[must_use]
            pub fn max(self, o: Self) -> Self {
                Self::from_glam(self.to_glam().max(o.to_glam()))
            }

            /// Component-wise absolute value.
            #[inline]
            #[must_use]
            pub fn abs(self) -> Self {
                Self::from_glam(self.to_glam().abs())
            }

            /// The largest component.
            #[inline]
            #[must_use]
            pub fn max_component(self) -> $s {
                self.x.max(self.y).max(self.z)
            }

            /// The smallest component.
            #[inline]
            #[must_use]
            pub fn min_component(self) -> $s {
                self.x.min(self.y).min(self.z)
            }

            /// Index (0, 1 or 2) of the largest component; the first on ties.
            #[inline]
            #[must_use]
            pub fn max_dimension(self) -> usize {
                if self.x >= self.y && self.x >= self.z {
                    0
                } else if self.y >= self.z {
                    1
                } else {
                    2
                }
            }

            /// True when every component is finite (not NaN, not infinite).
            #[inline]
            #[must_use]
            pub fn is_finite(self) -> bool {
                self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
            }

            /// True when any component is NaN.
            #[inline]
            #[must_use]
            pub fn is_nan(self) -> bool {
                self.x.is_nan() || self.y.is_nan() || self.z.is_nan()
            }
        }

        impl From<[$s; 3]> for $name {
            #[inline]
            fn from(a: [$s; 3]) -> Self {
                Self::from_array(a)
            }
        }

        impl From<$name> for [$s; 3] {
            #[inline]
            fn from(v: $name) -> Self {
                v.to_array()
            }
        }

        impl From<$glam> for $name {
            #[inline]
            fn from(v: $glam) -> Self {
                Self::from_glam(v)
            }
        }

        impl From<$name> for $glam {
            #[inline]
            fn from(v: $name) -> Self {
                v.to_glam()
            }
        }

        impl Index<usize> for $name {
            type Output = $s;
            /// Component `i` (0 = x, 1 = y, 2 = z). Panics for `i > 2`.
            #[inline]
            fn index(&self, i: usize) -> &$s {
                // An address computation, not a branch on `i`: axis indices picked per ray
                // (the largest direction component, say) are not predictable.
                match [&self.x, &self.y, &self.z].get(i) {
                    Some(c) => c,
                    None => panic!("component index {i} out of range 0..3"),
                }
            }
        }

        impl IndexMut<usize> for $name {
            #[inline]
            fn index_mut(&mut self, i: usize) -> &mut $s {
                match i {
                    0 => &mut self.x,
                    1 => &mut self.y,
                    2 => &mut self.z,
                    _ => panic!("component index {i} out of range 0..3"),
                }
            }
        }

        impl Mul<$s> for $name {
            type Output = Self;
            #[inline]
            fn mul(self, s: $s) -> Self {
                Self::new(self.x * s, self.y * s, self.z * s)
            }
        }

        impl Mul<$name> for $s {
            type Output = $name;
            #[inline]
            fn mul(self, v: $name) -> $name {
                v * self
            }
        }

        impl MulAssign<$s> for $name {
            #[inline]
            fn mul_assign(&mut self, s: $s) {
                *self = *self * s;
            }
        }

        impl Div<$s> for $name {
            type Output = Self;
            #[inline]
            fn div(self, s: $s) -> Self {
                let inv = 1.0 / s;
                Self::new(self.x * inv, self.y * inv, self.z * inv)
            }
        }

        impl DivAssign<$s> for $name {
            #[inline]
            fn div_assign(&mut self, s: $s) {
                *self = *self / s;
            }
        }
    };
}

macro_rules! direction_common {
    ($name:ident, $s:ty) => {
        impl $name {
            /// Dot product with another value of the same type.
            #[inline]
            #[must_use]
            pub fn dot(self, o: Self) -> $s {
                self.x * o.x + self.y * o.y + self.z * o.z
            }

            /// Squared Euclidean length.
            #[inline]
            #[must_use]
            pub fn length_squared(self) -> $s {
                self.dot(self)
            }

            /// Euclidean length.
            #[inline]
            #[must_use]
            pub fn length(self) -> $s {
                self.length_squared().sqrt()
            }

            /// The value scaled to unit length. A zero input gives NaN components; use
            /// [`Self::try_normalize`] where zero is possible.
            #[inline]
            #[must_use]
            pub fn normalize(self) -> Self {
                self / self.length()
            }

            /// The value scaled to unit length, or `None` when its length is zero or not finite.
            #[inline]
            #[must_use]
            pub fn try_normalize(self) -> Option<Self> {
                let len = self.length();
                (len > 0.0 && len.is_finite()).then(|| self / len)
            }
        }

        impl Neg for $name {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self::new(-self.x, -self.y, -self.z)
            }
        }

        impl Add for $name {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
            }
        }

        impl AddAssign for $name {
            #[inline]
            fn add_assign(&mut self, o: Self) {
                *self = *self + o;
            }
        }

        impl Sub for $name {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
            }
        }

        impl SubAssign for $name {
            #[inline]
            fn sub_assign(&mut self, o: Self) {
                *self = *self - o;
            }
        }
    };
}

macro_rules! define_family {
    ($s:ty, $glam:ty, $point:ident, $vector:ident, $normal:ident) => {
        #[doc = concat!("A position in space (`", stringify!($s), "`). Points minus points are vectors; points plus vectors are points.")]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C)]
        pub struct $point {
            /// x coordinate.
            pub x: $s,
            /// y coordinate.
            pub y: $s,
            /// z coordinate.
            pub z: $s,
        }

        #[doc = concat!("A direction or displacement (`", stringify!($s), "`).")]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C)]
        pub struct $vector {
            /// x component.
            pub x: $s,
            /// y component.
            pub y: $s,
            /// z component.
            pub z: $s,
        }

        #[doc = concat!("A surface normal (`", stringify!($s), "`): transforms by the inverse transpose, not like a vector.")]
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #[repr(C)]
        pub struct $normal {
            /// x component.
            pub x: $s,
            /// y component.
            pub y: $s,
            /// z component.
            pub z: $s,
        }

        xyz_common!($point, $s, $glam);
        xyz_common!($vector, $s, $glam);
        xyz_common!($normal, $s, $glam);
        direction_common!($vector, $s);
        direction_common!($normal, $s);

        impl $vector {
            /// The unit x axis.
            pub const X: Self = Self::new(1.0, 0.0, 0.0);
            /// The unit y axis.
            pub const Y: Self = Self::new(0.0, 1.0, 0.0);
            /// The unit z axis.
            pub const Z: Self = Self::new(0.0, 0.0, 1.0);

            /// Cross product (right-handed).
            #[inline]
            #[must_use]
            pub fn cross(self, o: Self) -> Self {
                Self::new(
                    self.y * o.z - self.z * o.y,
                    self.z * o.x - self.x * o.z,
                    self.x * o.y - self.y * o.x,
                )
            }

            /// Dot product with a normal.
            #[inline]
            #[must_use]
            pub fn dot_normal(self, n: $normal) -> $s {
                self.x * n.x + self.y * n.y + self.z * n.z
            }

            /// Component-wise product.
            #[inline]
            #[must_use]
            pub fn mul_elem(self, o: Self) -> Self {
                Self::new(self.x * o.x, self.y * o.y, self.z * o.z)
            }
        }

        impl $point {
            /// The origin.
            pub const ORIGIN: Self = Self::ZERO;

            /// The displacement from the origin to this point.
            #[inline]
            #[must_use]
            pub const fn to_vector(self) -> $vector {
                $vector::new(self.x, self.y, self.z)
            }

            /// Squared distance to another point.
            #[inline]
            #[must_use]
            pub fn distance_squared(self, o: Self) -> $s {
                (self - o).length_squared()
            }

            /// Distance to another point.
            #[inline]
            #[must_use]
            pub fn distance(self, o: Self) -> $s {
                (self - o).length()
            }

            /// Linear interpolation: `self` at `t = 0`, `o` at `t = 1`.
            #[inline]
            #[must_use]
            pub fn lerp(self, o: Self, t: $s) -> Self {
                self + (o - self) * t
            }

            /// The point halfway between `self` and `o`.
            #[inline]
            #[must_use]
            pub fn midpoint(self, o: Self) -> Self {
                Self::new(
                    0.5 * (self.x + o.x),
                    0.5 * (self.y + o.y),
                    0.5 * (self.z + o.z),
                )
            }
        }

        impl $normal {
            /// The same components as a vector.
            #[inline]
            #[must_use]
            pub const fn to_vector(self) -> $vector {
                $vector::new(self.x, self.y, self.z)
            }

            /// Dot product with a vector.
            #[inline]
            #[must_use]
            pub fn dot_vector(self, v: $vector) -> $s {
                self.x * v.x + self.y * v.y + self.z * v.z
            }

            /// This normal flipped, if needed, to lie in the hemisphere of `v`.
            #[inline]
            #[must_use]
            pub fn face_forward(self, v: $vector) -> Self {
                if self.dot_vector(v) < 0.0 {
                    -self
                } else {
                    self
                }
            }
        }

        impl From<$vector> for $normal {
            #[inline]
            fn from(v: $vector) -> Self {
                Self::new(v.x, v.y, v.z)
            }
        }

        impl From<$normal> for $vector {
            #[inline]
            fn from(n: $normal) -> Self {
                n.to_vector()
            }
        }

        impl Add<$vector> for $point {
            type Output = $point;
            #[inline]
            fn add(self, v: $vector) -> $point {
                $point::new(self.x + v.x, self.y + v.y, self.z + v.z)
            }
        }

        impl AddAssign<$vector> for $point {
            #[inline]
            fn add_assign(&mut self, v: $vector) {
                *self = *self + v;
            }
        }

        impl Sub<$vector> for $point {
            type Output = $point;
            #[inline]
            fn sub(self, v: $vector) -> $point {
                $point::new(self.x - v.x, self.y - v.y, self.z - v.z)
            }
        }

        impl SubAssign<$vector> for $point {
            #[inline]
            fn sub_assign(&mut self, v: $vector) {
                *self = *self - v;
            }
        }

        impl Sub for $point {
            type Output = $vector;
            #[inline]
            fn sub(self, o: $point) -> $vector {
                $vector::new(self.x - o.x, self.y - o.y, self.z - o.z)
            }
        }
    };
}

define_family!(f32, glam::Vec3, Point3, Vector3, Normal3);
define_family!(f64, glam::DVec3, Point3d, Vector3d, Normal3d);

macro_rules! convert_precision {
    ($single:ident, $double:ident) => {
        impl $single {
            /// The same value in `f64`.
            #[inline]
            #[must_use]
            pub fn as_f64(self) -> $double {
                $double::new(f64::from(self.x), f64::from(self.y), f64::from(self.z))
            }
        }

        impl $double {
            /// The same value rounded to `f32`.
            #[inline]
            #[must_use]
            #[allow(clippy::cast_possible_truncation)]
            pub fn as_f32(self) -> $single {
                $single::new(self.x as f32, self.y as f32, self.z as f32)
            }
        }
    };
}

convert_precision!(Point3, Point3d);
convert_precision!(Vector3, Vector3d);
convert_precision!(Normal3, Normal3d);

/// A 2D point (`f32`): texture coordinates `(u, v)` and 2D samples in `[0, 1)^2`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Point2 {
    /// First coordinate (u).
    pub x: f32,
    /// Second coordinate (v).
    pub y: f32,
}

impl Point2 {
    /// Builds a point from its two coordinates.
    #[inline]
    #[must_use]
    pub const fn new(x: f32, y: f32) -> Self {
        Self { x, y }
    }
}

impl From<[f32; 2]> for Point2 {
    #[inline]
    fn from(a: [f32; 2]) -> Self {
        Self::new(a[0], a[1])
    }
}

impl From<Point2> for [f32; 2] {
    #[inline]
    fn from(p: Point2) -> Self {
        [p.x, p.y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_vector_algebra() {
        let p = Point3::new(1.0, 2.0, 3.0);
        let q = Point3::new(4.0, 6.0, 3.0);
        let v = q - p;
        assert_eq!(v, Vector3::new(3.0, 4.0, 0.0));
        assert_eq!(v.length(), 5.0);
        assert_eq!(p + v, q);
        assert_eq!(q - v, p);
        assert_eq!(p.distance(q), 5.0);
        assert_eq!(p.midpoint(q), Point3::new(2.5, 4.0, 3.0));
    }

    #[test]
    fn cross_is_right_handed_and_orthogonal() {
        assert_eq!(Vector3::X.cross(Vector3::Y), Vector3::Z);
        assert_eq!(Vector3::Y.cross(Vector3::Z), Vector3::X);
        let a = Vector3d::new(0.3, -1.2, 2.0);
        let b = Vector3d::new(-0.7, 0.4, 0.9);
        let c = a.cross(b);
        assert!(c.dot(a).abs() < 1e-12 && c.dot(b).abs() < 1e-12);
    }

    #[test]
    fn normalize_and_try_normalize() {
        let v = Vector3::new(0.0, 3.0, 4.0).normalize();
        assert!((v.length() - 1.0).abs() < 1e-6);
        assert!(Vector3::ZERO.try_normalize().is_none());
        assert!(Vector3::new(f32::NAN, 0.0, 0.0).try_normalize().is_none());
    }

    #[test]
    fn normals_face_forward() {
        let n = Normal3::new(0.0, 0.0, 1.0);
        assert_eq!(n.face_forward(Vector3::new(0.0, 0.0, -1.0)), -n);
        assert_eq!(n.face_forward(Vector3::Z), n);
    }

    #[test]
    fn precision_round_trip() {
        let p = Point3::new(0.1, -2.5, 1e-3);
        assert_eq!(p.as_f64().as_f32(), p);
    }

    #[test]
    fn max_dimension_picks_largest() {
        assert_eq!(Vector3::new(1.0, 5.0, 2.0).max_dimension(), 1);
        assert_eq!(Vector3::new(1.0, 1.0, 9.0).max_dimension(), 2);
        assert_eq!(Vector3::new(3.0, 1.0, 2.0).max_dimension(), 0);
    }
}
