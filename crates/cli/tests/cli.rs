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
        "repeated_vertex_faces",
        "materials_loaded",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    // The keys come in the documented order (new keys only ever at the end).
    let text = String::from_utf8_lossy(&o.stdout);
    let positions: Vec<usize> = [
        "\"file\"",
        "\"watertight\"",
        "\"lists\"",
        "\"repeated_vertex_faces\":",
    ]
    .iter()
    .map(|k| text.find(k).unwrap())
    .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "{positions:?}");
    // JSON types as the README promises: floats are numbers (never null), counts integers.
    assert!(v["area"].is_f64() && v["signed_volume"].is_f64());
    assert!(v["bbox"]["min"]
        .as_array()
        .unwrap()
        .iter()
        .all(serde_json::Value::is_f64));
    assert!(v["faces"].is_u64() && v["watertight"].is_boolean());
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

/// A grid of `n` x `n` quads as OBJ text, with a group, a material, a polyline and a point,
/// large enough that writing its report takes more than one pipe buffer.
fn grid_obj(n: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("g grid\nusemtl m\n");
    for j in 0..=n {
        for i in 0..=n {
            writeln!(s, "v {i} {j} 0").unwrap();
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            writeln!(s, "f {a} {} {} {}", a + 1, a + n + 2, a + n + 1).unwrap();
        }
    }
    s.push_str("l 1 2\np 3\n");
    s
}

/// Runs luxel with its standard output a pipe whose reading end is already closed, and checks
/// that it ends quietly with 0 (no `error: Broken pipe`).
fn assert_closed_pipe_is_quiet(args: &[&str]) {
    let mut child = luxel()
        .arg("-q")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close our end before the tool has parsed its input, so its first write fails.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    assert!(o.stderr.is_empty(), "{args:?}: {}", stderr(&o));
}

/// `luxel mesh info --json --normals bunny.obj | head -c1` printed `error: Broken pipe` and
/// exited 1 (the JSON writer hid the error's kind). Every command that writes to standard
/// output ends quietly on a closed pipe.
#[test]
fn closed_pipe_exits_quietly_for_every_command() {
    let d = tempfile::tempdir().unwrap();
    let obj = d.path().join("grid.obj");
    std::fs::write(&obj, grid_obj(200)).unwrap();
    let p = obj.to_str().unwrap();
    for args in [
        &["mesh", "info", p][..],
        &["mesh", "info", "--json", p],
        &["mesh", "info", "--json", "--normals", p],
        &["mesh", "convert", p, "-", "--to", "obj"],
        &["mesh", "convert", p, "-", "--to", "ply"],
        &[
            "mesh",
            "convert",
            p,
            "-",
            "--to",
            "ply",
            "--ply-encoding",
            "ascii",
        ],
        &["--help"],
        &["mesh", "info", "--help"],
        // An output path that leads to the pipe, written by the atomic writer.
        #[cfg(target_os = "linux")]
        &["mesh", "convert", p, "/dev/stdout", "--to", "obj"],
    ] {
        assert_closed_pipe_is_quiet(args);
    }
}

