//! OBJ reader tests: every statement form, relative indices, chunked parallel parsing, errors
//! with their places, and agreement with the tobj crate on the shared corpus.

use luxel_geometry::{Attribute, EdgeSharpness, FaceRange, PolyMesh, VertexSharpness, NO_INDEX};
use luxel_io::obj::{read_obj, read_obj_with, write_obj, ObjError, ObjReadOptions};
use luxel_io::Location;
use luxel_math::{Normal3, Point2, Point3, Rgb};

/// The first field in which two meshes differ, for readable failures on big meshes.
fn first_difference(a: &PolyMesh, b: &PolyMesh) -> Option<String> {
    let (a, b) = (a.clone().into_parts(), b.clone().into_parts());
    macro_rules! cmp {
        ($($f:ident),*) => {$(
            if a.$f != b.$f {
                let (x, y) = (format!("{:?}", a.$f), format!("{:?}", b.$f));
                let i = x.bytes().zip(y.bytes()).position(|(p, q)| p != q).unwrap_or(0);
                let from = i.saturating_sub(40);
                return Some(format!(
                    "{} differs near {:?} vs {:?}",
                    stringify!($f),
                    x.get(from..(i + 40).min(x.len())).unwrap_or_default(),
                    y.get(from..(i + 40).min(y.len())).unwrap_or_default(),
                ));
            }
        )*};
    }
    cmp!(
        positions,
        weights,
        colors,
        alphas,
        uvs,
        normals,
        face_starts,
        corner_positions,
        line_starts,
        line_vertices,
        points,
        objects,
        groups,
        smoothing_groups,
        materials,
        material_libs,
        edge_sharpness,
        vertex_sharpness
    );
    None
}

#[track_caller]
fn assert_same(a: &PolyMesh, b: &PolyMesh, what: &str) {
    if let Some(d) = first_difference(a, b) {
        panic!("{what}: {d}");
    }
}

fn read(s: &str) -> PolyMesh {
    read_obj(s.as_bytes())
        .unwrap_or_else(|e| panic!("{e}"))
        .mesh
}

fn err(s: &str) -> ObjError {
    read_obj(s.as_bytes()).unwrap_err()
}

#[test]
fn all_face_forms_and_attributes() {
    let m = read(
        "v 0 0 0\nv 1 0 0 0.5\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1\nvt 1 1 0\nvn 0 0 1\n\
         f 1 2 3\nf 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf 1/1/1 2/2/1 3/3/1 4/1/1\n",
    );
    assert_eq!(m.positions().len(), 4);
    assert_eq!(m.weights(), Some(&[1.0, 0.5, 1.0, 1.0][..]));
    let n = NO_INDEX;
    assert_eq!(
        m.uvs(),
        &Attribute::PerCorner {
            values: vec![
                Point2::new(0.0, 0.0),
                Point2::new(1.0, 0.0),
                Point2::new(1.0, 1.0)
            ],
            indices: vec![n, n, n, 0, 1, 2, n, n, n, 0, 1, 2, 0],
        }
    );
    assert_eq!(
        m.normals(),
        &Attribute::PerCorner {
            values: vec![Normal3::new(0.0, 0.0, 1.0)],
            indices: vec![n, n, n, n, n, n, 0, 0, 0, 0, 0, 0, 0],
        }
    );
    assert_eq!(m.num_faces(), 4);
    assert_eq!(m.face(3), &[0, 1, 2, 3]);
}

#[test]
fn vertex_colours_and_alpha() {
    let m = read("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1 0.5\nf 1 2 3\n");
    assert_eq!(
        m.colors(),
        Some(&[Rgb::new(1.0, 0.0, 0.0), Rgb::WHITE, Rgb::new(0.0, 0.0, 1.0)][..])
    );
    assert_eq!(m.alphas(), Some(&[1.0, 1.0, 0.5][..]));
    assert!(m.weights().is_none());
}

#[test]
fn relative_indices_lines_points_and_ranges() {
    let m = read(
        "mtllib a.mtl b.mtl\no thing\ng left  side\ns 1\nusemtl red\n\
         v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\ng\ns off\nv 2 2 2\nf -4 -3 -1\nl 1 2/1 -1\np 1 2\n",
    );
    assert_eq!(m.face(0), &[0, 1, 2]);
    assert_eq!(m.face(1), &[0, 1, 3]);
    assert_eq!(m.line(0), &[0, 1, 3]);
    assert_eq!(m.points(), &[0, 1]);
    assert_eq!(m.material_libs(), &["a.mtl", "b.mtl"]);
    let r = |name: &str, start| FaceRange {
        name: name.into(),
        start,
    };
    assert_eq!(m.objects(), &[r("thing", 0)]);
    assert_eq!(m.groups(), &[r("left  side", 0), r("", 1)]);
    assert_eq!(m.smoothing_groups(), &[r("1", 0), r("off", 1)]);
    assert_eq!(m.materials(), &[r("red", 0)]);
}

