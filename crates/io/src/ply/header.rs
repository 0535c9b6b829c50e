//! The PLY header: element and property declarations, and which of them luxel reads.

use super::{found, quoted, PlyError};
use crate::error::Location;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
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
    pub(super) fn parse(word: &[u8]) -> Option<Self> {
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

    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub(super) fn name(self) -> &'static str {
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
    pub(super) fn int_range(self) -> Option<(i64, i64)> {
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
    pub(super) fn expected(self) -> String {
        match self.int_range() {
            Some((lo, hi)) => format!("a {} (a whole number from {lo} to {hi})", self.name()),
            None => format!("a {} (a number)", self.name()),
        }
    }

    /// What integer colour components are divided by: the type's maximum (1 for floats).
    pub(super) fn color_divisor(self) -> f32 {
        match self.int_range() {
            Some((_, hi)) => hi as f32,
            None => 1.0,
        }
    }
}

pub(super) const TYPE_NAMES: &str =
    "char, uchar, short, ushort, int, uint, float, double, or one of \
                          int8, uint8, int16, uint16, int32, uint32, float32, float64";
pub(super) const INT_TYPE_NAMES: &str =
    "char, uchar, short, ushort, int, uint, or one of int8, uint8, \
                              int16, uint16, int32, uint32";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
pub(super) struct Property {
    pub(super) name: Vec<u8>,
    pub(super) kind: PropKind,
    pub(super) line: u32,
}

/// Component slots of a vertex record.
pub(super) const X: usize = 0;
pub(super) const NX: usize = 3;
pub(super) const U: usize = 6;
pub(super) const RED: usize = 8;
pub(super) const ALPHA: usize = 11;
pub(super) const SLOTS: usize = 12;

/// Which vertex properties feed which slot.
#[derive(Clone, Debug, Default)]
pub(super) struct VertexLayout {
    /// Per property: the slot it fills and the divisor applied to it.
    pub(super) slots: Vec<Option<(usize, f32)>>,
    pub(super) normals: bool,
    pub(super) uvs: bool,
    pub(super) colors: bool,
    pub(super) alpha: bool,
}

#[derive(Clone, Debug)]
pub(super) enum Role {
    Vertex(VertexLayout),
    /// Faces; the index of the `vertex_indices` property.
    Faces(usize),
    /// Triangle strips; the index of the `vertex_indices` property.
    Strips(usize),
    Other,
}

#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) props: Vec<Property>,
    pub(super) line: u32,
    pub(super) role: Role,
}

impl Element {
    /// The record size when every property is a scalar.
    pub(super) fn fixed_size(&self) -> Option<usize> {
        self.props.iter().try_fold(0usize, |acc, p| match p.kind {
            PropKind::Scalar(t) => acc.checked_add(t.size()),
            PropKind::List { .. } => None,
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

#[derive(Debug)]
pub(super) struct Header {
    pub(super) format: Format,
    pub(super) elements: Vec<Element>,
    /// Offset of the first body byte.
    pub(super) body_start: usize,
    /// Line number of the first body line.
    pub(super) body_line: u32,
    pub(super) vertex_count: u64,
}

pub(super) fn at(line: u32, col: u32) -> Location {
    Location::Text { line, col }
}

pub(super) fn header_error(line: u32, col: u32, message: String) -> PlyError {
    PlyError::Header {
        location: at(line, col),
        message,
    }
}

/// Splits a header line into words with their 1-based columns.
pub(super) fn words(line: &[u8]) -> Vec<(u32, &[u8])> {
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
pub(super) fn end_col(line: &[u8]) -> u32 {
    u32::try_from(line.len() + 1).unwrap_or(u32::MAX)
}

pub(super) fn parse_type(
    line_no: u32,
    line: &[u8],
    w: Option<&(u32, &[u8])>,
) -> Result<Scalar, PlyError> {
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
pub(super) fn expect_end(
    line_no: u32,
    w: Option<&(u32, &[u8])>,
    after: &str,
) -> Result<(), PlyError> {
    match w {
        Some(&(col, word)) => Err(header_error(
            line_no,
            col,
            format!("expected end of line after {after}, found {}", quoted(word)),
        )),
        None => Ok(()),
    }
}

pub(super) fn parse_header(bytes: &[u8]) -> Result<Header, PlyError> {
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
        // A UTF-8 byte-order mark before `ply` is skipped.
        let line = if line_no == 1 {
            crate::text::strip_bom(line)
        } else {
            line
        };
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
pub(super) fn index_property(el: &Element, names: &[&[u8]]) -> Result<usize, PlyError> {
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
pub(super) fn vertex_layout(el: &Element) -> Result<VertexLayout, PlyError> {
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
