//! Secondary rays never re-hit their own surface: hit a surface with a random ray,
//! reconstruct the surface there, spawn a ray with [`spawn_ray`] (offset by the hit point's
//! rounding-error bound, pbrt-v4 section 6.8.6), and check that it does not hit the same
//! surface again at `t > 0`. Random triangles (unit scale, huge and tiny coordinates, long
//! thin ones, ground planes at zero) and spheres; and a fixed epsilon, for contrast, failing
//! at both ends of the scale where the error bound does not.

#![allow(clippy::print_stderr)]

use luxel_accel::intersect::{
    intersect_box, intersect_sphere, intersect_triangle, triangle_surface,
};
use luxel_accel::{spawn_ray, PreparedRay, Ray, Shape, SurfaceHit};
use luxel_math::{Bounds3, Normal3, Point3, Point3d, Rng, Vector3, Vector3d};
use proptest::prelude::*;

const INF: f32 = f32::INFINITY;

/// Uniform in `[-1, 1)`.
fn signed(rng: &mut Rng) -> f64 {
    rng.uniform_f64() * 2.0 - 1.0
}

/// A uniform direction (f64).
fn unit(rng: &mut Rng) -> Vector3d {
    let z = signed(rng);
    let phi = std::f64::consts::TAU * rng.uniform_f64();
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vector3d::new(s * phi.cos(), s * phi.sin(), z)
}

/// `10^x` for `x` uniform in `[lo, hi)`.
fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(lo + (hi - lo) * rng.uniform_f64())
}

/// A random direction on the side `side` (`+1` or `-1`) of the normal `n`.
fn direction_on_side(rng: &mut Rng, n: Normal3, side: f32) -> Vector3 {
    let w = unit(rng).as_f32();
    if w.dot_normal(n) * side < 0.0 {
        -w
    } else {
        w
    }
}

/// The kinds of random triangle.
#[derive(Clone, Copy, Debug)]
enum Family {
    /// Coordinates up to 10, edges about 1.
    Unit,
    /// Centred 1e4 to 1e6 from the origin, edges 1e-2 to 1e2 times smaller than that.
    Huge,
    /// Coordinates about 1e-4, edges 1e-6 to 1e-4.
    Tiny,
    /// Two far vertices and a third close to their segment (aspect 1e2 to 1e4).
    Thin,
    /// Lying in a coordinate plane through zero (a ground plane `y = 0`): the coordinate is
    /// exact, so its error bound is zero.
    Ground,
}

const FAMILIES: [Family; 5] = [
    Family::Unit,
    Family::Huge,
    Family::Tiny,
    Family::Thin,
    Family::Ground,
];

fn random_triangle(rng: &mut Rng, family: Family) -> [Point3d; 3] {
    let around = |rng: &mut Rng, c: Point3d, s: f64| -> [Point3d; 3] {
        [c + unit(rng) * s, c + unit(rng) * s, c + unit(rng) * s]
    };
    match family {
        Family::Unit => {
            let c = Point3d::new(signed(rng), signed(rng), signed(rng)) * 10.0;
            around(rng, c, 1.0)
        }
        Family::Huge => {
            let m = log_uniform(rng, 4.0, 6.0);
            let c = Point3d::ORIGIN + unit(rng) * m;
            let size = m * log_uniform(rng, -4.0, -2.0);
            around(rng, c, size)
        }
        Family::Tiny => {
            let c = Point3d::ORIGIN + unit(rng) * 1e-4;
            let size = log_uniform(rng, -6.0, -4.0);
            around(rng, c, size)
        }
        Family::Thin => {
            let c = Point3d::new(signed(rng), signed(rng), signed(rng)) * 100.0;
            let len = log_uniform(rng, 0.0, 3.0);
            let axis = unit(rng);
            let a = c - axis * (0.5 * len);
            let b = c + axis * (0.5 * len);
            let width = len * log_uniform(rng, -4.0, -2.0);
            let mid = a + (b - a) * rng.uniform_f64();
            let side = unit(rng).cross(axis);
            let side = side / side.length();
            [a, b, mid + side * width]
        }
        Family::Ground => {
            let c = Point3d::new(signed(rng), 0.0, signed(rng)) * 10.0;
            let flat = |rng: &mut Rng| Vector3d::new(signed(rng), 0.0, signed(rng));
            [c + flat(rng), c + flat(rng), c + flat(rng)]
        }
    }
}

