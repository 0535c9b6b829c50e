//! `.npy` tests: files built by hand from the format's description, round trips, and every
//! error.

use super::*;

/// A `.npy` file as the format describes it: magic, version, header length (u16 for 1.x,
/// u32 otherwise), the header padded with spaces so that the data starts at a multiple of
/// `align` and ended by a newline, then `data`. Independent of the writer under test.
fn npy_file(major: u8, header: &str, data: &[u8], align: usize) -> Vec<u8> {
    let preamble = if major == 1 { 10 } else { 12 };
    let mut h = header.as_bytes().to_vec();
    while (preamble + h.len() + 1) % align != 0 {
        h.push(b' ');
    }
    h.push(b'\n');
    let mut out = b"\x93NUMPY".to_vec();
    out.extend([major, 0]);
    if major == 1 {
        out.extend((h.len() as u16).to_le_bytes());
    } else {
        out.extend((h.len() as u32).to_le_bytes());
    }
    out.extend(h);
    out.extend(data);
    out
}

/// A version 1.0 file with a 64-byte aligned header.
fn v1(header: &str, data: &[u8]) -> Vec<u8> {
    npy_file(1, header, data, 64)
}

fn le_f32(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn written(a: &NpyArray) -> Vec<u8> {
    let mut out = Vec::new();
    write_npy(&mut out, a).unwrap();
    out
}

fn err(bytes: &[u8]) -> NpyError {
    parse_npy(bytes).expect_err("the input must be refused")
}

fn header_message(bytes: &[u8]) -> String {
    match err(bytes) {
        e @ NpyError::Header { .. } => e.to_string(),
        e => panic!("expected a header error, got {e:?}"),
    }
}

#[test]
fn reads_a_hand_built_float32_matrix() {
    let values = [1.5f32, -2.0, 0.0, 3.25, 1e-30, f32::MAX];
    let bytes = v1(
        "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }",
        &le_f32(&values),
    );
    // 10 + 60 + 1 bytes of preamble and header round up to 128.
    assert_eq!(bytes.len(), 128 + 24);
    let a = parse_npy(&bytes).unwrap();
    assert_eq!(a.shape(), &[2, 3]);
    assert_eq!(a.len(), 6);
    assert_eq!(a.dtype(), NpyDtype::F32);
    assert_eq!(a.as_f32(), Some(&values[..]));
    assert_eq!(a.as_f64(), None);
}

#[test]
fn reads_every_dtype_little_endian() {
    let h = |d: &str, n: usize| {
        format!("{{'descr': '{d}', 'fortran_order': False, 'shape': ({n},), }}")
    };
    let a = parse_npy(&v1(
        &h("<f8", 2),
        &[0.1f64, -1e300].map(f64::to_le_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_f64(), Some(&[0.1, -1e300][..]));
    let a = parse_npy(&v1(
        &h("<i8", 2),
        &[i64::MIN, 7].map(i64::to_le_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_i64(), Some(&[i64::MIN, 7][..]));
    let a = parse_npy(&v1(
        &h("<i4", 2),
        &[-5i32, i32::MAX].map(i32::to_le_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_i32(), Some(&[-5, i32::MAX][..]));
    let a = parse_npy(&v1(
        &h("<u4", 2),
        &[u32::MAX, 9].map(u32::to_le_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_u32(), Some(&[u32::MAX, 9][..]));
    for d in ["|u1", "<u1", ">u1", "=u1", "u1"] {
        let a = parse_npy(&v1(&h(d, 3), &[0, 128, 255])).unwrap();
        assert_eq!(a.as_u8(), Some(&[0, 128, 255][..]), "{d}");
    }
    for d in ["|b1", "<b1"] {
        let a = parse_npy(&v1(&h(d, 3), &[1, 0, 1])).unwrap();
        assert_eq!(a.as_bool(), Some(&[true, false, true][..]), "{d}");
    }
}

#[test]
fn big_endian_elements_are_swapped() {
    let h = |d: &str| format!("{{'descr': '{d}', 'fortran_order': False, 'shape': (2,), }}");
    let a = parse_npy(&v1(
        &h(">f4"),
        &[1.5f32, -0.1].map(f32::to_be_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_f32(), Some(&[1.5, -0.1][..]));
    // 1.0 as a big-endian float64 is 3F F0 00 .. 00.
    let a = parse_npy(&v1(
        &h(">f8"),
        &[0x3f, 0xf0, 0, 0, 0, 0, 0, 0, 0xc0, 0, 0, 0, 0, 0, 0, 0],
    ))
    .unwrap();
    assert_eq!(a.as_f64(), Some(&[1.0, -2.0][..]));
    let a = parse_npy(&v1(
        &h(">i8"),
        &[-2i64, 1 << 40].map(i64::to_be_bytes).concat(),
    ))
    .unwrap();
    assert_eq!(a.as_i64(), Some(&[-2, 1 << 40][..]));
    let a = parse_npy(&v1(&h(">i4"), &[0, 0, 1, 0, 0xff, 0xff, 0xff, 0xfe])).unwrap();
    assert_eq!(a.as_i32(), Some(&[256, -2][..]));
    let a = parse_npy(&v1(&h(">u4"), &[0x12, 0x34, 0x56, 0x78, 0, 0, 0, 1])).unwrap();
    assert_eq!(a.as_u32(), Some(&[0x1234_5678, 1][..]));
    // Native order: this machine's.
    let native = [3.0f32, 4.0].map(f32::to_ne_bytes).concat();
    for d in ["=f4", "f4"] {
        assert_eq!(
            parse_npy(&v1(&h(d), &native)).unwrap().as_f32(),
            Some(&[3.0, 4.0][..])
        );
    }
}

#[test]
fn fortran_order_is_transposed_to_c_order() {
    // [[1, 2, 3], [4, 5, 6]] stored column by column.
    let bytes = v1(
        "{'descr': '<i4', 'fortran_order': True, 'shape': (2, 3), }",
        &[1i32, 4, 2, 5, 3, 6].map(i32::to_le_bytes).concat(),
    );
    let a = parse_npy(&bytes).unwrap();
    assert_eq!(a.shape(), &[2, 3]);
    assert_eq!(a.as_i32(), Some(&[1, 2, 3, 4, 5, 6][..]));

    // Shape (2, 3, 4): element (i, j, k) = 100 i + 10 j + k, at Fortran offset i + 2 j + 6 k.
    let mut fortran = [0u32; 24];
    for i in 0..2 {
        for j in 0..3 {
            for k in 0..4 {
                fortran[i + 2 * j + 6 * k] = (100 * i + 10 * j + k) as u32;
            }
        }
    }
    let bytes = v1(
        "{'descr': '>u4', 'fortran_order': True, 'shape': (2, 3, 4), }",
        &fortran
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect::<Vec<_>>(),
    );
    let a = parse_npy(&bytes).unwrap();
    let c = a.as_u32().unwrap();
    for i in 0..2 {
        for j in 0..3 {
            for k in 0..4 {
                assert_eq!(c[(i * 3 + j) * 4 + k], (100 * i + 10 * j + k) as u32);
            }
        }
    }

    // One dimension, a scalar and an empty array read the same in either order.
    let bytes = v1(
        "{'descr': '|u1', 'fortran_order': True, 'shape': (3,), }",
        &[7, 8, 9],
    );
    assert_eq!(parse_npy(&bytes).unwrap().as_u8(), Some(&[7, 8, 9][..]));
    let bytes = v1(
        "{'descr': '|u1', 'fortran_order': True, 'shape': (), }",
        &[7],
    );
    assert_eq!(parse_npy(&bytes).unwrap().as_u8(), Some(&[7][..]));
    let bytes = v1(
        "{'descr': '<f8', 'fortran_order': True, 'shape': (3, 0, 2), }",
        &[],
    );
    assert_eq!(parse_npy(&bytes).unwrap().shape(), &[3, 0, 2]);
}

#[test]
fn fortran_to_c_matches_index_arithmetic() {
    // A 4-D shape with a dimension of 1 in the middle: check every element against the
    // formulas for both orders.
    let shape = [3usize, 1, 2, 5];
    let n: usize = shape.iter().product();
    let fortran: Vec<usize> = (0..n).collect();
    let c = fortran_to_c(&fortran, &shape);
    let mut expected = Vec::new();
    for a in 0..3 {
        for b in 0..1 {
            for d in 0..2 {
                for e in 0..5 {
                    expected.push(a + 3 * (b + d + 2 * e));
                }
            }
        }
    }
    assert_eq!(c, expected);
}

#[test]
fn header_syntax_variations() {
    let data = le_f32(&[1.0, 2.0, 3.0]);
    for header in [
        "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }",
        "{'descr':'<f4','fortran_order':False,'shape':(3,)}",
        "{\"shape\": (3,), \"fortran_order\": False, \"descr\": \"<f4\"}",
        "{ 'fortran_order' : False ,\n\t'shape' : ( 3 , ) ,\r\n 'descr' : '<f4' , }",
        "{'descr': '<f4', 'fortran_order': False, 'shape': (3L,), }",
        "\n {'descr': '<f4', 'fortran_order': False, 'shape': (3,)}",
    ] {
        let a = parse_npy(&v1(header, &data)).unwrap_or_else(|e| panic!("{header}: {e}"));
        assert_eq!(a.as_f32(), Some(&[1.0, 2.0, 3.0][..]), "{header}");
        assert_eq!(a.shape(), &[3]);
    }
    // Versions 2.0 and 3.0 (4-byte header length), and the 16-byte alignment of old files.
    for (major, align) in [(2, 64), (3, 64), (1, 16), (2, 1)] {
        let bytes = npy_file(
            major,
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 3), }",
            &data,
            align,
        );
        let a = parse_npy(&bytes).unwrap();
        assert_eq!(a.shape(), &[1, 3]);
        assert_eq!(a.as_f32(), Some(&[1.0, 2.0, 3.0][..]));
    }
    // A scalar holds one element; -0 is 0.
    let a = parse_npy(&v1(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
        &2.5f64.to_le_bytes(),
    ))
    .unwrap();
    assert_eq!((a.shape(), a.as_f64()), (&[][..], Some(&[2.5][..])));
    let a = parse_npy(&v1(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (-0,), }",
        &[],
    ))
    .unwrap();
    assert_eq!(a.shape(), &[0]);
}

#[test]
fn writer_matches_numpy_layout() {
    // numpy.save(f, np.array([1.0, 2.0, 3.0], dtype=np.float32)): the dict, 20 spare spaces
    // for the first axis (21 less its one digit), padding to 128 bytes, a newline.
    let a = NpyArray::new(vec![3], NpyData::F32(vec![1.0, 2.0, 3.0])).unwrap();
    let bytes = written(&a);
    let dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }";
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 118);
    assert_eq!(&bytes[10..10 + dict.len()], dict.as_bytes());
    assert!(bytes[10 + dict.len()..127].iter().all(|&b| b == b' '));
    assert_eq!(bytes[127], b'\n');
    assert_eq!(&bytes[128..], &le_f32(&[1.0, 2.0, 3.0])[..]);

    // A scalar has no axis to grow: 10 + 55 + 1 bytes round up to 128.
    let a = NpyArray::new(vec![], NpyData::U8(vec![5])).unwrap();
    let bytes = written(&a);
    let dict = "{'descr': '|u1', 'fortran_order': False, 'shape': (), }";
    assert_eq!(dict.len(), 55);
    assert_eq!(bytes.len(), 128 + 1);
    assert_eq!(&bytes[10..10 + dict.len()], dict.as_bytes());
    assert_eq!((bytes[127], bytes[128]), (b'\n', 5));
    // Thirteen 1s and a 100: the dict, with 21 - 1 spare spaces, takes 10 + 117 + 1 = 128
    // bytes exactly, and numpy's padding is never empty: 64 more.
    let mut shape = vec![1; 13];
    shape.push(100);
    let dict = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}100), }}",
        "1, ".repeat(13)
    );
    assert_eq!(dict.len() + 20, 117);
    let bytes = written(&NpyArray::new(shape, NpyData::F32(vec![0.5; 100])).unwrap());
    assert_eq!(bytes.len(), 192 + 400);
    assert_eq!(&bytes[10..10 + dict.len()], dict.as_bytes());
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), 182);
    assert_eq!(bytes[191], b'\n');
    // Many dimensions: the first gets the spare room, the rest are as Python prints them.
    let a = NpyArray::new(vec![1234, 1, 2], NpyData::Bool([true, false].repeat(1234))).unwrap();
    let bytes = written(&a);
    let text = std::str::from_utf8(&bytes[10..128]).unwrap();
    assert!(
        text.starts_with("{'descr': '|b1', 'fortran_order': False, 'shape': (1234, 1, 2), }"),
        "{text}"
    );
    assert_eq!(bytes.len(), 128 + 2468);
}

