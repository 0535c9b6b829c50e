//! Loop and Catmull-Clark subdivision against hand-computed positions, the counts and
//! invariants they must keep, the limit surface, the crease rules, attributes, bad input,
//! and random meshes.

use luxel_geometry::subdivision::{
    estimate, subdivide, LoopWeights, Scheme, SubdivisionError, SubdivisionOptions,
};
use luxel_geometry::{
    analyze, shapes, Attribute, EdgeSharpness, PolyMesh, PolyMeshParts, VertexSharpness,
};
use luxel_math::{Point2, Point3, Rgb};
use proptest::prelude::*;

fn p(x: f64, y: f64, z: f64) -> Point3 {
    Point3::new(x as f32, y as f32, z as f32)
}

fn mesh(points: &[[f64; 3]], faces: &[&[u32]]) -> PolyMesh {
    PolyMesh::from_polygons(points.iter().map(|q| p(q[0], q[1], q[2])).collect(), faces).unwrap()
}

fn opts() -> SubdivisionOptions {
    SubdivisionOptions::default()
}

fn run(m: &PolyMesh, scheme: Scheme, levels: u32) -> PolyMesh {
    subdivide(m, scheme, levels, &opts()).unwrap().mesh
}

fn pos(m: &PolyMesh, v: usize) -> [f64; 3] {
    let q = m.positions()[v];
    [q.x, q.y, q.z].map(f64::from)
}

/// The index of the output vertex at `q` (within 1e-6).
#[track_caller]
fn find(m: &PolyMesh, q: [f64; 3]) -> usize {
    let hits: Vec<usize> = (0..m.num_vertices())
        .filter(|&v| {
            let a = pos(m, v);
            (0..3).all(|i| (a[i] - q[i]).abs() < 1e-6)
        })
        .collect();
    assert_eq!(hits.len(), 1, "vertices at {q:?}: {hits:?}");
    hits[0]
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

fn tetrahedron() -> PolyMesh {
    mesh(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3]],
    )
}

fn octahedron() -> PolyMesh {
    mesh(
        &[
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        &[
            &[0, 2, 4],
            &[2, 1, 4],
            &[1, 3, 4],
            &[3, 0, 4],
            &[2, 0, 5],
            &[1, 2, 5],
            &[3, 1, 5],
            &[0, 3, 5],
        ],
    )
}

fn icosahedron() -> PolyMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let r = (1.0 + t * t).sqrt();
    let pts: Vec<[f64; 3]> = raw.iter().map(|q| q.map(|x| x / r)).collect();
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
    let f: Vec<&[u32]> = faces.iter().map(|f| &f[..]).collect();
    mesh(&pts, &f)
}

/// A flat n×n grid of squares in z = 0 over [0, n]², as quads or split into triangles.
fn grid(n: u32, triangles: bool) -> PolyMesh {
    let mut pts = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            pts.push([f64::from(i), f64::from(j), 0.0]);
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut faces: Vec<Vec<u32>> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            if triangles {
                faces.push(vec![q[0], q[1], q[2]]);
                faces.push(vec![q[0], q[2], q[3]]);
            } else {
                faces.push(q.to_vec());
            }
        }
    }
    let f: Vec<&[u32]> = faces.iter().map(Vec::as_slice).collect();
    mesh(&pts, &f)
}

/// Warren's β, written from the definition.
fn warren(n: usize) -> f64 {
    if n == 3 {
        3.0 / 16.0
    } else {
        3.0 / (8.0 * n as f64)
    }
}

/// Loop's own β, written from the definition.
fn loop_beta(n: usize) -> f64 {
    let c = 3.0 / 8.0 + (2.0 * std::f64::consts::PI / n as f64).cos() / 4.0;
    (5.0 / 8.0 - c * c) / n as f64
}

/// The unique neighbours of every vertex, from the faces.
fn neighbours(m: &PolyMesh) -> Vec<Vec<u32>> {
    let mut nb = vec![Vec::new(); m.num_vertices()];
    for f in m.faces() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            for (x, y) in [(a, b), (b, a)] {
                if !nb[x as usize].contains(&y) {
                    nb[x as usize].push(y);
                }
            }
        }
    }
    nb
}

