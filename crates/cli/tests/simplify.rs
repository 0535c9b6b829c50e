//! `luxel mesh simplify` end to end, and simplification of every shared mesh: nothing
//! non-manifold, degenerate or folded made, boundary loops kept, no panic at any ratio.

#![allow(clippy::print_stderr)] // the corpus test reports what it measured

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use luxel_accel::{Bvh, Triangles};
use luxel_geometry::simplify::{simplify, SimplifyOptions, SimplifyTarget};
use luxel_geometry::{analyze, PolyMesh, TriMesh};
use luxel_math::Point3;
use luxel_testkit::data::shared_data;

fn luxel(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luxel"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(path: &Path) -> PolyMesh {
    luxel_io::read_mesh(path).unwrap().mesh
}

fn face_normal(p: [Point3; 3]) -> [f64; 3] {
    let q = p.map(|x| [x.x, x.y, x.z].map(f64::from));
    let (u, v) = (
        [0, 1, 2].map(|i| q[1][i] - q[0][i]),
        [0, 1, 2].map(|i| q[2][i] - q[0][i]),
    );
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// The fraction of the output's area whose faces face the same way as the input's nearest
/// face (from the face centroid).
fn agreeing_area(input: &PolyMesh, output: &PolyMesh) -> f64 {
    let tri = TriMesh::from_poly(input).unwrap();
    let bvh = Bvh::build(Triangles::new(tri.positions(), tri.indices()).unwrap()).unwrap();
    let (mut good, mut all) = (0f64, 0f64);
    for f in 0..output.num_faces() {
        let p: Vec<Point3> = output.face_points(f).collect();
        let p = [p[0], p[1], p[2]];
        let n = face_normal(p);
        let area = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let c = Point3::new(
            (p[0].x + p[1].x + p[2].x) / 3.0,
            (p[0].y + p[1].y + p[2].y) / 3.0,
            (p[0].z + p[1].z + p[2].z) / 3.0,
        );
        let Some(hit) = bvh.closest_point(c, f32::INFINITY) else {
            continue;
        };
        let m = face_normal(tri.triangle(hit.prim as usize).unwrap());
        all += area;
        if n[0] * m[0] + n[1] * m[1] + n[2] * m[2] > 0.0 {
            good += area;
        }
    }
    if all > 0.0 {
        good / all
    } else {
        1.0
    }
}

#[test]
fn every_shared_mesh_simplifies_soundly_at_any_ratio() {
    let Some(dir) = shared_data("meshes") else {
        return;
    };
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    names.sort();
    for path in names {
        let mut m = read(&path);
        if !m.is_triangle_mesh() {
            m = luxel_geometry::triangulate(&m).unwrap();
        }
        let before = analyze(&m);
        for ratio in [0.5, 0.1, 0.01] {
            let r = match simplify(&m, &SimplifyOptions::new(SimplifyTarget::Ratio(ratio))) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{}: refused: {e}", path.display());
                    assert!(!e.to_string().is_empty());
                    continue;
                }
            };
            let after = analyze(&r.mesh);
            let name = format!("{} at {ratio}", path.display());
            assert!(
                after.non_manifold_edges.is_empty(),
                "{name}: non-manifold edges"
            );
            assert!(after.duplicate_faces.is_empty(), "{name}: duplicate faces");
            assert!(after.repeated_vertex_faces.is_empty(), "{name}");
            // New faces of zero area: none beyond the input's own.
            assert!(
                after.degenerate_faces.len() <= before.degenerate_faces.len(),
                "{name}: {} degenerate faces",
                after.degenerate_faces.len()
            );
            assert_eq!(
                after.boundary_loops.len(),
                before.boundary_loops.len(),
                "{name}: boundary loops"
            );
            assert_eq!(
                after.euler_characteristic, before.euler_characteristic,
                "{name}: topology"
            );
            // No face flipped: each output face faces as the input face it is.
            assert_eq!(r.face_origin.len(), r.mesh.num_faces());
            for (f, &o) in r.face_origin.iter().enumerate() {
                let p: Vec<Point3> = r.mesh.face_points(f).collect();
                let q: Vec<Point3> = m.face_points(o as usize).collect();
                let (n, n0) = (
                    face_normal([p[0], p[1], p[2]]),
                    face_normal([q[0], q[1], q[2]]),
                );
                let d = n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2];
                assert!(
                    d > 0.0 || n0 == [0.0; 3],
                    "{name}: face {f} (input face {o}) flipped"
                );
            }
            // By the nearest input face too (a weaker measure: near a sharp edge or a thin
            // part the nearest face can be the one across it; MeshLab's and Open3D's quadric
            // decimations score 0.951 and 0.955 on ogre at 1 %).
            let agree = agreeing_area(&m, &r.mesh);
            eprintln!(
                "{name}: {} -> {} faces, error {:.2e} ({:.2e} relative), {:.4} of the area facing as the nearest input face",
                r.faces_before, r.faces_after, r.error_max, r.error_max_relative, agree
            );
            // (On a mesh of a few hundred faces the nearest input face to a centroid says
            // little: the faces are larger than the features.)
            if r.faces_after >= 500 {
                assert!(
                    agree > 0.9,
                    "{name}: only {agree} of the area faces as the input"
                );
            }
        }
    }
}

