//! The OBJ reader must never panic; the chunked parallel parse must equal the sequential one;
//! what it accepts must write as OBJ and PLY and read back unchanged (every file luxel writes
//! is one luxel reads).
#![no_main]

use libfuzzer_sys::fuzz_target;
use luxel_io::obj::{read_obj, read_obj_with, write_obj, ObjReadOptions};
use luxel_io::ply::{read_ply, write_ply, PlyWriteOptions};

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
        let mut out = Vec::new();
        write_obj(&d.mesh, &mut out).expect("a mesh read from OBJ writes as OBJ");
        let back = read_obj(&out).expect("written OBJ reads back");
        // The reader's meshes are in OBJ's form, so the round trip is exact (bits included:
        // PartialEq on f32 would let -0.0 equal 0.0, so compare the positions' bits too).
        let bits = |m: &luxel_geometry::PolyMesh| {
            m.positions().iter().flat_map(|p| [p.x, p.y, p.z]).map(f32::to_bits).collect::<Vec<_>>()
        };
        assert_eq!(bits(&back.mesh), bits(&d.mesh));
        // Less what OBJ cannot hold (`unsupported_by` names it): weights beside colours, and
        // alphas without colours.
        let mut expected = d.mesh.clone().into_parts();
        if expected.colors.is_some() {
            expected.weights = None;
        } else {
            expected.alphas = None;
        }
        let expected = luxel_geometry::PolyMesh::from_parts(expected).unwrap();
        assert_eq!(
            luxel_io::unsupported_by(&d.mesh, luxel_io::MeshFormat::Obj).is_empty(),
            expected == d.mesh
        );
        assert_eq!(back.mesh, expected);
        let mut ply = Vec::new();
        write_ply(&d.mesh, &mut ply, &PlyWriteOptions::default()).unwrap();
        let back = read_ply(&ply).expect("written PLY reads back");
        assert_eq!(back.num_faces(), d.mesh.num_faces());
    }
});
