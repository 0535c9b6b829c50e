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

pub use camera::{Camera, FilmRays, FovAxis};
pub use error::SceneError;
pub use materials::{
    metal, Conductor, Dielectric, Diffuse, Distribution, FresnelModel, Material, Microfacet,
    Mirror, Plastic, RoughConductor, RoughDielectric, METAL_NAMES,
};
pub use shape::{Analytic, Geometry, Shape, TriangleMesh, MAX_MESH_TRIANGLES};

use luxel_math::{Point3, Rgb, Vector3};

/// The largest film side in pixels.
pub const MAX_FILM_SIDE: u32 = 1 << 16;

/// The most pixels a film may have (`16384²`, about 268 million).
pub const MAX_FILM_PIXELS: u64 = 1 << 28;

/// The largest sample count per pixel.
pub const MAX_SPP: u32 = 1 << 24;

/// The longest path the integrator may be asked for.
pub const MAX_PATH_DEPTH: u32 = 1024;

/// The image: its size in pixels and its reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels, `1..=MAX_FILM_SIDE`.
    pub width: u32,
    /// Height in pixels, `1..=MAX_FILM_SIDE`.
    pub height: u32,
    /// How samples around a pixel's centre make its value.
    pub filter: Filter,
}

/// The largest filter radius, in pixels.
pub const MAX_FILTER_RADIUS: f32 = 16.0;

/// A pixel reconstruction filter (Mitsuba's `rfilter`): pixel `(x, y)` is the average of the
/// image around its centre `(x + ½, y + ½)` weighted by `w(dx) · w(dy)`. luxel samples the
/// offsets from the filter itself (filter importance sampling), so every sample has weight
/// 1 and pixels stay independent of each other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// `w = 1` on `[-½, ½]`: each sample counts for the pixel it falls in.
    Box,
    /// `w = max(0, 1 - |d| / radius)` (Mitsuba's `tent`, radius 1 by default).
    Tent {
        /// Radius in pixels, `(0, MAX_FILTER_RADIUS]`.
        radius: f32,
    },
    /// `w = exp(-d² / 2σ²) - exp(-(4σ)² / 2σ²)` on `[-4σ, 4σ]` (Mitsuba's `gaussian`, σ = 0.5
    /// by default).
    Gaussian {
        /// The standard deviation `σ` in pixels, `(0, MAX_FILTER_RADIUS / 4]`.
        stddev: f32,
    },
}

impl Filter {
    /// The filter's radius in pixels.
    #[must_use]
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box => 0.5,
            Filter::Tent { radius } => radius,
            Filter::Gaussian { stddev } => 4.0 * stddev,
        }
    }

    fn check(&self) -> Result<(), SceneError> {
        let r = self.radius();
        if !(r > 0.0 && r <= MAX_FILTER_RADIUS) {
            return Err(SceneError::Filter(format!(
                "radius {r}: must be in (0, {MAX_FILTER_RADIUS}] pixels"
            )));
        }
        Ok(())
    }
}

/// A light that is not a shape: a point or a direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// Light from one point, the same intensity in every direction (Mitsuba's `point`).
    Point {
        /// Where.
        position: Point3,
        /// Radiant intensity (W/sr per channel), finite and `>= 0`.
        intensity: Rgb,
    },
    /// Light from infinitely far away in one direction, as the sun (Mitsuba's
    /// `directional`).
    Directional {
        /// The direction the light travels in (need not be unit length; not zero).
        direction: Vector3,
        /// Irradiance on a surface facing the light (W/m² per channel), finite and `>= 0`.
        irradiance: Rgb,
    },
}

/// The integrator and its settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Path tracing (Mitsuba's `path`): the default.
    Path(PathSettings),
    /// Direct lighting only (Mitsuba's `direct`): at the first surface the camera sees,
    /// light samples and BSDF samples combined by multiple importance sampling.
    Direct(DirectSettings),
    /// Whitted-style ray tracing: mirror reflection and refraction followed recursively,
    /// point-sampled shadow rays to every light elsewhere.
    Whitted(WhittedSettings),
}

impl Default for Integrator {
    fn default() -> Self {
        Self::Path(PathSettings::default())
    }
}

/// The direct-lighting integrator's settings (Mitsuba's `direct`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DirectSettings {
    /// Light samples per camera sample, `0..=MAX_STRATEGY_SAMPLES`. Default 1.
    pub emitter_samples: u32,
    /// BSDF samples per camera sample, `0..=MAX_STRATEGY_SAMPLES`. Default 1.
    pub bsdf_samples: u32,
}

