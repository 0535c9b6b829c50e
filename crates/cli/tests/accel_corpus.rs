//! Ray queries over every mesh of the shared corpus: each accelerator against brute force
//! and against the others, and watertightness from inside the closed meshes.

#![allow(clippy::print_stderr)] // the tests report what they measured

use luxel_accel::raygen::{camera_rays, random_rays};
use luxel_accel::{
    Accel, AccelKind, AnyAccel, Hit, PreparedRay, Primitives, Ray, RayQuery, Triangles,
};
use luxel_math::{Bounds3, Point3, Rng, Vector3};
use std::path::Path;

struct Mesh {
    name: String,
    positions: Vec<Point3>,
    indices: Vec<[u32; 3]>,
}

fn load(path: &Path) -> Mesh {
    let file = luxel_io::read_mesh(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let tri = luxel_geometry::triangulate(&file.mesh).unwrap();
    Mesh {
        name: path.file_name().unwrap().to_string_lossy().into_owned(),
        positions: tri.positions().to_vec(),
        indices: tri
            .corner_positions()
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    }
}

fn corpus() -> Vec<Mesh> {
    let Some(dir) = luxel_testkit::shared_data("meshes") else {
        return Vec::new();
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "the corpus has its meshes");
    files.iter().map(|p| load(p)).collect()
}

fn bounds(m: &Mesh) -> Bounds3 {
    m.positions
        .iter()
        .fold(Bounds3::EMPTY, |b, &p| b.union_point(p))
}

/// `got` is the same closest hit as `want`: t within 1e-5 relative, and the same triangle
/// unless it is a tie: the ray meets both triangles at distances equal within 1e-5 relative
/// (a shared edge or vertex, or coplanar overlapping faces).
fn same_hit(
    tris: &Triangles<'_>,
    q: &RayQuery,
    want: Option<Hit>,
    got: Option<Hit>,
) -> Result<(), String> {
    match (want, got) {
        (None, None) => Ok(()),
        (Some(w), Some(g)) => {
            let tol = 1e-5 * w.t.abs().max(1e-12);
            if (w.t - g.t).abs() > tol {
                return Err(format!("t differs: {w:?} vs {g:?}"));
            }
            if w.prim != g.prim {
                let ray = PreparedRay::new(q.ray).unwrap();
                let t_of = |prim: u32| {
                    tris.intersect(prim as usize, &ray, q.t_min, q.t_max)
                        .map(|h| h.t)
                };
                match (t_of(w.prim), t_of(g.prim)) {
                    (Some(a), Some(b)) if (a - b).abs() <= tol => {}
                    other => {
                        return Err(format!(
                            "another triangle, not a tie ({other:?}): {w:?} vs {g:?}"
                        ))
                    }
                }
            }
            Ok(())
        }
        _ => Err(format!("{want:?} vs {got:?}")),
    }
}

#[test]
fn every_accelerator_matches_brute_force_on_the_corpus() {
    for m in corpus() {
        let tris = Triangles::new(&m.positions, &m.indices).unwrap();
        let b = bounds(&m);
        // Camera rays (coherent) and random rays from inside the box (incoherent).
        let mut qs = camera_rays(b, 30_000, 1);
        qs.extend(random_rays(b, 30_000, 2));
        // Bounded intervals on a share of them.
        for (i, q) in qs.iter_mut().enumerate().filter(|(i, _)| i % 7 == 0) {
            q.t_min = 0.01 * b.diagonal().length() * (i % 3) as f32;
            q.t_max = q.t_min + 0.5 * b.diagonal().length();
        }
        let brute = AnyAccel::build(AccelKind::Brute, tris).unwrap();
        // Brute force on every 20th ray; the others are checked against the wide BVH,
        // itself checked against brute force here.
        let sample: Vec<RayQuery> = qs.iter().step_by(20).copied().collect();
        let truth = brute.closest_hits(&sample);
        let hits = truth.iter().filter(|h| h.is_some()).count();
        assert!(hits > sample.len() / 20, "{}: only {hits} hits", m.name);
        let reference = AnyAccel::build(AccelKind::WideBvh, tris).unwrap();
        let all_ref = reference.closest_hits(&qs);
        for kind in AccelKind::ALL
            .into_iter()
            .filter(|&k| k != AccelKind::Brute)
        {
            let accel = AnyAccel::build(kind, tris).unwrap();
            let got = accel.closest_hits(&sample);
            for (i, (w, g)) in truth.iter().zip(&got).enumerate() {
                if let Err(e) = same_hit(&tris, &sample[i], *w, *g) {
                    panic!("{} {kind} ray {}: {e}: {:?}", m.name, i * 20, sample[i]);
                }
            }
            let got = accel.closest_hits(&qs);
            for (i, (w, g)) in all_ref.iter().zip(&got).enumerate() {
                if let Err(e) = same_hit(&tris, &qs[i], *w, *g) {
                    panic!("{} {kind} vs wide-bvh, ray {i}: {e}: {:?}", m.name, qs[i]);
                }
            }
            let any = accel.any_hits(&qs);
            for (i, (c, a)) in got.iter().zip(&any).enumerate() {
                assert_eq!(
                    c.is_some(),
                    a.is_some(),
                    "{} {kind} any-hit, ray {i}",
                    m.name
                );
                if let Some(a) = a {
                    assert!(a.t >= qs[i].t_min && a.t <= qs[i].t_max);
                }
            }
        }
    }
}

/// A point inside a closed mesh: a surface point pushed inward along the normal, accepted
/// when the crossings along three directions are all odd.
fn interior_point(accel: &impl Accel, tris: &Triangles<'_>, diag: f32) -> Point3 {
    let mut rng = Rng::for_sample(5, 0, 0);
    for attempt in 0..1000 {
        let t = (rng.next_u64() % tris.len() as u64) as usize;
        let Some(s) = tris.surface(t, 1.0 / 3.0, 1.0 / 3.0) else {
            continue;
        };
        let depth = diag * [1e-2, 3e-2, 1e-1][attempt % 3];
        let n = Vector3::new(s.normal.x, s.normal.y, s.normal.z);
        for p in [s.point - n * depth, s.point + n * depth] {
            let odd = (0..3).all(|_| {
                let d = luxel_math::sampling::sample_uniform_sphere(rng.uniform_2d());
                let mut count = 0;
                let mut q = RayQuery::new(Ray::new(p, d));
                while let Some(h) = accel.closest_hit(&q) {
                    count += 1;
                    q.t_min = h.t * (1.0 + 1e-5) + 1e-7;
                    assert!(count < 10_000);
                }
                count % 2 == 1
            });
            if odd {
                return p;
            }
        }
    }
    panic!("no interior point found");
}

#[test]
fn no_ray_from_inside_a_closed_mesh_escapes_through_vertices_or_edges() {
    // The closed meshes of the corpus (SOURCES.md: no boundary edges).
    let closed = [
        "spot.obj",
        "spot-quadrangulated.obj",
        "fandisk.obj",
        "cube-tri.obj",
        "cube.obj",
    ];
    let mut total = 0usize;
    for m in corpus()
        .into_iter()
        .filter(|m| closed.contains(&m.name.as_str()))
    {
        let tris = Triangles::new(&m.positions, &m.indices).unwrap();
        let diag = bounds(&m).diagonal().length();
        let accel = AnyAccel::build(AccelKind::WideBvh, tris).unwrap();
        let origin = interior_point(&accel, &tris, diag);
        // Aim at every vertex, and at points on every edge: its midpoint and random ones.
        let mut targets: Vec<Point3> = m.positions.clone();
        let mut rng = Rng::for_sample(6, 0, 0);
        let per_edge = (220_000 / (3 * m.indices.len())).max(2);
        for t in &m.indices {
            for e in 0..3 {
                let (a, b) = (
                    m.positions[t[e] as usize],
                    m.positions[t[(e + 1) % 3] as usize],
                );
                targets.push(a.midpoint(b));
                for _ in 1..per_edge {
                    targets.push(a.lerp(b, rng.uniform_f32()));
                }
            }
        }
        let qs: Vec<RayQuery> = targets
            .iter()
            .map(|&p| RayQuery::new(Ray::new(origin, p - origin)))
            .collect();
        total += qs.len();
        for kind in [AccelKind::WideBvh, AccelKind::Bvh, AccelKind::KdTree] {
            let accel = AnyAccel::build(kind, tris).unwrap();
            let leaks = accel
                .closest_hits(&qs)
                .iter()
                .filter(|h| h.is_none())
                .count();
            assert_eq!(
                leaks,
                0,
                "{}: {leaks} of {} rays escaped ({kind})",
                m.name,
                qs.len()
            );
        }
    }
    if total > 0 {
        assert!(total >= 1_000_000, "only {total} rays");
        eprintln!("watertight: 0 leaks in {total} rays");
    }
}
