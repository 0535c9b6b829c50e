//! The bounding volume hierarchy: binned SAH build, flat node array, nearest-child-first
//! traversal, and closest-point queries.
//!
//! Build: Wald, *On fast Construction of SAH-based Bounding Volume Hierarchies*, IEEE
//! Symposium on Interactive Ray Tracing 2007. Each node bins its primitives' centroids into
//! `bins` equal slots along each axis, sweeps the bins to evaluate the surface area
//! heuristic `C = C_trav + (A_L N_L + A_R N_R) / A` at every bin boundary, and splits at the
//! cheapest one (or makes a leaf when that is cheaper than splitting). Subtrees over more
//! than [`PARALLEL_THRESHOLD`] primitives are built in parallel (rayon). The tree is then
//! flattened depth-first into an array of 32-byte nodes (pbrt-v4's `LinearBVHNode`): the
//! first child follows its parent, the node stores the index of the second.
//!
//! Complexity and bounds: O(n) work per level. Where centroids cannot be separated (all on
//! one point, a million copies of one triangle) or below depth [`MAX_SAH_DEPTH`], a node is
//! split at the median of its range instead, so the depth never exceeds
//! `MAX_SAH_DEPTH + log2(n) + 1` and the build is O(n log n) on any input.

use crate::brute::is_hittable;
use crate::closest::{closest_point_on_triangle, PointHit};
use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::{Primitives, Triangles};
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;
use crate::slab::SlabRay;
use crate::stack::Stack;
use luxel_math::{Bounds3, Point3};

/// Below this depth the builder uses SAH; deeper nodes split at the median.
pub const MAX_SAH_DEPTH: usize = 48;
/// Subtrees with more primitives than this are built on separate rayon tasks.
pub const PARALLEL_THRESHOLD: usize = 4096;
/// Traversal stack size: enough for any tree the builder makes.
pub(crate) const STACK_SIZE: usize = MAX_SAH_DEPTH + 34;

/// Options of the BVH build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhOptions {
    /// SAH bins per axis: 2 to 32, default 16 (Wald 2007 finds 16 to 32 as good as a full
    /// sweep).
    pub bins: usize,
    /// Largest leaf: 1 to 64 primitives, default 4. A node holding more is always split.
    pub max_leaf_size: usize,
    /// Cost of a traversal step relative to one primitive test (SAH constant), default 1.
    pub traversal_cost: f32,
    /// Primitives tested together in a leaf, 1 to 8: the SAH counts a leaf's cost in
    /// blocks of this many (`ceil(n / leaf_block)` tests), as Embree does for its packets of
    /// four triangles. Default 1; [`crate::WideBvh`], whose leaves are packets of four, builds
    /// with 4.
    pub leaf_block: usize,
}

impl Default for BvhOptions {
    fn default() -> Self {
        Self {
            bins: 16,
            max_leaf_size: 4,
            traversal_cost: 1.0,
            leaf_block: 1,
        }
    }
}

impl BvhOptions {
    fn validate(&self) -> Result<(), AccelError> {
        if !(2..=MAX_BINS).contains(&self.bins) {
            return Err(AccelError::InvalidOption {
                option: "bins",
                value: self.bins.to_string(),
                expected: "2 to 32",
            });
        }
        if !(1..=64).contains(&self.max_leaf_size) {
            return Err(AccelError::InvalidOption {
                option: "max_leaf_size",
                value: self.max_leaf_size.to_string(),
                expected: "1 to 64",
            });
        }
        if !(1..=8).contains(&self.leaf_block) {
            return Err(AccelError::InvalidOption {
                option: "leaf_block",
                value: self.leaf_block.to_string(),
                expected: "1 to 8",
            });
        }
        if !(self.traversal_cost.is_finite() && self.traversal_cost >= 0.0) {
            return Err(AccelError::InvalidOption {
                option: "traversal_cost",
                value: self.traversal_cost.to_string(),
                expected: "finite and >= 0",
            });
        }
        Ok(())
    }
}

