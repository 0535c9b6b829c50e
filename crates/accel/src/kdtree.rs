//! A KD-tree built with the surface area heuristic.
//!
//! Wald and Havran, *On building fast kd-trees for ray tracing, and on doing that in
//! O(N log^2 N)*, IEEE Symposium on Interactive Ray Tracing 2006, in the `O(N log^2 N)`
//! form that pbrt-v3's `KdTreeAccel` uses (Pharr, Jakob and Humphreys, *Physically Based
//! Rendering*, 3rd ed., section 4.4); the cost model is MacDonald and Booth's (1990).
//!
//! # Build
//! At each node, on each axis, the primitives' bounds clipped to the node box give two
//! events each (start and end); sorted, one sweep evaluates every candidate plane strictly
//! inside the node:
//!
//! `cost = traversal_cost + (1 - b) intersect_cost (P_below N_below + P_above N_above)`,
//!
//! with `P = SA(child) / SA(node)` and `b = empty_bonus` when one side is empty (else 0).
//! The node becomes a leaf when it holds at most `max_leaf` primitives, at `max_depth`
//! (default `round(8 + 1.3 floor(log2 n))`, pbrt's), when no axis has a candidate (all
//! primitives share their extent, such as copies of one triangle), when the best cost is
//! over 4 times the leaf cost `intersect_cost * N` for a node of fewer than 16 primitives,
//! or when more than `max_bad_refines` splits costlier than a leaf have been made on the
//! path from the root (pbrt: 2). A primitive straddling the plane goes to both sides.
//! The references are capped (`refs_per_prim * n + refs_extra`): each node has a budget,
//! split between its children in proportion to their counts, and a split exceeding it is
//! not made. Large nodes build their two children in parallel (rayon).
//!
//! Cost: `O(N log N)` sorting per level, so `O(N log^2 N)` in all.
//!
//! # Layout and traversal
//! Nodes are 8 bytes, in a flat array in depth-first order (pbrt's `KdAccelNode`): the split
//! position (or a leaf's primitive index or offset) and one `u32` holding the axis or the
//! leaf mark in its two low bits, then for an interior node a bit saying whether its above
//! child is an empty leaf and that child's index (29 bits), for a leaf its count (30 bits);
//! the below child follows its parent. Traversal is front to back with a fixed 64-entry
//! stack (the depth is at most 63), no allocation and no recursion: at an interior node the
//! ray's `t` at the plane decides whether it visits the near child, the far one, or both
//! (pushing the far one); an empty above child is skipped without being fetched. Popped
//! nodes that begin after the best hit are skipped. A leaf's primitives are gathered into
//! packets of up to four and tested together ([`Primitives::intersect_packet`]: four
//! triangles in SIMD lanes, with exactly the hits of testing them one by one).
//!
//! # Statistics
//! [`BuildStats::nodes`] counts every node, [`BuildStats::leaves`] every leaf (empty ones
//! included); `references` sums the leaves' counts (a single-primitive leaf holds its index
//! in the node itself); `memory_bytes` is the capacity of the node and index arrays.
//!
//! Exactness is as in the [grid](crate::grid): leaves test their primitives over the whole
//! remaining interval, and comparisons of the plane's `t` with the node's interval are made
//! conservative by the rounding slack. A ray lying in a splitting plane (direction
//! component zero and origin on the plane) visits both children, so primitives lying in the
//! plane are found whichever side they were stored on.

use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;
use crate::spatial::{
    check_float, check_range, diagonal_length, reference_cap, Hittable, TraversalRay,
};
use luxel_math::Bounds3;

/// The largest `max_depth` (the traversal stack has one entry more).
pub const MAX_DEPTH_LIMIT: usize = 63;

/// Marks a leaf in the low bits of [`KdNode::flags`].
const LEAF: u32 = 3;

/// Marks, in an interior node's [`KdNode::flags`], an above child that is an empty leaf.
const ABOVE_EMPTY: u32 = 4;

