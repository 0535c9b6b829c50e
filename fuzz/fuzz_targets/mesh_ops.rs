//! Meshes built from arbitrary bytes, through every public operation on untrusted meshes:
//! building (`PolyMesh::from_parts` must refuse, never panic, on raw arrays), `analyze`
//! (checked against the brute-force reference topology of luxel-testkit), the half-edge build
//! (checked with the shared invariant checker), triangulation, `TriMesh::from_poly`, weld
//! (checked against brute force), vertex normals, both writers (their output must read
//! back, subdivision tags included), and Loop and Catmull-Clark subdivision with random tags
//! and options, and simplification to random targets.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use luxel_geometry::simplify::{simplify, SimplifyOptions, SimplifyTarget};
use luxel_geometry::subdivision::{subdivide, LoopWeights, Scheme, SubdivisionOptions};
use luxel_geometry::{
    analyze, triangulate, vertex_normals, weld, Attribute, EdgeSharpness, FaceRange,
    HalfEdgeMesh, NormalWeighting, PolyMesh, PolyMeshParts, TriMesh, VertexSharpness, NO_INDEX,
};
use luxel_io::obj::{read_obj, write_obj};
use luxel_io::ply::{read_ply, write_ply, PlyWriteOptions};
use luxel_math::{Normal3, Point2, Point3};

/// Raw, possibly invalid arrays: `from_parts` must say why, without panicking.
fn raw_parts(u: &mut Unstructured<'_>) -> Result<PolyMeshParts> {
    let nv = u.int_in_range(0..=8)?;
    let mut p = PolyMeshParts::default();
    for _ in 0..nv {
        p.positions.push(Point3::new(u.arbitrary()?, u.arbitrary()?, u.arbitrary()?));
    }
    p.face_starts = (0..u.int_in_range(0..=4)?).map(|_| u.arbitrary()).collect::<Result<_>>()?;
    p.corner_positions = (0..u.int_in_range(0..=12)?).map(|_| u.int_in_range(0..=9)).collect::<Result<_>>()?;
    if u.arbitrary()? {
        let values = (0..u.int_in_range(0..=3)?).map(|_| Ok(Point2::new(u.arbitrary()?, 0.0))).collect::<Result<_>>()?;
        let indices = (0..u.int_in_range(0..=12)?).map(|_| u.int_in_range(0..=4)).collect::<Result<_>>()?;
        p.uvs = Attribute::PerCorner { values, indices };
    }
    p.line_starts = (0..u.int_in_range(0..=3)?).map(|_| u.int_in_range(0..=4)).collect::<Result<_>>()?;
    p.line_vertices = (0..u.int_in_range(0..=4)?).map(|_| u.int_in_range(0..=9)).collect::<Result<_>>()?;
    p.points = (0..u.int_in_range(0..=2)?).map(|_| u.int_in_range(0..=9)).collect::<Result<_>>()?;
    if u.arbitrary()? {
        p.groups.push(FaceRange { name: String::new(), start: u.int_in_range(0..=5)? });
    }
    if u.arbitrary()? {
        p.weights = Some((0..u.int_in_range(0..=9)?).map(|_| u.arbitrary()).collect::<Result<_>>()?);
    }
    Ok(p)
}

