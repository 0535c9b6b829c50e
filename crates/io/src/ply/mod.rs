//! PLY (Stanford polygon file format) reading and writing: [`read_ply`] and [`write_ply`].
//!
//! # Reading
//! [`read_ply`] reads PLY 1.0 in all three encodings (`ascii`, `binary_little_endian`,
//! `binary_big_endian`) into a [`PolyMesh`](luxel_geometry::PolyMesh).
//!
//! * **Header**: `ply`, `format`, `comment`, `obj_info`, `element NAME COUNT`,
//!   `property TYPE NAME`, `property list COUNT_TYPE ITEM_TYPE NAME` and `end_header`; lines may
//!   end in `\n` or `\r\n`, blank lines are ignored. Types are `char uchar short ushort int
//!   uint float double` and their aliases `int8 uint8 int16 uint16 int32 uint32 float32
//!   float64`; list counts must have an integer type.
//! * **`vertex`** (required, once): `x y z` (required, any scalar type, stored as `f32`);
//!   `nx ny nz`; texture coordinates `u v`, `s t`, `texture_u texture_v` or `texture_s
//!   texture_t`; colour `red green blue` (or `diffuse_red diffuse_green diffuse_blue`) and
//!   `alpha` (or `diffuse_alpha`). Integer colour values are divided by their type's maximum
//!   (`uchar` by 255), float ones are taken as they are. A group (normal, uv, colour) is read
//!   only when all its components are present. Normals and uvs are per vertex
//!   ([`Attribute::PerVertex`](luxel_geometry::Attribute::PerVertex)). Every value that is read
//!   must be finite: `nan`, `inf` and binary NaN or infinite values (or a `double` too large
//!   for `float`) are errors naming the vertex, the property and the place.
//! * **`face`**: the list `vertex_indices` (or `vertex_index`) with any integer count and index
//!   type, signed or unsigned. A face needs at least 3 indices; a negative or out-of-range
//!   index is an error.
//! * **`tristrips`**: the list `vertex_indices`, strips separated by `-1` (or `4294967295` for
//!   `uint` indices), is turned into triangles (alternating winding, degenerate triangles
//!   dropped).
//! * Every other element and property is skipped (lists included).
//!
//! ASCII bodies are read as whitespace-separated tokens (line breaks are not significant),
//! and values of skipped properties are not checked; data after the last element is ignored
//! in all encodings. A UTF-8 byte-order mark before `ply` is skipped.
//!
//! Errors ([`PlyError`]) carry a [`Location`]: line and column in the header and in ASCII
//! bodies, a byte offset in binary bodies. No input makes the reader panic, and it allocates
//! no more than the input could hold, whatever the header claims.
//!
//! # Writing
//! [`write_ply`] writes `x y z` as `float`, then `nx ny nz`, `u v`, `red green blue` and
//! `alpha` when the mesh has them, and faces as `property list uchar int vertex_indices`
//! (`uint` counts when a face has more than 255 corners, `uint` indices beyond `i32::MAX`
//! vertices). Per-corner attributes are first made per-vertex with
//! [`unify_corner_attributes`](luxel_geometry::unify_corner_attributes), which splits vertices
//! along seams. PLY has no place for OBJ weights, lines, points, object/group/smoothing/material
//! ranges or material libraries: they are dropped
//! ([`unsupported_by`](crate::mesh_file::unsupported_by) names them, so that callers can warn). ASCII output prints floats in Rust's shortest round-trip form, so in all
//! encodings reading gives back the written floats bit for bit (colours up to `uchar`
//! quantisation): for a mesh with per-vertex attributes, `read_ply` inverts `write_ply`.
//!
//! ```
//! use luxel_geometry::PolyMesh;
//! use luxel_io::ply::{read_ply, write_ply, PlyWriteOptions};
//! use luxel_math::Point3;
//!
//! let p = vec![Point3::ZERO, Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
//! let mesh = PolyMesh::from_polygons(p, &[[0u32, 1, 2]]).unwrap();
//! let mut bytes = Vec::new();
//! write_ply(&mesh, &mut bytes, &PlyWriteOptions::default()).unwrap();
//! assert_eq!(read_ply(&bytes).unwrap(), mesh);
//! ```

mod header;
mod read;
#[cfg(test)]
mod tests;
mod write;

pub use read::read_ply;
pub use write::{write_ply, PlyColorType, PlyFormat, PlyWriteOptions};

use luxel_geometry::MeshError;

use crate::error::Location;