/// The most primitives in one leaf (and hittable primitives in all): what 30 bits count.
const INDEX_LIMIT: usize = 1 << 30;

/// The most nodes: what the 29 bits of an above child's index address.
const NODE_LIMIT: usize = 1 << 29;

/// Nodes with at least this many primitives build their children in parallel.
const PARALLEL_MIN: usize = 4096;

/// Build options of a [`KdTree`]; the defaults are pbrt-v3's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KdTreeOptions {
    /// Cost of one primitive test, relative to `traversal_cost`. Default `80`; range
    /// `(0, 1e6]`.
    pub intersect_cost: f32,
    /// Cost of visiting an interior node. Default `1`; range `[0, 1e6]`.
    pub traversal_cost: f32,
    /// The fraction of the cost waived for a split with an empty side, which favours
    /// cutting off empty space. Default `0.5`; range `[0, 1)`.
    pub empty_bonus: f32,
    /// A node with at most this many primitives is a leaf. Default `1`; range `1..=2^20`.
    pub max_leaf: usize,
    /// The deepest level (the root is 0); `None` for `round(8 + 1.3 floor(log2 n))`.
    /// Default `None`; range `0..=63` ([`MAX_DEPTH_LIMIT`]).
    pub max_depth: Option<usize>,
    /// Splits costlier than a leaf allowed along a path from the root. Default `2`; range
    /// `0..=16`.
    pub max_bad_refines: usize,
    /// References allowed per primitive: at most `refs_per_prim * n + refs_extra` (and at
    /// most `u32::MAX`) primitive references. Default `16`; range `1..=65536`.
    pub refs_per_prim: usize,
    /// References allowed beyond `refs_per_prim * n`. Default `2^20`; range
    /// `0..=u32::MAX`.
    pub refs_extra: usize,
}

impl Default for KdTreeOptions {
    fn default() -> Self {
        Self {
            intersect_cost: 80.0,
            traversal_cost: 1.0,
            empty_bonus: 0.5,
            max_leaf: 1,
            max_depth: None,
            max_bad_refines: 2,
            refs_per_prim: 16,
            refs_extra: 1 << 20,
        }
    }
}

impl KdTreeOptions {
    /// Checks every option against its documented range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_float(
            "intersect_cost",
            self.intersect_cost,
            0.0,
            true,
            1e6,
            "0 < intersect_cost <= 1e6",
        )?;
        check_float(
            "traversal_cost",
            self.traversal_cost,
            0.0,
            false,
            1e6,
            "0 <= traversal_cost <= 1e6",
        )?;
        if !(self.empty_bonus >= 0.0 && self.empty_bonus < 1.0) {
            return Err(AccelError::InvalidOption {
                option: "empty_bonus",
                value: self.empty_bonus.to_string(),
                expected: "0 <= empty_bonus < 1",
            });
        }
        check_range(
            "max_leaf",
            self.max_leaf,
            1,
            1 << 20,
            "1 <= max_leaf <= 2^20",
        )?;
        if let Some(d) = self.max_depth {
            check_range("max_depth", d, 0, MAX_DEPTH_LIMIT, "0 <= max_depth <= 63")?;
        }
        check_range(
            "max_bad_refines",
            self.max_bad_refines,
            0,
            16,
            "0 <= max_bad_refines <= 16",
        )?;
        check_range(
            "refs_per_prim",
            self.refs_per_prim,
            1,
            1 << 16,
            "1 <= refs_per_prim <= 65536",
        )?;
        check_range(
            "refs_extra",
            self.refs_extra,
            0,
            u32::MAX as usize,
            "0 <= refs_extra <= 2^32 - 1",
        )
    }

    /// The depth bound for `n` primitives: `max_depth`, or pbrt's `round(8 + 1.3
    /// floor(log2 n))`, at most 63.
    #[must_use]
    pub fn depth_bound(&self, n: usize) -> usize {
        match self.max_depth {
            Some(d) => d.min(MAX_DEPTH_LIMIT),
            None => {
                let log2 = if n > 0 { n.ilog2() } else { 0 };
                ((8.0 + 1.3 * f64::from(log2)).round() as usize).min(MAX_DEPTH_LIMIT)
            }
        }
    }
}

