//! The wide BVH: the binary SAH tree collapsed so that each node holds up to `W` (8 by
//! default, or 4) children, whose boxes are stored as structure-of-arrays and tested together.
//!
//! Collapsing follows Wald, Benthin and Boulos, *Getting Rid of Packets: Efficient SIMD
//! Single-Ray Traversal using Multi-branching BVHs*, IEEE Symposium on Interactive Ray
//! Tracing 2008: starting from a binary node's two children, the interior child with the
//! largest surface area is repeatedly replaced by its own two children until there are `W`.
//! One node visit then tests all the boxes with the same instructions: two SSE groups of four
//! for an 8-wide node, or one AVX group of eight where the CPU has AVX2 (detected at run
//! time; the traversal is then compiled for AVX2 as a whole). Both give the same hits.
//!
//! Leaves are packets of four triangles in structure-of-arrays form, tested together (see
//! [`Primitives::intersect_packet`]).
//!
//! Traversal visits hit children nearest first: leaves are tested at once (skipping those
//! that start beyond the closest hit so far), interior children sorted by entry distance and
//! the farther ones pushed with that distance, so that a popped node already farther than
//! the closest hit is skipped. The hit children's nodes are prefetched while the leaves are
//! tested.

use rayon::prelude::*;

use crate::bvh::{build_tree, gather_leaves, half_area, BuildNode, BvhOptions, STACK_SIZE};
use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::{PreparedRay, RayQuery};
use crate::slab::SlabRay;
use crate::stack::Stack;

mod lanes;
use lanes::LaneRay;
use luxel_math::Bounds3;

/// The widest node the traversal stack is sized for.
const MAX_WIDTH: usize = 8;

/// A node: `W` (4 or 8) child boxes as structure-of-arrays, and per child either a node
/// index (`count == 0`) or a leaf's primitive range. 128 bytes for 4, 256 for 8.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node<const W: usize> {
    /// `[min x, max x, min y, max y, min z, max z]`, each for the `W` lanes.
    bounds: [[f32; W]; 6],
    /// Child node index, or a leaf's first packet.
    child: [u32; W],
    /// A leaf's primitive count; 0 for an interior child or an empty lane.
    count: [u16; W],
    /// Bit `l` set when lane `l` is a leaf.
    leaf_mask: u32,
}

impl<const W: usize> Node<W> {
    const EMPTY: Self = Self {
        bounds: [
            [f32::INFINITY; W],
            [f32::NEG_INFINITY; W],
            [f32::INFINITY; W],
            [f32::NEG_INFINITY; W],
            [f32::INFINITY; W],
            [f32::NEG_INFINITY; W],
        ],
        child: [u32::MAX; W],
        count: [0; W],
        leaf_mask: 0,
    };

    fn set_bounds(&mut self, lane: usize, b: Bounds3) {
        self.bounds[0][lane] = b.min.x;
        self.bounds[1][lane] = b.max.x;
        self.bounds[2][lane] = b.min.y;
        self.bounds[3][lane] = b.max.y;
        self.bounds[4][lane] = b.min.z;
        self.bounds[5][lane] = b.max.z;
    }
}

/// A `W`-wide BVH (8 by default, or 4) over primitives `P`, collapsed from the binned-SAH
/// binary tree.
///
/// ```
/// use luxel_accel::{Accel, Ray, RayQuery, Triangles, WideBvh};
/// use luxel_math::{Point3, Vector3};
///
/// let positions = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
/// let indices = [[0, 1, 2]];
/// let tris = Triangles::new(&positions, &indices)?;
/// let bvh: WideBvh<_> = WideBvh::build(tris)?; // 8-wide; `WideBvh<_, 4>` for 4
/// let ray = Ray::new(Point3::new(0.25, 0.25, 1.0), Vector3::new(0.0, 0.0, -1.0));
/// let hit = bvh.closest_hit(&RayQuery::new(ray)).expect("a hit");
/// assert_eq!((hit.prim, hit.t), (0, 1.0));
/// # Ok::<(), luxel_accel::AccelError>(())
/// ```
#[derive(Debug)]
pub struct WideBvh<P: Primitives, const W: usize = 8> {
    prims: P,
    nodes: Vec<Node<W>>,
    /// When the whole tree is one leaf (at most `max_leaf_size` primitives), its range.
    root_leaf: Option<(u32, u32)>,
    /// Leaves as packets of up to four primitives; a leaf lane names its first packet and
    /// its primitive count.
    packets: Vec<P::Packet>,
    /// The primitive index of each packet lane (`u32::MAX` for an unused one).
    packet_ids: Vec<[u32; 4]>,
    stats: BuildStats,
    /// Queries use the AVX node test.
    avx: bool,
}