/// A valid mesh: positions on a small lattice (so that coincident, collinear and coplanar
/// points are common) at a scale from tiny to huge, faces of 3 to 12 corners (sometimes one of
/// up to 200) over those positions, and optional per-vertex or per-corner attributes.
fn valid_mesh(u: &mut Unstructured<'_>) -> Result<PolyMesh> {
    let nv: usize = u.int_in_range(1..=24)?;
    let scale = 2f32.powi(i32::from(u.int_in_range(-60i8..=60)?));
    let mut p = PolyMeshParts::default();
    for _ in 0..nv {
        let c = |u: &mut Unstructured<'_>| -> Result<f32> { Ok(f32::from(u.int_in_range(-3i8..=3)?) * scale) };
        p.positions.push(Point3::new(c(u)?, c(u)?, c(u)?));
    }
    let nf = u.int_in_range(0..=20)?;
    let nv32 = u32::try_from(nv).unwrap();
    for _ in 0..nf {
        let k = if u.ratio(1, 16)? { u.int_in_range(3..=200)? } else { u.int_in_range(3..=12)? };
        let face: Vec<u32> = (0..k).map(|_| u.int_in_range(0..=nv32 - 1)).collect::<Result<_>>()?;
        p.push_face(&face);
    }
    let nc = p.corner_positions.len();
    match u.int_in_range(0..=2)? {
        1 => p.uvs = Attribute::PerVertex((0..nv).map(|i| Point2::new(i as f32, 0.5)).collect()),
        2 => {
            let n: u32 = u.int_in_range(1..=6)?;
            let indices = (0..nc).map(|_| Ok(if u.ratio(1, 8)? { NO_INDEX } else { u.int_in_range(0..=n - 1)? })).collect::<Result<_>>()?;
            p.uvs = Attribute::PerCorner { values: (0..n).map(|i| Point2::new(0.25 * i as f32, 1.0)).collect(), indices };
        }
        _ => {}
    }
    if u.arbitrary()? {
        p.normals = Attribute::PerVertex(vec![Normal3::new(0.0, 0.0, 1.0); nv]);
    }
    let nf32 = u32::try_from(p.num_faces()).unwrap();
    for list in [&mut p.groups, &mut p.materials] {
        if u.arbitrary()? {
            let a = u.int_in_range(0..=nf32)?;
            let b = u.int_in_range(a..=nf32)?;
            list.push(FaceRange { name: "a".into(), start: a });
            list.push(FaceRange { name: "b c".into(), start: b });
        }
    }
    if u.arbitrary()? {
        p.push_line(&[0, nv32 - 1]);
        p.points.push(0);
    }
    // Subdivision tags: creases on face sides (and sometimes on two vertices without an
    // edge), corners; sharpness from 0 through fractions to infinity.
    let sharpness = |u: &mut Unstructured<'_>| -> Result<f32> {
        Ok([0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, f32::INFINITY][u.int_in_range(0..=7)?])
    };
    for _ in 0..u.int_in_range(0..=6)? {
        let (a, b) = (u.int_in_range(0..=nv32 - 1)?, u.int_in_range(0..=nv32 - 1)?);
        if a != b {
            let s = sharpness(u)?;
            p.edge_sharpness.push(EdgeSharpness { vertices: [a, b], sharpness: s });
        }
    }
    if nc > 1 && u.arbitrary()? {
        let c = u.int_in_range(0..=nc - 2)?;
        let [a, b] = [p.corner_positions[c], p.corner_positions[c + 1]];
        if a != b {
            let s = sharpness(u)?;
            p.edge_sharpness.push(EdgeSharpness { vertices: [a, b], sharpness: s });
        }
    }
    for _ in 0..u.int_in_range(0..=2)? {
        let v = u.int_in_range(0..=nv32 - 1)?;
        let s = sharpness(u)?;
        p.vertex_sharpness.push(VertexSharpness { vertex: v, sharpness: s });
    }
    Ok(PolyMesh::from_parts(p).expect("constructed valid"))
}

fn brute_weld(points: &[Point3], eps: f32) -> Vec<u32> {
    let eps2 = f64::from(eps) * f64::from(eps);
    let mut rep: Vec<u32> = Vec::new();
    for (v, q) in points.iter().enumerate() {
        let r = (0..v)
            .find(|&r| rep[r] as usize == r && points[r].as_f64().distance_squared(q.as_f64()) <= eps2)
            .unwrap_or(v);
        rep.push(u32::try_from(r).unwrap());
    }
    rep
}

