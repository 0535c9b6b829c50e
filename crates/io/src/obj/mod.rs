//! Wavefront OBJ: reading ([`read_obj`]) and writing ([`write_obj`]).
//!
//! The reader is byte-level and parallel for large files; see [`read_obj_with`]. The writer
//! round-trips: `read_obj(write_obj(m)) == m` for every [`PolyMesh`] in OBJ's form (uvs and
//! normals absent or per corner, not both weights and colours, no alphas without colours,
//! names that [`check_obj_names`] accepts), because floats are written in the shortest form
//! that reads back to the same bits. Every file it writes reads back: names that would not
//! are refused.

mod read;
mod write;

pub use read::{read_obj, read_obj_with, ObjData, ObjReadOptions, MAX_WARNINGS};
pub use write::{check_obj_names, write_obj, ObjWriteError};

use crate::error::Location;

#[cfg(doc)]
use luxel_geometry::PolyMesh;

/// Why an OBJ file could not be read. `Display` starts with the place (`line:col: ...`) where
/// there is one, so a caller prefixes the path.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ObjError {
    /// The file has no bytes at all.
    #[error("the file is empty")]
    Empty,
    /// The file holds a NUL byte: it is binary, not OBJ text.
    #[error("{at}: found a NUL byte: this is a binary file, not an OBJ text file")]
    NotText {
        /// Where the NUL byte is.
        at: Location,
    },
    /// The file has no `v` and no `f` statement.
    #[error("no geometry: the file has no 'v' or 'f' statements (is it an OBJ file?)")]
    NoGeometry,
    /// A statement could not be parsed.
    #[error("{at}: {message}")]
    Syntax {
        /// Where.
        at: Location,
        /// What was expected and what was found.
        message: String,
    },
    /// The file describes a mesh luxel cannot hold (more elements than 32-bit indices reach).
    #[error("{0}")]
    Mesh(#[from] luxel_geometry::MeshError),
    /// A face, line or point references an element the file does not define.
    #[error("{at}: element {face} references {what} {index}, but the file defines only {count}")]
    IndexOutOfRange {
        /// Where the statement is.
        at: Location,
        /// Index (0-based) of the face (or line, or point) among its kind.
        face: usize,
        /// "vertex", "texture coordinate" or "normal".
        what: &'static str,
        /// The 1-based index as resolved.
        index: u64,
        /// How many such elements the file defines.
        count: usize,
    },
}

impl ObjError {
    /// The place of the error in the file, if it has one.
    #[must_use]
    pub fn location(&self) -> Option<Location> {
        match self {
            ObjError::NotText { at }
            | ObjError::Syntax { at, .. }
            | ObjError::IndexOutOfRange { at, .. } => Some(*at),
            ObjError::Empty | ObjError::NoGeometry | ObjError::Mesh(_) => None,
        }
    }
}

/// Something the reader skipped or repaired.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjWarning {
    /// Where.
    pub at: Location,
    /// What was skipped and why.
    pub message: String,
}

impl core::fmt::Display for ObjWarning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}: {}", self.at, self.message)
    }
}