/// An edge's vertices and the position of its new point.
type EdgePoint = ([u32; 2], [f64; 3]);

/// Loop's rules written out directly, for a closed triangle mesh: the positions of the old
/// vertices and of the point on each edge.
fn loop_by_hand(m: &PolyMesh, beta: fn(usize) -> f64) -> (Vec<[f64; 3]>, Vec<EdgePoint>) {
    let nb = neighbours(m);
    let old = (0..m.num_vertices())
        .map(|v| {
            let n = nb[v].len();
            let b = beta(n);
            let mut q = pos(m, v).map(|x| (1.0 - n as f64 * b) * x);
            for &u in &nb[v] {
                let r = pos(m, u as usize);
                for i in 0..3 {
                    q[i] += b * r[i];
                }
            }
            q
        })
        .collect();
    let mut edges = Vec::new();
    for (v, list) in nb.iter().enumerate() {
        for &u in list {
            if (u as usize) <= v {
                continue;
            }
            // The two vertices opposite the edge: in the two faces that hold it.
            let opp: Vec<u32> = m
                .faces()
                .filter(|f| f.contains(&(v as u32)) && f.contains(&u))
                .map(|f| *f.iter().find(|&&w| w != v as u32 && w != u).unwrap())
                .collect();
            assert_eq!(opp.len(), 2);
            let (a, b, c, d) = (
                pos(m, v),
                pos(m, u as usize),
                pos(m, opp[0] as usize),
                pos(m, opp[1] as usize),
            );
            let q = [0, 1, 2].map(|i| 0.375 * (a[i] + b[i]) + 0.125 * (c[i] + d[i]));
            edges.push(([v as u32, u], q));
        }
    }
    (old, edges)
}

#[track_caller]
fn assert_matches_hand(m: &PolyMesh, out: &PolyMesh, beta: fn(usize) -> f64) {
    let (old, edges) = loop_by_hand(m, beta);
    assert_eq!(out.num_vertices(), old.len() + edges.len());
    for (v, q) in old.iter().enumerate() {
        assert!(
            close(pos(out, v), *q, 1e-6),
            "vertex {v}: {:?} vs {q:?}",
            pos(out, v)
        );
    }
    for (_, q) in &edges {
        find(out, *q);
    }
}

#[test]
fn loop_on_tetrahedron_and_octahedron_matches_the_rules_by_hand() {
    for m in [tetrahedron(), octahedron(), icosahedron()] {
        let out = run(&m, Scheme::Loop, 1);
        assert_matches_hand(&m, &out, warren);
        let o = SubdivisionOptions {
            weights: LoopWeights::Loop,
            ..opts()
        };
        let out = subdivide(&m, Scheme::Loop, 1, &o).unwrap().mesh;
        assert_matches_hand(&m, &out, loop_beta);
    }
    // Worked by hand on the octahedron: valence 4, neighbours summing to zero, so a vertex
    // goes to (1 − 4β)·p: 5/8 with Warren's β = 3/32, 0.515625 with Loop's.
    let out = run(&octahedron(), Scheme::Loop, 1);
    assert!(close(pos(&out, 0), [0.625, 0.0, 0.0], 1e-7));
    find(&out, [0.375, 0.375, 0.0]);
    let o = SubdivisionOptions {
        weights: LoopWeights::Loop,
        ..opts()
    };
    let out = subdivide(&octahedron(), Scheme::Loop, 1, &o).unwrap().mesh;
    assert!(close(pos(&out, 0), [0.515625, 0.0, 0.0], 1e-7));
    // The tetrahedron: 7/16·p + 3/16·Σ at the origin is (3/16, 3/16, 3/16).
    let out = run(&tetrahedron(), Scheme::Loop, 1);
    assert!(close(pos(&out, 0), [0.1875; 3], 1e-7));
}