#[test]
fn cli_simplifies_with_json_and_refuses_bad_targets() {
    let dir = tempfile::tempdir().unwrap();
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/meshes/knot.obj");
    let out = dir.path().join("knot-small.obj");
    let o = luxel(&[
        "mesh",
        "simplify",
        input.to_str().unwrap(),
        out.to_str().unwrap(),
        "--ratio",
        "0.25",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = String::from_utf8_lossy(&o.stdout);
    for key in [
        "faces_before",
        "faces_after",
        "error_max",
        "error_max_relative",
        "seconds",
    ] {
        assert!(json.contains(&format!("\"{key}\": ")), "{json}");
    }
    let before = read(&input).num_faces();
    let after = read(&out).num_faces();
    assert!(
        after <= before / 4 + 1 && after + 4 >= before / 4,
        "{before} -> {after}"
    );
    let bad = dir.path().join("bad.obj");
    for args in [
        vec!["--ratio", "0"],
        vec!["--ratio", "1.5"],
        vec!["--max-error", "-1"],
        vec!["--ratio", "0.5", "--boundary-weight", "-1"],
        vec!["--ratio", "0.5", "--boundary-weight", "inf"],
        vec!["--ratio", "0.5", "--faces", "10"],
        vec![],
    ] {
        let mut a = vec![
            "mesh",
            "simplify",
            input.to_str().unwrap(),
            bad.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let o = luxel(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(!bad.exists());
    }
    let o = luxel(&[
        "mesh",
        "simplify",
        input.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--faces",
        "100000000",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("more than the mesh's"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
}

/// `luxel mesh distance`: zero from a mesh to itself; and the bunny simplified to 10 % and
/// 1 % is as close to the original as libigl's qslim and MeshLab's quadric edge collapse get
/// (RMS 2.49e-4 and 2.74e-4 of the bounding-box diagonal at 6,945 faces, 1.88e-3 and 2.55e-3
/// at 695, measured by benches/peers/mesh on 200k samples per surface).
#[test]
fn distance_is_zero_to_itself_and_the_simplified_bunny_is_as_close_as_the_peers() {
    let dir = tempfile::tempdir().unwrap();
    let knot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/meshes/knot.obj");
    let k = knot.to_str().unwrap();
    let o = luxel(&["mesh", "distance", k, k, "--samples", "20000", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = String::from_utf8_lossy(&o.stdout).into_owned();
    let first = |json: &str, key: &str| -> f64 {
        json.split(&format!("\"{key}\": "))
            .nth(1)
            .and_then(|s| s.split([',', '}']).next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{json}"))
    };
    // f32 rounding of the closest points only (the knot spans about 6 units).
    assert!(
        first(&json, "hausdorff") < 1e-6 && json.contains("\"a_to_b\""),
        "{json}"
    );
    let o = luxel(&["mesh", "distance", k, k, "--samples", "0"]);
    assert_eq!(o.status.code(), Some(2));

    let Some(bunny) = shared_data("meshes/stanford-bunny.obj") else {
        return;
    };
    let b = bunny.to_str().unwrap();
    let rms_at = |faces: &str| {
        let out = dir.path().join(format!("bunny-{faces}.obj"));
        let o = luxel(&[
            "mesh",
            "simplify",
            b,
            out.to_str().unwrap(),
            "--faces",
            faces,
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let o = luxel(&[
            "mesh",
            "distance",
            b,
            out.to_str().unwrap(),
            "--samples",
            "200000",
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        first(&String::from_utf8_lossy(&o.stdout), "rms")
    };
    let m = read(&bunny);
    let tri = TriMesh::from_poly(&m).unwrap();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for t in tri.indices() {
        for &v in t {
            let p = tri.positions()[v as usize];
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let diag = f64::from(((0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f32>()).sqrt());
    let relative = rms_at("6945") / diag;
    eprintln!("bunny at 10 %: RMS {relative:.3e} of the diagonal");
    // The peers' 2.49e-4 and 2.74e-4, with 2 % for the sampling of two different tools.
    assert!(
        relative < 2.49e-4 * 1.02,
        "RMS {relative:.3e} of the diagonal"
    );
    // At 1 % (695 faces): qslim 1.88e-3, MeshLab 2.55e-3.
    let relative = rms_at("695") / diag;
    eprintln!("bunny at 1 %: RMS {relative:.3e} of the diagonal");
    assert!(
        relative < 1.88e-3 * 1.02,
        "RMS {relative:.3e} of the diagonal"
    );
}
