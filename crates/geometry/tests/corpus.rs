//! The geometry algorithms over every mesh of the shared corpus (`../shared/data/meshes`),
//! checked against the counts that `../shared/data/meshes/SOURCES.md` lists for each file, and
//! analytic meshes with known answers.
//!
//! Skips (with a message from `luxel_testkit::shared_data`) when the data folder is absent.

use std::path::Path;

use luxel_geometry::halfedge::{HalfEdgeError, HalfEdgeMesh};
use luxel_geometry::normals::{vertex_normals, NormalWeighting};
use luxel_geometry::topology::{self, analyze, MeshReport};
use luxel_geometry::triangulate::triangulate;
use luxel_geometry::weld::weld;
use luxel_geometry::{measure, PolyMesh, PolyMeshParts};
use luxel_math::Point3;
use luxel_testkit::{check_half_edge_mesh, reference};

/// Expected counts of one corpus file, from the "Files" table of
/// `../shared/data/meshes/SOURCES.md` (position indices only, polygon edges).
struct Expected {
    file: &'static str,
    vertices: usize,
    referenced: usize,
    faces: usize,
    triangles_after_fan: usize,
    boundary_edges: usize,
    non_manifold_edges: usize,
    components: usize,
    euler: i64,
}

/// The table of `../shared/data/meshes/SOURCES.md`, columns "V (file / referenced)", "faces",
/// "tris after fan", "boundary edges", "non-manifold edges", "components" and "χ".
const CORPUS: &[Expected] = &[
    Expected {
        file: "stanford-bunny.obj",
        vertices: 35_947,
        referenced: 34_834,
        faces: 69_451,
        triangles_after_fan: 69_451,
        boundary_edges: 223,
        non_manifold_edges: 0,
        components: 1,
        euler: -3,
    },
    Expected {
        file: "spot.obj",
        vertices: 2_930,
        referenced: 2_930,
        faces: 5_856,
        triangles_after_fan: 5_856,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "spot-quadrangulated.obj",
        vertices: 2_930,
        referenced: 2_930,
        faces: 2_928,
        triangles_after_fan: 5_856,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "spot-control-mesh.obj",
        vertices: 188,
        referenced: 188,
        faces: 180,
        triangles_after_fan: 372,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "teapot.obj",
        vertices: 3_644,
        referenced: 3_644,
        faces: 6_320,
        triangles_after_fan: 6_320,
        boundary_edges: 1_036,
        non_manifold_edges: 0,
        components: 4,
        euler: -34,
    },
    Expected {
        file: "ogre.obj",
        vertices: 62_194,
        referenced: 62_194,
        faces: 124_008,
        triangles_after_fan: 124_008,
        boundary_edges: 236,
        non_manifold_edges: 0,
        components: 44,
        euler: 72,
    },
    Expected {
        file: "fandisk.obj",
        vertices: 6_475,
        referenced: 6_475,
        faces: 12_946,
        triangles_after_fan: 12_946,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "woody.obj",
        vertices: 694,
        referenced: 694,
        faces: 1_267,
        triangles_after_fan: 1_267,
        boundary_edges: 119,
        non_manifold_edges: 0,
        components: 1,
        euler: 1,
    },
    Expected {
        file: "cube.obj",
        vertices: 8,
        referenced: 8,
        faces: 6,
        triangles_after_fan: 12,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "cube-tri.obj",
        vertices: 8,
        referenced: 8,
        faces: 12,
        triangles_after_fan: 12,
        boundary_edges: 0,
        non_manifold_edges: 0,
        components: 1,
        euler: 2,
    },
    Expected {
        file: "cornell_box.obj",
        vertices: 76,
        referenced: 72,
        faces: 18,
        triangles_after_fan: 36,
        boundary_edges: 72,
        non_manifold_edges: 0,
        components: 18,
        euler: 18,
    },
];

/// The closed manifold meshes of the corpus.
const CLOSED: &[&str] = &[
    "spot.obj",
    "spot-quadrangulated.obj",
    "spot-control-mesh.obj",
    "fandisk.obj",
    "cube.obj",
    "cube-tri.obj",
];

