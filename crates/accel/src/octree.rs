//! An octree over primitive bounds, traversed front to back.
//!
//! Glassner, *Space Subdivision for Fast Ray Tracing*, IEEE CG&A 4(10), 1984: the scene box
//! is split at its centre into eight children, recursively, and a primitive is stored in
//! every child its closed bounds overlap. Traversal follows the order of Revelles, Ureña and
//! Lastra, *An Efficient Parametric Algorithm for Octree Traversal* (WSCG 2000) in spirit:
//! children are visited in the order the ray enters them, here by sorting the children's
//! entry `t`s, which the slab intervals of the node's three planes per axis give at once.
//!
//! # Shape of the tree
//! - The root is the scene's bounding box, not a cube. A node splits only the axes at least
//!   half as long as its longest one, so a flat or elongated box is split like a quadtree or
//!   a binary tree until its cells become roughly cubic, and an axis of zero width is never
//!   split (a flat scene does not duplicate every primitive into both halves of nothing).
//!   A node has `2^k` children for the `k` axes it splits, stored contiguously.
//! - A node becomes a leaf when it holds at most `max_leaf` primitives, at depth
//!   `max_depth`, or when splitting would not help: some child would receive every
//!   primitive while the split at least doubles the references (it reduces nothing:
//!   identical primitives, primitives sharing one point), the expected number of primitive tests
//!   would not drop (`sum_i SA(child_i) / SA(node) * n_i >= n`, the surface area
//!   heuristic's estimate for a ray crossing the node), or the references would exceed the
//!   cap `refs_per_prim * n + refs_extra`. Nodes are split breadth first, so when the cap
//!   binds, it binds on the deepest level rather than starving one side of the tree.
//!
//! # Statistics
//! [`BuildStats::nodes`] counts every node, the empty children of a split included;
//! [`BuildStats::leaves`] counts every leaf, empty ones included; `memory_bytes` is the
//! capacity of the node array (8 bytes a node) and of the reference array.
//!
//! Build: `O(n)` work per level, at most `max_depth` levels, at most `cap` references alive
//! at any time, so `O(max_depth * cap)` time and `O(cap)` memory in the worst case.
//! Query: a fixed-size stack (at most 7 entries per level), no allocation.
//!
//! Exactness is as in the [grid](crate::grid): leaves test their primitives over the whole
//! remaining interval, a node is skipped only when it begins after the best hit by more than
//! the slack, and child slabs are inclusive, so flat nodes and rays lying in a splitting
//! plane are handled.

use std::collections::VecDeque;

use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;
use crate::spatial::{check_range, diagonal_length, reference_cap, Hittable, TraversalRay};
use luxel_math::{Bounds3, Point3};

/// The largest `max_depth` (the traversal stack is sized for it).
pub const MAX_DEPTH_LIMIT: usize = 24;

/// Traversal stack entries: at most 8 children pushed per level, one of them popped.
const STACK_SIZE: usize = 7 * MAX_DEPTH_LIMIT + 8;

/// Marks a leaf in [`Node::b`].
const LEAF: u32 = 1 << 31;

/// Build options of an [`Octree`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OctreeOptions {
    /// A node with at most this many primitives is a leaf. Default `8`; range
    /// `1..=2^20`.
    pub max_leaf: usize,
    /// The deepest level (the root is level 0). Default `16`; range `0..=24`
    /// ([`MAX_DEPTH_LIMIT`]): at depth 24 a node spans `2^-24` of the scene, finer than
    /// `f32` resolves.
    pub max_depth: usize,
    /// References allowed per primitive: at most `refs_per_prim * n + refs_extra` (and at
    /// most `u32::MAX`) primitive references; splits that would exceed it are not made.
    /// Default `16`; range `1..=65536`.
    pub refs_per_prim: usize,
    /// References allowed beyond `refs_per_prim * n`. Default `2^20`; range
    /// `0..=u32::MAX`.
    pub refs_extra: usize,
}

impl Default for OctreeOptions {
    fn default() -> Self {
        Self {
            max_leaf: 8,
            max_depth: 16,
            refs_per_prim: 16,
            refs_extra: 1 << 20,
        }
    }
}