/// Whether the AVX node test can run: 8-wide nodes, on an x86-64 CPU with AVX2.
fn avx_available<const W: usize>() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        W == 8 && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Collapses the binary tree below `node` into `nodes`; returns the new node's index.
fn collapse<const W: usize>(
    node: &BuildNode,
    nodes: &mut Vec<Node<W>>,
    depth: usize,
    stats: &mut BuildStats,
) -> u32 {
    let BuildNode::Interior { children, .. } = node else {
        unreachable!("collapse starts at interior nodes");
    };
    // A fixed array, not a vector: no allocation per node (the slots past `len` are
    // placeholders).
    let mut slots: [&BuildNode; MAX_WIDTH] = [node; MAX_WIDTH];
    // Each slot's surface area if it is an interior node (a candidate to open), else -1.
    let mut areas = [-1.0f32; MAX_WIDTH];
    let area = |k: &BuildNode| match k {
        BuildNode::Interior { bounds, .. } => half_area(*bounds),
        BuildNode::Leaf { .. } => -1.0,
    };
    slots[0] = &children[0];
    slots[1] = &children[1];
    areas[0] = area(slots[0]);
    areas[1] = area(slots[1]);
    let mut len = 2;
    while len < W {
        // Open the interior child with the largest surface area (the last on a tie).
        let mut pick = None;
        let mut best = -1.0f32;
        for (i, &a) in areas[..len].iter().enumerate() {
            if a >= 0.0 && a >= best {
                pick = Some(i);
                best = a;
            }
        }
        let Some(i) = pick else { break };
        let BuildNode::Interior { children, .. } = slots[i] else {
            unreachable!()
        };
        slots[i] = &children[0];
        slots[len] = &children[1];
        areas[i] = area(slots[i]);
        areas[len] = area(slots[len]);
        len += 1;
    }
    let kids = &slots[..len];
    let index = nodes.len();
    nodes.push(Node::EMPTY);
    stats.max_depth = stats.max_depth.max(depth);
    for (lane, kid) in kids.iter().enumerate() {
        nodes[index].set_bounds(lane, kid.bounds());
        match kid {
            BuildNode::Leaf { start, count, .. } => {
                stats.leaves += 1;
                stats.max_leaf_size = stats.max_leaf_size.max(*count);
                nodes[index].child[lane] = *start as u32;
                // At most `max_leaf_size` <= 64.
                nodes[index].count[lane] = *count as u16;
                nodes[index].leaf_mask |= 1 << lane;
            }
            BuildNode::Interior { .. } => {
                let c = collapse(kid, nodes, depth + 1, stats);
                nodes[index].child[lane] = c;
            }
        }
    }
    index as u32
}

/// Asks the cache for the child nodes in `mask` while the leaves are tested.
#[inline(always)]
fn prefetch_children<const W: usize>(nodes: &[Node<W>], node: &Node<W>, mut mask: u32) {
    #[cfg(target_arch = "x86_64")]
    while mask != 0 {
        let l = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        // No bounds check: a prefetch of any address is harmless (child indices are in
        // range anyway), and `wrapping_add` computes the address without dereferencing.
        let p = nodes
            .as_ptr()
            .wrapping_add(node.child[l] as usize)
            .cast::<i8>();
        // SAFETY: SSE is x86-64 baseline, and a prefetch never faults or reads into the
        // program: it only hints the cache.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            for line in 0..size_of::<Node<W>>() / 64 {
                _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line));
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (nodes, node, mask);
}

impl<P: Primitives, const W: usize> WideBvh<P, W> {
    /// Builds with default options.
    ///
    /// # Errors
    /// Only for more than `u32::MAX` primitives.
    pub fn build(prims: P) -> Result<Self, AccelError> {
        Self::build_with(prims, &Self::default_options())
    }

    /// The options [`Self::build`] uses: the binary BVH's defaults, with the SAH counting a
    /// leaf's cost in packets of four (`leaf_block = 4`), since that is how it is tested.
    #[must_use]
    pub fn default_options() -> BvhOptions {
        BvhOptions {
            leaf_block: 4,
            ..BvhOptions::default()
        }
    }

