//! The spatial subdivisions (grid, octree, KD-tree) against brute force: random and hostile
//! scenes, random rays (axis-parallel ones included, and rays lying in the planes of the
//! geometry), random query intervals; and builds that must terminate within their bounds.

use luxel_accel::grid::GridOptions;
use luxel_accel::kdtree::KdTreeOptions;
use luxel_accel::octree::OctreeOptions;
use luxel_accel::{
    Accel, BruteForce, Grid, Hit, KdTree, Octree, PreparedRay, Primitives, Ray, RayQuery, Triangles,
};
use luxel_math::{Point3, Rng, Vector3};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------

/// A triangle soup: positions and index triples.
#[derive(Clone, Debug, Default)]
struct Scene {
    p: Vec<Point3>,
    idx: Vec<[u32; 3]>,
}

impl Scene {
    fn tri(&mut self, a: Point3, b: Point3, c: Point3) {
        let i = self.p.len() as u32;
        self.p.extend([a, b, c]);
        self.idx.push([i, i + 1, i + 2]);
    }

    fn quad(&mut self, a: Point3, b: Point3, c: Point3, d: Point3) {
        let i = self.p.len() as u32;
        self.p.extend([a, b, c, d]);
        self.idx.push([i, i + 1, i + 2]);
        self.idx.push([i, i + 2, i + 3]);
    }

