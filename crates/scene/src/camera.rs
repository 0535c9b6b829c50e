//! Cameras.

use crate::error::SceneError;
use luxel_math::sampling::sample_uniform_disk_concentric;
use luxel_math::{Point2, Point3, Transform, Vector3};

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
    /// A thin-lens camera (Mitsuba's `thinlens`): as [`Camera::Perspective`], but rays start
    /// on a disk of radius `aperture_radius` around the origin, in the plane facing `+z`, and
    /// all rays through one film point meet at distance `focus_distance` along `+z`. Points
    /// nearer or farther are blurred (depth of field).
    ThinLens {
        /// Camera to world.
        to_world: Transform,
        /// Field of view in degrees, `(0, 180)`, across `fov_axis`.
        fov_degrees: f32,
        /// The image extent the field of view spans.
        fov_axis: FovAxis,
        /// Radius of the lens, finite and `>= 0` (0 is a pinhole).
        aperture_radius: f32,
        /// Distance of the plane in focus, finite and `> 0`.
        focus_distance: f32,
    },
}

impl Camera {
    pub(crate) fn check(&self) -> Result<(), SceneError> {
        let fov_degrees = self.fov_degrees();
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(SceneError::Camera(format!(
                "fov {fov_degrees}: must be strictly between 0 and 180 degrees"
            )));
        }
        if let Camera::ThinLens {
            aperture_radius,
            focus_distance,
            ..
        } = *self
        {
            if !(aperture_radius.is_finite() && aperture_radius >= 0.0) {
                return Err(SceneError::Camera(format!(
                    "aperture_radius {aperture_radius}: must be finite and >= 0"
                )));
            }
            if !(focus_distance.is_finite() && focus_distance > 0.0) {
                return Err(SceneError::Camera(format!(
                    "focus_distance {focus_distance}: must be finite and > 0"
                )));
            }
        }
        Ok(())
    }

    fn fov_degrees(&self) -> f32 {
        match *self {
            Camera::Perspective { fov_degrees, .. } | Camera::ThinLens { fov_degrees, .. } => {
                fov_degrees
            }
        }
    }

    fn fov_axis(&self) -> FovAxis {
        match *self {
            Camera::Perspective { fov_axis, .. } | Camera::ThinLens { fov_axis, .. } => fov_axis,
        }
    }

    fn world_from_camera(&self) -> Transform {
        match *self {
            Camera::Perspective { to_world, .. } | Camera::ThinLens { to_world, .. } => to_world,
        }
    }

    /// The tangents of the half field of view across the width and the height of a
    /// `width` x `height` film.
    #[must_use]
    pub fn half_tangents(&self, width: u32, height: u32) -> (f32, f32) {
        let (fov_degrees, fov_axis) = (self.fov_degrees(), self.fov_axis());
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
    /// of a `width` x `height` film), with `lens` a uniform point of `[0, 1)²` picking where
    /// on the lens it starts (a pinhole ignores it): its origin and unit direction in world
    /// space. For many rays of one film, [`Camera::film_rays`] computes the field of view
    /// once.
    #[must_use]
    pub fn ray(&self, x: f32, y: f32, width: u32, height: u32, lens: Point2) -> (Point3, Vector3) {
        self.film_rays(width, height).ray(x, y, lens)
    }

    /// The camera's rays for a `width` x `height` film, with what does not change from ray
    /// to ray computed once.
    #[must_use]
    pub fn film_rays(&self, width: u32, height: u32) -> FilmRays {
        let (tx, ty) = self.half_tangents(width, height);
        FilmRays {
            camera: *self,
            to_world: self.world_from_camera(),
            tx,
            ty,
            width: width as f32,
            height: height as f32,
        }
    }
}

/// A camera's rays through one film: see [`Camera::film_rays`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmRays {
    camera: Camera,
    to_world: Transform,
    tx: f32,
    ty: f32,
    width: f32,
    height: f32,
}

impl FilmRays {
    /// The ray through film position `(x, y)`; see [`Camera::ray`].
    #[must_use]
    #[inline]
    pub fn ray(&self, x: f32, y: f32, lens: Point2) -> (Point3, Vector3) {
        let to_world = &self.to_world;
        let local = Vector3::new(
            (1.0 - 2.0 * x / self.width) * self.tx,
            (1.0 - 2.0 * y / self.height) * self.ty,
            1.0,
        );
        match self.camera {
            Camera::Perspective { .. } => {
                let origin = to_world.transform_point(Point3::new(0.0, 0.0, 0.0));
                (origin, to_world.transform_vector(local).normalize())
            }
            Camera::ThinLens {
                aperture_radius,
                focus_distance,
                ..
            } => {
                let d = sample_uniform_disk_concentric(lens);
                let start = Point3::new(aperture_radius * d.x, aperture_radius * d.y, 0.0);
                // The point in focus: on the pinhole ray, at depth focus_distance.
                let focus = Point3::new(
                    local.x * focus_distance,
                    local.y * focus_distance,
                    focus_distance,
                );
                let origin = to_world.transform_point(start);
                let target = to_world.transform_point(focus);
                (origin, (target - origin).normalize())
            }
        }
    }
}
