//! A PLY header that claims absurd element counts fails on the short body without allocating
//! for the claim: the counting allocator measures the heap, instead of trusting the operating
//! system's overcommit to hide a huge reservation.

use luxel_io::ply::{read_ply, PlyError};
use luxel_io::Location;
use luxel_testkit::alloc;

#[global_allocator]
static GLOBAL: luxel_testkit::CountingAllocator = luxel_testkit::CountingAllocator;

const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";

fn file(header: &str, body: &[u8]) -> Vec<u8> {
    let mut v = header.as_bytes().to_vec();
    v.extend_from_slice(body);
    v
}

/// Reads `bytes`, expecting an error, and returns it with the peak heap the read took beyond
/// what was live before.
fn read_measured(bytes: &[u8]) -> (PlyError, usize) {
    let base = alloc::reset_peak();
    let e = read_ply(bytes).expect_err("an absurd count must fail");
    (e, alloc::peak_bytes() - base)
}

/// Every read below claims at least 2^32 elements of at least 12 bytes; the bodies are tiny.
/// A reader that reserved for the claim would take gigabytes; this one stays under 64 KiB.
const LIMIT: usize = 64 << 10;

#[test]
fn absurd_counts_fail_without_allocating() {
    let src = format!(
        "ply\nformat ascii 1.0\nelement vertex 1\n{XYZ}element face 18446744073709551615\n\
         property list uint uint vertex_indices\nend_header\n0 0 0\n4294967295 0 0 0\n"
    );
    let (e, peak) = read_measured(src.as_bytes());
    assert!(matches!(e, PlyError::Truncated { index: 0, .. }), "{e}");
    assert!(peak < LIMIT, "ASCII faces: {peak} bytes");

    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\n{XYZ}end_header\n"
    );
    let bytes = file(&header, &[0; 30]);
    let (e, peak) = read_measured(&bytes);
    assert_eq!(
        e,
        PlyError::Truncated {
            location: Location::Byte(bytes.len() as u64),
            element: "vertex".into(),
            index: 2,
            count: 4_294_967_295
        }
    );
    assert_eq!(
        e.to_string(),
        format!(
            "byte {}: file ends at element 'vertex' 2 (counting from 0), but the header \
             promises 4294967295",
            bytes.len()
        )
    );
    assert!(peak < LIMIT, "binary vertices: {peak} bytes");

    let header = format!(
        "ply\nformat ascii 1.0\nelement vertex 4294967295\n{XYZ}property list uint float junk\n\
         end_header\n"
    );
    let (e, peak) = read_measured(&file(&header, b"1 2 3 0\n4 5 6"));
    assert!(matches!(e, PlyError::Truncated { index: 1, .. }), "{e}");
    assert!(peak < LIMIT, "ASCII vertices with lists: {peak} bytes");

    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex 0\n{XYZ}element face 1\n\
         property list uint int vertex_indices\nend_header\n"
    );
    let (e, peak) = read_measured(&file(&header, &[0xff, 0xff, 0xff, 0xff, 0, 0]));
    assert!(matches!(e, PlyError::Truncated { index: 0, .. }), "{e}");
    assert!(peak < LIMIT, "a 4G-corner face: {peak} bytes");

    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n\
                  property float y\nproperty float z\nelement blob 18446744073709551615\n\
                  property list uint double data\nproperty double w\nend_header\n";
    let (e, peak) = read_measured(&file(header, &[0xff, 0xff, 0xff, 0xff, 0, 0]));
    assert!(matches!(e, PlyError::Truncated { index: 0, .. }), "{e}");
    assert!(peak < LIMIT, "a skipped element: {peak} bytes");
}
