//! Wavefront MTL material libraries: [`read_mtl`].
//!
//! Supported statements: `newmtl`, `Ka`, `Kd`, `Ks`, `Ke`, `Tf`, `Ns`, `Ni`, `d`, `Tr`
//! (stored as `d = 1 - Tr` unless `d` is given), `illum`, and the texture maps `map_Ka`,
//! `map_Kd`, `map_Ks`, `map_Ke`, `map_Ns`, `map_d`, `map_Bump`, `bump`, `norm`, `disp`,
//! `decal`, `refl` with their options (`-blendu`, `-blendv`, `-bm`, `-boost`, `-cc`, `-clamp`,
//! `-imfchan`, `-mm`, `-o`, `-s`, `-t`, `-texres`, `-type`). Colour statements in the
//! `spectral` or `xyz` forms are skipped with a warning. Any other statement is skipped with
//! a warning.

use crate::error::Location;
use crate::text::{parse_f32, parse_i64, split_token, trim_ws};
use luxel_math::Rgb;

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
    /// `map_Bump` or `bump`.
    Bump,
    /// `norm` (tangent-space normal map).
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
    /// `-imfchan r|g|b|m|l|z`: the channel of a scalar map.
    pub channel: Option<char>,
    /// `-mm base gain`.
    pub range: Option<(f32, f32)>,
    /// `-o u [v [w]]`: origin offset.
    pub offset: Option<[f32; 3]>,
    /// `-s u [v [w]]`: scale.
    pub scale: Option<[f32; 3]>,
    /// `-t u [v [w]]`: turbulence.
    pub turbulence: Option<[f32; 3]>,
    /// `-texres resolution`.
    pub resolution: Option<u32>,
    /// `-type sphere|cube_top|...` (reflection maps).
    pub map_type: Option<String>,
}

/// Why an MTL file could not be read. `Display` starts with `line:col`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum MtlError {
    /// A statement could not be parsed.
    #[error("{at}: {message}")]
    Syntax {
        /// Where.
        at: Location,
        /// What was expected and what was found.
        message: String,
    },
    /// A material property appears before any `newmtl`.
    #[error("{at}: '{statement}' before any 'newmtl'")]
    NoMaterial {
        /// Where.
        at: Location,
        /// The statement's keyword.
        statement: String,
    },
}

/// What [`read_mtl`] returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlData {
    /// Materials in file order.
    pub materials: Vec<MtlMaterial>,
    /// Statements that were skipped, each as `(place, message)`.
    pub warnings: Vec<(Location, String)>,
}

/// Parses an MTL file from memory.
///
/// # Errors
/// A malformed number or option, a missing argument, or a property before `newmtl`, with its
/// line and column. Unknown statements are warnings, not errors.
pub fn read_mtl(bytes: &[u8]) -> Result<MtlData, MtlError> {
    let mut data = MtlData::default();
    let mut tr: Option<f32> = None;
    let mut line_no = 0u32;
    let mut pos = 0usize;
    let mut joined: Vec<u8> = Vec::new();
    while pos < bytes.len() {
        line_no += 1;
        let nl = memchr::memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |p| pos + p);
        let start = pos;
        let mut line = bytes[pos..nl]
            .strip_suffix(b"\r")
            .unwrap_or(&bytes[pos..nl]);
        pos = nl + 1;
        let first_line = line_no;
        if line.last() == Some(&b'\\') {
            joined.clear();
            joined.extend_from_slice(&line[..line.len() - 1]);
            while pos < bytes.len() {
                line_no += 1;
                let nl2 = memchr::memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |p| pos + p);
                let next = bytes[pos..nl2]
                    .strip_suffix(b"\r")
                    .unwrap_or(&bytes[pos..nl2]);
                pos = nl2 + 1;
                joined.push(b' ');
                if let Some(n) = next.strip_suffix(b"\\") {
                    joined.extend_from_slice(n);
                } else {
                    joined.extend_from_slice(next);
                    break;
                }
            }
            line = &joined;
        }
        let ctx = Ctx {
            line,
            line_no: first_line,
            joined: line.as_ptr() != bytes[start..].as_ptr(),
        };
        statement(&mut data, &mut tr, &ctx)?;
    }
    finish_material(&mut data, &mut tr);
    Ok(data)
}

struct Ctx<'a> {
    line: &'a [u8],
    line_no: u32,
    joined: bool,
}

