//! Wavefront MTL material libraries: [`read_mtl`].
//!
//! The reader is lenient: only data that is not an MTL text at all (a NUL byte) is an error
//! ([`MtlError`]). Every statement it cannot use is skipped with a warning that names its
//! `line:col` and the reason, and reading goes on with the next statement, so one bad line
//! never costs the whole library.
//!
//! # Accepted statements
//! - `newmtl name` starts a material (the name is the rest of the line, without a `#` comment).
//! - Colours `Ka`, `Kd`, `Ks`, `Ke`, `Tf` as `r g b`, or one value `r` for grey. The `spectral`
//!   and `xyz` forms are skipped with a warning.
//! - Scalars `Ns`, `Ni`, `d` (also as `d -halo factor`, which keeps the factor), `Tr` (stored as
//!   `d = 1 - Tr` unless the material also has `d`), and `illum n` (a non-negative integer).
//! - Texture maps `map_Ka`, `map_Kd`, `map_Ks`, `map_Ke`, `map_Ns`, `map_d`, `map_Bump`,
//!   `map_bump`, `bump`, `norm`, `map_Kn`, `disp`, `decal`, `refl`: options, then the file name
//!   (the rest of the line, so it may hold spaces). The options are `-blendu on|off`,
//!   `-blendv on|off`, `-bm mult`, `-boost value`, `-cc on|off`, `-clamp on|off`,
//!   `-colorspace name`, `-imfchan r|g|b|m|l|z`, `-mm base gain`, `-o u [v [w]]`,
//!   `-s u [v [w]]`, `-t u [v [w]]`, `-texres resolution` and `-type name` (any word: `sphere`,
//!   `cube_top`, ...). See [`TextureOptions`].
//! - `#` comments, blank lines, CRLF line ends, tabs, and a trailing `\` that continues a
//!   statement on the next line.
//!
//! # Warnings
//! Each of these skips one statement with a warning, and nothing of that statement is applied
//! (a `map_Kd` with a bad option adds no map, a `Kd` with a bad number leaves the colour unset):
//! - an unknown statement;
//! - a malformed or missing number, `on|off` value, channel, name or file name;
//! - an unknown texture option such as `-foo` (its arguments are unknown, so the rest of the
//!   statement cannot be read);
//! - a `spectral` or `xyz` colour;
//! - a property before any `newmtl` (`'Kd' before any 'newmtl': skipped`).
//!
//! A `newmtl` without a name is one warning, and the properties after it up to the next valid
//! `newmtl` are skipped with it, without a warning each (they belong to a material that cannot
//! be named; a warning per line would only repeat the first). Unknown statements in that block
//! are still reported.
//!
//! At most [`MAX_WARNINGS`] warnings are kept in [`MtlData::warnings`]; all of them are counted
//! in [`MtlData::warning_count`].
//!
//! # Places
//! Warnings carry a [`Location`]: the 1-based line and byte column of the token at fault (for
//! a missing argument, the place just after the end of the statement). In a statement continued
//! with `\`, the place is on the physical line the token is on. A UTF-8 byte-order mark
//! (`EF BB BF`) at the very start of the file is skipped, and the columns of line 1 are counted
//! from the first byte after it, as an editor shows them.

use crate::error::Location;
use crate::text::{parse_f32, parse_i64, split_token, trim_ws};
use luxel_math::Rgb;

/// The most warnings [`read_mtl`] keeps in [`MtlData::warnings`]; the rest are only counted in
/// [`MtlData::warning_count`].
pub const MAX_WARNINGS: usize = 100;

/// One `newmtl` block. Fields the file does not set are `None`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// The material's name.
    pub name: String,
    /// Ambient colour `Ka`.
    pub ambient: Option<Rgb>,
    /// Diffuse colour `Kd`.
    pub diffuse: Option<Rgb>,
    /// Specular colour `Ks`.
    pub specular: Option<Rgb>,
    /// Emitted radiance `Ke`.
    pub emission: Option<Rgb>,
    /// Transmission filter `Tf`.
    pub transmission_filter: Option<Rgb>,
    /// Specular exponent `Ns` (0 to 1000 by convention).
    pub shininess: Option<f32>,
    /// Index of refraction `Ni`.
    pub ior: Option<f32>,
    /// Opacity `d` in `[0, 1]` (from `Tr` as `1 - Tr` when only that is given).
    pub dissolve: Option<f32>,
    /// Illumination model `illum` (0 to 10).
    pub illum: Option<u32>,
    /// Texture maps, in file order.
    pub maps: Vec<TextureMap>,
}

/// Which material property a texture map drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MapKind {
    /// `map_Ka`.
    Ambient,
    /// `map_Kd`.
    Diffuse,
    /// `map_Ks`.
    Specular,
    /// `map_Ke`.
    Emission,
    /// `map_Ns`.
    Shininess,
    /// `map_d`.
    Dissolve,
    /// `map_Bump`, `map_bump` or `bump`.
    Bump,
    /// `norm` or `map_Kn` (tangent-space normal map).
    Normal,
    /// `disp`.
    Displacement,
    /// `decal`.
    Decal,
    /// `refl`.
    Reflection,
}

