//! `luxel mesh subdivide` end to end, and luxel's subdivision against libigl's, Open3D's and
//! MeshLab's on the shared meshes (../shared/data/ref), and on every shared mesh for any
//! level without a panic.

#![allow(clippy::print_stderr)] // the corpus test reports what each mesh was refused for

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use luxel_geometry::subdivision::{subdivide, LoopWeights, Scheme, SubdivisionOptions};
use luxel_geometry::{analyze, PolyMesh};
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

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes/meshes")
        .join(name)
}

/// Every vertex of `ours` matched to the vertex of `theirs` at the same place (within `tol`),
/// one to one, and the faces equal as sets of matched vertices. Returns the largest distance.
#[track_caller]
fn assert_same_mesh(ours: &PolyMesh, theirs: &PolyMesh, tol: f64) -> f64 {
    assert_eq!(ours.num_vertices(), theirs.num_vertices());
    assert_eq!(ours.num_faces(), theirs.num_faces());
    let cell = |q: luxel_math::Point3| {
        [q.x, q.y, q.z].map(|x| (f64::from(x) / (10.0 * tol)).floor() as i64)
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, &q) in theirs.positions().iter().enumerate() {
        grid.entry(cell(q)).or_default().push(i);
    }
    let mut map = vec![usize::MAX; ours.num_vertices()];
    let mut used = vec![false; theirs.num_vertices()];
    let mut worst = 0f64;
    for (v, &q) in ours.positions().iter().enumerate() {
        let c = cell(q);
        let mut best = (f64::INFINITY, usize::MAX);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for &i in grid
                        .get(&[c[0] + dx, c[1] + dy, c[2] + dz])
                        .into_iter()
                        .flatten()
                    {
                        let r = theirs.positions()[i];
                        let d = f64::from(
                            (r.x - q.x)
                                .abs()
                                .max((r.y - q.y).abs())
                                .max((r.z - q.z).abs()),
                        );
                        if d < best.0 {
                            best = (d, i);
                        }
                    }
                }
            }
        }
        assert!(
            best.0 <= tol,
            "vertex {v} at {q:?}: nearest reference vertex {:e} away",
            best.0
        );
        assert!(
            !used[best.1],
            "two vertices match reference vertex {}",
            best.1
        );
        used[best.1] = true;
        map[v] = best.1;
        worst = worst.max(best.0);
    }
    let key = |f: &[u32], m: &dyn Fn(u32) -> usize| {
        let mut k: Vec<usize> = f.iter().map(|&v| m(v)).collect();
        k.sort_unstable();
        k
    };
    let mut a: Vec<Vec<usize>> = ours.faces().map(|f| key(f, &|v| map[v as usize])).collect();
    let mut b: Vec<Vec<usize>> = theirs.faces().map(|f| key(f, &|v| v as usize)).collect();
    a.sort();
    b.sort();
    assert!(a == b, "the faces differ");
    worst
}

/// One level of Loop with Warren's weights agrees with libigl and Open3D on cube-tri and Spot;
/// with Loop's weights, with MeshLab on cube-tri. The references are written with 17
/// significant digits; luxel's mesh stores f32, so agreement is to f32 rounding (1e-6 here).
#[test]
fn loop_agrees_with_libigl_open3d_and_meshlab() {
    for (input, reference, weights) in [
        ("cube-tri", "loop1_cube-tri_libigl", LoopWeights::Warren),
        ("spot", "loop1_spot_libigl", LoopWeights::Warren),
        ("spot", "loop1_spot_open3d", LoopWeights::Warren),
        ("cube-tri", "loop1_cube-tri_pymeshlab", LoopWeights::Loop),
    ] {
        let (Some(a), Some(b)) = (
            shared_data(&format!("meshes/{input}.obj")),
            shared_data(&format!("ref/{reference}.obj")),
        ) else {
            return;
        };
        let options = SubdivisionOptions {
            weights,
            ..SubdivisionOptions::default()
        };
        let ours = subdivide(&read(&a), Scheme::Loop, 1, &options)
            .unwrap()
            .mesh;
        let theirs = read(&b);
        let worst = assert_same_mesh(&ours, &theirs, 1e-6);
        // libigl keeps the input's vertices first, in order, as luxel does.
        if reference.contains("libigl") {
            let n = read(&a).num_vertices();
            assert_eq!(&ours.positions()[..n].len(), &n);
            for v in 0..n {
                let (p, q) = (ours.positions()[v], theirs.positions()[v]);
                assert!(
                    (p.x - q.x).abs() < 1e-6
                        && (p.y - q.y).abs() < 1e-6
                        && (p.z - q.z).abs() < 1e-6
                );
            }
        }
        assert!(worst < 1e-6, "{reference}: {worst:e}");
    }
    // Warren's and Loop's weights differ where the valence is neither 3 nor 6 (cube-tri has
    // valence 4 and 5 vertices): the other weights must not match.
    if let (Some(a), Some(b)) = (
        shared_data("meshes/cube-tri.obj"),
        shared_data("ref/loop1_cube-tri_pymeshlab.obj"),
    ) {
        let ours = subdivide(&read(&a), Scheme::Loop, 1, &SubdivisionOptions::default())
            .unwrap()
            .mesh;
        let differ = (0..ours.num_vertices()).any(|v| {
            let p = ours.positions()[v];
            read(&b)
                .positions()
                .iter()
                .all(|q| (p.x - q.x).abs() + (p.y - q.y).abs() + (p.z - q.z).abs() > 1e-4)
        });
        assert!(differ, "Warren's weights reproduced MeshLab's Loop weights");
    }
}

