//! A uniform grid over the scene's bounds, traversed by 3D-DDA.
//!
//! - **Traversal**: Amanatides and Woo, *A Fast Voxel Traversal Algorithm for Ray Tracing*,
//!   Eurographics 1987. The ray enters the grid at `t0`; per axis, the `t` of the next cell
//!   boundary is kept, and each step moves into the neighbour across the nearest one. Here
//!   every boundary `t` is computed afresh from the boundary's coordinate (`(b - o) / d`)
//!   rather than accumulated by adding `dt`, so no error builds up along the ray.
//! - **Resolution**: as pbrt-v1's `GridAccel` (Pharr and Humphreys, *Physically Based
//!   Rendering*, 1st ed., section 4.3) and Wald, Ize, Kensler, Knoll and Parker, *Ray
//!   Tracing Animated Scenes using Coherent Grid Traversal* (SIGGRAPH 2006): about
//!   `density * n` cells in all, cubic cells, so `res[a] = extent[a] * cbrt(density * n /
//!   volume)`. An axis whose share rounds to less than one cell (a flat or thin scene) gets
//!   one cell, and the others are recomputed in 2D (or 1D) so the total stays near the
//!   target. At most `max_cells` cells.
//! - **Storage**: compressed rows, built in two passes (count, then fill): `cell_start[c]..
//!   cell_start[c + 1]` indexes the flat `refs` array of cell `c`. A primitive is referenced
//!   by every cell its bounds overlap, grown by a small pad (a thousandth of a cell plus the
//!   coordinates' rounding) so that rounding in the cell index of a point can never leave a
//!   primitive out of a cell that holds part of it. The total number of references is
//!   capped (`refs_per_prim * n + refs_extra`); a resolution that would exceed it (say one
//!   huge triangle over millions of tiny cells) is coarsened until it fits, which always
//!   succeeds since a single cell holds exactly `n`.
//!
//! # Exactness
//! A cell's primitives are tested over the whole query interval `[t_min, t_hit]`, not only
//! over the cell's own `t` range: a hit beyond the cell is kept as the best so far (shrinking
//! `t_hit`), and traversal stops once the next cell begins after `t_hit`. So a hit exactly
//! on a cell boundary is never lost, and the answer is the closest over all primitives in
//! the cells the ray crosses. Because both a boundary's `t` and a hit's `t` are rounded,
//! "begins after" means by more than a slack of `2^-16 |t|` plus `2^-16` times the scene's
//! diagonal over the ray's largest direction component: a cell too many is visited at
//! worst, which never changes the answer. The grid's own box is tested with an inclusive
//! slab test under the same slack, so a flat scene is still entered. A small per-ray
//! mailbox (the last 8 primitive indices tested) avoids re-testing a primitive that spans
//! consecutive cells; it is exact, because `t_hit` only shrinks.
//!
//! # Statistics
//! [`BuildStats::nodes`] counts cells, [`BuildStats::leaves`] the non-empty ones,
//! `max_depth` is 0, `references` is the length of the reference array, `memory_bytes` the
//! capacity of the offset and reference arrays.
//!
//! Build: `O(n + cells)` per resolution tried (usually one). Query: `O(cells crossed +
//! references in them)`.

use crate::error::AccelError;
use crate::hit::Hit;
use crate::primitives::Primitives;
use crate::query::{prepare, timed, Accel, BuildStats};
use crate::ray::RayQuery;

use crate::spatial::{
    check_float, check_range, diagonal_length, reference_cap, Hittable, TraversalRay,
};
use luxel_math::{Bounds3, Point3};

/// The most cells a grid may have (`2^28`: its offsets then take 1 GiB).
pub const MAX_CELLS_LIMIT: usize = 1 << 28;