/// A node in 8 bytes. Interior: `data` is the split position's bits, `flags` is `axis |
/// ABOVE_EMPTY (if the above child is an empty leaf) | above_child << 3`, and the below
/// child is the next node. Leaf: `flags` is `LEAF | count << 2`, and `data` is the
/// primitive itself for a count of 1, else the offset of the leaf's indices in the index
/// array.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct KdNode {
    data: u32,
    flags: u32,
}

impl KdNode {
    fn interior(axis: usize, split: f32, above: u32, above_empty: bool) -> Self {
        Self {
            data: split.to_bits(),
            flags: axis as u32 | if above_empty { ABOVE_EMPTY } else { 0 } | above << 3,
        }
    }

    fn leaf(count: usize, data: u32) -> Self {
        Self {
            data,
            flags: LEAF | (count as u32) << 2,
        }
    }
}

/// A SAH KD-tree over a set of primitives. See the [module documentation](self).
#[derive(Debug)]
pub struct KdTree<P> {
    prims: P,
    /// Depth-first; node 0 is the root (none without primitives).
    nodes: Vec<KdNode>,
    /// Primitive indices of the leaves holding more than one.
    prim_ids: Vec<u32>,
    root: Bounds3,
    diag: f32,
    stats: BuildStats,
}

impl<P: Primitives> KdTree<P> {
    /// Builds the tree. See the [module documentation](self) for the algorithm and cost.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range (see [`KdTreeOptions`]);
    /// [`AccelError::TooManyPrimitives`] for `2^30` or more hittable primitives, or a tree
    /// of `2^29` or more nodes.
    pub fn build(prims: P, opts: &KdTreeOptions) -> Result<Self, AccelError> {
        opts.validate()?;
        let (parts, build_time) = timed(|| build_parts(&prims, opts));
        let (nodes, prim_ids, root, mut stats) = parts?;
        stats.build_time = build_time;
        Ok(Self {
            prims,
            nodes,
            prim_ids,
            root,
            diag: diagonal_length(root),
            stats,
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    /// The closest hit (`ANY = false`) or the first hit found (`ANY = true`).
    #[inline]
    fn traverse<const ANY: bool>(&self, query: &RayQuery) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let ray = prepare(query)?;
        let tr = TraversalRay::new(&ray, self.diag);
        let (mut t_min, mut t_max) =
            tr.clip_box(self.root.min, self.root.max, query.t_min, query.t_max)?;
        let mut stack = [(0u32, 0.0f32, 0.0f32); MAX_DEPTH_LIMIT + 1];
        let mut sp = 0;
        let mut index = 0usize;
        let mut t_hit = query.t_max;
        let mut best = None;
        loop {
            let node = self.nodes[index];
            let kind = node.flags & 3;
            if kind != LEAF {
                let axis = kind as usize;
                let inv = tr.inv[axis];
                let t_plane = (f32::from_bits(node.data) - tr.o[axis]) * inv;
                let below = index + 1;
                let above = (node.flags >> 3) as usize;
                // An above child that is an empty leaf is never fetched.
                let above_empty = node.flags & ABOVE_EMPTY != 0;
                // The child on the side the ray comes from (for a ray parallel to the plane,
                // the side it lies on: t_plane is then +inf or -inf).
                let (first, second, first_empty, second_empty) = if inv > 0.0 {
                    (below, above, false, above_empty)
                } else {
                    (above, below, above_empty, false)
                };
                if t_plane > t_max + tr.slack(t_max) {
                    if !first_empty {
                        index = first;
                        continue;
                    }
                } else if t_plane < t_min - tr.slack(t_min) {
                    if !second_empty {
                        index = second;
                        continue;
                    }
                } else {
                    // Both: the plane lies in the interval, or the ray lies in the plane
                    // (t_plane is NaN) and both sides hold it all along.
                    let (t_mid0, t_mid1) = if t_plane.is_nan() {
                        (t_max, t_min)
                    } else {
                        (t_plane, t_plane)
                    };
                    if first_empty {
                        index = second;
                        t_min = t_mid1;
                    } else {
                        if !second_empty {
                            // The depth is at most 63 and each level pushes at most one
                            // entry.
                            stack[sp] = (second as u32, t_mid1, t_max);
                            sp += 1;
                        }
                        index = first;
                        t_max = t_mid0;
                    }
                    continue;
                }
            } else {
                let count = (node.flags >> 2) as usize;
                if count == 1 {
                    let id = node.data;
                    if let Some(h) = self.prims.intersect(id as usize, &ray, query.t_min, t_hit) {
                        if ANY {
                            return Some(h.on(id));
                        }
                        t_hit = h.t;
                        best = Some(h.on(id));
                    }
                } else {
                    // Packets of up to four, gathered here and tested together: the same
                    // hits as testing them one by one (see `Primitives::intersect_packet`).
                    let start = node.data as usize;
                    for ids in self.prim_ids[start..start + count].chunks(4) {
                        let n = ids.len();
                        let leaves: [P::Leaf; 4] =
                            std::array::from_fn(|j| self.prims.leaf(ids[j.min(n - 1)] as usize));
                        let packet = self.prims.pack(&leaves[..n]);
                        if let Some((lane, h)) = self.prims.intersect_packet(
                            &packet,
                            n,
                            &ray,
                            query.t_min,
                            &mut t_hit,
                            ANY,
                        ) {
                            best = Some(h.on(ids[lane]));
                            if ANY {
                                return best;
                            }
                        }
                    }
                }
            }
            // The next node that begins before the best hit.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let (next, t0, t1) = stack[sp];
                if t0 <= t_hit + tr.slack(t_hit) {
                    index = next as usize;
                    t_min = t0;
                    t_max = t1;
                    break;
                }
            }
        }
    }
}

impl<P: Primitives> Accel for KdTree<P> {
    fn closest_hit(&self, query: &RayQuery) -> Option<Hit> {
        self.traverse::<false>(query)
    }