/// A node of the flat array: 32 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub(crate) struct Node {
    pub(crate) bounds: Bounds3,
    /// Leaf: index of the first primitive reference. Interior: index of the second child.
    pub(crate) offset: u32,
    /// Primitive count (0 for an interior node).
    pub(crate) count: u16,
    /// Split axis of an interior node.
    pub(crate) axis: u8,
    pad: u8,
}

/// A binary BVH over primitives `P`.
#[derive(Debug)]
pub struct Bvh<P: Primitives> {
    prims: P,
    pub(crate) nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    pub(crate) refs: Vec<u32>,
    /// Primitive data in leaf order, beside `refs`.
    pub(crate) leaves: Vec<P::Leaf>,
    stats: BuildStats,
}

/// The tree before flattening.
pub(crate) enum BuildNode {
    Leaf {
        bounds: Bounds3,
        start: usize,
        count: usize,
    },
    Interior {
        bounds: Bounds3,
        axis: u8,
        children: Box<[BuildNode; 2]>,
    },
}

impl BuildNode {
    pub(crate) fn bounds(&self) -> Bounds3 {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Interior { bounds, .. } => *bounds,
        }
    }
}

/// A box as two 4-lane arrays (lane 3 unused), so that unions compile to `minps`/`maxps`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Box4 {
    lo: [f32; 4],
    hi: [f32; 4],
}

impl Box4 {
    const EMPTY: Box4 = Box4 {
        lo: [f32::INFINITY; 4],
        hi: [f32::NEG_INFINITY; 4],
    };

    #[inline(always)]
    fn union(self, o: Box4) -> Box4 {
        let mut r = self;
        for l in 0..4 {
            r.lo[l] = if o.lo[l] < r.lo[l] { o.lo[l] } else { r.lo[l] };
            r.hi[l] = if o.hi[l] > r.hi[l] { o.hi[l] } else { r.hi[l] };
        }
        r
    }

    #[inline(always)]
    fn union_point(self, p: [f32; 4]) -> Box4 {
        self.union(Box4 { lo: p, hi: p })
    }

    fn extent(&self, axis: usize) -> f32 {
        self.hi[axis] - self.lo[axis]
    }

    fn max_dimension(&self) -> usize {
        let (x, y, z) = (self.extent(0), self.extent(1), self.extent(2));
        if x >= y && x >= z {
            0
        } else if y >= z {
            1
        } else {
            2
        }
    }

    /// Half the surface area; 0 for an empty box.
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let (x, y, z) = (self.extent(0), self.extent(1), self.extent(2));
        if !(x >= 0.0 && y >= 0.0 && z >= 0.0) {
            return 0.0;
        }
        x * y + y * z + z * x
    }

    fn to_bounds(self) -> Bounds3 {
        Bounds3 {
            min: Point3::new(self.lo[0], self.lo[1], self.lo[2]),
            max: Point3::new(self.hi[0], self.hi[1], self.hi[2]),
        }
    }
}

/// Per-primitive data of the build, 32 bytes, permuted in place into leaf order: the
/// primitive's box and its index.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub(crate) struct BuildPrim {
    lo: [f32; 3],
    id: u32,
    hi: [f32; 4],
}

impl BuildPrim {
    fn new(bounds: Bounds3, id: u32) -> Self {
        Self {
            lo: [bounds.min.x, bounds.min.y, bounds.min.z],
            id,
            hi: [bounds.max.x, bounds.max.y, bounds.max.z, 0.0],
        }
    }

    fn id(&self) -> u32 {
        self.id
    }

    /// The box as lanes (the fourth is zero).
    #[inline(always)]
    fn bounds(&self) -> Box4 {
        Box4 {
            lo: [self.lo[0], self.lo[1], self.lo[2], 0.0],
            hi: self.hi,
        }
    }

    /// Twice the box centre: the builder works in doubled coordinates, saving a multiply.
    #[inline(always)]
    fn centroid2(&self) -> [f32; 4] {
        [
            self.lo[0] + self.hi[0],
            self.lo[1] + self.hi[1],
            self.lo[2] + self.hi[2],
            0.0,
        ]
    }
}

/// Largest supported bin count.
const MAX_BINS: usize = 32;

