//! [`Frame`]: an orthonormal basis, for moving directions between world space and the local
//! shading space of a surface point (where the normal is `+z`).

use crate::vector::{Normal3, Vector3};

/// A right-handed orthonormal basis `x, y, z` (`x × y = z`).
///
/// [`Frame::from_z`] builds one around a unit vector, with the branch-free construction of
/// Duff, Burgess, Christensen, Hery, Kensler, Liani and Villemin, "Building an Orthonormal
/// Basis, Revisited", JCGT 6(1), 2017, which fixes the loss of precision of Frisvad's 2012
/// method near `z = -1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub x: Vector3,
    /// Second tangent, `z × x`.
    pub y: Vector3,
    /// The axis the frame was built around (the normal, for shading frames).
    pub z: Vector3,
}

impl Default for Frame {
    /// The world axes.
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Frame {
    /// The world axes: local and world coordinates coincide.
    pub const IDENTITY: Self = Self {
        x: Vector3::X,
        y: Vector3::Y,
        z: Vector3::Z,
    };

    /// An orthonormal frame whose `z` axis is the unit vector `z`, for every unit vector
    /// including `(0, 0, -1)` and its neighbourhood. A non-unit `z` gives a frame that is not
    /// orthonormal; normalize first.
    #[must_use]
    pub fn from_z(z: Vector3) -> Self {
        // Duff et al. 2017, listing 3. Choosing the sign of z.z keeps 1 + sign * z.z >= 1, so
        // the division is well conditioned in both hemispheres; copysign also gives -1 for
        // z.z = -0.0, where 1 / (sign + z.z) must not blow up.
        let sign = 1.0_f32.copysign(z.z);
        let a = -1.0 / (sign + z.z);
        let b = z.x * z.y * a;
        let x = Vector3::new(1.0 + sign * z.x * z.x * a, sign * b, -sign * z.x);
        let y = Vector3::new(b, sign + z.y * z.y * a, -z.y);
        Self { x, y, z }
    }

    /// An orthonormal frame around the unit normal `n`; see [`Frame::from_z`].
    #[must_use]
    pub fn from_normal(n: Normal3) -> Self {
        Self::from_z(n.to_vector())
    }

    /// The frame with the given unit `x` and `z` axes, which must be perpendicular (for
    /// example a shading normal and the surface's `dp/du` after Gram-Schmidt); `y = z × x`.
    #[must_use]
    pub fn from_xz(x: Vector3, z: Vector3) -> Self {
        Self {
            x,
            y: z.cross(x),
            z,
        }
    }

    /// The coordinates of the world-space vector `v` in this frame.
    #[must_use]
    pub fn to_local(&self, v: Vector3) -> Vector3 {
        Vector3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }

    /// The world-space vector with coordinates `v` in this frame (inverse of
    /// [`Frame::to_local`]).
    #[must_use]
    pub fn from_local(&self, v: Vector3) -> Vector3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn assert_orthonormal(f: &Frame, tol: f32) -> Result<(), String> {
        let checks = [
            ("|x| - 1", f.x.length() - 1.0),
            ("|y| - 1", f.y.length() - 1.0),
            ("|z| - 1", f.z.length() - 1.0),
            ("x.y", f.x.dot(f.y)),
            ("y.z", f.y.dot(f.z)),
            ("z.x", f.z.dot(f.x)),
            ("|x × y - z|", (f.x.cross(f.y) - f.z).length()),
        ];
        for (name, err) in checks {
            if err.is_nan() || err.abs() > tol {
                return Err(format!("{name} = {err:e} for {f:?}"));
            }
        }
        Ok(())
    }

    #[test]
    fn poles_and_axes() {
        for z in [
            Vector3::Z,
            -Vector3::Z,
            Vector3::X,
            -Vector3::X,
            Vector3::Y,
            -Vector3::Y,
        ] {
            assert_orthonormal(&Frame::from_z(z), 1e-7).unwrap();
        }
        assert_eq!(Frame::from_z(Vector3::Z), Frame::IDENTITY);
        // z = (0, 0, -1) with a negative-zero x and y.
        let f = Frame::from_z(Vector3::new(-0.0, -0.0, -1.0));
        assert_orthonormal(&f, 1e-7).unwrap();
    }

    #[test]
    fn near_the_south_pole() {
        // The region where Frisvad's method loses all precision.
        for e in [1e-3_f32, 1e-4, 3e-5, 1e-6, 1e-7] {
            for (sx, sy) in [(1.0, 0.0), (0.0, 1.0), (0.6, -0.8), (-0.7, -0.7)] {
                let z = Vector3::new(sx * e, sy * e, -1.0).normalize();
                assert_orthonormal(&Frame::from_z(z), 1e-6).unwrap();
            }
        }
    }

    #[test]
    fn local_round_trip() {
        let f = Frame::from_z(Vector3::new(0.3, -0.5, 0.2).normalize());
        let v = Vector3::new(1.0, 2.0, -3.0);
        let back = f.from_local(f.to_local(v));
        assert!((back - v).length() < 1e-5);
        assert!((f.to_local(f.z) - Vector3::Z).length() < 1e-6);
        assert!((f.from_local(Vector3::X) - f.x).length() < 1e-7);
        let g = Frame::from_xz(f.x, f.z);
        assert!((g.y - f.y).length() < 1e-6);
        assert_eq!(
            Frame::from_normal(Normal3::new(0.0, 0.0, 1.0)),
            Frame::IDENTITY
        );
    }

    /// Unit vectors: uniform directions, plus a band of directions within about 1e-2 of
    /// `(0, 0, -1)` with a logarithmic spread of distances from the pole.
    fn unit_vector() -> impl Strategy<Value = Vector3> {
        let uniform = (-1.0_f32..=1.0, 0.0_f32..core::f32::consts::TAU).prop_map(|(z, phi)| {
            let r = (1.0 - z * z).max(0.0).sqrt();
            Vector3::new(r * phi.cos(), r * phi.sin(), z).normalize()
        });
        let south = (-12.0_f32..-2.0, 0.0_f32..core::f32::consts::TAU).prop_map(|(lg, phi)| {
            let r = 10.0_f32.powf(lg);
            Vector3::new(r * phi.cos(), r * phi.sin(), -1.0).normalize()
        });
        prop_oneof![uniform, south]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn frames_are_orthonormal(z in unit_vector()) {
            prop_assume!((z.length() - 1.0).abs() < 2e-7);
            let f = Frame::from_z(z);
            prop_assert!(assert_orthonormal(&f, 1e-6).is_ok(), "{:?}", assert_orthonormal(&f, 1e-6));
            let v = Vector3::new(0.3, -0.4, 0.5);
            prop_assert!((f.from_local(f.to_local(v)) - v).length() < 1e-6);
        }
    }
}
