//! PLY (Stanford polygon file format) reading and writing: [`read_ply`] and [`write_ply`].
//!
//! # Reading
//! [`read_ply`] reads PLY 1.0 in all three encodings (`ascii`, `binary_little_endian`,
//! `binary_big_endian`) into a [`PolyMesh`].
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
//!   only when all its components are present. Per-vertex normals and uvs become
//!   `corner_normals`/`corner_uvs` equal to `corner_positions`.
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
//! in all encodings.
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
//! [`unify_corner_attributes`], which splits vertices along seams. PLY has no place for
//! OBJ weights, lines, points, object/group/smoothing/material ranges or material libraries:
//! they are dropped. ASCII output prints floats in Rust's shortest round-trip form, so in all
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

use std::borrow::Cow;
use std::io::{BufWriter, Write};

use luxel_geometry::unify::{corner_attributes_are_unified, unify_corner_attributes};
use luxel_geometry::{MeshError, PolyMesh};
use luxel_math::{Normal3, Point2, Point3, Rgb};

use crate::error::Location;

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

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
            | PlyError::TooLarge { location, .. } => *location,
        }
    }
}

/// Why [`write_ply`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlyWriteError {
    /// The output could not be written.
    #[error("cannot write PLY data: {0}")]
    Io(#[from] std::io::Error),
    /// The mesh breaks the [`PolyMesh`] invariant (see [`PolyMesh::validate`]).
    #[error("cannot write an invalid mesh as PLY: {0}")]
    InvalidMesh(#[from] MeshError),
}

/// Quotes `bytes` for an error message, escaping control characters and shortening to 40
/// characters.
fn quoted(bytes: &[u8]) -> String {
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

fn found(tok: Option<&(u32, &[u8])>) -> String {
    tok.map_or_else(|| "end of line".to_owned(), |t| quoted(t.1))
}

// ---------------------------------------------------------------------------------------------
// Header
// ---------------------------------------------------------------------------------------------

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(word: &[u8]) -> Option<Self> {
        Some(match word {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// The value range of an integer type; `None` for floats.
    fn int_range(self) -> Option<(i64, i64)> {
        Some(match self {
            Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
            Scalar::U8 => (0, u8::MAX.into()),
            Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
            Scalar::U16 => (0, u16::MAX.into()),
            Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
            Scalar::U32 => (0, u32::MAX.into()),
            Scalar::F32 | Scalar::F64 => return None,
        })
    }

    /// What a value of this type looks like, for error messages.
    fn expected(self) -> String {
        match self.int_range() {
            Some((lo, hi)) => format!("a {} (a whole number from {lo} to {hi})", self.name()),
            None => format!("a {} (a number)", self.name()),
        }
    }

    /// What integer colour components are divided by: the type's maximum (1 for floats).
    fn color_divisor(self) -> f32 {
        match self.int_range() {
            Some((_, hi)) => hi as f32,
            None => 1.0,
        }
    }
}

const TYPE_NAMES: &str = "char, uchar, short, ushort, int, uint, float, double, or one of \
                          int8, uint8, int16, uint16, int32, uint32, float32, float64";
const INT_TYPE_NAMES: &str = "char, uchar, short, ushort, int, uint, or one of int8, uint8, \
                              int16, uint16, int32, uint32";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: Vec<u8>,
    kind: PropKind,
    line: u32,
}

/// Component slots of a vertex record.
const X: usize = 0;
const NX: usize = 3;
const U: usize = 6;
const RED: usize = 8;
const ALPHA: usize = 11;
const SLOTS: usize = 12;

/// Which vertex properties feed which slot.
#[derive(Clone, Debug, Default)]
struct VertexLayout {
    /// Per property: the slot it fills and the divisor applied to it.
    slots: Vec<Option<(usize, f32)>>,
    normals: bool,
    uvs: bool,
    colors: bool,
    alpha: bool,
}

#[derive(Clone, Debug)]
enum Role {
    Vertex(VertexLayout),
    /// Faces; the index of the `vertex_indices` property.
    Faces(usize),
    /// Triangle strips; the index of the `vertex_indices` property.
    Strips(usize),
    Other,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    line: u32,
    role: Role,
}

impl Element {
    /// The record size when every property is a scalar.
    fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0usize, |acc, p| match p.kind {
            PropKind::Scalar(t) => acc.checked_add(t.size()),
            PropKind::List { .. } => None,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Debug)]
struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Offset of the first body byte.
    body_start: usize,
    /// Line number of the first body line.
    body_line: u32,
    vertex_count: u64,
}

fn at(line: u32, col: u32) -> Location {
    Location::Text { line, col }
}

fn header_error(line: u32, col: u32, message: String) -> PlyError {
    PlyError::Header {
        location: at(line, col),
        message,
    }
}

/// Splits a header line into words with their 1-based columns.
fn words(line: &[u8]) -> Vec<(u32, &[u8])> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < line.len() {
        if line[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        while i < line.len() && !line[i].is_ascii_whitespace() {
            i += 1;
        }
        let col = u32::try_from(start + 1).unwrap_or(u32::MAX);
        out.push((col, &line[start..i]));
    }
    out
}

/// The column just past the end of a header line (for "found end of line" errors).
fn end_col(line: &[u8]) -> u32 {
    u32::try_from(line.len() + 1).unwrap_or(u32::MAX)
}

fn parse_type(line_no: u32, line: &[u8], w: Option<&(u32, &[u8])>) -> Result<Scalar, PlyError> {
    match w {
        Some(&(col, word)) => Scalar::parse(word).ok_or_else(|| {
            header_error(
                line_no,
                col,
                format!(
                    "expected a property type ({TYPE_NAMES}), found {}",
                    quoted(word)
                ),
            )
        }),
        None => Err(header_error(
            line_no,
            end_col(line),
            format!("expected a property type ({TYPE_NAMES}), found end of line"),
        )),
    }
}

/// Errors if a header line has more words than it should.
fn expect_end(line_no: u32, w: Option<&(u32, &[u8])>, after: &str) -> Result<(), PlyError> {
    match w {
        Some(&(col, word)) => Err(header_error(
            line_no,
            col,
            format!("expected end of line after {after}, found {}", quoted(word)),
        )),
        None => Ok(()),
    }
}

fn parse_header(bytes: &[u8]) -> Result<Header, PlyError> {
    if bytes.is_empty() {
        return Err(PlyError::Empty { location: at(1, 1) });
    }
    let mut pos = 0usize;
    let mut line_no = 0u32;
    let mut format: Option<Format> = None;
    let mut elements: Vec<Element> = Vec::new();
    let end_line;
    loop {
        if pos >= bytes.len() {
            return Err(PlyError::UnterminatedHeader {
                location: Location::of_offset(bytes, bytes.len()),
            });
        }
        let rest = &bytes[pos..];
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let raw = &rest[..len];
        pos = pos.saturating_add(len).saturating_add(1).min(bytes.len());
        line_no = line_no.saturating_add(1);
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let ws = words(line);
        if line_no == 1 {
            if ws.len() == 1 && ws[0].1 == b"ply" {
                continue;
            }
            return Err(PlyError::NotPly {
                location: at(1, 1),
                found: if line.is_empty() {
                    "an empty line".to_owned()
                } else {
                    quoted(line)
                },
            });
        }
        let Some(&(col, keyword)) = ws.first() else {
            continue;
        };
        match keyword {
            b"end_header" => {
                expect_end(line_no, ws.get(1), "'end_header'")?;
                end_line = line_no;
                break;
            }
            b"comment" | b"obj_info" => {}
            b"format" => {
                if format.is_some() {
                    return Err(header_error(
                        line_no,
                        col,
                        "expected one 'format' line, found a second one".to_owned(),
                    ));
                }
                let f = match ws.get(1) {
                    Some((_, b"ascii")) => Format::Ascii,
                    Some((_, b"binary_little_endian")) => Format::BinaryLittleEndian,
                    Some((_, b"binary_big_endian")) => Format::BinaryBigEndian,
                    other => {
                        return Err(PlyError::UnknownFormat {
                            location: at(line_no, other.map_or(end_col(line), |w| w.0)),
                            found: found(other),
                        })
                    }
                };
                match ws.get(2) {
                    Some((_, b"1.0")) => {}
                    other => {
                        return Err(header_error(
                            line_no,
                            other.map_or(end_col(line), |w| w.0),
                            format!(
                                "expected version '1.0' after the format, found {}",
                                found(other)
                            ),
                        ))
                    }
                }
                expect_end(line_no, ws.get(3), "the version")?;
                format = Some(f);
            }
            b"element" => {
                let Some(&(_, name)) = ws.get(1) else {
                    return Err(header_error(
                        line_no,
                        end_col(line),
                        "expected an element name, found end of line".to_owned(),
                    ));
                };
                let count_word = ws.get(2);
                let count = count_word
                    .and_then(|w| std::str::from_utf8(w.1).ok())
                    .and_then(|s| s.parse::<u64>().ok())
                    .ok_or_else(|| {
                        header_error(
                            line_no,
                            count_word.map_or(end_col(line), |w| w.0),
                            format!(
                                "expected an element count (a whole number), found {}",
                                found(count_word)
                            ),
                        )
                    })?;
                expect_end(line_no, ws.get(3), "the element count")?;
                elements.push(Element {
                    name: String::from_utf8_lossy(name).into_owned(),
                    count,
                    props: Vec::new(),
                    line: line_no,
                    role: Role::Other,
                });
            }
            b"property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(header_error(
                        line_no,
                        col,
                        "expected an 'element' line before the first 'property' line".to_owned(),
                    ));
                };
                let (kind, name_at) = if ws.get(1).is_some_and(|w| w.1 == b"list") {
                    let count = parse_type(line_no, line, ws.get(2))?;
                    if count.int_range().is_none() {
                        return Err(header_error(
                            line_no,
                            ws[2].0,
                            format!(
                                "expected an integer type for the list length ({INT_TYPE_NAMES}), \
                                 found {}",
                                quoted(ws[2].1)
                            ),
                        ));
                    }
                    let item = parse_type(line_no, line, ws.get(3))?;
                    (PropKind::List { count, item }, 4)
                } else {
                    (PropKind::Scalar(parse_type(line_no, line, ws.get(1))?), 2)
                };
                let Some(&(_, name)) = ws.get(name_at) else {
                    return Err(header_error(
                        line_no,
                        end_col(line),
                        "expected a property name, found end of line".to_owned(),
                    ));
                };
                expect_end(line_no, ws.get(name_at + 1), "the property name")?;
                el.props.push(Property {
                    name: name.to_vec(),
                    kind,
                    line: line_no,
                });
            }
            other => {
                return Err(header_error(
                    line_no,
                    col,
                    format!(
                        "expected a header keyword (format, comment, obj_info, element, property \
                         or end_header), found {}",
                        quoted(other)
                    ),
                ))
            }
        }
    }
    let Some(format) = format else {
        return Err(header_error(
            end_line,
            1,
            "expected a 'format' line before 'end_header'".to_owned(),
        ));
    };
    let mut vertex_count = None;
    for el in &mut elements {
        el.role = match el.name.as_str() {
            "vertex" => {
                if vertex_count.is_some() {
                    return Err(header_error(
                        el.line,
                        1,
                        "expected one 'vertex' element, found a second one".to_owned(),
                    ));
                }
                if el.count > u64::from(u32::MAX) {
                    return Err(PlyError::TooLarge {
                        location: at(el.line, 1),
                        message: format!(
                            "element 'vertex' has {} entries; luxel meshes hold at most {} \
                             vertices",
                            el.count,
                            u32::MAX
                        ),
                    });
                }
                vertex_count = Some(el.count);
                Role::Vertex(vertex_layout(el)?)
            }
            "face" => Role::Faces(index_property(el, &[b"vertex_indices", b"vertex_index"])?),
            "tristrips" => Role::Strips(index_property(el, &[b"vertex_indices", b"vertex_index"])?),
            _ => Role::Other,
        };
    }
    let Some(vertex_count) = vertex_count else {
        return Err(header_error(
            end_line,
            1,
            "expected an 'element vertex' line before 'end_header', found none".to_owned(),
        ));
    };
    Ok(Header {
        format,
        elements,
        body_start: pos,
        body_line: end_line.saturating_add(1),
        vertex_count,
    })
}