/// The outcome of spawning rays off one surface.
#[derive(Debug, Default)]
struct Tally {
    surfaces: u32,
    spawned: u32,
    /// Re-hits at `t > 0`.
    rehits: u32,
    /// Re-hits at exactly `t = 0`.
    at_zero: u32,
}

/// Random rays onto random triangles of `family`; for each hit, one ray spawned to each side.
fn triangle_cases(family: Family, n: u32, seed: u64) -> Tally {
    let mut rng = Rng::new(seed, family as u64);
    let mut tally = Tally::default();
    while tally.surfaces < n {
        let tri64 = random_triangle(&mut rng, family);
        let [a, b, c] = tri64.map(Point3d::as_f32);
        if triangle_surface(a, b, c, [1.0 / 3.0; 3]).is_none() {
            continue;
        }
        // A point of the triangle (uniform, by the square-root warp) and a ray onto it from
        // a distance of a few triangle sizes.
        let (r1, r2) = (rng.uniform_f64().sqrt(), rng.uniform_f64());
        let bary = [1.0 - r1, r1 * (1.0 - r2), r1 * r2];
        let [pa, pb, pc] = [a, b, c].map(Point3::as_f64);
        let target = Point3d::new(
            bary[0] * pa.x + bary[1] * pb.x + bary[2] * pc.x,
            bary[0] * pa.y + bary[1] * pb.y + bary[2] * pc.y,
            bary[0] * pa.z + bary[1] * pb.z + bary[2] * pc.z,
        );
        let size = (pb - pa).length().max((pc - pa).length());
        let o = (target + unit(&mut rng) * (size * (1.0 + 4.0 * rng.uniform_f64()))).as_f32();
        let Some(ray) = PreparedRay::new(Ray::new(o, (target - o.as_f64()).as_f32())) else {
            continue;
        };
        let Some(hit) = intersect_triangle(&ray, a, b, c, 0.0, INF) else {
            continue; // grazed an edge
        };
        let surface = triangle_surface(a, b, c, [hit.b0, hit.b1, hit.b2])
            .expect("non-degenerate triangle has a surface");
        tally.surfaces += 1;
        for side in [1.0, -1.0] {
            let w = direction_on_side(&mut rng, surface.normal, side);
            let spawned = spawn_ray(&surface, w);
            tally.spawned += 1;
            let Some(r) = PreparedRay::new(spawned) else {
                continue;
            };
            if let Some(again) = intersect_triangle(&r, a, b, c, 0.0, INF) {
                if again.t > 0.0 {
                    tally.rehits += 1;
                    if tally.rehits <= 3 {
                        eprintln!(
                            "{family:?}: re-hit at t = {:e}: {:?}, {surface:?}, w = {w:?}",
                            again.t,
                            [a, b, c]
                        );
                    }
                } else {
                    tally.at_zero += 1;
                }
            }
        }
    }
    tally
}

#[test]
fn spawned_rays_never_rehit_their_triangle() {
    let mut total = 0;
    for family in FAMILIES {
        let tally = triangle_cases(family, 12_000, 1);
        eprintln!("{family:?}: {tally:?}");
        total += tally.spawned;
        assert_eq!(tally.rehits, 0, "{family:?}: {tally:?}");
        assert_eq!(tally.at_zero, 0, "{family:?}: {tally:?}");
    }
    assert!(total >= 100_000, "{total}");
}