/// Elements of each type with the awkward values: signed zeros, infinities, NaNs with
/// payloads, extremes.
fn sample(dtype: NpyDtype, n: usize) -> NpyData {
    let f32s = [
        0.0,
        -0.0,
        1.5,
        f32::INFINITY,
        f32::from_bits(0x7fc0_1234),
        f32::MIN_POSITIVE / 2.0,
    ];
    let f64s = [
        -0.0,
        f64::NEG_INFINITY,
        f64::from_bits(0xfff8_0000_0000_0001),
        1e-310,
        3.0,
    ];
    let i64s = [i64::MIN, -1, 0, i64::MAX, 1 << 53];
    match dtype {
        NpyDtype::F32 => NpyData::F32((0..n).map(|i| f32s[i % f32s.len()]).collect()),
        NpyDtype::F64 => NpyData::F64((0..n).map(|i| f64s[i % f64s.len()]).collect()),
        NpyDtype::I64 => NpyData::I64((0..n).map(|i| i64s[i % i64s.len()]).collect()),
        NpyDtype::I32 => NpyData::I32((0..n).map(|i| [i32::MIN, -7, i32::MAX][i % 3]).collect()),
        NpyDtype::U32 => NpyData::U32((0..n).map(|i| [0, u32::MAX, 77][i % 3]).collect()),
        NpyDtype::U8 => NpyData::U8((0..n).map(|i| (i * 97) as u8).collect()),
        NpyDtype::Bool => NpyData::Bool((0..n).map(|i| i % 3 == 1).collect()),
    }
}