fn run(data: &[u8]) -> Result<()> {
    let mut u = Unstructured::new(data);
    if u.ratio(1, 4)? {
        // Anything but a panic is fine; a mesh that builds must analyze, write and read back.
        if let Ok(m) = PolyMesh::from_parts(raw_parts(&mut u)?) {
            let _ = analyze(&m);
            let mut obj = Vec::new();
            if m.num_vertices() > 0 {
                write_obj(&m, &mut obj).unwrap();
                assert_eq!(read_obj(&obj).expect("written OBJ reads back").mesh.num_faces(), m.num_faces());
            } else {
                assert!(write_obj(&m, &mut obj).is_err() && obj.is_empty());
            }
        }
        return Ok(());
    }
    let m = valid_mesh(&mut u)?;
    let r = analyze(&m);
    luxel_testkit::reference::check_report(&m, &r).unwrap();
    // Finite f32 coordinates give finite f64 areas and volumes (products stay below 1e80).
    assert!(r.area.is_finite() && r.signed_volume.is_finite());
    match HalfEdgeMesh::from_poly(&m) {
        Ok(h) => {
            luxel_testkit::check_half_edge_mesh(&h, &m).unwrap();
            assert!(r.is_manifold && r.is_oriented && r.repeated_vertex_faces.is_empty());
        }
        Err(_) => assert!(!r.is_manifold || !r.is_oriented || !r.repeated_vertex_faces.is_empty()),
    }
    let tri = triangulate(&m).unwrap();
    assert_eq!(tri.num_faces(), m.num_corners() - 2 * m.num_faces());
    assert!(tri.is_triangle_mesh());
    let tm = TriMesh::from_poly(&m).unwrap();
    assert_eq!(tm.num_triangles(), tri.num_faces());
    for w in [NormalWeighting::Area, NormalWeighting::Angle] {
        assert!(vertex_normals(&m, w).iter().all(|n| n.is_finite()));
    }
    let eps = [0.0f32, 1e-30, 0.5, 1.5, 1e30][u.int_in_range(0..=4)?] * m.positions()[0].x.abs().max(1e-30);
    if eps.is_finite() {
        assert_eq!(luxel_geometry::weld::weld_positions(m.positions(), eps).unwrap(), brute_weld(m.positions(), eps));
        let welded = weld(&m, eps).unwrap();
        assert!(welded.num_vertices() <= m.num_vertices());
    }
    // Every file luxel writes is one luxel reads.
    let mut obj = Vec::new();
    write_obj(&m, &mut obj).unwrap();
    let back = read_obj(&obj).expect("written OBJ reads back").mesh;
    assert_eq!(back.positions(), m.positions());
    assert_eq!(back.corner_positions(), m.corner_positions());
    assert_eq!(back.groups(), m.groups());
    assert_eq!(back.edge_sharpness(), m.edge_sharpness());
    assert_eq!(back.vertex_sharpness(), m.vertex_sharpness());
    let mut ply = Vec::new();
    write_ply(&m, &mut ply, &PlyWriteOptions::default()).unwrap();
    let back = read_ply(&ply).expect("written PLY reads back");
    assert_eq!(back.num_faces(), m.num_faces());
    // Subdivision: a result that keeps the counts and the Euler characteristic, or an error.
    let scheme = if u.arbitrary()? { Scheme::Loop } else { Scheme::CatmullClark };
    let levels = u.int_in_range(0..=2)?;
    let options = SubdivisionOptions {
        weights: if u.arbitrary()? { LoopWeights::Warren } else { LoopWeights::Loop },
        crease_angle: if u.arbitrary()? { Some(f64::from(u.int_in_range(0u8..=180)?)) } else { None },
        boundary_corners: u.arbitrary()?,
        memory_limit: if u.ratio(1, 8)? { 4096 } else { 1 << 30 },
    };
    if let Ok(s) = subdivide(&m, scheme, levels, &options) {
        let after = analyze(&s.mesh);
        assert_eq!(after.euler_characteristic, r.euler_characteristic);
        assert!(s.mesh.positions().iter().all(|q| q.x.is_finite() && q.y.is_finite() && q.z.is_finite()));
        if levels > 0 {
            match scheme {
                Scheme::Loop => assert_eq!(s.mesh.num_faces(), m.num_faces() * 4usize.pow(levels)),
                Scheme::CatmullClark => assert!(s.mesh.faces().all(|f| f.len() == 4)),
            }
        }
    }
    // Simplification: never anything non-manifold or flipped, the topology kept.
    if m.is_triangle_mesh() {
        let target = match u.int_in_range(0..=2)? {
            0 => SimplifyTarget::Ratio(f64::from(u.int_in_range(1u8..=100)?) / 100.0),
            1 => SimplifyTarget::Faces(u.int_in_range(0..=m.num_faces())?),
            _ => SimplifyTarget::MaxError(f64::from(u.int_in_range(0u8..=10)?) * f64::from(m.positions()[0].x.abs()).max(1e-3)),
        };
        let options = SimplifyOptions { lock_boundary: u.arbitrary()?, ..SimplifyOptions::new(target) };
        if let Ok(s) = simplify(&m, &options) {
            let after = analyze(&s.mesh);
            assert!(after.non_manifold_edges.is_empty());
            assert_eq!(after.euler_characteristic, r.euler_characteristic);
            assert_eq!(s.face_origin.len(), s.mesh.num_faces());
            assert!(s.error_max.is_finite() || r.area.is_infinite());
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(data);
});