/// Random spheres: unit scale, huge (centre 1e4 to 1e6 away, radius 1e-3 to 1 of that) and
/// tiny (radius 1e-6 to 1e-4 near 1e-4).
fn random_sphere(rng: &mut Rng, kind: u32) -> (Point3, f32) {
    let (c, r) = match kind % 3 {
        0 => (
            Point3d::ORIGIN + unit(rng) * (10.0 * rng.uniform_f64()),
            log_uniform(rng, -1.0, 1.0),
        ),
        1 => {
            let m = log_uniform(rng, 4.0, 6.0);
            (
                Point3d::ORIGIN + unit(rng) * m,
                m * log_uniform(rng, -3.0, 0.0),
            )
        }
        _ => (
            Point3d::ORIGIN + unit(rng) * 1e-4,
            log_uniform(rng, -6.0, -4.0),
        ),
    };
    #[allow(clippy::cast_possible_truncation)]
    (c.as_f32(), r as f32)
}

#[test]
fn spawned_rays_leave_spheres_outward_and_cross_them_inward() {
    let mut rng = Rng::new(2, 0);
    let (mut cases, mut outward_rehits, mut inward_misses, mut chords) =
        (0_u32, 0_u32, 0_u32, 0_u32);
    while cases < 40_000 {
        let (c, r) = random_sphere(&mut rng, cases);
        let (c64, r64) = (c.as_f64(), f64::from(r));
        // A ray from outside onto a random point of the sphere's near side.
        let on = c64 + unit(&mut rng) * r64;
        let o = (on + unit(&mut rng) * (r64 * (0.5 + 3.0 * rng.uniform_f64()))).as_f32();
        if (o.as_f64() - c64).length() <= r64 * 1.01 {
            continue;
        }
        let ray = Ray::new(o, (on - o.as_f64()).as_f32());
        let Some(hit) = intersect_sphere(&ray, c, r, 0.0, INF) else {
            continue;
        };
        let surface: SurfaceHit = hit.surface;
        cases += 1;
        // Outward: never the same sphere again.
        let w = direction_on_side(&mut rng, surface.normal, 1.0);
        if intersect_sphere(&spawn_ray(&surface, w), c, r, 0.0, INF).is_some() {
            outward_rehits += 1;
        }
        // Inward: the far side, after the chord 2 r cos(theta).
        let w = direction_on_side(&mut rng, surface.normal, -1.0);
        let spawned = spawn_ray(&surface, w);
        let Some(far) = intersect_sphere(&spawned, c, r, 0.0, INF) else {
            inward_misses += 1;
            continue;
        };
        let w64 = w.as_f64();
        let n64 = (surface.point.as_f64() - c64) / r64;
        let cos = -w64.dot(n64) / w64.length();
        let chord = 2.0 * r64 * cos;
        let travelled = f64::from(far.t) * w64.length();
        // The origin moved off the point by `shift`, which changes the chord by at most
        // about shift / cos; the rest is rounding of t and of the point.
        let shift = (spawned.origin.as_f64() - surface.point.as_f64()).length();
        let tol = 4.0 * shift / cos.max(1e-3) + 1e-5 * r64;
        assert!(
            (travelled - chord).abs() <= tol,
            "chord {chord} vs {travelled} (cos {cos}, shift {shift}, r {r}, c {c:?})"
        );
        if cos > 0.05 {
            chords += 1;
            // Well away from tangency the chord is resolved to 1e-3 of the radius.
            assert!((travelled - chord).abs() <= 1e-3 * r64 + 4.0 * shift / cos);
        }
    }
    eprintln!("spheres: {cases} cases, outward re-hits {outward_rehits}, inward misses {inward_misses}, {chords} chords checked");
    assert_eq!(outward_rehits, 0);
    assert_eq!(inward_misses, 0);
    assert!(chords > 30_000);
}