/// Build options of a [`Grid`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridOptions {
    /// Target cells per primitive: the grid has about `density * n` cells. Default `3.0`
    /// (pbrt-v1); range `(0, 1024]`.
    pub density: f32,
    /// The most cells. Default `2^24`; range `1..=2^28` ([`MAX_CELLS_LIMIT`]).
    pub max_cells: usize,
    /// References allowed per primitive: the grid stores at most `refs_per_prim * n +
    /// refs_extra` (and at most `u32::MAX`) primitive references, coarsening its resolution
    /// until it fits. Default `64`; range `1..=65536`.
    pub refs_per_prim: usize,
    /// References allowed beyond `refs_per_prim * n`. Default `2^20`; range
    /// `0..=u32::MAX`.
    pub refs_extra: usize,
}

impl Default for GridOptions {
    fn default() -> Self {
        Self {
            density: 3.0,
            max_cells: 1 << 24,
            refs_per_prim: 64,
            refs_extra: 1 << 20,
        }
    }
}

impl GridOptions {
    /// Checks every option against its documented range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_float(
            "density",
            self.density,
            0.0,
            true,
            1024.0,
            "0 < density <= 1024",
        )?;
        check_range(
            "max_cells",
            self.max_cells,
            1,
            MAX_CELLS_LIMIT,
            "1 <= max_cells <= 2^28",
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

/// The geometry of a grid: its box, resolution and cell size.
#[derive(Clone, Copy, Debug)]
struct Layout {
    lo: [f32; 3],
    hi: [f32; 3],
    res: [u32; 3],
    width: [f32; 3],
    inv_width: [f32; 3],
    /// How much a primitive's bounds grow before they are mapped to cells.
    pad: [f32; 3],
}

impl Layout {
    /// The grid of resolution `res` (each at least 1) over the box `[lo, hi]` (each axis of
    /// positive width).
    fn new(lo: [f32; 3], hi: [f32; 3], res: [u32; 3]) -> Self {
        let mut width = [0.0; 3];
        let mut inv_width = [0.0; 3];
        let mut pad = [0.0; 3];
        for a in 0..3 {
            let extent = hi[a] - lo[a];
            let r = res[a] as f32;
            width[a] = extent / r;
            inv_width[a] = r / extent;
            let magnitude = lo[a].abs().max(hi[a].abs());
            pad[a] = 1e-3 * width[a] + 8.0 * f32::EPSILON * magnitude;
        }
        Self {
            lo,
            hi,
            res,
            width,
            inv_width,
            pad,
        }
    }

    /// The number of cells.
    fn cells(&self) -> u64 {
        self.res.iter().map(|&r| u64::from(r)).product()
    }

    /// The index along `axis` of the cell holding coordinate `x`, clamped to the grid.
    #[inline]
    fn index(&self, axis: usize, x: f32) -> u32 {
        let f = (x - self.lo[axis]) * self.inv_width[axis];
        let last = self.res[axis] - 1;
        if !(f >= 0.0) {
            0
        } else if f >= last as f32 {
            last
        } else {
            // 0 <= f < last: truncation is the floor.
            (f as u32).min(last)
        }
    }

    /// The coordinate of boundary `k` (`0..=res`) along `axis`: exact at both ends.
    #[inline]
    fn boundary(&self, axis: usize, k: u32) -> f32 {
        if k == 0 {
            self.lo[axis]
        } else if k >= self.res[axis] {
            self.hi[axis]
        } else {
            self.lo[axis] + k as f32 * self.width[axis]
        }
    }

    /// The inclusive range of cells, per axis, that the padded box `b` overlaps.
    #[inline]
    fn cell_range(&self, b: &Bounds3) -> ([u32; 3], [u32; 3]) {
        let mut lo = [0; 3];
        let mut hi = [0; 3];
        for a in 0..3 {
            lo[a] = self.index(a, b.min[a] - self.pad[a]);
            hi[a] = self.index(a, b.max[a] + self.pad[a]);
        }
        (lo, hi)
    }

    /// The linear index of cell `(x, y, z)`.
    #[inline]
    fn linear(&self, c: [u32; 3]) -> usize {
        (c[2] as usize * self.res[1] as usize + c[1] as usize) * self.res[0] as usize
            + c[0] as usize
    }
}

/// The number of cells of the inclusive range `(lo, hi)`.
fn range_cells(lo: [u32; 3], hi: [u32; 3]) -> u64 {
    (0..3).map(|a| u64::from(hi[a] - lo[a]) + 1).product()
}

/// The heuristic resolution: about `target` cubic cells over a box of `extent`, one cell on
/// axes whose share would round below one, at most `max_cells` in all.
fn resolution(extent: [f64; 3], target: f64, max_cells: u64) -> [u32; 3] {
    // Per-axis ceiling, so that the product below fits in u64.
    const AXIS_MAX: f64 = (1u32 << 20) as f64;
    let mut res = [1u32; 3];
    let mut active: Vec<usize> = (0..3).filter(|&a| extent[a] > 0.0).collect();
    while !active.is_empty() {
        let volume: f64 = active.iter().map(|&a| extent[a]).product();
        let per_unit = (target / volume).powf(1.0 / active.len() as f64);
        let cells = |a: usize| (extent[a] * per_unit).round();
        let before = active.len();
        active.retain(|&a| cells(a) >= 1.0);
        if active.len() == before {
            for &a in &active {
                // `cells(a) >= 1` here; NaN cannot pass the retain above.
                res[a] = cells(a).min(AXIS_MAX) as u32;
            }
            break;
        }
    }
    shrink_to(res, max_cells)
}

/// `res` scaled down (keeping proportions) until it has at most `max_cells` cells.
fn shrink_to(mut res: [u32; 3], max_cells: u64) -> [u32; 3] {
    loop {
        let total: u64 = res.iter().map(|&r| u64::from(r)).product();
        if total <= max_cells {
            return res;
        }
        let axes = res.iter().filter(|&&r| r > 1).count();
        let factor = (max_cells as f64 / total as f64).powf(1.0 / axes as f64);
        coarsen(&mut res, factor);
    }
}

/// Scales every axis of more than one cell by `factor < 1`, removing at least one cell from
/// each, so that repeated calls reach `[1, 1, 1]`.
fn coarsen(res: &mut [u32; 3], factor: f64) {
    for r in res.iter_mut() {
        if *r > 1 {
            let scaled = (f64::from(*r) * factor).floor();
            // `scaled` is below `*r` for factor < 1; the min guards against rounding.
            let scaled = if scaled >= 1.0 { scaled as u32 } else { 1 };
            *r = scaled.min(*r - 1).max(1);
        }
    }
}

/// The padded box of the grid over the scene box `scene` (non-empty and finite): every axis
/// grows by a little, so that a flat axis gets a positive width.
fn padded_box(scene: Bounds3) -> ([f32; 3], [f32; 3]) {
    let lo = scene.min.as_f64();
    let hi = scene.max.as_f64();
    let extent = hi - lo;
    let max_extent = extent.max_component();
    let mut plo = [0.0; 3];
    let mut phi = [0.0; 3];
    for a in 0..3 {
        let magnitude = lo[a].abs().max(hi[a].abs());
        let pad = max_extent * 1e-6 + magnitude * 1e-6 + 1e-30;
        // The f64 -> f32 conversion rounds to nearest; clamp to the finite range.
        plo[a] = ((lo[a] - pad) as f32).max(f32::MIN);
        phi[a] = ((hi[a] + pad) as f32).min(f32::MAX);
        if !(plo[a] < phi[a]) {
            // Only for coordinates so large that the pad vanished in rounding.
            plo[a] = f32::MIN;
            phi[a] = f32::MAX;
        }
    }
    (plo, phi)
}

/// A uniform grid over a set of primitives, traversed by 3D-DDA. See the [module
/// documentation](self).
#[derive(Debug)]
pub struct Grid<P> {
    prims: P,
    layout: Layout,
    /// `cell_start[c]..cell_start[c + 1]` are cell `c`'s references (length `cells + 1`).
    cell_start: Vec<u32>,
    /// Primitive indices, cell after cell.
    refs: Vec<u32>,
    /// Length of the scene box's diagonal, for the traversal slack.
    diag: f32,
    stats: BuildStats,
}

/// What a build produces, before the primitives move in.
struct Parts {
    layout: Layout,
    cell_start: Vec<u32>,
    refs: Vec<u32>,
    diag: f32,
    stats: BuildStats,
}

impl<P: Primitives> Grid<P> {
    /// Builds the grid: `O(n + cells)` per resolution tried (a second one only when the
    /// reference cap is hit).
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] for options out of range (see [`GridOptions`]).
    pub fn build(prims: P, opts: &GridOptions) -> Result<Self, AccelError> {
        opts.validate()?;
        let (parts, build_time) = timed(|| build_parts(&prims, opts));
        let Parts {
            layout,
            cell_start,
            refs,
            diag,
            mut stats,
        } = parts?;
        stats.build_time = build_time;
        Ok(Self {
            prims,
            layout,
            cell_start,
            refs,
            diag,
            stats,
        })
    }

    /// The primitives.
    pub fn primitives(&self) -> &P {
        &self.prims
    }

    /// The resolution (cells per axis); `[0, 0, 0]` for a grid without primitives.
    pub fn resolution(&self) -> [u32; 3] {
        if self.refs.is_empty() {
            [0; 3]
        } else {
            self.layout.res
        }
    }

    /// The closest hit (`ANY = false`) or the first hit found (`ANY = true`).
    #[inline]
    fn traverse<const ANY: bool>(&self, query: &RayQuery) -> Option<Hit> {
        if self.refs.is_empty() {
            return None;
        }
        let ray = prepare(query)?;
        let tr = TraversalRay::new(&ray, self.diag);
        let g = &self.layout;
        let lo = Point3::from_array(g.lo);
        let hi = Point3::from_array(g.hi);
        let (t0, t1) = tr.clip_box(lo, hi, query.t_min, query.t_max)?;
        let dir = ray.ray().dir;

        let mut cell = [0u32; 3];
        let mut next = [f32::INFINITY; 3];
        let mut up = [false; 3];
        let mut moving = [false; 3];
        for a in 0..3 {
            let inv = tr.inv[a];
            if inv.is_infinite() {
                // Parallel to this axis: the coordinate never changes.
                cell[a] = g.index(a, tr.o[a]);
            } else {
                // t0 is finite: the clip against a finite box on a non-parallel axis.
                let p = tr.o[a] + dir[a] * t0;
                cell[a] = g.index(a, p);
                moving[a] = true;
                up[a] = inv > 0.0;
                let k = if up[a] { cell[a] + 1 } else { cell[a] };
                next[a] = (g.boundary(a, k) - tr.o[a]) * inv;
            }
        }

        let mut t_hit = query.t_max;
        let mut best = None;
        let mut mailbox = [u32::MAX; 8];
        let mut slot = 0usize;
        loop {
            let c = g.linear(cell);
            let start = self.cell_start[c] as usize;
            let end = self.cell_start[c + 1] as usize;
            for &id in &self.refs[start..end] {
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
            // The axis whose boundary the ray crosses first.
            let axis = if next[0] <= next[1] {
                if next[0] <= next[2] {
                    0
                } else {
                    2
                }
            } else if next[1] <= next[2] {
                1
            } else {
                2
            };
            let exit = next[axis];
            // The next cell begins at `exit`: stop when that is past the best hit or the end
            // of the interval (conservatively, by the slack).
            let limit = t_hit.min(t1);
            if !moving[axis] || limit < exit - tr.slack(exit) {
                break;
            }
            if up[axis] {
                if cell[axis] + 1 >= g.res[axis] {
                    break;
                }
                cell[axis] += 1;
                next[axis] = (g.boundary(axis, cell[axis] + 1) - tr.o[axis]) * tr.inv[axis];
            } else {
                if cell[axis] == 0 {
                    break;
                }
                cell[axis] -= 1;
                next[axis] = (g.boundary(axis, cell[axis]) - tr.o[axis]) * tr.inv[axis];
            }
        }
        best
    }
}

/// Builds the cells: chooses the resolution, coarsens it until the references fit the cap,
/// then counts and fills.
fn build_parts<P: Primitives>(prims: &P, opts: &GridOptions) -> Result<Parts, AccelError> {
    let hittable = Hittable::collect(prims, u32::MAX as usize)?;
    let n = hittable.len();
    if n == 0 {
        return Ok(Parts {
            layout: Layout::new([0.0; 3], [1.0; 3], [1; 3]),
            cell_start: Vec::new(),
            refs: Vec::new(),
            diag: 0.0,
            stats: BuildStats::default(),
        });
    }
    let scene = hittable.scene;
    let (lo, hi) = padded_box(scene);
    let extent = scene.max.as_f64() - scene.min.as_f64();
    let target = f64::from(opts.density) * n as f64;
    let mut res = resolution(
        [extent.x, extent.y, extent.z],
        target,
        opts.max_cells as u64,
    );
    let cap = reference_cap(n, opts.refs_per_prim, opts.refs_extra) as u64;

    // Coarsen until the references fit (a 1x1x1 grid has exactly n <= cap).
    let (layout, total_refs) = loop {
        let layout = Layout::new(lo, hi, res);
        let total: u64 = hittable
            .bounds
            .iter()
            .map(|b| {
                let (l, h) = layout.cell_range(b);
                range_cells(l, h)
            })
            .sum();
        if total <= cap || res == [1; 3] {
            break (layout, total);
        }
        let axes = res.iter().filter(|&&r| r > 1).count();
        let factor = (cap as f64 / total as f64).powf(1.0 / axes as f64).min(0.9);
        coarsen(&mut res, factor);
    };

    // Two passes: count the references of each cell, then fill them in.
    let cells = layout.cells() as usize;
    let mut cursor = vec![0u32; cells];
    let for_each_cell = |b: &Bounds3, f: &mut dyn FnMut(usize)| {
        let (l, h) = layout.cell_range(b);
        for z in l[2]..=h[2] {
            for y in l[1]..=h[1] {
                for x in l[0]..=h[0] {
                    f(layout.linear([x, y, z]));
                }
            }
        }
    };
    for b in &hittable.bounds {
        for_each_cell(b, &mut |c| cursor[c] += 1);
    }
    let mut cell_start = Vec::with_capacity(cells + 1);
    let mut sum = 0u32;
    let mut leaves = 0;
    let mut max_leaf_size = 0;
    cell_start.push(0);
    for slot in &mut cursor {
        let count = *slot;
        if count > 0 {
            leaves += 1;
            max_leaf_size = max_leaf_size.max(count as usize);
        }
        // Running start of this cell; the total is total_refs <= cap <= u32::MAX.
        *slot = sum;
        sum += count;
        cell_start.push(sum);
    }
    let mut refs = vec![0u32; total_refs as usize];
    for (b, &id) in hittable.bounds.iter().zip(&hittable.ids) {
        for_each_cell(b, &mut |c| {
            refs[cursor[c] as usize] = id;
            cursor[c] += 1;
        });
    }
    drop(cursor);

    let stats = BuildStats {
        build_time: Default::default(),
        memory_bytes: (cell_start.capacity() + refs.capacity()) * std::mem::size_of::<u32>(),
        nodes: cells,
        leaves,
        max_depth: 0,
        primitives: n,
        references: refs.len(),
        max_leaf_size,
    };
    Ok(Parts {
        layout,
        cell_start,
        refs,
        diag: diagonal_length(scene),
        stats,
    })
}

impl<P: Primitives> Accel for Grid<P> {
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
    fn resolution_follows_the_box_and_the_density() {
        // A cube: equal axes, about 3 * 1000 cells.
        let r = resolution([1.0, 1.0, 1.0], 3000.0, 1 << 24);
        assert_eq!(r, [14, 14, 14]);
        // A 4 x 2 x 1 box keeps its proportions.
        let r = resolution([4.0, 2.0, 1.0], 8000.0, 1 << 24);
        assert_eq!(r, [40, 20, 10]);
        // A flat box: one cell in z, the target spread over x and y.
        let r = resolution([1.0, 1.0, 0.0], 400.0, 1 << 24);
        assert_eq!(r, [20, 20, 1]);
        // A very thin box behaves like a flat one rather than exploding in x and y.
        let r = resolution([1.0, 1.0, 1e-6], 400.0, 1 << 24);
        assert_eq!(r, [20, 20, 1]);
        // A point: one cell.
        assert_eq!(resolution([0.0; 3], 400.0, 1 << 24), [1, 1, 1]);
        // The cap.
        let r = resolution([1.0, 1.0, 1.0], 1e9, 1000);
        assert!(r.iter().map(|&x| u64::from(x)).product::<u64>() <= 1000);
        assert!(r.iter().all(|&x| x >= 1));
    }

    #[test]
    fn cell_index_is_clamped_and_consistent_with_boundaries() {
        let g = Layout::new([0.0; 3], [1.0; 3], [10, 10, 10]);
        assert_eq!(g.index(0, -5.0), 0);
        assert_eq!(g.index(0, 5.0), 9);
        assert_eq!(g.index(0, f32::NAN), 0);
        assert_eq!(g.index(0, 0.55), 5);
        assert_eq!(g.boundary(0, 0), 0.0);
        assert_eq!(g.boundary(0, 10), 1.0);
        for k in 1..10 {
            // A point just inside cell k maps to k.
            let x = g.boundary(0, k) + 1e-4;
            assert_eq!(g.index(0, x), k);
        }
    }

    #[test]
    fn a_flat_quad_is_found_by_rays_across_and_along_it() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let idx = [[0, 1, 2], [0, 2, 3]];
        let tris = Triangles::new(&p, &idx).expect("valid");
        let grid = Grid::build(tris, &GridOptions::default()).expect("builds");
        assert_eq!(grid.resolution()[2], 1);
        let brute = BruteForce::build(tris);
        for i in 0..50 {
            let x = i as f32 / 49.0;
            let q = RayQuery::new(Ray::new(
                Point3::new(x, 0.3, 1.0),
                Vector3::new(0.0, 0.0, -1.0),
            ));
            let h = grid.closest_hit(&q);
            let b = brute.closest_hit(&q);
            assert_eq!(h.map(|h| h.t), b.map(|h| h.t), "x = {x}");
            assert_eq!(grid.any_hit(&q).is_some(), b.is_some());
        }
    }

    #[test]
    fn no_primitives_means_no_hits_and_empty_stats() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        let grid = Grid::build(tris, &GridOptions::default()).expect("builds");
        let q = RayQuery::new(Ray::new(Point3::ZERO, Vector3::new(1.0, 0.0, 0.0)));
        assert!(grid.closest_hit(&q).is_none());
        assert!(grid.any_hit(&q).is_none());
        let s = grid.stats();
        assert_eq!(
            (
                s.nodes,
                s.leaves,
                s.references,
                s.primitives,
                s.memory_bytes
            ),
            (0, 0, 0, 0, 0)
        );
    }

    #[test]
    fn options_out_of_range_are_refused() {
        let tris = Triangles::new(&[], &[]).expect("valid");
        for opts in [
            GridOptions {
                density: 0.0,
                ..GridOptions::default()
            },
            GridOptions {
                density: f32::NAN,
                ..GridOptions::default()
            },
            GridOptions {
                max_cells: 0,
                ..GridOptions::default()
            },
            GridOptions {
                refs_per_prim: 0,
                ..GridOptions::default()
            },
        ] {
            assert!(matches!(
                Grid::build(tris, &opts),
                Err(AccelError::InvalidOption { .. })
            ));
        }
    }
}