#[test]
fn whitespace_comments_crlf_tabs_and_continuations() {
    let m = read(
        "# header\r\n\r\n   \t\r\nv\t0 0 0 # trailing comment\r\nv 1 0 0\r\nv 0 1 \\\r\n 0\r\n\
         v 1 1 0\nf 1 2 \\\n3 \\\n 4\n",
    );
    assert_eq!(m.positions()[2], Point3::new(0.0, 1.0, 0.0));
    assert_eq!(m.face(0), &[0, 1, 2, 3]);
}

#[test]
fn unknown_statements_warn_with_place() {
    let d = read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\ncstype bezier\n  vp 0.5\nf 1 2 3\n").unwrap();
    assert_eq!(d.mesh.num_faces(), 1);
    assert_eq!(d.warning_count, 2);
    assert_eq!(d.warnings[0].at, Location::Text { line: 4, col: 1 });
    assert_eq!(
        d.warnings[1].to_string(),
        "5:3: unknown statement 'vp' skipped"
    );
}

#[test]
fn errors_name_the_place_and_the_problem() {
    assert_eq!(err(""), ObjError::Empty);
    assert!(matches!(err("# only a comment\n"), ObjError::NoGeometry));
    assert!(matches!(err("hello world\n"), ObjError::NoGeometry));
    let e = err("v 0 0 0\nv 1 0 \0\n");
    assert_eq!(e.location(), Some(Location::Text { line: 2, col: 7 }));
    let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n");
    assert_eq!(e.location(), Some(Location::Text { line: 4, col: 7 }));
    assert!(e.to_string().contains("index 0 is invalid"), "{e}");
    let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
    assert_eq!(
        e.to_string(),
        "4:1: element 0 references vertex 4, but the file defines only 3"
    );
    let e = err("v 0 0 0\nv 1 0 0\nf 1 2\n");
    assert_eq!(
        e.to_string(),
        "3:2: a face needs at least 3 vertices, found 2"
    );
    let e = err("v 0 0 0\nv 1 0.5x 0\n");
    assert_eq!(e.to_string(), "2:5: expected a number, found '0.5x'");
    let e = err("v 0 0\n");
    assert!(
        e.to_string().starts_with("1:6: expected 3 coordinates"),
        "{e}"
    );
    let e = err("v 0 0 nan\n");
    assert!(e.to_string().contains("finite"), "{e}");
    let e = err("v 0 0 0\nf -2 1 1\n");
    assert!(e.to_string().contains("points before the first"), "{e}");
    let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n");
    assert!(
        e.to_string()
            .starts_with("4:3: expected a vertex index, found 'a'"),
        "{e}"
    );
    let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2 3\n");
    assert!(e.to_string().contains("texture coordinate 2"), "{e}");
    let e = err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/ 2 3\n");
    assert!(e.to_string().contains("normal index"), "{e}");
}

/// Builds a large-ish OBJ with everything that crosses chunk boundaries: relative indices,
/// attributes that start mid-file, groups, lines, points.
fn tricky_obj(n: usize) -> String {
    use std::fmt::Write;
    let mut s = String::from("mtllib x.mtl\n");
    for i in 0..n {
        let x = i as f32 * 0.25;
        if i == n / 3 {
            s.push_str("g middle\nusemtl m\ns 2\n");
        }
        if i > n / 2 {
            writeln!(s, "v {x} {} 0 0.5", x + 1.0).unwrap();
        } else {
            writeln!(s, "v {x} {} 0", x + 1.0).unwrap();
        }
        writeln!(s, "vt {x} 0.5").unwrap();
        if i % 7 == 0 {
            writeln!(s, "vn 0 0 1").unwrap();
        }
        if i >= 3 {
            if i % 2 == 0 {
                writeln!(s, "f -3/-3 -2/-2 -1/-1").unwrap();
            } else if i > n / 4 {
                writeln!(s, "f {} {}//1 {} \\\n {}", i - 2, i - 1, i, i + 1).unwrap();
            } else {
                writeln!(s, "f {} {} {}", i - 2, i - 1, i).unwrap();
            }
        }
        if i % 1000 == 999 {
            writeln!(s, "l -1 -2 -3\np -1\n# comment {i}").unwrap();
        }
    }
    s
}