/// A texture map statement with its options.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureMap {
    /// Which property it drives.
    pub kind: MapKind,
    /// The image path as written (relative to the MTL file's folder).
    pub path: String,
    /// The options before the path.
    pub options: TextureOptions,
}

/// Options of a texture map statement. Unset options are `None`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TextureOptions {
    /// `-blendu on|off`.
    pub blend_u: Option<bool>,
    /// `-blendv on|off`.
    pub blend_v: Option<bool>,
    /// `-bm mult`: bump multiplier.
    pub bump_multiplier: Option<f32>,
    /// `-boost value`: mip-map sharpness boost.
    pub boost: Option<f32>,
    /// `-cc on|off`: colour correction.
    pub color_correction: Option<bool>,
    /// `-clamp on|off`.
    pub clamp: Option<bool>,
    /// `-colorspace name`: the image's colour space as written (`sRGB`, `Linear`, `Raw`, ...;
    /// any word is kept).
    pub colorspace: Option<String>,
    /// `-imfchan r|g|b|m|l|z`: the channel of a scalar map.
    pub channel: Option<char>,
    /// `-mm base gain`.
    pub range: Option<(f32, f32)>,
    /// `-o u [v [w]]`: origin offset (missing values are 0).
    pub offset: Option<[f32; 3]>,
    /// `-s u [v [w]]`: scale (missing values are 1).
    pub scale: Option<[f32; 3]>,
    /// `-t u [v [w]]`: turbulence (missing values are 0).
    pub turbulence: Option<[f32; 3]>,
    /// `-texres resolution`.
    pub resolution: Option<u32>,
    /// `-type sphere|cube_top|...` (reflection maps; any word is kept).
    pub map_type: Option<String>,
}

/// Why data could not be read as an MTL file at all. Everything short of that is a warning in
/// [`MtlData::warnings`]. `Display` starts with `line:col`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum MtlError {
    /// The data holds a NUL byte: it is binary, not MTL text.
    #[error("{at}: found a NUL byte: this is a binary file, not an MTL text file")]
    NotText {
        /// Where the first NUL byte is.
        at: Location,
    },
}

/// What [`read_mtl`] returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlData {
    /// Materials in file order.
    pub materials: Vec<MtlMaterial>,
    /// Statements that were skipped, each as `(place, message)`, in file order; at most
    /// [`MAX_WARNINGS`] are kept.
    pub warnings: Vec<(Location, String)>,
    /// How many warnings there were in all, including those not kept in `warnings`.
    pub warning_count: usize,
}

impl MtlData {
    /// Counts a warning and keeps it while fewer than [`MAX_WARNINGS`] are kept.
    fn warn(&mut self, at: Location, message: String) {
        self.warning_count += 1;
        if self.warnings.len() < MAX_WARNINGS {
            self.warnings.push((at, message));
        }
    }
}

/// Parses an MTL file from memory. See the [module documentation](self) for what is accepted
/// and what becomes a warning.
///
/// # Errors
/// [`MtlError::NotText`] if the data holds a NUL byte, with its line and column. Nothing else
/// is an error: malformed and unknown statements are skipped with a warning each.
pub fn read_mtl(bytes: &[u8]) -> Result<MtlData, MtlError> {
    // Columns on line 1 count from the first byte after the byte-order mark.
    let bytes = crate::text::strip_bom(bytes);
    if let Some(pos) = memchr::memchr(0, bytes) {
        return Err(MtlError::NotText {
            at: Location::of_offset(bytes, pos),
        });
    }
    let mut r = Reader {
        data: MtlData::default(),
        tr: None,
        block: Block::BeforeFirst,
    };
    let mut line_no = 0u32;
    let mut pos = 0usize;
    let mut joined: Vec<u8> = Vec::new();
    let mut segments: Vec<Segment> = Vec::new();
    while pos < bytes.len() {
        line_no += 1;
        let (first, next) = physical_line(bytes, pos);
        pos = next;
        segments.clear();
        segments.push(Segment {
            start: 0,
            line: line_no,
        });
        let mut line = first;
        if let Some(head) = first.strip_suffix(b"\\") {
            // A trailing backslash continues the statement: join the physical lines with a
            // space, remembering where each starts so that places stay exact.
            joined.clear();
            joined.extend_from_slice(head);
            while pos < bytes.len() {
                line_no += 1;
                let (more, next) = physical_line(bytes, pos);
                pos = next;
                joined.push(b' ');
                segments.push(Segment {
                    start: joined.len(),
                    line: line_no,
                });
                if let Some(m) = more.strip_suffix(b"\\") {
                    joined.extend_from_slice(m);
                } else {
                    joined.extend_from_slice(more);
                    break;
                }
            }
            line = &joined;
        }
        let ctx = Ctx {
            line,
            segments: &segments,
        };
        r.statement(&ctx);
    }
    r.finish_material();
    Ok(r.data)
}

