//! The OBJ writer.

use luxel_geometry::{Attribute, PolyMesh};
use std::io::{self, Write};

/// Why [`write_obj`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ObjWriteError {
    /// The output could not be written.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// The mesh has no vertices (and so no faces): an OBJ file without geometry is refused by
    /// readers, luxel's included, so none is written.
    #[error("the mesh is empty (no vertices): an OBJ file without geometry would not read back")]
    Empty,
    /// A name would not read back as written (it would break the line structure of the file
    /// or be changed by the reader). Nothing was written.
    #[error("{what} {index} ({name:?}) cannot be written to OBJ: {reason}")]
    Name {
        /// "object", "group", "smoothing group", "material" or "material library".
        what: &'static str,
        /// Its index in its list.
        index: usize,
        /// The name.
        name: String,
        /// Why not.
        reason: &'static str,
    },
}

impl From<ObjWriteError> for io::Error {
    /// Keeps an I/O error as it is (so a closed pipe stays `BrokenPipe`); a name problem
    /// becomes `InvalidInput` with the message.
    fn from(e: ObjWriteError) -> Self {
        match e {
            ObjWriteError::Io(e) => e,
            other => io::Error::new(io::ErrorKind::InvalidInput, other.to_string()),
        }
    }
}

/// Checks that `mesh` can be written as an OBJ file that reads back: it has vertices, and
/// every name reads back unchanged.
///
/// # Errors
/// [`ObjWriteError::Empty`], or [`ObjWriteError::Name`] for the first name that would not
/// read back.
pub fn check_obj_names(mesh: &PolyMesh) -> Result<(), ObjWriteError> {
    if mesh.num_vertices() == 0 {
        return Err(ObjWriteError::Empty);
    }
    let what = |kw: &str| match kw {
        "o" => "object",
        "g" => "group",
        "s" => "smoothing group",
        _ => "material",
    };
    for (kw, ranges) in mesh.face_range_lists() {
        for (i, r) in ranges.iter().enumerate() {
            check_name(what(kw), i, &r.name, true)?;
        }
    }
    for (i, lib) in mesh.material_libs().iter().enumerate() {
        check_name("material library", i, lib, false)?;
        if lib.is_empty() {
            return Err(name_error("material library", i, lib, "it is empty"));
        }
    }
    Ok(())
}

fn name_error(what: &'static str, index: usize, name: &str, reason: &'static str) -> ObjWriteError {
    ObjWriteError::Name {
        what,
        index,
        name: name.to_owned(),
        reason,
    }
}

/// The bytes the OBJ reader takes as whitespace between tokens (`text::is_ws`).
fn is_obj_space(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\r' | '\x0b' | '\x0c')
}

/// Refuses exactly the names the OBJ reader would not give back unchanged: it splits lines at
/// `\n`, takes a NUL for a binary file, cuts a `#` comment, trims whitespace at both ends,
/// and splits `mtllib` names at whitespace. Everything else (other control characters, any
/// Unicode) round-trips; a name that ends in `\`, which would continue the line, is written
/// with an empty comment after it (`g a\ #`), which the reader drops.
fn check_name(
    what: &'static str,
    index: usize,
    name: &str,
    spaces_inside: bool,
) -> Result<(), ObjWriteError> {
    let err = |reason| Err(name_error(what, index, name, reason));
    if name.contains('\n') {
        return err("a line break would end the statement");
    }
    if name.contains('\0') {
        return err("a NUL byte marks a binary file");
    }
    if name.contains('#') {
        return err("'#' starts a comment in OBJ");
    }
    if name.starts_with(is_obj_space) || name.ends_with(is_obj_space) {
        return err("readers drop leading and trailing whitespace");
    }
    if !spaces_inside && name.contains(is_obj_space) {
        return err("whitespace separates material library names in OBJ");
    }
    Ok(())
}