impl OctreeOptions {
    /// Checks every option against its documented range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_range(
            "max_leaf",
            self.max_leaf,
            1,
            1 << 20,
            "1 <= max_leaf <= 2^20",
        )?;
        check_range(
            "max_depth",
            self.max_depth,
            0,
            MAX_DEPTH_LIMIT,
            "0 <= max_depth <= 24",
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
}

/// A node in 8 bytes. Leaf: `a` = offset into the reference array, `b` = `LEAF | count`.
/// Interior: `a` = index of the first of its `2^k` children, `b` = the mask of split axes
/// (bit `i` for axis `i`, nonzero).
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    a: u32,
    b: u32,
}

/// The splitting coordinate of `[lo, hi]`; the same expression in build and traversal.
#[inline]
fn center(lo: f32, hi: f32) -> f32 {
    0.5 * lo + 0.5 * hi
}

/// The octant (bit `i` set: the upper half along axis `i`) of the `j`-th child of a node
/// splitting the axes in `mask`: the bits of `j` deposited in the positions of `mask`.
#[inline]
fn octant(j: u32, mask: u32) -> u32 {
    let mut oct = 0;
    let mut bit = 0;
    for axis in 0..3 {
        if mask >> axis & 1 == 1 {
            oct |= (j >> bit & 1) << axis;
            bit += 1;
        }
    }
    oct
}

/// The axes a node `[lo, hi]` splits: those at least half as long as its longest axis, with
/// a centre strictly inside (so both halves are proper).
fn split_mask(lo: [f32; 3], hi: [f32; 3]) -> u32 {
    let ext: [f64; 3] = std::array::from_fn(|a| f64::from(hi[a]) - f64::from(lo[a]));
    let longest = ext[0].max(ext[1]).max(ext[2]);
    let mut mask = 0;
    for a in 0..3 {
        let c = center(lo[a], hi[a]);
        if ext[a] > 0.0 && ext[a] >= 0.5 * longest && lo[a] < c && c < hi[a] {
            mask |= 1 << a;
        }
    }
    mask
}

/// The box of the child in octant `oct` of `[lo, hi]` split along `mask`.
#[inline]
fn child_box(lo: [f32; 3], hi: [f32; 3], mask: u32, oct: u32) -> ([f32; 3], [f32; 3]) {
    let mut clo = lo;
    let mut chi = hi;
    for a in 0..3 {
        if mask >> a & 1 == 1 {
            let c = center(lo[a], hi[a]);
            if oct >> a & 1 == 1 {
                clo[a] = c;
            } else {
                chi[a] = c;
            }
        }
    }
    (clo, chi)
}

/// Surface area of `[lo, hi]` in `f64`.
fn area(lo: [f32; 3], hi: [f32; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|a| f64::from(hi[a]) - f64::from(lo[a]));
    2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
}

/// An octree over a set of primitives. See the [module documentation](self).
#[derive(Debug)]
pub struct Octree<P> {
    prims: P,
    /// Node 0 is the root (none without primitives).
    nodes: Vec<Node>,
    /// Primitive indices, leaf after leaf.
    refs: Vec<u32>,
    root_lo: [f32; 3],
    root_hi: [f32; 3],
    diag: f32,
    stats: BuildStats,
}

/// What a build produces, before the primitives move in.
struct Parts {
    nodes: Vec<Node>,
    refs: Vec<u32>,
    root_lo: [f32; 3],
    root_hi: [f32; 3],
    diag: f32,
    stats: BuildStats,
}

/// A node waiting to be split or made a leaf.
struct Work {
    node: usize,
    /// Indices into the hittable list.
    prims: Vec<u32>,
    lo: [f32; 3],
    hi: [f32; 3],
    depth: usize,
}

/// A traversal stack entry: a node, the `t` at which the ray enters it, and its box.
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    node: u32,
    enter: f32,
    lo: [f32; 3],
    hi: [f32; 3],
}