/// The elements' bit patterns, so that NaN and -0.0 compare exactly.
fn bits(d: &NpyData) -> Vec<u64> {
    match d {
        NpyData::F32(v) => v.iter().map(|x| u64::from(x.to_bits())).collect(),
        NpyData::F64(v) => v.iter().map(|x| x.to_bits()).collect(),
        NpyData::I64(v) => v.iter().map(|&x| x as u64).collect(),
        NpyData::I32(v) => v.iter().map(|&x| u64::from(x as u32)).collect(),
        NpyData::U32(v) => v.iter().map(|&x| u64::from(x)).collect(),
        NpyData::U8(v) => v.iter().map(|&x| u64::from(x)).collect(),
        NpyData::Bool(v) => v.iter().map(|&x| u64::from(x)).collect(),
    }
}

const DTYPES: [NpyDtype; 7] = [
    NpyDtype::F32,
    NpyDtype::F64,
    NpyDtype::I64,
    NpyDtype::I32,
    NpyDtype::U32,
    NpyDtype::U8,
    NpyDtype::Bool,
];

#[test]
fn round_trip_every_dtype_and_shape() {
    for dtype in DTYPES {
        for shape in [vec![], vec![0], vec![3], vec![2, 3], vec![2, 0, 4]] {
            let n = shape.iter().product();
            let a = NpyArray::new(shape.clone(), sample(dtype, n)).unwrap();
            let bytes = written(&a);
            assert_eq!(
                bytes.len() % 64,
                (n * dtype.size()) % 64,
                "{dtype:?} {shape:?}"
            );
            let text = std::str::from_utf8(&bytes[10..bytes.len() - n * dtype.size()]).unwrap();
            assert!(
                text.contains(&format!("'descr': '{}'", dtype.descr())),
                "{text}"
            );
            let back = parse_npy(&bytes).unwrap();
            assert_eq!(back.shape(), &shape[..]);
            assert_eq!(back.dtype(), dtype);
            assert_eq!(bits(back.data()), bits(a.data()), "{dtype:?} {shape:?}");
            assert_eq!(written(&back), bytes);
        }
    }
}