/// Finds the list property holding a face's vertex indices.
fn index_property(el: &Element, names: &[&[u8]]) -> Result<usize, PlyError> {
    let Some(i) = el
        .props
        .iter()
        .position(|p| names.contains(&p.name.as_slice()))
    else {
        return Err(header_error(
            el.line,
            1,
            format!(
                "expected a list property 'vertex_indices' (or 'vertex_index') in element '{}', \
                 found none",
                el.name
            ),
        ));
    };
    let p = &el.props[i];
    match p.kind {
        PropKind::List { item, .. } if item.int_range().is_some() => Ok(i),
        PropKind::List { item, .. } => Err(header_error(
            p.line,
            1,
            format!(
                "expected an integer type for the vertex indices ({INT_TYPE_NAMES}), found '{}'",
                item.name()
            ),
        )),
        PropKind::Scalar(_) => Err(header_error(
            p.line,
            1,
            format!(
                "expected '{}' to be a list property ('property list COUNT_TYPE INDEX_TYPE {}'), \
                 found a scalar",
                String::from_utf8_lossy(&p.name),
                String::from_utf8_lossy(&p.name)
            ),
        )),
    }
}

/// Maps the vertex element's properties to slots.
fn vertex_layout(el: &Element) -> Result<VertexLayout, PlyError> {
    let scalar = |name: &[u8]| {
        el.props
            .iter()
            .enumerate()
            .rev()
            .find_map(|(i, p)| match p.kind {
                PropKind::Scalar(t) if p.name == name => Some((i, t)),
                _ => None,
            })
    };
    let mut layout = VertexLayout {
        slots: vec![None; el.props.len()],
        ..VertexLayout::default()
    };
    // Fills `slot..slot + names.len()` from the first alternative whose names are all present.
    let mut group = |first_slot: usize, alternatives: &[&[&[u8]]], color: bool| -> bool {
        for names in alternatives {
            let found: Option<Vec<(usize, Scalar)>> = names.iter().map(|n| scalar(n)).collect();
            if let Some(found) = found {
                for (k, (i, t)) in found.into_iter().enumerate() {
                    let divisor = if color { t.color_divisor() } else { 1.0 };
                    layout.slots[i] = Some((first_slot + k, divisor));
                }
                return true;
            }
        }
        false
    };
    if !group(X, &[&[b"x", b"y", b"z"]], false) {
        let missing = ["x", "y", "z"]
            .into_iter()
            .find(|n| scalar(n.as_bytes()).is_none())
            .unwrap_or("x");
        let list = el.props.iter().any(|p| p.name == missing.as_bytes());
        return Err(header_error(
            el.line,
            1,
            format!(
                "expected a scalar property '{missing}' in element 'vertex' (a vertex needs x, y \
                 and z), found {}",
                if list { "a list" } else { "none" }
            ),
        ));
    }
    let normals = group(NX, &[&[b"nx", b"ny", b"nz"]], false);
    let uvs = group(
        U,
        &[
            &[b"u", b"v"],
            &[b"s", b"t"],
            &[b"texture_u", b"texture_v"],
            &[b"texture_s", b"texture_t"],
        ],
        false,
    );
    let colors = group(
        RED,
        &[
            &[b"red", b"green", b"blue"],
            &[b"diffuse_red", b"diffuse_green", b"diffuse_blue"],
        ],
        true,
    );
    let alpha = group(ALPHA, &[&[b"alpha"], &[b"diffuse_alpha"]], true);
    layout.normals = normals;
    layout.uvs = uvs;
    layout.colors = colors;
    layout.alpha = alpha;
    Ok(layout)
}

// ---------------------------------------------------------------------------------------------
// Body sources
// ---------------------------------------------------------------------------------------------

/// Why reading a value failed: the input ended (the caller knows which element it was in), or
/// a complete error.
enum Fail {
    Eof,
    Error(PlyError),
}

impl From<PlyError> for Fail {
    fn from(e: PlyError) -> Self {
        Fail::Error(e)
    }
}

/// A PLY body encoding.
trait Source {
    /// Reads one scalar as `f32`.
    fn value(&mut self, ty: Scalar) -> Result<f32, Fail>;
    /// Reads one integer (a list length or an index) of integer type `ty`.
    fn integer(&mut self, ty: Scalar) -> Result<i64, Fail>;
    /// Skips `n` values of type `ty`.
    fn skip(&mut self, ty: Scalar, n: u64) -> Result<(), Fail>;
    /// Where the value read last starts.
    fn last_location(&self) -> Location;
    /// The end of the input.
    fn end_location(&self) -> Location;
    /// Bytes left.
    fn remaining(&self) -> usize;
    /// Skips `count` records of `size` bytes at once if the encoding allows it; `Err` holds the
    /// record the input ends in.
    fn skip_records(&mut self, _count: u64, _size: usize) -> Option<Result<(), u64>> {
        None
    }
    /// Reads a face element whose only property is its index list in one pass, if the
    /// encoding allows it.
    fn index_lists(&mut self, _el: &Element, _out: &mut Builder) -> Option<Result<(), PlyError>> {
        None
    }
    /// Reads a vertex element whose properties are all scalars in one pass, if the encoding
    /// allows it.
    fn fixed_vertices(
        &mut self,
        _el: &Element,
        _layout: &VertexLayout,
        _out: &mut Builder,
    ) -> Option<Result<(), PlyError>> {
        None
    }
}

