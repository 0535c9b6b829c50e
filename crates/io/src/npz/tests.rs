//! `.npz` tests: archives built by hand from the ZIP specification (APPNOTE.TXT), the
//! writer's output, every error, and the reference rays written by numpy.

use super::*;
use crate::npy::{write_npy, NpyData, NpyDtype};

/// One member of a hand-built archive.
#[derive(Clone)]
struct Member {
    name: Vec<u8>,
    /// The bytes as stored in the archive (deflated or not).
    stored: Vec<u8>,
    uncompressed: u64,
    crc: u32,
    method: u16,
    flags: u16,
    /// Local header sizes 0xFFFFFFFF with a ZIP64 extra field, as numpy's `force_zip64`.
    zip64_local: bool,
    /// Central directory sizes and offset 0xFFFFFFFF with a ZIP64 extra field.
    zip64_central: bool,
    /// A different name in the local header.
    local_name: Option<Vec<u8>>,
}

impl Member {
    fn stored(name: &str, content: &[u8]) -> Self {
        Member {
            name: name.as_bytes().to_vec(),
            stored: content.to_vec(),
            uncompressed: content.len() as u64,
            crc: crc32fast::hash(content),
            method: 0,
            flags: 0,
            zip64_local: false,
            zip64_central: false,
            local_name: None,
        }
    }

    fn deflated(name: &str, content: &[u8]) -> Self {
        Member {
            stored: miniz_oxide::deflate::compress_to_vec(content, 6),
            method: 8,
            ..Member::stored(name, content)
        }
    }
}

/// Options for the end of a hand-built archive.
#[derive(Default)]
struct End {
    zip64: bool,
    comment: Vec<u8>,
}

fn le16(out: &mut Vec<u8>, v: u16) {
    out.extend(v.to_le_bytes());
}
fn le32(out: &mut Vec<u8>, v: u32) {
    out.extend(v.to_le_bytes());
}
fn le64(out: &mut Vec<u8>, v: u64) {
    out.extend(v.to_le_bytes());
}

/// A ZIP archive laid out as APPNOTE.TXT describes (local headers and data, the central
/// directory, the ZIP64 end record and locator if asked, the end record), written here
/// independently of the writer under test. Flag bit 3 gets a data descriptor after the data
/// and zeros in the local header.
fn zip(members: &[Member], end: &End) -> Vec<u8> {
    let mut out = Vec::new();
    let mut offsets = Vec::new();
    for m in members {
        offsets.push(out.len() as u64);
        let descriptor = m.flags & 8 != 0;
        let name = m.local_name.as_ref().unwrap_or(&m.name);
        le32(&mut out, 0x0403_4b50);
        le16(&mut out, 45);
        le16(&mut out, m.flags);
        le16(&mut out, m.method);
        le16(&mut out, 0);
        le16(&mut out, 0x21);
        le32(&mut out, if descriptor { 0 } else { m.crc });
        let (c, u) = if m.zip64_local {
            (u32::MAX, u32::MAX)
        } else if descriptor {
            (0, 0)
        } else {
            (m.stored.len() as u32, m.uncompressed as u32)
        };
        le32(&mut out, c);
        le32(&mut out, u);
        le16(&mut out, name.len() as u16);
        le16(&mut out, if m.zip64_local { 20 } else { 0 });
        out.extend(name);
        if m.zip64_local {
            le16(&mut out, 1);
            le16(&mut out, 16);
            le64(&mut out, m.uncompressed);
            le64(&mut out, m.stored.len() as u64);
        }
        out.extend(&m.stored);
        if descriptor {
            le32(&mut out, 0x0807_4b50);
            le32(&mut out, m.crc);
            le32(&mut out, m.stored.len() as u32);
            le32(&mut out, m.uncompressed as u32);
        }
    }
    let dir_offset = out.len() as u64;
    for (m, &offset) in members.iter().zip(&offsets) {
        le32(&mut out, 0x0201_4b50);
        le16(&mut out, 45);
        le16(&mut out, 45);
        le16(&mut out, m.flags);
        le16(&mut out, m.method);
        le16(&mut out, 0);
        le16(&mut out, 0x21);
        le32(&mut out, m.crc);
        if m.zip64_central {
            le32(&mut out, u32::MAX);
            le32(&mut out, u32::MAX);
        } else {
            le32(&mut out, m.stored.len() as u32);
            le32(&mut out, m.uncompressed as u32);
        }
        le16(&mut out, m.name.len() as u16);
        le16(&mut out, if m.zip64_central { 28 } else { 0 });
        le16(&mut out, 0);
        le16(&mut out, 0);
        le16(&mut out, 0);
        le32(&mut out, 0);
        le32(
            &mut out,
            if m.zip64_central {
                u32::MAX
            } else {
                offset as u32
            },
        );
        out.extend(&m.name);
        if m.zip64_central {
            le16(&mut out, 1);
            le16(&mut out, 24);
            le64(&mut out, m.uncompressed);
            le64(&mut out, m.stored.len() as u64);
            le64(&mut out, offset);
        }
    }
    let dir_size = out.len() as u64 - dir_offset;
    let n = members.len() as u64;
    if end.zip64 {
        let record = out.len() as u64;
        le32(&mut out, 0x0606_4b50);
        le64(&mut out, 44);
        le16(&mut out, 45);
        le16(&mut out, 45);
        le32(&mut out, 0);
        le32(&mut out, 0);
        le64(&mut out, n);
        le64(&mut out, n);
        le64(&mut out, dir_size);
        le64(&mut out, dir_offset);
        le32(&mut out, 0x0706_4b50);
        le32(&mut out, 0);
        le64(&mut out, record);
        le32(&mut out, 1);
    }
    le32(&mut out, 0x0605_4b50);
    le16(&mut out, 0);
    le16(&mut out, 0);
    let (n16, size32, offset32) = if end.zip64 {
        (u16::MAX, u32::MAX, u32::MAX)
    } else {
        (n as u16, dir_size as u32, dir_offset as u32)
    };
    le16(&mut out, n16);
    le16(&mut out, n16);
    le32(&mut out, size32);
    le32(&mut out, offset32);
    le16(&mut out, end.comment.len() as u16);
    out.extend(&end.comment);
    out
}