/// A random disk, rectangle or box (by `kind % 3`), at unit scale, around 1e4 to 1e6, or
/// around 1e-4 (by `kind / 3 % 3`).
fn random_planar_or_box(rng: &mut Rng, kind: u32) -> Option<Shape> {
    let (centre, size) = match kind / 3 % 3 {
        0 => (
            Point3d::ORIGIN + unit(rng) * (10.0 * rng.uniform_f64()),
            log_uniform(rng, -1.0, 1.0),
        ),
        1 => {
            let m = log_uniform(rng, 4.0, 6.0);
            (
                Point3d::ORIGIN + unit(rng) * m,
                m * log_uniform(rng, -3.0, -1.0),
            )
        }
        _ => (
            Point3d::ORIGIN + unit(rng) * 1e-4,
            log_uniform(rng, -6.0, -4.0),
        ),
    };
    let c = centre.as_f32();
    #[allow(clippy::cast_possible_truncation)]
    let s = size as f32;
    match kind % 3 {
        0 => {
            let n = unit(rng).as_f32();
            Shape::disk(c, Normal3::new(n.x, n.y, n.z), s).ok()
        }
        1 => Shape::rectangle(c, (unit(rng) * size).as_f32(), (unit(rng) * size).as_f32()).ok(),
        _ => {
            let half = Vector3d::new(
                rng.uniform_f64() + 0.1,
                rng.uniform_f64() + 0.1,
                rng.uniform_f64() + 0.1,
            ) * size;
            Shape::aabb(Bounds3::new(
                (centre - half).as_f32(),
                (centre + half).as_f32(),
            ))
            .ok()
        }
    }
}

#[test]
fn spawned_rays_never_rehit_disks_rectangles_or_box_faces() {
    let mut rng = Rng::new(5, 0);
    let (mut cases, mut rehits, mut same_face) = (0_u32, 0_u32, 0_u32);
    let mut kind = 0_u32;
    while cases < 30_000 {
        kind += 1;
        let Some(shape) = random_planar_or_box(&mut rng, kind) else {
            continue;
        };
        // A ray from outside the bounds toward a random point inside them.
        let b = shape.bounds();
        let (lo, hi) = (b.min.as_f64(), b.max.as_f64());
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let target = Point3d::new(
            lerp(lo.x, hi.x, rng.uniform_f64()),
            lerp(lo.y, hi.y, rng.uniform_f64()),
            lerp(lo.z, hi.z, rng.uniform_f64()),
        );
        let reach = (hi - lo).length() * 2.0;
        let o = (target + unit(&mut rng) * reach).as_f32();
        let Some(ray) = PreparedRay::new(Ray::new(o, (target - o.as_f64()).as_f32())) else {
            continue;
        };
        let Some(hit) = shape.intersect(&ray, 0.0, INF) else {
            continue;
        };
        // The surface as an accelerator reconstructs it: from (u, v) alone.
        let surface = shape
            .surface(hit.u, hit.v)
            .expect("a valid shape has a surface");
        cases += 1;
        for side in [1.0, -1.0] {
            let w = direction_on_side(&mut rng, surface.normal, side);
            let spawned = spawn_ray(&surface, w);
            match shape {
                Shape::Box(bounds) => {
                    // Outward: nothing. Inward: the exit through another face.
                    let entry = intersect_box(ray.ray(), bounds, 0.0, INF)
                        .expect("hit")
                        .face;
                    match intersect_box(&spawned, bounds, 0.0, INF) {
                        None => {}
                        Some(again) if side > 0.0 => {
                            rehits += 1;
                            eprintln!(
                                "box re-hit outward at t = {:e}, face {}",
                                again.t, again.face
                            );
                        }
                        Some(again) => same_face += u32::from(again.face == entry),
                    }
                }
                _ => {
                    if let Some(again) =
                        PreparedRay::new(spawned).and_then(|r| shape.intersect(&r, 0.0, INF))
                    {
                        rehits += 1;
                        if rehits <= 3 {
                            eprintln!(
                                "{shape:?}: re-hit at t = {:e} from {surface:?} along {w:?}",
                                again.t
                            );
                        }
                    }
                }
            }
        }
    }
    eprintln!("disks, rectangles, boxes: {cases} surfaces, re-hits {rehits}, inward box rays leaving by the face they entered {same_face}");
    assert_eq!(rehits, 0);
    assert_eq!(same_face, 0);
}

