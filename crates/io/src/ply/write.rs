//! The PLY writer.

use std::borrow::Cow;
use std::io::{BufWriter, Write};

use luxel_geometry::unify::{corner_attributes_are_unified, unify_corner_attributes};
use luxel_geometry::PolyMesh;
use luxel_math::{Normal3, Point2, Point3, Rgb};

use super::PlyWriteError;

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

/// What one vertex record holds: the attributes, each one value per vertex.
struct VertexFields<'m> {
    positions: &'m [Point3],
    normals: Option<&'m [Normal3]>,
    uvs: Option<&'m [Point2]>,
    colors: Option<&'m [Rgb]>,
    alphas: Option<&'m [f32]>,
    uchar: bool,
}

fn quantise(c: f32) -> u8 {
    // Values are finite (a mesh holds no NaN); clamped to [0, 1], times 255 fits a u8.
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
/// ranges and material libraries have no place in PLY and are dropped
/// ([`crate::mesh_file::unsupported_by`] lists what a mesh would lose).
///
/// The output is buffered internally; pass `&mut file` or `&mut vec` to keep ownership.
///
/// # Errors
/// [`PlyWriteError::TooLarge`] if splitting seams would exceed the index range (nothing is
/// written), [`PlyWriteError::Io`] if writing fails.
pub fn write_ply<W: Write>(
    mesh: &PolyMesh,
    out: W,
    options: &PlyWriteOptions,
) -> Result<(), PlyWriteError> {
    let mesh: Cow<'_, PolyMesh> = if corner_attributes_are_unified(mesh) {
        Cow::Borrowed(mesh)
    } else {
        Cow::Owned(unify_corner_attributes(mesh)?)
    };
    let m = mesh.as_ref();
    let np = m.num_vertices();
    let fields = VertexFields {
        positions: m.positions(),
        normals: m.normals().per_vertex(),
        uvs: m.uvs().per_vertex(),
        colors: m.colors(),
        alphas: m.alphas(),
        uchar: options.color_type == PlyColorType::Uchar,
    };
    let wide_counts = m.face_starts().windows(2).any(|w| w[1] - w[0] > 255);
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
    if fields.normals.is_some() {
        writeln!(w, "property float nx\nproperty float ny\nproperty float nz")?;
    }
    if fields.uvs.is_some() {
        writeln!(w, "property float u\nproperty float v")?;
    }
    let color = if fields.uchar { "uchar" } else { "float" };
    if fields.colors.is_some() {
        writeln!(
            w,
            "property {color} red\nproperty {color} green\nproperty {color} blue"
        )?;
    }
    if fields.alphas.is_some() {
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
        PlyFormat::Ascii => write_ascii_body(&mut w, &fields, m)?,
        PlyFormat::BinaryLittleEndian => {
            write_binary_body::<false, _>(&mut w, &fields, m, wide_counts)?;
        }
        PlyFormat::BinaryBigEndian => {
            write_binary_body::<true, _>(&mut w, &fields, m, wide_counts)?;
        }
    }
    w.flush()?;
    Ok(())
}

fn write_ascii_body<W: Write>(
    w: &mut W,
    f: &VertexFields<'_>,
    m: &PolyMesh,
) -> std::io::Result<()> {
    for (v, p) in f.positions.iter().enumerate() {
        // `{}` on f32 prints the shortest decimal that parses back to the same bits.
        write!(w, "{} {} {}", p.x, p.y, p.z)?;
        if let Some(n) = f.normals {
            let n = n[v];
            write!(w, " {} {} {}", n.x, n.y, n.z)?;
        }
        if let Some(t) = f.uvs {
            let t = t[v];
            write!(w, " {} {}", t.x, t.y)?;
        }
        if let Some(c) = f.colors {
            let c = c[v];
            if f.uchar {
                write!(w, " {} {} {}", quantise(c.r), quantise(c.g), quantise(c.b))?;
            } else {
                write!(w, " {} {} {}", c.r, c.g, c.b)?;
            }
        }
        if let Some(a) = f.alphas {
            let a = a[v];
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
    m: &PolyMesh,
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
    let mut buf = Vec::with_capacity(1 << 16);
    for (v, p) in f.positions.iter().enumerate() {
        put::<BIG>(&mut buf, p.x);
        put::<BIG>(&mut buf, p.y);
        put::<BIG>(&mut buf, p.z);
        if let Some(n) = f.normals {
            let n = n[v];
            put::<BIG>(&mut buf, n.x);
            put::<BIG>(&mut buf, n.y);
            put::<BIG>(&mut buf, n.z);
        }
        if let Some(t) = f.uvs {
            let t = t[v];
            put::<BIG>(&mut buf, t.x);
            put::<BIG>(&mut buf, t.y);
        }
        if let Some(c) = f.colors {
            let c = c[v];
            if f.uchar {
                buf.extend_from_slice(&[quantise(c.r), quantise(c.g), quantise(c.b)]);
            } else {
                put::<BIG>(&mut buf, c.r);
                put::<BIG>(&mut buf, c.g);
                put::<BIG>(&mut buf, c.b);
            }
        }
        if let Some(a) = f.alphas {
            let a = a[v];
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