impl Default for DirectSettings {
    fn default() -> Self {
        Self {
            emitter_samples: 1,
            bsdf_samples: 1,
        }
    }
}

/// The most light or BSDF samples the direct integrator may take per camera sample.
pub const MAX_STRATEGY_SAMPLES: u32 = 1024;

/// The Whitted integrator's settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WhittedSettings {
    /// The most segments of a path of mirror reflections and refractions, `1..=MAX_PATH_DEPTH`.
    /// Default 8.
    pub max_depth: u32,
}

impl Default for WhittedSettings {
    fn default() -> Self {
        Self { max_depth: 8 }
    }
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
    /// The integrator.
    pub integrator: Integrator,
    /// Samples per pixel, `1..=MAX_SPP`.
    pub spp: u32,
    /// The materials, referred to by index from the shapes.
    pub materials: Vec<Material>,
    /// The shapes.
    pub shapes: Vec<Shape>,
    /// Point and directional lights.
    pub lights: Vec<Light>,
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
        let Film { width, height, .. } = parts.film;
        if width == 0 || height == 0 || width > MAX_FILM_SIDE || height > MAX_FILM_SIDE {
            return Err(SceneError::FilmSize { width, height });
        }
        if u64::from(width) * u64::from(height) > MAX_FILM_PIXELS {
            return Err(SceneError::FilmSize { width, height });
        }
        if parts.spp == 0 || parts.spp > MAX_SPP {
            return Err(SceneError::SampleCount(parts.spp));
        }
        parts.film.filter.check()?;
        match parts.integrator {
            Integrator::Path(PathSettings { max_depth, .. })
            | Integrator::Whitted(WhittedSettings { max_depth }) => {
                if max_depth == 0 || max_depth > MAX_PATH_DEPTH {
                    return Err(SceneError::PathDepth(max_depth));
                }
            }
            Integrator::Direct(d) => {
                for (name, n) in [
                    ("emitter_samples", d.emitter_samples),
                    ("bsdf_samples", d.bsdf_samples),
                ] {
                    if n > MAX_STRATEGY_SAMPLES {
                        return Err(SceneError::Integrator(format!(
                            "direct: {name} {n}: at most {MAX_STRATEGY_SAMPLES}"
                        )));
                    }
                }
                if d.emitter_samples + d.bsdf_samples == 0 {
                    return Err(SceneError::Integrator(
                        "direct: emitter_samples and bsdf_samples cannot both be 0".into(),
                    ));
                }
            }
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
            if s.to_world
                .matrix()
                .to_cols_array()
                .iter()
                .any(|v| !v.is_finite())
            {
                return Err(SceneError::Shape {
                    shape: i,
                    reason: "to_world is not finite".into(),
                });
            }
            s.analytic()
                .map_err(|reason| SceneError::Shape { shape: i, reason })?;
        }
        let triangles: u64 = parts.shapes.iter().map(|s| s.num_triangles() as u64).sum();
        if triangles > u64::from(u32::MAX) - parts.shapes.len() as u64 {
            return Err(SceneError::TooManyTriangles(triangles));
        }
        for (i, l) in parts.lights.iter().enumerate() {
            let ok = match *l {
                Light::Point {
                    position,
                    intensity,
                } => position.is_finite() && valid_radiance(intensity),
                Light::Directional {
                    direction,
                    irradiance,
                } => {
                    direction.is_finite()
                        && direction.length_squared() > 0.0
                        && direction.length_squared().is_finite()
                        && valid_radiance(irradiance)
                }
            };
            if !ok {
                return Err(SceneError::Light { index: i });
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

    /// The integrator.
    #[must_use]
    pub fn integrator(&self) -> Integrator {
        self.parts.integrator
    }

    /// The point and directional lights.
    #[must_use]
    pub fn lights(&self) -> &[Light] {
        &self.parts.lights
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

    /// The same scene with another integrator.
    ///
    /// # Errors
    /// [`SceneError`] for settings out of range, as [`Scene::new`] checks them.
    pub fn with_integrator(self, integrator: Integrator) -> Result<Self, SceneError> {
        let mut parts = self.parts;
        parts.integrator = integrator;
        Scene::new(parts)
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
