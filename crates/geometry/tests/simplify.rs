//! Quadric error simplification: exact cases (a flat grid to a few triangles at no error),
//! error falling with the face budget, what is never made (non-manifold, folded, degenerate
//! faces), boundaries, seams, bad and hostile input, determinism.

use luxel_geometry::simplify::{simplify, SimplifyError, SimplifyOptions, SimplifyTarget, Stop};
use luxel_geometry::subdivision::{subdivide, Scheme, SubdivisionOptions};
use luxel_geometry::{analyze, Attribute, PolyMesh};
use luxel_math::{Point2, Point3};
use proptest::prelude::*;

fn grid(n: u32) -> PolyMesh {
    let mut pts = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            pts.push(Point3::new(i as f32, j as f32, 0.0));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh::from_polygons(pts, &faces).unwrap()
}

/// A unit sphere: an octahedron subdivided (Loop) and projected onto the sphere.
fn sphere(levels: u32) -> PolyMesh {
    let oct = PolyMesh::from_polygons(
        vec![
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(-1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
            Point3::new(0.0, 0.0, -1.0),
        ],
        &[
            [0u32, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ],
    )
    .unwrap();
    let mut m = subdivide(&oct, Scheme::Loop, levels, &SubdivisionOptions::default())
        .unwrap()
        .mesh;
    m.map_positions(|p| {
        let l = (p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
        Point3::new(p.x / l, p.y / l, p.z / l)
    })
    .unwrap();
    m
}

fn run(m: &PolyMesh, target: SimplifyTarget) -> luxel_geometry::simplify::Simplification {
    simplify(m, &SimplifyOptions::new(target)).unwrap()
}

fn normal(m: &PolyMesh, f: usize) -> [f64; 3] {
    let p: Vec<[f64; 3]> = m
        .face_points(f)
        .map(|q| [q.x, q.y, q.z].map(f64::from))
        .collect();
    let (u, v) = (
        [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]],
        [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]],
    );
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// What simplification must never make, and what it must keep.
#[track_caller]
fn assert_sound(before: &PolyMesh, after: &PolyMesh) {
    let (a, b) = (analyze(before), analyze(after));
    assert!(b.non_manifold_edges.is_empty(), "non-manifold edges");
    assert!(b.duplicate_faces.is_empty() && b.repeated_vertex_faces.is_empty());
    assert!(
        b.degenerate_faces.is_empty(),
        "degenerate faces: {:?}",
        b.degenerate_faces
    );
    assert_eq!(
        b.boundary_loops.len(),
        a.boundary_loops.len(),
        "boundary loops"
    );
    assert_eq!(
        b.euler_characteristic, a.euler_characteristic,
        "Euler characteristic"
    );
    assert_eq!(b.is_oriented, a.is_oriented);
}

#[test]
fn a_flat_grid_simplifies_to_a_few_triangles_at_zero_error() {
    let g = grid(16);
    let r = run(&g, SimplifyTarget::Faces(2));
    assert_sound(&g, &r.mesh);
    assert!(r.mesh.num_faces() <= 4, "{} faces", r.mesh.num_faces());
    assert!(r.error_max < 1e-9, "{}", r.error_max);
    // Still the square: flat, the same area, the corners kept.
    let a = analyze(&r.mesh);
    assert!((a.area - 256.0).abs() < 1e-6, "{}", a.area);
    for q in r.mesh.positions() {
        assert!(q.z == 0.0 && (0.0..=16.0).contains(&q.x) && (0.0..=16.0).contains(&q.y));
    }
    for c in [[0.0, 0.0], [16.0, 0.0], [0.0, 16.0], [16.0, 16.0]] {
        assert!(
            r.mesh
                .positions()
                .iter()
                .any(|q| q.x == c[0] && q.y == c[1]),
            "{c:?}"
        );
    }
    // Every face up, none folded.
    for f in 0..r.mesh.num_faces() {
        assert!(normal(&r.mesh, f)[2] > 0.0);
    }
    // Collapsing everything at no error gives the same: the flat grid costs nothing.
    let r = run(&g, SimplifyTarget::MaxError(1e-9));
    assert!(r.mesh.num_faces() <= 4 && r.stopped != Stop::Target);
}

#[test]
fn the_error_on_a_sphere_shrinks_as_the_face_budget_grows() {
    let s = sphere(4); // 2048 faces
    let mut last = f64::INFINITY;
    for faces in [64, 256, 1024] {
        let r = run(&s, SimplifyTarget::Faces(faces));
        assert_sound(&s, &r.mesh);
        assert_eq!(r.stopped, Stop::Target);
        assert!(r.faces_after <= faces && r.faces_after + 2 >= faces);
        assert!(r.error_max < last, "{faces}: {} >= {last}", r.error_max);
        last = r.error_max;
        // Every vertex stays near the sphere: within the reported error and the chord
        // sag of the coarse faces.
        for q in r.mesh.positions() {
            let rr = f64::from((q.x * q.x + q.y * q.y + q.z * q.z).sqrt());
            assert!((rr - 1.0).abs() < 0.2, "{rr}");
        }
        // Facing out.
        for f in 0..r.mesh.num_faces() {
            let c: Vec<Point3> = r.mesh.face_points(f).collect();
            let m = [0, 1, 2].map(|i| f64::from(c[0][i] + c[1][i] + c[2][i]));
            let n = normal(&r.mesh, f);
            assert!(
                n[0] * m[0] + n[1] * m[1] + n[2] * m[2] > 0.0,
                "face {f} flipped"
            );
        }
    }
    // The relative error is the absolute one over the largest extent (2).
    let r = run(&s, SimplifyTarget::Ratio(0.25));
    assert!((r.error_max_relative - r.error_max / 2.0).abs() < 1e-6);
}

#[test]
fn a_tetrahedron_cannot_collapse_further() {
    let t = PolyMesh::from_polygons(
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ],
        &[[0u32, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let r = run(&t, SimplifyTarget::Faces(0));
    assert_eq!(r.mesh.num_faces(), 4);
    assert_eq!(r.stopped, Stop::NoValidCollapse);
    assert_sound(&t, &r.mesh);
}

#[test]
fn boundaries_are_kept_or_locked() {
    // A bumpy open patch: its boundary loop survives; locked, its boundary vertices stay.
    let mut g = grid(12);
    g.map_positions(|p| Point3::new(p.x, p.y, (p.x * 0.7).sin() * (p.y * 0.5).cos()))
        .unwrap();
    let r = run(&g, SimplifyTarget::Ratio(0.2));
    assert_sound(&g, &r.mesh);
    let o = SimplifyOptions {
        lock_boundary: true,
        ..SimplifyOptions::new(SimplifyTarget::Ratio(0.2))
    };
    let r = simplify(&g, &o).unwrap();
    assert_sound(&g, &r.mesh);
    let on_boundary = |q: &Point3| q.x == 0.0 || q.y == 0.0 || q.x == 12.0 || q.y == 12.0;
    let before: Vec<Point3> = g.positions().iter().copied().filter(on_boundary).collect();
    let after: Vec<Point3> = r
        .mesh
        .positions()
        .iter()
        .copied()
        .filter(on_boundary)
        .collect();
    assert_eq!(before.len(), after.len());
    for q in &before {
        assert!(after.contains(q));
    }
}

#[test]
fn uv_seams_are_kept_and_uvs_follow() {
    // A grid whose left and right halves have separate uvs: the middle column is a seam.
    let g = grid(8);
    let mut parts = g.clone().into_parts();
    let mut values = Vec::new();
    let mut indices = Vec::new();
    for f in 0..g.num_faces() {
        let pts: Vec<Point3> = g.face_points(f).collect();
        let right = pts.iter().map(|p| p.x).sum::<f32>() / 3.0 > 4.0;
        for p in pts {
            indices.push(values.len() as u32);
            values.push(Point2::new(
                p.x / 8.0 + if right { 1.0 } else { 0.0 },
                p.y / 8.0,
            ));
        }
    }
    // Share values between corners at one vertex and side (so only the seam splits).
    let mut key = std::collections::HashMap::new();
    let mut vals = Vec::new();
    let idx: Vec<u32> = indices
        .iter()
        .map(|&i| {
            let v: Point2 = values[i as usize];
            let k = ((v.x * 64.0) as i32, (v.y * 64.0) as i32);
            *key.entry(k).or_insert_with(|| {
                vals.push(v);
                (vals.len() - 1) as u32
            })
        })
        .collect();
    parts.uvs = Attribute::PerCorner {
        values: vals,
        indices: idx,
    };
    let seamed = PolyMesh::from_parts(parts).unwrap();
    let r = run(&seamed, SimplifyTarget::Faces(8));
    assert_sound(&seamed, &r.mesh);
    assert!(r.locked_vertices >= 9);
    // The seam (straight, so collapsing along it costs nothing) keeps its two ends, and
    // every face stays on one side of it.
    for end in [Point3::new(4.0, 0.0, 0.0), Point3::new(4.0, 8.0, 0.0)] {
        assert!(r.mesh.positions().contains(&end), "{end:?}");
    }
    for f in 0..r.mesh.num_faces() {
        let xs: Vec<f32> = r.mesh.face_points(f).map(|p| p.x).collect();
        assert!(
            xs.iter().all(|&x| x <= 4.0) || xs.iter().all(|&x| x >= 4.0),
            "{xs:?}"
        );
    }
    // Every corner has a uv, and each uv is its position's (the mapping is linear and the
    // grid flat, so interpolation is exact), left or right of the seam.
    let Attribute::PerCorner { values, indices } = r.mesh.uvs() else {
        panic!("uvs lost")
    };
    for (c, &i) in indices.iter().enumerate() {
        let p = r.mesh.positions()[r.mesh.corner_positions()[c] as usize];
        let t = values[i as usize];
        let u = t.x - p.x / 8.0;
        // The right half's values are offset by 1 (at x = 4 either, by the face's side).
        let f = c / 3;
        let right = r.mesh.face_points(f).map(|q| q.x).sum::<f32>() / 3.0 > 4.0;
        assert!(
            (u - if right { 1.0 } else { 0.0 }).abs() < 1e-5,
            "{t:?} at {p:?}"
        );
        assert!(
            (u.abs() < 1e-5 || (u - 1.0).abs() < 1e-5) && (t.y - p.y / 8.0).abs() < 1e-5,
            "{t:?} at {p:?}"
        );
    }
}

#[test]
fn bad_input_and_targets_are_refused() {
    let g = grid(2);
    let e = simplify(&g, &SimplifyOptions::new(SimplifyTarget::Faces(100))).unwrap_err();
    assert!(e.to_string().contains("more than the mesh's 8"), "{e}");
    for r in [0.0, -1.0, 1.5, f64::NAN] {
        assert!(matches!(
            simplify(&g, &SimplifyOptions::new(SimplifyTarget::Ratio(r))),
            Err(SimplifyError::InvalidTarget(_))
        ));
    }
    assert!(simplify(&g, &SimplifyOptions::new(SimplifyTarget::MaxError(-1.0))).is_err());
    for w in [-1.0, f64::NAN, f64::INFINITY] {
        let o = SimplifyOptions {
            boundary_weight: w,
            ..SimplifyOptions::new(SimplifyTarget::Ratio(0.5))
        };
        assert!(
            matches!(simplify(&g, &o), Err(SimplifyError::InvalidTarget(_))),
            "{w}"
        );
    }
    let quads = PolyMesh::from_polygons(
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ],
        &[[0u32, 1, 2, 3]],
    )
    .unwrap();
    let e = simplify(&quads, &SimplifyOptions::new(SimplifyTarget::Ratio(0.5))).unwrap_err();
    assert!(e.to_string().contains("triangulate first"), "{e}");
    let fan = PolyMesh::from_polygons(
        vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ],
        &[[0u32, 1, 2], [1, 0, 3], [0, 1, 4]],
    )
    .unwrap();
    let e = simplify(&fan, &SimplifyOptions::new(SimplifyTarget::Ratio(0.5))).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("edge (0, 1) is shared by 3 faces"),
        "{e}"
    );
}

#[test]
fn hostile_meshes_terminate() {
    // Every vertex on one point: all faces without area. It terminates (and keeps the
    // faces it cannot collapse without losing the topology).
    let g = grid(10);
    let mut same = g.clone();
    same.map_positions(|_| Point3::new(1.0, 1.0, 1.0)).unwrap();
    let r = run(&same, SimplifyTarget::Ratio(0.1));
    assert!(r.mesh.num_faces() <= g.num_faces());
    // A fan of 20,000 slivers around one vertex: bounded work per collapse.
    let n = 20_000u32;
    let mut pts = vec![Point3::new(0.0, 0.0, 0.0)];
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        pts.push(Point3::new(a.cos(), a.sin(), 0.0));
    }
    let faces: Vec<[u32; 3]> = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    let fan = PolyMesh::from_polygons(pts, &faces).unwrap();
    let t = std::time::Instant::now();
    let r = run(&fan, SimplifyTarget::Ratio(0.01));
    assert_sound(&fan, &r.mesh);
    assert!(t.elapsed().as_secs() < 20, "{:?}", t.elapsed());
}