    fn any_hit(&self, query: &RayQuery) -> Option<Hit> {
        self.traverse::<true>(query)
    }

    fn stats(&self) -> &BuildStats {
        &self.stats
    }
}

/// What a build returns: nodes, leaf indices, the root box and the stats (less the time).
type Parts = (Vec<KdNode>, Vec<u32>, Bounds3, BuildStats);

fn build_parts<P: Primitives>(prims: &P, opts: &KdTreeOptions) -> Result<Parts, AccelError> {
    let hittable = Hittable::collect(prims, INDEX_LIMIT - 1)?;
    let n = hittable.len();
    if n == 0 {
        return Ok((
            Vec::new(),
            Vec::new(),
            Bounds3::EMPTY,
            BuildStats::default(),
        ));
    }
    let ctx = Context {
        bounds: &hittable.bounds,
        ids: &hittable.ids,
        intersect_cost: f64::from(opts.intersect_cost),
        traversal_cost: f64::from(opts.traversal_cost),
        empty_bonus: f64::from(opts.empty_bonus),
        max_leaf: opts.max_leaf,
        max_depth: opts.depth_bound(n),
        max_bad_refines: opts.max_bad_refines,
    };
    let cap = reference_cap(n, opts.refs_per_prim, opts.refs_extra);
    let mut out = Subtree::default();
    ctx.build(&mut out, hittable.scene, (0..n as u32).collect(), 0, 0, cap);
    if out.overflow || out.nodes.len() >= NODE_LIMIT {
        return Err(AccelError::TooManyPrimitives { count: n });
    }
    out.nodes.shrink_to_fit();
    out.prim_ids.shrink_to_fit();
    let stats = BuildStats {
        build_time: Default::default(),
        memory_bytes: out.nodes.capacity() * std::mem::size_of::<KdNode>()
            + out.prim_ids.capacity() * std::mem::size_of::<u32>(),
        nodes: out.nodes.len(),
        leaves: out.leaves,
        max_depth: out.max_depth,
        primitives: n,
        references: out.references,
        max_leaf_size: out.max_leaf_size,
    };
    Ok((out.nodes, out.prim_ids, hittable.scene, stats))
}

/// The inputs and settings of a build, shared by its parallel tasks.
struct Context<'a> {
    bounds: &'a [Bounds3],
    ids: &'a [u32],
    intersect_cost: f64,
    traversal_cost: f64,
    empty_bonus: f64,
    max_leaf: usize,
    max_depth: usize,
    max_bad_refines: usize,
}