/// Nodes of at least this many primitives bin into two sets of bins (even and odd
/// primitives), merged before the sweep.
const SPLIT_BINS_MIN: usize = 64;

#[derive(Clone, Copy)]
struct Bin {
    b: Box4,
    count: u32,
}

const EMPTY_BIN: Bin = Bin {
    b: Box4::EMPTY,
    count: 0,
};

thread_local! {
    /// The builder's bins, reused by every node built on this thread.
    static SCRATCH_BINS: std::cell::RefCell<[[[Bin; MAX_BINS]; 3]; 2]> =
        const { std::cell::RefCell::new([[[EMPTY_BIN; MAX_BINS]; 3]; 2]) };
}

/// A chosen split: the axis and the first bin of the right side.
#[derive(Clone, Copy)]
struct Split {
    axis: usize,
    bin: usize,
    /// The bin count the split was found with.
    bins: usize,
    cost: f32,
}

struct Builder {
    opts: BvhOptions,
}

/// Bounds and (doubled) centroid bounds of a range of build primitives.
fn range_bounds(prims: &[BuildPrim]) -> (Box4, Box4) {
    let mut b = Box4::EMPTY;
    let mut c = Box4::EMPTY;
    for p in prims {
        b = b.union(p.bounds());
        c = c.union_point(p.centroid2());
    }
    (b, c)
}

/// Bin of a (doubled) centroid coordinate.
#[inline(always)]
fn bin_index(c: f32, lo: f32, scale: f32, nb: usize) -> usize {
    let b = ((c - lo) * scale) as usize; // saturating: negative and NaN give 0
    b.min(nb - 1)
}

/// [`bin_index`] on the three axes at once (lane 3 ignored): SSE on x86-64, the same
/// values as the scalar form, since clamping to `[0, nb - 1]` before truncating gives what
/// truncating (negative and NaN to 0) then clamping gives.
#[inline(always)]
fn bin_indices(c: [f32; 4], lo: [f32; 4], scale: [f32; 4], nb: usize) -> [usize; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        let mut out = [0i32; 4];
        // SAFETY: SSE and SSE2 are x86-64 baseline; the loads read four initialized `f32`s
        // of a `[f32; 4]` and the store writes four `i32`s into `out`, unaligned.
        unsafe {
            let v = _mm_mul_ps(
                _mm_sub_ps(_mm_loadu_ps(c.as_ptr()), _mm_loadu_ps(lo.as_ptr())),
                _mm_loadu_ps(scale.as_ptr()),
            );
            // maxps returns the second operand (0) for a NaN lane.
            let v = _mm_min_ps(
                _mm_max_ps(v, _mm_setzero_ps()),
                _mm_set1_ps((nb - 1) as f32),
            );
            _mm_storeu_si128(out.as_mut_ptr().cast(), _mm_cvttps_epi32(v));
        }
        // In 0..nb by the clamp (nb <= MAX_BINS, exact in f32).
        [out[0] as usize, out[1] as usize, out[2] as usize]
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        [0, 1, 2].map(|a| bin_index(c[a], lo[a], scale[a], nb))
    }
}

impl Builder {
    fn leaf(start: usize, count: usize, bounds: Box4) -> BuildNode {
        BuildNode::Leaf {
            bounds: bounds.to_bounds(),
            start,
            count,
        }
    }