    fn triangles(&self) -> Triangles<'_> {
        Triangles::new(&self.p, &self.idx).expect("indices in range")
    }

    /// Adds triangles that can never be hit: zero-area (collinear and single-point) ones
    /// and ones with NaN or infinite vertices.
    fn with_unhittable(mut self) -> Self {
        let a = Point3::new(0.1, 0.2, 0.3);
        self.tri(a, Point3::new(0.2, 0.3, 0.4), Point3::new(0.3, 0.4, 0.5));
        self.tri(a, a, a);
        self.tri(
            a,
            Point3::new(f32::NAN, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        self.tri(
            Point3::new(0.0, f32::INFINITY, 0.0),
            a,
            Point3::new(1.0, 0.0, 0.0),
        );
        self
    }
}

fn uniform(rng: &mut Rng, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * rng.uniform_f32()
}

fn point_in(rng: &mut Rng, lo: f32, hi: f32) -> Point3 {
    Point3::new(
        uniform(rng, lo, hi),
        uniform(rng, lo, hi),
        uniform(rng, lo, hi),
    )
}

fn unit_vector(rng: &mut Rng) -> Vector3 {
    let z = 1.0 - 2.0 * rng.uniform_f32();
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * rng.uniform_f32();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Triangles of size about `size` around `center`.
fn small_triangle(rng: &mut Rng, center: Point3, size: f32) -> [Point3; 3] {
    [
        center + unit_vector(rng) * size,
        center + unit_vector(rng) * size,
        center + unit_vector(rng) * size,
    ]
}

fn uniform_soup(rng: &mut Rng, n: usize) -> Scene {
    let mut s = Scene::default();
    for _ in 0..n {
        let c = point_in(rng, -1.0, 1.0);
        let [a, b, d] = small_triangle(rng, c, 0.12);
        s.tri(a, b, d);
    }
    s
}

fn clustered(rng: &mut Rng, n: usize) -> Scene {
    let mut s = Scene::default();
    let centers: Vec<Point3> = (0..5).map(|_| point_in(rng, -1.0, 1.0)).collect();
    for i in 0..n {
        let c = centers[i % centers.len()];
        // Sizes over three orders of magnitude, positions tightly around the centre.
        let spread = 0.05 * (10.0f32).powf(-2.0 * rng.uniform_f32());
        let p = c + unit_vector(rng) * (spread * rng.uniform_f32());
        let [a, b, d] = small_triangle(rng, p, spread * 0.5);
        s.tri(a, b, d);
    }
    s
}

fn long_thin(rng: &mut Rng, n: usize) -> Scene {
    let mut s = Scene::default();
    for _ in 0..n {
        let a = point_in(rng, -1.0, 1.0);
        let b = point_in(rng, -1.0, 1.0);
        let w = unit_vector(rng) * 0.01;
        s.tri(a, b, a + w);
    }
    s
}

fn huge_over_tiny(rng: &mut Rng, n: usize) -> Scene {
    let mut s = Scene::default();
    s.tri(
        Point3::new(-10.0, -10.0, -0.3),
        Point3::new(10.0, -10.0, 0.2),
        Point3::new(0.0, 10.0, 0.0),
    );
    for _ in 0..n {
        let c = point_in(rng, -1.0, 1.0);
        let [a, b, d] = small_triangle(rng, c, 0.01);
        s.tri(a, b, d);
    }
    s
}

/// A `k x k` grid of unit quads (two triangles each, shared vertices) in the plane z = 0.
fn flat_grid(k: u32) -> Scene {
    let mut s = Scene::default();
    for j in 0..=k {
        for i in 0..=k {
            s.p.push(Point3::new(
                i as f32 / k as f32 * 2.0 - 1.0,
                j as f32 / k as f32 * 2.0 - 1.0,
                0.0,
            ));
        }
    }
    let v = |i: u32, j: u32| j * (k + 1) + i;
    for j in 0..k {
        for i in 0..k {
            s.idx.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            s.idx.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    s
}

/// The six faces of the box `[lo, hi]`, each an `m x m` array of axis-aligned quads.
fn box_faces(s: &mut Scene, lo: Point3, hi: Point3, m: u32) {
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [lo[axis], hi[axis]] {
            for j in 0..m {
                for i in 0..m {
                    let at = |fi: u32, fj: u32| {
                        let mut p = Point3::ZERO;
                        p[axis] = side;
                        p[u] = lo[u] + (hi[u] - lo[u]) * fi as f32 / m as f32;
                        p[v] = lo[v] + (hi[v] - lo[v]) * fj as f32 / m as f32;
                        p
                    };
                    s.quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                }
            }
        }
    }
}

fn boxes(rng: &mut Rng) -> Scene {
    let mut s = Scene::default();
    box_faces(&mut s, Point3::splat(-1.0), Point3::splat(1.0), 4);
    for _ in 0..4 {
        let a = point_in(rng, -0.9, 0.9);
        let b = point_in(rng, -0.9, 0.9);
        box_faces(&mut s, a.min(b), a.max(b), 2);
    }
    s
}

/// A UV sphere of `lat x lon` quads (shared vertices: a closed mesh).
fn sphere(s: &mut Scene, c: Point3, r: f32, lat: u32, lon: u32) {
    let base = s.p.len() as u32;
    for i in 0..=lat {
        let theta = std::f32::consts::PI * i as f32 / lat as f32;
        for j in 0..lon {
            let phi = 2.0 * std::f32::consts::PI * j as f32 / lon as f32;
            s.p.push(Point3::new(
                c.x + r * theta.sin() * phi.cos(),
                c.y + r * theta.sin() * phi.sin(),
                c.z + r * theta.cos(),
            ));
        }
    }
    let v = |i: u32, j: u32| base + i * lon + j % lon;
    for i in 0..lat {
        for j in 0..lon {
            if i > 0 {
                s.idx.push([v(i, j), v(i + 1, j), v(i, j + 1)]);
            }
            if i + 1 < lat {
                s.idx.push([v(i, j + 1), v(i + 1, j), v(i + 1, j + 1)]);
            }
        }
    }
}

fn spheres() -> Scene {
    let mut s = Scene::default();
    sphere(&mut s, Point3::ZERO, 1.0, 12, 16);
    sphere(&mut s, Point3::new(0.3, 0.2, -0.1), 0.4, 6, 8);
    sphere(&mut s, Point3::new(1.5, 0.0, 0.0), 0.3, 6, 8);
    s
}

// ---------------------------------------------------------------------------------------
// Rays
// ---------------------------------------------------------------------------------------

/// The axis-aligned bounds of the finite vertices of a scene.
fn scene_box(s: &Scene) -> (Point3, Point3) {
    let mut lo = Point3::splat(f32::INFINITY);
    let mut hi = Point3::splat(f32::NEG_INFINITY);
    for &p in s.p.iter().filter(|p| p.is_finite()) {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (lo, hi)
}

fn point_in_box(rng: &mut Rng, lo: Point3, hi: Point3, grow: f32) -> Point3 {
    let d = hi - lo;
    let g = d * grow;
    Point3::new(
        uniform(rng, lo.x - g.x, hi.x + g.x),
        uniform(rng, lo.y - g.y, hi.y + g.y),
        uniform(rng, lo.z - g.z, hi.z + g.z),
    )
}

/// A direction with some components exactly zero: along an axis, or in an axis plane.
fn axis_dir(rng: &mut Rng) -> Vector3 {
    let sign = |rng: &mut Rng| if rng.next_u32() & 1 == 0 { 1.0 } else { -1.0 };
    let mut d = Vector3::ZERO;
    let a = (rng.next_u32() % 3) as usize;
    d[a] = sign(rng) * uniform(rng, 0.5, 2.0);
    if rng.next_u32() % 2 == 0 {
        let b = (a + 1 + (rng.next_u32() % 2) as usize) % 3;
        d[b] = sign(rng) * uniform(rng, 0.01, 2.0);
    }
    d
}

/// Random queries over scene `s`: rays aimed at the scene, rays from inside, axis-parallel
/// rays (some lying exactly in the planes of a vertex), with random intervals for a third.
fn queries(rng: &mut Rng, s: &Scene, count: usize) -> Vec<RayQuery> {
    let (lo, hi) = scene_box(s);
    let finite: Vec<Point3> = s.p.iter().copied().filter(|p| p.is_finite()).collect();
    (0..count)
        .map(|i| {
            let ray = match i % 4 {
                0 => {
                    // Aimed at a random point of a random triangle (or of the box).
                    let o = point_in_box(rng, lo, hi, 1.0);
                    let target = match s.idx.get(rng.next_u32() as usize % s.idx.len().max(1)) {
                        Some(&[a, b, c]) if rng.next_u32() % 4 != 0 => {
                            let (u, v) = (rng.uniform_f32(), rng.uniform_f32());
                            let (u, v) = if u + v > 1.0 {
                                (1.0 - u, 1.0 - v)
                            } else {
                                (u, v)
                            };
                            let (a, b, c) = (s.p[a as usize], s.p[b as usize], s.p[c as usize]);
                            a + (b - a) * u + (c - a) * v
                        }
                        _ => point_in_box(rng, lo, hi, 0.0),
                    };
                    let target = if target.is_finite() {
                        target
                    } else {
                        point_in_box(rng, lo, hi, 0.0)
                    };
                    let d = target - o;
                    let d = if d.length_squared() > 0.0 {
                        d
                    } else {
                        Vector3::new(0.0, 0.0, 1.0)
                    };
                    Ray::new(o, d)
                }
                1 => Ray::new(point_in_box(rng, lo, hi, 0.0), unit_vector(rng) * 3.0),
                2 => {
                    let d = axis_dir(rng);
                    let mut o = point_in_box(rng, lo, hi, 0.2);
                    if rng.next_u32() % 2 == 0 && !finite.is_empty() {
                        // In the planes of a vertex, along the axes the ray is parallel to.
                        let v = finite[rng.next_u32() as usize % finite.len()];
                        for a in 0..3 {
                            if d[a] == 0.0 {
                                o[a] = v[a];
                            }
                        }
                    }
                    Ray::new(o, d)
                }
                _ => Ray::new(point_in_box(rng, lo, hi, 0.5), unit_vector(rng) * 0.7),
            };
            if i % 3 == 2 {
                let t_min = if rng.next_u32() % 2 == 0 {
                    0.0
                } else {
                    uniform(rng, -0.5, 1.5)
                };
                let t_max = if rng.next_u32() % 4 == 0 {
                    f32::INFINITY
                } else {
                    t_min + uniform(rng, 0.0, 2.0)
                };
                RayQuery::with_range(ray, t_min, t_max)
            } else {
                RayQuery::new(ray)
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Comparison with brute force
// ---------------------------------------------------------------------------------------

/// Why `got` (from an accelerator) disagrees with `want` (brute force's closest hit), if it
/// does: the same primitive must give the same hit; a different one must be a tie, hit at
/// the reported `t`.
fn closest_mismatch<P: Primitives>(
    prims: &P,
    q: &RayQuery,
    got: Option<Hit>,
    want: Option<Hit>,
) -> Option<String> {
    match (got, want) {
        (None, None) => None,
        (Some(g), Some(w)) if g.prim == w.prim => {
            (g != w).then(|| format!("same primitive, different hit: {g:?} vs {w:?}"))
        }
        (Some(g), Some(w)) => {
            let tol = 1e-5 * w.t.abs().max(1e-3);
            if (g.t - w.t).abs() > tol {
                return Some(format!("different t: {g:?} vs {w:?}"));
            }
            let again = PreparedRay::new(q.ray)
                .and_then(|r| prims.intersect(g.prim as usize, &r, q.t_min, q.t_max));
            (again.map(|h| h.t) != Some(g.t))
                .then(|| format!("tie not confirmed: {g:?} vs {w:?}, re-test {again:?}"))
        }
        (g, w) => Some(format!("{g:?} vs {w:?}")),
    }
}

/// Why an any-hit answer is wrong, if it is: it must exist iff the closest does, lie in the
/// interval, and be a genuine hit of its primitive.
fn any_mismatch<P: Primitives>(
    prims: &P,
    q: &RayQuery,
    got: Option<Hit>,
    closest: Option<Hit>,
) -> Option<String> {
    match (got, closest) {
        (None, None) => None,
        (Some(g), Some(_)) => {
            if !(q.t_min <= g.t && g.t <= q.t_max) {
                return Some(format!("any hit {g:?} outside [{}, {}]", q.t_min, q.t_max));
            }
            let again = PreparedRay::new(q.ray)
                .and_then(|r| prims.intersect(g.prim as usize, &r, q.t_min, q.t_max));
            (again.map(|h| (h.t, h.u, h.v)) != Some((g.t, g.u, g.v)))
                .then(|| format!("any hit {g:?} not confirmed: {again:?}"))
        }
        (g, c) => Some(format!("any hit {g:?}, closest {c:?}")),
    }
}

/// Checks `accel` against the brute-force answers `want` for `qs`; panics listing the first
/// few mismatches.
fn check_accel<P: Primitives>(
    name: &str,
    scene: &str,
    prims: &P,
    accel: &dyn Accel,
    qs: &[RayQuery],
    want: &[Option<Hit>],
) {
    let got = accel.closest_hits(qs);
    let any = accel.any_hits(qs);
    let mut errors = Vec::new();
    for (i, q) in qs.iter().enumerate() {
        if let Some(e) = closest_mismatch(prims, q, got[i], want[i]) {
            errors.push(format!("closest #{i} {q:?}: {e}"));
        }
        if let Some(e) = any_mismatch(prims, q, any[i], want[i]) {
            errors.push(format!("any #{i} {q:?}: {e}"));
        }
    }
    assert!(
        errors.is_empty(),
        "{name} on {scene}: {} mismatches of {} rays, first:\n{}",
        errors.len(),
        qs.len(),
        errors[..errors.len().min(8)].join("\n")
    );
}

/// Builds the three accelerators over `s` and checks each against brute force on `rays`
/// random queries; checks the statistics that must hold for any build.
fn check_scene(scene: &str, s: &Scene, rays: usize, seed: u64) {
    let prims = s.triangles();
    let brute = BruteForce::build(prims);
    let mut rng = Rng::new(seed, 1);
    let qs = queries(&mut rng, s, rays);
    let want = brute.closest_hits(&qs);
    let hits = want.iter().filter(|h| h.is_some()).count();
    assert!(
        hits * 10 >= rays,
        "{scene}: only {hits} of {rays} rays hit: a weak test"
    );

    let grid = Grid::build(prims, &GridOptions::default()).expect("grid builds");
    let octree = Octree::build(prims, &OctreeOptions::default()).expect("octree builds");
    let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("kd-tree builds");
    let n = brute.stats().primitives;
    for (name, accel) in [
        ("grid", &grid as &dyn Accel),
        ("octree", &octree),
        ("kdtree", &kd),
    ] {
        let st = accel.stats();
        assert_eq!(st.primitives, n, "{name} on {scene}: hittable count");
        assert!(st.references >= n, "{name} on {scene}: {st:?}");
        assert!(
            st.max_leaf_size <= st.references,
            "{name} on {scene}: {st:?}"
        );
        assert!(
            st.leaves <= st.nodes && st.memory_bytes > 0,
            "{name} on {scene}: {st:?}"
        );
        check_accel(name, scene, &prims, accel, &qs, &want);
    }
}

const RAYS: usize = 20_000;

#[test]
fn uniform_soup_agrees_with_brute_force() {
    let mut rng = Rng::new(1, 0);
    check_scene(
        "uniform soup",
        &uniform_soup(&mut rng, 400).with_unhittable(),
        RAYS,
        11,
    );
}

#[test]
fn clustered_soup_agrees_with_brute_force() {
    let mut rng = Rng::new(2, 0);
    check_scene(
        "clustered",
        &clustered(&mut rng, 400).with_unhittable(),
        RAYS,
        12,
    );
}

#[test]
fn long_thin_triangles_agree_with_brute_force() {
    let mut rng = Rng::new(3, 0);
    check_scene("long thin", &long_thin(&mut rng, 150), RAYS, 13);
}

#[test]
fn huge_triangle_over_tiny_ones_agrees_with_brute_force() {
    let mut rng = Rng::new(4, 0);
    check_scene("huge over tiny", &huge_over_tiny(&mut rng, 400), RAYS, 14);
}

#[test]
fn flat_grid_in_z0_agrees_with_brute_force() {
    check_scene("flat grid", &flat_grid(14).with_unhittable(), RAYS, 15);
}

#[test]
fn axis_aligned_box_faces_agree_with_brute_force() {
    let mut rng = Rng::new(6, 0);
    check_scene("box faces", &boxes(&mut rng), RAYS, 16);
}

#[test]
fn tessellated_spheres_agree_with_brute_force() {
    check_scene("spheres", &spheres(), RAYS, 17);
}

#[test]
fn a_scene_far_from_the_origin_agrees_with_brute_force() {
    // Coordinates around 1e4 carry rounding errors of 1e-3, a good part of a cell.
    let mut rng = Rng::new(7, 0);
    let mut s = uniform_soup(&mut rng, 300);
    let mut b = Scene::default();
    box_faces(&mut b, Point3::splat(-0.5), Point3::splat(0.5), 3);
    let base = s.p.len() as u32;
    s.p.extend(b.p);
    s.idx.extend(b.idx.iter().map(|t| t.map(|i| i + base)));
    let shift = Vector3::new(1.0e4, -2.5e4, 3.0e3);
    for p in &mut s.p {
        *p += shift;
    }
    check_scene("far from the origin", &s, 8000, 18);
}

#[test]
fn huge_coordinates_do_not_break_builds_or_queries() {
    let mut rng = Rng::new(10, 0);
    let mut s = uniform_soup(&mut rng, 200);
    s.tri(
        Point3::new(-3e38, -3e38, 0.0),
        Point3::new(3e38, -3e38, 1.0),
        Point3::new(0.0, 3e38, -1.0),
    );
    s.tri(
        Point3::new(1e30, 1e30, 1e30),
        Point3::new(1e30, 2e30, 1e30),
        Point3::new(2e30, 1e30, 1e30),
    );
    let prims = s.triangles();
    let brute = BruteForce::build(prims);
    let grid = Grid::build(prims, &GridOptions::default()).expect("builds");
    let octree = Octree::build(prims, &OctreeOptions::default()).expect("builds");
    let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("builds");
    let qs: Vec<RayQuery> = (0..2000)
        .map(|i| {
            let o = point_in(&mut rng, -2.0, 2.0);
            let d = if i % 2 == 0 {
                unit_vector(&mut rng)
            } else {
                axis_dir(&mut rng)
            };
            RayQuery::new(Ray::new(o, d))
        })
        .collect();
    let want = brute.closest_hits(&qs);
    // No panic and no hang; where the answers differ it is only by rounding at 1e38,
    // so only the small triangles (hit within 10 units) are compared exactly.
    for accel in [&grid as &dyn Accel, &octree, &kd] {
        let got = accel.closest_hits(&qs);
        let any = accel.any_hits(&qs);
        for i in 0..qs.len() {
            assert_eq!(any[i].is_some(), want[i].is_some(), "{:?}", qs[i]);
            if want[i].is_some_and(|w| w.prim < 200) {
                assert!(
                    closest_mismatch(&prims, &qs[i], got[i], want[i]).is_none(),
                    "{:?}: {:?} vs {:?}",
                    qs[i],
                    got[i],
                    want[i]
                );
            }
        }
    }
}

#[test]
fn rays_from_inside_a_closed_sphere_always_hit() {
    let mut s = Scene::default();
    sphere(&mut s, Point3::new(0.1, -0.2, 0.3), 2.0, 20, 24);
    let prims = s.triangles();
    let grid = Grid::build(prims, &GridOptions::default()).expect("builds");
    let octree = Octree::build(prims, &OctreeOptions::default()).expect("builds");
    let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("builds");
    let mut rng = Rng::new(8, 0);
    for _ in 0..5000 {
        let o = Point3::new(0.1, -0.2, 0.3) + unit_vector(&mut rng) * (1.5 * rng.uniform_f32());
        let d = if rng.next_u32() % 3 == 0 {
            axis_dir(&mut rng)
        } else {
            unit_vector(&mut rng)
        };
        let q = RayQuery::new(Ray::new(o, d));
        for accel in [&grid as &dyn Accel, &octree, &kd] {
            assert!(accel.closest_hit(&q).is_some(), "{q:?} escaped");
            assert!(accel.occluded(&q), "{q:?} escaped");
        }
    }
}

#[test]
fn invalid_queries_miss() {
    let mut rng = Rng::new(9, 0);
    let s = uniform_soup(&mut rng, 100);
    let prims = s.triangles();
    let grid = Grid::build(prims, &GridOptions::default()).expect("builds");
    let octree = Octree::build(prims, &OctreeOptions::default()).expect("builds");
    let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("builds");
    let o = Point3::new(0.0, 0.0, -3.0);
    let d = Vector3::new(0.0, 0.0, 1.0);
    let bad = [
        RayQuery::new(Ray::new(o, Vector3::ZERO)),
        RayQuery::new(Ray::new(o, Vector3::new(f32::NAN, 0.0, 1.0))),
        RayQuery::new(Ray::new(o, Vector3::new(f32::INFINITY, 0.0, 1.0))),
        RayQuery::new(Ray::new(Point3::new(f32::NAN, 0.0, 0.0), d)),
        RayQuery::new(Ray::new(Point3::new(0.0, f32::INFINITY, 0.0), d)),
        RayQuery::new(Ray::new(o, Vector3::new(0.0, 0.0, 1e-40))),
        RayQuery::with_range(Ray::new(o, d), 2.0, 1.0),
        RayQuery::with_range(Ray::new(o, d), f32::NAN, 1.0),
        RayQuery::with_range(Ray::new(o, d), 0.0, f32::NAN),
    ];
    for q in &bad {
        for accel in [&grid as &dyn Accel, &octree, &kd] {
            assert!(accel.closest_hit(q).is_none(), "{q:?}");
            assert!(accel.any_hit(q).is_none(), "{q:?}");
        }
    }
    // Extreme but valid queries do not panic, and agree with brute force.
    let brute = BruteForce::build(prims);
    let extreme = [
        RayQuery::new(Ray::new(Point3::splat(-3e38), Vector3::splat(1.0))),
        RayQuery::new(Ray::new(o, Vector3::new(1e-30, 1e-30, 1e30))),
        RayQuery::new(Ray::new(o, Vector3::new(3e38, 3e38, 3e38))),
        RayQuery::with_range(Ray::new(o, d), f32::NEG_INFINITY, f32::INFINITY),
        RayQuery::with_range(Ray::new(o, d), -1e30, 1e30),
        RayQuery::with_range(Ray::new(o, d), 3.0, 3.0),
    ];
    for q in &extreme {
        let want = brute.closest_hit(q);
        for accel in [&grid as &dyn Accel, &octree, &kd] {
            let got = accel.closest_hit(q);
            assert!(
                closest_mismatch(&prims, q, got, want).is_none(),
                "{q:?}: {got:?} vs {want:?}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// Hostile builds
// ---------------------------------------------------------------------------------------

/// The reference caps of the default options.
fn grid_cap(n: usize) -> usize {
    let o = GridOptions::default();
    (o.refs_per_prim * n + o.refs_extra).min(u32::MAX as usize)
}

fn octree_cap(n: usize) -> usize {
    let o = OctreeOptions::default();
    (o.refs_per_prim * n + o.refs_extra).min(u32::MAX as usize)
}

fn kd_cap(n: usize) -> usize {
    let o = KdTreeOptions::default();
    (o.refs_per_prim * n + o.refs_extra).min(u32::MAX as usize)
}

/// Builds all three over `s` with default options, checks depth and reference bounds, and
/// compares `rays` random queries with brute force.
fn check_hostile(scene: &str, s: &Scene, rays: usize) {
    let prims = s.triangles();
    let brute = BruteForce::build(prims);
    let n = brute.stats().primitives;
    let grid = Grid::build(prims, &GridOptions::default()).expect("grid builds");
    let octree = Octree::build(prims, &OctreeOptions::default()).expect("octree builds");
    let kd_opts = KdTreeOptions::default();
    let kd = KdTree::build(prims, &kd_opts).expect("kd-tree builds");
    let gs = grid.stats();
    assert!(gs.references <= grid_cap(n), "grid on {scene}: {gs:?}");
    assert!(
        gs.nodes <= GridOptions::default().max_cells,
        "grid on {scene}: {gs:?}"
    );
    let os = octree.stats();
    assert!(os.references <= octree_cap(n), "octree on {scene}: {os:?}");
    assert!(
        os.max_depth <= OctreeOptions::default().max_depth,
        "octree on {scene}: {os:?}"
    );
    let ks = kd.stats();
    assert!(ks.references <= kd_cap(n), "kdtree on {scene}: {ks:?}");
    assert!(
        ks.max_depth <= kd_opts.depth_bound(n),
        "kdtree on {scene}: {ks:?}"
    );
    for st in [gs, os, ks] {
        assert_eq!(st.primitives, n, "{scene}");
        // Memory is what the structure holds: bounded by the references and nodes.
        assert!(
            st.memory_bytes <= 64 * (st.references + st.nodes) + 4096,
            "{scene}: {st:?}"
        );
    }
    let mut rng = Rng::new(99, 3);
    let qs = queries(&mut rng, s, rays);
    let want = brute.closest_hits(&qs);
    for (name, accel) in [
        ("grid", &grid as &dyn Accel),
        ("octree", &octree),
        ("kdtree", &kd),
    ] {
        check_accel(name, scene, &prims, accel, &qs, &want);
    }
}

#[test]
fn hostile_copies_of_one_triangle() {
    let s = Scene {
        p: vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.2, 0.1),
            Point3::new(0.3, 1.0, 0.5),
        ],
        idx: vec![[0, 1, 2]; 100_000],
    };
    check_hostile("100k copies", &s, 16);
}

#[test]
fn hostile_centroids_on_one_point() {
    let mut rng = Rng::new(21, 0);
    let mut s = Scene::default();
    for _ in 0..5000 {
        // Centroid exactly... up to rounding: v2 = -(v0 + v1).
        let size = 10.0f32.powf(uniform(&mut rng, -3.0, 0.0));
        let a = unit_vector(&mut rng) * size;
        let b = unit_vector(&mut rng) * size;
        let c = -(a + b);
        s.tri(Point3::ZERO + a, Point3::ZERO + b, Point3::ZERO + c);
    }
    check_hostile("centroids on one point", &s, 1000);
}

#[test]
fn hostile_all_in_one_plane() {
    let mut rng = Rng::new(22, 0);
    let mut s = Scene::default();
    for _ in 0..5000 {
        let c = Point3::new(
            uniform(&mut rng, -1.0, 1.0),
            uniform(&mut rng, -1.0, 1.0),
            0.5,
        );
        let size = 10.0f32.powf(uniform(&mut rng, -3.0, 0.0));
        let mut v = [Point3::ZERO; 3];
        for p in &mut v {
            let phi = uniform(&mut rng, 0.0, 6.3);
            *p = Point3::new(c.x + size * phi.cos(), c.y + size * phi.sin(), 0.5);
        }
        s.tri(v[0], v[1], v[2]);
    }
    check_hostile("one plane", &s, 1000);
}

#[test]
fn hostile_huge_triangle_over_10k_tiny() {
    let mut rng = Rng::new(23, 0);
    check_hostile("huge over 10k tiny", &huge_over_tiny(&mut rng, 10_000), 500);
}

#[test]
fn hostile_unhittable_mixed_in() {
    let mut rng = Rng::new(24, 0);
    let mut s = uniform_soup(&mut rng, 300);
    for _ in 0..50 {
        s = s.with_unhittable();
    }
    let n_all = s.idx.len();
    let prims = s.triangles();
    let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("builds");
    // The NaN and infinite ones are skipped; the zero-area ones are kept (finite bounds)
    // but never hit.
    assert_eq!(kd.stats().primitives, n_all - 100);
    check_hostile("unhittable mixed in", &s, 2000);
}

#[test]
fn hostile_empty_and_all_unhittable_sets() {
    let empty = Scene::default();
    let mut nan = Scene::default();
    for _ in 0..10 {
        nan.tri(
            Point3::new(f32::NAN, 0.0, 0.0),
            Point3::ZERO,
            Point3::new(0.0, 1.0, 0.0),
        );
    }
    for s in [&empty, &nan] {
        let prims = s.triangles();
        let grid = Grid::build(prims, &GridOptions::default()).expect("builds");
        let octree = Octree::build(prims, &OctreeOptions::default()).expect("builds");
        let kd = KdTree::build(prims, &KdTreeOptions::default()).expect("builds");
        let mut rng = Rng::new(25, 0);
        for accel in [&grid as &dyn Accel, &octree, &kd] {
            let st = accel.stats();
            assert_eq!(
                (
                    st.memory_bytes,
                    st.nodes,
                    st.leaves,
                    st.max_depth,
                    st.primitives,
                    st.references,
                    st.max_leaf_size
                ),
                (0, 0, 0, 0, 0, 0, 0)
            );
            for _ in 0..100 {
                let q = RayQuery::new(Ray::new(
                    point_in(&mut rng, -1.0, 1.0),
                    unit_vector(&mut rng),
                ));
                assert!(accel.closest_hit(&q).is_none() && accel.any_hit(&q).is_none());
            }
        }
    }
}

#[test]
fn hostile_grid_resolution_over_the_caps() {
    let mut rng = Rng::new(26, 0);
    let s = huge_over_tiny(&mut rng, 2000);
    let prims = s.triangles();
    // The heuristic asks for 2000 * 1000 cells; the cap allows 5000.
    let opts = GridOptions {
        density: 1000.0,
        max_cells: 5000,
        ..GridOptions::default()
    };
    let grid = Grid::build(prims, &opts).expect("builds");
    assert!(grid.stats().nodes <= 5000, "{:?}", grid.stats());
    assert!(grid.stats().nodes >= 1000, "{:?}", grid.stats());
    // References capped at exactly n: only a 1 x 1 x 1 grid fits, since the huge triangle
    // overlaps every cell.
    let n = prims.len();
    let opts = GridOptions {
        refs_per_prim: 1,
        refs_extra: 0,
        ..GridOptions::default()
    };
    let grid = Grid::build(prims, &opts).expect("builds");
    assert!(grid.stats().references <= n, "{:?}", grid.stats());
    // A modest cap: some resolution between.
    let opts = GridOptions {
        density: 50.0,
        refs_per_prim: 2,
        refs_extra: 0,
        ..GridOptions::default()
    };
    let grid = Grid::build(prims, &opts).expect("builds");
    assert!(grid.stats().references <= 2 * n, "{:?}", grid.stats());
    assert!(grid.stats().nodes > 1, "{:?}", grid.stats());
    let brute = BruteForce::build(prims);
    let qs = queries(&mut rng, &s, 2000);
    let want = brute.closest_hits(&qs);
    check_accel("capped grid", "huge over tiny", &prims, &grid, &qs, &want);
}

#[test]
fn hostile_octree_and_kdtree_with_tight_caps_and_depths() {
    let mut rng = Rng::new(27, 0);
    let s = long_thin(&mut rng, 2000);
    let prims = s.triangles();
    let n = prims.len();
    let brute = BruteForce::build(prims);
    let qs = queries(&mut rng, &s, 1000);
    let want = brute.closest_hits(&qs);
    for depth in [0, 1, 3, 24] {
        let opts = OctreeOptions {
            max_depth: depth,
            max_leaf: 1,
            refs_per_prim: 2,
            refs_extra: 0,
        };
        let tree = Octree::build(prims, &opts).expect("builds");
        assert!(tree.stats().max_depth <= depth);
        assert!(tree.stats().references <= 2 * n, "{:?}", tree.stats());
        check_accel("octree", "long thin, capped", &prims, &tree, &qs, &want);
    }
    for depth in [0, 1, 5, 63] {
        let opts = KdTreeOptions {
            max_depth: Some(depth),
            refs_per_prim: 2,
            refs_extra: 0,
            ..KdTreeOptions::default()
        };
        let tree = KdTree::build(prims, &opts).expect("builds");
        assert!(tree.stats().max_depth <= depth);
        assert!(tree.stats().references <= 2 * n, "{:?}", tree.stats());
        check_accel("kdtree", "long thin, capped", &prims, &tree, &qs, &want);
    }
}

// ---------------------------------------------------------------------------------------
// Property tests
// ---------------------------------------------------------------------------------------

/// A coordinate: often on a coarse lattice (so that primitives share planes, edges and
/// vertices with each other and with axis-parallel rays), otherwise arbitrary.
fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![(-4i32..=4).prop_map(|i| i as f32 * 0.25), -1.0f32..1.0,]
}

fn point() -> impl Strategy<Value = Point3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| Point3::new(x, y, z))
}

fn direction() -> impl Strategy<Value = Vector3> {
    let c = prop_oneof![Just(0.0f32), Just(1.0), Just(-1.0), -1.0f32..1.0];
    (c.clone(), c.clone(), c).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn small_random_scenes_agree_with_brute_force(
        tris in prop::collection::vec((point(), point(), point()), 0..24),
        rays in prop::collection::vec((point(), direction(), -1.0f32..1.0, 0.0f32..4.0), 1..24),
        max_leaf in 1usize..4,
    ) {
        let mut s = Scene::default();
        for (a, b, c) in tris {
            s.tri(a, b, c);
        }
        let prims = s.triangles();
        let brute = BruteForce::build(prims);
        let grid = Grid::build(prims, &GridOptions::default()).expect("builds");
        let octree = Octree::build(prims, &OctreeOptions { max_leaf, ..OctreeOptions::default() })
            .expect("builds");
        let kd = KdTree::build(prims, &KdTreeOptions { max_leaf, ..KdTreeOptions::default() })
            .expect("builds");
        for (o, d, t0, len) in rays {
            for q in [
                RayQuery::new(Ray::new(o, d)),
                RayQuery::with_range(Ray::new(o, d), t0, t0 + len),
            ] {
                let want = brute.closest_hit(&q);
                for (name, accel) in [("grid", &grid as &dyn Accel), ("octree", &octree), ("kdtree", &kd)] {
                    let got = accel.closest_hit(&q);
                    let e = closest_mismatch(&prims, &q, got, want);
                    prop_assert!(e.is_none(), "{} {:?}: {:?}", name, q, e);
                    let any = accel.any_hit(&q);
                    let e = any_mismatch(&prims, &q, any, want);
                    prop_assert!(e.is_none(), "{} {:?}: {:?}", name, q, e);
                }
            }
        }
    }
}