#[test]
fn widening_and_narrowing() {
    let a = NpyArray::new(vec![3], NpyData::I64(vec![-3, (1 << 53) + 1, 7])).unwrap();
    assert_eq!(a.to_f64_vec(), [-3.0, 9_007_199_254_740_992.0, 7.0]);
    assert_eq!(a.to_f32_lossy(), [-3.0, 9_007_199_254_740_992.0, 7.0]);
    let a = NpyArray::new(vec![2], NpyData::Bool(vec![true, false])).unwrap();
    assert_eq!(a.to_f64_vec(), [1.0, 0.0]);
    assert_eq!(a.to_f32_lossy(), [1.0, 0.0]);
    let a = NpyArray::new(vec![3], NpyData::F64(vec![0.1, 1e300, -1e-50])).unwrap();
    assert_eq!(a.to_f32_lossy(), [0.1f32, f32::INFINITY, -0.0]);
    let a = NpyArray::new(vec![2], NpyData::F32(vec![0.1, -2.0])).unwrap();
    assert_eq!(a.to_f64_vec(), [f64::from(0.1f32), -2.0]);
    let a = NpyArray::new(vec![2], NpyData::U32(vec![u32::MAX, 1])).unwrap();
    assert_eq!(a.to_f64_vec(), [4_294_967_295.0, 1.0]);
    let a = NpyArray::new(vec![1, 1], NpyData::U8(vec![200])).unwrap();
    assert_eq!(a.to_f32_lossy(), [200.0]);
    let a = NpyArray::new(vec![2], NpyData::I32(vec![i32::MIN, 16_777_217])).unwrap();
    assert_eq!(a.to_f64_vec(), [-2_147_483_648.0, 16_777_217.0]);
    assert_eq!(a.to_f32_lossy(), [-2_147_483_648.0, 16_777_216.0]);
    let (shape, data) = a.into_parts();
    assert_eq!(
        (shape, data),
        (vec![2], NpyData::I32(vec![i32::MIN, 16_777_217]))
    );
}