#[test]
fn catmull_clark_on_the_cube_matches_the_rules_by_hand() {
    let out = run(&shapes::unit_cube(), Scheme::CatmullClark, 1);
    assert_eq!(out.num_vertices(), 8 + 12 + 6);
    assert_eq!(out.num_faces(), 24);
    assert!(out.faces().all(|f| f.len() == 4));
    // The corner (0,0,0): Q = (1/3)³, R = (1/6)³, S = 0, so (Q + 2R)/3 = (2/9)³.
    assert!(close(pos(&out, 0), [2.0 / 9.0; 3], 1e-7));
    // The edge from (0,0,0) to (1,0,0): the mean of its ends and the centres of the faces
    // y = 0 and z = 0.
    find(&out, [0.5, 0.125, 0.125]);
    // Face points at the face centres.
    find(&out, [0.5, 0.5, 0.0]);
    find(&out, [1.0, 0.5, 0.5]);
}

#[test]
fn counts_euler_characteristic_and_closedness_are_kept() {
    for (m, scheme) in [
        (icosahedron(), Scheme::Loop),
        (octahedron(), Scheme::Loop),
        (grid(3, true), Scheme::Loop),
        (shapes::unit_cube(), Scheme::CatmullClark),
        (grid(3, false), Scheme::CatmullClark),
        (icosahedron(), Scheme::CatmullClark),
    ] {
        let before = analyze(&m);
        let mut cur = m.clone();
        for level in 1..=3 {
            let r = analyze(&cur);
            let next = run(&cur, scheme, 1);
            let a = analyze(&next);
            match scheme {
                Scheme::Loop => {
                    assert_eq!(a.num_vertices, r.num_vertices + r.num_edges);
                    assert_eq!(a.num_faces, 4 * r.num_faces);
                }
                Scheme::CatmullClark => {
                    assert_eq!(a.num_vertices, r.num_vertices + r.num_edges + r.num_faces);
                    assert_eq!(a.num_faces, r.num_corners);
                    assert!(next.faces().all(|f| f.len() == 4));
                }
            }
            assert_eq!(
                a.euler_characteristic, before.euler_characteristic,
                "level {level}"
            );
            assert_eq!(a.is_watertight, before.is_watertight);
            assert_eq!(a.boundary_loops.len(), before.boundary_loops.len());
            assert!(a.non_manifold_edges.is_empty() && a.degenerate_faces.is_empty());
            cur = next;
        }
        // Three levels at once give the same mesh as one at a time (up to the f32 rounding
        // of the intermediate meshes), vertex for vertex.
        let all = run(&m, scheme, 3);
        assert_eq!(all.num_vertices(), cur.num_vertices());
        assert_eq!(all.num_faces(), cur.num_faces());
        let mut a: Vec<[f64; 3]> = (0..all.num_vertices()).map(|v| pos(&all, v)).collect();
        let mut b: Vec<[f64; 3]> = (0..cur.num_vertices()).map(|v| pos(&cur, v)).collect();
        let key = |q: &[f64; 3]| q.map(|x| (x * 1e4).round() as i64);
        a.sort_by_key(key);
        b.sort_by_key(key);
        for (x, y) in a.iter().zip(&b) {
            assert!(close(*x, *y, 1e-5), "{x:?} vs {y:?}");
        }
    }
}

