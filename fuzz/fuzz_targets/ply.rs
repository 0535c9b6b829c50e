//! The PLY reader must never panic; what it accepts must validate and survive a round trip in
//! each encoding.
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_io::ply::{read_ply, write_ply, PlyFormat, PlyWriteOptions};

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_ply(data) {
        mesh.validate().expect("accepted meshes are valid");
        for format in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian, PlyFormat::BinaryBigEndian] {
            let mut out = Vec::new();
            write_ply(&mesh, &mut out, &PlyWriteOptions { format, ..Default::default() }).unwrap();
            let back = read_ply(&out).expect("written PLY reads back");
            assert_eq!(back.corner_positions, mesh.corner_positions);
        }
    }
});