fn npy_of(a: &NpyArray) -> Vec<u8> {
    let mut out = Vec::new();
    write_npy(&mut out, a).unwrap();
    out
}

fn f32s(v: &[f32]) -> NpyArray {
    NpyArray::new(vec![v.len()], NpyData::F32(v.to_vec())).unwrap()
}

fn i64s(v: &[i64]) -> NpyArray {
    NpyArray::new(vec![v.len()], NpyData::I64(v.to_vec())).unwrap()
}

fn err(bytes: &[u8]) -> NpzError {
    parse_npz(bytes).expect_err("the archive must be refused")
}

fn npz(arrays: &[(&str, &NpyArray)]) -> Vec<u8> {
    let mut out = Vec::new();
    write_npz(&mut out, arrays).unwrap();
    out
}

#[test]
fn reads_hand_built_stored_and_deflated_archives() {
    let a = f32s(&[1.0, -2.5, 3.0]);
    let b = i64s(&[7; 300]);
    for members in [
        vec![
            Member::stored("a.npy", &npy_of(&a)),
            Member::stored("b.npy", &npy_of(&b)),
        ],
        vec![
            Member::deflated("a.npy", &npy_of(&a)),
            Member::deflated("b.npy", &npy_of(&b)),
        ],
        // numpy's savez: ZIP64 sizes in the local headers only.
        vec![
            Member {
                zip64_local: true,
                ..Member::deflated("a.npy", &npy_of(&a))
            },
            Member {
                zip64_local: true,
                ..Member::stored("b.npy", &npy_of(&b))
            },
        ],
        // ZIP64 everywhere in the directory.
        vec![
            Member {
                zip64_central: true,
                ..Member::stored("a.npy", &npy_of(&a))
            },
            Member {
                zip64_central: true,
                zip64_local: true,
                ..Member::deflated("b.npy", &npy_of(&b))
            },
        ],
        // Data descriptors: the local header knows no sizes.
        vec![
            Member {
                flags: 8,
                ..Member::deflated("a.npy", &npy_of(&a))
            },
            Member {
                flags: 8,
                ..Member::stored("b.npy", &npy_of(&b))
            },
        ],
    ] {
        for end in [
            End::default(),
            End {
                zip64: true,
                comment: Vec::new(),
            },
            End {
                zip64: false,
                comment: b"made by hand PK\x05\x06 with a fake signature".to_vec(),
            },
        ] {
            let arrays = parse_npz(&zip(&members, &end)).unwrap();
            assert_eq!(arrays.len(), 2);
            assert_eq!((arrays[0].0.as_str(), &arrays[0].1), ("a", &a));
            assert_eq!((arrays[1].0.as_str(), &arrays[1].1), ("b", &b));
        }
    }
    // The deflated member really is smaller: 300 equal int64s compress well.
    let m = Member::deflated("b.npy", &npy_of(&b));
    assert!(m.stored.len() < 200, "{}", m.stored.len());
    // An archive without members.
    assert_eq!(parse_npz(&zip(&[], &End::default())).unwrap(), vec![]);
}