/// The limit position of a Loop vertex of valence n: (1 − nχ)·p + χ·Σ neighbours with
/// χ = 1/(3/(8β) + n); it is the same whatever level it is computed from.
#[test]
fn loop_limit_points_agree_across_levels_and_the_icosahedron_shrinks_as_known() {
    let ico = icosahedron();
    let limit = |m: &PolyMesh, v: usize| {
        let nb = neighbours(m);
        let n = nb[v].len();
        let chi = 1.0 / (3.0 / (8.0 * warren(n)) + n as f64);
        let mut q = pos(m, v).map(|x| (1.0 - n as f64 * chi) * x);
        for &u in &nb[v] {
            let r = pos(m, u as usize);
            for i in 0..3 {
                q[i] += chi * r[i];
            }
        }
        q
    };
    let l0 = limit(&ico, 0);
    // Radius of a valence-5 vertex's limit on the unit icosahedron: 1 − 5χ(1 − 1/√5), χ = 1/10.
    let r = (l0[0] * l0[0] + l0[1] * l0[1] + l0[2] * l0[2]).sqrt();
    assert!(
        (r - (1.0 - 0.5 * (1.0 - 1.0 / 5f64.sqrt()))).abs() < 1e-6,
        "{r}"
    );
    for levels in 1..=4 {
        let m = run(&ico, Scheme::Loop, levels);
        assert!(close(limit(&m, 0), l0, 2e-6), "level {levels}");
        // Everything lies between the limit's smallest radius and the control sphere.
        for v in 0..m.num_vertices() {
            let q = pos(&m, v);
            let rr = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
            assert!(rr <= 1.0 + 1e-6 && rr > 0.7, "{rr}");
        }
    }
    // The old vertex converges to its limit point.
    let far = run(&ico, Scheme::Loop, 6);
    assert!(
        close(pos(&far, 0), l0, 1e-3),
        "{:?} vs {l0:?}",
        pos(&far, 0)
    );
}

#[test]
fn boundaries_follow_the_boundary_rules_and_single_face_corners_stay() {
    // A flat grid stays flat; its boundary stays on the square; edge points on the
    // boundary are midpoints.
    for (scheme, tri) in [(Scheme::Loop, true), (Scheme::CatmullClark, false)] {
        let g = grid(4, tri);
        let out = run(&g, scheme, 2);
        for v in 0..out.num_vertices() {
            let q = pos(&out, v);
            assert!(q[2].abs() < 1e-9);
            assert!((-1e-9..=4.0 + 1e-9).contains(&q[0]) && (-1e-9..=4.0 + 1e-9).contains(&q[1]));
        }
        let one = run(&g, scheme, 1);
        find(&one, [0.5, 0.0, 0.0]);
        // A boundary vertex on a straight boundary: 3/4·p + 1/8·(a + b) = p.
        assert!(close(pos(&one, 2), [2.0, 0.0, 0.0], 1e-7));
        // The corner (4, 0) has one face in both grids: it stays.
        assert!(close(pos(&one, 4), [4.0, 0.0, 0.0], 1e-7));
    }
    // Without pinning, the single-face corner moves by the crease rule: 3/4·(4,0) +
    // 1/8·((3,0) + (4,1)).
    let o = SubdivisionOptions {
        boundary_corners: false,
        ..opts()
    };
    let out = subdivide(&grid(4, false), Scheme::CatmullClark, 1, &o)
        .unwrap()
        .mesh;
    assert!(close(pos(&out, 4), [3.875, 0.125, 0.0], 1e-7));
    // A corner with two faces (the triangulated grid's (0, 0)... has (0,0)-(1,1) diagonal,
    // so its two triangles) follows the crease rule whatever the option.
    let out = run(&grid(4, true), Scheme::Loop, 1);
    assert!(close(pos(&out, 0), [0.125, 0.125, 0.0], 1e-7));
}

fn with_tags(m: &PolyMesh, creases: &[([u32; 2], f32)], corners: &[(u32, f32)]) -> PolyMesh {
    let mut parts: PolyMeshParts = m.clone().into_parts();
    parts.edge_sharpness = creases
        .iter()
        .map(|&(vertices, sharpness)| EdgeSharpness {
            vertices,
            sharpness,
        })
        .collect();
    parts.vertex_sharpness = corners
        .iter()
        .map(|&(vertex, sharpness)| VertexSharpness { vertex, sharpness })
        .collect();
    PolyMesh::from_parts(parts).unwrap()
}

/// Every edge of a quad mesh tagged with sharpness `s`.
fn all_edges_sharp(m: &PolyMesh, s: f32) -> PolyMesh {
    let mut tags = Vec::new();
    for f in m.faces() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            if a < b {
                tags.push(([a, b], s));
            }
        }
    }
    with_tags(m, &tags, &[])
}

