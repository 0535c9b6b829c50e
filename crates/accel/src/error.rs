//! Errors of building accelerators.

/// Why an accelerator or its input could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AccelError {
    /// A triangle names a vertex that does not exist.
    #[error("triangle {triangle} references vertex {index}, but there are only {count} vertices")]
    IndexOutOfRange {
        /// The triangle's index.
        triangle: usize,
        /// The missing vertex index.
        index: u32,
        /// The number of vertices.
        count: usize,
    },
    /// More primitives than 32-bit indices can name.
    #[error("{count} primitives are more than an accelerator holds (at most 4294967295)")]
    TooManyPrimitives {
        /// The number given.
        count: usize,
    },
    /// A build option outside its range.
    #[error("{option} = {value} is out of range: {expected}")]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        expected: &'static str,
    },
}
