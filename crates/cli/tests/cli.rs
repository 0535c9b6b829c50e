//! End-to-end tests of the `luxel` binary: output, exit codes, and every kind of bad input.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn luxel() -> Command {
    Command::new(env!("CARGO_BIN_EXE_luxel"))
}

fn run(args: &[&str]) -> Output {
    luxel().args(args).output().unwrap()
}

fn run_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = luxel()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn shipped_mesh() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/meshes/spot-control-mesh.obj")
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn info_table_reports_topology_of_shipped_mesh() {
    let o = run(&["mesh", "info", shipped_mesh().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    // Spot's control cage (SOURCES.md of the shared corpus): 188 vertices, 180 faces, χ = 2.
    assert!(s.contains("188 (188 referenced, 0 unreferenced)"), "{s}");
    assert!(
        s.contains("180 (4 triangles, 160 quads, 16 larger polygons"),
        "{s}"
    );
    assert!(s.contains("euler characteristic    2"), "{s}");
    assert!(s.contains("watertight: yes"), "{s}");
}

#[test]
fn info_json_has_stable_keys() {
    let o = run(&["mesh", "info", "--json", shipped_mesh().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "file",
        "format",
        "vertices",
        "referenced_vertices",
        "unreferenced_vertices",
        "faces",
        "triangles",
        "quads",
        "polygons",
        "max_face_size",
        "corners",
        "edges",
        "uvs",
        "normals",
        "has_vertex_colors",
        "lines",
        "points",
        "objects",
        "groups",
        "materials",
        "boundary_edges",
        "boundary_loops",
        "non_manifold_edges",
        "non_manifold_vertices",
        "inconsistently_oriented_edges",
        "degenerate_faces",
        "duplicate_faces",
        "components",
        "euler_characteristic",
        "genus",
        "manifold",
        "closed",
        "oriented",
        "watertight",
        "halfedge",
        "area",
        "signed_volume",
        "bbox",
        "normals_max_area_angle_deviation_deg",
        "lists",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["vertices"], 188);
    assert_eq!(v["edges"], 366); // V - E + F = 188 - 366 + 180 = 2
    assert_eq!(v["genus"], 0);
    assert_eq!(v["halfedge"], "ok");
    assert!(v.get("vertex_normals").is_none());
    let o = run(&[
        "mesh",
        "info",
        "--json",
        "--normals",
        shipped_mesh().to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertex_normals"]["area"].as_array().unwrap().len(), 188);
}

#[test]
fn info_reads_stdin() {
    let o = run_stdin(
        &["mesh", "info", "--json", "-"],
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["faces"], 1);
    assert_eq!(v["boundary_loops"], 1);
    assert_eq!(v["area"], 0.5);
}

#[test]
fn help_has_examples_and_exits_zero() {
    for args in [
        vec!["--help"],
        vec!["mesh", "info", "--help"],
        vec!["mesh", "convert", "--help"],
    ] {
        let o = run(&args);
        assert!(o.status.success(), "{args:?}");
        assert!(stdout(&o).contains("Examples:"), "{args:?}");
    }
}

#[test]
fn bad_usage_exits_two() {
    assert_eq!(run(&["mesh", "frobnicate"]).status.code(), Some(2));
    assert_eq!(run(&["mesh", "info"]).status.code(), Some(2));
    let m = shipped_mesh();
    let o = run(&["mesh", "convert", m.to_str().unwrap(), "out.xyz"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: out.xyz: unknown output format"),
        "{}",
        stderr(&o)
    );
    let o = run(&["mesh", "convert", m.to_str().unwrap(), "-"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        "x.obj",
        "--weld",
        "-1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        "x.obj",
        "--weld",
        "nan",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn convert_round_trips_through_ply_and_stdout() {
    let d = tempfile::tempdir().unwrap();
    let ply = d.path().join("spot.ply");
    let obj = d.path().join("spot.obj");
    let m = shipped_mesh();
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        ply.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&[
        "mesh",
        "convert",
        ply.to_str().unwrap(),
        obj.to_str().unwrap(),
        "--weld",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // uv seams split vertices in PLY; welding exact duplicates gives the 188 back.
    let o = run(&["mesh", "info", "--json", obj.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 188);
    assert_eq!(v["faces"], 180);
    assert_eq!(v["watertight"], true);
    assert_eq!(files_in(d.path()), vec!["spot.obj", "spot.ply"]);
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        "-",
        "--to",
        "ply",
        "--triangulate",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o
        .stdout
        .starts_with(b"ply\nformat binary_little_endian 1.0\n"));
    let o = run_stdin(&["mesh", "info", "--json", "-"], &o.stdout);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["triangles"], 4 + 2 * 160 + 3 * 16);
}

/// Runs `mesh convert BAD out.obj` and checks: exit 1, an `error: ` line naming the file (and
/// place where given), and no output file left behind.
fn assert_bad_input(name: &str, content: &[u8], expected: &str) {
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join(name);
    std::fs::write(&input, content).unwrap();
    let out = d.path().join("out.obj");
    let o = run(&[
        "mesh",
        "convert",
        input.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
    let err = stderr(&o);
    let want = format!("error: {}{expected}", input.display());
    assert!(
        err.starts_with(&want),
        "{name}: got {err:?}, want it to start with {want:?}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        files_in(d.path()),
        vec![name.to_string()],
        "{name}: output left behind"
    );
    let o = run(&["mesh", "info", input.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(o.stdout.is_empty());
}

#[test]
fn bad_input_gets_a_clear_error_and_no_output() {
    assert_bad_input("empty.obj", b"", ": the file is empty");
    assert_bad_input("empty.ply", b"", ":1:1: the file is empty");
    assert_bad_input(
        "image.obj",
        b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR",
        ":3:1: found a NUL byte",
    );
    assert_bad_input(
        "text.obj",
        b"Dear user,\nthis is a letter.\n",
        ": no geometry",
    );
    assert_bad_input(
        "zero.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
        ":4:3: index 0 is invalid",
    );
    assert_bad_input(
        "range.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        ":4:1: element 0 references vertex 9",
    );
    assert_bad_input(
        "small.obj",
        b"v 0 0 0\nv 1 0 0\nf 1 2\n",
        ":3:2: a face needs at least 3 vertices",
    );
    assert_bad_input(
        "number.obj",
        b"v 0 0 0\nv 1 0 zero\n",
        ":2:7: expected a number, found 'zero'",
    );
    let header = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    assert_bad_input("short.ply", header, ":9:1: ");
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    bin.extend_from_slice(&[0u8; 12 + 5]);
    assert_bad_input("truncated.ply", &bin, ": byte ");
    assert_bad_input("notply.ply", b"solid cube\nfacet normal 0 0 1\n", ":1:1: ");
}

#[test]
fn bad_paths_get_clear_errors() {
    let d = tempfile::tempdir().unwrap();
    let m = shipped_mesh();
    let missing = d.path().join("missing.obj");
    let o = run(&["mesh", "info", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!("error: {}: no such file or folder\n", missing.display())
    );
    let o = run(&["mesh", "info", d.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is a folder"), "{}", stderr(&o));
    let nofolder = d.path().join("no/such/folder/out.ply");
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        nofolder.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        d.path().to_str().unwrap(),
        "--to",
        "obj",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("it is a folder"), "{}", stderr(&o));
    // A folder the process may not write to. As root, permission bits are not enforced, so
    // use a kernel file system that refuses new files to everyone.
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        "/sys/luxel-test.obj",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot write: permission denied"),
        "{}",
        stderr(&o)
    );
    #[cfg(unix)]
    if !is_root() {
        use std::os::unix::fs::PermissionsExt;
        let ro = d.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let o = run(&[
            "mesh",
            "convert",
            m.to_str().unwrap(),
            ro.join("x.obj").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("permission denied"), "{}", stderr(&o));
    }
}

#[cfg(unix)]
fn is_root() -> bool {
    // The effective uid is in /proc/self/status as "Uid: real effective ...".
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(2) == Some("0"))
        })
        .unwrap_or(false)
}

#[test]
fn closed_pipe_exits_quietly() {
    let Some(dir) = luxel_testkit::shared_data("meshes/stanford-bunny.obj") else {
        return;
    };
    let mut child = luxel()
        .args(["mesh", "convert", dir.to_str().unwrap(), "-", "--to", "obj"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one byte, then close our end while the tool is still writing.
    let mut out = child.stdout.take().unwrap();
    let mut b = [0u8; 1];
    std::io::Read::read_exact(&mut out, &mut b).unwrap();
    drop(out);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
}
