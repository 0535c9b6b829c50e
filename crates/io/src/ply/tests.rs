//! Tests of the PLY reader and writer.

use super::header::{parse_header, TYPE_NAMES};
use super::*;
use luxel_geometry::{Attribute, PolyMesh};
use luxel_math::{Normal3, Point2, Point3, Rgb};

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
    assert_eq!(m.positions()[2], Point3::new(1.0, 1.0, 0.0));
    assert_eq!(
        m.normals(),
        &Attribute::PerVertex(vec![Normal3::new(0.0, 0.0, 1.0); 4])
    );
    assert_eq!(m.uvs().values()[1], Point2::new(1.0, 0.0));
    assert_eq!(m.uvs().values()[3], Point2::new(0.0, 1.0));
    assert!(matches!(m.uvs(), Attribute::PerVertex(_)));
    let colors = m.colors().unwrap();
    assert_eq!(colors[0], Rgb::new(1.0, 0.0, 0.0));
    assert_eq!(colors[3], Rgb::splat(51.0 / 255.0));
    assert_eq!(m.alphas(), Some(&[1.0, 128.0 / 255.0, 0.0, 1.0][..]));
    assert_eq!(m.face_starts(), &[0, 3, 6]);
    assert_eq!(m.corner_positions(), &[0, 1, 2, 0, 2, 3]);
    assert!(m.weights().is_none());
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
    assert_eq!(m.positions(), &[Point3::new(1.5, -2.0, 0.25)]);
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
    for (i, p) in [[0.1f64, 0.2, 0.3], [1.0, 0.0, 0.0], [0.0, 1.0, 1e30]]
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
        m.positions()[0],
        Point3::new(0.1f64 as f32, 0.2f64 as f32, 0.3f64 as f32)
    );
    assert_eq!(m.positions()[2], Point3::new(0.0, 1.0, 1e30));
    assert_eq!(m.colors(), Some(&[Rgb::new(0.5, 2.0, -1.0); 3][..]));
    assert_eq!(m.corner_positions(), &[2, 0, 1]);
    assert!(m.normals().is_none() && m.uvs().is_none() && m.alphas().is_none());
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
    let mut p = PolyMesh::from_polygons(
        vec![
            Point3::new(1.0, 0.5, -2.0),
            Point3::ZERO,
            Point3::new(0.0, 1.0, 0.0),
        ],
        &[[0u32, 1, 2]],
    )
    .unwrap()
    .into_parts();
    p.colors = Some(vec![Rgb::new(1.0, 0.0, 0.2); 3]);
    let m = PolyMesh::from_parts(p).unwrap();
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
    assert_eq!(back.positions(), m.positions());
    assert_eq!(
        back.colors(),
        Some(&[Rgb::new(1.0, 0.0, 51.0 / 255.0); 3][..])
    );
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
    assert_eq!(m.positions()[0], Point3::new(-2.0, 1.0, 256.0));
    assert_eq!(m.positions()[1], Point3::new(0.0, 0.0, -1.0));
    assert_eq!(m.positions()[2], Point3::new(32767.0, 0.0, 0.0));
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
    assert_eq!(m.colors(), Some(&[Rgb::new(1.0, 0.2, 0.0)][..]));
    assert_eq!(m.alphas(), Some(&[0.4][..]));
    let m = read_ply(format!("{}0 0 0 0.5 2 -1 0.25\n", header("double")).as_bytes()).unwrap();
    assert_eq!(m.colors(), Some(&[Rgb::new(0.5, 2.0, -1.0)][..]));
    assert_eq!(m.alphas(), Some(&[0.25][..]));
    let m = read_ply(format!("{}0 0 0 65535 0 0 0\n", header("ushort")).as_bytes()).unwrap();
    assert_eq!(m.colors(), Some(&[Rgb::new(1.0, 0.0, 0.0)][..]));
}