/// A ray origin offset by a fixed distance `eps` along the normal, to the side of `w`.
fn fixed_offset(s: &SurfaceHit, w: Vector3, eps: f32) -> Ray {
    let n = s.normal.to_vector();
    let sign = if w.dot(n) < 0.0 { -1.0 } else { 1.0 };
    Ray::new(s.point + n * (eps * sign), w)
}

#[test]
fn fixed_epsilon_rehits_at_large_coordinates() {
    // A tilted triangle about 1e5 from the origin, where the f32 spacing is 2^-7 = 0.0078:
    // p + 1e-4 n rounds back to p, which lies on either side of the exact plane.
    let c = Point3::new(1.0e5, -2.0e5, 1.5e5);
    let tri = [
        c + Vector3::new(0.0, 0.0, 0.0),
        c + Vector3::new(40.0, 10.0, 5.0),
        c + Vector3::new(-5.0, 30.0, 20.0),
    ];
    let mut rng = Rng::new(3, 0);
    let (mut fixed_rehits, mut bound_rehits, mut n) = (0, 0, 0);
    for _ in 0..10_000 {
        let (r1, r2) = (rng.uniform_f32().sqrt(), rng.uniform_f32());
        let b = [1.0 - r1, r1 * (1.0 - r2), r1 * r2];
        let target = Point3::new(
            b[0] * tri[0].x + b[1] * tri[1].x + b[2] * tri[2].x,
            b[0] * tri[0].y + b[1] * tri[1].y + b[2] * tri[2].y,
            b[0] * tri[0].z + b[1] * tri[1].z + b[2] * tri[2].z,
        );
        let o = target + unit(&mut rng).as_f32() * 50.0;
        let Some(ray) = PreparedRay::new(Ray::new(o, target - o)) else {
            continue;
        };
        let Some(hit) = intersect_triangle(&ray, tri[0], tri[1], tri[2], 0.0, INF) else {
            continue;
        };
        let s = triangle_surface(tri[0], tri[1], tri[2], [hit.b0, hit.b1, hit.b2]).unwrap();
        n += 1;
        // Leave on the side the ray came from (a reflection).
        let side = if (o - s.point).dot(s.normal.to_vector()) > 0.0 {
            1.0
        } else {
            -1.0
        };
        let w = direction_on_side(&mut rng, s.normal, side);
        let rehit = |r: Ray| {
            PreparedRay::new(r)
                .and_then(|r| intersect_triangle(&r, tri[0], tri[1], tri[2], 0.0, INF))
                .is_some_and(|h| h.t > 0.0)
        };
        fixed_rehits += u32::from(rehit(fixed_offset(&s, w, 1e-4)));
        bound_rehits += u32::from(rehit(spawn_ray(&s, w)));
    }
    eprintln!("at 1e5: {n} reflections, fixed epsilon 1e-4 re-hits {fixed_rehits}, error bound re-hits {bound_rehits}");
    assert_eq!(bound_rehits, 0);
    assert!(
        fixed_rehits > n / 100,
        "fixed epsilon re-hit only {fixed_rehits} of {n}"
    );
}