#[test]
fn constructor_checks_the_shape() {
    let e = NpyArray::new(vec![2, 3], NpyData::F32(vec![0.0; 5])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "shape (2, 3) holds 6 elements, but the data has 5"
    );
    let e = NpyArray::new(vec![], NpyData::U8(vec![])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "shape () holds 1 elements, but the data has 0"
    );
    let e = NpyArray::new(vec![1; 65], NpyData::U8(vec![1])).unwrap_err();
    assert_eq!(e, NpyError::TooManyDims { ndim: 65 });
    assert!(NpyArray::new(vec![1; 64], NpyData::U8(vec![1])).is_ok());
    // Zero elements, but the other dimensions' size in bytes passes isize::MAX (numpy's rule).
    let e = NpyArray::new(vec![0, 1 << 31, 1 << 31], NpyData::F64(vec![])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "shape (0, 2147483648, 2147483648) of <f8 would take more than 2^63 - 1 bytes"
    );
    assert!(NpyArray::new(vec![0, 1 << 31, 1 << 31], NpyData::U8(vec![])).is_ok());
    let a = NpyArray::new(vec![4], vec![1u32, 2, 3, 4].into()).unwrap();
    assert_eq!(a.into_data(), NpyData::U32(vec![1, 2, 3, 4]));
}

