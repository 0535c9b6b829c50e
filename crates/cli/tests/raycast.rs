//! End-to-end tests of `luxel raycast` and `luxel bench accel`: the hit arrays against
//! known answers, every accelerator and mode, and bad input.

use luxel_io::npy::{NpyArray, NpyData};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luxel"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The unit cube [0, 1]^3 as 12 triangles.
fn cube(dir: &Path) -> PathBuf {
    let p = dir.join("cube.obj");
    std::fs::write(
        &p,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
         f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n",
    )
    .unwrap();
    p
}

fn write_rays(dir: &Path, name: &str, cols: usize, rows: &[f32]) -> PathBuf {
    let p = dir.join(name);
    let a = NpyArray::new(vec![rows.len() / cols, cols], NpyData::F32(rows.to_vec())).unwrap();
    luxel_io::npy::write_npy_file(&p, &a).unwrap();
    p
}

fn read_hits(p: &Path) -> (Vec<f32>, Vec<i64>, Vec<f32>, Vec<f32>) {
    let arrays = luxel_io::npz::read_npz_file(p).unwrap();
    let get = |n: &str| &arrays.iter().find(|(k, _)| k == n).unwrap().1;
    (
        get("t").as_f32().unwrap().to_vec(),
        get("prim").as_i64().unwrap().to_vec(),
        get("u").as_f32().unwrap().to_vec(),
        get("v").as_f32().unwrap().to_vec(),
    )
}

const INF: f32 = f32::INFINITY;

#[test]
fn hits_on_the_cube_for_every_accelerator() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cube(dir.path());
    #[rustfmt::skip]
    let rays = write_rays(dir.path(), "rays.npy", 8, &[
        // From the centre along +x: hits the face x = 1 at t = 0.5.
        0.5, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0, INF,
        // From outside along -z onto z = 1 at t = 2 (unit direction).
        0.25, 0.25, 3.0, 0.0, 0.0, -1.0, 0.0, INF,
        // The same with t_max = 2 exactly: inclusive, still a hit.
        0.25, 0.25, 3.0, 0.0, 0.0, -1.0, 0.0, 2.0,
        // t_min past the near face: the far face z = 0 at t = 3.
        0.25, 0.25, 3.0, 0.0, 0.0, -1.0, 2.5, INF,
        // Missing the cube.
        5.0, 5.0, 5.0, 1.0, 0.0, 0.0, 0.0, INF,
        // Invalid rows: zero direction, NaN origin, t_min > t_max.
        0.5, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0, INF,
        f32::NAN, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0, INF,
        0.5, 0.5, 0.5, 1.0, 0.0, 0.0, 1.0, 0.5,
    ]);
    for accel in ["bvh", "wide-bvh", "kdtree", "grid", "octree", "brute"] {
        let out = dir.path().join(format!("{accel}.npz"));
        let o = run(&[
            "raycast",
            mesh.to_str().unwrap(),
            rays.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--accel",
            accel,
        ]);
        assert!(o.status.success(), "{accel}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("3 of 8 rays cannot hit anything")
                && stderr(&o).contains("row 5: the direction is zero"),
            "{}",
            stderr(&o)
        );
        let (t, prim, u, v) = read_hits(&out);
        assert_eq!(t, [0.5, 2.0, 2.0, 3.0, INF, INF, INF, INF], "{accel}");
        assert_eq!(&prim[4..], [-1, -1, -1, -1]);
        assert!(prim[..4].iter().all(|&p| (0..12).contains(&p)));
        // Faces in file order, two triangles each: x = 1 is face 5, z = 1 face 1, z = 0 face 0.
        assert_eq!(prim[0] / 2, 5);
        assert_eq!(prim[1] / 2, 1);
        assert_eq!(prim[3] / 2, 0);
        for i in 0..4 {
            assert!(u[i] >= 0.0 && v[i] >= 0.0 && u[i] + v[i] <= 1.0);
        }
        assert_eq!((&u[4..], &v[4..]), (&[0.0; 4][..], &[0.0; 4][..]));
    }
}