/// A subtree being built: nodes in depth-first order with indices relative to its root.
#[derive(Debug, Default)]
struct Subtree {
    nodes: Vec<KdNode>,
    prim_ids: Vec<u32>,
    leaves: usize,
    max_depth: usize,
    references: usize,
    max_leaf_size: usize,
    /// A node index or leaf count did not fit its 30 bits.
    overflow: bool,
}

impl Subtree {
    /// Appends `other` (built on its own), shifting its node and index offsets.
    fn append(&mut self, other: Subtree) {
        let base = self.nodes.len();
        let id_base = self.prim_ids.len();
        if base + other.nodes.len() >= NODE_LIMIT
            || id_base + other.prim_ids.len() > u32::MAX as usize
        {
            self.overflow = true;
            return;
        }
        self.nodes.extend(other.nodes.into_iter().map(|mut node| {
            let kind = node.flags & 3;
            if kind != LEAF {
                node.flags += (base as u32) << 3;
            } else if node.flags >> 2 > 1 {
                node.data += id_base as u32;
            }
            node
        }));
        self.prim_ids.extend(other.prim_ids);
        self.leaves += other.leaves;
        self.max_depth = self.max_depth.max(other.max_depth);
        self.references += other.references;
        self.max_leaf_size = self.max_leaf_size.max(other.max_leaf_size);
        self.overflow |= other.overflow;
    }

    /// Appends a leaf of the hittable primitives `prims` (indices into `ids`).
    fn push_leaf(&mut self, ids: &[u32], prims: &[u32], depth: usize) {
        let count = prims.len();
        let node = match count {
            0 => KdNode::leaf(0, 0),
            1 => KdNode::leaf(1, ids[prims[0] as usize]),
            _ => {
                let offset = self.prim_ids.len();
                if offset + count > u32::MAX as usize || count >= INDEX_LIMIT {
                    self.overflow = true;
                }
                self.prim_ids.extend(prims.iter().map(|&i| ids[i as usize]));
                KdNode::leaf(count, offset as u32)
            }
        };
        self.nodes.push(node);
        self.leaves += 1;
        self.max_depth = self.max_depth.max(depth);
        self.references += count;
        self.max_leaf_size = self.max_leaf_size.max(count);
    }
}

/// A bound event of the sweep, packed for sorting as one integer: the position's bits in
/// an order-preserving form (high 32 bits), then end (1) after start (0) at equal
/// positions, then the primitive.
type Event = u64;

/// `f32` bits mapped so that unsigned order is numeric order (for finite values, with -0
/// normalised away beforehand).
#[inline]
fn ordered_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 {
        !b
    } else {
        b | 1 << 31
    }
}

/// The inverse of [`ordered_bits`].
#[inline]
fn from_ordered_bits(b: u32) -> f32 {
    if b >> 31 == 1 {
        f32::from_bits(b & !(1 << 31))
    } else {
        f32::from_bits(!b)
    }
}

#[inline]
fn event(t: f32, end: bool, prim: u32) -> Event {
    u64::from(ordered_bits(t)) << 32 | u64::from(end) << 31 | u64::from(prim)
}

#[inline]
fn event_t(e: Event) -> f32 {
    from_ordered_bits((e >> 32) as u32)
}

