//! Scenes for luxel: what a renderer needs to know about a picture, independent of how it
//! is rendered.
//!
//! A [`Scene`] holds a [`Camera`], a [`Film`], the [`PathSettings`] of the integrator, the
//! sample count, a list of [`Material`]s and a list of [`Shape`]s, each shape with its
//! material and, for area lights, its emitted radiance. Scenes are checked when they are
//! made ([`Scene::new`]): every material reference exists, the film and the sample count are
//! within limits, every number is finite and every radiance non-negative, so a renderer can
//! rely on them.
//!
//! Conventions follow Mitsuba 3 where scenes are shared with it: a camera looks down its
//! local `+z` axis with `+y` up and `+x` to the left of the image (so that Mitsuba's
//! `to_world` matrices mean the same here); a rectangle is `[-1, 1]²` in the `z = 0` plane
//! facing `+z`; a cube is `[-1, 1]³` facing outward.
//!
//! [`builtin::cornell_box`] is Mitsuba's Cornell box with exactly the parameters of
//! `cornell-box.xml` in luxel's shared reference data.

pub mod builtin;
mod camera;
mod error;
pub mod materials;
mod shape;

pub use camera::{Camera, FovAxis};
pub use error::SceneError;
pub use materials::{Dielectric, Diffuse, Material, Mirror};
pub use shape::{Geometry, Shape};

use luxel_math::Rgb;

/// The largest film side in pixels.
pub const MAX_FILM_SIDE: u32 = 1 << 16;

/// The most pixels a film may have (`16384²`, about 268 million).
pub const MAX_FILM_PIXELS: u64 = 1 << 28;

/// The largest sample count per pixel.
pub const MAX_SPP: u32 = 1 << 24;

/// The longest path the integrator may be asked for.
pub const MAX_PATH_DEPTH: u32 = 1024;

/// The image: its size in pixels. Samples are averaged per pixel with a box filter (each
/// sample counts for the pixel it falls in, with equal weight).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Film {
    /// Width in pixels, `1..=MAX_FILM_SIDE`.
    pub width: u32,
    /// Height in pixels, `1..=MAX_FILM_SIDE`.
    pub height: u32,
}

/// The path integrator's settings (Mitsuba's `path`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathSettings {
    /// The longest path, in segments: 1 shows only the emitters seen directly, 2 adds
    /// direct lighting, and so on. `1..=MAX_PATH_DEPTH`; Mitsuba's default is unbounded,
    /// luxel's (and the Cornell box's) is 8.
    pub max_depth: u32,
    /// The path length from which Russian roulette may end paths. Default 5.
    pub rr_depth: u32,
}

impl Default for PathSettings {
    fn default() -> Self {
        Self {
            max_depth: 8,
            rr_depth: 5,
        }
    }
}

/// What makes a [`Scene`]: checked by [`Scene::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct SceneParts {
    /// The camera.
    pub camera: Camera,
    /// The film.
    pub film: Film,
    /// The integrator's settings.
    pub integrator: PathSettings,
    /// Samples per pixel, `1..=MAX_SPP`.
    pub spp: u32,
    /// The materials, referred to by index from the shapes.
    pub materials: Vec<Material>,
    /// The shapes.
    pub shapes: Vec<Shape>,
    /// Radiance arriving from every direction that meets no shape (a constant environment),
    /// or `None` for black.
    pub environment: Option<Rgb>,
}

/// A checked scene. See the [crate documentation](crate).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    parts: SceneParts,
}

impl Scene {
    /// Checks `parts` and makes the scene.
    ///
    /// # Errors
    /// [`SceneError`] naming the first problem: a film side of 0 or above
    /// [`MAX_FILM_SIDE`], more than [`MAX_FILM_PIXELS`] pixels, a sample count of 0 or
    /// above [`MAX_SPP`], a path depth of 0 or above [`MAX_PATH_DEPTH`], an invalid camera
    /// or material, or a shape whose material does not exist or whose radiance is negative
    /// or not finite.
    pub fn new(parts: SceneParts) -> Result<Self, SceneError> {
        let Film { width, height } = parts.film;
        if width == 0 || height == 0 || width > MAX_FILM_SIDE || height > MAX_FILM_SIDE {
            return Err(SceneError::FilmSize { width, height });
        }
        if u64::from(width) * u64::from(height) > MAX_FILM_PIXELS {
            return Err(SceneError::FilmSize { width, height });
        }
        if parts.spp == 0 || parts.spp > MAX_SPP {
            return Err(SceneError::SampleCount(parts.spp));
        }
        let depth = parts.integrator.max_depth;
        if depth == 0 || depth > MAX_PATH_DEPTH {
            return Err(SceneError::PathDepth(depth));
        }
        parts.camera.check()?;
        for (i, m) in parts.materials.iter().enumerate() {
            m.check()
                .map_err(|reason| SceneError::Material { index: i, reason })?;
        }
        for (i, s) in parts.shapes.iter().enumerate() {
            if s.material >= parts.materials.len() {
                return Err(SceneError::MissingMaterial {
                    shape: i,
                    material: s.material,
                });
            }
            if let Some(l) = s.emission {
                if !valid_radiance(l) {
                    return Err(SceneError::Radiance { shape: i });
                }
            }
        }
        if let Some(l) = parts.environment {
            if !valid_radiance(l) {
                return Err(SceneError::Environment);
            }
        }
        Ok(Self { parts })
    }

    /// The constant environment's radiance, if any.
    #[must_use]
    pub fn environment(&self) -> Option<Rgb> {
        self.parts.environment
    }

    /// The camera.
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.parts.camera
    }

    /// The film.
    #[must_use]
    pub fn film(&self) -> Film {
        self.parts.film
    }

    /// The integrator's settings.
    #[must_use]
    pub fn integrator(&self) -> PathSettings {
        self.parts.integrator
    }

    /// Samples per pixel.
    #[must_use]
    pub fn spp(&self) -> u32 {
        self.parts.spp
    }

    /// The materials.
    #[must_use]
    pub fn materials(&self) -> &[Material] {
        &self.parts.materials
    }

    /// The shapes.
    #[must_use]
    pub fn shapes(&self) -> &[Shape] {
        &self.parts.shapes
    }

    /// The same scene with another sample count.
    ///
    /// # Errors
    /// [`SceneError::SampleCount`] for 0 or more than [`MAX_SPP`].
    pub fn with_spp(mut self, spp: u32) -> Result<Self, SceneError> {
        if spp == 0 || spp > MAX_SPP {
            return Err(SceneError::SampleCount(spp));
        }
        self.parts.spp = spp;
        Ok(self)
    }

    /// The parts, to change and check again.
    #[must_use]
    pub fn into_parts(self) -> SceneParts {
        self.parts
    }
}

/// Finite and non-negative in every channel.
fn valid_radiance(c: Rgb) -> bool {
    c.is_finite() && c.r >= 0.0 && c.g >= 0.0 && c.b >= 0.0
}