#[test]
fn preamble_errors() {
    assert_eq!(
        err(b"").to_string(),
        "not a .npy file: expected the magic string \\x93NUMPY at the start, found an empty file"
    );
    assert_eq!(
        err(b"PK\x03\x04\x14\x00\x00\x00\x08\x00").to_string(),
        "not a .npy file: expected the magic string \\x93NUMPY at the start, found \
         \"PK\\x03\\x04\\x14\\x00\\x00\\x00...\""
    );
    assert_eq!(err(b"\x93NUM"), NpyError::Truncated { len: 4, needed: 10 });
    assert_eq!(
        err(b"\x93NUMPY"),
        NpyError::Truncated { len: 6, needed: 10 }
    );
    assert_eq!(
        err(b"\x93NUMPY\x01\x00\x10").to_string(),
        "the file ends after 9 bytes, inside the .npy preamble of 10 bytes"
    );
    assert_eq!(
        err(b"\x93NUMPY\x02\x00\x10\x00\x00"),
        NpyError::Truncated {
            len: 11,
            needed: 12
        }
    );
    assert_eq!(
        err(b"\x93NUMPY\x04\x00\x10\x00").to_string(),
        "unsupported .npy format version 4.0: luxel reads versions 1.0, 2.0 and 3.0"
    );
    assert_eq!(
        err(b"\x93NUMPY\x01\x01\x10\x00"),
        NpyError::UnsupportedVersion { major: 1, minor: 1 }
    );
    // The length field promises more than follows.
    let mut bytes = v1(
        "{'descr': '<f4', 'fortran_order': False, 'shape': (0,), }",
        &[],
    );
    bytes[8..10].copy_from_slice(&1000u16.to_le_bytes());
    assert_eq!(
        err(&bytes).to_string(),
        "the header length field says 1000 bytes, but only 118 bytes follow it"
    );
    // Over 1 MiB, refused before looking for it.
    let mut bytes = b"\x93NUMPY\x02\x00".to_vec();
    bytes.extend(((1u32 << 20) + 1).to_le_bytes());
    bytes.extend(b"{}");
    assert_eq!(
        err(&bytes).to_string(),
        "the header length field says 1048577 bytes, more than the limit of 1048576 bytes"
    );
    let mut bytes = b"\x93NUMPY\x03\x00".to_vec();
    bytes.extend(u32::MAX.to_le_bytes());
    assert_eq!(
        err(&bytes),
        NpyError::HeaderTooLong {
            len: u64::from(u32::MAX)
        }
    );
}