/// Every shared mesh: Catmull-Clark and (for triangle meshes) Loop for 0 to 2 levels finish,
/// keep the Euler characteristic and the boundary loops, or refuse with an error.
#[test]
fn every_shared_mesh_subdivides_or_is_refused_clearly() {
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
        let m = read(&path);
        let before = analyze(&m);
        let levels = if m.num_faces() > 20_000 { 1 } else { 2 };
        for scheme in [Scheme::Loop, Scheme::CatmullClark] {
            match subdivide(&m, scheme, levels, &SubdivisionOptions::default()) {
                Ok(r) => {
                    let after = analyze(&r.mesh);
                    assert_eq!(
                        after.euler_characteristic,
                        before.euler_characteristic,
                        "{}",
                        path.display()
                    );
                    assert_eq!(
                        after.boundary_loops.len(),
                        before.boundary_loops.len(),
                        "{}",
                        path.display()
                    );
                    assert!(after.non_manifold_edges.is_empty());
                }
                Err(e) => {
                    let s = e.to_string();
                    assert!(!s.is_empty());
                    eprintln!("{}: {scheme:?}: {s}", path.display());
                }
            }
        }
    }
    // The bunny (1,113 isolated vertices) and ogre (non-manifold vertices) are targets:
    // both must work.
    for name in ["stanford-bunny.obj", "ogre.obj"] {
        if let Some(p) = shared_data(&format!("meshes/{name}")) {
            let r = subdivide(&read(&p), Scheme::Loop, 1, &SubdivisionOptions::default());
            assert!(r.is_ok(), "{name}: {}", r.unwrap_err());
        }
    }
}

#[test]
fn cli_subdivides_writes_json_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spot-cc.obj");
    let input = shipped("spot-control-mesh.obj");
    let o = luxel(&[
        "mesh",
        "subdivide",
        input.to_str().unwrap(),
        out.to_str().unwrap(),
        "--levels",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = String::from_utf8_lossy(&o.stdout);
    // 180 faces of which 4 triangles, 160 quads and 16 pentagons or larger: one quad per
    // corner at level 1, then 4 per quad.
    let m = read(&input);
    let faces_after = 4 * m.num_corners();
    assert!(json.contains("\"scheme\": \"catmull-clark\""), "{json}");
    assert!(
        json.contains(&format!("\"faces_after\": {faces_after}")),
        "{json}"
    );
    assert_eq!(read(&out).num_faces(), faces_after);

    // Loop on quads: a clear error, exit 1, nothing written.
    let bad = dir.path().join("loop.obj");
    let o = luxel(&[
        "mesh",
        "subdivide",
        input.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--scheme",
        "loop",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("Loop subdivision needs triangles"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
    // A non-manifold edge, named.
    let fan = dir.path().join("fan.obj");
    std::fs::write(
        &fan,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
    )
    .unwrap();
    let o = luxel(&[
        "mesh",
        "subdivide",
        fan.to_str().unwrap(),
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("edge (0, 1) is shared by 3 faces"),
        "{}",
        stderr(&o)
    );
    // Bad usage: exit 2.
    for args in [
        vec!["--crease-angle", "200"],
        vec!["--scheme", "butterfly"],
        vec!["--levels", "-1"],
    ] {
        let mut a = vec![
            "mesh",
            "subdivide",
            input.to_str().unwrap(),
            bad.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let o = luxel(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    // Too many levels: refused with the estimate before any work.
    let o = luxel(&[
        "mesh",
        "subdivide",
        input.to_str().unwrap(),
        bad.to_str().unwrap(),
        "--levels",
        "20",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("20 levels would make"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());

    // Creases from the file's tags reach the subdivision, and the remaining ones are written.
    let tagged = dir.path().join("tagged.obj");
    std::fs::write(
        &tagged,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
         f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n\
         t crease 2/1 4 5 3\n",
    )
    .unwrap();
    let o = luxel(&[
        "mesh",
        "subdivide",
        tagged.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.matches("t crease 2/1").count(), 2, "{text}");
    assert!(text.contains(" 2\n"), "{text}");
}