/// Why a PLY file could not be read. Every variant carries the [`Location`] of the problem,
/// and `Display` starts with it: `3:10: expected ...` or `byte 1234: file ends ...`, so that a
/// caller can prefix the path.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PlyError {
    /// The input has no bytes at all.
    #[error("{location}: the file is empty; expected 'ply' on the first line")]
    Empty {
        /// Always line 1, column 1.
        location: Location,
    },
    /// The first line is not `ply`.
    #[error("{location}: expected 'ply' on the first line, found {found}")]
    NotPly {
        /// Line 1.
        location: Location,
        /// What the first line holds, quoted (shortened if long).
        found: String,
    },
    /// The `format` line names no known encoding.
    #[error(
        "{location}: expected a format (ascii, binary_little_endian or binary_big_endian), \
         found {found}"
    )]
    UnknownFormat {
        /// Where the format word is (or should be).
        location: Location,
        /// What was found, quoted, or `end of line`.
        found: String,
    },
    /// A header line is malformed or the header lacks something the reader needs.
    #[error("{location}: {message}")]
    Header {
        /// Line and column of the offending word.
        location: Location,
        /// What was expected and what was found.
        message: String,
    },
    /// The input ends before `end_header`.
    #[error("{location}: file ends inside the header; expected a line 'end_header'")]
    UnterminatedHeader {
        /// The end of the input.
        location: Location,
    },
    /// The body holds fewer elements than the header promises.
    #[error(
        "{location}: file ends at element '{element}' {index} (counting from 0), but the \
         header promises {count}"
    )]
    Truncated {
        /// The end of the input.
        location: Location,
        /// Name of the element being read.
        element: String,
        /// Which one (0-based) the input ends in.
        index: u64,
        /// How many the header declares.
        count: u64,
    },
    /// A value in the body does not fit its declared type (ASCII), or a list length is
    /// negative.
    #[error("{location}: expected {expected}, found {found}")]
    BadNumber {
        /// The value's place.
        location: Location,
        /// What the header's type allows.
        expected: String,
        /// The value as written, quoted.
        found: String,
    },
    /// A face has fewer than 3 vertex indices.
    #[error("{location}: {element} {face} has {count} vertex indices; a face needs at least 3")]
    FaceTooSmall {
        /// The place of the face's list length.
        location: Location,
        /// Name of the element (`face`).
        element: String,
        /// Which face (0-based, within its element).
        face: u64,
        /// Its index count.
        count: u64,
    },
    /// A face (or strip) references a vertex that does not exist.
    #[error(
        "{location}: {element} {face} references vertex {index}, but the file has \
         {vertex_count} vertices (indices start at 0)"
    )]
    IndexOutOfRange {
        /// The place of the index.
        location: Location,
        /// Name of the element (`face` or `tristrips`).
        element: String,
        /// Which face or strip (0-based, within its element).
        face: u64,
        /// The offending index (may be negative).
        index: i64,
        /// How many vertices the header declares.
        vertex_count: u64,
    },
    /// A vertex value that luxel reads (a coordinate, normal, uv, colour or alpha) is NaN or
    /// infinite, or a `double` too large for `float`.
    #[error("{location}: vertex {vertex} has {property} = {value}; mesh values must be finite")]
    NonFinite {
        /// The value's place.
        location: Location,
        /// Which vertex (0-based).
        vertex: u64,
        /// The property's name.
        property: String,
        /// The value as read.
        value: String,
    },
    /// The mesh would exceed luxel's 32-bit index range.
    #[error("{location}: {message}")]
    TooLarge {
        /// Where the limit was reached.
        location: Location,
        /// Which limit.
        message: String,
    },
}

impl PlyError {
    /// Where in the input the problem is.
    #[must_use]
    pub fn location(&self) -> Location {
        match self {
            PlyError::Empty { location }
            | PlyError::NotPly { location, .. }
            | PlyError::UnknownFormat { location, .. }
            | PlyError::Header { location, .. }
            | PlyError::UnterminatedHeader { location }
            | PlyError::Truncated { location, .. }
            | PlyError::BadNumber { location, .. }
            | PlyError::FaceTooSmall { location, .. }
            | PlyError::IndexOutOfRange { location, .. }
            | PlyError::NonFinite { location, .. }
            | PlyError::TooLarge { location, .. } => *location,
        }
    }
}

/// Why [`write_ply`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlyWriteError {
    /// The output could not be written.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Splitting vertices along uv or normal seams would exceed luxel's index range.
    #[error("cannot write the mesh as PLY: {0}")]
    TooLarge(#[from] MeshError),
}

impl From<PlyWriteError> for std::io::Error {
    /// Keeps an I/O error as it is (so a closed pipe stays `BrokenPipe`); anything else
    /// becomes `InvalidInput` with the message.
    fn from(e: PlyWriteError) -> Self {
        match e {
            PlyWriteError::Io(e) => e,
            other => std::io::Error::new(std::io::ErrorKind::InvalidInput, other.to_string()),
        }
    }
}

/// Quotes `bytes` for an error message, escaping control characters and shortening to 40
/// characters.
pub(super) fn quoted(bytes: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(bytes);
    let mut s = String::from("'");
    for (i, ch) in text.chars().enumerate() {
        if i == MAX {
            s.push_str("...");
            break;
        }
        s.extend(ch.escape_debug());
    }
    s.push('\'');
    s
}

pub(super) fn found(tok: Option<&(u32, &[u8])>) -> String {
    tok.map_or_else(|| "end of line".to_owned(), |t| quoted(t.1))
}