#[test]
fn sharp_edges_follow_the_boundary_rules() {
    // A cube with every edge infinitely sharp stays a cube: corners fixed, every point on
    // its faces.
    let cube = all_edges_sharp(&shapes::unit_cube(), f32::INFINITY);
    let out = run(&cube, Scheme::CatmullClark, 3);
    for v in 0..8 {
        assert_eq!(pos(&out, v), pos(&cube, v));
    }
    for v in 0..out.num_vertices() {
        let q = pos(&out, v);
        assert!(
            q.iter().any(|&x| x.abs() < 1e-7 || (x - 1.0).abs() < 1e-7),
            "{q:?}"
        );
    }
    // The tags that are still sharp come out with the mesh.
    assert_eq!(out.edge_sharpness().len(), 12 * 8);
    assert!(out
        .edge_sharpness()
        .iter()
        .all(|e| e.sharpness == f32::INFINITY));

    // The same with the crease angle on the triangulated cube (Loop).
    let o = SubdivisionOptions {
        crease_angle: Some(30.0),
        ..opts()
    };
    let tri = luxel_geometry::triangulate(&shapes::unit_cube()).unwrap();
    let r = subdivide(&tri, Scheme::Loop, 2, &o).unwrap();
    assert_eq!(r.automatic_creases, 12);
    for v in 0..8 {
        assert_eq!(pos(&r.mesh, v), pos(&tri, v));
    }
    for v in 0..r.mesh.num_vertices() {
        let q = pos(&r.mesh, v);
        assert!(
            q.iter().any(|&x| x.abs() < 1e-7 || (x - 1.0).abs() < 1e-7),
            "{q:?}"
        );
    }
    // Without it the cube rounds off.
    let smooth = run(&tri, Scheme::Loop, 2);
    assert!(pos(&smooth, 0).iter().all(|&x| x > 0.1));
}

#[test]
fn semi_sharp_creases_blend_and_fade_level_by_level() {
    for scheme in [Scheme::Loop, Scheme::CatmullClark] {
        let base = match scheme {
            Scheme::Loop => octahedron(),
            Scheme::CatmullClark => shapes::unit_cube(),
        };
        // A loop of edges around the middle (octahedron: the equator; cube: the top face).
        let ring: Vec<[u32; 2]> = match scheme {
            Scheme::Loop => vec![[0, 2], [2, 1], [1, 3], [3, 0]],
            Scheme::CatmullClark => {
                let top = base.faces().nth(1).unwrap().to_vec();
                (0..4).map(|k| [top[k], top[(k + 1) % 4]]).collect()
            }
        };
        let tagged = |s: f32| {
            let t: Vec<([u32; 2], f32)> = ring.iter().map(|&e| (e, s)).collect();
            with_tags(&base, &t, &[])
        };
        let at = |s: f32, levels: u32| run(&tagged(s), scheme, levels);
        // Sharpness ½ is exactly halfway between smooth (0) and sharp (1), vertex for vertex,
        // after one level (edge points blend by s, crease vertices by the fading weight ½).
        let (s0, s1, half) = (at(0.0, 1), at(1.0, 1), at(0.5, 1));
        for v in 0..half.num_vertices() {
            let (a, b, c) = (pos(&s0, v), pos(&s1, v), pos(&half, v));
            let mid = [0, 1, 2].map(|i| 0.5 * (a[i] + b[i]));
            assert!(
                close(c, mid, 1e-6),
                "{scheme:?} vertex {v}: {c:?} vs {mid:?}"
            );
        }
        // Sharpness 2 is sharp for two levels, then fades: it matches an infinitely sharp
        // crease for two levels and not for three.
        let same = |a: &PolyMesh, b: &PolyMesh| {
            (0..a.num_vertices()).all(|v| close(pos(a, v), pos(b, v), 1e-6))
        };
        assert!(same(&at(2.0, 2), &at(f32::INFINITY, 2)));
        assert!(!same(&at(2.0, 3), &at(f32::INFINITY, 3)));
        assert!(!same(&at(2.0, 1), &at(0.0, 1)));
    }
}

