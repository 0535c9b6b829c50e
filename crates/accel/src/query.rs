//! The one interface every accelerator implements: closest hit, any hit, batches, stats.

use crate::hit::Hit;
use crate::ray::{PreparedRay, RayQuery};
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;
use std::time::Duration;

/// The accelerators luxel has, as a closed set (the CLI's `--accel` values).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AccelKind {
    /// Test every primitive: O(n) per ray, the reference.
    Brute,
    /// A uniform grid with 3D-DDA traversal.
    Grid,
    /// An octree over primitive bounds.
    Octree,
    /// A KD-tree built with the surface area heuristic.
    KdTree,
    /// A binary BVH built with binned SAH.
    Bvh,
    /// An 8-wide BVH collapsed from the binary one.
    WideBvh,
}

impl AccelKind {
    /// Every kind, fastest-first is not implied: in declaration order.
    pub const ALL: [AccelKind; 6] = [
        AccelKind::Bvh,
        AccelKind::WideBvh,
        AccelKind::KdTree,
        AccelKind::Grid,
        AccelKind::Octree,
        AccelKind::Brute,
    ];

    /// The name used on the command line and in reports: `brute`, `grid`, `octree`,
    /// `kdtree`, `bvh`, `wide-bvh`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            AccelKind::Brute => "brute",
            AccelKind::Grid => "grid",
            AccelKind::Octree => "octree",
            AccelKind::KdTree => "kdtree",
            AccelKind::Bvh => "bvh",
            AccelKind::WideBvh => "wide-bvh",
        }
    }
}

impl fmt::Display for AccelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown accelerator name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown accelerator {0:?}: expected one of bvh, wide-bvh, kdtree, grid, octree, brute")]
pub struct UnknownAccel(pub String);

impl FromStr for AccelKind {
    type Err = UnknownAccel;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        AccelKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownAccel(s.to_string()))
    }
}

/// What a build produced: time, memory and the shape of the structure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildStats {
    /// Wall-clock build time.
    pub build_time: Duration,
    /// Bytes of the structure itself (nodes, index lists), not of the primitives.
    pub memory_bytes: usize,
    /// Nodes (or cells) in total, leaves included.
    pub nodes: usize,
    /// Leaves (or non-empty cells).
    pub leaves: usize,
    /// Depth of the deepest leaf (the root has depth 0).
    pub max_depth: usize,
    /// Primitives that can be hit (finite, non-empty bounds); the others were skipped.
    pub primitives: usize,
    /// Primitive references stored in leaves: equal to `primitives` for object partitions
    /// (BVH), larger for spatial ones (KD-tree, grid, octree) that store a primitive in every
    /// cell it overlaps.
    pub references: usize,
    /// The largest leaf.
    pub max_leaf_size: usize,
}

impl BuildStats {
    /// Mean primitive references per leaf (0 without leaves).
    #[must_use]
    pub fn mean_leaf_size(&self) -> f64 {
        if self.leaves == 0 {
            0.0
        } else {
            self.references as f64 / self.leaves as f64
        }
    }
}

/// A ray-query acceleration structure over a set of [`crate::Primitives`].
///
/// Every query takes a [`RayQuery`]: hits count for `t_min <= t <= t_max`. An invalid
/// query (non-finite origin, zero or non-finite direction, `t_min > t_max`, a NaN bound)
/// misses; none panics.
pub trait Accel: Sync {
    /// The nearest hit in the query's interval. Among hits at exactly the same `t` which
    /// one is reported depends on the structure.
    fn closest_hit(&self, query: &RayQuery) -> Option<Hit>;

    /// Some hit in the query's interval, whichever is found first (for shadow rays): its
    /// own `t`, primitive and coordinates, not necessarily the closest.
    fn any_hit(&self, query: &RayQuery) -> Option<Hit>;

    /// Whether anything lies in the query's interval.
    fn occluded(&self, query: &RayQuery) -> bool {
        self.any_hit(query).is_some()
    }

    /// How the build went.
    fn stats(&self) -> &BuildStats;

    /// [`Self::closest_hit`] for many rays, in parallel on the current rayon pool. The
    /// result is in query order and does not depend on the number of threads.
    fn closest_hits(&self, queries: &[RayQuery]) -> Vec<Option<Hit>> {
        queries
            .par_iter()
            .with_min_len(BATCH_MIN)
            .with_max_len(BATCH_MAX)
            .map(|q| self.closest_hit(q))
            .collect()
    }

    /// [`Self::any_hit`] for many rays, in parallel; in query order.
    fn any_hits(&self, queries: &[RayQuery]) -> Vec<Option<Hit>> {
        queries
            .par_iter()
            .with_min_len(BATCH_MIN)
            .with_max_len(BATCH_MAX)
            .map(|q| self.any_hit(q))
            .collect()
    }

    /// [`Self::closest_hits`] into a caller's buffer (reused across batches, it saves the
    /// allocation and first-touch page faults of a new result): `out[i]` gets the hit of
    /// `queries[i]`; only the first `min(queries.len(), out.len())` are cast.
    fn closest_hits_into(&self, queries: &[RayQuery], out: &mut [Option<Hit>]) {
        queries
            .par_iter()
            .zip(out.par_iter_mut())
            .with_min_len(BATCH_MIN)
            .with_max_len(BATCH_MAX)
            .for_each(|(q, o)| *o = self.closest_hit(q));
    }

    /// [`Self::any_hits`] into a caller's buffer, as [`Self::closest_hits_into`].
    fn any_hits_into(&self, queries: &[RayQuery], out: &mut [Option<Hit>]) {
        queries
            .par_iter()
            .zip(out.par_iter_mut())
            .with_min_len(BATCH_MIN)
            .with_max_len(BATCH_MAX)
            .for_each(|(q, o)| *o = self.any_hit(q));
    }
}

/// The fewest rays one parallel task of a batch query casts (below this, task overhead
/// shows).
const BATCH_MIN: usize = 64;

/// The most rays one parallel task of a batch query casts. Rays differ widely in cost (a
/// camera's top rows may miss everything while its middle rows hit), and rayon splits a
/// range further only when another thread steals from it; bounding the tasks keeps the
/// threads busy to the end, where one large unsplit task would leave the others idle.
const BATCH_MAX: usize = 4096;

/// The prepared ray of a query, or `None` where the query can have no hit.
#[inline]
pub(crate) fn prepare(query: &RayQuery) -> Option<PreparedRay> {
    if !(query.t_min <= query.t_max) {
        return None;
    }
    PreparedRay::new(query.ray)
}

/// Wall-clock time of `f`, for build statistics.
pub(crate) fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration) {
    let start = std::time::Instant::now();
    let out = f();
    (out, start.elapsed())
}
