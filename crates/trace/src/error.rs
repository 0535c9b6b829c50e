//! Why a render cannot run.

/// Why [`crate::render`] failed.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The accelerator refused the geometry (too many triangles).
    #[error("scene geometry: {0}")]
    Accel(#[from] luxel_accel::AccelError),
}