#[test]
fn darts_move_smoothly_and_corner_tags_stay() {
    // One sharp edge at a vertex (a dart): its vertex points are the smooth ones.
    let o = octahedron();
    let dart = with_tags(&o, &[([0, 2], f32::INFINITY)], &[]);
    let smooth = run(&o, Scheme::Loop, 1);
    let out = run(&dart, Scheme::Loop, 1);
    for v in 0..6 {
        assert!(close(pos(&out, v), pos(&smooth, v), 1e-7));
    }
    // ...while the edge point is the midpoint.
    find(&out, [0.5, 0.5, 0.0]);
    // A corner tag keeps its vertex for as many levels as its sharpness, then lets go.
    let c = with_tags(&o, &[], &[(4, 2.0)]);
    assert_eq!(pos(&run(&c, Scheme::Loop, 2), 4), [0.0, 0.0, 1.0]);
    assert_ne!(pos(&run(&c, Scheme::Loop, 3), 4), [0.0, 0.0, 1.0]);
    let c = with_tags(&o, &[], &[(4, f32::INFINITY)]);
    let out = run(&c, Scheme::Loop, 3);
    assert_eq!(pos(&out, 4), [0.0, 0.0, 1.0]);
    assert_eq!(out.vertex_sharpness().len(), 1);
}

#[test]
fn per_vertex_data_is_subdivided_like_the_positions() {
    // Colours equal to the positions stay equal to them; alphas and weights likewise.
    let m = icosahedron();
    let mut parts = m.clone().into_parts();
    parts.colors = Some(
        m.positions()
            .iter()
            .map(|q| Rgb::new(q.x, q.y, q.z))
            .collect(),
    );
    parts.alphas = Some(m.positions().iter().map(|q| q.x).collect());
    let m = PolyMesh::from_parts(parts).unwrap();
    for scheme in [Scheme::Loop, Scheme::CatmullClark] {
        let out = run(&m, scheme, 2);
        let (c, a) = (out.colors().unwrap(), out.alphas().unwrap());
        for v in 0..out.num_vertices() {
            let q = out.positions()[v];
            assert!((c[v].r - q.x).abs() < 1e-6 && (c[v].g - q.y).abs() < 1e-6);
            assert!((c[v].b - q.z).abs() < 1e-6 && (a[v] - q.x).abs() < 1e-6);
        }
    }
}

#[test]
fn per_corner_uvs_are_interpolated_and_seams_kept() {
    // The cube with its own uv square on every face: every edge is a seam.
    let cube = shapes::unit_cube();
    let mut parts = cube.clone().into_parts();
    let square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let mut values = Vec::new();
    for _ in 0..6 {
        values.extend(square.iter().map(|&(u, v)| Point2::new(u, v)));
    }
    parts.uvs = Attribute::PerCorner {
        values,
        indices: (0..24).collect(),
    };
    let seamed = PolyMesh::from_parts(parts).unwrap();
    let out = run(&seamed, Scheme::CatmullClark, 1);
    let Attribute::PerCorner { values, indices } = out.uvs() else {
        panic!("uvs lost")
    };
    // Old values kept, one per side of each of the 12 edges (all seams), one per face.
    assert_eq!(values.len(), 24 + 2 * 12 + 6);
    assert!(indices.iter().all(|&i| i != luxel_geometry::NO_INDEX));
    // Each child quad of a face: the corner's own uv, the edge midpoints, the centre.
    for (f, q) in out.faces().enumerate() {
        let _ = q;
        let uv = |k: usize| values[indices[4 * f + k] as usize];
        assert_eq!(uv(2), Point2::new(0.5, 0.5));
        let c = uv(0);
        assert!([0.0, 1.0].contains(&c.x) && [0.0, 1.0].contains(&c.y));
        for k in [1, 3] {
            let e = uv(k);
            assert!((e.x == 0.5) != (e.y == 0.5), "{e:?}");
        }
    }
    // Without seams (one uv per vertex, as indices shared by the faces), edges share values.
    let mut parts = cube.clone().into_parts();
    parts.uvs = Attribute::PerCorner {
        values: cube
            .positions()
            .iter()
            .map(|q| Point2::new(q.x, q.y))
            .collect(),
        indices: cube.corner_positions().to_vec(),
    };
    let shared = PolyMesh::from_parts(parts).unwrap();
    let out = run(&shared, Scheme::CatmullClark, 1);
    assert_eq!(out.uvs().values().len(), 8 + 12 + 6);
    // Loop carries them too.
    let tri = luxel_geometry::triangulate(&seamed).unwrap();
    let out = run(&tri, Scheme::Loop, 2);
    let Attribute::PerCorner { values, indices } = out.uvs() else {
        panic!("uvs lost")
    };
    assert_eq!(indices.len(), out.num_corners());
    assert!(values
        .iter()
        .all(|t| (0.0..=1.0).contains(&t.x) && (0.0..=1.0).contains(&t.y)));
}