#[test]
fn any_hit_and_six_column_rays() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cube(dir.path());
    #[rustfmt::skip]
    let rays = write_rays(dir.path(), "rays.npy", 6, &[
        0.25, 0.25, 3.0, 0.0, 0.0, -1.0,
        0.25, 0.25, 3.0, 0.0, 0.0, 1.0,
    ]);
    let out = dir.path().join("hits.npz");
    let o = run(&[
        "raycast",
        mesh.to_str().unwrap(),
        rays.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--any-hit",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (t, prim, _, _) = read_hits(&out);
    // Either face along the ray may come first; both lie on it.
    assert!(t[0] == 2.0 || t[0] == 3.0, "{t:?}");
    assert!(prim[0] >= 0);
    assert_eq!((t[1], prim[1]), (INF, -1));
}

#[test]
fn bad_ray_files_are_rejected_with_a_reason_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cube(dir.path());
    let out = dir.path().join("hits.npz");
    let wrong_shape = write_rays(dir.path(), "five.npy", 5, &[0.0; 10]);
    let ints = dir.path().join("ints.npy");
    luxel_io::npy::write_npy_file(
        &ints,
        &NpyArray::new(vec![1, 6], NpyData::I64(vec![0; 6])).unwrap(),
    )
    .unwrap();
    let truncated = dir.path().join("truncated.npy");
    let bytes = std::fs::read(write_rays(dir.path(), "ok.npy", 6, &[1.0; 60])).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() - 7]).unwrap();
    let garbage = dir.path().join("garbage.npy");
    std::fs::write(&garbage, b"not a numpy file").unwrap();
    for (file, message) in [
        (&wrong_shape, "found shape [2, 5]"),
        (&ints, "expected float32 rays, found int64"),
        (&truncated, "bytes"),
        (&garbage, "garbage.npy"),
        (&dir.path().join("missing.npy"), "missing.npy"),
    ] {
        let o = run(&[
            "raycast",
            mesh.to_str().unwrap(),
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", file.display());
        assert!(
            stderr(&o).contains(message),
            "{}: {}",
            file.display(),
            stderr(&o)
        );
        assert!(!out.exists());
    }
    // Bad usage: the output is not .npz, or its folder is missing; an unknown accelerator.
    let ok = dir.path().join("ok.npy");
    for (args, code) in [
        (vec!["-o", "hits.txt"], 2),
        (vec!["-o", "/nonexistent/dir/hits.npz"], 1),
        (vec!["-o", "x.npz", "--accel", "quadtree"], 2),
        (vec!["-o", "x.npz", "--threads", "0"], 2),
    ] {
        let mut a = vec!["raycast", mesh.to_str().unwrap(), ok.to_str().unwrap()];
        a.extend(args.iter().copied());
        let o = run(&a);
        assert_eq!(o.status.code(), Some(code), "{a:?}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        6,
        "no output file left behind"
    );
}

#[test]
fn bench_accel_reports_every_accelerator_as_json_and_writes_its_rays() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cube(dir.path());
    let rays = dir.path().join("bench-rays.npy");
    let o = run(&[
        "bench",
        "accel",
        mesh.to_str().unwrap(),
        "--rays",
        "2000",
        "--repeat",
        "1",
        "--json",
        "--write-rays",
        rays.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["accel"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["bvh", "wide-bvh", "kdtree", "grid", "octree", "brute"]
    );
    let hits: Vec<u64> = rows.iter().map(|r| r["hits"].as_u64().unwrap()).collect();
    // Camera rays framing the cube: every accelerator sees the same hits, and some.
    assert!(
        hits.iter().all(|&h| h == hits[0]) && hits[0] > 500,
        "{hits:?}"
    );
    for r in &rows {
        for key in [
            "build_ms",
            "memory_bytes",
            "mrays_1_thread",
            "mrays_all_threads",
        ] {
            assert!(r[key].as_f64().unwrap() >= 0.0, "{key}");
        }
    }
    let a = luxel_io::npy::read_npy_file(&rays).unwrap();
    assert_eq!(a.shape(), [2000, 8]);
    // The written rays cast the same hits again.
    let out = dir.path().join("hits.npz");
    let o = run(&[
        "raycast",
        mesh.to_str().unwrap(),
        rays.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, prim, _, _) = read_hits(&out);
    assert_eq!(prim.iter().filter(|&&p| p >= 0).count() as u64, hits[0]);
}