    /// Builds the subtree over `prims` (whose first element sits at `start` in the full
    /// array), given their bounds and centroid bounds.
    fn build(
        &self,
        prims: &mut [BuildPrim],
        start: usize,
        depth: usize,
        bounds: Box4,
        cbounds: Box4,
    ) -> BuildNode {
        let n = prims.len();
        // Small enough for a leaf: splitting a handful of primitives gains less than the
        // binning costs (Embree makes the same cut).
        if n <= self.opts.max_leaf_size.min(4) {
            return Self::leaf(start, n, bounds);
        }
        let split = if depth < MAX_SAH_DEPTH {
            self.find_split(prims, &cbounds)
        } else {
            None
        };
        let mut parts = None;
        if let Some(split) = split {
            let area = bounds.half_area();
            let leaf_cost = self.blocks(n as u32);
            let split_cost = if area > 0.0 {
                self.opts.traversal_cost + split.cost / area
            } else {
                self.opts.traversal_cost + leaf_cost
            };
            if n <= self.opts.max_leaf_size && split_cost >= leaf_cost {
                return Self::leaf(start, n, bounds);
            }
            parts = partition_by_bin(prims, &cbounds, split);
        }
        let (mid, lb, lc, rb, rc) = match parts {
            Some(p) => p,
            None if n <= self.opts.max_leaf_size => return Self::leaf(start, n, bounds),
            None => median_split(prims, &cbounds),
        };
        let axis = cbounds.max_dimension() as u8;
        let (left, right) = prims.split_at_mut(mid);
        let (l, r) = if n > PARALLEL_THRESHOLD {
            rayon::join(
                || self.build(left, start, depth + 1, lb, lc),
                || self.build(right, start + mid, depth + 1, rb, rc),
            )
        } else {
            (
                self.build(left, start, depth + 1, lb, lc),
                self.build(right, start + mid, depth + 1, rb, rc),
            )
        };
        BuildNode::Interior {
            bounds: bounds.to_bounds(),
            axis,
            children: Box::new([l, r]),
        }
    }

    /// The SAH cost of testing `n` primitives: the number of blocks they fill.
    #[inline]
    fn blocks(&self, n: u32) -> f32 {
        n.div_ceil(self.opts.leaf_block as u32) as f32
    }

    /// The cheapest binned SAH split over all three axes (one pass bins all of them), or
    /// `None` when the centroids cannot be separated.
    #[inline(never)]
    fn find_split(&self, prims: &[BuildPrim], cbounds: &Box4) -> Option<Split> {
        // Fewer bins for small nodes: with a handful of primitives the sweeps, not the
        // binning, would dominate, and a bin per two primitives separates them as well.
        let nb = self.opts.bins.min((prims.len() / 2).max(4));
        let mut scale = [0.0f32; 3];
        for (axis, s) in scale.iter_mut().enumerate() {
            let ext = cbounds.extent(axis);
            if ext > 0.0 {
                *s = nb as f32 / ext;
            }
        }
        if scale == [0.0; 3] {
            return None;
        }
        let lo = cbounds.lo;
        // Two sets of bins, for even and odd primitives: neighbouring primitives often land
        // in the same bin, and one set would chain every update through memory. They live in
        // a per-thread scratch array, so that only the `nb` bins in use are cleared per node.
        // The second set pays only for larger nodes: for a few dozen primitives its clearing
        // and merging cost more than the chains it breaks.
        let sets = if prims.len() >= SPLIT_BINS_MIN { 2 } else { 1 };
        SCRATCH_BINS.with_borrow_mut(|bins2| {
            for set in &mut bins2[..sets] {
                for axis in set.iter_mut() {
                    axis[..nb].fill(EMPTY_BIN);
                }
            }
            let scale4 = [scale[0], scale[1], scale[2], 0.0];
            let mut add = |set: usize, p: &BuildPrim| {
                let c = p.centroid2();
                let pb = p.bounds();
                let idx = bin_indices(c, lo, scale4, nb);
                for axis in 0..3 {
                    let bin = &mut bins2[set][axis][idx[axis]];
                    bin.b = bin.b.union(pb);
                    bin.count += 1;
                }
            };
            if sets == 2 {
                let mut pairs = prims.chunks_exact(2);
                for pair in &mut pairs {
                    add(0, &pair[0]);
                    add(1, &pair[1]);
                }
                for p in pairs.remainder() {
                    add(0, p);
                }
            } else {
                for p in prims {
                    add(0, p);
                }
            }
            let [even, odd] = bins2;
            let mut best: Option<Split> = None;
            let mut right_area = [0.0f32; MAX_BINS];
            let mut right_count = [0u32; MAX_BINS];
            for axis in 0..3 {
                if scale[axis] == 0.0 {
                    continue;
                }
                let bins = &mut even[axis];
                if sets == 2 {
                    for (e, o) in bins[..nb].iter_mut().zip(&odd[axis][..nb]) {
                        e.b = e.b.union(o.b);
                        e.count += o.count;
                    }
                }
                // Sweep from the right: area and count of bins b.. for each b.
                let mut acc = Box4::EMPTY;
                let mut cnt = 0;
                for b in (1..nb).rev() {
                    acc = acc.union(bins[b].b);
                    cnt += bins[b].count;
                    right_area[b] = acc.half_area();
                    right_count[b] = cnt;
                }
                // Sweep from the left: a split before bin b puts bins ..b on the left.
                let mut acc = Box4::EMPTY;
                let mut cnt = 0;
                for b in 1..nb {
                    acc = acc.union(bins[b - 1].b);
                    cnt += bins[b - 1].count;
                    if cnt == 0 || right_count[b] == 0 {
                        continue;
                    }
                    let cost = acc.half_area() * self.blocks(cnt)
                        + right_area[b] * self.blocks(right_count[b]);
                    if best.is_none_or(|s| cost < s.cost) {
                        best = Some(Split {
                            axis,
                            bin: b,
                            bins: nb,
                            cost,
                        });
                    }
                }
            }
            best
        })
    }
}