/// Writes `mesh` as OBJ text to `out` (it is buffered internally).
///
/// Floats are written with Rust's shortest round-trip formatting, so reading the file back
/// gives the same bits. Per-vertex uvs and normals are written one per position and indexed
/// like the positions; per-corner ones as they are indexed. Face ranges become `o`, `g`, `s`
/// and `usemtl` statements before the face they start at, in that order; polylines and points
/// follow the faces, then the subdivision tags (`t crease`, `t corner`, 0-based).
///
/// OBJ stores a weight (`v x y z w`) or a colour with optional alpha (`v x y z r g b [a]`) per
/// vertex, not both and not an alpha alone: weights are not written when the mesh has
/// colours, and alphas not without colours (see `crate::mesh_file::unsupported_by`, which
/// names what a format drops).
///
/// # Errors
/// Before anything is written: [`ObjWriteError::Empty`] for a mesh without vertices, and
/// [`ObjWriteError::Name`] when a name would not read back ([`check_obj_names`]);
/// [`ObjWriteError::Io`] when writing fails.
pub fn write_obj<W: Write>(mesh: &PolyMesh, out: W) -> Result<(), ObjWriteError> {
    check_obj_names(mesh)?;
    let mut w = io::BufWriter::with_capacity(1 << 16, out);
    writeln!(w, "# written by luxel {}", env!("CARGO_PKG_VERSION"))?;
    for lib in mesh.material_libs() {
        writeln!(w, "mtllib {lib}{}", end_guard(lib))?;
    }
    let colors = mesh.colors();
    let weights = mesh.weights().filter(|_| colors.is_none());
    let alphas = mesh.alphas().filter(|_| colors.is_some());
    for (i, p) in mesh.positions().iter().enumerate() {
        write!(w, "v {} {} {}", p.x, p.y, p.z)?;
        if let Some(wt) = weights {
            write!(w, " {}", wt[i])?;
        }
        if let Some(c) = colors {
            let c = c[i];
            write!(w, " {} {} {}", c.r, c.g, c.b)?;
            if let Some(a) = alphas {
                write!(w, " {}", a[i])?;
            }
        }
        w.write_all(b"\n")?;
    }
    for t in mesh.uvs().values() {
        writeln!(w, "vt {} {}", t.x, t.y)?;
    }
    for n in mesh.normals().values() {
        writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    let has_uv = !matches!(mesh.uvs(), Attribute::None);
    let has_n = !matches!(mesh.normals(), Attribute::None);
    let lists = mesh.face_range_lists();
    let mut cursors = [0usize; 4];
    let mut buf = itoa_buf::Buf::default();
    for f in 0..=mesh.num_faces() {
        for (k, (kw, ranges)) in lists.iter().enumerate() {
            while cursors[k] < ranges.len() && ranges[cursors[k]].start as usize <= f {
                let name = &ranges[cursors[k]].name;
                if name.is_empty() {
                    writeln!(w, "{kw}")?;
                } else {
                    writeln!(w, "{kw} {name}{}", end_guard(name))?;
                }
                cursors[k] += 1;
            }
        }
        if f == mesh.num_faces() {
            break;
        }
        w.write_all(b"f")?;
        for c in mesh.face_corners(f) {
            w.write_all(b" ")?;
            w.write_all(buf.format(mesh.corner_positions()[c]))?;
            let t = has_uv.then(|| mesh.corner_uv_index(c)).flatten();
            let n = has_n.then(|| mesh.corner_normal_index(c)).flatten();
            if let Some(t) = t {
                w.write_all(b"/")?;
                w.write_all(buf.format(t))?;
            } else if n.is_some() {
                w.write_all(b"/")?;
            }
            if let Some(n) = n {
                w.write_all(b"/")?;
                w.write_all(buf.format(n))?;
            }
        }
        w.write_all(b"\n")?;
    }
    for l in 0..mesh.num_lines() {
        w.write_all(b"l")?;
        for &v in mesh.line(l) {
            w.write_all(b" ")?;
            w.write_all(buf.format(v))?;
        }
        w.write_all(b"\n")?;
    }
    if !mesh.points().is_empty() {
        w.write_all(b"p")?;
        for &v in mesh.points() {
            w.write_all(b" ")?;
            w.write_all(buf.format(v))?;
        }
        w.write_all(b"\n")?;
    }
    // Subdivision tags, 0-based as OpenSubdiv's shape files write them.
    for e in mesh.edge_sharpness() {
        let [a, b] = e.vertices;
        writeln!(w, "t crease 2/1 {a} {b} {}", e.sharpness)?;
    }
    for c in mesh.vertex_sharpness() {
        writeln!(w, "t corner 1/1 {} {}", c.vertex, c.sharpness)?;
    }
    w.flush()?;
    Ok(())
}

/// What follows a name on its line: an empty comment when the name ends in `\` (which would
/// otherwise continue the statement on the next line), else nothing.
fn end_guard(name: &str) -> &'static str {
    if name.ends_with('\\') {
        " #"
    } else {
        ""
    }
}

