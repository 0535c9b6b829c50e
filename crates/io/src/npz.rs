//! NumPy `.npz` archives: a ZIP archive whose members are `.npy` files, one per named array
//! ([`parse_npz`], [`write_npz`], and by path [`read_npz_file`], [`write_npz_file`]).
//!
//! luxel reads and writes the subset of ZIP that numpy's `savez` and `savez_compressed`
//! write, with its own code (the format is small, and every field of it is untrusted).
//!
//! # Reading
//! [`parse_npz`] finds the end-of-central-directory record (searching back over the last
//! 65,557 bytes, the record and the longest comment), follows the ZIP64 locator and record
//! when present, and reads the central directory: the directory is what counts, as in every
//! ZIP reader, so members written with data descriptors (flag bit 3) are read too. For each
//! member it reads the local header only to skip its name and extra field (and to check the
//! name agrees). ZIP64 extended-information fields (header id 0x0001) in the directory give
//! sizes and offsets marked `0xFFFFFFFF`, as numpy's `force_zip64` writes them.
//!
//! Members must be stored (method 0) or deflated (method 8) and not encrypted; every
//! member's CRC-32 is checked. Names must end in `.npy`, which is stripped (`origin.npy` is
//! the array `origin`, as `numpy.load` names it), must be valid UTF-8 without NUL bytes,
//! and must not repeat. Members must lie inside the file, before the central directory, and
//! must not overlap.
//!
//! Decompression is bounded, so that a small archive cannot exhaust memory (a "zip bomb"):
//! a member whose declared size is more than deflate could produce from its compressed size
//! (1032 to 1, plus 1 MiB) or more than [`MAX_INFLATED_MEMBER_BYTES`] is refused before
//! anything is inflated, inflating stops as soon as the output passes the declared size, and
//! since members do not overlap, the archive's total output is bounded by its size too.
//!
//! # Writing
//! [`write_npz`] writes stored members like `numpy.savez` (same names, same dates,
//! 1980-01-01), with ZIP64 fields only where a size or offset needs them, so that Python's
//! `zipfile` and `numpy.load` read it. It streams: each array is encoded twice, once for
//! its CRC-32 and once to the writer, rather than held in memory.
//!
//! ```
//! use luxel_io::npy::{NpyArray, NpyData};
//! use luxel_io::npz::{parse_npz, write_npz};
//!
//! let t = NpyArray::new(vec![3], NpyData::F64(vec![0.5, f64::INFINITY, 2.0]))?;
//! let prim = NpyArray::new(vec![3], NpyData::I64(vec![7, -1, 3]))?;
//! let mut bytes = Vec::new();
//! write_npz(&mut bytes, &[("t", &t), ("prim", &prim)])?;
//! let arrays = parse_npz(&bytes)?;
//! assert_eq!(arrays[0].0, "t");
//! assert_eq!(arrays[1].1.as_i64(), Some(&[7, -1, 3][..]));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::atomic::{write_atomic, WriteError};
use crate::error::Location;
use crate::mesh_file::read_input;
use crate::npy::{self, parse_npy, NpyArray, NpyError, NpyReadError};
use std::collections::HashSet;
use std::io::{self, Write};
use std::path::Path;

/// The largest declared size of a deflated member that [`parse_npz`] inflates: 4 GiB. A
/// stored member may be larger, since its bytes are in the file.
pub const MAX_INFLATED_MEMBER_BYTES: u64 = 4 << 30;

/// Deflate's largest expansion: a 258-byte match coded in 2 bits is 1032 to 1. A declared
/// size beyond this (plus [`INFLATE_SLACK`]) cannot be honest.
const MAX_DEFLATE_RATIO: u64 = 1032;

/// Room for block headers and tiny members in the ratio check.
const INFLATE_SLACK: u64 = 1 << 20;

/// The record and field signatures.
const LOCAL_SIG: u32 = 0x0403_4b50;
const CENTRAL_SIG: u32 = 0x0201_4b50;
const EOCD_SIG: u32 = 0x0605_4b50;
const ZIP64_EOCD_SIG: u32 = 0x0606_4b50;
const ZIP64_LOCATOR_SIG: u32 = 0x0706_4b50;
const ZIP64_EXTRA_ID: u16 = 0x0001;

/// Fixed sizes of the records.
const LOCAL_LEN: usize = 30;
const CENTRAL_LEN: usize = 46;
const EOCD_LEN: usize = 22;
const ZIP64_EOCD_LEN: usize = 56;
const ZIP64_LOCATOR_LEN: usize = 20;

/// The marker of a 32-bit field whose value is in the ZIP64 extra field or record.
const MARK32: u32 = u32::MAX;
const MARK16: u16 = u16::MAX;

/// General-purpose flag bits.
const FLAG_ENCRYPTED: u16 = 1 << 0;
const FLAG_STRONG_ENCRYPTION: u16 = 1 << 6;
const FLAG_UTF8: u16 = 1 << 11;

