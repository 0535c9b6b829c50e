//! Brute force: every ray against every primitive. O(n) per ray and no build; the reference
//! every other accelerator is tested against.

use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;

/// Tests every primitive that can be hit. Skips the ones with empty or non-finite bounds,
/// like every other accelerator, so that all of them agree.
#[derive(Debug)]
pub struct BruteForce<P> {
    prims: P,
    valid: Vec<u32>,
    stats: BuildStats,
}

impl<P: Primitives> BruteForce<P> {
    /// Lists the primitives that can be hit: O(n).
    pub fn build(prims: P) -> Self {
        let (valid, build_time) = timed(|| {
            (0..prims.len())
                .filter(|&i| is_hittable(&prims, i))
                .map(|i| i as u32)
                .collect::<Vec<u32>>()
        });
        let stats = BuildStats {
            build_time,
            memory_bytes: valid.capacity() * 4,
            nodes: 1,
            leaves: 1,
            max_depth: 0,
            primitives: valid.len(),
            references: valid.len(),
            max_leaf_size: valid.len(),
        };
        Self {
            prims,
            valid,
            stats,
        }
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }
}

/// Whether a primitive's bounds are non-empty and finite (others are skipped by builders).
pub(crate) fn is_hittable<P: Primitives + ?Sized>(prims: &P, index: usize) -> bool {
    let b = prims.bounds(index);
    !b.is_empty() && b.min.is_finite() && b.max.is_finite()
}

impl<P: Primitives> Accel for BruteForce<P> {
    fn closest_hit(&self, query: &RayQuery) -> Option<Hit> {
        let ray = prepare(query)?;
        let mut t_max = query.t_max;
        let mut best = None;
        for &i in &self.valid {
            if let Some(h) = self.prims.intersect(i as usize, &ray, query.t_min, t_max) {
                t_max = h.t;
                best = Some(h.on(i));
            }
        }
        best
    }

    fn any_hit(&self, query: &RayQuery) -> Option<Hit> {
        let ray = prepare(query)?;
        self.valid.iter().find_map(|&i| {
            self.prims
                .intersect(i as usize, &ray, query.t_min, query.t_max)
                .map(|h| h.on(i))
        })
    }

    fn stats(&self) -> &BuildStats {
        &self.stats
    }
}
