//! Ray sets for benchmarks and tests: coherent camera rays, incoherent random rays, and
//! shadow rays from surface points to a light. Deterministic in the seed (each ray `i`
//! draws from its own stream), so a set can be regenerated exactly or written to disk and
//! cast by other tools.

use crate::offset::spawn_ray_to;
use crate::primitives::{Primitives, Triangles};
use crate::ray::{Ray, RayQuery};
use luxel_math::sampling::{sample_uniform_sphere, sample_uniform_triangle};
use luxel_math::{Bounds3, Point3, Rng, Vector3};
use rayon::prelude::*;

/// Vertical field of view of [`camera_rays`], in degrees.
pub const CAMERA_FOV_Y_DEG: f32 = 40.0;

/// The pinhole camera [`camera_rays`] uses for `bounds`: its eye, on the +z side of the box
/// centre at the distance where the box's height fills the field of view, looking down -z
/// with y up.
#[must_use]
pub fn camera_eye(bounds: Bounds3) -> Point3 {
    let c = bounds.centroid();
    let d = bounds.diagonal();
    let half_tan = (0.5 * CAMERA_FOV_Y_DEG).to_radians().tan();
    let extent = 0.5 * d.y.max(d.x);
    c + Vector3::new(0.0, 0.0, extent / half_tan + 0.5 * d.z)
}

/// `count` camera rays over `bounds`: a square image of `ceil(sqrt(count))` pixels a side
/// (row-major, the first `count` pixels), one ray per pixel jittered within it, unit
/// directions, interval `[0, inf]`. Empty for an empty or non-finite box.
#[must_use]
pub fn camera_rays(bounds: Bounds3, count: usize, seed: u64) -> Vec<RayQuery> {
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        return Vec::new();
    }
    let eye = camera_eye(bounds);
    let res = (count as f64).sqrt().ceil().max(1.0) as usize;
    let half_tan = (0.5 * CAMERA_FOV_Y_DEG).to_radians().tan();
    (0..count)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let mut rng = Rng::for_sample(seed, i as u64, 0);
            let (x, y) = (i % res, i / res);
            let px = (x as f32 + rng.uniform_f32()) / res as f32;
            let py = (y as f32 + rng.uniform_f32()) / res as f32;
            let d = Vector3::new(
                (2.0 * px - 1.0) * half_tan,
                (1.0 - 2.0 * py) * half_tan,
                -1.0,
            );
            RayQuery::new(Ray::new(eye, d.normalize()))
        })
        .collect()
}

/// `count` incoherent rays: origins uniform in `bounds`, unit directions uniform on the
/// sphere, interval `[0, inf]`. Empty for an empty or non-finite box.
#[must_use]
pub fn random_rays(bounds: Bounds3, count: usize, seed: u64) -> Vec<RayQuery> {
    if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
        return Vec::new();
    }
    (0..count)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let mut rng = Rng::for_sample(seed, i as u64, 1);
            let t = Point3::new(rng.uniform_f32(), rng.uniform_f32(), rng.uniform_f32());
            let o = bounds.lerp(t);
            let d = sample_uniform_sphere(rng.uniform_2d());
            RayQuery::new(Ray::new(o, d))
        })
        .collect()
}

/// `count` shadow rays: from uniformly chosen triangles (a uniform point on each, offset off
/// the surface by its error bound) towards a point light above the mesh, at the box centre
/// raised by twice the box's diagonal. The direction reaches the light at `t = 1`; the
/// interval is `[0, 1]`. Degenerate triangles are skipped; empty when none is left.
#[must_use]
pub fn shadow_rays(tris: &Triangles<'_>, count: usize, seed: u64) -> Vec<RayQuery> {
    let valid: Vec<usize> = (0..tris.len())
        .filter(|&i| {
            let [a, b, c] = tris.vertices(i);
            tris.surface(i, 0.3, 0.3).is_some() && a.is_finite() && b.is_finite() && c.is_finite()
        })
        .collect();
    if valid.is_empty() {
        return Vec::new();
    }
    let bounds = valid
        .iter()
        .fold(Bounds3::EMPTY, |b, &i| b.union(tris.bounds(i)));
    let light = bounds.centroid() + Vector3::new(0.0, 2.0 * bounds.diagonal().length(), 0.0);
    (0..count)
        .into_par_iter()
        .with_min_len(4096)
        .filter_map(|i| {
            let mut rng = Rng::for_sample(seed, i as u64, 2);
            let t = valid[(rng.next_u64() % valid.len() as u64) as usize];
            let [_, u, v] = sample_uniform_triangle(rng.uniform_2d());
            let hit = tris.surface(t, u, v)?;
            let ray = spawn_ray_to(&hit, light);
            Some(RayQuery::with_range(ray, 0.0, 1.0))
        })
        .collect()
}
