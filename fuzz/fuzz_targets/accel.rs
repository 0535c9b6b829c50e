//! Accelerators built over arbitrary triangles (NaN, infinite, huge, tiny, degenerate,
//! repeated) and queried with arbitrary rays and intervals: no builder or query may panic,
//! and every accelerator must return brute force's closest hit (the same t within 1e-5
//! relative, or a tie), any hit exactly when there is a closest hit, and closest points that
//! agree with a scan over the triangles.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use luxel_accel::closest::closest_point_on_triangle;
use luxel_accel::intersect::ray_box::box_overlaps_interval;
use luxel_accel::{Accel, AccelKind, AnyAccel, Bvh, PreparedRay, Primitives, Ray, RayQuery, Triangles};
use luxel_math::{Point3, Vector3};

/// A float that is often small and exact, sometimes anything (NaN and infinities included).
fn coord(u: &mut Unstructured<'_>) -> Result<f32> {
    Ok(match u.int_in_range(0..=9)? {
        0 => u.arbitrary()?,
        1 => f32::from(u.int_in_range(-4i8..=4)?) * 1e6,
        _ => f32::from(u.int_in_range(-8i8..=8)?) * 0.25,
    })
}

fn point(u: &mut Unstructured<'_>) -> Result<Point3> {
    Ok(Point3::new(coord(u)?, coord(u)?, coord(u)?))
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let nv = u.int_in_range(1..=24)?;
    let positions: Vec<Point3> = (0..nv).map(|_| point(u)).collect::<Result<_>>()?;
    let nt = u.int_in_range(0..=48)?;
    let mut indices = Vec::with_capacity(nt);
    for _ in 0..nt {
        let i = [u.int_in_range(0..=nv as u32)?, u.int_in_range(0..=nv as u32)?, u.int_in_range(0..=nv as u32)?];
        indices.push(i);
    }
    let tris = match Triangles::new(&positions, &indices) {
        Ok(t) => t,
        // An index equal to nv is out of range: refused, never a panic.
        Err(_) => {
            assert!(indices.iter().flatten().any(|&i| i as usize >= nv));
            return Ok(());
        }
    };
    let queries: Vec<RayQuery> = (0..u.int_in_range(1..=16)?)
        .map(|_| {
            let ray = Ray::new(point(u)?, Vector3::new(coord(u)?, coord(u)?, coord(u)?));
            Ok(if u.arbitrary()? {
                RayQuery::with_range(ray, coord(u)?, coord(u)?)
            } else {
                RayQuery::new(ray)
            })
        })
        .collect::<Result<_>>()?;
    let brute = AnyAccel::build(AccelKind::Brute, tris).unwrap();
    let truth: Vec<_> = queries.iter().map(|q| brute.closest_hit(q)).collect();
    // A brute-force hit on a triangle whose box the ray segment provably misses (the
    // conservative slab test of traversal says so) is the triangle test's rounding of t into
    // [t_min, t_max] (found by fuzzing: an origin 1.7e-16 off a plane, t_max = 1.1e-41, a
    // computed t of 0). Accelerators cull that box, as the exact geometry says; either
    // answer is right.
    let box_misses = |q: &RayQuery, h: &luxel_accel::Hit, t0: f32, t1: f32| {
        PreparedRay::new(q.ray)
            .is_some_and(|r| !box_overlaps_interval(tris.bounds(h.prim as usize), &r, t0, t1))
    };
    let undetermined = |q: &RayQuery, h: &Option<luxel_accel::Hit>| {
        h.is_some_and(|h| box_misses(q, &h, q.t_min, q.t_max))
    };
    // A brute-force hit whose point o + t d lies outside its own triangle's box (the
    // conservative slab test over [t, t]) is no intersection at all: the exact one lies in
    // the triangle. It is the test's rounding on an ill-conditioned sliver (found by fuzzing:
    // a triangle 5e6 long and 2 wide, a ray from 1e6 away, hits 1e4 outside the box). Such a
    // reference says nothing; the accelerator's answer is only checked to be in range.
    let off_triangle =
        |q: &RayQuery, h: &Option<luxel_accel::Hit>| h.is_some_and(|h| box_misses(q, &h, h.t, h.t));
    for kind in AccelKind::ALL {
        let accel = AnyAccel::build(kind, tris).unwrap();
        for (q, want) in queries.iter().zip(&truth) {
            let got = accel.closest_hit(q);
            if off_triangle(q, want) {
                for h in [got, accel.any_hit(q)].into_iter().flatten() {
                    assert!(h.t >= q.t_min && h.t <= q.t_max, "{kind}: {q:?}: {h:?} out of range");
                }
                continue;
            }
            match (want, got) {
                (Some(_), None) if undetermined(q, want) => {}
                (None, None) => {}
                (Some(w), Some(g)) => {
                    let tol = 1e-5 * w.t.abs().max(f32::MIN_POSITIVE);
                    assert!(
                        (w.t - g.t).abs() <= tol,
                        "{kind}: {q:?}: {w:?} vs {g:?}; triangles {:?}",
                        (0..tris.len()).map(|t| tris.vertices(t)).collect::<Vec<_>>()
                    );
                    if w.prim != g.prim {
                        let r = PreparedRay::new(q.ray).unwrap();
                        let t = tris.intersect(g.prim as usize, &r, q.t_min, q.t_max).map(|h| h.t);
                        assert!(t.is_some_and(|t| (t - w.t).abs() <= tol), "{kind}: not a tie");
                    }
                }
                _ => panic!(
                    "{kind}: {q:?}: brute {want:?}, {got:?}; hit triangle {:?}",
                    want.or(got).map(|h| tris.vertices(h.prim as usize))
                ),
            }
            let any = accel.any_hit(q);
            if !(any.is_none() && undetermined(q, want)) {
                assert_eq!(any.is_some(), want.is_some(), "{kind}: any-hit {q:?}");
            }
            if let Some(a) = any {
                assert!(a.t >= q.t_min && a.t <= q.t_max);
            }
        }
    }
    // Closest points against a scan.
    let bvh = Bvh::build(tris).unwrap();
    for _ in 0..u.int_in_range(0..=4)? {
        let p = point(u)?;
        let max = coord(u)?.abs();
        let got = bvh.closest_point(p, max);
        if !p.is_finite() || !(max >= 0.0) {
            assert!(got.is_none());
            continue;
        }
        let scan = (0..tris.len())
            .filter(|&t| {
                let b = tris.bounds(t);
                !b.is_empty() && b.min.is_finite() && b.max.is_finite()
            })
            .filter_map(|t| {
                let [a, b, c] = tris.vertices(t);
                closest_point_on_triangle(p, a, b, c).map(|(q, _)| q.distance(p))
            })
            .filter(|d| d.is_finite())
            .fold(f32::INFINITY, f32::min);
        match got {
            Some(h) => assert!(
                (h.distance - scan).abs() <= 1e-4 * scan.max(1.0),
                "closest point {h:?} vs scan {scan}"
            ),
            None => assert!(!(scan <= max) || !scan.is_finite(), "missed a point at {scan} (max {max}, p {p:?}, tris {:?})", (0..tris.len()).map(|t| tris.vertices(t)).collect::<Vec<_>>()),
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
