//! Ray-query throughput and build time of the accelerators on a synthetic closed surface
//! (a displaced sphere of about 80k triangles) with camera and random rays.
//!
//! `cargo bench -p luxel-accel --bench accel`. For real meshes and the peers side by side,
//! use `luxel bench accel MESH` and `benches/peers/accel/run.sh`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use luxel_accel::{Accel, Bvh, Ray, RayQuery, Triangles, WideBvh};
use luxel_math::{Point3, Rng, Vector3};

/// A sphere of `n x 2n` quads in latitude-longitude, radially displaced by a few waves.
fn bumpy_sphere(n: usize) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for i in 0..=n {
        let theta = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..2 * n {
            let phi = std::f32::consts::PI * j as f32 / n as f32;
            let r = 1.0 + 0.1 * (5.0 * theta).sin() * (7.0 * phi).cos();
            p.push(Point3::new(
                r * theta.sin() * phi.cos(),
                r * theta.cos(),
                r * theta.sin() * phi.sin(),
            ));
        }
    }
    let w = 2 * n as u32;
    let mut idx = Vec::new();
    for i in 0..n as u32 {
        for j in 0..w {
            let a = i * w + j;
            let b = i * w + (j + 1) % w;
            idx.push([a, a + w, b]);
            idx.push([b, a + w, b + w]);
        }
    }
    (p, idx)
}

fn camera_rays(res: usize) -> Vec<RayQuery> {
    let eye = Point3::new(0.0, 0.0, 3.0);
    let tan = (20f32).to_radians().tan();
    let mut rng = Rng::for_sample(1, 0, 0);
    let mut out = Vec::with_capacity(res * res);
    for y in 0..res {
        for x in 0..res {
            let px = (x as f32 + rng.uniform_f32()) / res as f32;
            let py = (y as f32 + rng.uniform_f32()) / res as f32;
            let d = Vector3::new((2.0 * px - 1.0) * tan, (1.0 - 2.0 * py) * tan, -1.0).normalize();
            out.push(RayQuery::new(Ray::new(eye, d)));
        }
    }
    out
}

fn random_rays(n: usize) -> Vec<RayQuery> {
    let mut rng = Rng::for_sample(2, 0, 0);
    (0..n)
        .map(|_| {
            let o = Point3::new(
                rng.uniform_f32() * 2.2 - 1.1,
                rng.uniform_f32() * 2.2 - 1.1,
                rng.uniform_f32() * 2.2 - 1.1,
            );
            let d = luxel_math::sampling::sample_uniform_sphere(rng.uniform_2d());
            RayQuery::new(Ray::new(o, d))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let (p, idx) = bumpy_sphere(200);
    let tris = Triangles::new(&p, &idx).unwrap();
    let mut g = c.benchmark_group("build");
    g.sample_size(10);
    g.bench_function("bvh", |b| b.iter(|| Bvh::build(tris).unwrap()));
    g.bench_function("wide-bvh", |b| {
        b.iter(|| WideBvh::<_, 8>::build(tris).unwrap());
    });
    g.finish();

    let bvh = Bvh::build(tris).unwrap();
    let wide8: WideBvh<_, 8> = WideBvh::build(tris).unwrap();
    let wide8_sse: WideBvh<_, 8> = WideBvh::build(tris).unwrap().with_avx(false);
    let wide4: WideBvh<_, 4> = WideBvh::build(tris).unwrap();
    for (name, rays) in [
        ("camera", camera_rays(512)),
        ("random", random_rays(1 << 18)),
    ] {
        let mut g = c.benchmark_group(format!("closest_hit/{name}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(rays.len() as u64));
        for (accel_name, accel) in [
            ("bvh", &bvh as &dyn Accel),
            ("wide-bvh", &wide8),
            ("wide-bvh-sse", &wide8_sse),
            ("wide-bvh-4", &wide4),
        ] {
            g.bench_function(format!("{accel_name}/1-thread"), |b| {
                b.iter(|| {
                    rays.iter()
                        .filter(|q| accel.closest_hit(q).is_some())
                        .count()
                });
            });
            g.bench_function(format!("{accel_name}/all-threads"), |b| {
                b.iter(|| accel.closest_hits(&rays));
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