#[test]
fn header_errors_say_where_and_what() {
    let h = |s: &str| v1(s, &[0; 4]);
    // The header starts at byte 10.
    assert_eq!(
        header_message(&h("['descr', '<f4']")),
        "byte 10: the header must be a dict such as {'descr': '<f4', 'fortran_order': False, \
         'shape': (3,)}, found ['descr', '<f4']"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4', 'fortran_order': False}")),
        "byte 64: the header has no 'shape' key"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'shape': (1,), 'fortran_order': False, 'shape': (1,)}"
        )),
        "byte 66: the key 'shape' appears twice"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'x': 1}"
        )),
        "byte 66: unexpected key 'x': a .npy header holds exactly 'descr', 'fortran_order' and \
         'shape'"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4', 'fortran_order': 0, 'shape': (1,)}")),
        "byte 44: 'fortran_order' must be True or False, found 0"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4', 'fortran_order': False, 'shape': (1)}")),
        "byte 60: 'shape' must be a tuple of integers, found (1) (one dimension is written \
         with a comma: (3,))"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4', 'fortran_order': False, 'shape': [1]}")),
        "byte 60: 'shape' must be a tuple of integers, found [1]"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2, -3)}"
        )),
        "byte 64: dimension -3 of 'shape' is negative"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,)}"
        )),
        "byte 61: dimension 99999999999999999999 of 'shape' is too large"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': ('1',)}"
        )),
        "byte 61: 'shape' must hold integers, found '1'"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1.0,)}"
        )),
        "byte 61: expected an integer, found '1.0'"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': false, 'shape': (1,)}"
        )),
        "byte 44: unexpected name 'false': a header holds only strings, integers, True, False, \
         None, tuples, lists and dicts"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4' 'fortran_order': False, 'shape': (1,)}")),
        "byte 26: expected ',' or '}', found \"'\""
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1,)} x"
        )),
        "byte 66: expected only spaces after the header's dict, found 'x'"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4, 'fortran_order': False, 'shape': (1,)}")),
        "byte 27: expected ',' or '}', found 'f'"
    );
    assert_eq!(
        header_message(&h("{'descr': '<f4}")),
        "byte 20: a string is not closed before the end of its line"
    );
    assert_eq!(
        header_message(&h("{'descr' '<f4'}")),
        "byte 19: expected ':' after a key, found \"'\""
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (1,),, }"
        )),
        "byte 65: expected a value (a string, an integer, True, False or a tuple), found ','"
    );
    assert_eq!(
        header_message(&h(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (- 1,)}"
        )),
        "byte 61: expected digits after '-', found a space"
    );
    assert_eq!(
        header_message(&h("{1: 2}")),
        "byte 11: expected a key string, found 1"
    );
    assert_eq!(
        header_message(&v1("{'descr': '<f4', \u{e9}}", &[])),
        "byte 27: expected a value (a string, an integer, True, False or a tuple), found byte \
         0xc3"
    );
    let deep = format!("{{'descr': {}1{}}}", "[".repeat(40), "]".repeat(40));
    assert_eq!(
        header_message(&h(&deep)),
        "byte 52: values nest more than 32 levels deep"
    );
    // The header may not be empty.
    assert_eq!(
        header_message(&npy_file(1, "", &[], 1)),
        "byte 11: expected a value (a string, an integer, True, False or a tuple), found the \
         end of the header"
    );
}

#[test]
fn unsupported_dtypes_are_named() {
    let h = |d: &str| {
        v1(
            &format!("{{'descr': {d}, 'fortran_order': False, 'shape': (1,)}}"),
            &[0; 8],
        )
    };
    for (descr, shown) in [
        ("'<i2'", "'<i2'"),
        ("'|O'", "'|O'"),
        ("'<U10'", "'<U10'"),
        ("'|f4'", "'|f4'"),
        ("'<c16'", "'<c16'"),
        ("'<M8[ns]'", "'<M8[ns]'"),
        ("''", "''"),
        (
            "[('x', '<f4'), ('y', '<f4')]",
            "[('x', '<f4'), ('y', '<f4')]",
        ),
        ("None", "None"),
    ] {
        let e = err(&h(descr));
        assert_eq!(
            e,
            NpyError::UnsupportedDtype {
                descr: shown.into()
            },
            "{descr}"
        );
        assert!(e
            .to_string()
            .starts_with(&format!("dtype {shown} is not supported: luxel reads")));
    }
}

