//! PLY round trips: what `write_ply` writes, `read_ply` reads back bit for bit, in all three
//! encodings.

use luxel_geometry::unify::unify_corner_attributes;
use luxel_geometry::{Attribute, PolyMesh, PolyMeshParts, NO_INDEX};
use luxel_io::ply::{read_ply, write_ply, PlyColorType, PlyFormat, PlyWriteOptions};
use luxel_math::{Normal3, Point2, Point3, Rgb};
use proptest::prelude::*;

const FORMATS: [PlyFormat; 3] = [
    PlyFormat::Ascii,
    PlyFormat::BinaryLittleEndian,
    PlyFormat::BinaryBigEndian,
];

fn write(mesh: &PolyMesh, format: PlyFormat, color_type: PlyColorType) -> Vec<u8> {
    let mut bytes = Vec::new();
    let options = PlyWriteOptions { format, color_type };
    write_ply(mesh, &mut bytes, &options).unwrap();
    bytes
}

/// Every float of a mesh as bits, so that `-0.0` and `0.0` differ.
fn float_bits(m: &PolyMesh) -> Vec<u32> {
    let mut bits = Vec::new();
    for p in m.positions() {
        bits.extend([p.x, p.y, p.z].map(f32::to_bits));
    }
    for n in m.normals().values() {
        bits.extend([n.x, n.y, n.z].map(f32::to_bits));
    }
    for t in m.uvs().values() {
        bits.extend([t.x, t.y].map(f32::to_bits));
    }
    for c in m.colors().into_iter().flatten() {
        bits.extend([c.r, c.g, c.b].map(f32::to_bits));
    }
    bits.extend(m.alphas().into_iter().flatten().map(|a| a.to_bits()));
    bits
}

/// Two quads with per-vertex normals, uvs, `k / 255` colours and alphas.
fn attributed_parts() -> PolyMeshParts {
    let mut m = PolyMeshParts::default();
    let (mut normals, mut uvs, mut colors, mut alphas) = (vec![], vec![], vec![], vec![]);
    for y in 0..2u8 {
        for x in 0..3u8 {
            let i = 3 * y + x;
            m.positions
                .push(Point3::new(f32::from(x) * 0.1, f32::from(y) / 3.0, -1e-7));
            normals.push(Normal3::new(0.0, -0.0, 1.0));
            uvs.push(Point2::new(f32::from(x) / 2.0, f32::from(y)));
            colors.push(Rgb::new(
                f32::from(40 * i) / 255.0,
                f32::from(255 - i) / 255.0,
                1.0,
            ));
            alphas.push(f32::from(i) / 255.0);
        }
    }
    m.push_face(&[0, 1, 4, 3]);
    m.push_face(&[1, 2, 5, 4]);
    m.normals = Attribute::PerVertex(normals);
    m.uvs = Attribute::PerVertex(uvs);
    m.colors = Some(colors);
    m.alphas = Some(alphas);
    m
}

fn attributed_quads() -> PolyMesh {
    PolyMesh::from_parts(attributed_parts()).unwrap()
}

#[test]
fn all_formats_read_back_the_same_mesh() {
    let m = attributed_quads();
    for format in FORMATS {
        let back = read_ply(&write(&m, format, PlyColorType::Uchar)).unwrap();
        assert_eq!(back, m, "{format:?}");
        assert_eq!(float_bits(&back), float_bits(&m), "{format:?}");
    }
}

#[test]
fn uchar_colours_are_quantised_and_float_colours_exact() {
    let mut p = attributed_parts();
    p.colors.as_mut().unwrap()[0] = Rgb::new(0.3, 1.5, -0.2);
    p.alphas.as_mut().unwrap()[0] = 0.001;
    let m = PolyMesh::from_parts(p).unwrap();
    for format in FORMATS {
        let back = read_ply(&write(&m, format, PlyColorType::Uchar)).unwrap();
        assert_eq!(back.colors().unwrap()[0], Rgb::new(77.0 / 255.0, 1.0, 0.0));
        assert_eq!(back.alphas().unwrap()[0], 0.0);
        assert_eq!(back.colors().unwrap()[1..], m.colors().unwrap()[1..]);
        let back = read_ply(&write(&m, format, PlyColorType::Float)).unwrap();
        assert_eq!(back, m);
    }
    let ascii = write(&m, PlyFormat::Ascii, PlyColorType::Float);
    assert!(String::from_utf8(ascii)
        .unwrap()
        .contains("property float red\n"));
}

#[test]
fn per_corner_attributes_are_unified_before_writing() {
    let mut p = attributed_parts();
    // A uv seam along the shared edge 1-4, and lines and weights PLY cannot hold.
    let Attribute::PerVertex(mut values) = p.uvs else {
        unreachable!()
    };
    values.push(Point2::new(0.75, 0.25));
    let mut indices = p.corner_positions.clone();
    indices[4] = 6;
    indices[7] = NO_INDEX;
    p.uvs = Attribute::PerCorner { values, indices };
    p.push_line(&[0, 5]);
    p.weights = Some(vec![1.0; 6]);
    let m = PolyMesh::from_parts(p).unwrap();
    let mut expected = unify_corner_attributes(&m).unwrap().into_parts();
    expected.line_vertices.clear();
    expected.line_starts = vec![0];
    expected.weights = None;
    let expected = PolyMesh::from_parts(expected).unwrap();
    assert_eq!(expected.num_vertices(), 8);
    for format in FORMATS {
        assert_eq!(
            read_ply(&write(&m, format, PlyColorType::Uchar)).unwrap(),
            expected
        );
    }
}