/// Compression methods.
const STORED: u16 = 0;
const DEFLATED: u16 = 8;

/// Why bytes are not an `.npz` archive luxel reads. Errors about one member name it as it
/// is in the archive (`'origin.npy'`); structural errors carry the byte offset.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NpzError {
    /// No end-of-central-directory record: not a ZIP archive, or a truncated one.
    #[error(
        "not a ZIP archive (an .npz file is one): no end-of-central-directory record in its \
         last {searched} bytes"
    )]
    NotZip {
        /// How many bytes at the end were searched.
        searched: usize,
    },
    /// A record of the archive is malformed or points outside it.
    #[error("{location}: {message}")]
    Malformed {
        /// Where the record (or the field) is.
        location: Location,
        /// What is wrong, with the values.
        message: String,
    },
    /// A member is encrypted.
    #[error(
        "member {} is encrypted; luxel reads only unencrypted archives",
        quoted(name)
    )]
    Encrypted {
        /// The member's name.
        name: String,
    },
    /// A member uses a compression method other than stored and deflate.
    #[error(
        "member {} uses compression method {method} ({}); luxel reads stored (0) and deflated \
         (8) members",
        quoted(name),
        method_name(*method)
    )]
    UnsupportedMethod {
        /// The member's name.
        name: String,
        /// The method number.
        method: u16,
    },
    /// A member's name does not end in `.npy`, is not UTF-8 or holds a NUL byte.
    #[error("member {}: {why}", quoted(name))]
    BadName {
        /// The member's name (lossy UTF-8 if it is not UTF-8).
        name: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// Two members have the same name.
    #[error("member {} appears twice", quoted(name))]
    Duplicate {
        /// The repeated name.
        name: String,
    },
    /// A deflated member declares more bytes than its compressed size could give, or than
    /// [`MAX_INFLATED_MEMBER_BYTES`].
    #[error(
        "member {} declares {declared} bytes from {compressed} compressed bytes, more than {}",
        quoted(name),
        too_large_why(*declared)
    )]
    TooLarge {
        /// The member's name.
        name: String,
        /// Its declared uncompressed size.
        declared: u64,
        /// Its compressed size.
        compressed: u64,
    },
    /// A member's deflate stream is corrupt, or inflates to more than declared.
    #[error("member {}: {message}", quoted(name))]
    Inflate {
        /// The member's name.
        name: String,
        /// What went wrong.
        message: String,
    },
    /// A member holds fewer bytes than the directory declares.
    #[error(
        "member {} holds {actual} bytes, but the central directory says {declared}",
        quoted(name)
    )]
    SizeMismatch {
        /// The member's name.
        name: String,
        /// The declared uncompressed size.
        declared: u64,
        /// The size found.
        actual: u64,
    },
    /// A member's CRC-32 differs from the directory's.
    #[error(
        "member {} fails its CRC-32 check: the central directory says {expected:#010x}, the \
         data gives {actual:#010x}",
        quoted(name)
    )]
    Crc {
        /// The member's name.
        name: String,
        /// The CRC-32 in the central directory.
        expected: u32,
        /// The CRC-32 of the member's bytes.
        actual: u32,
    },
    /// A member is not a valid `.npy` array.
    #[error("member {}: {source}", quoted(name))]
    Npy {
        /// The member's name.
        name: String,
        /// What is wrong with it.
        source: NpyError,
    },
}

/// A member name for a message: in single quotes, control characters escaped.
fn quoted(name: &str) -> String {
    format!("'{}'", name.escape_debug())
}

/// Which bound a declared size breaks, for [`NpzError::TooLarge`].
fn too_large_why(declared: u64) -> String {
    if declared > MAX_INFLATED_MEMBER_BYTES {
        format!("the limit of {MAX_INFLATED_MEMBER_BYTES} bytes for a deflated member")
    } else {
        "deflate can produce from them (1032 to 1)".into()
    }
}

/// The usual name of a ZIP compression method, for messages.
fn method_name(method: u16) -> &'static str {
    match method {
        1 => "shrunk",
        6 => "imploded",
        9 => "deflate64",
        12 => "bzip2",
        14 => "LZMA",
        93 => "Zstandard",
        95 => "XZ",
        98 => "PPMd",
        99 => "AES-encrypted",
        _ => "unknown",
    }
}

fn malformed(at: u64, message: String) -> NpzError {
    NpzError::Malformed {
        location: Location::Byte(at),
        message,
    }
}

/// Little-endian reads at a byte offset, `None` past the end.
fn u16_at(bytes: &[u8], at: u64) -> Option<u16> {
    let at = usize::try_from(at).ok()?;
    Some(u16::from_le_bytes(
        bytes.get(at..at.checked_add(2)?)?.try_into().ok()?,
    ))
}