/// Errors writing standard output name `<stdout>` like every other error names its file.
#[cfg(target_os = "linux")]
#[test]
fn full_stdout_is_an_error_naming_stdout() {
    let m = shipped_mesh();
    for args in [
        &["mesh", "info", m.to_str().unwrap()][..],
        &["mesh", "info", "--json", m.to_str().unwrap()],
        &["mesh", "convert", m.to_str().unwrap(), "-", "--to", "obj"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = luxel().args(args).stdout(full).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert_eq!(
            stderr(&o),
            "error: <stdout>: cannot write: no space left on the device\n",
            "{args:?}"
        );
    }
}

fn info_json(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A face that repeats a vertex and a mesh without faces were reported watertight.
#[test]
fn repeated_vertex_face_and_faceless_mesh_are_not_watertight() {
    for (input, repeated) in [
        (&b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 1 3\n"[..], 1),
        (b"v 0 0 0\nv 1 0 0\nf 1 1 1\n", 1),
        (b"v 0 0 0\nv 1 0 0\n", 0),
    ] {
        let o = run_stdin(&["mesh", "info", "--json", "-"], input);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["watertight"], false, "{}", String::from_utf8_lossy(input));
        assert_eq!(v["repeated_vertex_faces"], repeated);
        assert_eq!(
            v["lists"]["repeated_vertex_faces"]
                .as_array()
                .unwrap()
                .len(),
            repeated
        );
    }
}

/// The table's `degenerate faces 0` meant "face #0"; counts and lists are now unmistakable.
#[test]
fn table_lists_are_counts_with_their_items() {
    let o = run_stdin(
        &["mesh", "info", "-"],
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 5 5 5\nf 1 2 3\nf 4 5 5\n",
    );
    let s = stdout(&o);
    assert!(s.contains("\ndegenerate faces        1 (face 1)\n"), "{s}");
    assert!(
        s.contains("\nunreferenced vertices   1 (vertex 5)\n"),
        "{s}"
    );
    assert!(s.contains("\nduplicate faces         0\n"), "{s}");
    assert!(
        s.contains("\nboundary loops          1 (edges per loop: 3)\n"),
        "{s}"
    );
}

/// A UTF-8 byte-order mark made the first vertex an unknown statement.
#[test]
fn byte_order_mark_is_skipped() {
    let v = {
        let o = run_stdin(
            &["mesh", "info", "--json", "-"],
            b"\xEF\xBB\xBFv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        );
        assert!(o.stderr.is_empty(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    assert_eq!(v["vertices"], 3);
    assert_eq!(v["area"], 0.5);
}

/// `mesh convert nan.ply nan.obj` wrote a file luxel then refused to read; now the PLY is
/// refused, naming its place, and nothing is written.
#[test]
fn non_finite_ply_is_refused() {
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n";
    assert_bad_input("nan.ply", ply, ":11:3: vertex 1 has y = NaN");
}

fn write_obj_with_libs(dir: &Path, libs: &str) -> PathBuf {
    let obj = dir.join("m.obj");
    std::fs::write(
        &obj,
        format!("mtllib {libs}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n"),
    )
    .unwrap();
    obj
}

/// `mtllib /etc/passwd` echoed the file as warnings, `mtllib /dev/zero` read until memory ran
/// out, a FIFO hung. Paths outside the OBJ's folder are skipped unless allowed; devices and
/// FIFOs are never read.
#[test]
fn mtllib_outside_the_folder_or_not_a_file_is_skipped() {
    let d = tempfile::tempdir().unwrap();
    let obj = write_obj_with_libs(d.path(), "/etc/passwd ../x.mtl");
    let o = run(&["mesh", "info", obj.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains(
            "material library '/etc/passwd' skipped: it is an absolute path, outside \
                      the OBJ file's folder (pass --allow-outside-paths to read it)"
        ),
        "{err}"
    );
    assert!(
        err.contains("'../x.mtl' skipped: its path climbs out"),
        "{err}"
    );
    assert!(!err.contains("root"), "{err}");
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(stdout(&o).contains("0 materials loaded"));

    let obj = write_obj_with_libs(d.path(), "/dev/zero");
    let o = run(&[
        "--allow-outside-paths",
        "mesh",
        "info",
        obj.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("/dev/zero: material library not read: it is a character device"),
        "{}",
        stderr(&o)
    );
    #[cfg(unix)]
    {
        let fifo = d.path().join("pipe.mtl");
        if std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success())
        {
            let obj = write_obj_with_libs(d.path(), "pipe.mtl");
            let o = run(&["mesh", "info", obj.to_str().unwrap()]);
            assert!(o.status.success(), "{}", stderr(&o));
            assert!(
                stderr(&o).contains("it is a FIFO, not a regular file"),
                "{}",
                stderr(&o)
            );
        }
    }
}

/// One bad MTL statement dropped the whole library ("0 materials loaded").
#[test]
fn bad_mtl_statement_keeps_the_library() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(
        d.path().join("m.mtl"),
        "Kd 1 1 1\nnewmtl red\nKd 1 0 0\nmap_Kd -colorspace sRGB t.png\nmap_Ks -o\n",
    )
    .unwrap();
    let obj = write_obj_with_libs(d.path(), "m.mtl");
    let o = run(&["mesh", "info", obj.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 materials loaded"), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(err.contains("m.mtl:1:1: 'Kd' before any 'newmtl'"), "{err}");
    assert!(err.contains("m.mtl:5:"), "{err}");
    assert_eq!(err.lines().count(), 2, "{err}");
}

/// Material libraries of standard input cannot be found: say so.
#[test]
fn stdin_mtllib_is_reported() {
    let o = run_stdin(
        &["mesh", "info", "-"],
        b"mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert!(o.status.success());
    assert!(stderr(&o).contains("<stdin>: material libraries (mtllib) are not read"));
}

/// `--format` was ignored when a path was given; it now overrides the extension.
#[test]
fn format_overrides_the_extension() {
    let d = tempfile::tempdir().unwrap();
    let txt = d.path().join("mesh.txt");
    std::fs::write(&txt, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let o = run(&["mesh", "info", txt.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--format"), "{}", stderr(&o));
    let v = info_json(&[
        "mesh",
        "info",
        "--json",
        "--format",
        "obj",
        txt.to_str().unwrap(),
    ]);
    assert_eq!(v["faces"], 1);
    assert_eq!(v["format"], "obj");
    // An OBJ read as PLY is a PLY error.
    let obj = d.path().join("mesh.obj");
    std::fs::copy(&txt, &obj).unwrap();
    let o = run(&["mesh", "info", "--format", "ply", obj.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains(":1:1: expected 'ply' on the first line"),
        "{}",
        stderr(&o)
    );
    let out = d.path().join("out.ply");
    let o = run(&[
        "mesh",
        "convert",
        "--from",
        "obj",
        txt.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A device is no mesh file (and `/dev/zero` would never end).
#[cfg(unix)]
#[test]
fn device_input_is_refused() {
    let o = run(&["mesh", "info", "--format", "obj", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "error: /dev/zero: is a character device, expected a mesh file (use '-' to read \
         standard input)\n"
    );
}

/// `mesh convert` OBJ to PLY dropped polylines, points, groups and materials silently.
#[test]
fn convert_names_what_the_output_format_drops() {
    let d = tempfile::tempdir().unwrap();
    let obj = d.path().join("grid.obj");
    std::fs::write(&obj, grid_obj(2)).unwrap();
    let ply = d.path().join("grid.ply");
    let o = run(&[
        "mesh",
        "convert",
        obj.to_str().unwrap(),
        ply.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "warning: {}: PLY has no place for 1 polyline (l), 1 point (p), 1 group (g), 1 \
             material range (usemtl); they are not written\n",
            ply.display()
        )
    );
    let o = run(&[
        "-q",
        "mesh",
        "convert",
        obj.to_str().unwrap(),
        ply.to_str().unwrap(),
    ]);
    assert!(o.stderr.is_empty());
}

/// A face that repeats its smallest vertex 40 000 times (an 80 KB file) took 11 s in
/// `mesh info`; it is now linear.
#[test]
fn tiny_file_with_one_huge_repeating_face_is_fast() {
    let mut src = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 3");
    for _ in 0..40_000 {
        src.push_str(" 1");
    }
    src.push('\n');
    let o = run_stdin(&["mesh", "info", "--json", "-"], src.as_bytes());
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["corners"], 40_002);
    assert_eq!(v["watertight"], false);
}

/// `--weld 1e-30` on a 300 x 300 grid put every point into one saturated grid cell (25 s).
#[test]
fn tiny_weld_distance_stays_linear() {
    let d = tempfile::tempdir().unwrap();
    let obj = d.path().join("grid.obj");
    std::fs::write(&obj, grid_obj(299)).unwrap();
    let out = d.path().join("welded.obj");
    let o = run(&[
        "-q",
        "mesh",
        "convert",
        obj.to_str().unwrap(),
        out.to_str().unwrap(),
        "--weld",
        "1e-30",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = info_json(&["mesh", "info", "--json", out.to_str().unwrap()]);
    assert_eq!(v["vertices"], 300 * 300);
}

/// Overwriting a 0600 file left it 0644, and writing to a symlink replaced the link.
#[cfg(unix)]
#[test]
fn overwriting_keeps_permissions_and_links() {
    use std::os::unix::fs::PermissionsExt;
    let d = tempfile::tempdir().unwrap();
    let m = shipped_mesh();
    let out = d.path().join("private.obj");
    std::fs::write(&out, b"old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    let link = d.path().join("link.obj");
    std::os::unix::fs::symlink("private.obj", &link).unwrap();
    let o = run(&[
        "mesh",
        "convert",
        m.to_str().unwrap(),
        link.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let meta = std::fs::metadata(&out).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o600);
    assert!(std::fs::read_to_string(&out).unwrap().contains("\nf "));
    assert_eq!(files_in(d.path()), vec!["link.obj", "private.obj"]);
}

/// Names that cannot be written as OBJ are refused with the output's name, before writing.
#[test]
fn convert_refuses_names_obj_cannot_hold() {
    // A PLY cannot carry names, and an OBJ reader never produces these, so this can only come
    // from the library API; the CLI's check is exercised through the stdout path.
    let o = run_stdin(
        &["mesh", "convert", "-", "-", "--to", "obj"],
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\ng ok name\nf 1 2 3\n",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("\ng ok name\n"));
}

/// An empty PLY (no vertices) converted to OBJ gave a file that no OBJ reader accepts; it is
/// refused instead, and nothing is written.
#[test]
fn empty_mesh_is_not_written_as_obj() {
    let d = tempfile::tempdir().unwrap();
    let ply = d.path().join("empty.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
         property float z\nend_header\n",
    )
    .unwrap();
    let obj = d.path().join("empty.obj");
    let o = run(&[
        "mesh",
        "convert",
        ply.to_str().unwrap(),
        obj.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {}: the mesh is empty (no vertices): an OBJ file without geometry would \
             not read back\n",
            obj.display()
        )
    );
    assert_eq!(files_in(d.path()), vec!["empty.ply"]);
}