#[test]
fn writer_round_trip_every_dtype() {
    let arrays = [
        NpyArray::new(vec![2, 2], NpyData::F32(vec![0.5, -0.0, f32::NAN, 1e-40])).unwrap(),
        NpyArray::new(vec![], NpyData::F64(vec![f64::INFINITY])).unwrap(),
        NpyArray::new(vec![0, 3], NpyData::I64(vec![])).unwrap(),
        NpyArray::new(vec![3], NpyData::I32(vec![-1, 0, i32::MAX])).unwrap(),
        NpyArray::new(vec![1, 2], NpyData::U32(vec![u32::MAX, 5])).unwrap(),
        NpyArray::new(vec![4], NpyData::U8(vec![0, 1, 254, 255])).unwrap(),
        NpyArray::new(vec![2, 1], NpyData::Bool(vec![true, false])).unwrap(),
    ];
    let names = [
        "f32",
        "f64 scalar",
        "",
        "i32/in/a/folder",
        "u32",
        "ünïcödé",
        "b",
    ];
    let pairs: Vec<(&str, &NpyArray)> = names.iter().copied().zip(&arrays).collect();
    for force_zip64 in [false, true] {
        let mut bytes = Vec::new();
        write_zip(&mut bytes, &pairs, force_zip64).unwrap();
        let back = parse_npz(&bytes).unwrap();
        assert_eq!(back.len(), arrays.len());
        for ((name, a), (back_name, b)) in pairs.iter().zip(&back) {
            assert_eq!(name, back_name);
            assert_eq!(a.shape(), b.shape());
            // Bit for bit, NaN included: compare the encodings.
            assert_eq!(npy_of(a), npy_of(b), "{name}");
        }
        // The directory names the members in order, with the sizes and CRCs of their .npy
        // encodings (checked here against the bytes, not the writer's bookkeeping).
        let (entries, _) = read_directory(&bytes).unwrap();
        for (e, (name, a)) in entries.iter().zip(&pairs) {
            let content = npy_of(a);
            assert_eq!(e.name, format!("{name}.npy"));
            assert_eq!(e.method, 0);
            assert_eq!(e.uncompressed, content.len() as u64);
            assert_eq!(e.crc, crc32fast::hash(&content));
            let start =
                e.local_offset as usize + 30 + e.name.len() + if force_zip64 { 20 } else { 0 };
            assert_eq!(&bytes[start..start + content.len()], &content[..]);
        }
        // Non-ASCII names carry the UTF-8 flag (bit 11) in both headers.
        let e = &entries[5];
        assert_eq!(e.flags, 0x0800);
        assert_eq!(u16_at(&bytes, e.local_offset + 6), Some(0x0800));
        // ZIP64 end records when forced, none otherwise.
        let locator = bytes.len() - 22 - 20;
        assert_eq!(
            u32_at(&bytes, locator as u64) == Some(ZIP64_LOCATOR_SIG),
            force_zip64
        );
    }
    // The plain layout: local header at 0 with the 1980-01-01 date, a 22-byte end record.
    let bytes = npz(&pairs[..1]);
    let content = npy_of(&arrays[0]);
    assert_eq!(&bytes[..4], b"PK\x03\x04");
    assert_eq!(u16_at(&bytes, 4), Some(20));
    assert_eq!(
        (u16_at(&bytes, 10), u16_at(&bytes, 12)),
        (Some(0), Some(0x21))
    );
    assert_eq!(u32_at(&bytes, 18), Some(content.len() as u32));
    assert_eq!(u32_at(&bytes, 22), Some(content.len() as u32));
    assert_eq!(bytes.len(), 30 + 7 + content.len() + 46 + 7 + 22);
    assert_eq!(&bytes[bytes.len() - 22..bytes.len() - 18], b"PK\x05\x06");
    // No arrays: just the end record.
    assert_eq!(
        npz(&[]),
        b"PK\x05\x06"
            .iter()
            .copied()
            .chain([0; 18])
            .collect::<Vec<_>>()
    );
}

