//! The BVH against brute force: closest hits, any hits, closest points, flat and hostile
//! inputs.

use luxel_accel::{Accel, BruteForce, Bvh, BvhOptions, Ray, RayQuery, Triangles, WideBvh};
use luxel_math::{Point3, Rng, Vector3};

fn rng(seed: u64) -> Rng {
    Rng::for_sample(seed, 0, 0)
}

fn point(r: &mut Rng, lo: f32, hi: f32) -> Point3 {
    Point3::new(
        lo + (hi - lo) * r.uniform_f32(),
        lo + (hi - lo) * r.uniform_f32(),
        lo + (hi - lo) * r.uniform_f32(),
    )
}

fn direction(r: &mut Rng) -> Vector3 {
    let d = luxel_math::sampling::sample_uniform_sphere(r.uniform_2d());
    // Sometimes axis-aligned, with exact zeros in the other components.
    match (r.uniform_f32() * 8.0) as u32 {
        0 => Vector3::new(d.x.signum(), 0.0, 0.0),
        1 => Vector3::new(0.0, d.y.signum(), 0.0),
        2 => Vector3::new(0.0, 0.0, d.z.signum()),
        _ => d,
    }
}

/// Random small triangles around random centres, with some long thin ones.
fn soup(seed: u64, n: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let mut r = rng(seed);
    let mut p = Vec::new();
    let mut idx = Vec::new();
    for i in 0..n {
        let c = point(&mut r, -1.0, 1.0);
        let s = if i % 17 == 0 { 0.8 } else { 0.05 };
        for _ in 0..3 {
            p.push(c + (point(&mut r, -1.0, 1.0) - Point3::ORIGIN) * s);
        }
        let b = (3 * i) as u32;
        idx.push([b, b + 1, b + 2]);
    }
    (p, idx)
}

/// A flat grid of `n x n` quads (two triangles each) in the plane z = 0.
fn flat_grid(n: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            p.push(Point3::new(i as f32 / n as f32, j as f32 / n as f32, 0.0));
        }
    }
    let mut idx = Vec::new();
    let w = (n + 1) as u32;
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let a = j * w + i;
            idx.push([a, a + 1, a + w + 1]);
            idx.push([a, a + w + 1, a + w]);
        }
    }
    (p, idx)
}