#[test]
fn bad_input_is_refused_with_the_place() {
    let o = opts();
    let e = subdivide(&shapes::unit_cube(), Scheme::Loop, 1, &o).unwrap_err();
    assert!(matches!(
        e,
        SubdivisionError::NotTriangles {
            face: 0,
            corners: 4
        }
    ));
    assert!(
        e.to_string()
            .contains("triangulate first, or use catmull-clark"),
        "{e}"
    );
    // Three triangles on one edge.
    let fan = mesh(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        &[&[0, 1, 2], &[1, 0, 3], &[0, 1, 4]],
    );
    let e = subdivide(&fan, Scheme::Loop, 1, &o).unwrap_err();
    assert_eq!(
        e.to_string(),
        "edge (0, 1) is shared by 3 faces (0, 1, 2); subdivision and simplification need at \
         most two faces per edge (vertex and face indices start at 0)"
    );
    // A zero-area triangle with distinct corners is subdivided (the rules need no normal);
    // a triangle twice is refused.
    let flat = mesh(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        &[&[0, 1, 3], &[0, 1, 2]],
    );
    assert_eq!(run(&flat, Scheme::Loop, 1).num_faces(), 8);
    let twice = mesh(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[&[0, 1, 2], &[1, 2, 0]],
    );
    let e = subdivide(&twice, Scheme::Loop, 1, &o).unwrap_err();
    assert_eq!(e.to_string(), "face 1 (vertices 1, 2, 0) repeats face 0");
    let rep = mesh(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[&[0, 1, 2, 1]],
    );
    let e = subdivide(&rep, Scheme::CatmullClark, 1, &o).unwrap_err();
    assert!(e.to_string().contains("uses vertex 1 twice"), "{e}");
    // A crease on two vertices without an edge.
    let t = with_tags(&octahedron(), &[([0, 1], 1.0)], &[]);
    let e = subdivide(&t, Scheme::Loop, 1, &o).unwrap_err();
    assert!(matches!(
        e,
        SubdivisionError::NoSuchEdge {
            tag: 0,
            vertices: [0, 1]
        }
    ));
    // Too many levels: refused before any work, with the estimate.
    let e = subdivide(&icosahedron(), Scheme::Loop, 16, &o).unwrap_err();
    let SubdivisionError::TooLarge { faces, bytes, .. } = e else {
        panic!("{e}")
    };
    assert_eq!(faces, 20 * 4u64.pow(16));
    assert!(bytes > 8 << 30);
    // A level count of billions is refused at once.
    let t = std::time::Instant::now();
    assert!(matches!(
        subdivide(&icosahedron(), Scheme::Loop, u32::MAX, &o),
        Err(SubdivisionError::TooLarge { .. })
    ));
    assert!(t.elapsed().as_secs() < 1);
    let small = SubdivisionOptions {
        memory_limit: 1 << 20,
        ..opts()
    };
    assert!(subdivide(&icosahedron(), Scheme::Loop, 5, &small).is_err());
    let est = estimate(&icosahedron(), Scheme::Loop, 5).unwrap();
    assert_eq!(est.faces, 20 * 4u64.pow(5));
    assert_eq!(
        est.vertices,
        run(&icosahedron(), Scheme::Loop, 5).num_vertices() as u64
    );
    let bad = SubdivisionOptions {
        crease_angle: Some(f64::NAN),
        ..opts()
    };
    assert!(subdivide(&icosahedron(), Scheme::Loop, 1, &bad).is_err());
}