/// The line that starts at `pos`, without its `\n` or `\r\n`, and where the next one starts.
fn physical_line(bytes: &[u8], pos: usize) -> (&[u8], usize) {
    let nl = memchr::memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |p| pos + p);
    let line = &bytes[pos..nl];
    (line.strip_suffix(b"\r").unwrap_or(line), nl + 1)
}

/// Where a physical line starts inside a (possibly joined) statement.
struct Segment {
    /// Byte offset in the statement.
    start: usize,
    /// 1-based line number in the file.
    line: u32,
}

/// One statement and the physical lines it came from.
struct Ctx<'a> {
    line: &'a [u8],
    segments: &'a [Segment],
}

impl Ctx<'_> {
    /// The place of `s`, a sub-slice of the statement (an empty one for "after the end").
    fn at(&self, s: &[u8]) -> Location {
        let offset = (s.as_ptr() as usize)
            .saturating_sub(self.line.as_ptr() as usize)
            .min(self.line.len());
        // The joining space before a continued line belongs to the line before (it stands
        // where its backslash was).
        let seg = self
            .segments
            .iter()
            .rev()
            .find(|g| g.start <= offset)
            .unwrap_or(&self.segments[0]);
        Location::Text {
            line: seg.line,
            col: u32::try_from(offset - seg.start + 1).unwrap_or(u32::MAX),
        }
    }

    fn skip(&self, s: &[u8], reason: String) -> Skip {
        Skip {
            at: self.at(s),
            reason,
        }
    }
}

/// Why one statement was skipped: becomes a warning.
struct Skip {
    at: Location,
    reason: String,
}

/// Which material the properties being read belong to.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    /// No `newmtl` yet: each property is skipped with a warning.
    BeforeFirst,
    /// The last material in `data.materials`.
    Material,
    /// After a `newmtl` without a name: properties are skipped silently (the `newmtl` warned).
    Nameless,
}

struct Reader {
    data: MtlData,
    /// `Tr` of the current material, applied as `d = 1 - Tr` at its end unless it has `d`.
    tr: Option<f32>,
    block: Block,
}

/// One parsed property, applied to the material only once the whole statement has parsed.
enum Property {
    Color(ColorSlot, Rgb),
    Shininess(f32),
    Ior(f32),
    Dissolve(f32),
    Transparency(f32),
    Illum(u32),
    Map(TextureMap),
}

#[derive(Clone, Copy)]
enum ColorSlot {
    Ambient,
    Diffuse,
    Specular,
    Emission,
    TransmissionFilter,
}

impl Reader {
    fn finish_material(&mut self) {
        let tr = self.tr.take();
        if self.block != Block::Material {
            return;
        }
        if let (Some(m), Some(t)) = (self.data.materials.last_mut(), tr) {
            if m.dissolve.is_none() {
                m.dissolve = Some(1.0 - t);
            }
        }
    }

    fn statement(&mut self, ctx: &Ctx<'_>) {
        let (kw, rest) = split_token(ctx.line);
        if kw.is_empty() || kw[0] == b'#' {
            return;
        }
        if kw == b"newmtl" {
            self.finish_material();
            let name = trim_ws(strip_comment(rest));
            if name.is_empty() {
                let (tok, _) = split_token(strip_comment(rest));
                self.data.warn(
                    ctx.at(tok),
                    format!(
                        "expected a material name after 'newmtl', found {}; the properties \
                         up to the next 'newmtl' are skipped",
                        found(tok)
                    ),
                );
                self.block = Block::Nameless;
            } else {
                self.data.materials.push(MtlMaterial {
                    name: String::from_utf8_lossy(name).into_owned(),
                    ..MtlMaterial::default()
                });
                self.block = Block::Material;
            }
            return;
        }
        let known = matches!(
            kw,
            b"Ka" | b"Kd" | b"Ks" | b"Ke" | b"Tf" | b"Ns" | b"Ni" | b"d" | b"Tr" | b"illum"
        ) || map_kind(kw).is_some();
        if !known {
            self.data.warn(
                ctx.at(kw),
                format!(
                    "unknown statement {} skipped",
                    found(&kw[..kw.len().min(32)])
                ),
            );
            return;
        }
        match self.block {
            Block::BeforeFirst => {
                self.data.warn(
                    ctx.at(kw),
                    format!(
                        "'{}' before any 'newmtl': skipped",
                        String::from_utf8_lossy(kw)
                    ),
                );
                return;
            }
            Block::Nameless => return,
            Block::Material => {}
        }
        match property(ctx, kw, rest) {
            Ok(p) => self.apply(p),
            Err(s) => self
                .data
                .warn(s.at, format!("{}; statement skipped", s.reason)),
        }
    }