/// Formats 1-based OBJ indices without allocating.
mod itoa_buf {
    #[derive(Default)]
    pub(super) struct Buf([u8; 12]);

    impl Buf {
        /// The decimal digits of `i + 1` (OBJ indices are 1-based).
        pub(super) fn format(&mut self, i: u32) -> &[u8] {
            let mut v = u64::from(i) + 1;
            let mut p = self.0.len();
            loop {
                p -= 1;
                // v % 10 < 10, so the cast cannot truncate.
                #[allow(clippy::cast_possible_truncation)]
                let d = (v % 10) as u8;
                self.0[p] = b'0' + d;
                v /= 10;
                if v == 0 {
                    break;
                }
            }
            &self.0[p..]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_geometry::{FaceRange, PolyMeshParts};
    use luxel_math::Point3;

    fn named(group: &str, lib: &str) -> PolyMesh {
        let mut p = PolyMeshParts {
            positions: vec![Point3::ZERO; 3],
            ..PolyMeshParts::default()
        };
        p.push_face(&[0, 1, 2]);
        p.groups.push(FaceRange {
            name: group.into(),
            start: 0,
        });
        p.material_libs.push(lib.into());
        PolyMesh::from_parts(p).unwrap()
    }

    /// A name with a line break would inject statements (`g a\nf 1 2 3`); such names, and
    /// others the reader would change, are refused before anything is written.
    #[test]
    fn names_that_would_not_read_back_are_refused() {
        for (group, lib) in [
            ("a\nf 1 2 3", "m.mtl"),
            ("a\0", "m.mtl"),
            ("a # b", "m.mtl"),
            (" a", "m.mtl"),
            ("a", "my lib.mtl"),
            ("a", "tab\tlib.mtl"),
            ("a", ""),
        ] {
            let mut out = Vec::new();
            let e = write_obj(&named(group, lib), &mut out).unwrap_err();
            assert!(
                matches!(e, ObjWriteError::Name { .. }),
                "{group:?} {lib:?}: {e}"
            );
            assert!(out.is_empty());
        }
        let e = write_obj(&named("a\nb", "m.mtl"), Vec::new()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "group 0 (\"a\\nb\") cannot be written to OBJ: a line break would end the statement"
        );
        // What the reader gives back unchanged is written: inner spaces, other control
        // characters (the OBJ fuzzer found a group name with U+0014), Unicode spaces at the
        // ends (the reader trims only ASCII whitespace).
        for name in [
            "two words",
            "left s\u{14}ide",
            "\u{a0}nbsp\u{a0}",
            "tab\tinside",
            "ends in a backslash\\",
        ] {
            let mut out = Vec::new();
            write_obj(&named(name, "lib\\"), &mut out).unwrap();
            let back = crate::obj::read_obj(&out).unwrap().mesh;
            assert_eq!(back.groups()[0].name, name);
            // A trailing backslash (the reader gives one for `mtllib lib\ # x`, as the fuzzer
            // found) is followed by an empty comment, so it does not continue the line.
            assert_eq!(back.material_libs(), &["lib\\"]);
        }
    }

    /// An empty PLY converted to OBJ gave a file with no geometry, which the OBJ reader
    /// refuses: an empty mesh is not written as OBJ.
    #[test]
    fn empty_mesh_is_not_written() {
        let mut out = Vec::new();
        let e = write_obj(&PolyMesh::new(), &mut out).unwrap_err();
        assert!(matches!(e, ObjWriteError::Empty));
        assert!(out.is_empty());
        assert!(crate::obj::read_obj(b"# written by luxel\n").is_err());
        // Vertices alone read back.
        let points = PolyMesh::from_polygons(vec![Point3::ZERO], &[] as &[[u32; 3]]).unwrap();
        write_obj(&points, &mut out).unwrap();
        assert_eq!(crate::obj::read_obj(&out).unwrap().mesh, points);
    }

    #[test]
    fn io_errors_keep_their_kind() {
        struct Closed;
        impl Write for Closed {
            fn write(&mut self, _: &[u8]) -> io::Result<usize> {
                Err(io::ErrorKind::BrokenPipe.into())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let e = write_obj(&named("g", "m.mtl"), Closed).unwrap_err();
        assert_eq!(io::Error::from(e).kind(), io::ErrorKind::BrokenPipe);
    }
}