#[test]
fn chunked_parallel_parse_equals_sequential() {
    let src = tricky_obj(20_000);
    let seq = read_obj_with(
        src.as_bytes(),
        &ObjReadOptions {
            parallel: false,
            chunk_size: usize::MAX,
        },
    )
    .unwrap();
    for chunk_size in [4096, 10_000, 65_536] {
        let par = read_obj_with(
            src.as_bytes(),
            &ObjReadOptions {
                parallel: true,
                chunk_size,
            },
        )
        .unwrap();
        assert_same(&par.mesh, &seq.mesh, &format!("chunk size {chunk_size}"));
        assert_eq!(par.warnings, seq.warnings);
    }
    let m = &seq.mesh;
    assert_eq!(m.positions().len(), 20_000);
    let w = m.weights().unwrap();
    assert_eq!(w.len(), 20_000);
    assert_eq!(w[0], 1.0);
    assert_eq!(w[19_999], 0.5);
    assert_eq!(m.groups()[0].name, "middle");
    assert_eq!(m.num_lines(), 20);
}

#[test]
fn relative_index_before_start_is_caught_in_later_chunks() {
    let mut src = String::new();
    for _ in 0..3000 {
        src.push_str("# padding line to push the face into a later chunk\n");
    }
    src.push_str("v 0 0 0\nv 1 0 0\nf -1 -2 -3\n");
    let e = read_obj_with(
        src.as_bytes(),
        &ObjReadOptions {
            parallel: true,
            chunk_size: 4096,
        },
    )
    .unwrap_err();
    assert_eq!(
        e.location(),
        Some(Location::Text { line: 3003, col: 9 }),
        "{e}"
    );
}

#[test]
fn write_then_read_is_identity() {
    let src = tricky_obj(3000);
    let m = read(&src);
    let mut out = Vec::new();
    write_obj(&m, &mut out).unwrap();
    let back = read_obj(&out).unwrap().mesh;
    assert_same(&back, &m, "round trip");
}

/// Reads a corpus file with tobj and compares every face corner's position, and the counts.
#[test]
fn corpus_agrees_with_tobj() {
    let Some(dir) = luxel_testkit::shared_data("meshes") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 10,
        "expected the corpus in {}",
        dir.display()
    );
    for path in files {
        let bytes = std::fs::read(&path).unwrap();
        let ours = read_obj(&bytes)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .mesh;
        let (models, _) = tobj::load_obj(&path, &tobj::LoadOptions::default()).unwrap();
        let mut corners = 0usize;
        let mut faces = 0usize;
        let mut c = 0usize;
        for model in &models {
            let m = &model.mesh;
            let arities: Vec<usize> = if m.face_arities.is_empty() {
                vec![3; m.indices.len() / 3]
            } else {
                m.face_arities.iter().map(|&a| a as usize).collect()
            };
            faces += arities.len();
            for &i in &m.indices {
                let p = &m.positions[3 * i as usize..3 * i as usize + 3];
                let q = ours.positions()[ours.corner_positions()[c] as usize];
                assert_eq!(
                    [q.x, q.y, q.z],
                    [p[0], p[1], p[2]],
                    "{} corner {c}",
                    path.display()
                );
                c += 1;
            }
            corners += m.indices.len();
            if !m.texcoord_indices.is_empty() {
                for (k, &ti) in m.texcoord_indices.iter().enumerate() {
                    let t = ours.corner_uv(c - m.indices.len() + k).unwrap();
                    assert_eq!(
                        [t.x, t.y],
                        [
                            m.texcoords[2 * ti as usize],
                            m.texcoords[2 * ti as usize + 1]
                        ]
                    );
                }
            }
        }
        assert_eq!(faces, ours.num_faces(), "{}", path.display());
        assert_eq!(corners, ours.num_corners(), "{}", path.display());
    }
}