#[test]
fn writer_refuses_names_that_would_not_read_back() {
    let a = f32s(&[1.0]);
    let mut out = Vec::new();
    let e = write_npz(&mut out, &[("x", &a), ("y", &a), ("x", &a)]).unwrap_err();
    assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    assert_eq!(e.to_string(), "two arrays are named 'x'");
    let e = write_npz(&mut out, &[("a\0b", &a)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "array name 'a\\0b' holds a NUL byte, which zip tools cut names at"
    );
    let long = "n".repeat(65_532);
    let e = write_npz(&mut out, &[(&long, &a)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "an array name of 65532 bytes is longer than a ZIP member name may be"
    );
    assert!(
        out.is_empty(),
        "nothing is written before the names are checked"
    );
    let long = "n".repeat(65_531);
    write_npz(&mut out, &[(&long, &a)]).unwrap();
    assert_eq!(parse_npz(&out).unwrap()[0].0, long);
}

#[test]
fn not_a_zip_archive() {
    let searched = |e: NpzError| match e {
        NpzError::NotZip { searched } => searched,
        e => panic!("{e:?}"),
    };
    assert_eq!(searched(err(b"")), 0);
    assert_eq!(searched(err(&npy_of(&f32s(&[1.0; 100])))), 528);
    assert_eq!(
        err(&[0; 100_000]).to_string(),
        "not a ZIP archive (an .npz file is one): no end-of-central-directory record in its \
         last 65557 bytes"
    );
    // A truncated archive: the end record's comment length no longer reaches the end.
    let bytes = npz(&[("a", &f32s(&[1.0]))]);
    assert_eq!(searched(err(&bytes[..bytes.len() - 1])), bytes.len() - 1);
    // Trailing bytes after the end record, likewise.
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(err(&longer), NpzError::NotZip { .. }));
}

#[test]
fn member_errors_name_the_member() {
    let content = npy_of(&f32s(&[1.0, 2.0]));
    let one = |m: Member| err(&zip(&[m], &End::default()));
    assert_eq!(
        one(Member {
            flags: 1,
            ..Member::stored("a.npy", &content)
        })
        .to_string(),
        "member 'a.npy' is encrypted; luxel reads only unencrypted archives"
    );
    assert_eq!(
        one(Member {
            flags: 0x40,
            ..Member::stored("a.npy", &content)
        }),
        NpzError::Encrypted {
            name: "a.npy".into()
        }
    );
    assert_eq!(
        one(Member {
            method: 12,
            ..Member::stored("a.npy", &content)
        })
        .to_string(),
        "member 'a.npy' uses compression method 12 (bzip2); luxel reads stored (0) and deflated \
         (8) members"
    );
    assert_eq!(
        one(Member::stored("a.txt", &content)).to_string(),
        "member 'a.txt': the name does not end in .npy (an .npz archive holds only .npy arrays)"
    );
    assert_eq!(
        one(Member::stored("dir/", &[])).to_string(),
        "member 'dir/': the name does not end in .npy (an .npz archive holds only .npy arrays)"
    );
    assert_eq!(
        one(Member {
            name: b"\xff.npy".to_vec(),
            ..Member::stored("", &content)
        })
        .to_string(),
        "member '\u{fffd}.npy': the name is not valid UTF-8"
    );
    assert_eq!(
        one(Member::stored("a\0.npy", &content)).to_string(),
        "member 'a\\0.npy': the name holds a NUL byte"
    );
    let two = zip(
        &[
            Member::stored("a.npy", &content),
            Member::stored("a.npy", &content),
        ],
        &End::default(),
    );
    assert_eq!(err(&two).to_string(), "member 'a.npy' appears twice");
    assert_eq!(
        one(Member {
            crc: 0x1234_5678,
            ..Member::stored("a.npy", &content)
        })
        .to_string(),
        format!(
            "member 'a.npy' fails its CRC-32 check: the central directory says 0x12345678, the \
             data gives {:#010x}",
            crc32fast::hash(&content)
        )
    );
    // The member's own error, wrapped.
    let bad = &content[..content.len() - 1];
    assert_eq!(
        one(Member::deflated("a.npy", bad)).to_string(),
        "member 'a.npy': header says shape (2,) of <f4: 8 bytes, but the file holds 7 bytes of \
         data"
    );
    assert!(matches!(
        one(Member::stored("a.npy", b"hello")),
        NpzError::Npy {
            source: NpyError::NotNpy { .. },
            ..
        }
    ));
}

#[test]
fn sizes_are_checked_before_and_while_inflating() {
    let content = npy_of(&i64s(&[3; 1000]));
    let m = Member::deflated("a.npy", &content);
    let one = |m: Member| err(&zip(&[m], &End::default()));
    // Declaring more than deflate can produce: refused before inflating anything.
    let declared = m.stored.len() as u64 * 1032 + (1 << 20) + 1;
    assert_eq!(
        one(Member {
            uncompressed: declared,
            zip64_central: true,
            ..m.clone()
        })
        .to_string(),
        format!(
            "member 'a.npy' declares {declared} bytes from {} compressed bytes, more than deflate \
             can produce from them (1032 to 1)",
            m.stored.len()
        )
    );
    // At the ratio's limit the declared size passes the check, and inflating finds the truth.
    let declared = m.stored.len() as u64 * 1032 + (1 << 20);
    assert_eq!(
        one(Member {
            uncompressed: declared,
            zip64_central: true,
            ..m.clone()
        }),
        NpzError::SizeMismatch {
            name: "a.npy".into(),
            declared,
            actual: content.len() as u64
        }
    );
    // Beyond 4 GiB, refused whatever the compressed size says (the data need not be there).
    let mut huge = zip(
        &[Member {
            zip64_central: true,
            ..m.clone()
        }],
        &End::default(),
    );
    let (entries, _) = read_directory(&huge).unwrap();
    let extra = entries[0].header_at as usize + 46 + 5 + 4;
    huge[extra..extra + 8].copy_from_slice(&(5u64 << 30).to_le_bytes());
    huge[extra + 8..extra + 16].copy_from_slice(&(100u64 << 20).to_le_bytes());
    assert_eq!(
        err(&huge).to_string(),
        "member 'a.npy' declares 5368709120 bytes from 104857600 compressed bytes, more than \
         the limit of 4294967296 bytes for a deflated member"
    );
    // Inflating past the declared size stops there.
    assert_eq!(
        one(Member {
            uncompressed: 100,
            ..m.clone()
        })
        .to_string(),
        "member 'a.npy': inflates to more than the 100 bytes the central directory declares"
    );
    assert_eq!(
        one(Member {
            uncompressed: content.len() as u64 - 1,
            ..m.clone()
        })
        .to_string(),
        format!(
            "member 'a.npy': inflates to more than the {} bytes the central directory declares",
            content.len() - 1
        )
    );
    // Fewer bytes than declared.
    assert_eq!(
        one(Member {
            uncompressed: content.len() as u64 + 1,
            ..m.clone()
        })
        .to_string(),
        format!(
            "member 'a.npy' holds {} bytes, but the central directory says {}",
            content.len(),
            content.len() + 1
        )
    );
    // A cut stream, and garbage.
    let mut cut = m.clone();
    cut.stored.truncate(cut.stored.len() / 2);
    let e = one(cut);
    assert!(
        matches!(&e, NpzError::Inflate { message, .. } if message.starts_with("the deflate stream ends before its last block")),
        "{e}"
    );
    let garbage = Member {
        stored: vec![0xff; 64],
        ..m.clone()
    };
    let e = one(garbage);
    assert!(
        matches!(&e, NpzError::Inflate { message, .. } if message.starts_with("the deflate stream is corrupt")),
        "{e}"
    );
    // A stored member's two sizes must agree.
    let e = one(Member {
        uncompressed: 5,
        ..Member::stored("a.npy", &content)
    });
    assert!(
        e.to_string()
            .contains("is stored (not compressed), but its sizes differ"),
        "{e}"
    );
}

#[test]
fn structure_errors_say_where() {
    let content = npy_of(&f32s(&[1.0, 2.0]));
    let good = zip(&[Member::stored("a.npy", &content)], &End::default());
    let eocd = good.len() - 22;
    let dir = eocd - 46 - 5;
    let patched = |at: usize, bytes: &[u8]| {
        let mut b = good.clone();
        b[at..at + bytes.len()].copy_from_slice(bytes);
        b
    };
    let message = |b: &[u8]| err(b).to_string();
    // The end record's directory size and offset.
    assert_eq!(
        message(&patched(eocd + 12, &1000u32.to_le_bytes())),
        format!(
            "byte {eocd}: the central directory is said to be 1000 bytes at byte {dir}, which \
             runs past the end records at byte {eocd}"
        )
    );
    assert_eq!(
        message(&patched(eocd + 8, &[3, 0, 3, 0])),
        format!(
            "byte {eocd}: the end record says 3 entries, but a 51-byte central directory holds \
             at most 1"
        )
    );
    assert_eq!(
        message(&patched(eocd + 4, &[1, 0])),
        format!(
            "byte {eocd}: the archive is split over several disks (this is disk 1, the directory \
             starts on disk 0); luxel reads single-file archives"
        )
    );
    assert_eq!(
        message(&patched(eocd + 16, &(dir as u32 + 1).to_le_bytes()))
            .split(':')
            .next(),
        Some(format!("byte {eocd}").as_str())
    );
    // The central directory entry itself.
    assert_eq!(
        message(&patched(dir, b"PK\x01\x03")),
        format!("byte {dir}: expected central directory entry 0 (signature PK\\x01\\x02)")
    );
    assert_eq!(
        message(&patched(dir + 28, &[200, 0])),
        format!(
            "byte {dir}: central directory entry 0's name, extra field and comment (200, 0 and \
             0 bytes) run past the end of the directory"
        )
    );
    assert_eq!(
        message(&patched(dir + 20, &u32::MAX.to_le_bytes())),
        format!(
            "byte {dir}: member 'a.npy' has sizes or offsets marked 0xFFFFFFFF but no ZIP64 \
             extra field"
        )
    );
    assert_eq!(
        message(&patched(dir + 34, &[2, 0])),
        format!("byte {dir}: member 'a.npy' starts on disk 2; luxel reads single-file archives")
    );
    // The local header: a wrong offset, a different name, data running into the directory.
    assert_eq!(
        message(&patched(dir + 42, &[1, 0, 0, 0])),
        format!(
            "byte 1: member 'a.npy''s local header should be here (signature PK\\x03\\x04), as \
             its central directory entry at byte {dir} says"
        )
    );
    assert_eq!(
        message(&patched(30, b"b")),
        "byte 0: member 'a.npy''s local header names it 'b.npy'"
    );
    assert_eq!(
        message(&patched(28, &[6, 0])),
        format!(
            "byte 0: member 'a.npy''s {} bytes of data at byte {} run past the start of the \
             central directory at byte {dir}",
            content.len(),
            35 + 6
        )
    );
}

#[test]
fn overlapping_members_are_refused() {
    // Two directory entries for distinct names whose local headers and data overlap: the
    // second starts inside the first's data, where a second local header hides.
    let inner = Member::stored("b.npy", &npy_of(&f32s(&[2.0])));
    let inner_zip = zip(std::slice::from_ref(&inner), &End::default());
    let inner_len = 30 + 5 + inner.stored.len();
    // The first member's "data" is the whole second member (local header and data).
    let outer_content = inner_zip[..inner_len].to_vec();
    let mut outer = Member::stored("a.npy", &outer_content);
    outer.crc = crc32fast::hash(&outer_content);
    let mut bytes = zip(&[outer], &End::default());
    // Append a directory entry for b.npy pointing at byte 35 (inside a.npy's data), and
    // rebuild the end record for two entries.
    let eocd = bytes.len() - 22;
    let dir_offset = u32_at(&bytes, eocd as u64 + 16).unwrap() as usize;
    let mut dir = bytes[dir_offset..eocd].to_vec();
    let b_entry_at = inner_zip.len() - 22 - (46 + 5);
    let mut b_entry = inner_zip[b_entry_at..inner_zip.len() - 22].to_vec();
    b_entry[42..46].copy_from_slice(&35u32.to_le_bytes());
    dir.extend(&b_entry);
    bytes.truncate(dir_offset);
    bytes.extend(&dir);
    le32(&mut bytes, 0x0605_4b50);
    le16(&mut bytes, 0);
    le16(&mut bytes, 0);
    le16(&mut bytes, 2);
    le16(&mut bytes, 2);
    le32(&mut bytes, dir.len() as u32);
    le32(&mut bytes, dir_offset as u32);
    le16(&mut bytes, 0);
    assert_eq!(
        err(&bytes).to_string(),
        "byte 35: member 'b.npy' starts inside member 'a.npy' (members must not overlap)"
    );
}

#[test]
fn zip64_records_are_checked() {
    let content = npy_of(&f32s(&[1.0]));
    let good = zip(
        &[Member::stored("a.npy", &content)],
        &End {
            zip64: true,
            comment: vec![],
        },
    );
    let locator = good.len() - 22 - 20;
    let record = locator - 56;
    let patched = |at: usize, bytes: &[u8]| {
        let mut b = good.clone();
        b[at..at + bytes.len()].copy_from_slice(bytes);
        b
    };
    assert_eq!(parse_npz(&good).unwrap().len(), 1);
    assert_eq!(
        err(&patched(locator + 16, &[2, 0, 0, 0])).to_string(),
        format!(
            "byte {locator}: the ZIP64 locator says the archive has 2 disks; luxel reads \
             single-file archives"
        )
    );
    assert_eq!(
        err(&patched(locator + 8, &(locator as u64).to_le_bytes())).to_string(),
        format!(
            "byte {locator}: the ZIP64 locator points to byte {locator}, which leaves no room \
             for the 56-byte ZIP64 end record before the locator"
        )
    );
    assert_eq!(
        err(&patched(record, b"PK\x06\x07")).to_string(),
        format!(
            "byte {record}: the ZIP64 locator points here, but there is no ZIP64 \
             end-of-central-directory record"
        )
    );
    assert_eq!(
        err(&patched(record + 32, &5u64.to_le_bytes()))
            .to_string()
            .split(':')
            .next(),
        Some(format!("byte {record}").as_str())
    );
    // A ZIP64 extra field too short for what the directory marks, and a broken extra list.
    let m = Member {
        zip64_central: true,
        ..Member::stored("a.npy", &content)
    };
    let mut b = zip(&[m], &End::default());
    let (entries, _) = read_directory(&b).unwrap();
    let extra = entries[0].header_at as usize + 46 + 5;
    b[extra + 2..extra + 4].copy_from_slice(&16u16.to_le_bytes());
    // The remaining 8 bytes read as two empty fields of id 0.
    assert_eq!(
        err(&b).to_string(),
        format!(
            "byte {}: member 'a.npy''s ZIP64 extra field is 16 bytes, too short to hold its \
             local header offset",
            entries[0].header_at
        )
    );
    b[extra + 2..extra + 4].copy_from_slice(&30u16.to_le_bytes());
    assert_eq!(
        err(&b).to_string(),
        format!("byte {extra}: extra field 0x0001 says 30 bytes, but only 24 remain")
    );
}

#[test]
fn files_by_path() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("rays.npz");
    let a = f32s(&[1.0, 2.0]);
    let b = i64s(&[-1, 5]);
    write_npz_file(&p, &[("a", &a), ("b", &b)]).unwrap();
    let back = read_npz_file(&p).unwrap();
    assert_eq!(
        back,
        vec![("a".to_string(), a.clone()), ("b".to_string(), b)]
    );
    std::fs::write(&p, b"PK\x05\x06").unwrap();
    let e = read_npz_file(&p).unwrap_err();
    assert!(matches!(
        e,
        NpyReadError::Npz {
            source: NpzError::NotZip { searched: 4 },
            ..
        }
    ));
    assert!(
        e.to_string()
            .starts_with(&format!("{}: not a ZIP archive", p.display())),
        "{e}"
    );
    let e = read_npz_file(d.path()).unwrap_err();
    assert!(matches!(e, NpyReadError::IsDirectory { .. }), "{e}");
    // A refused name leaves an existing file as it was.
    let e = write_npz_file(&p, &[("x", &a), ("x", &a)]).unwrap_err();
    assert!(e.to_string().contains("two arrays are named 'x'"), "{e}");
    assert_eq!(std::fs::read(&p).unwrap(), b"PK\x05\x06");
}