    fn apply(&mut self, p: Property) {
        let Some(m) = self.data.materials.last_mut() else {
            return;
        };
        match p {
            Property::Color(slot, c) => match slot {
                ColorSlot::Ambient => m.ambient = Some(c),
                ColorSlot::Diffuse => m.diffuse = Some(c),
                ColorSlot::Specular => m.specular = Some(c),
                ColorSlot::Emission => m.emission = Some(c),
                ColorSlot::TransmissionFilter => m.transmission_filter = Some(c),
            },
            Property::Shininess(v) => m.shininess = Some(v),
            Property::Ior(v) => m.ior = Some(v),
            Property::Dissolve(v) => m.dissolve = Some(v),
            Property::Transparency(v) => self.tr = Some(v),
            Property::Illum(v) => m.illum = Some(v),
            Property::Map(t) => m.maps.push(t),
        }
    }
}

/// Parses a known property statement: `kw` is its keyword, `rest` what follows it.
fn property(ctx: &Ctx<'_>, kw: &[u8], rest: &[u8]) -> Result<Property, Skip> {
    let slot = match kw {
        b"Ka" => Some(ColorSlot::Ambient),
        b"Kd" => Some(ColorSlot::Diffuse),
        b"Ks" => Some(ColorSlot::Specular),
        b"Ke" => Some(ColorSlot::Emission),
        b"Tf" => Some(ColorSlot::TransmissionFilter),
        _ => None,
    };
    if let Some(slot) = slot {
        let (first, _) = split_token(rest);
        if first == b"spectral" || first == b"xyz" {
            return Err(ctx.skip(
                first,
                format!(
                    "'{}' colours are not supported",
                    String::from_utf8_lossy(first)
                ),
            ));
        }
        return Ok(Property::Color(slot, color(ctx, kw, rest)?));
    }
    Ok(match kw {
        b"Ns" => Property::Shininess(scalar(ctx, kw, rest)?),
        b"Ni" => Property::Ior(scalar(ctx, kw, rest)?),
        b"d" => {
            // `d -halo 0.5`: the halo form keeps the factor.
            let (first, after) = split_token(rest);
            let r = if first == b"-halo" { after } else { rest };
            let what = if first == b"-halo" {
                "'d -halo'"
            } else {
                "'d'"
            };
            let (tok, _) = split_token(r);
            Property::Dissolve(num(ctx, what, tok)?)
        }
        b"Tr" => Property::Transparency(scalar(ctx, kw, rest)?),
        b"illum" => {
            let (tok, _) = split_token(rest);
            let v = parse_i64(tok)
                .and_then(|v| u32::try_from(v).ok())
                .ok_or_else(|| {
                    ctx.skip(
                        tok,
                        format!(
                            "expected an illumination model number (0 or more) after 'illum', \
                             found {}",
                            found(tok)
                        ),
                    )
                })?;
            Property::Illum(v)
        }
        _ => {
            let kind = map_kind(kw).unwrap_or(MapKind::Diffuse);
            Property::Map(texture_map(ctx, kw, kind, rest)?)
        }
    })
}

fn strip_comment(s: &[u8]) -> &[u8] {
    memchr::memchr(b'#', s).map_or(s, |p| &s[..p])
}

fn map_kind(kw: &[u8]) -> Option<MapKind> {
    Some(match kw {
        b"map_Ka" => MapKind::Ambient,
        b"map_Kd" => MapKind::Diffuse,
        b"map_Ks" => MapKind::Specular,
        b"map_Ke" => MapKind::Emission,
        b"map_Ns" => MapKind::Shininess,
        b"map_d" => MapKind::Dissolve,
        b"map_Bump" | b"map_bump" | b"bump" => MapKind::Bump,
        b"norm" | b"map_Kn" => MapKind::Normal,
        b"disp" => MapKind::Displacement,
        b"decal" => MapKind::Decal,
        b"refl" => MapKind::Reflection,
        _ => return None,
    })
}

/// A token for a message: `'tok'` (at most 40 bytes of it), or "the end of the line".
fn found(tok: &[u8]) -> String {
    if tok.is_empty() {
        "the end of the line".into()
    } else {
        format!("'{}'", String::from_utf8_lossy(&tok[..tok.len().min(40)]))
    }
}

fn num(ctx: &Ctx<'_>, what: &str, tok: &[u8]) -> Result<f32, Skip> {
    match parse_f32(tok) {
        Some(v) if v.is_finite() => Ok(v),
        _ => Err(ctx.skip(
            tok,
            format!("expected a number for {what}, found {}", found(tok)),
        )),
    }
}

fn scalar(ctx: &Ctx<'_>, kw: &[u8], rest: &[u8]) -> Result<f32, Skip> {
    let (tok, _) = split_token(rest);
    num(ctx, &format!("'{}'", String::from_utf8_lossy(kw)), tok)
}

