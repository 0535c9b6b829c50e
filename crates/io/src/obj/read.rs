//! The OBJ reader: a byte-level parser that splits large files into line-aligned chunks and
//! parses them in parallel, then stitches the chunks together in file order.
//!
//! Parallel parsing changes nothing in the result: relative (negative) indices and face
//! ranges are resolved against the counts of all earlier chunks during the merge, so the mesh
//! is the same bits whatever the number of threads.

use super::{ObjError, ObjWarning};
use crate::error::Location;
use crate::text::{
    is_ws, parse_f32, parse_i64, scan_f32, split_token, strip_bom, token_end, trim_ws,
};
use luxel_geometry::{
    Attribute, EdgeSharpness, FaceRange, MeshError, PolyMesh, PolyMeshParts, VertexSharpness,
    NO_INDEX,
};
use luxel_math::{Normal3, Point2, Point3, Rgb};
use rayon::prelude::*;

/// Options for [`read_obj_with`].
#[derive(Clone, Debug)]
pub struct ObjReadOptions {
    /// Parse chunks of large files on several threads (rayon's pool). Default `true`. The
    /// result is identical either way.
    pub parallel: bool,
    /// Size of one parallel chunk in bytes. Default 1 MiB; values below 4 KiB are raised to 4 KiB.
    pub chunk_size: usize,
}

impl Default for ObjReadOptions {
    fn default() -> Self {
        Self {
            parallel: true,
            chunk_size: 1 << 20,
        }
    }
}

/// What [`read_obj`] returns: the mesh and the warnings about what it skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjData {
    /// The mesh, with every index checked.
    pub mesh: PolyMesh,
    /// Statements that were skipped, with their places (at most [`MAX_WARNINGS`] are kept).
    pub warnings: Vec<ObjWarning>,
    /// How many warnings there were in all, including those not kept.
    pub warning_count: usize,
}

/// The most warnings [`read_obj`] keeps; the rest are only counted.
pub const MAX_WARNINGS: usize = 100;

/// Reads an OBJ file from memory with the default options. See [`read_obj_with`].
///
/// # Errors
/// See [`read_obj_with`].
pub fn read_obj(bytes: &[u8]) -> Result<ObjData, ObjError> {
    read_obj_with(bytes, &ObjReadOptions::default())
}

/// Reads an OBJ file from memory.
///
/// Supported: `v x y z [w]` and `v x y z r g b [a]`, `vt u [v [w]]` (w is dropped), `vn`,
/// `f` with corners `v`, `v/vt`, `v//vn`, `v/vt/vn` and negative (relative) indices, polygons
/// of any size, `l`, `p`, `o`, `g`, `s`, `usemtl`, `mtllib`, `#` comments, blank lines, CRLF,
/// tabs, a comment right after a value (`v 1 2 3#c`), a UTF-8 byte-order mark before the
/// first statement (places are then counted from the byte after it), and a trailing backslash
/// that continues a statement on the next line. Subdivision tags as OpenSubdiv's shape files
/// write them: `t crease 2/1 a b s` (the edge between 0-based vertices `a` and `b` has
/// sharpness `s`; several pairs may follow, with one sharpness for all or one each) and
/// `t corner 1/1 v s` (likewise); other tags are skipped with a warning. Any other statement
/// is skipped with a warning.
///
/// # Errors
/// An empty file, a binary file, a malformed number, a face with fewer than 3 corners, an
/// index of 0 or out of range, or a file without any geometry; each with its line and column.
pub fn read_obj_with(bytes: &[u8], options: &ObjReadOptions) -> Result<ObjData, ObjError> {
    // A UTF-8 byte-order mark would turn the first statement into an unknown one (and shift
    // every index after it); places are counted from the byte after it.
    let bytes = strip_bom(bytes);
    if trim_ws(bytes).is_empty() && !bytes.contains(&b'\n') {
        return Err(ObjError::Empty);
    }
    if let Some(pos) = memchr::memchr(0, &bytes[..bytes.len().min(1 << 16)]) {
        return Err(ObjError::NotText {
            at: Location::of_offset(bytes, pos),
        });
    }
    let chunk_size = options.chunk_size.max(4096);
    let ranges = split_chunks(bytes, chunk_size);
    let chunks: Vec<Result<Chunk, ObjError>> = if options.parallel && ranges.len() > 1 {
        ranges
            .par_iter()
            .enumerate()
            .map(|(i, r)| parse_chunk(bytes, r.clone(), i == 0))
            .collect()
    } else {
        ranges
            .iter()
            .enumerate()
            .map(|(i, r)| parse_chunk(bytes, r.clone(), i == 0))
            .collect()
    };
    let mut parsed = Vec::with_capacity(chunks.len());
    for c in chunks {
        parsed.push(c?);
    }
    let (parts, warnings, warning_count) = merge(bytes, parsed)?;
    if parts.positions.is_empty() && parts.num_faces() == 0 {
        return Err(ObjError::NoGeometry);
    }
    let mesh = PolyMesh::from_parts(parts).map_err(|e| locate_mesh_error(bytes, e))?;
    Ok(ObjData {
        mesh,
        warnings,
        warning_count,
    })
}

/// Splits `bytes` into ranges of about `chunk_size` bytes that end just after a newline that
/// does not follow a line-continuation backslash.
fn split_chunks(bytes: &[u8], chunk_size: usize) -> Vec<core::ops::Range<usize>> {
    let mut out = Vec::with_capacity(bytes.len() / chunk_size + 1);
    let mut start = 0;
    while start < bytes.len() {
        let mut end = (start + chunk_size).min(bytes.len());
        loop {
            if end >= bytes.len() {
                end = bytes.len();
                break;
            }
            match memchr::memchr(b'\n', &bytes[end..]) {
                None => {
                    end = bytes.len();
                    break;
                }
                Some(p) => {
                    let nl = end + p;
                    end = nl + 1;
                    if !continues(&bytes[start..nl]) {
                        break;
                    }
                }
            }
        }
        out.push(start..end);
        start = end;
    }
    out
}