/// The raw bytes of each member, through the reader's own directory code.
fn raw_members(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let (mut entries, _) = read_directory(bytes).unwrap();
    entries
        .iter_mut()
        .map(|e| {
            read_local_header(bytes, e).unwrap();
            (e.name.clone(), member_bytes(bytes, e).unwrap().into_owned())
        })
        .collect()
}

/// The reference rays that embreex wrote through `numpy.savez_compressed` (see
/// `shared/data/ref/README.md`); the expected values come from Python's `zipfile` and
/// `struct`, decoded independently of this crate.
#[test]
fn reads_the_reference_rays() {
    let Some(path) = luxel_testkit::data::shared_data("ref/rays_stanford-bunny_10k.npz") else {
        return;
    };
    let arrays = read_npz_file(&path).unwrap();
    let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["ray_index", "origin", "dir", "t", "prim", "u", "v"]);
    let get = |name: &str| &arrays.iter().find(|(n, _)| n == name).unwrap().1;
    let (ray_index, origin, dir, t, prim, u, v) = (
        get("ray_index"),
        get("origin"),
        get("dir"),
        get("t"),
        get("prim"),
        get("u"),
        get("v"),
    );
    assert_eq!(ray_index.shape(), &[10_000]);
    assert_eq!(
        (origin.shape(), dir.shape()),
        (&[10_000, 3][..], &[10_000, 3][..])
    );
    for a in [t, prim, u, v] {
        assert_eq!(a.shape(), &[10_000]);
    }
    assert_eq!(
        [ray_index, origin, dir, t, prim, u, v].map(NpyArray::dtype),
        [
            NpyDtype::I64,
            NpyDtype::F32,
            NpyDtype::F32,
            NpyDtype::F64,
            NpyDtype::I64,
            NpyDtype::F32,
            NpyDtype::F32
        ]
    );
    let ray_index = ray_index.as_i64().unwrap();
    let (origin, dir) = (origin.as_f32().unwrap(), dir.as_f32().unwrap());
    let (t, prim) = (t.as_f64().unwrap(), prim.as_i64().unwrap());
    let (u, v) = (u.as_f32().unwrap(), v.as_f32().unwrap());

    // 10,000 distinct pixels of the 1000 x 1000 image, in increasing order.
    assert!(ray_index.windows(2).all(|w| w[0] < w[1]));
    assert_eq!((ray_index[0], ray_index[9999]), (333, 999_923));
    assert_eq!(ray_index.iter().sum::<i64>(), 5_016_632_152);
    // Hits: t finite exactly where prim >= 0; 4,014 of them; barycentrics inside the
    // triangle; misses have u = v = 0 and prim = -1.
    let mut hits = 0;
    for i in 0..10_000 {
        let hit = prim[i] >= 0;
        assert_eq!(t[i].is_finite(), hit, "ray {i}");
        if hit {
            hits += 1;
            assert!(t[i] > 0.2 && t[i] < 0.35, "ray {i}: t = {}", t[i]);
            assert!(
                u[i] >= 0.0 && v[i] >= 0.0 && u[i] + v[i] <= 1.0 + 1e-6,
                "ray {i}"
            );
            assert!(prim[i] < 69_451, "the bunny has 69,451 triangles");
        } else {
            assert_eq!((prim[i], t[i], u[i], v[i]), (-1, f64::INFINITY, 0.0, 0.0));
        }
    }
    assert_eq!(hits, 4014);
    assert_eq!(
        (ray_index[1515], prim[1515], t[1515]),
        (150_487, 8324, 0.309_003_472_328_186_04)
    );
    assert_eq!((ray_index[2272], prim[2272]), (229_353, 28_685));
    assert_eq!((t[2272], u[2272]), (0.285_539_537_668_228_15, 0.201_151_73));
    // Every origin is the camera's eye; every direction is unit length and passes through
    // its pixel: the camera looks down -z with +x right and +y up, fov 40 degrees.
    let eye = [-0.016_840_5, 0.110_154, 0.283_384_230_534_124_3];
    let tan = 20f64.to_radians().tan();
    for i in 0..10_000 {
        for k in 0..3 {
            assert!(
                (f64::from(origin[3 * i + k]) - eye[k]).abs() < 1e-6,
                "ray {i}"
            );
        }
        let d = [0, 1, 2].map(|k| f64::from(dir[3 * i + k]));
        assert!(
            ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - 1.0).abs() < 1e-5,
            "ray {i}"
        );
        let px = (d[0] / -d[2] / tan + 1.0) / 2.0 * 1000.0;
        let py = (1.0 - d[1] / -d[2] / tan) / 2.0 * 1000.0;
        let (row, col) = ((ray_index[i] / 1000) as f64, (ray_index[i] % 1000) as f64);
        assert!(
            px >= col - 1e-3 && px <= col + 1.0 + 1e-3,
            "ray {i}: x {px} not in column {col}"
        );
        assert!(
            py >= row - 1e-3 && py <= row + 1.0 + 1e-3,
            "ray {i}: y {py} not in row {row}"
        );
    }
    assert_eq!(&dir[..3], &[-0.113_370_78, 0.339_768_4, -0.933_651_15]);

    // numpy wrote the members; luxel's writer gives the same bytes for the same arrays.
    let bytes = std::fs::read(&path).unwrap();
    for ((name, raw), (short, array)) in raw_members(&bytes).iter().zip(&arrays) {
        assert_eq!(name, &format!("{short}.npy"));
        assert_eq!(&npy_of(array), raw, "{name}");
    }
    // And rewritten stored, it reads back equal.
    let pairs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(n, a)| (n.as_str(), a)).collect();
    assert_eq!(parse_npz(&npz(&pairs)).unwrap(), arrays);
}