/// A minimal OBJ reader for these tests (the real one lives in luxel-io, which depends on this
/// crate): `v x y z` and `f` lines whose corners are `a`, `a/b`, `a//c` or `a/b/c`, with
/// 1-based or negative (relative) position indices. Everything else is ignored.
fn load_obj(path: &Path) -> PolyMesh {
    let text = std::fs::read_to_string(path).unwrap();
    let mut mesh = PolyMeshParts::default();
    let mut face = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f32> = words.take(3).map(|w| w.parse().unwrap()).collect();
                assert_eq!(c.len(), 3, "{}:{}: short vertex", path.display(), n + 1);
                mesh.positions.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                face.clear();
                for w in words {
                    let i: i64 = w.split('/').next().unwrap().parse().unwrap();
                    let count = i64::try_from(mesh.positions.len()).unwrap();
                    let index = if i < 0 { count + i } else { i - 1 };
                    face.push(u32::try_from(index).unwrap());
                }
                mesh.push_face(&face);
            }
            _ => {}
        }
    }
    PolyMesh::from_parts(mesh).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn corpus_mesh(file: &str) -> Option<PolyMesh> {
    let path = luxel_testkit::shared_data(&format!("meshes/{file}"))?;
    Some(load_obj(&path))
}

/// The counts of `analyze` against the brute-force reference of `luxel-testkit`, which shares
/// no code with the library (ordered maps and breadth-first searches, no edge table).
fn assert_matches_reference(file: &str, m: &PolyMesh, r: &MeshReport) {
    if let Err(e) = reference::check_report(m, r) {
        panic!("{file}: {e}");
    }
}

fn sorted_lengths(loops: &[Vec<u32>]) -> Vec<usize> {
    let mut l: Vec<usize> = loops.iter().map(Vec::len).collect();
    l.sort_unstable();
    l
}

#[test]
fn corpus_counts_match_sources_md() {
    let Some(dir) = luxel_testkit::shared_data("meshes") else {
        return;
    };
    // Every OBJ file in the folder must have a row in the table.
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".obj"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for file in &files {
        let e = CORPUS
            .iter()
            .find(|e| e.file == file)
            .unwrap_or_else(|| panic!("{file} has no row in SOURCES.md's table here"));
        let m = load_obj(&dir.join(file));
        let r = analyze(&m);
        assert_matches_reference(file, &m, &r);
        let got = (
            r.num_vertices,
            r.num_referenced_vertices,
            r.num_faces,
            r.boundary_edges.len(),
            r.non_manifold_edges.len(),
            r.num_components,
            r.euler_characteristic,
        );
        let want = (
            e.vertices,
            e.referenced,
            e.faces,
            e.boundary_edges,
            e.non_manifold_edges,
            e.components,
            e.euler,
        );
        assert_eq!(
            got, want,
            "{file}: (V, referenced, F, boundary, non-manifold, C, χ)"
        );
        assert_eq!(
            r.num_vertices - r.num_referenced_vertices,
            r.unreferenced_vertices.len()
        );
        // SOURCES.md says "no degenerate faces", which holds for repeated indices; but some
        // ogre triangles have three collinear corners. Found here by brute force: the exact
        // cross product of the f32 corners (differences of f32 values and their products are
        // exact in f64 for these magnitudes) is zero.
        let exactly_flat: Vec<u32> = (0..m.num_faces())
            .filter(|&f| {
                let face = m.face(f);
                let p = |i: usize| m.positions()[face[i] as usize].as_f64();
                (1..face.len() - 1)
                    .all(|i| (p(i) - p(0)).cross(p(i + 1) - p(0)) == luxel_math::Vector3d::ZERO)
            })
            .map(|f| u32::try_from(f).unwrap())
            .collect();
        assert_eq!(r.degenerate_faces, exactly_flat, "{file}");
        assert_eq!(!exactly_flat.is_empty(), file == "ogre.obj", "{file}");
        // The default tolerance finds no face that is not exactly flat.
        assert_eq!(
            topology::degenerate_faces_with_tolerance(&m, 0.0),
            r.degenerate_faces,
            "{file}"
        );
        assert_eq!(r.is_closed, e.boundary_edges == 0, "{file}");
        if CLOSED.contains(&file.as_str()) {
            assert!(r.is_watertight, "{file}");
            assert_eq!(r.genus, Some(0), "{file}");
            assert!(r.signed_volume > 0.0, "{file}: {}", r.signed_volume);
        }
        // Boundary loops use every boundary edge exactly once.
        let loop_edges: usize = r.boundary_loops.iter().map(Vec::len).sum();
        assert_eq!(loop_edges, r.boundary_edges.len(), "{file}");
        // The individual queries agree with `analyze`.
        assert_eq!(topology::euler_characteristic(&m), r.euler_characteristic);
        assert_eq!(topology::num_components(&m), r.num_components);
        assert_eq!(topology::is_manifold(&m), r.is_manifold);
        assert_eq!(topology::is_watertight(&m), r.is_watertight);
        assert_eq!(topology::genus(&m), r.genus);

        let t = triangulate(&m).unwrap();
        assert_eq!(t.num_faces(), e.triangles_after_fan, "{file}");
        assert!(t.is_triangle_mesh());
        let rt = analyze(&t);
        assert_eq!(rt.num_referenced_vertices, r.num_referenced_vertices);
        assert_eq!(rt.boundary_edges.len(), r.boundary_edges.len(), "{file}");
        assert_eq!(rt.is_watertight, r.is_watertight, "{file}");
        assert_eq!(rt.euler_characteristic, r.euler_characteristic, "{file}");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-30);
        // A face's vector area is a lower bound of the area of its triangles (equal when it
        // is planar); the control cage's quads are far from planar.
        assert!(rt.area >= r.area * (1.0 - 1e-12), "{file}");
        assert!(
            rel(rt.area, r.area) < 0.05,
            "{file}: {} vs {}",
            rt.area,
            r.area
        );
        if m.is_triangle_mesh() {
            assert_eq!(rt.area, r.area, "{file}");
        }
        if r.is_watertight {
            // Equal for planar faces; the choice of diagonals of a non-planar quad moves the
            // surface a little.
            let tol = if m.is_triangle_mesh() { 1e-12 } else { 0.01 };
            let (a, b) = (rt.signed_volume, r.signed_volume);
            assert!(rel(a, b) < tol, "{file}: {a} vs {b}");
        }
    }
}