/// True when a line (without its `\n`) ends in a continuation backslash.
fn continues(line: &[u8]) -> bool {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    line.last() == Some(&b'\\')
}

/// Which array a deferred relative index belongs to.
#[derive(Clone, Copy, Debug)]
enum Target {
    CornerPosition,
    CornerUv,
    CornerNormal,
    LineVertex,
    Point,
}

/// A relative index in a chunk after the first, resolved once the earlier chunks' counts are
/// known.
#[derive(Clone, Copy, Debug)]
struct Fixup {
    target: Target,
    /// Index into the target array (chunk-local).
    slot: u32,
    /// How many elements of the target kind this chunk had defined at that point.
    local_count: i64,
    /// The relative index as written (negative).
    relative: i64,
    /// Byte offset of the index in the file, for the error message.
    offset: usize,
}

/// One chunk's worth of parsed statements.
#[derive(Default)]
struct Chunk {
    positions: Vec<Point3>,
    /// Vertices before the first `w` in this chunk have none; `weights_from` says where
    /// this chunk's weights start (entries before that are 1.0 when merged).
    weights: Vec<f32>,
    weights_from: usize,
    colors: Vec<Rgb>,
    colors_from: usize,
    alphas: Vec<f32>,
    alphas_from: usize,
    uvs: Vec<Point2>,
    normals: Vec<Normal3>,
    face_starts: Vec<u32>,
    corner_positions: Vec<u32>,
    corner_uvs: Vec<u32>,
    corner_normals: Vec<u32>,
    /// Corners before the first uv index of this chunk have none.
    corner_uvs_from: usize,
    corner_normals_from: usize,
    line_starts: Vec<u32>,
    line_vertices: Vec<u32>,
    points: Vec<u32>,
    objects: Vec<FaceRange>,
    groups: Vec<FaceRange>,
    smoothing_groups: Vec<FaceRange>,
    materials: Vec<FaceRange>,
    material_libs: Vec<String>,
    /// Sharpness tags (`t crease`, `t corner`) with the byte offset of their statement; their
    /// vertex indices are absolute, checked once the merge knows the vertex count.
    edge_sharpness: Vec<(EdgeSharpness, [usize; 2])>,
    vertex_sharpness: Vec<(VertexSharpness, usize)>,
    fixups: Vec<Fixup>,
    /// (byte offset, message) of skipped statements.
    warnings: Vec<(usize, String)>,
    warning_count: usize,
}

/// Error at a byte offset; the location is computed on the error path only.
struct At {
    offset: usize,
    message: String,
}

fn at(offset: usize, message: String) -> At {
    At { offset, message }
}

/// Parses the statements in `bytes[range]`. The first chunk resolves relative indices at
/// once (nothing precedes it); later chunks defer them as fixups.
fn parse_chunk(
    bytes: &[u8],
    range: core::ops::Range<usize>,
    first: bool,
) -> Result<Chunk, ObjError> {
    let mut c = Chunk {
        face_starts: Vec::with_capacity(range.len() / 24),
        corner_positions: Vec::with_capacity(range.len() / 8),
        positions: Vec::with_capacity(range.len() / 32),
        ..Chunk::default()
    };
    c.face_starts.push(0);
    c.line_starts.push(0);
    let mut joined = Vec::new();
    let mut pos = range.start;
    while pos < range.end {
        let nl = memchr::memchr(b'\n', &bytes[pos..range.end]).map_or(range.end, |p| pos + p);
        let mut line = &bytes[pos..nl];
        let line_offset = pos;
        pos = nl + 1;
        // A trailing backslash joins the next physical line to this statement.
        if continues(line) {
            joined.clear();
            let mut part = line;
            loop {
                let p = part.strip_suffix(b"\r").unwrap_or(part);
                if let Some(p) = p.strip_suffix(b"\\") {
                    joined.extend_from_slice(p);
                    joined.push(b' ');
                    if pos >= range.end {
                        break;
                    }
                    let nl2 = memchr::memchr(b'\n', &bytes[pos..range.end])
                        .map_or(range.end, |q| pos + q);
                    part = &bytes[pos..nl2];
                    pos = nl2 + 1;
                } else {
                    joined.extend_from_slice(p);
                    break;
                }
            }
            // Offsets inside a joined statement point at its first line: good enough for a
            // message, and never out of bounds.
            let joined_line = core::mem::take(&mut joined);
            let r = parse_statement(&mut c, &joined_line, line_offset, first, true);
            joined = joined_line;
            r.map_err(|e| syntax(bytes, e))?;
        } else {
            if let Some(l) = line.strip_suffix(b"\r") {
                line = l;
            }
            parse_statement(&mut c, line, line_offset, first, false)
                .map_err(|e| syntax(bytes, e))?;
        }
    }
    c.positions.shrink_to_fit();
    c.corner_positions.shrink_to_fit();
    c.face_starts.shrink_to_fit();
    Ok(c)
}

fn syntax(bytes: &[u8], e: At) -> ObjError {
    ObjError::Syntax {
        at: Location::of_offset(bytes, e.offset),
        message: e.message,
    }
}