/// A UTF-8 byte-order mark before `v` made the first vertex an unknown statement, so every face
/// pointed at the wrong vertices. It is skipped; places are counted after it.
#[test]
fn byte_order_mark_is_skipped() {
    let d = read_obj(b"\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(d.warning_count, 0);
    assert_eq!(d.mesh.num_vertices(), 3);
    assert_eq!(d.mesh.positions()[0], Point3::ZERO);
    let e = err("\u{feff}v 0 x 0\n");
    assert_eq!(e.to_string(), "1:5: expected a number, found 'x'");
}

/// `v 1 2 3#c` (a comment right after a number) was an error; other readers take it as a
/// vertex and a comment, and so does luxel, in every statement with numbers or indices.
#[test]
fn comment_right_after_a_number_is_accepted() {
    let m = read(
        "v 0 0 0#a\nv 1 0 0.5e1#b\nv 0 1 0\nvt 0.5 1#c\nvn 0 0 1#d\n\
                  f 1/1/1 2/1/1 3/1/1#e\nl 1 2#f\np 3#g\nmtllib m.mtl#h\n",
    );
    assert_eq!(m.positions()[1], Point3::new(1.0, 0.0, 5.0));
    assert_eq!(m.face(0), &[0, 1, 2]);
    assert_eq!(m.corner_uv(2), Some(Point2::new(0.5, 1.0)));
    assert_eq!(m.line(0), &[0, 1]);
    assert_eq!(m.points(), &[2]);
    assert_eq!(m.material_libs(), &["m.mtl"]);
    // Slow-path forms too: relative indices and long mantissas.
    let m = read("v 0.123456789012345678 0 0#x\nv 1 0 0\nv 0 1 0\nf -3 -2 -1#y\n");
    assert_eq!(m.face(0), &[0, 1, 2]);
    // The comment ends the statement: two numbers are still too few.
    let e = err("v 0 0#0\n");
    assert!(
        e.to_string().starts_with("1:6: expected 3 coordinates"),
        "{e}"
    );
}

/// A NUL byte beyond the first 64 KiB (which are checked up front) inside a name made a mesh
/// that the writer could not write back (found by the fuzzer); names are checked where read.
#[test]
fn nul_in_a_name_is_a_binary_file_anywhere() {
    let mut src = "# padding\n".repeat(8000);
    src.push_str("v 0 0 0\nv 1 0 0\nv 0 1 0\ng a\0b\nf 1 2 3\n");
    let e = err(&src);
    assert_eq!(
        e.to_string(),
        "8004:4: found a NUL byte: this is a binary file, not an OBJ text file"
    );
    let e = err(&src.replace("g a\0b", "mtllib a\0.mtl"));
    assert!(e.to_string().starts_with("8004:9: found a NUL byte"), "{e}");
}

/// OpenSubdiv's tags: creases on vertex pairs and corners on vertices (0-based), one
/// sharpness for all or one each, across chunks; other tags warn; errors name the place.
#[test]
fn crease_and_corner_tags() {
    let src = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n\
               t crease 2/1 0 1 2.5\nt crease 4/2 1 2 2 3 1 inf\nt corner 2/1 0 3 3\n\
               t interpolateboundary 1/0 2\n";
    let d = read_obj(src.as_bytes()).unwrap();
    let e = |a, b, s| EdgeSharpness {
        vertices: [a, b],
        sharpness: s,
    };
    assert_eq!(
        d.mesh.edge_sharpness(),
        &[e(0, 1, 2.5), e(1, 2, 1.0), e(2, 3, f32::INFINITY)]
    );
    let c = |v| VertexSharpness {
        vertex: v,
        sharpness: 3.0,
    };
    assert_eq!(d.mesh.vertex_sharpness(), &[c(0), c(3)]);
    assert_eq!(d.warning_count, 1);
    assert!(d.warnings[0]
        .to_string()
        .contains("tag 'interpolateboundary' skipped"));
    // Written 0-based and read back the same, infinity included.
    let mut out = Vec::new();
    write_obj(&d.mesh, &mut out).unwrap();
    assert_same(&read_obj(&out).unwrap().mesh, &d.mesh, "tags round trip");
    // Tags in a later chunk are absolute indices too.
    let mut big = tricky_obj(3000);
    big.push_str("t crease 2/1 0 1 1\n");
    let opts = ObjReadOptions {
        chunk_size: 4096,
        ..ObjReadOptions::default()
    };
    let m = read_obj_with(big.as_bytes(), &opts).unwrap().mesh;
    assert_eq!(m.edge_sharpness(), &[e(0, 1, 1.0)]);

    let base = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    for (tag, want) in [
        ("t crease 2/1 0 3 1", "5:16: tag vertex 3 is out of range"),
        (
            "t crease 3/1 0 1 2 1",
            "5:10: a 'crease' tag needs vertex pairs",
        ),
        (
            "t crease 2/1 1 1 1",
            "5:14: a crease joins vertex 1 to itself",
        ),
        ("t crease 2/1 0 1 -1", "5:18: expected a sharpness"),
        ("t crease 2/1 0 1 nan", "5:18: expected a sharpness"),
        (
            "t crease 2/2 0 1 1 1",
            "5:10: a 'crease' tag with 1 edges needs 1",
        ),
        ("t crease 2/1 0 1", "5:17: expected 1 sharpness values"),
        (
            "t crease 2/1 0 1 1 7",
            "5:20: the 'crease' tag has more arguments",
        ),
        ("t crease x/1 0 1 1", "5:10: expected the argument counts"),
        (
            "t corner 1/1 -1 1",
            "5:14: expected a vertex index (0-based",
        ),
        ("t", "5:2: expected a tag name"),
    ] {
        let e = err(&format!("{base}{tag}\n"));
        assert!(e.to_string().starts_with(want), "{tag}: {e}");
    }
}