type Parts = (usize, Box4, Box4, Box4, Box4);

/// Partitions by the split's bin, computing both sides' bounds on the way; `None` if one
/// side would be empty.
fn partition_by_bin(prims: &mut [BuildPrim], cbounds: &Box4, split: Split) -> Option<Parts> {
    let nb = split.bins;
    let axis = split.axis;
    let lo = cbounds.lo[axis];
    let scale = nb as f32 / cbounds.extent(axis);
    let (mut lb, mut lc, mut rb, mut rc) = (Box4::EMPTY, Box4::EMPTY, Box4::EMPTY, Box4::EMPTY);
    let mut i = 0;
    for j in 0..prims.len() {
        let p = prims[j];
        let c = p.centroid2();
        if bin_index(c[axis], lo, scale, nb) < split.bin {
            lb = lb.union(p.bounds());
            lc = lc.union_point(c);
            prims.swap(i, j);
            i += 1;
        } else {
            rb = rb.union(p.bounds());
            rc = rc.union_point(c);
        }
    }
    (i > 0 && i < prims.len()).then_some((i, lb, lc, rb, rc))
}

/// Splits at the median of the range along the centroid bounds' longest axis (in index order
/// when all centroids coincide): O(n) by selection.
fn median_split(prims: &mut [BuildPrim], cbounds: &Box4) -> Parts {
    let mid = prims.len() / 2;
    let axis = cbounds.max_dimension();
    if cbounds.extent(axis) > 0.0 {
        prims.select_nth_unstable_by(mid, |a, b| {
            a.centroid2()[axis].total_cmp(&b.centroid2()[axis])
        });
    }
    let (l, r) = prims.split_at(mid);
    let (lb, lc) = range_bounds(l);
    let (rb, rc) = range_bounds(r);
    (mid, lb, lc, rb, rc)
}