/// The first `N` bytes of `b` (zeros past its end; callers pass slices that are long enough).
#[inline]
fn first<const N: usize>(b: &[u8]) -> [u8; N] {
    b.first_chunk::<N>().copied().unwrap_or([0; N])
}

macro_rules! decode {
    ($big:expr, $t:ty, $b:expr) => {{
        let a = first::<{ core::mem::size_of::<$t>() }>($b);
        if $big {
            <$t>::from_be_bytes(a)
        } else {
            <$t>::from_le_bytes(a)
        }
    }};
}

#[inline]
fn decode_f32<const BIG: bool>(ty: Scalar, b: &[u8]) -> f32 {
    match ty {
        Scalar::I8 => f32::from(decode!(BIG, i8, b)),
        Scalar::U8 => f32::from(decode!(BIG, u8, b)),
        Scalar::I16 => f32::from(decode!(BIG, i16, b)),
        Scalar::U16 => f32::from(decode!(BIG, u16, b)),
        Scalar::I32 => decode!(BIG, i32, b) as f32,
        Scalar::U32 => decode!(BIG, u32, b) as f32,
        Scalar::F32 => decode!(BIG, f32, b),
        Scalar::F64 => decode!(BIG, f64, b) as f32,
    }
}

#[inline]
fn decode_int<const BIG: bool>(ty: Scalar, b: &[u8]) -> i64 {
    match ty {
        Scalar::I8 => decode!(BIG, i8, b).into(),
        Scalar::U8 => decode!(BIG, u8, b).into(),
        Scalar::I16 => decode!(BIG, i16, b).into(),
        Scalar::U16 => decode!(BIG, u16, b).into(),
        Scalar::I32 => decode!(BIG, i32, b).into(),
        Scalar::U32 => decode!(BIG, u32, b).into(),
        // The header admits only integer types for lengths and indices.
        Scalar::F32 => decode!(BIG, f32, b) as i64,
        Scalar::F64 => decode!(BIG, f64, b) as i64,
    }
}

/// A binary body; `BIG` selects big-endian.
struct Binary<'a, const BIG: bool> {
    bytes: &'a [u8],
    pos: usize,
    last: usize,
}

impl<'a, const BIG: bool> Binary<'a, BIG> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], Fail> {
        let end = self.pos.checked_add(n).ok_or(Fail::Eof)?;
        let s = self.bytes.get(self.pos..end).ok_or(Fail::Eof)?;
        self.last = self.pos;
        self.pos = end;
        Ok(s)
    }

    /// The next `count * size` bytes, or the record (0-based) in which the input ends.
    fn block(&mut self, count: u64, size: usize) -> Result<&'a [u8], u64> {
        let remaining = self.remaining();
        let total = usize::try_from(count)
            .ok()
            .and_then(|c| c.checked_mul(size))
            .filter(|&t| t <= remaining);
        match total {
            Some(t) => {
                let s = &self.bytes[self.pos..self.pos + t];
                self.pos += t;
                Ok(s)
            }
            None => Err((remaining / size.max(1)) as u64),
        }
    }
}

impl<const BIG: bool> Source for Binary<'_, BIG> {
    fn value(&mut self, ty: Scalar) -> Result<f32, Fail> {
        Ok(decode_f32::<BIG>(ty, self.take(ty.size())?))
    }

    fn integer(&mut self, ty: Scalar) -> Result<i64, Fail> {
        Ok(decode_int::<BIG>(ty, self.take(ty.size())?))
    }

    fn skip(&mut self, ty: Scalar, n: u64) -> Result<(), Fail> {
        let len = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(ty.size()))
            .ok_or(Fail::Eof)?;
        self.take(len).map(|_| ())
    }

    fn last_location(&self) -> Location {
        Location::Byte(self.last as u64)
    }

    fn end_location(&self) -> Location {
        Location::Byte(self.bytes.len() as u64)
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn skip_records(&mut self, count: u64, size: usize) -> Option<Result<(), u64>> {
        Some(self.block(count, size).map(|_| ()))
    }

    fn index_lists(&mut self, el: &Element, out: &mut Builder) -> Option<Result<(), PlyError>> {
        let [Property {
            kind: PropKind::List { count, item },
            ..
        }] = el.props.as_slice()
        else {
            return None;
        };
        let (count_size, item_size) = (count.size(), item.size());
        // Every face takes at least a length and 3 indices.
        let cap = self.remaining() / (count_size + 3 * item_size);
        let cap = usize::try_from(el.count).unwrap_or(usize::MAX).min(cap);
        out.face_starts.reserve(cap);
        out.corners.reserve(cap.saturating_mul(3));
        for face in 0..el.count {
            let start = self.pos;
            let Some(len_bytes) = self.bytes.get(start..).and_then(|b| b.get(..count_size)) else {
                return Some(Err(truncated(self, el, face)));
            };
            let n = decode_int::<BIG>(*count, len_bytes);
            let location = Location::Byte(start as u64);
            if n < 3 {
                return Some(Err(match u64::try_from(n) {
                    Ok(n) => PlyError::FaceTooSmall {
                        location,
                        element: el.name.clone(),
                        face,
                        count: n,
                    },
                    Err(_) => negative_length(location, n),
                }));
            }
            let first = start + count_size;
            let indices = usize::try_from(n)
                .ok()
                .and_then(|n| n.checked_mul(item_size))
                .and_then(|len| self.bytes.get(first..)?.get(..len));
            let Some(indices) = indices else {
                return Some(Err(truncated(self, el, face)));
            };
            for (k, b) in indices.chunks_exact(item_size).enumerate() {
                let index = decode_int::<BIG>(*item, b);
                let at = Location::Byte((first + k * item_size) as u64);
                match out.vertex(index, at, el, face) {
                    Ok(v) => out.corners.push(v),
                    Err(e) => return Some(Err(e)),
                }
            }
            self.pos = first + indices.len();
            if let Err(e) = out.end_face(location) {
                return Some(Err(e));
            }
        }
        Some(Ok(()))
    }

    fn fixed_vertices(
        &mut self,
        el: &Element,
        layout: &VertexLayout,
        out: &mut Builder,
    ) -> Option<Result<(), PlyError>> {
        let size = el.fixed_size().filter(|&s| s > 0)?;
        // (offset in record, type, slot, divisor) of every property that is kept.
        let mut fields = Vec::new();
        let mut offset = 0;
        for (p, slot) in el.props.iter().zip(&layout.slots) {
            let PropKind::Scalar(ty) = p.kind else {
                return None;
            };
            if let Some((slot, divisor)) = *slot {
                fields.push((offset, ty, slot, divisor));
            }
            offset += ty.size();
        }
        let block = match self.block(el.count, size) {
            Ok(b) => b,
            Err(index) => return Some(Err(truncated(self, el, index))),
        };
        out.reserve_vertices(block.len() / size);
        let mut vals = [0.0f32; SLOTS];
        for rec in block.chunks_exact(size) {
            for &(off, ty, slot, divisor) in &fields {
                vals[slot] = decode_f32::<BIG>(ty, rec.get(off..).unwrap_or_default()) / divisor;
            }
            out.push_vertex(&vals, layout);
        }
        Some(Ok(()))
    }
}

/// An ASCII body, read as whitespace-separated tokens.
struct Ascii<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: u32,
    line_start: usize,
    tok_line: u32,
    tok_col: u32,
}

impl<'a> Ascii<'a> {
    fn token(&mut self) -> Result<&'a [u8], Fail> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b'\n' {
                self.line = self.line.saturating_add(1);
                self.line_start = self.pos + 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(Fail::Eof);
        }
        self.tok_line = self.line;
        self.tok_col = u32::try_from(start - self.line_start + 1).unwrap_or(u32::MAX);
        Ok(&self.bytes[start..self.pos])
    }

    fn bad(&self, expected: String, tok: &[u8]) -> Fail {
        Fail::Error(PlyError::BadNumber {
            location: self.last_location(),
            expected,
            found: quoted(tok),
        })
    }
}

fn parse_int(tok: &[u8], ty: Scalar) -> Option<i64> {
    let (lo, hi) = ty.int_range()?;
    let v = std::str::from_utf8(tok).ok()?.parse::<i64>().ok()?;
    (lo..=hi).contains(&v).then_some(v)
}

