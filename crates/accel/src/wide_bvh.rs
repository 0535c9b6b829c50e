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
    /// Child node index, or a leaf's first primitive.
    child: [u32; WIDTH],
    /// A leaf's primitive count; 0 for an interior child or an empty lane.
    count: [u32; WIDTH],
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
    refs: Vec<u32>,
    leaves: Vec<P::Leaf>,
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
                nodes[index].count[lane] = *count as u32;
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
            Ok((nodes, root_leaf, refs, leaves, stats))
        });
        let (nodes, root_leaf, refs, leaves, mut stats) = built?;
        stats.build_time = build_time;
        stats.memory_bytes = nodes.capacity() * size_of::<Node4>()
            + refs.capacity() * 4
            + leaves.capacity() * size_of::<P::Leaf>();
        Ok(Self {
            prims,
            nodes,
            root_leaf,
            refs,
            leaves,
            stats,
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    #[inline]
    fn leaf_range(&self, start: u32, count: u32) -> std::ops::Range<usize> {
        start as usize..start as usize + count as usize
    }

    fn traverse(&self, query: &RayQuery, any: bool) -> Option<Hit> {
        let ray = prepare(query)?;
        let t_min = query.t_min;
        let mut t_max = query.t_max;
        let mut best: Option<Hit> = None;

        // Test the primitives of a leaf, shrinking t_max; true when an any-hit query is done.
        let mut test_leaf = |range: std::ops::Range<usize>, t_max: &mut f32| -> bool {
            for (leaf, &r) in self.leaves[range.clone()].iter().zip(&self.refs[range]) {
                if let Some(h) = self.prims.intersect_leaf(leaf, &ray, t_min, *t_max) {
                    *t_max = h.t;
                    best = Some(h.on(r));
                    if any {
                        return true;
                    }
                }
            }
            false
        };

        if let Some((start, count)) = self.root_leaf {
            test_leaf(self.leaf_range(start, count), &mut t_max);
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
            // Children to descend, nearest first after sorting.
            let mut next = [(0u32, 0f32); WIDTH];
            let mut k = 0;
            let mut mask = hit_mask;
            while mask != 0 {
                let l = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if node.count[l] > 0 {
                    if test_leaf(self.leaf_range(node.child[l], node.count[l]), &mut t_max) {
                        return best;
                    }
                } else {
                    next[k] = (node.child[l], tn[l]);
                    k += 1;
                }
            }
            // Insertion sort by entry distance (at most four).
            for i in 1..k {
                let mut j = i;
                while j > 0 && next[j - 1].1 > next[j].1 {
                    next.swap(j - 1, j);
                    j -= 1;
                }
            }
            let mut advanced = false;
            if k > 0 && next[0].1 <= t_max {
                // Push the farther ones, farthest first, and descend into the nearest.
                for i in (1..k).rev() {
                    if next[i].1 <= t_max {
                        stack.push(next[i]);
                    }
                }
                current = next[0].0;
                advanced = true;
            }
            if !advanced {
                // Pop the nearest pending node that is not beyond the closest hit.
                loop {
                    let Some((n, t)) = stack.pop() else {
                        return best;
                    };
                    if t <= t_max {
                        current = n;
                        break;
                    }
                }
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
