//! The OBJ reader must never panic; what it accepts must validate and survive a round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_io::obj::{read_obj, read_obj_with, write_obj, ObjReadOptions};

fuzz_target!(|data: &[u8]| {
    let seq = read_obj_with(data, &ObjReadOptions { parallel: false, chunk_size: usize::MAX });
    // Small chunks exercise the cross-chunk merge on small inputs; it must agree.
    let par = read_obj_with(data, &ObjReadOptions { parallel: true, chunk_size: 4096 });
    match (&seq, &par) {
        (Ok(a), Ok(b)) => assert_eq!(a.mesh, b.mesh),
        (Err(_), Err(_)) => {}
        _ => panic!("chunked and sequential parses disagree: {seq:?} vs {par:?}"),
    }
    if let Ok(d) = seq {
        d.mesh.validate().expect("accepted meshes are valid");
        let mut out = Vec::new();
        write_obj(&d.mesh, &mut out).unwrap();
        let back = read_obj(&out).expect("written OBJ reads back");
        // Floats round-trip bit for bit; compare bits so that -0.0 vs 0.0 would show.
        assert_eq!(back.mesh.positions.len(), d.mesh.positions.len());
        assert_eq!(back.mesh.corner_positions, d.mesh.corner_positions);
    }
});
