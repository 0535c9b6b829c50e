//! The OBJ writer.

use luxel_geometry::{FaceRange, PolyMesh, NO_INDEX};
use std::io::{self, Write};

/// Writes `mesh` as OBJ text to `out` (buffer it: this issues many small writes... it wraps
/// `out` in a `BufWriter` itself).
///
/// Floats are written with Rust's shortest round-trip formatting, so reading the file back
/// gives the same bits. Face ranges become `o`, `g`, `s` and `usemtl` statements before the
/// face they start at, in that order; polylines and points follow the faces.
///
/// # Errors
/// Any error of `out`.
pub fn write_obj<W: Write>(mesh: &PolyMesh, out: W) -> io::Result<()> {
    let mut w = io::BufWriter::with_capacity(1 << 16, out);
    writeln!(w, "# written by luxel {}", env!("CARGO_PKG_VERSION"))?;
    for lib in &mesh.material_libs {
        writeln!(w, "mtllib {lib}")?;
    }
    let has_w = !mesh.weights.is_empty() && mesh.colors.is_empty();
    let has_c = !mesh.colors.is_empty();
    let has_a = has_c && !mesh.alphas.is_empty();
    for (i, p) in mesh.positions.iter().enumerate() {
        write!(w, "v {} {} {}", p.x, p.y, p.z)?;
        if has_w {
            write!(w, " {}", mesh.weights[i])?;
        }
        if has_c {
            let c = mesh.colors[i];
            write!(w, " {} {} {}", c.r, c.g, c.b)?;
            if has_a {
                write!(w, " {}", mesh.alphas[i])?;
            }
        }
        w.write_all(b"\n")?;
    }
    for t in &mesh.uvs {
        writeln!(w, "vt {} {}", t.x, t.y)?;
    }
    for n in &mesh.normals {
        writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    let mut cursors = [0usize; 4];
    let lists: [(&[FaceRange], &str); 4] = [
        (&mesh.objects, "o"),
        (&mesh.groups, "g"),
        (&mesh.smoothing_groups, "s"),
        (&mesh.materials, "usemtl"),
    ];
    let mut buf = itoa_buf::Buf::default();
    for f in 0..=mesh.num_faces() {
        for (k, (ranges, kw)) in lists.iter().enumerate() {
            while cursors[k] < ranges.len() && ranges[cursors[k]].start as usize <= f {
                let name = &ranges[cursors[k]].name;
                if name.is_empty() {
                    writeln!(w, "{kw}")?;
                } else {
                    writeln!(w, "{kw} {name}")?;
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
            w.write_all(buf.format(mesh.corner_positions[c]))?;
            let t = mesh.corner_uvs.get(c).copied().unwrap_or(NO_INDEX);
            let n = mesh.corner_normals.get(c).copied().unwrap_or(NO_INDEX);
            if t != NO_INDEX {
                w.write_all(b"/")?;
                w.write_all(buf.format(t))?;
            } else if n != NO_INDEX {
                w.write_all(b"/")?;
            }
            if n != NO_INDEX {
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
    if !mesh.points.is_empty() {
        w.write_all(b"p")?;
        for &v in &mesh.points {
            w.write_all(b" ")?;
            w.write_all(buf.format(v))?;
        }
        w.write_all(b"\n")?;
    }
    w.flush()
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