#[test]
fn non_manifold_vertices_stay_and_the_bits_do_not_depend_on_threads() {
    // Two spheres touching at one vertex.
    let s = sphere(3);
    let mut parts = s.clone().into_parts();
    let n = s.num_vertices() as u32;
    let top = s.positions().iter().position(|q| q.z > 0.999).unwrap() as u32;
    for q in s.positions() {
        parts.positions.push(Point3::new(q.x, q.y, q.z + 2.0));
    }
    // Weld the second sphere's bottom vertex onto the first's top.
    let bottom = s.positions().iter().position(|q| q.z < -0.999).unwrap() as u32;
    parts.positions[(n + bottom) as usize] = s.positions()[top as usize];
    for f in s.faces() {
        let g: Vec<u32> = f
            .iter()
            .map(|&v| if v == bottom { top } else { v + n })
            .collect();
        parts.push_face(&g);
    }
    parts.positions[(n + bottom) as usize] = Point3::new(9.0, 9.0, 9.0);
    let m = PolyMesh::from_parts(parts).unwrap();
    assert_eq!(analyze(&m).non_manifold_vertices, vec![top]);
    let r = run(&m, SimplifyTarget::Ratio(0.1));
    assert!(r.locked_vertices >= 1);
    assert!(r.mesh.positions().contains(&s.positions()[top as usize]));
    assert_eq!(r.dropped_isolated_vertices, 1);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&m, SimplifyTarget::Ratio(0.1)).mesh)
    };
    assert_eq!(on(1), on(3));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_meshes_never_panic(
        pts in prop::collection::vec((-2i8..3, -2i8..3, -2i8..3), 4..12),
        faces in prop::collection::vec((0u32..12, 0u32..12, 0u32..12), 1..24),
        ratio in 0.01f64..1.0,
    ) {
        let n = pts.len() as u32;
        let positions = pts.iter().map(|&(x, y, z)| Point3::new(f32::from(x), f32::from(y), f32::from(z))).collect();
        let faces: Vec<[u32; 3]> = faces.iter().map(|&(a, b, c)| [a % n, b % n, c % n]).collect();
        let m = PolyMesh::from_polygons(positions, &faces).unwrap();
        if let Ok(r) = simplify(&m, &SimplifyOptions::new(SimplifyTarget::Ratio(ratio))) {
            let (a, b) = (analyze(&m), analyze(&r.mesh));
            prop_assert!(b.non_manifold_edges.is_empty());
            prop_assert!(r.faces_after <= r.faces_before);
            // The link condition keeps the topology.
            prop_assert_eq!(a.euler_characteristic, b.euler_characteristic);
        }
    }
}