impl<P: Primitives> Octree<P> {
    /// Builds the octree, breadth first. See the [module documentation](self) for the
    /// stopping rules and the cost.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range (see [`OctreeOptions`]);
    /// [`AccelError::TooManyPrimitives`] beyond `2^31 - 1` hittable primitives.
    pub fn build(prims: P, opts: &OctreeOptions) -> Result<Self, AccelError> {
        opts.validate()?;
        let (parts, build_time) = timed(|| build_parts(&prims, opts));
        let Parts {
            nodes,
            refs,
            root_lo,
            root_hi,
            diag,
            mut stats,
        } = parts?;
        stats.build_time = build_time;
        Ok(Self {
            prims,
            nodes,
            refs,
            root_lo,
            root_hi,
            diag,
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
        let (enter, _) = tr.clip_box(
            Point3::from_array(self.root_lo),
            Point3::from_array(self.root_hi),
            query.t_min,
            query.t_max,
        )?;
        let mut stack = [Entry::default(); STACK_SIZE];
        stack[0] = Entry {
            node: 0,
            enter,
            lo: self.root_lo,
            hi: self.root_hi,
        };
        let mut sp = 1;
        let mut t_hit = query.t_max;
        let mut best = None;
        let mut mailbox = [u32::MAX; 8];
        let mut slot = 0usize;
        while sp > 0 {
            sp -= 1;
            let e = stack[sp];
            // Entries are in front-to-back order, but skipping (rather than stopping) is
            // exact whatever the order.
            if e.enter > t_hit + tr.slack(t_hit) {
                continue;
            }
            let node = self.nodes[e.node as usize];
            if node.b & LEAF != 0 {
                let start = node.a as usize;
                let count = (node.b & !LEAF) as usize;
                for &id in &self.refs[start..start + count] {
                    if mailbox.contains(&id) {
                        continue;
                    }
                    mailbox[slot & 7] = id;
                    slot = slot.wrapping_add(1);
                    if let Some(h) = self.prims.intersect(id as usize, &ray, query.t_min, t_hit) {
                        if ANY {
                            return Some(h.on(id));
                        }
                        t_hit = h.t;
                        best = Some(h.on(id));
                    }
                }
                continue;
            }
            let mask = node.b;
            // Per axis, the slab intervals of the lower and upper halves (equal to the whole
            // node's on axes that are not split).
            let mut slab = [[(0.0f32, 0.0f32); 2]; 3];
            for (a, halves) in slab.iter_mut().enumerate() {
                let (lo, hi) = (e.lo[a], e.hi[a]);
                let split = mask >> a & 1 == 1;
                let c = if split { center(lo, hi) } else { hi };
                let (o, inv) = (tr.o[a], tr.inv[a]);
                if inv.is_infinite() {
                    let inside = |l: f32, h: f32| {
                        if l <= o && o <= h {
                            (f32::NEG_INFINITY, f32::INFINITY)
                        } else {
                            (f32::INFINITY, f32::NEG_INFINITY)
                        }
                    };
                    *halves = [inside(lo, c), inside(if split { c } else { lo }, hi)];
                } else {
                    let t_lo = (lo - o) * inv;
                    let t_hi = (hi - o) * inv;
                    let t_c = if split { (c - o) * inv } else { t_hi };
                    let t_c_up = if split { t_c } else { t_lo };
                    *halves = if inv > 0.0 {
                        [(t_lo, t_c), (t_c_up, t_hi)]
                    } else {
                        [(t_c, t_lo), (t_hi, t_c_up)]
                    }
                }
            }
            let k = mask.count_ones();
            let mut order = [(0.0f32, 0u32); 8];
            let mut len = 0;
            for j in 0..1u32 << k {
                let oct = octant(j, mask);
                let mut t0 = query.t_min;
                let mut t1 = t_hit;
                for (a, s) in slab.iter().enumerate() {
                    let (s0, s1) = s[(oct >> a & 1) as usize];
                    t0 = t0.max(s0);
                    t1 = t1.min(s1);
                }
                if t0 <= t1 + tr.slack(t1) {
                    // Insertion sort by entry t: children visited front to back.
                    let mut i = len;
                    while i > 0 && order[i - 1].0 > t0 {
                        order[i] = order[i - 1];
                        i -= 1;
                    }
                    order[i] = (t0, j);
                    len += 1;
                }
            }
            // Push back to front, so the nearest child is popped first.
            for &(t0, j) in order[..len].iter().rev() {
                let (lo, hi) = child_box(e.lo, e.hi, mask, octant(j, mask));
                stack[sp] = Entry {
                    node: node.a + j,
                    enter: t0,
                    lo,
                    hi,
                };
                sp += 1;
            }
        }
        best
    }
}

/// Builds the nodes breadth first.
fn build_parts<P: Primitives>(prims: &P, opts: &OctreeOptions) -> Result<Parts, AccelError> {
    let hittable = Hittable::collect(prims, (LEAF - 1) as usize)?;
    let n = hittable.len();
    if n == 0 {
        return Ok(Parts {
            nodes: Vec::new(),
            refs: Vec::new(),
            root_lo: [0.0; 3],
            root_hi: [0.0; 3],
            diag: 0.0,
            stats: BuildStats::default(),
        });
    }
    let scene = hittable.scene;
    let root_lo = scene.min.to_array();
    let root_hi = scene.max.to_array();
    let cap = reference_cap(n, opts.refs_per_prim, opts.refs_extra);

    let mut nodes = vec![Node::default()];
    let mut refs: Vec<u32> = Vec::new();
    let mut queue = VecDeque::new();
    queue.push_back(Work {
        node: 0,
        prims: (0..n as u32).collect(),
        lo: root_lo,
        hi: root_hi,
        depth: 0,
    });
    // References in leaves plus those waiting in the queue.
    let mut live = n;
    let mut stats = BuildStats {
        primitives: n,
        ..BuildStats::default()
    };
    while let Some(w) = queue.pop_front() {
        let count = w.prims.len();
        let mask = if count <= opts.max_leaf || w.depth >= opts.max_depth {
            0
        } else {
            split_mask(w.lo, w.hi)
        };
        if mask != 0 {
            if let Some(children) = split(&hittable.bounds, &w, mask, live, cap) {
                let first = nodes.len();
                // At most 2^31 - 1 primitives, each in a bounded number of leaves: the node
                // count stays far below u32::MAX (every split adds at least one reference).
                nodes[w.node] = Node {
                    a: first as u32,
                    b: mask,
                };
                let sum: usize = children.iter().map(Vec::len).sum();
                live = live - count + sum;
                nodes.resize(first + children.len(), Node::default());
                for (j, prims) in children.into_iter().enumerate() {
                    let (lo, hi) = child_box(w.lo, w.hi, mask, octant(j as u32, mask));
                    queue.push_back(Work {
                        node: first + j,
                        prims,
                        lo,
                        hi,
                        depth: w.depth + 1,
                    });
                }
                continue;
            }
        }
        // A leaf. Its offset fits: refs.len() <= cap <= u32::MAX.
        nodes[w.node] = Node {
            a: refs.len() as u32,
            b: LEAF | count as u32,
        };
        refs.extend(w.prims.iter().map(|&i| hittable.ids[i as usize]));
        stats.leaves += 1;
        stats.max_depth = stats.max_depth.max(w.depth);
        stats.max_leaf_size = stats.max_leaf_size.max(count);
    }
    nodes.shrink_to_fit();
    refs.shrink_to_fit();
    stats.nodes = nodes.len();
    stats.references = refs.len();
    stats.memory_bytes = nodes.capacity() * std::mem::size_of::<Node>()
        + refs.capacity() * std::mem::size_of::<u32>();
    Ok(Parts {
        nodes,
        refs,
        root_lo,
        root_hi,
        diag: diagonal_length(scene),
        stats,
    })
}

/// The children's primitive lists of splitting `w` along `mask`, or `None` when the split
/// should not be made (see the module documentation).
fn split(
    bounds: &[Bounds3],
    w: &Work,
    mask: u32,
    live: usize,
    cap: usize,
) -> Option<Vec<Vec<u32>>> {
    let k = mask.count_ones();
    let count = w.prims.len();
    let c: [f32; 3] = std::array::from_fn(|a| center(w.lo[a], w.hi[a]));
    let mut children: Vec<Vec<u32>> = vec![Vec::new(); 1 << k];
    for &i in &w.prims {
        let b = &bounds[i as usize];
        // Per split axis (in mask order), which halves the bounds overlap (closed).
        let mut sides = [[false; 2]; 3];
        let mut bit = 0;
        for (a, &ca) in c.iter().enumerate() {
            if mask >> a & 1 == 1 {
                sides[bit] = [b.min[a] <= ca, b.max[a] >= ca];
                bit += 1;
            }
        }
        for (j, list) in children.iter_mut().enumerate() {
            if (0..k as usize).all(|bit| sides[bit][j >> bit & 1]) {
                list.push(i);
            }
        }
    }
    let sum: usize = children.iter().map(Vec::len).sum();
    let largest = children.iter().map(Vec::len).max().unwrap_or(0);
    if largest == count && sum >= 2 * count {
        // Copies without any reduction: some child gets everything, and the split at least
        // doubles the references (identical primitives, primitives sharing one point). A
        // cluster that lands in one child with a few large primitives spilling into the
        // others is still split: the cluster may separate further down.
        return None;
    }
    if live - count + sum > cap {
        return None;
    }
    let node_area = area(w.lo, w.hi);
    if node_area > 0.0 {
        let expected: f64 = children
            .iter()
            .enumerate()
            .map(|(j, list)| {
                let (lo, hi) = child_box(w.lo, w.hi, mask, octant(j as u32, mask));
                area(lo, hi) * list.len() as f64
            })
            .sum();
        if expected >= node_area * count as f64 {
            return None;
        }
    }
    Some(children)
}

impl<P: Primitives> Accel for Octree<P> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::Triangles;
    use crate::ray::Ray;
    use crate::BruteForce;
    use luxel_math::Vector3;

    #[test]
    fn octants_deposit_bits_in_mask_order() {
        assert_eq!(octant(0b11, 0b101), 0b101);
        assert_eq!(octant(0b01, 0b110), 0b010);
        assert_eq!(octant(0b10, 0b110), 0b100);
        for j in 0..8 {
            assert_eq!(octant(j, 0b111), j);
        }
    }

    #[test]
    fn split_axes_follow_the_box_shape() {
        assert_eq!(split_mask([0.0; 3], [1.0; 3]), 0b111);
        assert_eq!(split_mask([0.0; 3], [1.0, 1.0, 0.0]), 0b011);
        assert_eq!(split_mask([0.0; 3], [4.0, 1.0, 1.0]), 0b001);
        assert_eq!(split_mask([0.0; 3], [0.0; 3]), 0);
        // An axis one ulp wide has no centre strictly inside.
        let one_up = f32::from_bits(1.0f32.to_bits() + 1);
        assert_eq!(split_mask([1.0; 3], [one_up; 3]), 0);
    }

    #[test]
    fn copies_of_one_triangle_make_a_single_leaf() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let idx = vec![[0u32, 1, 2]; 1000];
        let tris = Triangles::new(&p, &idx).expect("valid");
        let tree = Octree::build(tris, &OctreeOptions::default()).expect("builds");
        let s = tree.stats();
        assert_eq!(
            (s.nodes, s.leaves, s.references, s.max_depth),
            (1, 1, 1000, 0)
        );
        let q = RayQuery::new(Ray::new(
            Point3::new(0.2, 0.2, 1.0),
            Vector3::new(0.0, 0.0, -1.0),
        ));
        let brute = BruteForce::build(tris);
        assert_eq!(tree.closest_hit(&q), brute.closest_hit(&q));
    }

    #[test]
    fn no_primitives_means_no_hits() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        let tree = Octree::build(tris, &OctreeOptions::default()).expect("builds");
        let q = RayQuery::new(Ray::new(Point3::ZERO, Vector3::new(0.0, 1.0, 0.0)));
        assert!(tree.closest_hit(&q).is_none() && tree.any_hit(&q).is_none());
        assert_eq!(tree.stats().nodes, 0);
        assert_eq!(tree.stats().memory_bytes, 0);
    }

    #[test]
    fn options_out_of_range_are_refused() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        for opts in [
            OctreeOptions {
                max_leaf: 0,
                ..OctreeOptions::default()
            },
            OctreeOptions {
                max_depth: 25,
                ..OctreeOptions::default()
            },
            OctreeOptions {
                refs_per_prim: 0,
                ..OctreeOptions::default()
            },
        ] {
            assert!(matches!(
                Octree::build(tris, &opts),
                Err(AccelError::InvalidOption { .. })
            ));
        }
    }
}