impl Source for Ascii<'_> {
    fn value(&mut self, ty: Scalar) -> Result<f32, Fail> {
        let tok = self.token()?;
        let v = if ty.int_range().is_some() {
            parse_int(tok, ty).map(|v| v as f32)
        } else {
            // Parsing straight to f32 rounds once, also for `double` values.
            std::str::from_utf8(tok)
                .ok()
                .and_then(|s| s.parse::<f32>().ok())
        };
        v.ok_or_else(|| self.bad(ty.expected(), tok))
    }

    fn integer(&mut self, ty: Scalar) -> Result<i64, Fail> {
        let tok = self.token()?;
        parse_int(tok, ty).ok_or_else(|| self.bad(ty.expected(), tok))
    }

    fn skip(&mut self, _ty: Scalar, n: u64) -> Result<(), Fail> {
        for _ in 0..n {
            self.token()?;
        }
        Ok(())
    }

    fn last_location(&self) -> Location {
        at(self.tok_line, self.tok_col)
    }

    fn end_location(&self) -> Location {
        // Only needed for an error, so a second pass over the input is fine.
        Location::of_offset(self.bytes, self.bytes.len())
    }

    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// The mesh being read.
#[derive(Debug, Default)]
struct Builder {
    positions: Vec<Point3>,
    normals: Vec<Normal3>,
    uvs: Vec<Point2>,
    colors: Vec<Rgb>,
    alphas: Vec<f32>,
    face_starts: Vec<u32>,
    corners: Vec<u32>,
    vertex_count: u64,
}

impl Builder {
    fn reserve_vertices(&mut self, n: usize) {
        self.positions.reserve(n);
    }

    #[inline]
    fn push_vertex(&mut self, v: &[f32; SLOTS], layout: &VertexLayout) {
        self.positions.push(Point3::new(v[X], v[X + 1], v[X + 2]));
        if layout.normals {
            self.normals.push(Normal3::new(v[NX], v[NX + 1], v[NX + 2]));
        }
        if layout.uvs {
            self.uvs.push(Point2::new(v[U], v[U + 1]));
        }
        if layout.colors {
            self.colors.push(Rgb::new(v[RED], v[RED + 1], v[RED + 2]));
        }
        if layout.alpha {
            self.alphas.push(v[ALPHA]);
        }
    }

    /// Closes the face whose corners were pushed last.
    fn end_face(&mut self, location: Location) -> Result<(), PlyError> {
        let n = u32::try_from(self.corners.len()).map_err(|_| PlyError::TooLarge {
            location,
            message: format!(
                "the faces have more than {} corners, luxel's index limit",
                u32::MAX
            ),
        })?;
        self.face_starts.push(n);
        Ok(())
    }

    /// Checks an index read from the file.
    fn vertex(
        &self,
        index: i64,
        location: Location,
        el: &Element,
        face: u64,
    ) -> Result<u32, PlyError> {
        match u32::try_from(index) {
            Ok(v) if u64::from(v) < self.vertex_count => Ok(v),
            _ => Err(PlyError::IndexOutOfRange {
                location,
                element: el.name.clone(),
                face,
                index,
                vertex_count: self.vertex_count,
            }),
        }
    }
}

fn truncated<S: Source + ?Sized>(src: &S, el: &Element, index: u64) -> PlyError {
    PlyError::Truncated {
        location: src.end_location(),
        element: el.name.clone(),
        index,
        count: el.count,
    }
}

fn negative_length(location: Location, n: i64) -> PlyError {
    PlyError::BadNumber {
        location,
        expected: "a list length of 0 or more".to_owned(),
        found: format!("'{n}'"),
    }
}

/// Reads a list length, rejecting negative ones.
fn list_len<S: Source>(src: &mut S, ty: Scalar) -> Result<u64, Fail> {
    let n = src.integer(ty)?;
    u64::try_from(n).map_err(|_| Fail::Error(negative_length(src.last_location(), n)))
}

/// Skips property `p` of one record.
fn skip_property<S: Source>(src: &mut S, p: &Property) -> Result<(), Fail> {
    match p.kind {
        PropKind::Scalar(ty) => src.skip(ty, 1),
        PropKind::List { count, item } => {
            let n = list_len(src, count)?;
            src.skip(item, n)
        }
    }
}

/// Runs `record` for each of `el`'s records, turning the end of input into
/// [`PlyError::Truncated`].
fn each_record<S: Source>(
    src: &mut S,
    el: &Element,
    mut record: impl FnMut(&mut S, u64) -> Result<(), Fail>,
) -> Result<(), PlyError> {
    for i in 0..el.count {
        match record(src, i) {
            Ok(()) => {}
            Err(Fail::Eof) => return Err(truncated(src, el, i)),
            Err(Fail::Error(e)) => return Err(e),
        }
    }
    Ok(())
}

fn read_vertices<S: Source>(
    src: &mut S,
    el: &Element,
    layout: &VertexLayout,
    out: &mut Builder,
) -> Result<(), PlyError> {
    if let Some(result) = src.fixed_vertices(el, layout, out) {
        return result;
    }
    // Every record takes at least one byte per property in binary, and a character and a
    // separator in ASCII; reserving for half the binary bound is enough for both.
    let cap = src.remaining() / (2 * el.props.len()).max(1);
    out.reserve_vertices(usize::try_from(el.count).unwrap_or(usize::MAX).min(cap));
    let mut vals = [0.0f32; SLOTS];
    each_record(src, el, |src, _| {
        for (p, slot) in el.props.iter().zip(&layout.slots) {
            match (p.kind, slot) {
                (PropKind::Scalar(ty), Some((slot, divisor))) => {
                    vals[*slot] = src.value(ty)? / divisor;
                }
                _ => skip_property(src, p)?,
            }
        }
        out.push_vertex(&vals, layout);
        Ok(())
    })
}

fn read_faces<S: Source>(
    src: &mut S,
    el: &Element,
    index_prop: usize,
    out: &mut Builder,
) -> Result<(), PlyError> {
    if let Some(result) = src.index_lists(el, out) {
        return result;
    }
    each_record(src, el, |src, face| {
        for (k, p) in el.props.iter().enumerate() {
            let PropKind::List { count, item } = p.kind else {
                skip_property(src, p)?;
                continue;
            };
            if k != index_prop {
                skip_property(src, p)?;
                continue;
            }
            let n = list_len(src, count)?;
            let at_len = src.last_location();
            if n < 3 {
                return Err(Fail::Error(PlyError::FaceTooSmall {
                    location: at_len,
                    element: el.name.clone(),
                    face,
                    count: n,
                }));
            }
            for _ in 0..n {
                let index = src.integer(item)?;
                let v = out.vertex(index, src.last_location(), el, face)?;
                out.corners.push(v);
            }
            out.end_face(at_len)?;
        }
        Ok(())
    })
}

fn read_strips<S: Source>(
    src: &mut S,
    el: &Element,
    index_prop: usize,
    out: &mut Builder,
) -> Result<(), PlyError> {
    each_record(src, el, |src, strip| {
        for (k, p) in el.props.iter().enumerate() {
            let PropKind::List { count, item } = p.kind else {
                skip_property(src, p)?;
                continue;
            };
            if k != index_prop {
                skip_property(src, p)?;
                continue;
            }
            let n = list_len(src, count)?;
            // The last two vertices of the current strip and the number of triangles so far.
            let mut window: [Option<u32>; 2] = [None, None];
            let mut parity = false;
            for _ in 0..n {
                let index = src.integer(item)?;
                let location = src.last_location();
                if index == -1 || (item == Scalar::U32 && index == i64::from(u32::MAX)) {
                    window = [None, None];
                    parity = false;
                    continue;
                }
                let c = out.vertex(index, location, el, strip)?;
                if let [Some(a), Some(b)] = window {
                    if a != b && b != c && a != c {
                        let tri = if parity { [b, a, c] } else { [a, b, c] };
                        out.corners.extend_from_slice(&tri);
                        out.end_face(location)?;
                    }
                    parity = !parity;
                }
                window = [window[1], Some(c)];
            }
        }
        Ok(())
    })
}

fn skip_element<S: Source>(src: &mut S, el: &Element) -> Result<(), PlyError> {
    if let Some(size) = el.fixed_size() {
        if let Some(result) = src.skip_records(el.count, size) {
            return result.map_err(|index| truncated(src, el, index));
        }
    }
    each_record(src, el, |src, _| {
        for p in &el.props {
            skip_property(src, p)?;
        }
        Ok(())
    })
}