#[test]
fn fixed_epsilon_skips_a_close_surface_at_small_scale() {
    // Two parallel triangles 5e-6 apart near the origin at the 1e-3 scale (a thin coating
    // or a crack). A ray transmitted through the lower one must hit the upper one; a fixed
    // offset of 1e-4 starts it beyond the upper surface already.
    let lower = [
        Point3::new(0.0, 0.0, 1e-3),
        Point3::new(1e-3, 0.0, 1e-3),
        Point3::new(0.0, 1e-3, 1e-3),
    ];
    let h = 5e-6;
    let upper = [
        Point3::new(-1e-3, -1e-3, 1e-3 + h),
        Point3::new(3e-3, -1e-3, 1e-3 + h),
        Point3::new(-1e-3, 3e-3, 1e-3 + h),
    ];
    let mut rng = Rng::new(4, 0);
    let (mut n, mut fixed_found, mut bound_found) = (0, 0, 0);
    for _ in 0..10_000 {
        let (r1, r2) = (rng.uniform_f32().sqrt(), rng.uniform_f32());
        let target = Point3::new(1e-3 * r1 * (1.0 - r2), 1e-3 * r1 * r2, 1e-3);
        let o = target + Vector3::new(0.3 * (rng.uniform_f32() - 0.5), 0.2, -1.0) * 1e-3;
        let Some(ray) = PreparedRay::new(Ray::new(o, target - o)) else {
            continue;
        };
        let Some(hit) = intersect_triangle(&ray, lower[0], lower[1], lower[2], 0.0, INF) else {
            continue;
        };
        let s = triangle_surface(lower[0], lower[1], lower[2], [hit.b0, hit.b1, hit.b2]).unwrap();
        n += 1;
        // Onward, upward within 60 degrees of the normal: the upper triangle lies across.
        let w = loop {
            let w = unit(&mut rng).as_f32();
            if w.z > 0.5 {
                break w;
            }
        };
        let hits_upper = |r: Ray| {
            PreparedRay::new(r)
                .and_then(|r| intersect_triangle(&r, upper[0], upper[1], upper[2], 0.0, INF))
                .is_some()
        };
        fixed_found += u32::from(hits_upper(fixed_offset(&s, w, 1e-4)));
        bound_found += u32::from(hits_upper(spawn_ray(&s, w)));
    }
    eprintln!("at 1e-3: {n} transmissions, the surface 5e-6 above found by fixed epsilon {fixed_found}, by error bound {bound_found}");
    assert_eq!(bound_found, n);
    assert_eq!(fixed_found, 0);
}

/// A triangle from proptest's inputs: a centre at scale `10^e`, vertices around it at
/// `10^(e + rel)`, the longest edge stretched by `stretch`.
fn triangle_strategy() -> impl Strategy<Value = [Point3; 3]> {
    (
        -4.0_f64..6.0,
        -4.0_f64..0.0,
        prop::array::uniform3((-1.0_f64..1.0, -1.0_f64..1.0, -1.0_f64..1.0)),
        (-1.0_f64..1.0, -1.0_f64..1.0, -1.0_f64..1.0),
        1.0_f64..100.0,
    )
        .prop_map(|(e, rel, verts, centre, stretch)| {
            let scale = 10f64.powf(e);
            let c = Point3d::new(centre.0, centre.1, centre.2) * scale;
            let size = scale * 10f64.powf(rel);
            let mut v = verts.map(|(x, y, z)| c + Vector3d::new(x, y, z) * size);
            v[1] = v[0] + (v[1] - v[0]) * stretch;
            v.map(Point3d::as_f32)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// The same property with proptest's shrinking: any triangle across ten decades of
    /// scale, any point of it, any direction to either side.
    #[test]
    fn spawned_rays_never_rehit_across_scales(
        tri in triangle_strategy(),
        bary in (0.0_f32..1.0, 0.0_f32..1.0),
        dir in (-1.0_f32..1.0, -1.0_f32..1.0, -1.0_f32..1.0),
    ) {
        let [a, b, c] = tri;
        prop_assume!(triangle_surface(a, b, c, [1.0 / 3.0; 3]).is_some());
        let (u, v) = if bary.0 + bary.1 > 1.0 { (1.0 - bary.0, 1.0 - bary.1) } else { bary };
        let s = triangle_surface(a, b, c, [1.0 - u - v, u, v]).unwrap();
        let w = Vector3::new(dir.0, dir.1, dir.2);
        prop_assume!(w.length() > 1e-3 && w.dot_normal(s.normal).abs() > 1e-6 * w.length());
        let r = PreparedRay::new(spawn_ray(&s, w)).unwrap();
        let again = intersect_triangle(&r, a, b, c, 0.0, INF);
        prop_assert!(again.is_none(), "re-hit {again:?} from {s:?} along {w:?}");
    }
}