#[test]
fn messy_scans_work_isolated_and_non_manifold_vertices() {
    // Two tetrahedra touching at one vertex, and a vertex that no face uses.
    let mut pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
    ];
    pts.push([5.0, 5.0, 5.0]);
    let m = mesh(
        &pts,
        &[
            &[0, 2, 1],
            &[0, 1, 3],
            &[0, 3, 2],
            &[1, 2, 3],
            &[0, 5, 4],
            &[0, 4, 6],
            &[0, 6, 5],
            &[4, 5, 6],
        ],
    );
    let r = subdivide(&m, Scheme::Loop, 2, &opts()).unwrap();
    assert_eq!(r.non_manifold_vertices, vec![0]);
    assert_eq!(r.isolated_vertices, 1);
    assert_eq!(pos(&r.mesh, 0), [0.0; 3]);
    assert_eq!(pos(&r.mesh, 7), [5.0; 3]);
    let a = analyze(&r.mesh);
    assert_eq!(a.num_faces, 8 * 16);
    assert!(a.non_manifold_edges.is_empty());
    // Faces that disagree in orientation are subdivided all the same.
    let mixed = mesh(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        &[&[0, 1, 2], &[1, 2, 3]],
    );
    let out = run(&mixed, Scheme::Loop, 2);
    assert_eq!(out.num_faces(), 32);
    assert!(analyze(&out).non_manifold_edges.is_empty());
}

#[test]
fn ranges_lines_and_zero_levels() {
    let mut parts = grid(2, false).into_parts();
    parts.groups = vec![
        luxel_geometry::FaceRange {
            name: "a".into(),
            start: 0,
        },
        luxel_geometry::FaceRange {
            name: "b".into(),
            start: 2,
        },
    ];
    parts.push_line(&[0, 1, 2]);
    let m = PolyMesh::from_parts(parts).unwrap();
    let out = run(&m, Scheme::CatmullClark, 2);
    assert_eq!(out.groups()[1].start, 2 * 4 * 4);
    assert_eq!(out.line(0), &[0, 1, 2]);
    assert_eq!(run(&m, Scheme::CatmullClark, 0), m);
}

#[test]
fn the_same_bits_on_any_number_of_threads() {
    let m = run(&icosahedron(), Scheme::Loop, 2);
    let on = |threads: usize, scheme: Scheme| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&m, scheme, 3))
    };
    for scheme in [Scheme::Loop, Scheme::CatmullClark] {
        assert_eq!(on(1, scheme), on(3, scheme));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Random triangles over a few vertices: subdivision either refuses with an error or
    /// keeps the counts and the Euler characteristic; it never panics.
    #[test]
    fn random_meshes_never_panic(
        pts in prop::collection::vec((-2i8..3, -2i8..3, -2i8..3), 4..10),
        faces in prop::collection::vec((0u32..10, 0u32..10, 0u32..10), 1..16),
        levels in 0u32..3,
        cc in any::<bool>(),
    ) {
        let n = pts.len() as u32;
        let positions = pts.iter().map(|&(x, y, z)| p(f64::from(x), f64::from(y), f64::from(z))).collect();
        let faces: Vec<[u32; 3]> = faces.iter().map(|&(a, b, c)| [a % n, b % n, c % n]).collect();
        let m = PolyMesh::from_polygons(positions, &faces).unwrap();
        let scheme = if cc { Scheme::CatmullClark } else { Scheme::Loop };
        if let Ok(r) = subdivide(&m, scheme, levels, &opts()) {
            let (a, b) = (analyze(&m), analyze(&r.mesh));
            prop_assert_eq!(a.euler_characteristic, b.euler_characteristic);
            if levels > 0 && !cc {
                prop_assert_eq!(b.num_faces, a.num_faces * 4usize.pow(levels));
            }
        }
    }
}