#[test]
fn ascii_aliases_and_signed_index_types() {
    let src = "ply\nformat ascii 1.0\nelement vertex 4\nproperty int8 x\nproperty uint32 y\n\
                   property float32 z\nproperty float texture_u\nproperty float texture_v\n\
                   element face 1\nproperty list int16 int8 vertex_index\nend_header\n\
                   -1 4000000000 0.5 0.25 0.75\n0 0 0 0 0\n1 1 1 1 1\n2 2 2 2 2\n4 3 2 1 0\n";
    let m = read_ply(src.as_bytes()).unwrap();
    assert_eq!(m.positions()[0], Point3::new(-1.0, 4e9, 0.5));
    assert_eq!(m.uvs().values()[0], Point2::new(0.25, 0.75));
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
        m.positions(),
        &[Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
    );
    assert_eq!(m.normals().values()[1], Normal3::new(0.0, 1.0, 0.0));
    assert_eq!(m.num_faces(), 0);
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
    assert!(matches!(err(b"\n"), PlyError::NotPly { ref found, .. } if found == "an empty line"));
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
    let e = err(b"ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n");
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
    m.push_face(&[3, 2, 1, 0]).unwrap();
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

/// ASCII PLY accepted `nan` and `inf` while OBJ refused them, and `mesh convert` then wrote
/// files luxel could not read. Every non-finite vertex value is refused, in all encodings,
/// with its place.
#[test]
fn non_finite_values_are_refused() {
    let head = format!("ply\nformat ascii 1.0\nelement vertex 2\n{XYZ}property float nx\nproperty float ny\nproperty float nz\nend_header\n");
    for (v, shown) in [
        ("nan", "NaN"),
        ("inf", "inf"),
        ("-infinity", "-inf"),
        ("1e39", "inf"),
    ] {
        let src = format!("{head}0 0 0 0 0 1\n1 {v} 0 0 0 1\n");
        let e = err(src.as_bytes());
        assert_eq!(
            e.to_string(),
            format!("12:3: vertex 1 has y = {shown}; mesh values must be finite"),
            "{v}"
        );
    }
    let src = format!("{head}0 0 0 0 0 1\n1 1 0 0 nan 1\n");
    assert!(
        matches!(err(src.as_bytes()), PlyError::NonFinite { ref property, vertex: 1, .. } if property == "ny")
    );
    // A skipped property may hold anything.
    let skipped = format!("ply\nformat ascii 1.0\nelement vertex 1\n{XYZ}property float quality\nend_header\n0 0 0 nan\n");
    assert!(read_ply(skipped.as_bytes()).is_ok());
    // Binary: a NaN float, and a double too large for float.
    let header =
        format!("ply\nformat binary_little_endian 1.0\nelement vertex 2\n{XYZ}end_header\n");
    let mut body = Vec::new();
    for x in [0.0f32, 1.0, 2.0, 3.0, f32::NAN, 5.0] {
        body.extend_from_slice(&x.to_le_bytes());
    }
    let e = err(&file(&header, &body));
    assert_eq!(
        e.location(),
        Location::Byte((header.len() + 16) as u64),
        "{e}"
    );
    assert!(matches!(e, PlyError::NonFinite { vertex: 1, ref property, .. } if property == "y"));
    let header = "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
    let mut body = Vec::new();
    for x in [0.0f64, 1e300, 0.0] {
        body.extend_from_slice(&x.to_be_bytes());
    }
    let e = err(&file(header, &body));
    assert_eq!(
        e.location(),
        Location::Byte((header.len() + 8) as u64),
        "{e}"
    );
}

/// A byte-order mark before `ply` is skipped.
#[test]
fn byte_order_mark_is_skipped() {
    let src = format!("\u{feff}{ASCII_SQUARE}");
    assert_eq!(
        read_ply(src.as_bytes()).unwrap(),
        read_ply(ASCII_SQUARE.as_bytes()).unwrap()
    );
}

#[test]
fn write_errors_keep_their_io_kind() {
    struct Closed;
    impl std::io::Write for Closed {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::ErrorKind::BrokenPipe.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let m = read_ply(ASCII_SQUARE.as_bytes()).unwrap();
    let e = write_ply(&m, Closed, &PlyWriteOptions::default()).unwrap_err();
    assert_eq!(
        std::io::Error::from(e).kind(),
        std::io::ErrorKind::BrokenPipe
    );
}