#[test]
fn control_cage_quads_triangulate_facing_their_polygon() {
    let Some(m) = corpus_mesh("spot-control-mesh.obj") else {
        return;
    };
    let t = triangulate(&m).unwrap();
    let p = |v: u32| m.positions()[v as usize].as_f64();
    let mut tri = 0;
    let (mut flipped_faces, mut unfannable_faces) = (Vec::new(), Vec::new());
    for f in 0..m.num_faces() {
        let face = m.face(f);
        let n = measure::face_vector_area(&m, f);
        let mut sum = luxel_math::Vector3d::ZERO;
        let mut flipped = false;
        for _ in 0..face.len() - 2 {
            // The triangles use the face's own corners.
            assert!(t.face(tri).iter().all(|v| face.contains(v)));
            let a = measure::face_vector_area(&t, tri);
            flipped |= a.dot(n) <= 0.0;
            sum += a;
            tri += 1;
        }
        // Any triangulation of a polygon has the polygon's vector area.
        assert!(
            (sum - n).length() <= 1e-12 * n.length().max(1e-12),
            "face {f}"
        );
        // Faces that no triangulation covers facing their normal, found by brute force
        // over the geometry alone (every triangulation of a quad or pentagon is a fan from
        // one of its corners), independently of the ear clipper.
        let k = face.len();
        let fan_is_clean = |c: usize| {
            (1..k - 1).all(|i| {
                let (a, b, d) = (face[c], face[(c + i) % k], face[(c + i + 1) % k]);
                (p(b) - p(a)).cross(p(d) - p(a)).dot(n) > 0.0
            })
        };
        if k <= 5 && (0..k).all(|c| !fan_is_clean(c)) {
            unfannable_faces.push(f);
        }
        if flipped {
            flipped_faces.push(f);
        }
    }
    assert_eq!(tri, t.num_faces());
    // The ear clipper flips a triangle exactly where no triangulation avoids it (two thin
    // twisted quads of the cage, face 60 among them, have two reflex corners seen along
    // their normal).
    assert_eq!(flipped_faces, unfannable_faces);
    assert!(unfannable_faces.contains(&60), "{unfannable_faces:?}");
}