#[test]
fn large_faces_use_uint_counts() {
    let n = 300u32;
    let positions = (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            Point3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let face: Vec<u32> = (0..n).collect();
    let m = PolyMesh::from_polygons(positions, &[face, vec![0, 1, 2]]).unwrap();
    for format in FORMATS {
        let bytes = write(&m, format, PlyColorType::Uchar);
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("property list uint int vertex_indices\n"));
        assert_eq!(read_ply(&bytes).unwrap(), m);
    }
}

#[test]
fn point_clouds_have_no_face_element() {
    let m = PolyMesh::from_parts(PolyMeshParts {
        positions: vec![Point3::new(1.0, 2.0, 3.0), Point3::new(-4.0, 5.5, 6.0)],
        normals: Attribute::PerVertex(vec![Normal3::new(0.0, 1.0, 0.0); 2]),
        ..PolyMeshParts::default()
    })
    .unwrap();
    for format in FORMATS {
        let bytes = write(&m, format, PlyColorType::Uchar);
        assert!(!String::from_utf8_lossy(&bytes).contains("element face"));
        assert_eq!(read_ply(&bytes).unwrap(), m);
    }
}

fn float() -> impl Strategy<Value = f32> {
    use proptest::num::f32;
    // Finite values of every class (a mesh holds no NaN or infinity).
    f32::POSITIVE | f32::NEGATIVE | f32::NORMAL | f32::SUBNORMAL | f32::ZERO
}

fn floats<const N: usize>(n: usize) -> impl Strategy<Value = Vec<[f32; N]>> {
    prop::collection::vec(prop::array::uniform::<_, N>(float()), n)
}

/// Random meshes with per-vertex attributes, in the form `read_ply` returns. Colours are
/// `k / 255` when `uchar` is set, any float otherwise.
fn mesh(uchar: bool) -> impl Strategy<Value = PolyMesh> {
    (1usize..12).prop_flat_map(move |np| {
        let face = prop::collection::vec(0..np as u32, 3..7);
        let unit = |k: u8| f32::from(k) / 255.0;
        let colour = if uchar {
            prop::array::uniform3(any::<u8>().prop_map(unit)).boxed()
        } else {
            prop::array::uniform3(float()).boxed()
        };
        let alpha = if uchar {
            any::<u8>().prop_map(unit).boxed()
        } else {
            float().boxed()
        };
        (
            floats::<3>(np),
            prop::collection::vec(face, 0..8),
            prop::option::of(floats::<3>(np)),
            prop::option::of(floats::<2>(np)),
            prop::option::of(prop::collection::vec(colour, np)),
            prop::option::of(prop::collection::vec(alpha, np)),
        )
            .prop_map(|(positions, faces, normals, uvs, colors, alphas)| {
                let mut m = PolyMeshParts {
                    positions: positions.into_iter().map(Point3::from_array).collect(),
                    ..PolyMeshParts::default()
                };
                for f in &faces {
                    m.push_face(f);
                }
                if let Some(n) = normals {
                    m.normals =
                        Attribute::PerVertex(n.into_iter().map(Normal3::from_array).collect());
                }
                if let Some(t) = uvs {
                    m.uvs = Attribute::PerVertex(t.into_iter().map(Point2::from).collect());
                }
                m.colors = colors.map(|c| c.into_iter().map(Rgb::from).collect());
                m.alphas = alphas;
                PolyMesh::from_parts(m).unwrap()
            })
    })
}

proptest! {
    #[test]
    fn read_inverts_write_with_uchar_colours(m in mesh(true)) {
        for format in FORMATS {
            let back = read_ply(&write(&m, format, PlyColorType::Uchar)).unwrap();
            prop_assert_eq!(float_bits(&back), float_bits(&m), "{:?}", format);
            prop_assert_eq!(&back, &m, "{:?}", format);
        }
    }

    #[test]
    fn read_inverts_write_with_float_colours(m in mesh(false)) {
        for format in FORMATS {
            let back = read_ply(&write(&m, format, PlyColorType::Float)).unwrap();
            prop_assert_eq!(float_bits(&back), float_bits(&m), "{:?}", format);
            prop_assert_eq!(&back, &m, "{:?}", format);
        }
    }

    /// Arbitrary bytes after a valid header never panic the reader.
    #[test]
    fn arbitrary_bodies_do_not_panic(body in prop::collection::vec(any::<u8>(), 0..200),
                                     format in 0..3usize) {
        let header = format!(
            "ply\nformat {} 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty list uchar float junk\nelement face 2\n\
             property list int uint vertex_indices\nelement tristrips 1\n\
             property list uint int vertex_indices\nend_header\n",
            ["ascii", "binary_little_endian", "binary_big_endian"][format]
        );
        let mut bytes = header.into_bytes();
        bytes.extend_from_slice(&body);
        // A mesh that reads is valid by construction; check that it writes and reads back.
        if let Ok(m) = read_ply(&bytes) {
            let back = read_ply(&write(&m, PlyFormat::BinaryLittleEndian, PlyColorType::Float));
            prop_assert_eq!(back.ok(), Some(m));
        }
    }
}