    /// Builds the binary tree with `opts`, then collapses it.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range; too many primitives.
    pub fn build_with(prims: P, opts: &BvhOptions) -> Result<Self, AccelError> {
        const { assert!(W == 4 || W == 8, "a wide BVH is 4 or 8 wide") };
        let (built, build_time) = timed(|| -> Result<_, AccelError> {
            let (root, refs) = build_tree(&prims, opts)?;
            let leaves = gather_leaves(&prims, &refs);
            let mut stats = BuildStats {
                primitives: refs.len(),
                references: refs.len(),
                ..BuildStats::default()
            };
            let mut nodes = Vec::new();
            let mut root_leaf = None;
            match &root {
                None => {}
                Some(BuildNode::Leaf { start, count, .. }) => {
                    root_leaf = Some((*start as u32, *count as u32));
                    stats.leaves = 1;
                    stats.max_leaf_size = *count;
                }
                Some(r) => {
                    collapse(r, &mut nodes, 0, &mut stats);
                }
            }
            stats.nodes = nodes.len() + stats.leaves;
            // Pack each leaf's primitives, four to a packet, and point the leaf at them: each
            // packet's range of primitives (and each leaf's first packet) by a running sum,
            // then the packets themselves in parallel, straight into their places.
            let mut chunks: Vec<(u32, u32)> = Vec::with_capacity(refs.len().div_ceil(4) + 1);
            let mut push_leaf = |start: u32, count: u32| {
                let first = chunks.len() as u32;
                let end = start + count;
                let mut c = start;
                while c < end {
                    chunks.push((c, (end - c).min(4)));
                    c += 4;
                }
                first
            };
            for node in &mut nodes {
                for lane in 0..W {
                    let count = u32::from(node.count[lane]);
                    if count > 0 {
                        node.child[lane] = push_leaf(node.child[lane], count);
                    }
                }
            }
            let root_leaf = root_leaf.map(|(start, count)| (push_leaf(start, count), count));
            let (prims, leaves, refs) = (&prims, &leaves, &refs);
            let mut packets: Vec<P::Packet> = Vec::new();
            let mut packet_ids: Vec<[u32; 4]> = Vec::new();
            chunks
                .par_iter()
                .with_min_len(1024)
                .map(|&(start, len)| {
                    let (start, stop) = (start as usize, (start + len) as usize);
                    let mut ids = [u32::MAX; 4];
                    ids[..stop - start].copy_from_slice(&refs[start..stop]);
                    (prims.pack(&leaves[start..stop]), ids)
                })
                .unzip_into_vecs(&mut packets, &mut packet_ids);
            Ok((nodes, root_leaf, packets, packet_ids, stats))
        });
        let (nodes, root_leaf, packets, packet_ids, mut stats) = built?;
        stats.build_time = build_time;
        stats.memory_bytes = nodes.capacity() * size_of::<Node<W>>()
            + packets.capacity() * size_of::<P::Packet>()
            + packet_ids.capacity() * size_of::<[u32; 4]>();
        Ok(Self {
            prims,
            nodes,
            root_leaf,
            packets,
            packet_ids,
            stats,
            avx: avx_available::<W>(),
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    /// Tests the `count` primitives of a leaf from packet `first` on, shrinking `t_max` and
    /// updating `best`; true when an any-hit query is done.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn test_leaf(
        &self,
        first: u32,
        count: u32,
        ray: &PreparedRay,
        t_min: f32,
        t_max: &mut f32,
        any: bool,
        best: &mut Option<Hit>,
    ) -> bool {
        let mut remaining = count as usize;
        let mut p = first as usize;
        while remaining > 0 {
            let n = remaining.min(4);
            if let Some((lane, h)) =
                self.prims
                    .intersect_packet(&self.packets[p], n, ray, t_min, t_max, any)
            {
                *best = Some(h.on(self.packet_ids[p][lane]));
                if any {
                    return true;
                }
            }
            remaining -= n;
            p += 1;
        }
        false
    }

    /// Whether queries use the AVX node test (8-wide nodes on a CPU with AVX2).
    #[must_use]
    pub fn uses_avx(&self) -> bool {
        self.avx
    }

    /// The same tree, with the AVX node test when `on` and the CPU supports it, else the
    /// SSE one; both find exactly the same hits (for comparing them).
    #[must_use]
    pub fn with_avx(mut self, on: bool) -> Self {
        self.avx = on && avx_available::<W>();
        self
    }

    fn traverse(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where `avx_available` found AVX2 (and so AVX).
            return unsafe { self.traverse_avx(query, any) };
        }
        self.traverse_with::<false>(query, any)
    }

    /// The traversal compiled for AVX2, with the 8-lane node test.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    unsafe fn traverse_avx(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        self.traverse_with::<true>(query, any)
    }