#[test]
fn corpus_specific_topology() {
    if let Some(m) = corpus_mesh("stanford-bunny.obj") {
        let r = analyze(&m);
        // SOURCES.md: "5 holes in the base (open mesh)".
        assert_eq!(r.boundary_loops.len(), 5);
        assert_eq!(r.genus, Some(0));
        assert!(r.is_manifold && r.is_oriented && !r.is_closed);
        // SOURCES.md: 35,947 vertices in the file, 34,834 referenced.
        assert_eq!(r.unreferenced_vertices.len(), 35_947 - 34_834);
    }
    if let Some(m) = corpus_mesh("ogre.obj") {
        let r = analyze(&m);
        // SOURCES.md: "Edge-manifold but 3 non-manifold vertices".
        assert_eq!(r.non_manifold_vertices.len(), 3);
        assert!(r.non_manifold_edges.is_empty());
        assert!(!r.is_manifold);
        assert_eq!(r.genus, None);
        let fans = topology::vertex_fan_counts(&m);
        assert!(r
            .non_manifold_vertices
            .iter()
            .all(|&v| fans[v as usize] == 2));
    }
    if let Some(m) = corpus_mesh("woody.obj") {
        // SOURCES.md: "flat open disk (z = 0): small mesh with one boundary loop".
        let r = analyze(&m);
        assert_eq!(r.boundary_loops.len(), 1);
        // One loop through all of SOURCES.md's 119 boundary edges.
        assert_eq!(r.boundary_loops[0].len(), 119);
        assert_eq!(r.genus, Some(0));
        let n = vertex_normals(&m, NormalWeighting::Angle);
        assert!(n
            .iter()
            .all(|n| n.x == 0.0 && n.y == 0.0 && n.z.abs() == 1.0));
    }
    if let Some(m) = corpus_mesh("cornell_box.obj") {
        // 18 separate quads: 18 loops of 4 corners each.
        let r = analyze(&m);
        assert_eq!(sorted_lengths(&r.boundary_loops), vec![4; 18]);
        // SOURCES.md: 76 vertices in the file, 72 referenced.
        assert_eq!(r.unreferenced_vertices.len(), 76 - 72);
    }
}

#[test]
fn half_edge_mesh_builds_on_every_manifold_corpus_mesh() {
    for &file in CLOSED.iter().chain(&["stanford-bunny.obj", "woody.obj"]) {
        let Some(m) = corpus_mesh(file) else { return };
        let h = HalfEdgeMesh::from_poly(&m).unwrap_or_else(|e| panic!("{file}: {e}"));
        check_half_edge_mesh(&h, &m).unwrap_or_else(|e| panic!("{file}: {e}"));
        // Against the brute-force reference, not against `analyze` (which shares the edge
        // table with the half-edge builder).
        let t = reference::topology(&m);
        assert_eq!(h.euler_characteristic(), t.euler_characteristic, "{file}");
        assert_eq!(h.num_edges(), t.num_edges, "{file}");
        assert_eq!(h.to_poly().face_starts(), m.face_starts());
        assert_eq!(h.to_poly().corner_positions(), m.corner_positions());
        let loops = h.boundary_loops();
        assert_eq!(Some(loops.len()), t.boundary_loops, "{file}");
        let mut edges_in_loops: Vec<[u32; 2]> = loops
            .iter()
            .flat_map(|l| (0..l.len()).map(move |i| [l[i], l[(i + 1) % l.len()]]))
            .collect();
        edges_in_loops.sort_by_key(|e| (e[0].min(e[1]), e[0].max(e[1])));
        assert_eq!(edges_in_loops, t.boundary_edges, "{file}");
        assert_eq!(loops, analyze(&m).boundary_loops, "{file}");
        for l in &loops {
            assert!(l.iter().all(|&v| h.is_boundary_vertex(v)));
        }
    }
}

#[test]
fn half_edge_mesh_refuses_ogre_naming_a_non_manifold_vertex() {
    let Some(m) = corpus_mesh("ogre.obj") else {
        return;
    };
    let bad = topology::non_manifold_vertices(&m);
    match HalfEdgeMesh::from_poly(&m) {
        Err(HalfEdgeError::NonManifoldVertex { vertex, fans }) => {
            assert_eq!(vertex, bad[0]);
            assert_eq!(fans, 2);
            let msg = HalfEdgeMesh::from_poly(&m).unwrap_err().to_string();
            assert_eq!(
                msg,
                format!("vertex {vertex} joins 2 separate fans of faces")
            );
        }
        other => panic!("expected a non-manifold vertex error, got {other:?}"),
    }
}

