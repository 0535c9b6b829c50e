//! What can be wrong with a scene.

/// Why [`crate::Scene::new`] refused a scene.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// A film side is 0 or too large, or the film has too many pixels.
    #[error(
        "film is {width}x{height}: each side must be 1 to {} and the film at most {} pixels",
        crate::MAX_FILM_SIDE,
        crate::MAX_FILM_PIXELS
    )]
    FilmSize {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// The sample count is 0 or too large.
    #[error("{0} samples per pixel: must be 1 to {max}", max = crate::MAX_SPP)]
    SampleCount(u32),
    /// The path depth is 0 or too large.
    #[error("max_depth {0}: must be 1 to {max}", max = crate::MAX_PATH_DEPTH)]
    PathDepth(u32),
    /// The camera's parameters are out of range.
    #[error("camera: {0}")]
    Camera(String),
    /// A material's parameters are out of range.
    #[error("material {index}: {reason}")]
    Material {
        /// Index of the material.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// A shape refers to a material that does not exist.
    #[error("shape {shape} refers to material {material}, which does not exist")]
    MissingMaterial {
        /// Index of the shape.
        shape: usize,
        /// The missing material's index.
        material: usize,
    },
    /// The environment's radiance is negative or not finite.
    #[error("environment: radiance must be finite and non-negative")]
    Environment,
    /// A shape's emitted radiance is negative or not finite.
    #[error("shape {shape}: emitted radiance must be finite and non-negative")]
    Radiance {
        /// Index of the shape.
        shape: usize,
    },
    /// The reconstruction filter's parameters are out of range.
    #[error("film filter: {0}")]
    Filter(String),
    /// The integrator's parameters are out of range.
    #[error("integrator: {0}")]
    Integrator(String),
    /// A shape's transform does not suit its geometry.
    #[error("shape {shape}: {reason}")]
    Shape {
        /// Index of the shape.
        shape: usize,
        /// What is wrong.
        reason: String,
    },
    /// The shapes have more triangles than the tracer indexes.
    #[error("the scene has {0} triangles: at most about 4.29 billion are supported")]
    TooManyTriangles(u64),
    /// A point or directional light has a non-finite position or direction, a zero direction,
    /// or a negative or non-finite intensity.
    #[error("light {index}: its position or direction must be finite (a direction not zero) and its intensity finite and non-negative")]
    Light {
        /// Index of the light.
        index: usize,
    },
}