fn read_body<S: Source>(src: &mut S, header: &Header) -> Result<PolyMesh, PlyError> {
    let mut out = Builder {
        face_starts: vec![0],
        vertex_count: header.vertex_count,
        ..Builder::default()
    };
    let mut layout = &VertexLayout::default();
    for el in &header.elements {
        // An element without properties takes no bytes, whatever its count.
        if el.props.is_empty() || el.count == 0 {
            continue;
        }
        match &el.role {
            Role::Vertex(l) => {
                layout = l;
                read_vertices(src, el, l, &mut out)?;
            }
            Role::Faces(i) => read_faces(src, el, *i, &mut out)?,
            Role::Strips(i) => read_strips(src, el, *i, &mut out)?,
            Role::Other => skip_element(src, el)?,
        }
    }
    let mut mesh = PolyMesh::new();
    mesh.positions = out.positions;
    mesh.face_starts = out.face_starts;
    mesh.corner_positions = out.corners;
    if layout.normals {
        mesh.normals = out.normals;
        mesh.corner_normals.clone_from(&mesh.corner_positions);
    }
    if layout.uvs {
        mesh.uvs = out.uvs;
        mesh.corner_uvs.clone_from(&mesh.corner_positions);
    }
    if layout.colors {
        mesh.colors = out.colors;
    }
    if layout.alpha {
        mesh.alphas = out.alphas;
    }
    Ok(mesh)
}

/// Reads a PLY file (ASCII, binary little-endian or binary big-endian, version 1.0) from its
/// bytes. See the [module documentation](self) for what is read and what is skipped.
///
/// Per-vertex normals and uvs come back with `corner_normals` and `corner_uvs` equal to
/// `corner_positions`; colours are in `[0, 1]` for integer colour types.
///
/// # Errors
/// A [`PlyError`] naming the place and what was expected there: a missing or malformed header,
/// a body shorter than the header promises, a value that does not fit its type, a face with
/// fewer than 3 indices, or an index that is negative or not below the vertex count.
pub fn read_ply(bytes: &[u8]) -> Result<PolyMesh, PlyError> {
    let header = parse_header(bytes)?;
    let body = &bytes[header.body_start..];
    match header.format {
        Format::Ascii => {
            let mut src = Ascii {
                bytes,
                pos: header.body_start,
                line: header.body_line,
                line_start: header.body_start,
                tok_line: header.body_line,
                tok_col: 1,
            };
            read_body(&mut src, &header)
        }
        Format::BinaryLittleEndian => read_body(&mut binary::<false>(bytes, body), &header),
        Format::BinaryBigEndian => read_body(&mut binary::<true>(bytes, body), &header),
    }
}

fn binary<'a, const BIG: bool>(bytes: &'a [u8], body: &[u8]) -> Binary<'a, BIG> {
    let start = bytes.len() - body.len();
    Binary {
        bytes,
        pos: start,
        last: start,
    }
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// The encoding [`write_ply`] uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlyFormat {
    /// `format ascii 1.0`: one line per vertex and face; larger and slower, but readable.
    Ascii,
    /// `format binary_little_endian 1.0` (the default): compact and fast.
    #[default]
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

/// How [`write_ply`] stores vertex colours and alphas.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlyColorType {
    /// `uchar` (the default): each component clamped to `[0, 1]`, times 255, rounded to the
    /// nearest integer. A component `k / 255` reads back exactly; others are quantised.
    #[default]
    Uchar,
    /// `float`: components written as they are (no clamping, no loss).
    Float,
}

/// Options for [`write_ply`]; `PlyWriteOptions::default()` writes binary little-endian with
/// `uchar` colours.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlyWriteOptions {
    /// The encoding; default [`PlyFormat::BinaryLittleEndian`].
    pub format: PlyFormat,
    /// The type of the `red green blue alpha` properties; default [`PlyColorType::Uchar`].
    pub color_type: PlyColorType,
}

/// What one vertex record holds.
struct VertexFields<'m> {
    mesh: &'m PolyMesh,
    normals: bool,
    uvs: bool,
    colors: bool,
    alphas: bool,
    uchar: bool,
}