/// `r [g b]`: one value means grey.
fn color(ctx: &Ctx<'_>, kw: &[u8], rest: &[u8]) -> Result<Rgb, Skip> {
    let what = format!("'{}'", String::from_utf8_lossy(kw));
    let (a, r1) = split_token(rest);
    let r = num(ctx, &what, a)?;
    let (b, r2) = split_token(r1);
    if b.is_empty() || b[0] == b'#' {
        return Ok(Rgb::splat(r));
    }
    let g = num(ctx, &what, b)?;
    let (c, _) = split_token(r2);
    let bl = num(ctx, &what, c)?;
    Ok(Rgb::new(r, g, bl))
}

fn on_off(ctx: &Ctx<'_>, opt: &[u8], tok: &[u8]) -> Result<bool, Skip> {
    match tok {
        b"on" => Ok(true),
        b"off" => Ok(false),
        _ => Err(ctx.skip(
            tok,
            format!(
                "expected 'on' or 'off' after '{}', found {}",
                String::from_utf8_lossy(opt),
                found(tok)
            ),
        )),
    }
}

/// A word argument (`-colorspace sRGB`, `-type sphere`): any token but the end of the line.
fn word(ctx: &Ctx<'_>, opt: &[u8], tok: &[u8]) -> Result<String, Skip> {
    if tok.is_empty() {
        return Err(ctx.skip(
            tok,
            format!(
                "expected a name after '{}', found the end of the line",
                String::from_utf8_lossy(opt)
            ),
        ));
    }
    Ok(String::from_utf8_lossy(tok).into_owned())
}

/// Up to three numbers `u [v [w]]`; missing ones default to `default`.
fn triple<'a>(
    ctx: &Ctx<'_>,
    opt: &[u8],
    mut rest: &'a [u8],
    default: f32,
) -> Result<([f32; 3], &'a [u8]), Skip> {
    let mut v = [default; 3];
    for (i, slot) in v.iter_mut().enumerate() {
        let (tok, after) = split_token(rest);
        match parse_f32(tok) {
            Some(x) if x.is_finite() => {
                *slot = x;
                rest = after;
            }
            _ if i == 0 => {
                let what = format!("'{}'", String::from_utf8_lossy(opt));
                return Err(ctx.skip(
                    tok,
                    format!("expected a number for {what}, found {}", found(tok)),
                ));
            }
            _ => break,
        }
    }
    Ok((v, rest))
}

