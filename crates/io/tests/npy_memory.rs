//! Hostile `.npy` headers and `.npz` directories fail without allocating for what they claim:
//! the counting allocator measures the heap, instead of trusting the operating system's
//! overcommit to hide a huge reservation.

use luxel_io::npy::{parse_npy, NpyError};
use luxel_io::npz::{parse_npz, NpzError};
use luxel_testkit::alloc;

#[global_allocator]
static GLOBAL: luxel_testkit::CountingAllocator = luxel_testkit::CountingAllocator;

/// The allocator's counts are for the whole process: tests that measure, or allocate much,
/// hold this lock so that they do not run while another measures.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The peak heap `f` took beyond what was live before.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = alloc::reset_peak();
    let out = f();
    (out, alloc::peak_bytes() - base)
}

/// A version 1.0 `.npy` file with `header` (padded to 64 bytes) and `data`.
fn npy_file(header: &str, data: &[u8]) -> Vec<u8> {
    let mut h = header.as_bytes().to_vec();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(b' ');
    }
    h.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h);
    out.extend(data);
    out
}

/// A ZIP archive of one member `name` holding `stored` (method `method`) with declared
/// uncompressed size `declared` and CRC `crc`, laid out by APPNOTE.TXT.
fn one_member_zip(name: &str, stored: &[u8], method: u16, declared: u32, crc: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let put16 = |o: &mut Vec<u8>, v: u16| o.extend(v.to_le_bytes());
    let put32 = |o: &mut Vec<u8>, v: u32| o.extend(v.to_le_bytes());
    put32(&mut out, 0x0403_4b50);
    for v in [20, 0, method, 0, 0x21] {
        put16(&mut out, v);
    }
    for v in [crc, stored.len() as u32, declared] {
        put32(&mut out, v);
    }
    put16(&mut out, name.len() as u16);
    put16(&mut out, 0);
    out.extend(name.as_bytes());
    out.extend(stored);
    let dir = out.len() as u32;
    put32(&mut out, 0x0201_4b50);
    for v in [20, 20, 0, method, 0, 0x21] {
        put16(&mut out, v);
    }
    for v in [crc, stored.len() as u32, declared] {
        put32(&mut out, v);
    }
    for v in [name.len() as u16, 0, 0, 0, 0] {
        put16(&mut out, v);
    }
    put32(&mut out, 0);
    put32(&mut out, 0);
    out.extend(name.as_bytes());
    let dir_size = out.len() as u32 - dir;
    put32(&mut out, 0x0605_4b50);
    for v in [0, 0, 1, 1] {
        put16(&mut out, v);
    }
    put32(&mut out, dir_size);
    put32(&mut out, dir);
    put16(&mut out, 0);
    out
}

/// Deterministic noise (xorshift), which is no valid deflate stream for long.
fn noise(n: usize) -> Vec<u8> {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect()
}

const LIMIT: usize = 64 << 10;

#[test]
fn npy_headers_promising_terabytes_allocate_nothing_for_them() {
    let _serial = serial();
    // 2^40 float64s over 8 bytes of data.
    let bytes = npy_file(
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1099511627776,), }",
        &[0; 8],
    );
    let (r, peak) = peak_of(|| parse_npy(&bytes));
    assert!(matches!(
        r,
        Err(NpyError::DataLength {
            expected: 8_796_093_022_208,
            found: 8,
            ..
        })
    ));
    assert!(peak < LIMIT, "{peak} bytes");
    // The same, in Fortran order and in many dimensions.
    let bytes = npy_file(
        "{'descr': '<i4', 'fortran_order': True, 'shape': (65536, 65536, 64), }",
        &[0; 64],
    );
    let (r, peak) = peak_of(|| parse_npy(&bytes));
    assert!(matches!(r, Err(NpyError::DataLength { .. })), "{r:?}");
    assert!(peak < LIMIT, "{peak} bytes");
}

#[test]
fn zip_bombs_stop_at_the_declared_size() {
    let _serial = serial();
    // 64 MiB of zeros deflate to about 64 KiB; the directory declares 1000 bytes.
    let zeros = vec![0u8; 64 << 20];
    let deflated = miniz_oxide::deflate::compress_to_vec(&zeros, 9);
    drop(zeros);
    assert!(deflated.len() < 128 << 10, "{}", deflated.len());
    let bytes = one_member_zip("a.npy", &deflated, 8, 1000, 0);
    let (r, peak) = peak_of(|| parse_npz(&bytes));
    let Err(NpzError::Inflate { message, .. }) = r else {
        panic!("{r:?}")
    };
    assert_eq!(
        message,
        "inflates to more than the 1000 bytes the central directory declares"
    );
    assert!(peak < LIMIT, "{peak} bytes");
}

#[test]
fn a_large_declared_size_allocates_only_what_inflating_produces() {
    let _serial = serial();
    // 100 KiB of noise declared to inflate to 100 MiB (within deflate's 1032 to 1): the
    // stream fails early, and the output never grows towards the declared size.
    let junk = noise(100 << 10);
    let bytes = one_member_zip("a.npy", &junk, 8, 100 << 20, 0);
    let (r, peak) = peak_of(|| parse_npz(&bytes));
    assert!(matches!(r, Err(NpzError::Inflate { .. })), "{r:?}");
    assert!(peak < 2 << 20, "{peak} bytes");
}