#[test]
fn data_length_must_match_the_header() {
    let h = "{'descr': '<f4', 'fortran_order': False, 'shape': (1000, 6), }";
    let e = err(&v1(h, &[0; 1200]));
    assert_eq!(
        e.to_string(),
        "header says shape (1000, 6) of <f4: 24000 bytes, but the file holds 1200 bytes of data"
    );
    // Trailing bytes: numpy never writes them.
    let e = err(&v1(h, &[0; 24001]));
    assert_eq!(
        e,
        NpyError::DataLength {
            shape: vec![1000, 6],
            descr: "<f4".into(),
            expected: 24000,
            found: 24001
        }
    );
    // A scalar needs one element; big-endian names its order.
    let e = err(&v1(
        "{'descr': '>f8', 'fortran_order': False, 'shape': (), }",
        &[0; 4],
    ));
    assert_eq!(
        e.to_string(),
        "header says shape () of >f8: 8 bytes, but the file holds 4 bytes of data"
    );
    // A huge promise over a tiny file: refused on the length, nothing allocated for it.
    let e = err(&v1(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000, 1000000, 1000), }",
        &[0; 8],
    ));
    assert_eq!(
        e.to_string(),
        "header says shape (1000000, 1000000, 1000) of <f8: 8000000000000000 bytes, but the file \
         holds 8 bytes of data"
    );
    // Past isize::MAX bytes, and past u64 entirely.
    let e = err(&v1(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296), }",
        &[],
    ));
    assert_eq!(
        e.to_string(),
        "shape (4294967296, 4294967296) of <f8 would take more than 2^63 - 1 bytes"
    );
    let e = err(&v1(
        "{'descr': '|u1', 'fortran_order': False, 'shape': (0, 18446744073709551615, 2), }",
        &[],
    ));
    assert!(matches!(e, NpyError::TooLarge { .. }), "{e}");
    let dims = vec!["1"; 65].join(", ");
    let e = err(&v1(
        &format!("{{'descr': '|u1', 'fortran_order': False, 'shape': ({dims}), }}"),
        &[0],
    ));
    assert_eq!(
        e.to_string(),
        "shape has 65 dimensions; at most 64 are allowed"
    );
}

#[test]
fn bools_must_be_zero_or_one() {
    let bytes = v1(
        "{'descr': '|b1', 'fortran_order': False, 'shape': (4,), }",
        &[1, 0, 2, 1],
    );
    let e = err(&bytes);
    assert_eq!(
        e,
        NpyError::InvalidBool {
            location: Location::Byte(130),
            index: 2,
            byte: 2
        }
    );
    assert_eq!(
        e.to_string(),
        "byte 130: bool element 2 is the byte 0x02; a bool must be 0 or 1"
    );
}

#[test]
fn files_by_path() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.npy");
    let a = NpyArray::new(vec![2, 2], NpyData::F64(vec![1.0, 2.0, 3.0, 4.0])).unwrap();
    write_npy_file(&p, &a).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), written(&a));
    assert_eq!(read_npy_file(&p).unwrap(), a);

    let e = read_npy_file(&d.path().join("missing.npy")).unwrap_err();
    assert!(matches!(e, NpyReadError::Io { .. }), "{e}");
    assert!(
        e.to_string()
            .ends_with("missing.npy: no such file or folder"),
        "{e}"
    );
    let e = read_npy_file(d.path()).unwrap_err();
    assert!(
        e.to_string()
            .ends_with(": is a folder, expected an array file"),
        "{e}"
    );
    std::fs::write(&p, b"\x93NUMPY\x09\x00\x00\x00").unwrap();
    let e = read_npy_file(&p).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: unsupported .npy format version 9.0: luxel reads versions 1.0, 2.0 and 3.0",
            p.display()
        )
    );
    #[cfg(unix)]
    {
        let e = read_npy_file(Path::new("/dev/null")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/null: is a character device, expected an array file"
        );
    }
    // A failed write leaves no file.
    let e = write_npy_file(&d.path().join("no/such/folder.npy"), &a).unwrap_err();
    assert!(matches!(e, WriteError::NoFolder { .. }), "{e}");
}