/// Parses one logical line. `base` is the byte offset of `line` in the file (for joined lines,
/// the offset of its first physical line, and `joined` is set so offsets are not refined).
fn parse_statement(
    c: &mut Chunk,
    line: &[u8],
    base: usize,
    first: bool,
    joined: bool,
) -> Result<(), At> {
    let mut rest = line;
    let (keyword, after) = split_token(rest);
    if keyword.is_empty() || keyword[0] == b'#' {
        return Ok(());
    }
    rest = after;
    let off = |s: &[u8]| -> usize {
        if joined {
            base
        } else {
            base + (s.as_ptr() as usize - line.as_ptr() as usize)
        }
    };
    match keyword {
        b"v" => {
            let mut vals = [0f32; 7];
            let (n, end, more) = parse_numbers(rest, &off, &mut vals)?;
            if more {
                return Err(at(
                    off(&rest[end..]),
                    "a 'v' statement has at most 7 numbers (x y z [w] or x y z r g b [a]), found more".into(),
                ));
            }
            if n < 3 {
                return Err(at(
                    off(&rest[end..]),
                    format!("expected 3 coordinates after 'v', found {n}"),
                ));
            }
            if n == 5 {
                return Err(at(
                    off(&rest[end..]),
                    "expected x y z [w] or x y z r g b [a] after 'v', found 5 numbers".into(),
                ));
            }
            c.positions.push(Point3::new(vals[0], vals[1], vals[2]));
            let count = c.positions.len();
            if n == 4 {
                pad_from(&mut c.weights, &mut c.weights_from, count - 1, 1.0);
                c.weights.push(vals[3]);
            } else if started(&c.weights, c.weights_from) {
                pad_from(&mut c.weights, &mut c.weights_from, count - 1, 1.0);
                c.weights.push(1.0);
            }
            if n >= 6 {
                pad_from(&mut c.colors, &mut c.colors_from, count - 1, Rgb::WHITE);
                c.colors.push(Rgb::new(vals[3], vals[4], vals[5]));
            } else if started(&c.colors, c.colors_from) {
                pad_from(&mut c.colors, &mut c.colors_from, count - 1, Rgb::WHITE);
                c.colors.push(Rgb::WHITE);
            }
            if n == 7 {
                pad_from(&mut c.alphas, &mut c.alphas_from, count - 1, 1.0);
                c.alphas.push(vals[6]);
            } else if started(&c.alphas, c.alphas_from) {
                pad_from(&mut c.alphas, &mut c.alphas_from, count - 1, 1.0);
                c.alphas.push(1.0);
            }
        }
        b"vt" => {
            let mut vals = [0f32; 3];
            let (n, end, more) = parse_numbers(rest, &off, &mut vals)?;
            if more {
                return Err(at(
                    off(&rest[end..]),
                    "a 'vt' statement has at most 3 numbers (u v w), found more".into(),
                ));
            }
            if n == 0 {
                return Err(at(
                    off(&rest[end..]),
                    "expected a texture coordinate after 'vt', found nothing".into(),
                ));
            }
            c.uvs.push(Point2::new(vals[0], vals[1]));
        }
        b"vn" => {
            let mut vals = [0f32; 3];
            let (n, end, more) = parse_numbers(rest, &off, &mut vals)?;
            if more || n < 3 {
                let found = if more {
                    "more".to_string()
                } else {
                    n.to_string()
                };
                return Err(at(
                    off(&rest[end..]),
                    format!("expected 3 normal components after 'vn', found {found}"),
                ));
            }
            c.normals.push(Normal3::new(vals[0], vals[1], vals[2]));
        }
        b"f" | b"fo" => parse_face(c, rest, first, &off)?,
        b"l" => {
            let n = parse_vertex_list(c, rest, first, off, Target::LineVertex)?;
            if n < 2 {
                return Err(at(
                    off(rest),
                    format!("a line needs at least 2 vertices, found {n}"),
                ));
            }
            c.line_starts
                .push(local_u32(c.line_vertices.len(), off(rest))?);
        }
        b"p" => {
            if parse_vertex_list(c, rest, first, off, Target::Point)? == 0 {
                return Err(at(
                    off(rest),
                    "expected at least one vertex after 'p', found nothing".into(),
                ));
            }
        }
        b"o" => push_range(&mut c.objects, rest, &c.face_starts, &off)?,
        b"g" => push_range(&mut c.groups, rest, &c.face_starts, &off)?,
        b"s" => push_range(&mut c.smoothing_groups, rest, &c.face_starts, &off)?,
        b"usemtl" => push_range(&mut c.materials, rest, &c.face_starts, &off)?,
        b"t" => parse_tag(c, rest, &off)?,
        b"mtllib" => {
            let mut r = strip_comment(rest);
            loop {
                let (tok, after) = split_token(r);
                if tok.is_empty() {
                    break;
                }
                no_nul(tok, &off)?;
                c.material_libs
                    .push(String::from_utf8_lossy(tok).into_owned());
                r = after;
            }
        }
        _ => {
            c.warning_count += 1;
            if c.warnings.len() < MAX_WARNINGS {
                let shown = &keyword[..keyword.len().min(32)];
                c.warnings.push((
                    off(keyword),
                    format!(
                        "unknown statement '{}' skipped",
                        String::from_utf8_lossy(shown)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Reads up to `vals.len()` numbers from `rest` (stopping at the end or a `#`): returns how
/// many were read, the index where reading stopped, and whether another token follows there
/// (one more than `vals` can hold).
#[inline]
fn parse_numbers(
    rest: &[u8],
    off: &dyn Fn(&[u8]) -> usize,
    vals: &mut [f32],
) -> Result<(usize, usize, bool), At> {
    let mut i = 0;
    let mut n = 0;
    loop {
        while i < rest.len() && is_ws(rest[i]) {
            i += 1;
        }
        if i == rest.len() || rest[i] == b'#' {
            return Ok((n, i, false));
        }
        if n == vals.len() {
            return Ok((n, i, true));
        }
        let (v, end) = match scan_f32(rest, i) {
            Some(fast) => fast,
            None => {
                let end = token_end(rest, i);
                let tok = &rest[i..end];
                (number(tok, off(tok))?, end)
            }
        };
        vals[n] = v;
        n += 1;
        i = end;
    }
}

/// True once an optional attribute has appeared in a chunk (its values, or where they start).
#[inline]
fn started<T>(vals: &[T], from: usize) -> bool {
    !vals.is_empty() || from > 0
}

/// Makes `v` cover elements `from..count` once it starts being used, filling with `fill`.
/// `from` remembers where in the chunk this attribute started (entries before that get the
/// default during the merge).
fn pad_from<T: Copy>(v: &mut Vec<T>, from: &mut usize, count: usize, fill: T) {
    if !started(v, *from) {
        *from = count;
        return;
    }
    let have = *from + v.len();
    if have < count {
        v.resize(v.len() + (count - have), fill);
    }
}

/// Parses the vertex indices of an `l` or `p` statement (`v` or `v/vt`; the uv is dropped)
/// into the line-vertex or point list; returns how many there were.
fn parse_vertex_list(
    c: &mut Chunk,
    rest: &[u8],
    first: bool,
    off: impl Fn(&[u8]) -> usize,
    target: Target,
) -> Result<usize, At> {
    let mut r = strip_comment(rest);
    let mut n = 0;
    loop {
        let (tok, after) = split_token(r);
        if tok.is_empty() {
            return Ok(n);
        }
        let (v_part, _, _) = split_corner(tok);
        let list_len = match target {
            Target::Point => c.points.len(),
            _ => c.line_vertices.len(),
        };
        let v = index(
            c,
            v_part,
            off(tok),
            c.positions.len(),
            first,
            target,
            local_u32(list_len, off(tok))?,
        )?;
        match target {
            Target::Point => c.points.push(v),
            _ => c.line_vertices.push(v),
        }
        n += 1;
        r = after;
    }
}

fn push_range(
    ranges: &mut Vec<FaceRange>,
    rest: &[u8],
    face_starts: &[u32],
    off: &dyn Fn(&[u8]) -> usize,
) -> Result<(), At> {
    let name = trim_ws(strip_comment(rest));
    no_nul(name, off)?;
    ranges.push(FaceRange {
        name: String::from_utf8_lossy(name).into_owned(),
        // A chunk's face count fits (its corners do, see `local_u32`); saturate regardless.
        start: u32::try_from(face_starts.len() - 1).unwrap_or(u32::MAX),
    });
    Ok(())
}

/// A NUL byte marks a binary file wherever it is (the first 64 KiB are checked up front; a
/// name is checked where it is read, so that no name holds one).
fn no_nul(name: &[u8], off: &dyn Fn(&[u8]) -> usize) -> Result<(), At> {
    match memchr::memchr(0, name) {
        Some(p) => Err(at(
            off(&name[p..]),
            "found a NUL byte: this is a binary file, not an OBJ text file".into(),
        )),
        None => Ok(()),
    }
}

/// A chunk-local count as `u32`, or an error: luxel meshes index with 32 bits.
#[inline]
fn local_u32(n: usize, offset: usize) -> Result<u32, At> {
    u32::try_from(n).map_err(|_| {
        at(
            offset,
            format!(
                "more than {} elements: luxel meshes index with 32 bits",
                u32::MAX
            ),
        )
    })
}

/// Drops a trailing `# comment`.
/// The most integers one `t` statement may carry (a tag lists vertex pairs or vertices).
const MAX_TAG_INTS: usize = 1 << 20;

/// Parses a tag statement, `t name nint/nfloat[/nstring] ints... floats... strings...`, as
/// OpenSubdiv's shape files write them. `crease` (vertex pairs, one sharpness for all or one
/// per pair) and `corner` (vertices, likewise) become sharpness tags; other tags are skipped
/// with a warning. Vertex indices are 0-based, as in OpenSubdiv.
fn parse_tag(c: &mut Chunk, rest: &[u8], off: &dyn Fn(&[u8]) -> usize) -> Result<(), At> {
    let rest = strip_comment(rest);
    let (name, after) = split_token(rest);
    if name.is_empty() {
        return Err(at(off(rest), "expected a tag name after 't'".into()));
    }
    let (is_crease, is_corner) = (name == b"crease", name == b"corner");
    if !is_crease && !is_corner {
        c.warning_count += 1;
        if c.warnings.len() < MAX_WARNINGS {
            c.warnings.push((
                off(name),
                format!(
                    "tag '{}' skipped (luxel reads the tags 'crease' and 'corner')",
                    shown(name)
                ),
            ));
        }
        return Ok(());
    }
    let (counts, mut r) = split_token(after);
    let bad_counts = || {
        at(
            off(if counts.is_empty() { after } else { counts }),
            format!(
                "expected the argument counts 'nint/nfloat[/nstring]' after 't {}', found '{}'",
                shown(name),
                shown(counts)
            ),
        )
    };
    let mut parts = counts.split(|&b| b == b'/');
    let mut count = || -> Result<usize, At> {
        parts
            .next()
            .and_then(parse_i64)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(bad_counts)
    };
    let (ni, nf) = (count()?, count()?);
    let ns = if counts.iter().filter(|&&b| b == b'/').count() == 2 {
        count()?
    } else {
        0
    };
    if counts.iter().filter(|&&b| b == b'/').count() > 2 {
        return Err(bad_counts());
    }
    let per = if is_crease { 2 } else { 1 };
    let items = ni / per;
    if ni == 0 || ni % per != 0 || ni > MAX_TAG_INTS {
        return Err(at(
            off(counts),
            format!(
                "a '{}' tag needs {} (at most {MAX_TAG_INTS} integers), found {ni} integers",
                shown(name),
                if is_crease {
                    "vertex pairs: an even number of integers"
                } else {
                    "at least one vertex"
                }
            ),
        ));
    }
    if nf != 1 && nf != items {
        return Err(at(
            off(counts),
            format!(
                "a '{}' tag with {items} {} needs 1 sharpness or {items}, found {nf}",
                shown(name),
                if is_crease { "edges" } else { "vertices" }
            ),
        ));
    }
    let mut ints = Vec::with_capacity(ni);
    for _ in 0..ni {
        let (tok, a) = split_token(r);
        if tok.is_empty() {
            return Err(at(
                off(r),
                format!("expected {ni} vertex indices in the '{}' tag", shown(name)),
            ));
        }
        let v = parse_i64(tok)
            .and_then(|v| u32::try_from(v).ok())
            .filter(|&v| v != NO_INDEX)
            .ok_or_else(|| {
                at(
                    off(tok),
                    format!(
                        "expected a vertex index (0-based, as in OpenSubdiv), found '{}'",
                        shown(tok)
                    ),
                )
            })?;
        ints.push((v, off(tok)));
        r = a;
    }
    let mut sharp = Vec::with_capacity(nf);
    for _ in 0..nf {
        let (tok, a) = split_token(r);
        if tok.is_empty() {
            return Err(at(
                off(r),
                format!(
                    "expected {nf} sharpness values in the '{}' tag",
                    shown(name)
                ),
            ));
        }
        // `inf` is allowed: sharp at every level.
        let s = parse_f32(tok).filter(|s| *s >= 0.0).ok_or_else(|| {
            at(
                off(tok),
                format!(
                    "expected a sharpness (a number at least 0, or inf), found '{}'",
                    shown(tok)
                ),
            )
        })?;
        sharp.push(s);
        r = a;
    }
    for _ in 0..ns {
        let (tok, a) = split_token(r);
        if tok.is_empty() {
            return Err(at(off(r), format!("expected {ns} strings in the tag")));
        }
        r = a;
    }
    let (extra, _) = split_token(r);
    if !extra.is_empty() {
        return Err(at(
            off(extra),
            format!(
                "the '{}' tag has more arguments than its counts '{}' say",
                shown(name),
                shown(counts)
            ),
        ));
    }
    for i in 0..items {
        let sharpness = sharp[if nf == 1 { 0 } else { i }];
        if is_crease {
            let ((a, oa), (b, ob)) = (ints[2 * i], ints[2 * i + 1]);
            if a == b {
                return Err(at(
                    oa,
                    format!("a crease joins vertex {a} to itself; it needs two vertices"),
                ));
            }
            c.edge_sharpness.push((
                EdgeSharpness {
                    vertices: [a, b],
                    sharpness,
                },
                [oa, ob],
            ));
        } else {
            let (vertex, o) = ints[i];
            c.vertex_sharpness
                .push((VertexSharpness { vertex, sharpness }, o));
        }
    }
    Ok(())
}

fn strip_comment(s: &[u8]) -> &[u8] {
    memchr::memchr(b'#', s).map_or(s, |p| &s[..p])
}

fn number(tok: &[u8], offset: usize) -> Result<f32, At> {
    match parse_f32(tok) {
        Some(v) if v.is_finite() => Ok(v),
        Some(_) => Err(at(
            offset,
            format!("expected a finite number, found '{}'", shown(tok)),
        )),
        None => Err(at(
            offset,
            format!("expected a number, found '{}'", shown(tok)),
        )),
    }
}

fn shown(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(&tok[..tok.len().min(40)]).into_owned();
    if tok.len() > 40 {
        s + "..."
    } else {
        s
    }
}

/// Parses one OBJ index (1-based, or negative = relative to the elements read so far).
/// `count` is the chunk-local count of the referenced elements.
#[inline]
fn index(
    c: &mut Chunk,
    tok: &[u8],
    offset: usize,
    count: usize,
    first: bool,
    target: Target,
    slot: u32,
) -> Result<u32, At> {
    // Fast path: a plain positive index of at most 9 digits (the common case by far).
    if !tok.is_empty() && tok.len() <= 9 {
        let mut v: u32 = 0;
        let mut plain = true;
        for &b in tok {
            let d = b.wrapping_sub(b'0');
            if d > 9 {
                plain = false;
                break;
            }
            v = v * 10 + u32::from(d);
        }
        if plain && v > 0 {
            return Ok(v - 1);
        }
    }
    index_slow(c, tok, offset, count, first, target, slot)
}

#[cold]
fn index_slow(
    c: &mut Chunk,
    tok: &[u8],
    offset: usize,
    count: usize,
    first: bool,
    target: Target,
    slot: u32,
) -> Result<u32, At> {
    let Some(i) = parse_i64(tok) else {
        return Err(at(
            offset,
            format!("expected a vertex index, found '{}'", shown(tok)),
        ));
    };
    if i > 0 {
        return u32::try_from(i - 1)
            .ok()
            .filter(|&v| v != NO_INDEX)
            .ok_or_else(|| at(offset, format!("index {i} is too large")));
    }
    if i == 0 {
        return Err(at(
            offset,
            "index 0 is invalid: OBJ indices start at 1 (or -1 for the last element)".into(),
        ));
    }
    // Relative: -1 is the last element defined so far.
    let local = count as i64 + i;
    if first {
        return u32::try_from(local).map_err(|_| {
            at(offset, format!("relative index {i} points before the first element: only {count} defined so far"))
        });
    }
    c.fixups.push(Fixup {
        target,
        slot,
        local_count: count as i64,
        relative: i,
        offset,
    });
    Ok(0)
}

/// Splits a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn` into its parts: `(v, vt, vn)`,
/// where `vt` is `None` or empty when absent and `vn` is `None` when there is no second slash.
#[inline]
fn split_corner(tok: &[u8]) -> (&[u8], Option<&[u8]>, Option<&[u8]>) {
    let Some(s1) = tok.iter().position(|&b| b == b'/') else {
        return (tok, None, None);
    };
    let rest = &tok[s1 + 1..];
    match rest.iter().position(|&b| b == b'/') {
        None => (&tok[..s1], Some(rest), None),
        Some(s2) => (&tok[..s1], Some(&rest[..s2]), Some(&rest[s2 + 1..])),
    }
}

/// Reads a positive decimal of 1 to 9 digits at `s[i..]`: `(value, end)`.
#[inline]
fn scan_index(s: &[u8], mut i: usize) -> Option<(u32, usize)> {
    let start = i;
    let mut v: u32 = 0;
    while i < s.len() && i - start < 9 {
        let d = s[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        v = v * 10 + u32::from(d);
        i += 1;
    }
    (v > 0).then(|| (v - 1, i))
}

/// The fast path of a face corner at `s[i..]`: `v`, `v/vt`, `v//vn` or `v/vt/vn` with
/// positive indices, ending at whitespace or the end of the line. Returns the 0-based indices
/// and the end of the corner, or `None` to take the general path.
#[inline]
fn fast_corner(s: &[u8], i: usize) -> Option<(u32, Option<u32>, Option<u32>, usize)> {
    let (v, mut j) = scan_index(s, i)?;
    let mut t = None;
    let mut n = None;
    if s.get(j) == Some(&b'/') {
        j += 1;
        if s.get(j) != Some(&b'/') {
            let (tv, e) = scan_index(s, j)?;
            t = Some(tv);
            j = e;
        }
        if s.get(j) == Some(&b'/') {
            let (nv, e) = scan_index(s, j + 1)?;
            n = Some(nv);
            j = e;
        }
    }
    (j == s.len() || is_ws(s[j]) || s[j] == b'#').then_some((v, t, n, j))
}

fn parse_face(
    c: &mut Chunk,
    rest: &[u8],
    first: bool,
    off: &dyn Fn(&[u8]) -> usize,
) -> Result<(), At> {
    let start = c.corner_positions.len();
    let mut i = 0;
    loop {
        while i < rest.len() && is_ws(rest[i]) {
            i += 1;
        }
        if i == rest.len() || rest[i] == b'#' {
            break;
        }
        let slot = local_u32(c.corner_positions.len(), off(&rest[i..]))?;
        // One pass over the usual forms with positive indices; anything else (relative
        // indices, errors) takes the general path below.
        let (vi, ti, ni, end) = if let Some(fast) = fast_corner(rest, i) {
            fast
        } else {
            let tok_end = token_end(rest, i);
            let tok = &rest[i..tok_end];
            let o = off(tok);
            let (v, t, n) = split_corner(tok);
            let vi = index(
                c,
                v,
                o,
                c.positions.len(),
                first,
                Target::CornerPosition,
                slot,
            )?;
            let ti = match t.filter(|t| !t.is_empty()) {
                Some(t) => Some(index(c, t, o, c.uvs.len(), first, Target::CornerUv, slot)?),
                None => None,
            };
            let ni = match n {
                Some([]) => {
                    return Err(at(
                        o,
                        format!(
                            "expected a normal index after the second '/' in '{}'",
                            shown(tok)
                        ),
                    ));
                }
                Some(n) => Some(index(
                    c,
                    n,
                    o,
                    c.normals.len(),
                    first,
                    Target::CornerNormal,
                    slot,
                )?),
                None => None,
            };
            (vi, ti, ni, tok_end)
        };
        i = end;
        c.corner_positions.push(vi);
        if ti.is_some() || started(&c.corner_uvs, c.corner_uvs_from) {
            pad_from(
                &mut c.corner_uvs,
                &mut c.corner_uvs_from,
                slot as usize,
                NO_INDEX,
            );
            c.corner_uvs.push(ti.unwrap_or(NO_INDEX));
        }
        if ni.is_some() || started(&c.corner_normals, c.corner_normals_from) {
            pad_from(
                &mut c.corner_normals,
                &mut c.corner_normals_from,
                slot as usize,
                NO_INDEX,
            );
            c.corner_normals.push(ni.unwrap_or(NO_INDEX));
        }
    }
    let corners = c.corner_positions.len() - start;
    if corners < 3 {
        return Err(at(
            off(rest),
            format!("a face needs at least 3 vertices, found {corners}"),
        ));
    }
    c.face_starts
        .push(local_u32(c.corner_positions.len(), off(rest))?);
    Ok(())
}

/// Concatenates the chunks in order, resolving deferred relative indices and offsetting face
/// ranges. Each chunk is dropped as soon as it is copied, so peak memory stays near twice the
/// mesh. Offsets are added with checked arithmetic: a file with more than `u32::MAX` corners
/// (or line vertices) is refused, naming the limit.
fn merge(
    bytes: &[u8],
    mut chunks: Vec<Chunk>,
) -> Result<(PolyMeshParts, Vec<ObjWarning>, usize), ObjError> {
    let any_w = chunks.iter().any(|c| started(&c.weights, c.weights_from));
    let any_col = chunks.iter().any(|c| started(&c.colors, c.colors_from));
    let any_a = chunks.iter().any(|c| started(&c.alphas, c.alphas_from));
    let any_cuv = chunks
        .iter()
        .any(|c| started(&c.corner_uvs, c.corner_uvs_from));
    let any_cn = chunks
        .iter()
        .any(|c| started(&c.corner_normals, c.corner_normals_from));
    let mut mesh = PolyMeshParts::default();
    let (mut uvs, mut normals) = (Vec::new(), Vec::new());
    let (mut weights, mut colors, mut alphas) = (Vec::new(), Vec::new(), Vec::new());
    let (mut corner_uvs, mut corner_normals) = (Vec::new(), Vec::new());
    if chunks.len() == 1 {
        // The first chunk resolved everything itself: its vectors become the mesh's.
        let c = &mut chunks[0];
        mesh.positions = core::mem::take(&mut c.positions);
        uvs = core::mem::take(&mut c.uvs);
        normals = core::mem::take(&mut c.normals);
        mesh.corner_positions = core::mem::take(&mut c.corner_positions);
        mesh.face_starts = core::mem::take(&mut c.face_starts);
        mesh.line_starts = core::mem::take(&mut c.line_starts);
        mesh.line_vertices = core::mem::take(&mut c.line_vertices);
        mesh.points = core::mem::take(&mut c.points);
    } else {
        let total = |f: &dyn Fn(&Chunk) -> usize| chunks.iter().map(f).sum::<usize>();
        mesh.positions.reserve_exact(total(&|c| c.positions.len()));
        uvs.reserve_exact(total(&|c| c.uvs.len()));
        normals.reserve_exact(total(&|c| c.normals.len()));
        mesh.corner_positions
            .reserve_exact(total(&|c| c.corner_positions.len()));
        mesh.face_starts
            .reserve_exact(total(&|c| c.face_starts.len() - 1) + 1);
    }
    let mut warnings_raw = Vec::new();
    let mut warning_count = 0;
    let mut tags = (Vec::new(), Vec::new());
    let multi = chunks.len() > 1;
    for mut c in chunks {
        // Offsets of this chunk's elements in the merged arrays.
        // (With a single chunk its vectors were moved into the mesh already: offsets are 0.)
        let (ov, ot, on, oc, of, olv, op) = if multi {
            (
                mesh.positions.len(),
                uvs.len(),
                normals.len(),
                mesh.corner_positions.len(),
                mesh.face_starts.len() - 1,
                mesh.line_vertices.len(),
                mesh.points.len(),
            )
        } else {
            (0, 0, 0, 0, 0, 0, 0)
        };
        // Element counts of this chunk (for a single chunk, already moved into the mesh).
        let (cv, cc) = if multi {
            (c.positions.len(), c.corner_positions.len())
        } else {
            (mesh.positions.len(), mesh.corner_positions.len())
        };
        if multi {
            mesh.positions.extend_from_slice(&c.positions);
            uvs.extend_from_slice(&c.uvs);
            normals.extend_from_slice(&c.normals);
            mesh.corner_positions.extend_from_slice(&c.corner_positions);
            extend_offsets(&mut mesh.face_starts, &c.face_starts, oc, "face corners")?;
            mesh.line_vertices.extend_from_slice(&c.line_vertices);
            extend_offsets(&mut mesh.line_starts, &c.line_starts, olv, "line vertices")?;
            mesh.points.extend_from_slice(&c.points);
        }
        // Optional attributes: the default where this chunk (or its start) had none.
        if any_w {
            fill_attr(&mut weights, ov, &c.weights, c.weights_from, cv, 1.0);
        }
        if any_col {
            fill_attr(&mut colors, ov, &c.colors, c.colors_from, cv, Rgb::WHITE);
        }
        if any_a {
            fill_attr(&mut alphas, ov, &c.alphas, c.alphas_from, cv, 1.0);
        }
        if any_cuv {
            fill_attr(
                &mut corner_uvs,
                oc,
                &c.corner_uvs,
                c.corner_uvs_from,
                cc,
                NO_INDEX,
            );
        }
        if any_cn {
            let from = c.corner_normals_from;
            fill_attr(
                &mut corner_normals,
                oc,
                &c.corner_normals,
                from,
                cc,
                NO_INDEX,
            );
        }
        // Deferred relative indices: now the counts of the earlier chunks are known.
        for fx in &c.fixups {
            let (base, what) = match fx.target {
                Target::CornerPosition | Target::LineVertex | Target::Point => (ov, "vertex"),
                Target::CornerUv => (ot, "texture coordinate"),
                Target::CornerNormal => (on, "normal"),
            };
            let defined = base as i64 + fx.local_count;
            let Ok(g) = u32::try_from(defined + fx.relative) else {
                return Err(ObjError::Syntax {
                    at: Location::of_offset(bytes, fx.offset),
                    message: format!(
                        "relative index {} points before the first {what}: only {defined} defined so far",
                        fx.relative
                    ),
                });
            };
            let s = fx.slot as usize;
            match fx.target {
                Target::CornerPosition => mesh.corner_positions[oc + s] = g,
                Target::CornerUv => corner_uvs[oc + s] = g,
                Target::CornerNormal => corner_normals[oc + s] = g,
                Target::LineVertex => mesh.line_vertices[olv + s] = g,
                Target::Point => mesh.points[op + s] = g,
            }
        }
        let ofu = u32::try_from(of).map_err(|_| too_large("faces", of))?;
        for (dst, src) in [
            (&mut mesh.objects, c.objects),
            (&mut mesh.groups, c.groups),
            (&mut mesh.smoothing_groups, c.smoothing_groups),
            (&mut mesh.materials, c.materials),
        ] {
            for r in src {
                let start = r
                    .start
                    .checked_add(ofu)
                    .ok_or_else(|| too_large("faces", of))?;
                dst.push(FaceRange {
                    name: r.name,
                    start,
                });
            }
        }
        mesh.material_libs.append(&mut c.material_libs);
        tags.0.append(&mut c.edge_sharpness);
        tags.1.append(&mut c.vertex_sharpness);
        warning_count += c.warning_count;
        warnings_raw.append(&mut c.warnings);
    }
    // Tag indices are absolute: check them against all the vertices.
    let nv = mesh.positions.len();
    let check = |v: u32, o: usize| {
        if (v as usize) < nv {
            Ok(())
        } else {
            Err(ObjError::Syntax {
                at: Location::of_offset(bytes, o),
                message: format!(
                    "tag vertex {v} is out of range: the file has {nv} vertices (tag \
                     indices start at 0)"
                ),
            })
        }
    };
    for (e, o) in &tags.0 {
        check(e.vertices[0], o[0])?;
        check(e.vertices[1], o[1])?;
    }
    for (t, o) in &tags.1 {
        check(t.vertex, *o)?;
    }
    mesh.edge_sharpness = tags.0.into_iter().map(|(e, _)| e).collect();
    mesh.vertex_sharpness = tags.1.into_iter().map(|(t, _)| t).collect();
    let nc = mesh.corner_positions.len();
    mesh.uvs = per_corner_attribute(uvs, corner_uvs, any_cuv, nc);
    mesh.normals = per_corner_attribute(normals, corner_normals, any_cn, nc);
    mesh.weights = any_w.then_some(weights);
    mesh.colors = any_col.then_some(colors);
    mesh.alphas = any_a.then_some(alphas);
    warnings_raw.truncate(MAX_WARNINGS);
    let warnings = locate_warnings(bytes, warnings_raw);
    Ok((mesh, warnings, warning_count))
}

/// An OBJ attribute: absent when the file has neither values nor corner indices for it, else
/// per corner (corners without an index get [`NO_INDEX`]).
fn per_corner_attribute<T>(
    values: Vec<T>,
    mut indices: Vec<u32>,
    any: bool,
    nc: usize,
) -> Attribute<T> {
    if values.is_empty() && !any {
        return Attribute::None;
    }
    indices.resize(nc, NO_INDEX);
    Attribute::PerCorner { values, indices }
}

/// Appends a chunk's CSR offsets (without its leading 0) shifted by `offset`, refusing a total
/// beyond `u32::MAX`.
fn extend_offsets(
    dst: &mut Vec<u32>,
    src: &[u32],
    offset: usize,
    what: &'static str,
) -> Result<(), ObjError> {
    let last = src.last().map_or(0, |&s| s as usize);
    let total = offset + last;
    let base = u32::try_from(offset)
        .ok()
        .filter(|_| u32::try_from(total).is_ok())
        .ok_or_else(|| too_large(what, total))?;
    dst.extend(src[1..].iter().map(|&s| s + base));
    Ok(())
}

fn too_large(what: &'static str, count: usize) -> ObjError {
    ObjError::Mesh(MeshError::TooLarge { what, count })
}

/// Appends one chunk's optional attribute: `count` entries, of which those before `from` are
/// `fill`, then `vals`, then `fill` up to `count`. `dst` is first padded to `offset`.
fn fill_attr<T: Copy>(
    dst: &mut Vec<T>,
    offset: usize,
    vals: &[T],
    from: usize,
    count: usize,
    fill: T,
) {
    dst.resize(offset, fill);
    let from = if vals.is_empty() && from == 0 {
        count
    } else {
        from
    };
    dst.resize(offset + from.min(count), fill);
    dst.extend_from_slice(&vals[..vals.len().min(count.saturating_sub(from))]);
    dst.resize(offset + count, fill);
}

/// Turns (offset, message) pairs into warnings with line and column, in one pass.
fn locate_warnings(bytes: &[u8], raw: Vec<(usize, String)>) -> Vec<ObjWarning> {
    let mut out = Vec::with_capacity(raw.len());
    let mut line = 1u32;
    let mut line_start = 0usize;
    let mut scanned = 0usize;
    for (offset, message) in raw {
        let offset = offset.min(bytes.len());
        if offset < scanned {
            out.push(ObjWarning {
                at: Location::of_offset(bytes, offset),
                message,
            });
            continue;
        }
        for p in memchr::memchr_iter(b'\n', &bytes[scanned..offset]) {
            line += 1;
            line_start = scanned + p + 1;
        }
        scanned = offset;
        let col = u32::try_from(offset - line_start + 1).unwrap_or(u32::MAX);
        out.push(ObjWarning {
            at: Location::Text { line, col },
            message,
        });
    }
    out
}

/// Turns the mesh check's refusal into an OBJ error: an index out of range gets the place of
/// its statement (found by a second pass over the file, on the error path only).
fn locate_mesh_error(bytes: &[u8], e: MeshError) -> ObjError {
    match e {
        MeshError::IndexOutOfRange {
            element,
            item,
            what,
            index,
            count,
        } => {
            let kw: &[u8] = match element {
                "line" => b"l",
                "point" => b"p",
                _ => b"f",
            };
            ObjError::IndexOutOfRange {
                at: find_statement(bytes, kw, item),
                face: item,
                what,
                index: u64::from(index) + 1,
                count,
            }
        }
        other => ObjError::Mesh(other),
    }
}

/// The place of the `n`-th (0-based) statement with keyword `kw` (for `p`, the `n`-th point
/// index over all `p` statements).
fn find_statement(bytes: &[u8], kw: &[u8], n: usize) -> Location {
    let mut seen = 0usize;
    let mut pos = 0;
    while pos < bytes.len() {
        let nl = memchr::memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |p| pos + p);
        let line = &bytes[pos..nl];
        let (k, rest) = split_token(line);
        if k == kw || (kw == b"f" && k == b"fo") {
            let items = if kw == b"p" {
                let mut r = rest;
                let mut m = 0;
                loop {
                    let (t, a) = split_token(r);
                    if t.is_empty() || t[0] == b'#' {
                        break;
                    }
                    m += 1;
                    r = a;
                }
                m
            } else {
                1
            };
            if n < seen + items {
                let off = pos + (k.as_ptr() as usize - line.as_ptr() as usize);
                return Location::of_offset(bytes, off);
            }
            seen += items;
        }
        pos = nl + 1;
    }
    Location::of_offset(bytes, bytes.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The merge added chunk offsets in `u32` and would wrap past 4 G corners; the sum is
    /// checked and a file beyond the limit is refused, naming it.
    #[test]
    fn merged_offsets_past_u32_are_an_error_not_a_wrap() {
        let mut starts = vec![0u32, 7];
        extend_offsets(&mut starts, &[0, 3, 9], 7, "face corners").unwrap();
        assert_eq!(starts, [0, 7, 10, 16]);
        let near = u32::MAX as usize - 5;
        let e = extend_offsets(&mut starts, &[0, 3, 9], near, "face corners").unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "the mesh has {} face corners; luxel meshes hold at most 4294967295 (32-bit \
                 indices)",
                near + 9
            )
        );
        assert_eq!(starts.len(), 4, "nothing appended on error");
        assert!(local_u32(usize::MAX, 3).is_err());
    }
}
