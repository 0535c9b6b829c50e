//! The PLY reader must never panic; what it accepts must survive a round trip in each
//! encoding, and write as OBJ that reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_io::obj::{read_obj, write_obj};
use luxel_io::ply::{read_ply, write_ply, PlyColorType, PlyFormat, PlyWriteOptions};

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_ply(data) {
        for format in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian, PlyFormat::BinaryBigEndian] {
            let mut out = Vec::new();
            let options = PlyWriteOptions { format, color_type: PlyColorType::Float };
            write_ply(&mesh, &mut out, &options).unwrap();
            let back = read_ply(&out).expect("written PLY reads back");
            // Per-vertex attributes and float colours: the round trip is exact.
            assert_eq!(back, mesh);
        }
        let mut obj = Vec::new();
        if mesh.num_vertices() == 0 {
            // An OBJ without geometry would not read back: it is refused, and nothing written.
            assert!(write_obj(&mesh, &mut obj).is_err() && obj.is_empty());
            return;
        }
        write_obj(&mesh, &mut obj).expect("a mesh read from PLY writes as OBJ");
        let back = read_obj(&obj).expect("written OBJ reads back");
        assert_eq!(back.mesh.positions(), mesh.positions());
        assert_eq!(back.mesh.corner_positions(), mesh.corner_positions());
    }
});