#[test]
fn corpus_vertex_normals_are_unit_and_outward() {
    for &file in CLOSED {
        let Some(m) = corpus_mesh(file) else { return };
        let (lo, hi) = measure::bounding_box(&m).unwrap();
        let centre = lo.as_f64().midpoint(hi.as_f64());
        for w in [NormalWeighting::Area, NormalWeighting::Angle] {
            let normals = vertex_normals(&m, w);
            let mut outward = 0.0;
            for (p, n) in m.positions().iter().zip(&normals) {
                assert!((n.length() - 1.0).abs() < 1e-5, "{file}");
                outward += n.as_f64().to_vector().dot(p.as_f64() - centre);
            }
            assert!(outward > 0.0, "{file}");
        }
    }
}

/// The greedy rule of `luxel_geometry::weld`, by brute force: in index order, each position
/// joins the lowest earlier representative within `eps` (in f64), else becomes one. Returns
/// the representative of each position.
fn brute_force_weld(positions: &[Point3], eps: f32) -> Vec<usize> {
    let eps2 = f64::from(eps) * f64::from(eps);
    let mut rep: Vec<usize> = Vec::with_capacity(positions.len());
    let mut reps: Vec<usize> = Vec::new();
    for (v, p) in positions.iter().enumerate() {
        let r = reps
            .iter()
            .copied()
            .find(|&r| positions[r].as_f64().distance_squared(p.as_f64()) <= eps2);
        match r {
            Some(r) => rep.push(r),
            None => {
                reps.push(v);
                rep.push(v);
            }
        }
    }
    rep
}

#[test]
fn teapot_seams_weld() {
    let Some(m) = corpus_mesh("teapot.obj") else {
        return;
    };
    let before = analyze(&m);
    for eps in [0.0, 1e-4] {
        let welded = weld(&m, eps).unwrap();
        // The vertex count and every face follow the rule, checked against brute force.
        let rep = brute_force_weld(m.positions(), eps);
        let mut new_index = vec![0u32; rep.len()];
        let mut kept = 0u32;
        for v in 0..rep.len() {
            if rep[v] == v {
                new_index[v] = kept;
                kept += 1;
            } else {
                new_index[v] = new_index[rep[v]];
            }
        }
        assert_eq!(welded.num_vertices(), kept as usize, "eps {eps}");
        let expected_faces: Vec<Vec<u32>> = m
            .faces()
            .map(|f| {
                let mut g: Vec<u32> = f.iter().map(|&v| new_index[v as usize]).collect();
                g.dedup();
                while g.len() > 1 && g.first() == g.last() {
                    g.pop();
                }
                g
            })
            .filter(|g| g.len() >= 3)
            .collect();
        let got: Vec<Vec<u32>> = welded.faces().map(<[u32]>::to_vec).collect();
        assert_eq!(got, expected_faces, "eps {eps}");
        // Topology of the welded mesh, against the independent reference.
        let after = analyze(&welded);
        assert_matches_reference("welded teapot", &welded, &after);
        if eps > 0.0 {
            // The patch seams close: fewer boundary edges, components and pinches than the
            // patch soup.
            assert!(after.boundary_edges.len() < before.boundary_edges.len());
            assert!(after.num_components < before.num_components);
        }
        // Welding moves no geometry: the area stays (up to faces that collapsed to slivers).
        assert!((after.area - before.area).abs() < 1e-3 * before.area);
    }
}

// ---------------------------------------------------------------------------------------------
// Analytic meshes.

#[test]
fn cube_area_volume_and_inside_out() {
    let m = luxel_geometry::shapes::unit_cube();
    let r = analyze(&m);
    assert!((r.area - 6.0).abs() < 1e-12);
    assert!((r.signed_volume - 1.0).abs() < 1e-12);
    assert!(r.is_watertight);
    let mut inside_out = m.clone();
    inside_out.reverse_faces();
    let r = analyze(&inside_out);
    assert!((r.signed_volume + 1.0).abs() < 1e-12);
    assert!(r.is_watertight);
}

