//! Any accelerator, chosen at run time: the closed set of [`AccelKind`] as one enum, so
//! callers such as the CLI pick a structure by name and still dispatch statically.

use crate::brute::BruteForce;
use crate::bvh::Bvh;
use crate::error::AccelError;
use crate::grid::{Grid, GridOptions};
use crate::hit::Hit;
use crate::kdtree::{KdTree, KdTreeOptions};
use crate::octree::{Octree, OctreeOptions};
use crate::primitives::Primitives;
use crate::query::{Accel, AccelKind, BuildStats};
use crate::ray::RayQuery;
use crate::wide_bvh::WideBvh;

/// One of luxel's accelerators over primitives `P`, each built with its default options.
#[derive(Debug)]
pub enum AnyAccel<P: Primitives> {
    /// [`BruteForce`].
    Brute(BruteForce<P>),
    /// [`Bvh`].
    Bvh(Bvh<P>),
    /// [`WideBvh`].
    WideBvh(WideBvh<P>),
    /// [`KdTree`].
    KdTree(KdTree<P>),
    /// [`Grid`].
    Grid(Grid<P>),
    /// [`Octree`].
    Octree(Octree<P>),
}

impl<P: Primitives> AnyAccel<P> {
    /// Builds the accelerator `kind` over `prims` with its default options.
    ///
    /// # Errors
    /// As the chosen builder: more than `u32::MAX` primitives.
    pub fn build(kind: AccelKind, prims: P) -> Result<Self, AccelError> {
        Ok(match kind {
            AccelKind::Brute => AnyAccel::Brute(BruteForce::build(prims)),
            AccelKind::Bvh => AnyAccel::Bvh(Bvh::build(prims)?),
            AccelKind::WideBvh => AnyAccel::WideBvh(WideBvh::build(prims)?),
            AccelKind::KdTree => AnyAccel::KdTree(KdTree::build(prims, &KdTreeOptions::default())?),
            AccelKind::Grid => AnyAccel::Grid(Grid::build(prims, &GridOptions::default())?),
            AccelKind::Octree => AnyAccel::Octree(Octree::build(prims, &OctreeOptions::default())?),
        })
    }

    /// Which accelerator this is.
    pub fn kind(&self) -> AccelKind {
        match self {
            AnyAccel::Brute(_) => AccelKind::Brute,
            AnyAccel::Bvh(_) => AccelKind::Bvh,
            AnyAccel::WideBvh(_) => AccelKind::WideBvh,
            AnyAccel::KdTree(_) => AccelKind::KdTree,
            AnyAccel::Grid(_) => AccelKind::Grid,
            AnyAccel::Octree(_) => AccelKind::Octree,
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $a:ident => $e:expr) => {
        match $self {
            AnyAccel::Brute($a) => $e,
            AnyAccel::Bvh($a) => $e,
            AnyAccel::WideBvh($a) => $e,
            AnyAccel::KdTree($a) => $e,
            AnyAccel::Grid($a) => $e,
            AnyAccel::Octree($a) => $e,
        }
    };
}

impl<P: Primitives> Accel for AnyAccel<P> {
    fn closest_hit(&self, query: &RayQuery) -> Option<Hit> {
        dispatch!(self, a => a.closest_hit(query))
    }

    fn any_hit(&self, query: &RayQuery) -> Option<Hit> {
        dispatch!(self, a => a.any_hit(query))
    }

    fn stats(&self) -> &BuildStats {
        dispatch!(self, a => a.stats())
    }

    fn closest_hits(&self, queries: &[RayQuery]) -> Vec<Option<Hit>> {
        dispatch!(self, a => a.closest_hits(queries))
    }

    fn any_hits(&self, queries: &[RayQuery]) -> Vec<Option<Hit>> {
        dispatch!(self, a => a.any_hits(queries))
    }

    fn closest_hits_into(&self, queries: &[RayQuery], out: &mut [Option<Hit>]) {
        dispatch!(self, a => a.closest_hits_into(queries, out));
    }

    fn any_hits_into(&self, queries: &[RayQuery], out: &mut [Option<Hit>]) {
        dispatch!(self, a => a.any_hits_into(queries, out));
    }
}