/// The six faces of the unit cube as axis-aligned quads, each split in two triangles.
fn cube_quads() -> (Vec<Point3>, Vec<[u32; 3]>) {
    let p: Vec<Point3> = (0..8)
        .map(|i| Point3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut idx = Vec::new();
    for q in quads {
        idx.push([q[0], q[1], q[2]]);
        idx.push([q[0], q[2], q[3]]);
    }
    (p, idx)
}

fn queries(seed: u64, n: usize, lo: f32, hi: f32) -> Vec<RayQuery> {
    let mut r = rng(seed);
    (0..n)
        .map(|i| {
            let ray = Ray::new(point(&mut r, lo, hi), direction(&mut r));
            if i % 11 == 0 {
                // Negative intervals: the ray's backward half (regression: the slab test's
                // widened exit once shrank a negative exit and lost boxes; found by fuzzing).
                RayQuery::with_range(ray, -2.0 - r.uniform_f32(), 0.0)
            } else if i % 5 == 0 {
                let a = r.uniform_f32() * 2.0;
                let b = a + r.uniform_f32() * 2.0;
                RayQuery::with_range(ray, a, b)
            } else {
                RayQuery::new(ray)
            }
        })
        .collect()
}

fn check_against_brute(positions: &[Point3], indices: &[[u32; 3]], qs: &[RayQuery]) {
    let tris = Triangles::new(positions, indices).unwrap();
    let brute = BruteForce::build(tris);
    for opts in [
        BvhOptions::default(),
        BvhOptions {
            bins: 2,
            max_leaf_size: 1,
            ..BvhOptions::default()
        },
        BvhOptions {
            bins: 32,
            max_leaf_size: 16,
            ..BvhOptions::default()
        },
        // The SAH in packets of four, and leaves of several packets.
        BvhOptions {
            leaf_block: 4,
            max_leaf_size: 12,
            ..BvhOptions::default()
        },
    ] {
        let binary = Bvh::build_with(tris, &opts).unwrap();
        let wide4: WideBvh<_, 4> = WideBvh::build_with(tris, &opts).unwrap();
        let wide8: WideBvh<_, 8> = WideBvh::build_with(tris, &opts).unwrap();
        // The 8-wide tree with the SSE node test too, where the CPU would pick AVX.
        let wide8_sse: WideBvh<_, 8> = WideBvh::build_with(tris, &opts).unwrap().with_avx(false);
        assert!(!wide4.uses_avx() && !wide8_sse.uses_avx());
        for bvh in [&binary as &dyn Accel, &wide4, &wide8, &wide8_sse] {
            let mut hits = 0;
            for q in qs {
                let want = brute.closest_hit(q);
                let got = bvh.closest_hit(q);
                match (want, got) {
                    (None, None) => {}
                    (Some(w), Some(g)) => {
                        hits += 1;
                        let tol = 1e-5 * w.t.abs().max(1e-6);
                        assert!((w.t - g.t).abs() <= tol, "{q:?}: {w:?} vs {g:?}");
                        if w.prim != g.prim {
                            // Only an exact tie may pick another triangle.
                            assert_eq!(w.t, g.t, "{q:?}: {w:?} vs {g:?}");
                        }
                    }
                    _ => panic!("{q:?}: brute {want:?}, bvh {got:?}"),
                }
                let any = bvh.any_hit(q);
                assert_eq!(any.is_some(), got.is_some(), "{q:?}");
                if let Some(a) = any {
                    assert!(a.t >= q.t_min && a.t <= q.t_max);
                }
            }
            assert!(
                hits > qs.len() / 20,
                "too few hits ({hits}) to test anything"
            );
            let s = bvh.stats();
            assert!(s.max_leaf_size <= opts.max_leaf_size);
            assert_eq!(s.references, brute.stats().primitives);
        }
    }
}

#[test]
fn random_soup_matches_brute_force() {
    let (p, idx) = soup(1, 3000);
    check_against_brute(&p, &idx, &queries(2, 4000, -1.5, 1.5));
}

#[test]
fn flat_grid_of_triangles_is_found() {
    let (p, idx) = flat_grid(40);
    let mut qs = queries(3, 3000, -0.2, 1.2);
    // Rays straight down onto the plane: every one hits.
    let mut r = rng(4);
    for _ in 0..1000 {
        let o = Point3::new(r.uniform_f32(), r.uniform_f32(), 1.0);
        qs.push(RayQuery::new(Ray::new(o, Vector3::new(0.0, 0.0, -1.0))));
    }
    check_against_brute(&p, &idx, &qs);
    let tris = Triangles::new(&p, &idx).unwrap();
    let bvh = Bvh::build(tris).unwrap();
    for q in &qs[3000..] {
        let h = bvh
            .closest_hit(q)
            .expect("a ray straight down hits the flat grid");
        assert!((h.t - 1.0).abs() < 1e-6);
    }
}

#[test]
fn axis_aligned_quads_are_found() {
    let (p, idx) = cube_quads();
    let mut qs = queries(5, 3000, -0.5, 1.5);
    // From the centre along each axis: each hits a face at t = 0.5.
    for d in [Vector3::X, Vector3::Y, Vector3::Z] {
        for s in [1.0, -1.0] {
            qs.push(RayQuery::new(Ray::new(Point3::new(0.5, 0.5, 0.5), d * s)));
        }
    }
    check_against_brute(&p, &idx, &qs);
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    for q in &qs[3000..] {
        assert_eq!(bvh.closest_hit(q).map(|h| h.t), Some(0.5));
    }
}

#[test]
fn closest_point_matches_brute_force() {
    let (p, idx) = soup(6, 2000);
    let tris = Triangles::new(&p, &idx).unwrap();
    let bvh = Bvh::build(tris).unwrap();
    let mut r = rng(7);
    for i in 0..1000 {
        let q = point(&mut r, -2.0, 2.0);
        let max = if i % 3 == 0 { 0.1 } else { f32::INFINITY };
        let want = (0..idx.len())
            .filter_map(|t| {
                let [a, b, c] = tris.vertices(t);
                luxel_accel::closest::closest_point_on_triangle(q, a, b, c)
                    .map(|(x, _)| (x.distance(q), t))
            })
            .filter(|&(d, _)| d <= max)
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let got = bvh.closest_point(q, max);
        match (want, got) {
            (None, None) => {}
            (Some((d, _)), Some(h)) => {
                assert!((d - h.distance).abs() <= 1e-6 * d.max(1.0), "{d} vs {h:?}");
                assert!((h.point.distance(q) - h.distance).abs() < 1e-5);
            }
            _ => panic!("{q:?}: brute {want:?}, bvh {got:?}"),
        }
    }
    assert!(bvh
        .closest_point(Point3::new(f32::NAN, 0.0, 0.0), 1.0)
        .is_none());
    assert!(bvh.closest_point(Point3::ORIGIN, -1.0).is_none());
    assert!(bvh.closest_point(Point3::ORIGIN, f32::NAN).is_none());
}

#[test]
fn hostile_builds_terminate_with_bounded_depth() {
    // A hundred thousand copies of one triangle: centroids all on one point.
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
    ];
    let idx = vec![[0u32, 1, 2]; 100_000];
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    let s = bvh.stats();
    assert!(s.max_depth <= 20, "depth {}", s.max_depth);
    assert!(s.max_leaf_size <= 4);
    let q = RayQuery::new(Ray::new(Point3::new(0.2, 0.2, 1.0), -Vector3::Z));
    assert_eq!(bvh.closest_hit(&q).map(|h| h.t), Some(1.0));

    // Exponentially spaced centroids: SAH splits peel off one bin at a time.
    let mut p = Vec::new();
    let mut idx = Vec::new();
    for i in 0..120u32 {
        let x = 2f32.powi(i as i32 - 60);
        p.extend([
            Point3::new(x, 0.0, 0.0),
            Point3::new(x, 1.0, 0.0),
            Point3::new(x, 0.0, 1.0),
        ]);
        idx.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    assert!(bvh.stats().max_depth <= luxel_accel::bvh::MAX_SAH_DEPTH + 8);

    // One huge triangle over many tiny ones, degenerate and NaN triangles mixed in.
    let (mut p, mut idx) = soup(8, 5000);
    let base = p.len() as u32;
    p.extend([
        Point3::new(-100.0, -100.0, 0.0),
        Point3::new(100.0, -100.0, 0.0),
        Point3::new(0.0, 100.0, 0.0),
        Point3::new(f32::NAN, 0.0, 0.0),
    ]);
    idx.push([base, base + 1, base + 2]);
    idx.push([base, base, base + 1]);
    idx.push([base + 3, base, base + 1]);
    check_against_brute(&p, &idx, &queries(9, 2000, -1.5, 1.5));
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    assert_eq!(
        bvh.stats().primitives,
        idx.len() - 1,
        "the NaN triangle is skipped"
    );
}

#[test]
fn empty_and_invalid_queries_miss() {
    let bvh = Bvh::build(Triangles::new(&[], &[]).unwrap()).unwrap();
    let q = RayQuery::new(Ray::new(Point3::ORIGIN, Vector3::X));
    assert!(bvh.closest_hit(&q).is_none() && bvh.any_hit(&q).is_none());
    assert_eq!(bvh.stats().nodes, 0);
    assert!(bvh.closest_point(Point3::ORIGIN, f32::INFINITY).is_none());

    let (p, idx) = cube_quads();
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    let o = Point3::new(0.5, 0.5, 0.5);
    for q in [
        RayQuery::new(Ray::new(o, Vector3::ZERO)),
        RayQuery::new(Ray::new(o, Vector3::new(f32::NAN, 0.0, 1.0))),
        RayQuery::new(Ray::new(Point3::new(f32::INFINITY, 0.0, 0.0), Vector3::X)),
        RayQuery::with_range(Ray::new(o, Vector3::X), 2.0, 1.0),
        RayQuery::with_range(Ray::new(o, Vector3::X), f32::NAN, 1.0),
        RayQuery::with_range(Ray::new(o, Vector3::X), 0.0, f32::NAN),
    ] {
        assert!(bvh.closest_hit(&q).is_none(), "{q:?}");
        assert!(bvh.any_hit(&q).is_none(), "{q:?}");
    }
    // A direction so short that the hit's t overflows f32 reports no hit (not t = inf).
    let tiny = RayQuery::new(Ray::new(
        Point3::new(0.5, 0.5, 1e3),
        Vector3::new(0.0, 0.0, -1e-36),
    ));
    assert!(bvh.closest_hit(&tiny).is_none() && bvh.any_hit(&tiny).is_none());
    // Inclusive interval: a hit exactly at t_min or t_max counts.
    let ray = Ray::new(o, Vector3::X);
    assert!(bvh
        .closest_hit(&RayQuery::with_range(ray, 0.5, 0.5))
        .is_some());
    assert!(bvh
        .closest_hit(&RayQuery::with_range(ray, 0.0, 0.4999))
        .is_none());
}

#[test]
fn invalid_options_are_rejected() {
    let tris = Triangles::new(&[], &[]).unwrap();
    for opts in [
        BvhOptions {
            bins: 1,
            ..BvhOptions::default()
        },
        BvhOptions {
            max_leaf_size: 0,
            ..BvhOptions::default()
        },
        BvhOptions {
            traversal_cost: f32::NAN,
            ..BvhOptions::default()
        },
        BvhOptions {
            leaf_block: 0,
            ..BvhOptions::default()
        },
        BvhOptions {
            leaf_block: 9,
            ..BvhOptions::default()
        },
    ] {
        assert!(Bvh::build_with(tris, &opts).is_err());
        assert!(WideBvh::<_, 8>::build_with(tris, &opts).is_err());
    }
    assert!(Triangles::new(&[Point3::ORIGIN], &[[0, 0, 1]]).is_err());
}

#[test]
fn batches_match_single_queries_for_any_thread_count() {
    let (p, idx) = soup(10, 2000);
    let bvh = Bvh::build(Triangles::new(&p, &idx).unwrap()).unwrap();
    let qs = queries(11, 5000, -1.5, 1.5);
    let single: Vec<_> = qs.iter().map(|q| bvh.closest_hit(q)).collect();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let batch = pool.install(|| bvh.closest_hits(&qs));
        assert_eq!(batch, single);
        let mut into = vec![None; qs.len()];
        pool.install(|| bvh.closest_hits_into(&qs, &mut into));
        assert_eq!(into, single);
        let any = pool.install(|| bvh.any_hits(&qs));
        let mut any_into = vec![None; qs.len()];
        pool.install(|| bvh.any_hits_into(&qs, &mut any_into));
        assert_eq!(any_into, any);
        assert_eq!(
            any.iter().map(Option::is_some).collect::<Vec<_>>(),
            single.iter().map(Option::is_some).collect::<Vec<_>>()
        );
    }
}

#[test]
fn closest_point_is_inclusive_at_exactly_the_maximum_distance() {
    // Found by the accel fuzzer: comparing squared distances rounded a point lying exactly
    // at the limit (as `distance()` computes it) out of range.
    let p = [Point3::new(-1.25, -4e6, 0.0); 3];
    let one = [[0u32, 1, 2]];
    let far = Bvh::build(Triangles::new(&p, &one).unwrap()).unwrap();
    let mut r = rng(12);
    for i in 0..20_000 {
        let q = Point3::new(-1.25, 2.0 * r.uniform_f32(), 1e10 * (1.0 + r.uniform_f32()));
        let (c, _) = luxel_accel::closest::closest_point_on_triangle(q, p[0], p[1], p[2]).unwrap();
        let d = c.distance(q);
        assert!(far.closest_point(q, d).is_some(), "case {i}: {q:?} at {d}");
    }
}
