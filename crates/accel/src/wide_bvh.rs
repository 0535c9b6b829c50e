//! The 4-wide BVH: the binary SAH tree collapsed so that each node holds up to four
//! children, whose boxes are stored as structure-of-arrays and tested together.
//!
//! Collapsing follows Wald, Benthin and Boulos, *Getting Rid of Packets: Efficient SIMD
//! Single-Ray Traversal using Multi-branching BVHs*, IEEE Symposium on Interactive Ray
//! Tracing 2008: starting from a binary node's two children, the interior child with the
//! largest surface area is repeatedly replaced by its own two children until there are four.
//! One node visit then tests four boxes with the same instructions (the compiler vectorizes
//! the lane loops), halving the depth and the number of visits of the binary tree.
//!
//! Traversal visits hit children nearest first: leaves are tested at once, interior children
//! sorted by entry distance and the farther ones pushed with that distance, so that a popped
//! node already farther than the closest hit is skipped.

use crate::bvh::{build_tree, gather_leaves, half_area, BuildNode, BvhOptions, STACK_SIZE};
use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;
use crate::slab::SlabRay;
use crate::stack::Stack;

mod lanes;
use lanes::LaneRay;
use luxel_math::Bounds3;

const WIDTH: usize = 4;

/// A node: four child boxes as structure-of-arrays, and per child either a node index
/// (`count == 0`) or a leaf's primitive range. 128 bytes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node4 {
    /// `[min x, max x, min y, max y, min z, max z]`, each for the four lanes.
    bounds: [[f32; WIDTH]; 6],
    /// Child node index, or a leaf's first packet.
    child: [u32; WIDTH],
    /// A leaf's primitive count; 0 for an interior child or an empty lane.
    count: [u16; WIDTH],
    /// Bit `l` set when lane `l` is a leaf.
    leaf_mask: u32,
}