#[inline]
fn event_is_end(e: Event) -> bool {
    e >> 31 & 1 == 1
}

#[inline]
fn event_prim(e: Event) -> u32 {
    (e & 0x7fff_ffff) as u32
}

/// The best split found: its cost, axis and the index of its event in the sorted events.
struct Split {
    cost: f64,
    axis: usize,
    offset: usize,
    events: Vec<Event>,
}

impl Context<'_> {
    /// Builds the subtree of the node `node_box` holding `prims` (indices into the hittable
    /// list) into `out`, with at most `budget` references (`budget >= prims.len()`).
    fn build(
        &self,
        out: &mut Subtree,
        node_box: Bounds3,
        prims: Vec<u32>,
        depth: usize,
        bad_refines: usize,
        budget: usize,
    ) {
        let n = prims.len();
        if n <= self.max_leaf || depth >= self.max_depth {
            out.push_leaf(self.ids, &prims, depth);
            return;
        }
        let leaf_cost = self.intersect_cost * n as f64;
        let Some(split) = self.best_split(node_box, &prims) else {
            out.push_leaf(self.ids, &prims, depth);
            return;
        };
        let bad_refines = bad_refines + usize::from(split.cost > leaf_cost);
        if (split.cost > 4.0 * leaf_cost && n < 16) || bad_refines > self.max_bad_refines {
            out.push_leaf(self.ids, &prims, depth);
            return;
        }
        // Partition: below, the primitives starting before the split event; above, those
        // ending after it. Every primitive is on at least one side.
        let events = &split.events;
        let below: Vec<u32> = events[..split.offset]
            .iter()
            .filter(|&&e| !event_is_end(e))
            .map(|&e| event_prim(e))
            .collect();
        let above: Vec<u32> = events[split.offset + 1..]
            .iter()
            .filter(|&&e| event_is_end(e))
            .map(|&e| event_prim(e))
            .collect();
        let (nb, na) = (below.len(), above.len());
        if nb + na > budget {
            out.push_leaf(self.ids, &prims, depth);
            return;
        }
        let t = event_t(events[split.offset]);
        let axis = split.axis;
        drop(split);
        drop(prims);
        // Budgets in proportion to the counts; each is at least its count.
        let budget_below = ((budget as u128 * nb as u128) / (nb + na) as u128) as usize;
        let budget_above = budget - budget_below;
        let mut below_box = node_box;
        below_box.max[axis] = t;
        let mut above_box = node_box;
        above_box.min[axis] = t;

        let index = out.nodes.len();
        out.nodes.push(KdNode::default());
        let above_index;
        if nb.min(na) >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
            let (b, a) = rayon::join(
                || {
                    let mut s = Subtree::default();
                    self.build(
                        &mut s,
                        below_box,
                        below,
                        depth + 1,
                        bad_refines,
                        budget_below,
                    );
                    s
                },
                || {
                    let mut s = Subtree::default();
                    self.build(
                        &mut s,
                        above_box,
                        above,
                        depth + 1,
                        bad_refines,
                        budget_above,
                    );
                    s
                },
            );
            out.append(b);
            above_index = out.nodes.len();
            out.append(a);
        } else {
            self.build(out, below_box, below, depth + 1, bad_refines, budget_below);
            above_index = out.nodes.len();
            self.build(out, above_box, above, depth + 1, bad_refines, budget_above);
        }
        if above_index >= NODE_LIMIT {
            out.overflow = true;
            return;
        }
        let above_empty = out.nodes.get(above_index) == Some(&KdNode::leaf(0, 0));
        out.nodes[index] = KdNode::interior(axis, t, above_index as u32, above_empty);
    }

    /// The cheapest split of the node over all three axes, or `None` when no axis has a
    /// candidate plane strictly inside the node.
    fn best_split(&self, node_box: Bounds3, prims: &[u32]) -> Option<Split> {
        let n = prims.len();
        let lo = node_box.min.as_f64();
        let hi = node_box.max.as_f64();
        let d = hi - lo;
        let area = 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
        let mut best: Option<Split> = None;
        let mut events: Vec<Event> = Vec::with_capacity(2 * n);
        for axis in 0..3 {
            let (min, max) = (node_box.min[axis], node_box.max[axis]);
            if !(min < max) {
                continue;
            }
            events.clear();
            for &p in prims {
                let b = &self.bounds[p as usize];
                // Clip to the node (never empty: the primitive overlaps the node).
                let s = b.min[axis].max(min);
                let e = b.max[axis].min(max).max(s);
                events.push(event(s, false, p));
                events.push(event(e, true, p));
            }
            events.sort_unstable();
            let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
            let (d1, d2) = (d[o1], d[o2]);
            let (fmin, fmax) = (f64::from(min), f64::from(max));
            let mut below = 0usize;
            let mut above = n;
            let mut axis_best = (f64::INFINITY, 0usize);
            for (i, &ev) in events.iter().enumerate() {
                let end = event_is_end(ev);
                if end {
                    above -= 1;
                }
                let t = event_t(ev);
                if min < t && t < max {
                    let t = f64::from(t);
                    let (pb, pa) = if area > 0.0 {
                        let faces = d1 * d2;
                        (
                            2.0 * (faces + (t - fmin) * (d1 + d2)) / area,
                            2.0 * (faces + (fmax - t) * (d1 + d2)) / area,
                        )
                    } else {
                        // A box of zero area (a segment): lengths instead of areas.
                        let pb = (t - fmin) / (fmax - fmin);
                        (pb, 1.0 - pb)
                    };
                    let bonus = if below == 0 || above == 0 {
                        self.empty_bonus
                    } else {
                        0.0
                    };
                    let cost = self.traversal_cost
                        + self.intersect_cost
                            * (1.0 - bonus)
                            * (pb * below as f64 + pa * above as f64);
                    if cost < axis_best.0 {
                        axis_best = (cost, i);
                    }
                }
                if !end {
                    below += 1;
                }
            }
            if axis_best.0 < best.as_ref().map_or(f64::INFINITY, |b| b.cost) {
                let previous = best.take().map(|b| b.events);
                best = Some(Split {
                    cost: axis_best.0,
                    axis,
                    offset: axis_best.1,
                    events: std::mem::replace(
                        &mut events,
                        previous.unwrap_or_else(|| Vec::with_capacity(2 * n)),
                    ),
                });
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::Triangles;
    use crate::ray::Ray;
    use crate::BruteForce;
    use luxel_math::{Point3, Vector3};

    #[test]
    fn ordered_bits_preserve_order_and_round_trip() {
        let xs = [-1e30f32, -2.5, -1.0, -1e-40, 0.0, 1e-40, 1.0, 2.5, 3e38];
        for w in xs.windows(2) {
            assert!(ordered_bits(w[0]) < ordered_bits(w[1]), "{w:?}");
        }
        for &x in &xs {
            assert_eq!(from_ordered_bits(ordered_bits(x)), x);
            let e = event(x, true, 12345);
            assert_eq!(
                (event_t(e), event_is_end(e), event_prim(e)),
                (x, true, 12345)
            );
        }
        assert!(event(1.0, false, 7) < event(1.0, true, 3));
    }

    #[test]
    fn depth_bound_is_pbrts() {
        let o = KdTreeOptions::default();
        assert_eq!(o.depth_bound(1), 8);
        assert_eq!(o.depth_bound(1024), 21);
        assert_eq!(o.depth_bound(usize::MAX), 63);
        let o = KdTreeOptions {
            max_depth: Some(5),
            ..KdTreeOptions::default()
        };
        assert_eq!(o.depth_bound(1 << 20), 5);
    }

    #[test]
    fn two_separate_triangles_get_one_split_and_agree_with_brute_force() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(5.0, 0.0, 0.0),
            Point3::new(6.0, 0.0, 0.0),
            Point3::new(5.0, 1.0, 0.0),
        ];
        let idx = [[0, 1, 2], [3, 4, 5]];
        let tris = Triangles::new(&p, &idx).expect("valid");
        let tree = KdTree::build(tris, &KdTreeOptions::default()).expect("builds");
        let s = tree.stats();
        assert_eq!((s.nodes, s.leaves, s.references, s.max_depth), (3, 2, 2, 1));
        let brute = BruteForce::build(tris);
        for i in 0..200 {
            let x = i as f32 * 0.035 - 0.5;
            for dir in [Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.3, 0.1, -1.0)] {
                let q = RayQuery::new(Ray::new(Point3::new(x, 0.2, 1.0), dir));
                assert_eq!(tree.closest_hit(&q), brute.closest_hit(&q), "x = {x}");
                assert_eq!(tree.any_hit(&q).is_some(), brute.closest_hit(&q).is_some());
            }
        }
    }

    #[test]
    fn parallel_and_sequential_builds_are_identical() {
        // A 2-D lattice of small triangles, large enough for the parallel path.
        let mut p = Vec::new();
        let mut idx = Vec::new();
        for i in 0..120u32 {
            for j in 0..120u32 {
                let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
                let z = ((i * 7 + j * 13) % 17) as f32 * 0.05;
                let k = p.len() as u32;
                p.extend([
                    Point3::new(x, y, z),
                    Point3::new(x + 0.08, y, z + 0.01),
                    Point3::new(x, y + 0.08, z - 0.01),
                ]);
                idx.push([k, k + 1, k + 2]);
            }
        }
        let tris = Triangles::new(&p, &idx).expect("valid");
        let build = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| KdTree::build(tris, &KdTreeOptions::default()).expect("builds"))
        };
        let one = build(1);
        let four = build(4);
        assert!(one.nodes.len() > 1000);
        assert_eq!(one.nodes, four.nodes);
        assert_eq!(one.prim_ids, four.prim_ids);
        assert_eq!(one.stats.references, four.stats.references);
        assert_eq!(one.stats.leaves, four.stats.leaves);
        // And the tree is well formed: every interior node's children are in range and
        // after it, and every leaf's indices are in range.
        for (i, node) in one.nodes.iter().enumerate() {
            if node.flags & 3 == LEAF {
                let count = (node.flags >> 2) as usize;
                if count > 1 {
                    assert!(node.data as usize + count <= one.prim_ids.len());
                }
            } else {
                let above = (node.flags >> 3) as usize;
                assert!(above > i + 1 && above < one.nodes.len(), "node {i}");
                let empty = one.nodes[above] == KdNode::leaf(0, 0);
                assert_eq!(node.flags & ABOVE_EMPTY != 0, empty, "node {i}");
            }
        }
    }

    #[test]
    fn no_primitives_means_no_hits() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        let tree = KdTree::build(tris, &KdTreeOptions::default()).expect("builds");
        let q = RayQuery::new(Ray::new(Point3::ZERO, Vector3::new(0.0, 1.0, 0.0)));
        assert!(tree.closest_hit(&q).is_none() && tree.any_hit(&q).is_none());
        assert_eq!(tree.stats().nodes, 0);
        assert_eq!(tree.stats().memory_bytes, 0);
    }

    #[test]
    fn options_out_of_range_are_refused() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        for opts in [
            KdTreeOptions {
                intersect_cost: 0.0,
                ..KdTreeOptions::default()
            },
            KdTreeOptions {
                traversal_cost: f32::INFINITY,
                ..KdTreeOptions::default()
            },
            KdTreeOptions {
                empty_bonus: 1.0,
                ..KdTreeOptions::default()
            },
            KdTreeOptions {
                max_depth: Some(64),
                ..KdTreeOptions::default()
            },
            KdTreeOptions {
                max_leaf: 0,
                ..KdTreeOptions::default()
            },
        ] {
            assert!(matches!(
                KdTree::build(tris, &opts),
                Err(AccelError::InvalidOption { .. })
            ));
        }
    }
}