    #[inline(always)]
    fn traverse_with<const AVX: bool>(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        let ray = prepare(query)?;
        let t_min = query.t_min;
        let mut t_max = query.t_max;
        let mut best: Option<Hit> = None;

        // Test the primitives of a leaf, shrinking t_max; true when an any-hit query is done.
        let test_leaf = |first: u32, count: u32, t_max: &mut f32, best: &mut Option<Hit>| {
            self.test_leaf(first, count, &ray, t_min, t_max, any, best)
        };

        if let Some((first, count)) = self.root_leaf {
            test_leaf(first, count, &mut t_max, &mut best);
            return best;
        }
        if self.nodes.is_empty() {
            return None;
        }

        let lanes = LaneRay::new(&SlabRay::new(&ray));
        let mut stack: Stack<(u32, f32), { STACK_SIZE * (MAX_WIDTH - 1) + 1 }> = Stack::new();
        let mut current = 0u32;
        loop {
            let node = &self.nodes[current as usize];
            #[cfg(target_arch = "x86_64")]
            let (tn, hit_mask) = if AVX {
                // SAFETY: `AVX` is true only inside `traverse_avx`, whose caller checked AVX2.
                unsafe { lanes.test_avx(&node.bounds, t_min, t_max) }
            } else {
                lanes.test(&node.bounds, t_min, t_max)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let (tn, hit_mask) = lanes.test(&node.bounds, t_min, t_max);
            prefetch_children(&self.nodes, node, hit_mask & !node.leaf_mask);
            // Leaves first, nearest first: they shrink t_max before the children are
            // ordered, and a leaf beyond the closest hit so far is skipped.
            let mut leaves = hit_mask & node.leaf_mask;
            while leaves != 0 {
                let l = leaves.trailing_zeros() as usize;
                leaves &= leaves - 1;
                if tn[l] <= t_max
                    && test_leaf(
                        node.child[l],
                        u32::from(node.count[l]),
                        &mut t_max,
                        &mut best,
                    )
                {
                    return best;
                }
            }
            // Then the interior children, nearest first; the common cases of one and two
            // children without a sort.
            let mut inner = hit_mask & !node.leaf_mask;
            let mut next = None;
            match inner.count_ones() {
                0 => {}
                1 => {
                    let l = inner.trailing_zeros() as usize;
                    if tn[l] <= t_max {
                        next = Some(node.child[l]);
                    }
                }
                2 => {
                    let a = inner.trailing_zeros() as usize;
                    let b = (inner & (inner - 1)).trailing_zeros() as usize;
                    let (near, far) = if tn[b] < tn[a] { (b, a) } else { (a, b) };
                    if tn[far] <= t_max {
                        stack.push((node.child[far], tn[far]));
                    }
                    if tn[near] <= t_max {
                        next = Some(node.child[near]);
                    }
                }
                _ => {
                    let mut kids = [(0u32, 0f32); MAX_WIDTH];
                    let mut k = 0;
                    while inner != 0 {
                        let l = inner.trailing_zeros() as usize;
                        inner &= inner - 1;
                        kids[k] = (node.child[l], tn[l]);
                        k += 1;
                    }
                    // Insertion sort by entry distance (three to eight).
                    for i in 1..k {
                        let mut j = i;
                        while j > 0 && kids[j - 1].1 > kids[j].1 {
                            kids.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                    // Push the farther ones, farthest first; descend into the nearest.
                    for &kid in kids[1..k].iter().rev() {
                        if kid.1 <= t_max {
                            stack.push(kid);
                        }
                    }
                    if kids[0].1 <= t_max {
                        next = Some(kids[0].0);
                    }
                }
            }
            match next {
                Some(n) => current = n,
                None => loop {
                    // Pop the nearest pending node that is not beyond the closest hit.
                    let Some((n, t)) = stack.pop() else {
                        return best;
                    };
                    if t <= t_max {
                        current = n;
                        break;
                    }
                },
            }
        }
    }
}

impl<P: Primitives, const W: usize> Accel for WideBvh<P, W> {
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