impl Node4 {
    const EMPTY: Node4 = Node4 {
        bounds: [
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
            [f32::INFINITY; WIDTH],
            [f32::NEG_INFINITY; WIDTH],
        ],
        child: [u32::MAX; WIDTH],
        count: [0; WIDTH],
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

/// A 4-wide BVH over primitives `P`, collapsed from the binned-SAH binary tree.
#[derive(Debug)]
pub struct WideBvh<P: Primitives> {
    prims: P,
    nodes: Vec<Node4>,
    /// When the whole tree is one leaf (at most `max_leaf_size` primitives), its range.
    root_leaf: Option<(u32, u32)>,
    /// Leaves as packets of up to four primitives; a leaf lane names its first packet and
    /// its primitive count.
    packets: Vec<P::Packet>,
    /// The primitive index of each packet lane (`u32::MAX` for an unused one).
    packet_ids: Vec<[u32; 4]>,
    stats: BuildStats,
}

/// Collapses the binary tree below `node` into `nodes`; returns the new node's index.
fn collapse(node: &BuildNode, nodes: &mut Vec<Node4>, depth: usize, stats: &mut BuildStats) -> u32 {
    let BuildNode::Interior { children, .. } = node else {
        unreachable!("collapse starts at interior nodes");
    };
    let mut kids: Vec<&BuildNode> = vec![&children[0], &children[1]];
    while kids.len() < WIDTH {
        // Open the interior child with the largest surface area.
        let pick = kids
            .iter()
            .enumerate()
            .filter(|(_, k)| matches!(k, BuildNode::Interior { .. }))
            .max_by(|a, b| half_area(a.1.bounds()).total_cmp(&half_area(b.1.bounds())))
            .map(|(i, _)| i);
        let Some(i) = pick else { break };
        let BuildNode::Interior { children, .. } = kids[i] else {
            unreachable!()
        };
        kids[i] = &children[0];
        kids.push(&children[1]);
    }
    let index = nodes.len();
    nodes.push(Node4::EMPTY);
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

impl<P: Primitives> WideBvh<P> {
    /// Builds with default options.
    ///
    /// # Errors
    /// Only for more than `u32::MAX` primitives.
    pub fn build(prims: P) -> Result<Self, AccelError> {
        Self::build_with(prims, &BvhOptions::default())
    }

    /// Builds the binary tree with `opts`, then collapses it.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range; too many primitives.
    pub fn build_with(prims: P, opts: &BvhOptions) -> Result<Self, AccelError> {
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
            // Pack each leaf's primitives, four to a packet, and point the leaf at them.
            let mut packets = Vec::new();
            let mut packet_ids = Vec::new();
            let mut pack_range = |start: usize, count: usize| -> u32 {
                let first = packets.len() as u32;
                for chunk in (start..start + count).step_by(4) {
                    let end = (chunk + 4).min(start + count);
                    packets.push(prims.pack(&leaves[chunk..end]));
                    let mut ids = [u32::MAX; 4];
                    ids[..end - chunk].copy_from_slice(&refs[chunk..end]);
                    packet_ids.push(ids);
                }
                first
            };
            for node in &mut nodes {
                for lane in 0..WIDTH {
                    if node.count[lane] > 0 {
                        node.child[lane] =
                            pack_range(node.child[lane] as usize, node.count[lane] as usize);
                    }
                }
            }
            let root_leaf = root_leaf.map(|(s, c)| (pack_range(s as usize, c as usize), c));
            Ok((nodes, root_leaf, packets, packet_ids, stats))
        });
        let (nodes, root_leaf, packets, packet_ids, mut stats) = built?;
        stats.build_time = build_time;
        stats.memory_bytes = nodes.capacity() * size_of::<Node4>()
            + packets.capacity() * size_of::<P::Packet>()
            + packet_ids.capacity() * size_of::<[u32; 4]>();
        Ok(Self {
            prims,
            nodes,
            root_leaf,
            packets,
            packet_ids,
            stats,
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    fn traverse(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        let ray = prepare(query)?;
        let t_min = query.t_min;
        let mut t_max = query.t_max;
        let mut best: Option<Hit> = None;

        // Test the primitives of a leaf, shrinking t_max; true when an any-hit query is done.
        let mut test_leaf = |first: u32, count: u32, t_max: &mut f32| -> bool {
            let mut remaining = count as usize;
            let mut p = first as usize;
            while remaining > 0 {
                let n = remaining.min(4);
                if let Some((lane, h)) =
                    self.prims
                        .intersect_packet(&self.packets[p], n, &ray, t_min, t_max, any)
                {
                    best = Some(h.on(self.packet_ids[p][lane]));
                    if any {
                        return true;
                    }
                }
                remaining -= n;
                p += 1;
            }
            false
        };

        if let Some((first, count)) = self.root_leaf {
            test_leaf(first, count, &mut t_max);
            return best;
        }
        if self.nodes.is_empty() {
            return None;
        }

        let lanes = LaneRay::new(&SlabRay::new(&ray));
        let mut stack: Stack<(u32, f32), { STACK_SIZE * (WIDTH - 1) + 1 }> = Stack::new();
        let mut current = 0u32;
        loop {
            let node = &self.nodes[current as usize];
            let (tn, hit_mask) = lanes.test(&node.bounds, t_min, t_max);
            // Leaves first, in lane order: they shrink t_max before the children are ordered.
            let mut leaves = hit_mask & node.leaf_mask;
            while leaves != 0 {
                let l = leaves.trailing_zeros() as usize;
                leaves &= leaves - 1;
                if test_leaf(node.child[l], u32::from(node.count[l]), &mut t_max) {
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
                    let mut kids = [(0u32, 0f32); WIDTH];
                    let mut k = 0;
                    while inner != 0 {
                        let l = inner.trailing_zeros() as usize;
                        inner &= inner - 1;
                        kids[k] = (node.child[l], tn[l]);
                        k += 1;
                    }
                    // Insertion sort by entry distance (three or four).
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

impl<P: Primitives> Accel for WideBvh<P> {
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