impl Ctx<'_> {
    fn at(&self, s: &[u8]) -> Location {
        let col = if self.joined {
            1
        } else {
            (s.as_ptr() as usize).saturating_sub(self.line.as_ptr() as usize) + 1
        };
        Location::Text {
            line: self.line_no,
            col: u32::try_from(col).unwrap_or(u32::MAX),
        }
    }

    fn err(&self, s: &[u8], message: String) -> MtlError {
        MtlError::Syntax {
            at: self.at(s),
            message,
        }
    }
}

fn finish_material(data: &mut MtlData, tr: &mut Option<f32>) {
    if let (Some(m), Some(t)) = (data.materials.last_mut(), tr.take()) {
        if m.dissolve.is_none() {
            m.dissolve = Some(1.0 - t);
        }
    }
}

fn statement(data: &mut MtlData, tr: &mut Option<f32>, ctx: &Ctx<'_>) -> Result<(), MtlError> {
    let (kw, rest) = split_token(ctx.line);
    if kw.is_empty() || kw[0] == b'#' {
        return Ok(());
    }
    if kw == b"newmtl" {
        finish_material(data, tr);
        let name = trim_ws(strip_comment(rest));
        if name.is_empty() {
            return Err(ctx.err(rest, "expected a material name after 'newmtl'".into()));
        }
        data.materials.push(MtlMaterial {
            name: String::from_utf8_lossy(name).into_owned(),
            ..MtlMaterial::default()
        });
        return Ok(());
    }
    let known = matches!(
        kw,
        b"Ka" | b"Kd" | b"Ks" | b"Ke" | b"Tf" | b"Ns" | b"Ni" | b"d" | b"Tr" | b"illum"
    ) || map_kind(kw).is_some();
    if !known {
        data.warnings.push((
            ctx.at(kw),
            format!(
                "unknown statement '{}' skipped",
                String::from_utf8_lossy(&kw[..kw.len().min(32)])
            ),
        ));
        return Ok(());
    }
    let Some(m) = data.materials.last_mut() else {
        return Err(MtlError::NoMaterial {
            at: ctx.at(kw),
            statement: String::from_utf8_lossy(kw).into_owned(),
        });
    };
    match kw {
        b"Ka" | b"Kd" | b"Ks" | b"Ke" | b"Tf" => {
            let (first, _) = split_token(rest);
            if first == b"spectral" || first == b"xyz" {
                data.warnings.push((
                    ctx.at(first),
                    format!(
                        "'{}' colours are not supported; statement skipped",
                        String::from_utf8_lossy(first)
                    ),
                ));
                return Ok(());
            }
            let c = color(ctx, kw, rest)?;
            match kw {
                b"Ka" => m.ambient = Some(c),
                b"Kd" => m.diffuse = Some(c),
                b"Ks" => m.specular = Some(c),
                b"Ke" => m.emission = Some(c),
                _ => m.transmission_filter = Some(c),
            }
        }
        b"Ns" => m.shininess = Some(scalar(ctx, kw, rest)?),
        b"Ni" => m.ior = Some(scalar(ctx, kw, rest)?),
        b"d" => {
            // `d -halo 0.5`: the halo form keeps the factor.
            let (first, after) = split_token(rest);
            let r = if first == b"-halo" { after } else { rest };
            m.dissolve = Some(scalar(ctx, kw, r)?);
        }
        b"Tr" => *tr = Some(scalar(ctx, kw, rest)?),
        b"illum" => {
            let (tok, _) = split_token(rest);
            let v = parse_i64(tok)
                .and_then(|v| u32::try_from(v).ok())
                .ok_or_else(|| {
                    ctx.err(
                        tok,
                        format!(
                            "expected an illumination model number after 'illum', found '{}'",
                            String::from_utf8_lossy(tok)
                        ),
                    )
                })?;
            m.illum = Some(v);
        }
        _ => {
            let kind = map_kind(kw).unwrap_or(MapKind::Diffuse);
            m.maps.push(texture_map(ctx, kind, rest)?);
        }
    }
    Ok(())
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

fn num(ctx: &Ctx<'_>, what: &str, tok: &[u8]) -> Result<f32, MtlError> {
    match parse_f32(tok) {
        Some(v) if v.is_finite() => Ok(v),
        _ if tok.is_empty() => Err(ctx.err(
            tok,
            format!("expected a number for {what}, found the end of the line"),
        )),
        _ => Err(ctx.err(
            tok,
            format!(
                "expected a number for {what}, found '{}'",
                String::from_utf8_lossy(&tok[..tok.len().min(40)])
            ),
        )),
    }
}

fn scalar(ctx: &Ctx<'_>, kw: &[u8], rest: &[u8]) -> Result<f32, MtlError> {
    let (tok, _) = split_token(rest);
    num(ctx, &format!("'{}'", String::from_utf8_lossy(kw)), tok)
}

/// `r [g b]`: one value means grey.
fn color(ctx: &Ctx<'_>, kw: &[u8], rest: &[u8]) -> Result<Rgb, MtlError> {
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

fn on_off(ctx: &Ctx<'_>, opt: &[u8], tok: &[u8]) -> Result<bool, MtlError> {
    match tok {
        b"on" => Ok(true),
        b"off" => Ok(false),
        _ => Err(ctx.err(
            tok,
            format!(
                "expected 'on' or 'off' after '{}', found '{}'",
                String::from_utf8_lossy(opt),
                String::from_utf8_lossy(tok)
            ),
        )),
    }
}

/// Up to three numbers `u [v [w]]`; missing ones default to `default`.
fn triple<'a>(
    ctx: &Ctx<'_>,
    opt: &[u8],
    mut rest: &'a [u8],
    default: f32,
) -> Result<([f32; 3], &'a [u8]), MtlError> {
    let what = format!("'{}'", String::from_utf8_lossy(opt));
    let mut v = [default; 3];
    for (i, slot) in v.iter_mut().enumerate() {
        let (tok, after) = split_token(rest);
        match parse_f32(tok) {
            Some(x) if x.is_finite() => {
                *slot = x;
                rest = after;
            }
            _ if i == 0 => {
                return Err(ctx.err(
                    tok,
                    format!(
                        "expected a number for {what}, found '{}'",
                        String::from_utf8_lossy(tok)
                    ),
                ))
            }
            _ => break,
        }
    }
    Ok((v, rest))
}

fn texture_map(ctx: &Ctx<'_>, kind: MapKind, mut rest: &[u8]) -> Result<TextureMap, MtlError> {
    let mut o = TextureOptions::default();
    loop {
        let (tok, after) = split_token(rest);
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
            b"-imfchan" => {
                o.channel = match arg {
                    [c @ (b'r' | b'g' | b'b' | b'm' | b'l' | b'z')] => Some(char::from(*c)),
                    _ => {
                        return Err(ctx.err(
                            arg,
                            format!(
                                "expected one of r g b m l z after '-imfchan', found '{}'",
                                String::from_utf8_lossy(arg)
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
                            ctx.err(
                                arg,
                                format!(
                                    "expected a resolution after '-texres', found '{}'",
                                    String::from_utf8_lossy(arg)
                                ),
                            )
                        })?,
                );
            }
            b"-type" => o.map_type = Some(String::from_utf8_lossy(arg).into_owned()),
            _ => {
                return Err(ctx.err(
                    tok,
                    format!(
                        "unknown texture option '{}'",
                        String::from_utf8_lossy(&tok[..tok.len().min(32)])
                    ),
                ));
            }
        }
    }
    let path = trim_ws(rest);
    if path.is_empty() {
        return Err(ctx.err(rest, "expected a texture file name".into()));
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
        // An explicit `d` wins over `Tr`.
        assert_eq!(g.dissolve, Some(0.1));
        assert_eq!(g.emission, Some(Rgb::new(1.0, 2.0, 3.0)));
        assert_eq!(g.maps[0].kind, MapKind::Normal);
        assert_eq!(g.maps[1].options.range, Some((0.1, 0.9)));
        assert_eq!(d.warnings.len(), 1);
        assert_eq!(d.warnings[0].0, Location::Text { line: 19, col: 1 });
    }

    #[test]
    fn errors_carry_line_and_column() {
        let e = read_mtl(b"newmtl a\nKd 1 x 0\n").unwrap_err();
        assert_eq!(e.to_string(), "2:6: expected a number for 'Kd', found 'x'");
        let e = read_mtl(b"Kd 1 1 1\n").unwrap_err();
        assert_eq!(
            e,
            MtlError::NoMaterial {
                at: Location::Text { line: 1, col: 1 },
                statement: "Kd".into()
            }
        );
        let e = read_mtl(b"newmtl a\nmap_Kd -clamp maybe x.png\n").unwrap_err();
        assert!(
            e.to_string().starts_with("2:15: expected 'on' or 'off'"),
            "{e}"
        );
        let e = read_mtl(b"newmtl a\nmap_Kd -s 1\n").unwrap_err();
        assert!(
            e.to_string().contains("expected a texture file name"),
            "{e}"
        );
        assert!(read_mtl(b"newmtl\n").is_err());
        assert!(read_mtl(b"newmtl a\nillum -1\n").is_err());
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
            assert!(d.warnings.is_empty());
            let light = d.materials.iter().find(|m| m.name == "light").unwrap();
            assert_eq!(light.ambient, Some(Rgb::splat(20.0)));
        }
    }
}
