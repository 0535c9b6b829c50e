//! The PLY body readers: ASCII tokens and binary records behind one [`Source`] interface, and
//! the element readers on top of it.

use luxel_geometry::{Attribute, PolyMesh, PolyMeshParts};
use luxel_math::{Normal3, Point2, Point3, Rgb};

use super::header::{
    at, parse_header, Element, Format, Header, PropKind, Property, Role, Scalar, VertexLayout,
    ALPHA, NX, RED, SLOTS, U, X,
};
use super::{quoted, PlyError};
use crate::error::Location;

/// Why reading a value failed: the input ended (the caller knows which element it was in), or
/// a complete error.
pub(super) enum Fail {
    Eof,
    Error(PlyError),
}

impl From<PlyError> for Fail {
    fn from(e: PlyError) -> Self {
        Fail::Error(e)
    }
}

/// A PLY body encoding.
pub(super) trait Source {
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
pub(super) fn first<const N: usize>(b: &[u8]) -> [u8; N] {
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
pub(super) fn decode_f32<const BIG: bool>(ty: Scalar, b: &[u8]) -> f32 {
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
pub(super) fn decode_int<const BIG: bool>(ty: Scalar, b: &[u8]) -> i64 {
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
pub(super) struct Binary<'a, const BIG: bool> {
    pub(super) bytes: &'a [u8],
    pub(super) pos: usize,
    pub(super) last: usize,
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
        // (offset in record, type, slot, divisor, property) of every property that is kept.
        let mut fields = Vec::new();
        let mut offset = 0;
        for (p, slot) in el.props.iter().zip(&layout.slots) {
            let PropKind::Scalar(ty) = p.kind else {
                return None;
            };
            if let Some((slot, divisor)) = *slot {
                fields.push((offset, ty, slot, divisor, p));
            }
            offset += ty.size();
        }
        let block = match self.block(el.count, size) {
            Ok(b) => b,
            Err(index) => return Some(Err(truncated(self, el, index))),
        };
        let block_start = self.pos - block.len();
        out.reserve_vertices(block.len() / size);
        let mut vals = [0.0f32; SLOTS];
        for (i, rec) in block.chunks_exact(size).enumerate() {
            let mut finite = true;
            for &(off, ty, slot, divisor, _) in &fields {
                let v = decode_f32::<BIG>(ty, rec.get(off..).unwrap_or_default()) / divisor;
                finite &= v.is_finite();
                vals[slot] = v;
            }
            if !finite {
                // Find the value again, on the error path only.
                for &(off, ty, _, _, p) in &fields {
                    let v = decode_f32::<BIG>(ty, rec.get(off..).unwrap_or_default());
                    if !v.is_finite() {
                        let location = Location::Byte((block_start + i * size + off) as u64);
                        return Some(Err(non_finite(location, i as u64, p, v)));
                    }
                }
            }
            out.push_vertex(&vals, layout);
        }
        Some(Ok(()))
    }
}

/// An ASCII body, read as whitespace-separated tokens.
pub(super) struct Ascii<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) pos: usize,
    pub(super) line: u32,
    pub(super) line_start: usize,
    pub(super) tok_line: u32,
    pub(super) tok_col: u32,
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

pub(super) fn parse_int(tok: &[u8], ty: Scalar) -> Option<i64> {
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

/// The mesh being read.
#[derive(Debug, Default)]
pub(super) struct Builder {
    pub(super) positions: Vec<Point3>,
    pub(super) normals: Vec<Normal3>,
    pub(super) uvs: Vec<Point2>,
    pub(super) colors: Vec<Rgb>,
    pub(super) alphas: Vec<f32>,
    pub(super) face_starts: Vec<u32>,
    pub(super) corners: Vec<u32>,
    pub(super) vertex_count: u64,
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

pub(super) fn truncated<S: Source + ?Sized>(src: &S, el: &Element, index: u64) -> PlyError {
    PlyError::Truncated {
        location: src.end_location(),
        element: el.name.clone(),
        index,
        count: el.count,
    }
}

pub(super) fn negative_length(location: Location, n: i64) -> PlyError {
    PlyError::BadNumber {
        location,
        expected: "a list length of 0 or more".to_owned(),
        found: format!("'{n}'"),
    }
}

/// Reads a list length, rejecting negative ones.
pub(super) fn list_len<S: Source>(src: &mut S, ty: Scalar) -> Result<u64, Fail> {
    let n = src.integer(ty)?;
    u64::try_from(n).map_err(|_| Fail::Error(negative_length(src.last_location(), n)))
}

/// Skips property `p` of one record.
pub(super) fn skip_property<S: Source>(src: &mut S, p: &Property) -> Result<(), Fail> {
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
pub(super) fn each_record<S: Source>(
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

pub(super) fn read_vertices<S: Source>(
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
    each_record(src, el, |src, vertex| {
        for (p, slot) in el.props.iter().zip(&layout.slots) {
            match (p.kind, slot) {
                (PropKind::Scalar(ty), Some((slot, divisor))) => {
                    let v = src.value(ty)?;
                    if !v.is_finite() {
                        return Err(Fail::Error(non_finite(src.last_location(), vertex, p, v)));
                    }
                    vals[*slot] = v / divisor;
                }
                _ => skip_property(src, p)?,
            }
        }
        out.push_vertex(&vals, layout);
        Ok(())
    })
}

/// The error for a vertex value that is NaN or infinite (or a `double` beyond `float`).
fn non_finite(location: Location, vertex: u64, p: &Property, v: f32) -> PlyError {
    PlyError::NonFinite {
        location,
        vertex,
        property: String::from_utf8_lossy(&p.name).into_owned(),
        value: v.to_string(),
    }
}

/// Runs `list(src, record, n, item_type, place_of_length)` on the index list of every record
/// of `el` (its property `index_prop`), skipping the record's other properties: the one
/// property loop of faces and triangle strips.
fn each_index_list<S: Source>(
    src: &mut S,
    el: &Element,
    index_prop: usize,
    mut list: impl FnMut(&mut S, u64, u64, Scalar, Location) -> Result<(), Fail>,
) -> Result<(), PlyError> {
    each_record(src, el, |src, record| {
        for (k, p) in el.props.iter().enumerate() {
            match p.kind {
                PropKind::List { count, item } if k == index_prop => {
                    let n = list_len(src, count)?;
                    let at_len = src.last_location();
                    list(src, record, n, item, at_len)?;
                }
                _ => skip_property(src, p)?,
            }
        }
        Ok(())
    })
}

pub(super) fn read_faces<S: Source>(
    src: &mut S,
    el: &Element,
    index_prop: usize,
    out: &mut Builder,
) -> Result<(), PlyError> {
    if let Some(result) = src.index_lists(el, out) {
        return result;
    }
    each_index_list(src, el, index_prop, |src, face, n, item, at_len| {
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
        Ok(())
    })
}

pub(super) fn read_strips<S: Source>(
    src: &mut S,
    el: &Element,
    index_prop: usize,
    out: &mut Builder,
) -> Result<(), PlyError> {
    each_index_list(src, el, index_prop, |src, strip, n, item, _| {
        // The last two vertices of the current strip, and whether the next triangle is odd.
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
        Ok(())
    })
}

pub(super) fn skip_element<S: Source>(src: &mut S, el: &Element) -> Result<(), PlyError> {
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

pub(super) fn read_body<S: Source>(src: &mut S, header: &Header) -> Result<PolyMesh, PlyError> {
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
    let parts = PolyMeshParts {
        positions: out.positions,
        face_starts: out.face_starts,
        corner_positions: out.corners,
        normals: if layout.normals {
            Attribute::PerVertex(out.normals)
        } else {
            Attribute::None
        },
        uvs: if layout.uvs {
            Attribute::PerVertex(out.uvs)
        } else {
            Attribute::None
        },
        colors: layout.colors.then_some(out.colors),
        alphas: layout.alpha.then_some(out.alphas),
        ..PolyMeshParts::default()
    };
    // Indices, counts and values were checked while reading; the mesh check cannot fail but
    // would name the problem if it did.
    PolyMesh::from_parts(parts).map_err(|e| PlyError::TooLarge {
        location: src.end_location(),
        message: e.to_string(),
    })
}

/// Reads a PLY file (ASCII, binary little-endian or binary big-endian, version 1.0) from its
/// bytes. See the [module documentation](crate::ply) for what is read and what is skipped.
///
/// Normals and uvs come back per vertex; colours are in `[0, 1]` for integer colour types.
///
/// # Errors
/// A [`PlyError`] naming the place and what was expected there: a missing or malformed header,
/// a body shorter than the header promises, a value that does not fit its type, a NaN or
/// infinite vertex value, a face with fewer than 3 indices, or an index that is negative or
/// not below the vertex count.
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

pub(super) fn binary<'a, const BIG: bool>(bytes: &'a [u8], body: &[u8]) -> Binary<'a, BIG> {
    let start = bytes.len() - body.len();
    Binary {
        bytes,
        pos: start,
        last: start,
    }
}