#[test]
fn tetrahedron_volume() {
    let p = vec![
        Point3::new(1.0, 1.0, 1.0),
        Point3::new(3.0, 1.0, 1.0),
        Point3::new(1.0, 4.0, 1.0),
        Point3::new(1.0, 1.0, 5.0),
    ];
    let m = PolyMesh::from_polygons(p, &[[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap();
    // Volume of the corner tetrahedron with legs 2, 3, 4: 2·3·4/6.
    assert!((measure::signed_volume(&m) - 4.0).abs() < 1e-12);
    assert_eq!(topology::euler_characteristic(&m), 2);
}

fn icosahedron() -> PolyMesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let p = vec![
        Point3::new(-1.0, t, 0.0),
        Point3::new(1.0, t, 0.0),
        Point3::new(-1.0, -t, 0.0),
        Point3::new(1.0, -t, 0.0),
        Point3::new(0.0, -1.0, t),
        Point3::new(0.0, 1.0, t),
        Point3::new(0.0, -1.0, -t),
        Point3::new(0.0, 1.0, -t),
        Point3::new(t, 0.0, -1.0),
        Point3::new(t, 0.0, 1.0),
        Point3::new(-t, 0.0, -1.0),
        Point3::new(-t, 0.0, 1.0),
    ];
    let faces: [[u32; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    PolyMesh::from_polygons(p, &faces).unwrap()
}

#[test]
fn icosahedron_is_a_sphere() {
    let m = icosahedron();
    let r = analyze(&m);
    assert_eq!(
        (r.num_edges, r.euler_characteristic, r.genus),
        (30, 2, Some(0))
    );
    assert!(r.is_watertight);
    // Edge length 2: volume 5(3 + √5)/12 · 2³.
    let expected = 5.0 * (3.0 + 5f64.sqrt()) / 12.0 * 8.0;
    assert!((r.signed_volume - expected).abs() < 1e-5 * expected);
    let h = HalfEdgeMesh::from_poly(&m).unwrap();
    check_half_edge_mesh(&h, &m).unwrap();
    assert!((0..12).all(|v| h.valence(v) == 5));
}

/// A torus of `n × m` quads (radii 2 and 0.5).
fn torus(n: u32, m: u32) -> PolyMesh {
    let mut p = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let u = i as f32 / n as f32 * core::f32::consts::TAU;
            let v = j as f32 / m as f32 * core::f32::consts::TAU;
            let r = 2.0 + 0.5 * v.cos();
            p.push(Point3::new(r * u.cos(), r * u.sin(), 0.5 * v.sin()));
        }
    }
    let idx = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..m {
            faces.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    PolyMesh::from_polygons(p, &faces).unwrap()
}

#[test]
fn torus_has_genus_one() {
    let m = torus(12, 8);
    let r = analyze(&m);
    assert_eq!(r.euler_characteristic, 0);
    assert_eq!(r.genus, Some(1));
    assert!(r.is_watertight);
    assert!(r.signed_volume > 0.0);
    let h = HalfEdgeMesh::from_poly(&m).unwrap();
    check_half_edge_mesh(&h, &m).unwrap();
    assert_eq!(h.euler_characteristic(), 0);
    // Triangulating keeps the topology.
    assert_eq!(analyze(&triangulate(&m).unwrap()).genus, Some(1));
}

#[test]
fn disk_has_one_boundary_loop() {
    // A fan of 10 triangles around a centre vertex.
    let mut p = vec![Point3::ZERO];
    let mut faces = Vec::new();
    for i in 0..10u32 {
        let a = i as f32 / 10.0 * core::f32::consts::TAU;
        p.push(Point3::new(a.cos(), a.sin(), 0.0));
        faces.push([0, 1 + i, 1 + (i + 1) % 10]);
    }
    let m = PolyMesh::from_polygons(p, &faces).unwrap();
    let r = analyze(&m);
    assert_eq!(r.boundary_loops, vec![(1..=10).collect::<Vec<u32>>()]);
    assert_eq!((r.euler_characteristic, r.genus), (1, Some(0)));
    let h = HalfEdgeMesh::from_poly(&m).unwrap();
    check_half_edge_mesh(&h, &m).unwrap();
    assert_eq!(h.boundary_loops(), r.boundary_loops);
    assert_eq!(h.vertex_neighbors(0).count(), 10);
    assert!(!h.is_boundary_vertex(0));
}