/// Parses `[options] file name` after a texture map keyword `kw`.
fn texture_map(
    ctx: &Ctx<'_>,
    kw: &[u8],
    kind: MapKind,
    mut rest: &[u8],
) -> Result<TextureMap, Skip> {
    let mut o = TextureOptions::default();
    loop {
        let (tok, after) = split_token(rest);
        // An option is `-` and a letter; `-0.5.png` or `-` alone start the file name.
        if tok.len() < 2 || tok[0] != b'-' || tok[1].is_ascii_digit() {
            break;
        }
        let (arg, after_arg) = split_token(after);
        rest = after_arg;
        match tok {
            b"-blendu" => o.blend_u = Some(on_off(ctx, tok, arg)?),
            b"-blendv" => o.blend_v = Some(on_off(ctx, tok, arg)?),
            b"-cc" => o.color_correction = Some(on_off(ctx, tok, arg)?),
            b"-clamp" => o.clamp = Some(on_off(ctx, tok, arg)?),
            b"-bm" => o.bump_multiplier = Some(num(ctx, "'-bm'", arg)?),
            b"-boost" => o.boost = Some(num(ctx, "'-boost'", arg)?),
            b"-colorspace" => o.colorspace = Some(word(ctx, tok, arg)?),
            b"-type" => o.map_type = Some(word(ctx, tok, arg)?),
            b"-imfchan" => {
                o.channel = match arg {
                    [c @ (b'r' | b'g' | b'b' | b'm' | b'l' | b'z')] => Some(char::from(*c)),
                    _ => {
                        return Err(ctx.skip(
                            arg,
                            format!(
                                "expected one of r g b m l z after '-imfchan', found {}",
                                found(arg)
                            ),
                        ))
                    }
                }
            }
            b"-mm" => {
                let base = num(ctx, "'-mm' base", arg)?;
                let (g, a2) = split_token(after_arg);
                let gain = num(ctx, "'-mm' gain", g)?;
                rest = a2;
                o.range = Some((base, gain));
            }
            b"-o" | b"-s" | b"-t" => {
                let default = if tok == b"-s" { 1.0 } else { 0.0 };
                let (v, r) = triple(ctx, tok, after, default)?;
                rest = r;
                match tok {
                    b"-o" => o.offset = Some(v),
                    b"-s" => o.scale = Some(v),
                    _ => o.turbulence = Some(v),
                }
            }
            b"-texres" => {
                o.resolution = Some(
                    parse_i64(arg)
                        .and_then(|v| u32::try_from(v).ok())
                        .ok_or_else(|| {
                            ctx.skip(
                                arg,
                                format!(
                                    "expected a resolution (0 or more) after '-texres', found {}",
                                    found(arg)
                                ),
                            )
                        })?,
                );
            }
            _ => {
                return Err(ctx.skip(
                    tok,
                    format!(
                        "unknown texture option {} (its arguments are unknown)",
                        found(&tok[..tok.len().min(32)])
                    ),
                ));
            }
        }
    }
    let path = trim_ws(rest);
    if path.is_empty() {
        return Err(ctx.skip(
            &rest[rest.len()..],
            format!(
                "expected a texture file name after '{}', found the end of the line",
                String::from_utf8_lossy(kw)
            ),
        ));
    }
    Ok(TextureMap {
        kind,
        path: String::from_utf8_lossy(path).into_owned(),
        options: o,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(line: u32, col: u32) -> Location {
        Location::Text { line, col }
    }

    /// The warnings as `(line:col, message)` strings, for compact comparisons.
    fn warnings(d: &MtlData) -> Vec<String> {
        d.warnings
            .iter()
            .map(|(at, m)| format!("{at}: {m}"))
            .collect()
    }

    #[test]
    fn reads_materials_and_maps() {
        let src =
            b"# test\nnewmtl red\nKa 0 0 0\nKd 1 0 0\r\nKs 0.5\nNs 10\nNi 1.5\nTr 0.25\nillum 2\n\
map_Kd -s 2 2 -o 0.5 -clamp on tex/red wall.png\nbump -bm 0.3 -imfchan l bump.png\n\
newmtl glass\nd 0.1\nTr 0.5\nKe 1 \\\n 2 3\nnorm n.png\nmap_d -mm 0.1 0.9 a.png\nfoo bar\n";
        let d = read_mtl(src).unwrap();
        assert_eq!(d.materials.len(), 2);
        let r = &d.materials[0];
        assert_eq!(r.name, "red");
        assert_eq!(r.ambient, Some(Rgb::splat(0.0)));
        assert_eq!(r.diffuse, Some(Rgb::new(1.0, 0.0, 0.0)));
        assert_eq!(r.specular, Some(Rgb::splat(0.5)));
        assert_eq!(r.shininess, Some(10.0));
        assert_eq!(r.ior, Some(1.5));
        assert_eq!(r.dissolve, Some(0.75));
        assert_eq!(r.illum, Some(2));
        assert_eq!(r.maps[0].kind, MapKind::Diffuse);
        assert_eq!(r.maps[0].path, "tex/red wall.png");
        assert_eq!(r.maps[0].options.scale, Some([2.0, 2.0, 1.0]));
        assert_eq!(r.maps[0].options.offset, Some([0.5, 0.0, 0.0]));
        assert_eq!(r.maps[0].options.clamp, Some(true));
        assert_eq!(r.maps[1].kind, MapKind::Bump);
        assert_eq!(r.maps[1].options.bump_multiplier, Some(0.3));
        assert_eq!(r.maps[1].options.channel, Some('l'));
        let g = &d.materials[1];
        assert_eq!(g.name, "glass");
        // An explicit `d` wins over `Tr`.
        assert_eq!(g.dissolve, Some(0.1));
        assert_eq!(g.emission, Some(Rgb::new(1.0, 2.0, 3.0)));
        assert_eq!(g.maps[0].kind, MapKind::Normal);
        assert_eq!(g.maps[1].options.range, Some((0.1, 0.9)));
        assert_eq!(warnings(&d), ["19:1: unknown statement 'foo' skipped"]);
        assert_eq!(d.warning_count, 1);
    }

    #[test]
    fn colorspace_option_is_accepted() {
        let src = b"newmtl m\n\
map_Kd -colorspace sRGB t.png\n\
map_Bump -bm 0.5 -imfchan z -colorspace Linear b.png\n\
refl -type cube_top -blendu on -blendv off -boost 1.5 -cc on -texres 512 -t 0.1 0.2 -mm 0 1 env.png\n\
map_d -imfchan m a.png\n";
        let d = read_mtl(src).unwrap();
        assert_eq!(warnings(&d), Vec::<String>::new());
        assert_eq!(d.warning_count, 0);
        let maps = &d.materials[0].maps;
        assert_eq!(maps.len(), 4);
        assert_eq!(maps[0].kind, MapKind::Diffuse);
        assert_eq!(maps[0].path, "t.png");
        assert_eq!(maps[0].options.colorspace.as_deref(), Some("sRGB"));
        assert_eq!(maps[1].kind, MapKind::Bump);
        assert_eq!(maps[1].path, "b.png");
        assert_eq!(maps[1].options.bump_multiplier, Some(0.5));
        assert_eq!(maps[1].options.channel, Some('z'));
        assert_eq!(maps[1].options.colorspace.as_deref(), Some("Linear"));
        let o = &maps[2].options;
        assert_eq!(maps[2].kind, MapKind::Reflection);
        assert_eq!(maps[2].path, "env.png");
        assert_eq!(o.map_type.as_deref(), Some("cube_top"));
        assert_eq!((o.blend_u, o.blend_v), (Some(true), Some(false)));
        assert_eq!(o.boost, Some(1.5));
        assert_eq!(o.color_correction, Some(true));
        assert_eq!(o.resolution, Some(512));
        assert_eq!(o.turbulence, Some([0.1, 0.2, 0.0]));
        assert_eq!(o.range, Some((0.0, 1.0)));
        assert_eq!(o.colorspace, None);
        assert_eq!(maps[3].options.channel, Some('m'));
    }

    #[test]
    fn bad_statement_is_skipped_with_a_warning_not_the_library() {
        let src = b"newmtl a\n\
Kd 1 x 0\n\
map_Kd -clamp maybe x.png\n\
map_Kd -s 1\n\
illum -1\n\
Ks 0.5\n\
map_Ks ok.png\n\
newmtl b\n\
Kd 0 1 \\\n y 0\n\
Kd 0 0 1\n\
Ns 1e99\n";
        let d = read_mtl(src).unwrap();
        let names: Vec<&str> = d.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        let a = &d.materials[0];
        // The bad statements changed nothing; the good ones around them all count.
        assert_eq!(a.diffuse, None);
        assert_eq!(a.illum, None);
        assert_eq!(a.specular, Some(Rgb::splat(0.5)));
        assert_eq!(a.maps.len(), 1);
        assert_eq!(
            (a.maps[0].kind, a.maps[0].path.as_str()),
            (MapKind::Specular, "ok.png")
        );
        let b = &d.materials[1];
        assert_eq!(b.diffuse, Some(Rgb::new(0.0, 0.0, 1.0)));
        assert_eq!(b.shininess, None);
        assert_eq!(
            warnings(&d),
            [
                "2:6: expected a number for 'Kd', found 'x'; statement skipped",
                "3:15: expected 'on' or 'off' after '-clamp', found 'maybe'; statement skipped",
                "4:12: expected a texture file name after 'map_Kd', found the end of the line; \
                 statement skipped",
                "5:7: expected an illumination model number (0 or more) after 'illum', found \
                 '-1'; statement skipped",
                // On the continued line, the place is on the physical line of the token.
                "10:2: expected a number for 'Kd', found 'y'; statement skipped",
                "12:4: expected a number for 'Ns', found '1e99'; statement skipped",
            ]
        );
        assert_eq!(d.warning_count, 6);
    }

    #[test]
    fn property_before_newmtl_is_a_warning() {
        let d = read_mtl(b"# header\nKd 1 1 1\nmap_Kd t.png\nnewmtl m\nKd 0.5 0.5 0.5\n").unwrap();
        assert_eq!(
            warnings(&d),
            [
                "2:1: 'Kd' before any 'newmtl': skipped",
                "3:1: 'map_Kd' before any 'newmtl': skipped",
            ]
        );
        assert_eq!(d.materials.len(), 1);
        assert_eq!(d.materials[0].name, "m");
        assert_eq!(d.materials[0].diffuse, Some(Rgb::splat(0.5)));
        assert!(d.materials[0].maps.is_empty());
    }

    #[test]
    fn newmtl_without_a_name_skips_its_block_with_one_warning() {
        let src = b"newmtl a\nTr 0.5\nnewmtl   # no name\nKd 1 0 0\nmap_Kd x.png\nfoo\n\
newmtl b\nKd 0 1 0\n";
        let d = read_mtl(src).unwrap();
        let names: Vec<&str> = d.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        // `a` ends at the nameless `newmtl`: its `Tr` applies, the skipped block's `Kd` does not.
        assert_eq!(d.materials[0].dissolve, Some(0.5));
        assert_eq!(d.materials[0].diffuse, None);
        assert!(d.materials[0].maps.is_empty());
        assert_eq!(d.materials[1].diffuse, Some(Rgb::new(0.0, 1.0, 0.0)));
        assert_eq!(
            warnings(&d),
            [
                "3:10: expected a material name after 'newmtl', found the end of the line; the \
                 properties up to the next 'newmtl' are skipped",
                "6:1: unknown statement 'foo' skipped",
            ]
        );
    }

    #[test]
    fn missing_option_arguments_warn() {
        let src = b"newmtl m\n\
map_Kd -o\n\
map_Kd -mm 0.5 t.png\n\
map_Kd -clamp\n\
map_Kd -colorspace\n\
map_Ks -imfchan\n\
refl -type\n\
d -halo\n\
map_Kd -texres x t.png\n\
map_Kd -s 2 ok.png\n\
Kd\n";
        let d = read_mtl(src).unwrap();
        assert_eq!(
            warnings(&d),
            [
                "2:10: expected a number for '-o', found the end of the line; statement skipped",
                "3:16: expected a number for '-mm' gain, found 't.png'; statement skipped",
                "4:14: expected 'on' or 'off' after '-clamp', found the end of the line; \
                 statement skipped",
                "5:19: expected a name after '-colorspace', found the end of the line; statement \
                 skipped",
                "6:16: expected one of r g b m l z after '-imfchan', found the end of the line; \
                 statement skipped",
                "7:11: expected a name after '-type', found the end of the line; statement \
                 skipped",
                "8:8: expected a number for 'd -halo', found the end of the line; statement \
                 skipped",
                "9:16: expected a resolution (0 or more) after '-texres', found 'x'; statement \
                 skipped",
                "11:3: expected a number for 'Kd', found the end of the line; statement skipped",
            ]
        );
        let m = &d.materials[0];
        assert_eq!(m.dissolve, None);
        assert_eq!(m.diffuse, None);
        assert_eq!(m.maps.len(), 1);
        assert_eq!(m.maps[0].path, "ok.png");
        assert_eq!(m.maps[0].options.scale, Some([2.0, 1.0, 1.0]));
    }

    #[test]
    fn unknown_option_skips_statement() {
        let src = b"newmtl m\nmap_Kd -foo 1 2 t.png\nmap_Kd -blendu off real.png\n";
        let d = read_mtl(src).unwrap();
        assert_eq!(
            warnings(&d),
            ["2:8: unknown texture option '-foo' (its arguments are unknown); statement skipped"]
        );
        let maps = &d.materials[0].maps;
        assert_eq!(maps.len(), 1);
        assert_eq!(maps[0].path, "real.png");
        assert_eq!(maps[0].options.blend_u, Some(false));
    }

    #[test]
    fn warnings_are_capped_per_file() {
        let mut src = b"newmtl m\n".to_vec();
        for i in 0..150 {
            src.extend_from_slice(format!("bogus{i} 1\n").as_bytes());
        }
        src.extend_from_slice(b"Kd 1 0 0\n");
        let d = read_mtl(&src).unwrap();
        assert_eq!(d.warning_count, 150);
        assert_eq!(d.warnings.len(), MAX_WARNINGS);
        assert_eq!(
            d.warnings[0],
            (at(2, 1), "unknown statement 'bogus0' skipped".to_string())
        );
        assert_eq!(
            d.warnings[MAX_WARNINGS - 1],
            (
                at(101, 1),
                "unknown statement 'bogus99' skipped".to_string()
            )
        );
        // Reading goes on after the cap.
        assert_eq!(d.materials[0].diffuse, Some(Rgb::new(1.0, 0.0, 0.0)));
        // The count is per file: another read starts from zero.
        assert_eq!(read_mtl(b"newmtl n\nbogus\n").unwrap().warning_count, 1);
    }

    #[test]
    fn byte_order_mark_is_skipped() {
        let d = read_mtl(b"\xEF\xBB\xBFnewmtl first\nKd 1 0 0\n").unwrap();
        assert_eq!(warnings(&d), Vec::<String>::new());
        assert_eq!(d.materials.len(), 1);
        assert_eq!(d.materials[0].name, "first");
        assert_eq!(d.materials[0].diffuse, Some(Rgb::new(1.0, 0.0, 0.0)));
        // Columns on line 1 count from the first byte after the mark.
        let d = read_mtl(b"\xEF\xBB\xBFKd 1 x\nnewmtl m\n").unwrap();
        assert_eq!(warnings(&d), ["1:1: 'Kd' before any 'newmtl': skipped"]);
        let d = read_mtl(b"\xEF\xBB\xBFnewmtl m\nKd 1 x 0\n").unwrap();
        assert_eq!(
            warnings(&d),
            ["2:6: expected a number for 'Kd', found 'x'; statement skipped"]
        );
        // Only at the very start: a mark elsewhere is part of a statement.
        let d = read_mtl(b"newmtl m\n\xEF\xBB\xBFKd 1 0 0\n").unwrap();
        assert_eq!(d.materials[0].diffuse, None);
        assert_eq!(
            warnings(&d),
            ["2:1: unknown statement '\u{feff}Kd' skipped"]
        );
    }

    #[test]
    fn nul_byte_is_an_error() {
        let e = read_mtl(b"newmtl a\nKd 1\x00 0 0\n").unwrap_err();
        assert_eq!(e, MtlError::NotText { at: at(2, 5) });
        assert_eq!(
            e.to_string(),
            "2:5: found a NUL byte: this is a binary file, not an MTL text file"
        );
        let e = read_mtl(b"\xEF\xBB\xBF\x00").unwrap_err();
        assert_eq!(e, MtlError::NotText { at: at(1, 1) });
        // Empty data is an empty library, not an error.
        assert_eq!(read_mtl(b"").unwrap(), MtlData::default());
    }

    #[test]
    fn corpus_mtl_files_parse() {
        let Some(dir) = luxel_testkit::shared_data("meshes") else {
            return;
        };
        for name in ["cube.mtl", "cornell_box.mtl"] {
            let bytes = std::fs::read(dir.join(name)).unwrap();
            let d = read_mtl(&bytes).unwrap();
            assert_eq!(d.materials.len(), 5, "{name}");
            assert_eq!(warnings(&d), Vec::<String>::new(), "{name}");
            assert_eq!(d.warning_count, 0, "{name}");
            let light = d.materials.iter().find(|m| m.name == "light").unwrap();
            assert_eq!(light.ambient, Some(Rgb::splat(20.0)));
        }
    }
}