fn quantise(c: f32) -> u8 {
    // NaN clamps to NaN, which `as` turns into 0.
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Writes `mesh` as a PLY file to `out`.
///
/// Vertices get `x y z` as `float`, plus `nx ny nz`, `u v`, `red green blue` and `alpha` when
/// the mesh has them (colours and alphas as `uchar` or `float`, see [`PlyColorType`]). Faces
/// are written as `property list uchar int vertex_indices` (`uint` counts if a face has more
/// than 255 corners, `uint` indices beyond `i32::MAX` vertices); the face element is left out
/// when the mesh has no faces. A mesh whose uvs or normals are indexed per corner is first
/// unified with [`unify_corner_attributes`], so vertices along seams are split and the file
/// may hold more vertices than `mesh`. Weights, lines, points, object/group/smoothing/material
/// ranges and material libraries have no place in PLY and are dropped.
///
/// The output is buffered internally; pass `&mut file` or `&mut vec` to keep ownership.
///
/// # Errors
/// [`PlyWriteError::InvalidMesh`] if `mesh` fails [`PolyMesh::validate`] (nothing is
/// written), [`PlyWriteError::Io`] if writing fails.
pub fn write_ply<W: Write>(
    mesh: &PolyMesh,
    out: W,
    options: &PlyWriteOptions,
) -> Result<(), PlyWriteError> {
    mesh.validate()?;
    let mesh: Cow<'_, PolyMesh> = if corner_attributes_are_unified(mesh) {
        Cow::Borrowed(mesh)
    } else {
        Cow::Owned(unify_corner_attributes(mesh))
    };
    let m = mesh.as_ref();
    let np = m.positions.len();
    let fields = VertexFields {
        mesh: m,
        normals: m.normals.len() == np && np > 0,
        uvs: m.uvs.len() == np && np > 0,
        colors: m.colors.len() == np && np > 0,
        alphas: m.alphas.len() == np && np > 0,
        uchar: options.color_type == PlyColorType::Uchar,
    };
    let wide_counts = m.face_starts.windows(2).any(|w| w[1] - w[0] > 255);
    let wide_indices = np > i32::MAX as usize;

    let mut w = BufWriter::with_capacity(1 << 16, out);
    let format = match options.format {
        PlyFormat::Ascii => "ascii",
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
        PlyFormat::BinaryBigEndian => "binary_big_endian",
    };
    writeln!(w, "ply\nformat {format} 1.0\ncomment written by luxel")?;
    writeln!(w, "element vertex {np}")?;
    writeln!(w, "property float x\nproperty float y\nproperty float z")?;
    if fields.normals {
        writeln!(w, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if fields.uvs {
        writeln!(w, "property float u\nproperty float v")?;
    }
    let color = if fields.uchar { "uchar" } else { "float" };
    if fields.colors {
        writeln!(
            w,
            "property {color} red\nproperty {color} green\nproperty {color} blue"
        )?;
    }
    if fields.alphas {
        writeln!(w, "property {color} alpha")?;
    }
    if m.num_faces() > 0 {
        writeln!(w, "element face {}", m.num_faces())?;
        writeln!(
            w,
            "property list {} {} vertex_indices",
            if wide_counts { "uint" } else { "uchar" },
            if wide_indices { "uint" } else { "int" }
        )?;
    }
    writeln!(w, "end_header")?;
    match options.format {
        PlyFormat::Ascii => write_ascii_body(&mut w, &fields)?,
        PlyFormat::BinaryLittleEndian => {
            write_binary_body::<false, _>(&mut w, &fields, wide_counts)?;
        }
        PlyFormat::BinaryBigEndian => write_binary_body::<true, _>(&mut w, &fields, wide_counts)?,
    }
    w.flush()?;
    Ok(())
}

fn write_ascii_body<W: Write>(w: &mut W, f: &VertexFields<'_>) -> std::io::Result<()> {
    let m = f.mesh;
    for v in 0..m.positions.len() {
        // `{}` on f32 prints the shortest decimal that parses back to the same bits.
        let p = m.positions[v];
        write!(w, "{} {} {}", p.x, p.y, p.z)?;
        if f.normals {
            let n = m.normals[v];
            write!(w, " {} {} {}", n.x, n.y, n.z)?;
        }
        if f.uvs {
            let t = m.uvs[v];
            write!(w, " {} {}", t.x, t.y)?;
        }
        if f.colors {
            let c = m.colors[v];
            if f.uchar {
                write!(w, " {} {} {}", quantise(c.r), quantise(c.g), quantise(c.b))?;
            } else {
                write!(w, " {} {} {}", c.r, c.g, c.b)?;
            }
        }
        if f.alphas {
            let a = m.alphas[v];
            if f.uchar {
                write!(w, " {}", quantise(a))?;
            } else {
                write!(w, " {a}")?;
            }
        }
        writeln!(w)?;
    }
    for face in m.faces() {
        write!(w, "{}", face.len())?;
        for &i in face {
            write!(w, " {i}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn write_binary_body<const BIG: bool, W: Write>(
    w: &mut W,
    f: &VertexFields<'_>,
    wide_counts: bool,
) -> std::io::Result<()> {
    fn put<const BIG: bool>(buf: &mut Vec<u8>, x: f32) {
        buf.extend_from_slice(&if BIG {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        });
    }
    fn put_u32<const BIG: bool>(buf: &mut Vec<u8>, x: u32) {
        buf.extend_from_slice(&if BIG {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        });
    }
    let m = f.mesh;
    let mut buf = Vec::with_capacity(1 << 16);
    for v in 0..m.positions.len() {
        let p = m.positions[v];
        put::<BIG>(&mut buf, p.x);
        put::<BIG>(&mut buf, p.y);
        put::<BIG>(&mut buf, p.z);
        if f.normals {
            let n = m.normals[v];
            put::<BIG>(&mut buf, n.x);
            put::<BIG>(&mut buf, n.y);
            put::<BIG>(&mut buf, n.z);
        }
        if f.uvs {
            let t = m.uvs[v];
            put::<BIG>(&mut buf, t.x);
            put::<BIG>(&mut buf, t.y);
        }
        if f.colors {
            let c = m.colors[v];
            if f.uchar {
                buf.extend_from_slice(&[quantise(c.r), quantise(c.g), quantise(c.b)]);
            } else {
                put::<BIG>(&mut buf, c.r);
                put::<BIG>(&mut buf, c.g);
                put::<BIG>(&mut buf, c.b);
            }
        }
        if f.alphas {
            let a = m.alphas[v];
            if f.uchar {
                buf.push(quantise(a));
            } else {
                put::<BIG>(&mut buf, a);
            }
        }
        if buf.len() >= 1 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    for face in m.faces() {
        // Face sizes fit u32 (the mesh invariant), and a uchar count is used only when all
        // faces have at most 255 corners.
        let n = face.len() as u32;
        if wide_counts {
            put_u32::<BIG>(&mut buf, n);
        } else {
            buf.push(n as u8);
        }
        // Indices are `int` or `uint`: the same bytes for values up to i32::MAX, and `uint`
        // beyond.
        for &i in face {
            put_u32::<BIG>(&mut buf, i);
        }
        if buf.len() >= 1 << 16 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A header followed by a binary body.
    fn file(header: &str, body: &[u8]) -> Vec<u8> {
        let mut v = header.as_bytes().to_vec();
        v.extend_from_slice(body);
        v
    }

    fn err(bytes: &[u8]) -> PlyError {
        read_ply(bytes).expect_err("expected an error")
    }

    fn text(line: u32, col: u32) -> Location {
        Location::Text { line, col }
    }

    const ASCII_SQUARE: &str = "ply
format ascii 1.0
comment a unit square
obj_info made by hand
element vertex 4
property float x
property float y
property float z
property float nx
property float ny
property float nz
property float s
property float t
property uchar red
property uchar green
property uchar blue
property uchar alpha
element face 2
property list uchar int vertex_indices
end_header
0 0 0 0 0 1 0 0 255 0 0 255
1 0 0 0 0 1 1 0 0 255 0 128
1 1 0 0 0 1 1 1 0 0 255 0
0 1 0 0 0 1 0 1 51 51 51 255
3 0 1 2
3 0 2 3
";

    #[test]
    fn ascii_reads_a_hand_written_file() {
        let m = read_ply(ASCII_SQUARE.as_bytes()).unwrap();
        m.validate().unwrap();
        assert_eq!(m.positions[2], Point3::new(1.0, 1.0, 0.0));
        assert_eq!(m.normals, vec![Normal3::new(0.0, 0.0, 1.0); 4]);
        assert_eq!(m.uvs[1], Point2::new(1.0, 0.0));
        assert_eq!(m.uvs[3], Point2::new(0.0, 1.0));
        assert_eq!(m.colors[0], Rgb::new(1.0, 0.0, 0.0));
        assert_eq!(m.colors[3], Rgb::splat(51.0 / 255.0));
        assert_eq!(m.alphas, vec![1.0, 128.0 / 255.0, 0.0, 1.0]);
        assert_eq!(m.face_starts, vec![0, 3, 6]);
        assert_eq!(m.corner_positions, vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(m.corner_normals, m.corner_positions);
        assert_eq!(m.corner_uvs, m.corner_positions);
        assert!(m.weights.is_empty());
    }

    #[test]
    fn crlf_headers_and_bodies_are_read() {
        let crlf = ASCII_SQUARE.replace('\n', "\r\n");
        assert_eq!(
            read_ply(crlf.as_bytes()).unwrap(),
            read_ply(ASCII_SQUARE.as_bytes()).unwrap()
        );
        let header = "ply\r\nformat binary_little_endian 1.0\r\nelement vertex 1\r\n\
                      property float x\r\nproperty float y\r\nproperty float z\r\nend_header\r\n";
        let mut body = Vec::new();
        for v in [1.5f32, -2.0, 0.25] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let m = read_ply(&file(header, &body)).unwrap();
        assert_eq!(m.positions, vec![Point3::new(1.5, -2.0, 0.25)]);
    }

    /// Little-endian body with doubles, `int8`/`uint32` aliases, float colours, the
    /// `vertex_index` alias, and extra properties that must be skipped.
    #[test]
    fn binary_little_endian_reads_aliases_and_skips_extras() {
        let header = "ply
format binary_little_endian 1.0
element vertex 3
property float64 x
property float64 y
property float64 z
property list uint8 int16 junk
property float32 red
property float32 green
property float32 blue
property uint16 confidence
element face 1
property uchar flags
property list int8 uint32 vertex_index
property list uchar float texcoord
end_header
";
        let mut body = Vec::new();
        for (i, p) in [[0.1f64, 0.2, 0.3], [1.0, 0.0, 0.0], [0.0, 1.0, 1e300]]
            .iter()
            .enumerate()
        {
            for c in p {
                body.extend_from_slice(&c.to_le_bytes());
            }
            // junk: i entries of int16
            body.push(i as u8);
            for k in 0..i {
                body.extend_from_slice(&(k as i16).to_le_bytes());
            }
            for c in [0.5f32, 2.0, -1.0] {
                body.extend_from_slice(&c.to_le_bytes());
            }
            body.extend_from_slice(&7u16.to_le_bytes());
        }
        body.push(9); // flags
        body.push(3); // int8 count
        for i in [2u32, 0, 1] {
            body.extend_from_slice(&i.to_le_bytes());
        }
        body.push(2);
        body.extend_from_slice(&0.5f32.to_le_bytes());
        body.extend_from_slice(&0.5f32.to_le_bytes());
        let m = read_ply(&file(header, &body)).unwrap();
        assert_eq!(
            m.positions[0],
            Point3::new(0.1f64 as f32, 0.2f64 as f32, 0.3f64 as f32)
        );
        assert_eq!(m.positions[2], Point3::new(0.0, 1.0, f32::INFINITY));
        assert_eq!(m.colors, vec![Rgb::new(0.5, 2.0, -1.0); 3]);
        assert_eq!(m.corner_positions, vec![2, 0, 1]);
        assert!(m.normals.is_empty() && m.uvs.is_empty() && m.alphas.is_empty());
    }

    #[test]
    fn binary_skips_unknown_elements_with_lists() {
        let header = "ply
format binary_little_endian 1.0
element vertex 3
property float x
property float y
property float z
element edge 2
property int vertex1
property list uchar float weights
property int vertex2
element material 2
property uchar ambient_red
property float power
element face 1
property list uchar int vertex_indices
end_header
";
        let mut body = Vec::new();
        for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                body.extend_from_slice(&c.to_le_bytes());
            }
        }
        for n in [3u8, 0] {
            body.extend_from_slice(&5i32.to_le_bytes());
            body.push(n);
            for _ in 0..n {
                body.extend_from_slice(&1.0f32.to_le_bytes());
            }
            body.extend_from_slice(&6i32.to_le_bytes());
        }
        body.extend_from_slice(&[1, 0, 0, 0, 0, 2, 0, 0, 0, 0]);
        body.push(3);
        for i in [0i32, 1, 2] {
            body.extend_from_slice(&i.to_le_bytes());
        }
        let m = read_ply(&file(header, &body)).unwrap();
        assert_eq!(m.num_vertices(), 3);
        assert_eq!(m.face(0), &[0, 1, 2]);
    }

    #[test]
    fn big_endian_bytes_match_a_hand_computed_sequence() {
        let mut m = PolyMesh::from_polygons(
            vec![
                Point3::new(1.0, 0.5, -2.0),
                Point3::ZERO,
                Point3::new(0.0, 1.0, 0.0),
            ],
            &[[0u32, 1, 2]],
        )
        .unwrap();
        m.colors = vec![Rgb::new(1.0, 0.0, 0.2); 3];
        let options = PlyWriteOptions {
            format: PlyFormat::BinaryBigEndian,
            ..PlyWriteOptions::default()
        };
        let mut bytes = Vec::new();
        write_ply(&m, &mut bytes, &options).unwrap();
        let header = "ply\nformat binary_big_endian 1.0\ncomment written by luxel\n\
                      element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                      property uchar red\nproperty uchar green\nproperty uchar blue\n\
                      element face 1\nproperty list uchar int vertex_indices\nend_header\n";
        #[rustfmt::skip]
        let body: &[u8] = &[
            0x3f, 0x80, 0, 0,  0x3f, 0, 0, 0,  0xc0, 0, 0, 0,  255, 0, 51,
            0, 0, 0, 0,  0, 0, 0, 0,  0, 0, 0, 0,  255, 0, 51,
            0, 0, 0, 0,  0x3f, 0x80, 0, 0,  0, 0, 0, 0,  255, 0, 51,
            3,  0, 0, 0, 0,  0, 0, 0, 1,  0, 0, 0, 2,
        ];
        assert_eq!(bytes, file(header, body));
        let back = read_ply(&bytes).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back.colors, vec![Rgb::new(1.0, 0.0, 51.0 / 255.0); 3]);
    }

    #[test]
    fn big_endian_reads_integer_coordinates_and_short_indices() {
        let header = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty short x\n\
                      property short y\nproperty int z\nelement face 1\n\
                      property list ushort ushort vertex_indices\nend_header\n";
        #[rustfmt::skip]
        let body: &[u8] = &[
            0xff, 0xfe,  0, 1,  0, 0, 1, 0,
            0, 0,  0, 0,  0xff, 0xff, 0xff, 0xff,
            0x7f, 0xff,  0, 0,  0, 0, 0, 0,
            0, 3,  0, 2,  0, 1,  0, 0,
        ];
        let m = read_ply(&file(header, body)).unwrap();
        assert_eq!(m.positions[0], Point3::new(-2.0, 1.0, 256.0));
        assert_eq!(m.positions[1], Point3::new(0.0, 0.0, -1.0));
        assert_eq!(m.positions[2], Point3::new(32767.0, 0.0, 0.0));
        assert_eq!(m.face(0), &[2, 1, 0]);
    }

    #[test]
    fn uchar_and_float_colours() {
        let header = |ty: &str| {
            format!(
                "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
                 property float z\nproperty {ty} diffuse_red\nproperty {ty} diffuse_green\n\
                 property {ty} diffuse_blue\nproperty {ty} alpha\nend_header\n"
            )
        };
        let m = read_ply(format!("{}0 0 0 255 51 0 102\n", header("uchar")).as_bytes()).unwrap();
        assert_eq!(m.colors, vec![Rgb::new(1.0, 0.2, 0.0)]);
        assert_eq!(m.alphas, vec![0.4]);
        let m = read_ply(format!("{}0 0 0 0.5 2 -1 0.25\n", header("double")).as_bytes()).unwrap();
        assert_eq!(m.colors, vec![Rgb::new(0.5, 2.0, -1.0)]);
        assert_eq!(m.alphas, vec![0.25]);
        let m = read_ply(format!("{}0 0 0 65535 0 0 0\n", header("ushort")).as_bytes()).unwrap();
        assert_eq!(m.colors, vec![Rgb::new(1.0, 0.0, 0.0)]);
    }

    #[test]
    fn ascii_aliases_and_signed_index_types() {
        let src = "ply\nformat ascii 1.0\nelement vertex 4\nproperty int8 x\nproperty uint32 y\n\
                   property float32 z\nproperty float texture_u\nproperty float texture_v\n\
                   element face 1\nproperty list int16 int8 vertex_index\nend_header\n\
                   -1 4000000000 0.5 0.25 0.75\n0 0 0 0 0\n1 1 1 1 1\n2 2 2 2 2\n4 3 2 1 0\n";
        let m = read_ply(src.as_bytes()).unwrap();
        assert_eq!(m.positions[0], Point3::new(-1.0, 4e9, 0.5));
        assert_eq!(m.uvs[0], Point2::new(0.25, 0.75));
        assert_eq!(m.face(0), &[3, 2, 1, 0]);
    }

    #[test]
    fn tristrips_become_triangles() {
        let src = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                   property float z\nelement tristrips 1\nproperty list int int vertex_indices\n\
                   end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n9 0 1 2 3 -1 3 2 1 1\n";
        let m = read_ply(src.as_bytes()).unwrap();
        // Strip 0 1 2 3 gives (0 1 2) and (2 1 3); strip 3 2 1 1 gives (3 2 1) and a dropped
        // degenerate triangle.
        assert_eq!(
            m.faces().collect::<Vec<_>>(),
            vec![&[0, 1, 2], &[2, 1, 3], &[3, 2, 1]]
        );
    }

    #[test]
    fn point_clouds_and_elements_without_properties() {
        let src = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n\
                   property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
                   element nothing 18446744073709551615\nend_header\n1 2 3 0 0 1\n4 5 6 0 1 0";
        let m = read_ply(src.as_bytes()).unwrap();
        assert_eq!(
            m.positions,
            vec![Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(m.normals[1], Normal3::new(0.0, 1.0, 0.0));
        assert_eq!(m.num_faces(), 0);
        assert!(m.corner_normals.is_empty());
    }

    // --- errors -------------------------------------------------------------------------------

    const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";

    #[test]
    fn empty_and_non_ply_files() {
        assert_eq!(
            err(b""),
            PlyError::Empty {
                location: text(1, 1)
            }
        );
        let e = err(b"solid cube\nfacet normal 0 0 1\n");
        assert_eq!(
            e,
            PlyError::NotPly {
                location: text(1, 1),
                found: "'solid cube'".into()
            }
        );
        assert_eq!(
            e.to_string(),
            "1:1: expected 'ply' on the first line, found 'solid cube'"
        );
        let e = err(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR");
        assert!(matches!(e, PlyError::NotPly { ref found, .. } if found == "'\u{fffd}PNG'"));
        assert!(
            matches!(err(b"\n"), PlyError::NotPly { ref found, .. } if found == "an empty line")
        );
    }

    #[test]
    fn header_errors_name_line_and_column() {
        let e = err(b"ply\nformat binary_middle_endian 1.0\n");
        assert_eq!(
            e,
            PlyError::UnknownFormat {
                location: text(2, 8),
                found: "'binary_middle_endian'".into()
            }
        );
        let e = err(b"ply\nformat ascii 2.0\n");
        assert!(matches!(e, PlyError::Header { location, .. } if location == text(2, 14)));
        assert_eq!(
            e.to_string(),
            "2:14: expected version '1.0' after the format, found '2.0'"
        );
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flaot x\n");
        assert_eq!(e.location(), text(4, 10));
        assert_eq!(
            e.to_string(),
            format!("4:10: expected a property type ({TYPE_NAMES}), found 'flaot'")
        );
        let e = err(b"ply\nformat ascii 1.0\nelement vertex lots\n");
        assert_eq!(
            e.to_string(),
            "3:16: expected an element count (a whole number), found 'lots'"
        );
        let e = err(b"ply\nformat ascii 1.0\nelement vertex\n");
        assert!(matches!(e, PlyError::Header { location, .. } if location == text(3, 15)));
        let e = err(b"ply\nformat ascii 1.0\nproperty float x\n");
        assert!(matches!(e, PlyError::Header { location, .. } if location == text(3, 1)));
        let e = err(b"ply\nformat ascii 1.0\nelemnt vertex 1\n");
        assert!(e.to_string().starts_with("3:1: expected a header keyword"));
        let e =
            err(b"ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n");
        assert!(matches!(e, PlyError::Header { location, .. } if location == text(4, 15)));
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x y\n");
        assert!(matches!(e, PlyError::Header { location, .. } if location == text(4, 18)));
    }

    #[test]
    fn header_must_declare_what_the_reader_needs() {
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
        assert_eq!(
            e,
            PlyError::UnterminatedHeader {
                location: text(5, 1)
            }
        );
        let e = err(b"ply\nelement vertex 0\nend_header\n");
        assert!(matches!(e, PlyError::Header { location, ref message }
            if location == text(3, 1) && message.contains("'format'")));
        let e = err(b"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n");
        assert!(e.to_string().contains("'element vertex'"));
        let e = err(b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float z\nend_header\n");
        assert_eq!(
            e.to_string(),
            "3:1: expected a scalar property 'y' in element 'vertex' (a vertex needs x, y and \
             z), found none"
        );
        let src = format!("ply\nformat ascii 1.0\nelement vertex 0\n{XYZ}element face 0\nproperty int vertex_indices\nend_header\n");
        assert!(
            matches!(err(src.as_bytes()), PlyError::Header { location, .. } if location == text(8, 1))
        );
        let src = format!("ply\nformat ascii 1.0\nelement vertex 0\n{XYZ}element face 0\nproperty list uchar int corners\nend_header\n");
        assert!(
            matches!(err(src.as_bytes()), PlyError::Header { location, .. } if location == text(7, 1))
        );
        let src = format!(
            "ply\nformat ascii 1.0\nelement vertex 0\n{XYZ}element vertex 0\n{XYZ}end_header\n"
        );
        assert!(
            matches!(err(src.as_bytes()), PlyError::Header { location, .. } if location == text(7, 1))
        );
        let src = format!("ply\nformat ascii 1.0\nelement vertex 4294967296\n{XYZ}end_header\n");
        assert!(
            matches!(err(src.as_bytes()), PlyError::TooLarge { location, .. } if location == text(3, 1))
        );
    }

    #[test]
    fn ascii_body_errors_name_line_and_column() {
        let head = format!("ply\nformat ascii 1.0\nelement vertex 3\n{XYZ}property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
        // The body starts on line 13.
        let e = err(format!("{head}0 0 0 1 1 1\n1 0 abc 1 1 1\n").as_bytes());
        assert_eq!(
            e,
            PlyError::BadNumber {
                location: text(14, 5),
                expected: "a float (a number)".into(),
                found: "'abc'".into()
            }
        );
        let e = err(format!("{head}0 0 0 1.5 1 1\n").as_bytes());
        assert_eq!(
            e.to_string(),
            "13:7: expected a uchar (a whole number from 0 to 255), found '1.5'"
        );
        let e = err(format!("{head}0 0 0 256 1 1\n").as_bytes());
        assert_eq!(e.location(), text(13, 7));
        let body = "0 0 0 1 1 1\n1 0 0 1 1 1\n0 1 0 1 1 1\n";
        let e = err(format!("{head}{body}3 0 1 7\n").as_bytes());
        assert_eq!(
            e,
            PlyError::IndexOutOfRange {
                location: text(16, 7),
                element: "face".into(),
                face: 0,
                index: 7,
                vertex_count: 3
            }
        );
        assert_eq!(
            e.to_string(),
            "16:7: face 0 references vertex 7, but the file has 3 vertices (indices start at 0)"
        );
        let e = err(format!("{head}{body}3 0 -1 2\n").as_bytes());
        assert!(
            matches!(e, PlyError::IndexOutOfRange { index: -1, location, .. } if location == text(16, 5))
        );
        let e = err(format!("{head}{body}  2 0 1\n").as_bytes());
        assert_eq!(
            e,
            PlyError::FaceTooSmall {
                location: text(16, 3),
                element: "face".into(),
                face: 0,
                count: 2
            }
        );
        let e = err(format!("{head}{body}3 0 1").as_bytes());
        assert_eq!(
            e,
            PlyError::Truncated {
                location: text(16, 6),
                element: "face".into(),
                index: 0,
                count: 1
            }
        );
        let e = err(format!("{head}0 0 0 1 1 1\n\n").as_bytes());
        assert_eq!(
            e.to_string(),
            "15:1: file ends at element 'vertex' 1 (counting from 0), but the header \
             promises 3"
        );
    }

    #[test]
    fn absurd_counts_fail_without_allocating() {
        let src = format!("ply\nformat ascii 1.0\nelement vertex 1\n{XYZ}element face 18446744073709551615\nproperty list uint uint vertex_indices\nend_header\n0 0 0\n4294967295 0 0 0\n");
        assert!(matches!(
            err(src.as_bytes()),
            PlyError::Truncated { index: 0, .. }
        ));
        let header = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\n{XYZ}end_header\n"
        );
        let bytes = file(&header, &[0; 30]);
        assert_eq!(
            err(&bytes),
            PlyError::Truncated {
                location: Location::Byte(bytes.len() as u64),
                element: "vertex".into(),
                index: 2,
                count: 4_294_967_295
            }
        );
        assert_eq!(
            err(&bytes).to_string(),
            format!(
                "byte {}: file ends at element 'vertex' 2 (counting from 0), but the header \
                 promises 4294967295",
                bytes.len()
            )
        );
        let header = format!("ply\nformat binary_little_endian 1.0\nelement vertex 0\n{XYZ}element face 1\nproperty list uint int vertex_indices\nend_header\n");
        let bytes = file(&header, &[0xff, 0xff, 0xff, 0xff, 0, 0]);
        assert!(matches!(err(&bytes), PlyError::Truncated { index: 0, .. }));
        let header = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n\
                      property float y\nproperty float z\nelement blob 18446744073709551615\n\
                      property list uint double data\nproperty double w\nend_header\n";
        let bytes = file(header, &[0xff, 0xff, 0xff, 0xff, 0, 0]);
        assert!(matches!(err(&bytes), PlyError::Truncated { index: 0, .. }));
    }

    #[test]
    fn binary_body_errors_give_byte_offsets() {
        let header = format!("ply\nformat binary_little_endian 1.0\nelement vertex 3\n{XYZ}element face 2\nproperty list char int vertex_indices\nend_header\n");
        let start = header.len();
        let mut body = vec![0u8; 36];
        body.push(3);
        for i in [0i32, 1, 3] {
            body.extend_from_slice(&i.to_le_bytes());
        }
        let e = err(&file(&header, &body));
        assert_eq!(
            e,
            PlyError::IndexOutOfRange {
                location: Location::Byte((start + 36 + 1 + 8) as u64),
                element: "face".into(),
                face: 0,
                index: 3,
                vertex_count: 3
            }
        );
        body.truncate(36);
        body.push(0xff);
        let e = err(&file(&header, &body));
        assert_eq!(
            e,
            PlyError::BadNumber {
                location: Location::Byte((start + 36) as u64),
                expected: "a list length of 0 or more".into(),
                found: "'-1'".into()
            }
        );
        assert!(e.to_string().starts_with(&format!("byte {}: ", start + 36)));
        body.truncate(36);
        body.push(3);
        body.extend_from_slice(&[0; 12]);
        body.push(1);
        let e = err(&file(&header, &body));
        assert!(
            matches!(e, PlyError::FaceTooSmall { face: 1, count: 1, location, .. }
            if location == Location::Byte((start + 36 + 13) as u64))
        );
    }

    /// Every prefix of a valid file is an error, never a panic; prefixes that end in the body
    /// report the end of the input; the whole file (and the file with trailing bytes) reads.
    #[test]
    fn every_truncation_errors() {
        let mut m = read_ply(ASCII_SQUARE.as_bytes()).unwrap();
        m.push_face(&[3, 2, 1, 0]);
        m.corner_uvs.clone_from(&m.corner_positions);
        m.corner_normals.clone_from(&m.corner_positions);
        for format in [
            PlyFormat::Ascii,
            PlyFormat::BinaryLittleEndian,
            PlyFormat::BinaryBigEndian,
        ] {
            let mut bytes = Vec::new();
            let options = PlyWriteOptions {
                format,
                ..PlyWriteOptions::default()
            };
            write_ply(&m, &mut bytes, &options).unwrap();
            let body_start = parse_header(&bytes).unwrap().body_start;
            // An ASCII cut inside or after the last number still reads (as a shorter number).
            let last_number = bytes[..bytes.len() - 1]
                .iter()
                .rposition(|&b| b == b' ')
                .unwrap_or(0);
            for len in 0..bytes.len() {
                let cut = &bytes[..len];
                if format == PlyFormat::Ascii && len > last_number + 1 {
                    assert!(read_ply(cut).is_ok(), "{len}");
                    continue;
                }
                let e = read_ply(cut).expect_err("a truncated file must not read");
                // Without its final line break the header is still complete.
                if len + 1 < body_start {
                    assert!(!matches!(e, PlyError::Truncated { .. }), "{len}: {e}");
                } else if format == PlyFormat::Ascii {
                    assert!(matches!(e, PlyError::Truncated { .. }), "{len}: {e}");
                    assert_eq!(e.location(), Location::of_offset(cut, len), "{len}: {e}");
                } else {
                    let PlyError::Truncated {
                        location, count, ..
                    } = e
                    else {
                        panic!("{len}: {e}");
                    };
                    assert_eq!(location, Location::Byte(len as u64));
                    assert!(count == 4 || count == 3);
                }
            }
            assert_eq!(read_ply(&bytes).unwrap(), m);
            bytes.extend_from_slice(b"\n\0trailing");
            assert_eq!(read_ply(&bytes).unwrap(), m);
        }
    }

    #[test]
    fn write_rejects_invalid_meshes() {
        let mut m = PolyMesh::new();
        m.push_face(&[0, 1, 2]);
        let e = write_ply(&m, Vec::new(), &PlyWriteOptions::default()).unwrap_err();
        assert!(matches!(e, PlyWriteError::InvalidMesh(_)));
    }
}