fn u32_at(bytes: &[u8], at: u64) -> Option<u32> {
    let at = usize::try_from(at).ok()?;
    Some(u32::from_le_bytes(
        bytes.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

fn u64_at(bytes: &[u8], at: u64) -> Option<u64> {
    let at = usize::try_from(at).ok()?;
    Some(u64::from_le_bytes(
        bytes.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

/// `len` bytes at `at`, `None` if they run past the end.
fn slice_at(bytes: &[u8], at: u64, len: u64) -> Option<&[u8]> {
    let start = usize::try_from(at).ok()?;
    let end = start.checked_add(usize::try_from(len).ok()?)?;
    bytes.get(start..end)
}

/// Where the central directory is, from the end records.
#[derive(Debug)]
struct Directory {
    entries: u64,
    offset: u64,
    size: u64,
    /// Where the end records start: the directory must end before.
    end_records: u64,
}

/// One member as the central directory describes it.
#[derive(Debug)]
struct Entry {
    name: String,
    flags: u16,
    method: u16,
    crc: u32,
    compressed: u64,
    uncompressed: u64,
    local_offset: u64,
    /// Where its central directory header is, for messages.
    header_at: u64,
    /// Where its data starts, once the local header has been read.
    data_start: u64,
}

/// Finds the end-of-central-directory record: the last signature in the final 65,557 bytes
/// whose comment length reaches exactly to the end of the file (a signature inside the
/// comment does not).
fn find_end_record(bytes: &[u8]) -> Result<usize, NpzError> {
    let searched = bytes.len().min(EOCD_LEN + usize::from(u16::MAX));
    let lowest = bytes.len() - searched;
    let highest = bytes.len().checked_sub(EOCD_LEN);
    if let Some(highest) = highest {
        for pos in (lowest..=highest).rev() {
            if u32_at(bytes, pos as u64) == Some(EOCD_SIG)
                && u16_at(bytes, pos as u64 + 20)
                    .is_some_and(|c| usize::from(c) == bytes.len() - pos - EOCD_LEN)
            {
                return Ok(pos);
            }
        }
    }
    Err(NpzError::NotZip { searched })
}

/// Reads the end records (ZIP64 too): where the central directory is and how many entries
/// it has.
fn read_end_records(bytes: &[u8]) -> Result<Directory, NpzError> {
    let eocd = find_end_record(bytes)?;
    let at = eocd as u64;
    let field16 = |off: u64| u16_at(bytes, at + off).unwrap_or(0);
    let field32 = |off: u64| u32_at(bytes, at + off).unwrap_or(0);
    let (disk, cd_disk) = (field16(4), field16(6));
    let (disk_entries, entries) = (field16(8), field16(10));
    let (size, offset) = (field32(12), field32(16));

    // A ZIP64 locator, when present, sits just before the record.
    let locator = eocd
        .checked_sub(ZIP64_LOCATOR_LEN)
        .filter(|&l| u32_at(bytes, l as u64) == Some(ZIP64_LOCATOR_SIG));
    let Some(locator) = locator else {
        if disk != 0 || cd_disk != 0 || disk_entries != entries {
            return Err(malformed(
                at,
                format!(
                    "the archive is split over several disks (this is disk {disk}, the \
                     directory starts on disk {cd_disk}); luxel reads single-file archives"
                ),
            ));
        }
        return Ok(Directory {
            entries: u64::from(entries),
            offset: u64::from(offset),
            size: u64::from(size),
            end_records: at,
        });
    };
    let loc = locator as u64;
    let zip64_disk = u32_at(bytes, loc + 4).unwrap_or(0);
    let record = u64_at(bytes, loc + 8).unwrap_or(0);
    let disks = u32_at(bytes, loc + 16).unwrap_or(0);
    if zip64_disk != 0 || disks > 1 {
        return Err(malformed(
            loc,
            format!(
                "the ZIP64 locator says the archive has {disks} disks; luxel reads \
                 single-file archives"
            ),
        ));
    }
    if record
        .checked_add(ZIP64_EOCD_LEN as u64)
        .is_none_or(|e| e > loc)
    {
        return Err(malformed(
            loc,
            format!(
                "the ZIP64 locator points to byte {record}, which leaves no room for the \
                 {ZIP64_EOCD_LEN}-byte ZIP64 end record before the locator"
            ),
        ));
    }
    if u32_at(bytes, record) != Some(ZIP64_EOCD_SIG) {
        return Err(malformed(
            record,
            "the ZIP64 locator points here, but there is no ZIP64 end-of-central-directory \
             record"
                .into(),
        ));
    }
    let r64 = |off: u64| u64_at(bytes, record + off).unwrap_or(0);
    let r32 = |off: u64| u32_at(bytes, record + off).unwrap_or(0);
    let (disk, cd_disk) = (r32(16), r32(20));
    let (disk_entries, entries) = (r64(24), r64(32));
    if disk != 0 || cd_disk != 0 || disk_entries != entries {
        return Err(malformed(
            record,
            format!(
                "the archive is split over several disks (this is disk {disk}, the directory \
                 starts on disk {cd_disk}); luxel reads single-file archives"
            ),
        ));
    }
    Ok(Directory {
        entries,
        size: r64(40),
        offset: r64(48),
        end_records: record,
    })
}

/// Reads the central directory's entries, checking each against the file; also returns
/// where the directory starts.
fn read_directory(bytes: &[u8]) -> Result<(Vec<Entry>, u64), NpzError> {
    let dir = read_end_records(bytes)?;
    let dir_end = dir.offset.checked_add(dir.size);
    if dir_end.is_none_or(|e| e > dir.end_records) {
        return Err(malformed(
            dir.end_records,
            format!(
                "the central directory is said to be {} bytes at byte {}, which runs past the \
                 end records at byte {}",
                dir.size, dir.offset, dir.end_records
            ),
        ));
    }
    // Each entry takes at least 46 bytes: a count beyond that is a lie, caught before
    // anything is allocated for it.
    if dir.entries > dir.size / CENTRAL_LEN as u64 {
        return Err(malformed(
            dir.end_records,
            format!(
                "the end record says {} entries, but a {}-byte central directory holds at most \
                 {}",
                dir.entries,
                dir.size,
                dir.size / CENTRAL_LEN as u64
            ),
        ));
    }
    let dir_end = dir.offset + dir.size;
    let mut entries = Vec::new();
    let mut at = dir.offset;
    for index in 0..dir.entries {
        let entry = read_entry(bytes, at, dir_end, index)?;
        at = entry.1;
        entries.push(entry.0);
    }
    Ok((entries, dir.offset))
}

/// Reads the central directory header at `at` (entry `index`), which must end by `dir_end`;
/// returns the entry and where the next header starts.
fn read_entry(bytes: &[u8], at: u64, dir_end: u64, index: u64) -> Result<(Entry, u64), NpzError> {
    let fixed =
        slice_at(bytes, at, CENTRAL_LEN as u64).filter(|_| at + CENTRAL_LEN as u64 <= dir_end);
    let Some(fixed) = fixed else {
        return Err(malformed(
            at,
            format!("central directory entry {index} runs past the end of the directory"),
        ));
    };
    let f16 = |off: usize| u16::from_le_bytes([fixed[off], fixed[off + 1]]);
    let f32 = |off: usize| {
        u32::from_le_bytes([fixed[off], fixed[off + 1], fixed[off + 2], fixed[off + 3]])
    };
    if f32(0) != CENTRAL_SIG {
        return Err(malformed(
            at,
            format!("expected central directory entry {index} (signature PK\\x01\\x02)"),
        ));
    }
    let flags = f16(8);
    let method = f16(10);
    let crc = f32(16);
    let (compressed32, uncompressed32) = (f32(20), f32(24));
    let (name_len, extra_len, comment_len) = (f16(28), f16(30), f16(32));
    let disk = f16(34);
    let offset32 = f32(42);
    let name_at = at + CENTRAL_LEN as u64;
    let extra_at = name_at + u64::from(name_len);
    let next = extra_at + u64::from(extra_len) + u64::from(comment_len);
    if next > dir_end {
        return Err(malformed(
            at,
            format!(
                "central directory entry {index}'s name, extra field and comment ({name_len}, \
                 {extra_len} and {comment_len} bytes) run past the end of the directory"
            ),
        ));
    }
    let name_bytes = slice_at(bytes, name_at, u64::from(name_len)).unwrap_or_default();
    let extra = slice_at(bytes, extra_at, u64::from(extra_len)).unwrap_or_default();
    let name = member_name(name_bytes)?;

    // ZIP64: the fields marked 0xFFFFFFFF (0xFFFF for the disk) are in the extra field, in
    // this order, and only those.
    let mut uncompressed = u64::from(uncompressed32);
    let mut compressed = u64::from(compressed32);
    let mut local_offset = u64::from(offset32);
    let mut disk32 = u32::from(disk);
    let needs_zip64 =
        uncompressed32 == MARK32 || compressed32 == MARK32 || offset32 == MARK32 || disk == MARK16;
    if needs_zip64 {
        let Some(zip64) = find_extra(extra, ZIP64_EXTRA_ID, extra_at)? else {
            return Err(malformed(
                at,
                format!(
                    "member {} has sizes or offsets marked 0xFFFFFFFF but no ZIP64 extra field",
                    quoted(&name)
                ),
            ));
        };
        let mut cursor = 0usize;
        let mut take = |len: usize, what: &str| -> Result<u64, NpzError> {
            let field = zip64.get(cursor..cursor + len).ok_or_else(|| {
                malformed(
                    at,
                    format!(
                        "member {}'s ZIP64 extra field is {} bytes, too short to hold its {what}",
                        quoted(&name),
                        zip64.len()
                    ),
                )
            })?;
            cursor += len;
            Ok(field
                .iter()
                .rev()
                .fold(0u64, |acc, &b| (acc << 8) | u64::from(b)))
        };
        if uncompressed32 == MARK32 {
            uncompressed = take(8, "uncompressed size")?;
        }
        if compressed32 == MARK32 {
            compressed = take(8, "compressed size")?;
        }
        if offset32 == MARK32 {
            local_offset = take(8, "local header offset")?;
        }
        if disk == MARK16 {
            // Four bytes, at most u32::MAX.
            disk32 = take(4, "disk number")? as u32;
        }
    }
    if disk32 != 0 {
        return Err(malformed(
            at,
            format!(
                "member {} starts on disk {disk32}; luxel reads single-file archives",
                quoted(&name)
            ),
        ));
    }
    Ok((
        Entry {
            name,
            flags,
            method,
            crc,
            compressed,
            uncompressed,
            local_offset,
            header_at: at,
            data_start: 0,
        },
        next,
    ))
}

/// The data of the extra field `id` in `extra` (which starts at file offset `at`), if any.
fn find_extra(extra: &[u8], id: u16, at: u64) -> Result<Option<&[u8]>, NpzError> {
    let mut rest = extra;
    let mut offset = at;
    while !rest.is_empty() {
        let (Some(head), Some(len)) = (
            rest.get(..2).map(|h| u16::from_le_bytes([h[0], h[1]])),
            rest.get(2..4)
                .map(|h| usize::from(u16::from_le_bytes([h[0], h[1]]))),
        ) else {
            return Err(malformed(
                offset,
                format!(
                    "an extra field ends inside its 4-byte header ({} bytes left)",
                    rest.len()
                ),
            ));
        };
        let Some(data) = rest.get(4..4 + len) else {
            return Err(malformed(
                offset,
                format!(
                    "extra field 0x{head:04x} says {len} bytes, but only {} remain",
                    rest.len() - 4
                ),
            ));
        };
        if head == id {
            return Ok(Some(data));
        }
        rest = &rest[4 + len..];
        offset += 4 + len as u64;
    }
    Ok(None)
}

/// A member's name, checked: UTF-8 without NUL bytes (which zip tools cut names at, so the
/// name would read differently elsewhere).
fn member_name(bytes: &[u8]) -> Result<String, NpzError> {
    let name = match std::str::from_utf8(bytes) {
        Ok(s) => s.to_string(),
        Err(_) => {
            return Err(NpzError::BadName {
                name: String::from_utf8_lossy(bytes).into_owned(),
                why: "the name is not valid UTF-8",
            })
        }
    };
    if name.contains('\0') {
        return Err(NpzError::BadName {
            name,
            why: "the name holds a NUL byte",
        });
    }
    Ok(name)
}

/// Reads entry `e`'s local header: checks it and finds where the data starts.
fn read_local_header(bytes: &[u8], e: &mut Entry) -> Result<(), NpzError> {
    let at = e.local_offset;
    if u32_at(bytes, at) != Some(LOCAL_SIG) {
        return Err(malformed(
            at,
            format!(
                "member {}'s local header should be here (signature PK\\x03\\x04), as its \
                 central directory entry at byte {} says",
                quoted(&e.name),
                e.header_at
            ),
        ));
    }
    let (Some(name_len), Some(extra_len)) = (u16_at(bytes, at + 26), u16_at(bytes, at + 28)) else {
        return Err(malformed(
            at,
            format!(
                "member {}'s local header runs past the end of the file",
                quoted(&e.name)
            ),
        ));
    };
    let name_at = at + LOCAL_LEN as u64;
    let local_name = slice_at(bytes, name_at, u64::from(name_len));
    if local_name != Some(e.name.as_bytes()) {
        return Err(malformed(
            at,
            format!(
                "member {}'s local header names it {}",
                quoted(&e.name),
                local_name.map_or_else(
                    || "past the end of the file".to_string(),
                    |n| quoted(&String::from_utf8_lossy(n))
                )
            ),
        ));
    }
    e.data_start = name_at + u64::from(name_len) + u64::from(extra_len);
    Ok(())
}

/// Parses an `.npz` archive into its arrays, named without the `.npy` suffix and in the
/// order of the central directory (the order numpy wrote them).
///
/// # Errors
/// [`NpzError`]: no end record, a malformed or out-of-range record, a split archive, an
/// encrypted member, a method other than stored and deflate, a bad, duplicate or non-`.npy`
/// name, overlapping members, a declared size deflate cannot reach, a corrupt deflate
/// stream, a size or CRC-32 that differs from the directory, or a member that is not a
/// valid `.npy` array ([`NpzError::Npy`]).
pub fn parse_npz(bytes: &[u8]) -> Result<Vec<(String, NpyArray)>, NpzError> {
    let (mut entries, dir_start) = read_directory(bytes)?;
    // Cheap checks on every member before any is inflated.
    let mut names = HashSet::new();
    for e in &mut entries {
        if !e.name.ends_with(".npy") {
            return Err(NpzError::BadName {
                name: e.name.clone(),
                why: "the name does not end in .npy (an .npz archive holds only .npy arrays)",
            });
        }
        if !names.insert(e.name.clone()) {
            return Err(NpzError::Duplicate {
                name: e.name.clone(),
            });
        }
        if e.flags & (FLAG_ENCRYPTED | FLAG_STRONG_ENCRYPTION) != 0 {
            return Err(NpzError::Encrypted {
                name: e.name.clone(),
            });
        }
        match e.method {
            STORED if e.compressed != e.uncompressed => {
                return Err(malformed(
                    e.header_at,
                    format!(
                        "member {} is stored (not compressed), but its sizes differ: {} \
                         compressed, {} uncompressed",
                        quoted(&e.name),
                        e.compressed,
                        e.uncompressed
                    ),
                ))
            }
            STORED => {}
            DEFLATED => {
                let limit = e
                    .compressed
                    .saturating_mul(MAX_DEFLATE_RATIO)
                    .saturating_add(INFLATE_SLACK)
                    .min(MAX_INFLATED_MEMBER_BYTES);
                if e.uncompressed > limit {
                    return Err(NpzError::TooLarge {
                        name: e.name.clone(),
                        declared: e.uncompressed,
                        compressed: e.compressed,
                    });
                }
            }
            method => {
                return Err(NpzError::UnsupportedMethod {
                    name: e.name.clone(),
                    method,
                })
            }
        }
        read_local_header(bytes, e)?;
        let end = e.data_start.checked_add(e.compressed);
        if end.is_none_or(|end| end > dir_start) {
            return Err(malformed(
                e.local_offset,
                format!(
                    "member {}'s {} bytes of data at byte {} run past the start of the central \
                     directory at byte {dir_start}",
                    quoted(&e.name),
                    e.compressed,
                    e.data_start
                ),
            ));
        }
    }
    check_no_overlap(&entries)?;

    let mut arrays = Vec::with_capacity(entries.len());
    for e in entries {
        let member = member_bytes(bytes, &e)?;
        let actual = crc32fast::hash(&member);
        if actual != e.crc {
            return Err(NpzError::Crc {
                name: e.name,
                expected: e.crc,
                actual,
            });
        }
        let array = parse_npy(&member).map_err(|source| NpzError::Npy {
            name: e.name.clone(),
            source,
        })?;
        let mut name = e.name;
        name.truncate(name.len() - ".npy".len());
        arrays.push((name, array));
    }
    Ok(arrays)
}

/// Refuses members whose bytes (local header to end of data) overlap: overlapping members
/// are how a small archive inflates the same compressed bytes many times.
fn check_no_overlap(entries: &[Entry]) -> Result<(), NpzError> {
    let mut spans: Vec<(u64, u64, &str)> = entries
        .iter()
        .map(|e| (e.local_offset, e.data_start + e.compressed, e.name.as_str()))
        .collect();
    spans.sort_unstable();
    for pair in spans.windows(2) {
        let ((_, end, first), (start, _, second)) = (pair[0], pair[1]);
        if start < end {
            return Err(malformed(
                start,
                format!(
                    "member {} starts inside member {} (members must not overlap)",
                    quoted(second),
                    quoted(first)
                ),
            ));
        }
    }
    Ok(())
}

/// The uncompressed bytes of a member whose data range has been checked.
fn member_bytes<'a>(bytes: &'a [u8], e: &Entry) -> Result<std::borrow::Cow<'a, [u8]>, NpzError> {
    let data = slice_at(bytes, e.data_start, e.compressed).unwrap_or_default();
    if e.method == STORED {
        return Ok(data.into());
    }
    // Within MAX_INFLATED_MEMBER_BYTES; on a 32-bit machine it may still not fit.
    let declared = usize::try_from(e.uncompressed).map_err(|_| NpzError::TooLarge {
        name: e.name.clone(),
        declared: e.uncompressed,
        compressed: e.compressed,
    })?;
    // One byte beyond the declared size tells "more than declared" from "exactly". The
    // output grows with what the stream really produces, not with the declared size.
    let out = miniz_oxide::inflate::decompress_to_vec_with_limit(data, declared.saturating_add(1))
        .map_err(|err| NpzError::Inflate {
            name: e.name.clone(),
            message: match err.status {
                miniz_oxide::inflate::TINFLStatus::HasMoreOutput => format!(
                    "inflates to more than the {} bytes the central directory declares",
                    e.uncompressed
                ),
                miniz_oxide::inflate::TINFLStatus::FailedCannotMakeProgress => format!(
                    "the deflate stream ends before its last block, after {} bytes of output",
                    err.output.len()
                ),
                status => format!("the deflate stream is corrupt ({status:?})"),
            },
        })?;
    if out.len() != declared {
        let (declared, actual) = (e.uncompressed, out.len() as u64);
        if actual > declared {
            return Err(NpzError::Inflate {
                name: e.name.clone(),
                message: format!(
                    "inflates to more than the {declared} bytes the central directory declares"
                ),
            });
        }
        return Err(NpzError::SizeMismatch {
            name: e.name.clone(),
            declared,
            actual,
        });
    }
    Ok(out.into())
}

/// Reads an `.npz` file: a regular file (memory-mapped when large) or a FIFO; see
/// [`parse_npz`] for what it accepts.
///
/// # Errors
/// [`NpyReadError`] naming the path: the file cannot be read, is a folder or a device, or is
/// malformed ([`NpyReadError::Npz`]).
pub fn read_npz_file(path: &Path) -> Result<Vec<(String, NpyArray)>, NpyReadError> {
    let bytes = read_input(path).map_err(|e| NpyReadError::from_input(path, e))?;
    parse_npz(&bytes).map_err(|source| NpyReadError::Npz {
        path: path.to_path_buf(),
        source,
    })
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// The DOS date numpy's archives carry: 1980-01-01 (day 1, month 1, year 1980 + 0), time
/// 00:00. A fixed date also makes the output reproducible.
const DOS_DATE: u16 = (1 << 5) | 1;
const DOS_TIME: u16 = 0;

/// "Version needed to extract": 2.0 for stored members, 4.5 for ZIP64.
const VERSION_20: u16 = 20;
const VERSION_45: u16 = 45;

/// "Version made by": Unix (3), so that the external attributes are Unix permissions.
const MADE_BY_UNIX: u16 = 3 << 8;

/// External attributes: a regular file with mode 0644.
const EXTERNAL_ATTRS: u32 = 0o100_644 << 16;

/// A writer that counts the bytes through it, for the offsets in the directory.
struct Counting<W> {
    inner: W,
    count: u64,
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.count += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// A writer that only computes the CRC-32 of what goes through it.
struct CrcSink(crc32fast::Hasher);

impl Write for CrcSink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.update(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// What the central directory needs of a written member.
struct Written {
    file_name: String,
    crc: u32,
    size: u64,
    offset: u64,
}

/// Writes `arrays` as an `.npz` archive of stored members named `NAME.npy`, like
/// `numpy.savez` (see the [module documentation](self)); [`parse_npz`] gives them back in
/// this order.
///
/// # Errors
/// `InvalidInput`, before anything is written, when two arrays have the same name, a name
/// holds a NUL byte or is longer than 65,531 bytes; otherwise any error of `w`.
pub fn write_npz<W: Write>(w: W, arrays: &[(&str, &NpyArray)]) -> io::Result<()> {
    write_zip(w, arrays, false)
}

/// [`write_npz`], with every size and offset in ZIP64 fields when `force_zip64` (so that
/// tests can check the ZIP64 layout without writing 4 GiB).
fn write_zip<W: Write>(w: W, arrays: &[(&str, &NpyArray)], force_zip64: bool) -> io::Result<()> {
    let invalid = |m: String| io::Error::new(io::ErrorKind::InvalidInput, m);
    let mut seen = HashSet::new();
    for (name, _) in arrays {
        if name.contains('\0') {
            return Err(invalid(format!(
                "array name {} holds a NUL byte, which zip tools cut names at",
                quoted(name)
            )));
        }
        if name.len() + ".npy".len() > usize::from(u16::MAX) {
            return Err(invalid(format!(
                "an array name of {} bytes is longer than a ZIP member name may be",
                name.len()
            )));
        }
        if !seen.insert(*name) {
            return Err(invalid(format!("two arrays are named {}", quoted(name))));
        }
    }
    let mut w = Counting { inner: w, count: 0 };
    let mut written = Vec::with_capacity(arrays.len());
    for (name, array) in arrays {
        let file_name = format!("{name}.npy");
        let header = npy::header_bytes(array)?;
        let size = header.len() as u64 + npy::data_len(array);
        // The CRC must precede the data (there is no seeking back and no data descriptor),
        // so the array is encoded once into the hash and once into the output.
        let mut sink = CrcSink(crc32fast::Hasher::new());
        sink.write_all(&header)?;
        npy::write_data(&mut sink, array.data())?;
        let crc = sink.0.finalize();
        let offset = w.count;
        let zip64 = force_zip64 || size >= u64::from(MARK32);
        let size32 = if zip64 { MARK32 } else { size as u32 };
        let extra: Vec<u8> = if zip64 {
            zip64_extra(&[size, size])
        } else {
            Vec::new()
        };
        let mut local = Vec::with_capacity(LOCAL_LEN + file_name.len() + extra.len());
        put32(&mut local, LOCAL_SIG);
        put16(&mut local, if zip64 { VERSION_45 } else { VERSION_20 });
        put16(&mut local, name_flags(&file_name));
        put16(&mut local, STORED);
        put16(&mut local, DOS_TIME);
        put16(&mut local, DOS_DATE);
        put32(&mut local, crc);
        put32(&mut local, size32);
        put32(&mut local, size32);
        put16(&mut local, file_name.len() as u16);
        put16(&mut local, extra.len() as u16);
        local.extend_from_slice(file_name.as_bytes());
        local.extend_from_slice(&extra);
        w.write_all(&local)?;
        w.write_all(&header)?;
        npy::write_data(&mut w, array.data())?;
        written.push(Written {
            file_name,
            crc,
            size,
            offset,
        });
    }

    let dir_offset = w.count;
    for m in &written {
        let big_size = force_zip64 || m.size >= u64::from(MARK32);
        let big_offset = force_zip64 || m.offset >= u64::from(MARK32);
        let mut fields = Vec::new();
        if big_size {
            fields.extend([m.size, m.size]);
        }
        if big_offset {
            fields.push(m.offset);
        }
        let extra = if fields.is_empty() {
            Vec::new()
        } else {
            zip64_extra(&fields)
        };
        let version = if fields.is_empty() {
            VERSION_20
        } else {
            VERSION_45
        };
        let size32 = if big_size { MARK32 } else { m.size as u32 };
        let mut central = Vec::with_capacity(CENTRAL_LEN + m.file_name.len() + extra.len());
        put32(&mut central, CENTRAL_SIG);
        put16(&mut central, MADE_BY_UNIX | version);
        put16(&mut central, version);
        put16(&mut central, name_flags(&m.file_name));
        put16(&mut central, STORED);
        put16(&mut central, DOS_TIME);
        put16(&mut central, DOS_DATE);
        put32(&mut central, m.crc);
        put32(&mut central, size32);
        put32(&mut central, size32);
        put16(&mut central, m.file_name.len() as u16);
        put16(&mut central, extra.len() as u16);
        put16(&mut central, 0); // comment length
        put16(&mut central, 0); // disk number
        put16(&mut central, 0); // internal attributes
        put32(&mut central, EXTERNAL_ATTRS);
        put32(
            &mut central,
            if big_offset { MARK32 } else { m.offset as u32 },
        );
        central.extend_from_slice(m.file_name.as_bytes());
        central.extend_from_slice(&extra);
        w.write_all(&central)?;
    }
    let dir_size = w.count - dir_offset;
    let entries = written.len() as u64;
    let zip64_end = force_zip64
        || entries >= u64::from(MARK16)
        || dir_size >= u64::from(MARK32)
        || dir_offset >= u64::from(MARK32);
    let mut end = Vec::with_capacity(ZIP64_EOCD_LEN + ZIP64_LOCATOR_LEN + EOCD_LEN);
    if zip64_end {
        let record = w.count;
        put32(&mut end, ZIP64_EOCD_SIG);
        end.extend_from_slice(&(ZIP64_EOCD_LEN as u64 - 12).to_le_bytes());
        put16(&mut end, MADE_BY_UNIX | VERSION_45);
        put16(&mut end, VERSION_45);
        put32(&mut end, 0); // this disk
        put32(&mut end, 0); // the directory's disk
        end.extend_from_slice(&entries.to_le_bytes());
        end.extend_from_slice(&entries.to_le_bytes());
        end.extend_from_slice(&dir_size.to_le_bytes());
        end.extend_from_slice(&dir_offset.to_le_bytes());
        put32(&mut end, ZIP64_LOCATOR_SIG);
        put32(&mut end, 0); // the ZIP64 record's disk
        end.extend_from_slice(&record.to_le_bytes());
        put32(&mut end, 1); // disks in all
    }
    let entries16 = if zip64_end { MARK16 } else { entries as u16 };
    put32(&mut end, EOCD_SIG);
    put16(&mut end, 0); // this disk
    put16(&mut end, 0); // the directory's disk
    put16(&mut end, entries16);
    put16(&mut end, entries16);
    put32(&mut end, if zip64_end { MARK32 } else { dir_size as u32 });
    put32(&mut end, if zip64_end { MARK32 } else { dir_offset as u32 });
    put16(&mut end, 0); // comment length
    w.write_all(&end)?;
    w.flush()
}

/// The UTF-8 flag for a name that is not plain ASCII, so that other tools decode it right.
fn name_flags(name: &str) -> u16 {
    if name.is_ascii() {
        0
    } else {
        FLAG_UTF8
    }
}

/// A ZIP64 extended-information extra field holding `values`.
fn zip64_extra(values: &[u64]) -> Vec<u8> {
    let mut extra = Vec::with_capacity(4 + 8 * values.len());
    put16(&mut extra, ZIP64_EXTRA_ID);
    put16(&mut extra, (8 * values.len()) as u16);
    for v in values {
        extra.extend_from_slice(&v.to_le_bytes());
    }
    extra
}

fn put16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Writes `arrays` to `path` as an `.npz` archive (see [`write_npz`]), atomically
/// ([`write_atomic`]): the file appears complete or not at all.
///
/// # Errors
/// [`WriteError`] naming the path; after an error (such as a name [`write_npz`] refuses)
/// the file is as it was.
pub fn write_npz_file(path: &Path, arrays: &[(&str, &NpyArray)]) -> Result<(), WriteError> {
    write_atomic(path, |w| write_npz(w, arrays))
}

#[cfg(test)]
mod tests;