/// Half the surface area (the SAH needs only ratios); 0 for an empty box.
#[inline]
pub(crate) fn half_area(b: Bounds3) -> f32 {
    if b.is_empty() {
        return 0.0;
    }
    let d = b.diagonal();
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// The build tree over the hittable primitives and their ids in leaf order.
pub(crate) fn build_tree<P: Primitives>(
    prims: &P,
    opts: &BvhOptions,
) -> Result<(Option<BuildNode>, Vec<u32>), AccelError> {
    opts.validate()?;
    let n = prims.len();
    if u32::try_from(n).is_err() {
        return Err(AccelError::TooManyPrimitives { count: n });
    }
    use rayon::prelude::*;
    let mut data: Vec<BuildPrim> = (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .filter_map(|i| is_hittable(prims, i).then(|| BuildPrim::new(prims.bounds(i), i as u32)))
        .collect();
    if data.is_empty() {
        return Ok((None, Vec::new()));
    }
    let (bounds, cbounds) = data.par_chunks(16384).map(range_bounds).reduce(
        || (Box4::EMPTY, Box4::EMPTY),
        |a, b| (a.0.union(b.0), a.1.union(b.1)),
    );
    let builder = Builder { opts: *opts };
    let root = builder.build(&mut data, 0, 0, bounds, cbounds);
    let ids = data.iter().map(BuildPrim::id).collect();
    Ok((Some(root), ids))
}

/// The leaf data of `ids`, in order (in parallel).
pub(crate) fn gather_leaves<P: Primitives>(prims: &P, ids: &[u32]) -> Vec<P::Leaf> {
    use rayon::prelude::*;
    ids.par_iter()
        .with_min_len(4096)
        .map(|&i| prims.leaf(i as usize))
        .collect()
}

/// Flattens depth-first; returns the nodes and fills `stats`' shape fields.
fn flatten(root: &BuildNode, stats: &mut BuildStats) -> Vec<Node> {
    let mut nodes: Vec<Node> = Vec::new();
    // Explicit stack: (node, depth, index of the parent to patch with this node's index).
    let mut stack: Vec<(&BuildNode, usize, Option<usize>)> = vec![(root, 0, None)];
    while let Some((node, depth, patch)) = stack.pop() {
        let index = nodes.len();
        if let Some(p) = patch {
            nodes[p].offset = index as u32;
        }
        stats.max_depth = stats.max_depth.max(depth);
        match node {
            BuildNode::Leaf {
                bounds,
                start,
                count,
            } => {
                stats.leaves += 1;
                stats.max_leaf_size = stats.max_leaf_size.max(*count);
                nodes.push(Node {
                    bounds: *bounds,
                    offset: *start as u32,
                    count: *count as u16,
                    axis: 0,
                    pad: 0,
                });
            }
            BuildNode::Interior {
                bounds,
                axis,
                children,
            } => {
                nodes.push(Node {
                    bounds: *bounds,
                    offset: 0,
                    count: 0,
                    axis: *axis,
                    pad: 0,
                });
                // Second child patched when reached; first child follows immediately.
                stack.push((&children[1], depth + 1, Some(index)));
                stack.push((&children[0], depth + 1, None));
            }
        }
    }
    stats.nodes = nodes.len();
    nodes
}

impl<P: Primitives> Bvh<P> {
    /// Builds a BVH over `prims` with default options.
    ///
    /// # Errors
    /// Only for more than `u32::MAX` primitives.
    pub fn build(prims: P) -> Result<Self, AccelError> {
        Self::build_with(prims, &BvhOptions::default())
    }

    /// Builds a BVH over `prims`.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range; too many primitives.
    pub fn build_with(prims: P, opts: &BvhOptions) -> Result<Self, AccelError> {
        let (built, build_time) = timed(|| -> Result<_, AccelError> {
            let (root, refs) = build_tree(&prims, opts)?;
            let mut stats = BuildStats {
                primitives: refs.len(),
                references: refs.len(),
                ..BuildStats::default()
            };
            let nodes = root.map_or_else(Vec::new, |r| flatten(&r, &mut stats));
            Ok((nodes, refs, stats))
        });
        let (nodes, refs, mut stats) = built?;
        let (leaves, gather_time) = timed(|| gather_leaves(&prims, &refs));
        stats.build_time = build_time + gather_time;
        stats.memory_bytes = nodes.capacity() * size_of::<Node>()
            + refs.capacity() * 4
            + leaves.capacity() * size_of::<P::Leaf>();
        Ok(Self {
            prims,
            nodes,
            refs,
            leaves,
            stats,
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    fn traverse(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let ray = prepare(query)?;
        let slab = SlabRay::new(&ray);
        let t_min = query.t_min;
        let mut t_max = query.t_max;
        let mut best = None;
        let mut stack: Stack<u32, STACK_SIZE> = Stack::new();
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if slab.intersect(&node.bounds, t_min, t_max).is_some() {
                if node.count > 0 {
                    let range = node.offset as usize..node.offset as usize + node.count as usize;
                    for (leaf, &r) in self.leaves[range.clone()].iter().zip(&self.refs[range]) {
                        if let Some(h) = self.prims.intersect_leaf(leaf, &ray, t_min, t_max) {
                            t_max = h.t;
                            best = Some(h.on(r));
                            if any {
                                return best;
                            }
                        }
                    }
                } else {
                    // Visit the child on the ray's side of the split first.
                    let (near, far) = if slab.neg[node.axis as usize] == 1 {
                        (node.offset as usize, current + 1)
                    } else {
                        (current + 1, node.offset as usize)
                    };
                    stack.push(far as u32);
                    current = near;
                    continue;
                }
            }
            match stack.pop() {
                Some(n) => current = n as usize,
                None => break,
            }
        }
        best
    }
}

impl<P: Primitives> Accel for Bvh<P> {
    fn closest_hit(&self, query: &RayQuery) -> Option<Hit> {
        self.traverse(query, false)
    }

    fn any_hit(&self, query: &RayQuery) -> Option<Hit> {
        self.traverse(query, true)
    }

    fn stats(&self) -> &BuildStats {
        &self.stats
    }
}

/// Squared distance from `p` to the box (0 inside).
#[inline]
fn box_distance_squared(b: &Bounds3, p: Point3) -> f32 {
    let mut d2 = 0.0;
    for axis in 0..3 {
        let v = p[axis];
        let d = if v < b.min[axis] {
            b.min[axis] - v
        } else if v > b.max[axis] {
            v - b.max[axis]
        } else {
            0.0
        };
        d2 += d * d;
    }
    d2
}

impl Bvh<Triangles<'_>> {
    /// The nearest surface point to `p` within `max_distance` (inclusive): the point, its
    /// triangle, barycentrics and distance; `None` if no triangle is that close, or for a
    /// non-finite `p` or a negative or NaN `max_distance`, or when the distance would overflow
    /// `f32` (beyond about 1.8e19). Nearest child first with pruning
    /// by the best distance so far: O(log n) for points near the surface.
    #[must_use]
    pub fn closest_point(&self, p: Point3, max_distance: f32) -> Option<PointHit> {
        if self.nodes.is_empty() || !p.is_finite() || !(max_distance >= 0.0) {
            return None;
        }
        let mut best: Option<PointHit> = None;
        // The pruning bound: max_distance squared, widened by a few ulps so that rounding
        // of the square never prunes a triangle at exactly max_distance; the inclusive test
        // itself is made on the distance (`sqrt(d2) <= max_distance`, as callers compute it).
        let mut best_d2 = if max_distance.is_infinite() {
            f32::INFINITY
        } else {
            max_distance * max_distance * (1.0 + 4.0 * f32::EPSILON)
        };
        let mut stack: Stack<u32, STACK_SIZE> = Stack::new();
        let mut current = 0usize;
        loop {
            let node = &self.nodes[current];
            if box_distance_squared(&node.bounds, p) <= best_d2 {
                if node.count > 0 {
                    let start = node.offset as usize;
                    for (&[a, b, c], &r) in self.leaves[start..start + node.count as usize]
                        .iter()
                        .zip(&self.refs[start..])
                    {
                        if let Some((q, bary)) = closest_point_on_triangle(p, a, b, c) {
                            let d2 = q.distance_squared(p);
                            // An overflowing distance (beyond ~1.8e19) is not a result.
                            if d2 <= best_d2
                                && d2.is_finite()
                                && (best.is_some() || d2.sqrt() <= max_distance)
                            {
                                best_d2 = d2;
                                best = Some(PointHit {
                                    point: q,
                                    prim: r,
                                    u: bary[1],
                                    v: bary[2],
                                    distance: d2.sqrt(),
                                });
                            }
                        }
                    }
                } else {
                    let (a, b) = (current + 1, node.offset as usize);
                    let da = box_distance_squared(&self.nodes[a].bounds, p);
                    let db = box_distance_squared(&self.nodes[b].bounds, p);
                    let (near, far) = if da <= db { (a, b) } else { (b, a) };
                    stack.push(far as u32);
                    current = near;
                    continue;
                }
            }
            match stack.pop() {
                Some(n) => current = n as usize,
                None => break,
            }
        }
        best
    }
}
