//! Cameras.

use crate::error::SceneError;
use luxel_math::{Point3, Transform, Vector3};

/// Which image extent a field of view spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FovAxis {
    /// The width.
    #[default]
    X,
    /// The height.
    Y,
    /// The smaller of width and height.
    Smaller,
    /// The larger of width and height.
    Larger,
    /// The diagonal.
    Diagonal,
}

/// A camera: where rays start and which way they go for each point of the film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    /// A pinhole camera at the origin of `to_world`, looking down its local `+z` axis with
    /// `+y` up and `+x` to the left of the image (Mitsuba's `perspective` sensor).
    Perspective {
        /// Camera to world.
        to_world: Transform,
        /// Field of view in degrees, `(0, 180)`, across `fov_axis`.
        fov_degrees: f32,
        /// The image extent the field of view spans.
        fov_axis: FovAxis,
    },
}

impl Camera {
    pub(crate) fn check(&self) -> Result<(), SceneError> {
        match *self {
            Camera::Perspective { fov_degrees, .. } => {
                if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
                    return Err(SceneError::Camera(format!(
                        "fov {fov_degrees}: must be strictly between 0 and 180 degrees"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The tangents of the half field of view across the width and the height of a
    /// `width` x `height` film.
    #[must_use]
    pub fn half_tangents(&self, width: u32, height: u32) -> (f32, f32) {
        let Camera::Perspective {
            fov_degrees,
            fov_axis,
            ..
        } = *self;
        let t = (0.5 * fov_degrees).to_radians().tan();
        let (w, h) = (width as f32, height as f32);
        match fov_axis {
            FovAxis::X => (t, t * h / w),
            FovAxis::Y => (t * w / h, t),
            FovAxis::Smaller if w <= h => (t, t * h / w),
            FovAxis::Smaller => (t * w / h, t),
            FovAxis::Larger if w >= h => (t, t * h / w),
            FovAxis::Larger => (t * w / h, t),
            FovAxis::Diagonal => {
                let d = w.hypot(h);
                (t * w / d, t * h / d)
            }
        }
    }

    /// The ray through film position `(x, y)` (in pixels, `(0, 0)` at the top-left corner
    /// of a `width` x `height` film): its origin and unit direction in world space.
    #[must_use]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32) -> (Point3, Vector3) {
        let Camera::Perspective { to_world, .. } = *self;
        let (tx, ty) = self.half_tangents(width, height);
        let local = Vector3::new(
            (1.0 - 2.0 * x / width as f32) * tx,
            (1.0 - 2.0 * y / height as f32) * ty,
            1.0,
        );
        let origin = to_world.transform_point(Point3::new(0.0, 0.0, 0.0));
        (origin, to_world.transform_vector(local).normalize())
    }
}
