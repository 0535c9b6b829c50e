//! luxel's hits against Embree's on the reference rays of ../shared/data/ref
//! (`rays_stanford-bunny_10k.npz`: 10,000 camera rays over the bunny and Embree 4's closest
//! hits, made with embreex; see the README there).

#![allow(clippy::print_stderr)] // the tests report what they measured

use luxel_accel::intersect::intersect_triangle;
use luxel_accel::{Accel, AccelKind, AnyAccel, PreparedRay, Ray, RayQuery, Triangles};
use luxel_io::npy::NpyArray;
use luxel_math::{Point3, Vector3};

fn array<'a>(arrays: &'a [(String, NpyArray)], name: &str) -> &'a NpyArray {
    &arrays
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("the reference has no array {name}"))
        .1
}

#[test]
fn hits_agree_with_embree_on_the_bunny() {
    let (Some(rays), Some(mesh)) = (
        luxel_testkit::shared_data("ref/rays_stanford-bunny_10k.npz"),
        luxel_testkit::shared_data("meshes/stanford-bunny.obj"),
    ) else {
        return;
    };
    let arrays = luxel_io::npz::read_npz_file(&rays).unwrap();
    let origin = array(&arrays, "origin").to_f64_vec();
    let dir = array(&arrays, "dir").to_f64_vec();
    let t_ref = array(&arrays, "t").to_f64_vec();
    let prim_ref = array(&arrays, "prim").to_f64_vec();
    let u_ref = array(&arrays, "u").to_f64_vec();
    let v_ref = array(&arrays, "v").to_f64_vec();
    let n = t_ref.len();
    assert_eq!(n, 10_000);

    let file = luxel_io::read_mesh(&mesh).unwrap();
    let tri = luxel_geometry::triangulate(&file.mesh).unwrap();
    let positions = tri.positions().to_vec();
    let indices: Vec<[u32; 3]> = tri
        .corner_positions()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    assert_eq!(indices.len(), 69_451);
    let tris = Triangles::new(&positions, &indices).unwrap();

    let p = |v: &[f64], i: usize| [v[3 * i] as f32, v[3 * i + 1] as f32, v[3 * i + 2] as f32];
    let queries: Vec<RayQuery> = (0..n)
        .map(|i| {
            let [ox, oy, oz] = p(&origin, i);
            let [dx, dy, dz] = p(&dir, i);
            RayQuery::new(Ray::new(Point3::new(ox, oy, oz), Vector3::new(dx, dy, dz)))
        })
        .collect();
    let embree_hits = prim_ref.iter().filter(|&&p| p >= 0.0).count();
    assert!(embree_hits > 1000);

    for kind in AccelKind::ALL {
        let accel = AnyAccel::build(kind, tris).unwrap();
        // Brute force is O(n) per ray: every tenth ray is enough for it.
        let step = if kind == AccelKind::Brute { 10 } else { 1 };
        let picked: Vec<RayQuery> = queries.iter().step_by(step).copied().collect();
        let hits: Vec<_> = accel
            .closest_hits(&picked)
            .into_iter()
            .zip((0..n).step_by(step))
            .collect();
        let mut ties = 0;
        let mut max_duv = 0f64;
        let mut max_dt = 0f64;
        for &(h, i) in &hits {
            let h = &h;
            let want = prim_ref[i] as i64;
            match h {
                None => assert_eq!(want, -1, "{kind} ray {i}: Embree hits {want}, luxel misses"),
                Some(h) => {
                    assert!(want >= 0, "{kind} ray {i}: luxel hits {h:?}, Embree misses");
                    let rel = (f64::from(h.t) - t_ref[i]).abs() / t_ref[i];
                    max_dt = max_dt.max(rel);
                    assert!(
                        rel <= 1e-5,
                        "{kind} ray {i}: t {} vs Embree's {}",
                        h.t,
                        t_ref[i]
                    );
                    if i64::from(h.prim) == want {
                        max_duv = max_duv
                            .max((f64::from(h.u) - u_ref[i]).abs())
                            .max((f64::from(h.v) - v_ref[i]).abs());
                        assert!(
                            (f64::from(h.u) - u_ref[i]).abs() < 1e-3,
                            "{kind} ray {i}: u"
                        );
                        assert!(
                            (f64::from(h.v) - v_ref[i]).abs() < 1e-3,
                            "{kind} ray {i}: v {} vs {}, u {} vs {}, t {} vs {}",
                            h.v,
                            v_ref[i],
                            h.u,
                            u_ref[i],
                            h.t,
                            t_ref[i]
                        );
                    } else {
                        // Another triangle at the same distance: the ray crosses a shared
                        // edge or vertex, and Embree's triangle is hit at the same t too.
                        let [a, b, c] = tris.vertices(want as usize);
                        let r = PreparedRay::new(queries[i].ray).unwrap();
                        let other = intersect_triangle(&r, a, b, c, 0.0, f32::INFINITY)
                            .unwrap_or_else(|| {
                                panic!("{kind} ray {i}: luxel hits {h:?}, Embree {want}, which luxel misses")
                            });
                        assert!(
                            (other.t - h.t).abs() <= 1e-6 * h.t,
                            "{kind} ray {i}: not a tie"
                        );
                        ties += 1;
                    }
                }
            }
        }
        assert!(ties < 20, "{kind}: {ties} ties");
        eprintln!(
            "{kind}: all {} rays agree with Embree; {ties} ties; max relative t difference \
             {max_dt:.2e}, max barycentric difference {max_duv:.2e}",
            hits.len()
        );
    }
}
