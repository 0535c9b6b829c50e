//! Triangulation of polygons by ear clipping: [`triangulate`] for every face of a
//! [`PolyMesh`], [`triangulate_polygon`] for one polygon.
//!
//! Ear clipping rests on the two-ears theorem (G. H. Meisters, "Polygons Have Ears", American
//! Mathematical Monthly 82, 1975): a simple polygon with more than three corners has a corner
//! whose triangle with its two neighbours lies inside the polygon, so cutting off such ears one
//! at a time triangulates it into `n − 2` triangles. The implementation follows D. Eberly,
//! "Triangulation by Ear Clipping" (Geometric Tools, 2002): an ear is a strictly convex corner
//! whose triangle contains no other non-convex corner (corners on the triangle's edges count as
//! inside; corners at the same position as the ear's own corners do not, which handles polygons
//! that touch themselves at a vertex).
//!
//! A polygon in 3D is first projected onto its plane: the plane through its first corner
//! perpendicular to its Newell normal (see [`crate::measure`]), with a basis chosen so that the
//! projection winds counter-clockwise. Triangles are emitted in the polygon's own winding, so
//! they face the same way as the polygon.
//!
//! Input that is not a simple planar polygon does not panic and still gives `n − 2` triangles:
//! a polygon whose Newell normal is zero or not finite (a bowtie, all corners collinear, NaN
//! coordinates) is fanned from its first corner, and when no ear is found in a full turn around
//! the remaining polygon (self-intersection, rounding) the most convex corner is cut off.
//!
//! # Cost
//! Only reflex corners can block an ear, so they are kept in a uniform grid over the
//! projected polygon and an ear test visits the cells its triangle's box covers: a convex
//! polygon takes O(n) (it has no reflex corners), typical concave ones about O(n) as well.
//! Self-overlapping input can make every ear search go around the whole polygon (a face that
//! runs around the same square 10 000 times took seconds); the work is therefore capped at
//! O(n log n) point-in-triangle tests per polygon, after which the rest of the polygon is
//! fanned (no simple polygon comes near the cap; the triangles still number `n − 2` and
//! cover the polygon's vector area).
//!
//! # Example
//! ```
//! use luxel_geometry::triangulate::triangulate_polygon;
//! use luxel_math::Point3d;
//!
//! // An L-shape: the reflex corner 3 must not be cut off.
//! let l = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
//!     .map(|[x, y]| Point3d::new(x, y, 0.0));
//! let triangles = triangulate_polygon(&l);
//! assert_eq!(triangles.len(), 4);
//! assert!(!triangles.contains(&[2, 3, 4]));
//! ```

use luxel_math::{Point3d, Vector3d};

use crate::measure::polygon_vector_area;
use crate::mesh::{
    checked_u32, idx, remap_ranges, Attribute, FaceRange, MeshError, PolyMesh, PolyMeshParts,
};

/// Splits every face of `mesh` into triangles by ear clipping (see the module docs); a face
/// with `n` corners becomes `n − 2` triangles, consecutive in face order.
///
/// Per-corner texture-coordinate and normal indices follow their corners, face ranges
/// (objects, groups, smoothing groups, materials) are remapped to the new face indices, and
/// positions, attributes, lines, points and material libraries are copied unchanged.
/// Triangles are kept as they are.
///
/// # Errors
/// [`MeshError::TooLarge`] when the triangles would have more than
/// [`MAX_ELEMENTS`](crate::MAX_ELEMENTS) corners (a face of `n` corners becomes `3(n − 2)`).
pub fn triangulate(mesh: &PolyMesh) -> Result<PolyMesh, MeshError> {
    let nf = mesh.num_faces();
    // First new face of each old face.
    let mut first_triangle = Vec::with_capacity(nf + 1);
    let mut total = 0usize;
    first_triangle.push(0u32);
    for w in mesh.face_starts().windows(2) {
        total += (w[1] - w[0]) as usize - 2;
        first_triangle.push(checked_u32(total, "triangles")?);
    }
    let nt = total;
    checked_u32(3 * nt, "corners")?;
    let remap = |ranges: &[FaceRange]| remap_ranges(ranges, &first_triangle);
    let cp = mesh.corner_positions();
    let (uv_in, normal_in) = (mesh.uvs().corner_indices(), mesh.normals().corner_indices());
    let mut corner_positions = Vec::with_capacity(3 * nt);
    let mut uv_indices = uv_in.map(|_| Vec::with_capacity(3 * nt));
    let mut normal_indices = normal_in.map(|_| Vec::with_capacity(3 * nt));

    let mut clipper = EarClipper::default();
    let mut points: Vec<Point3d> = Vec::new();
    let mut triangles: Vec<[usize; 3]> = Vec::new();
    for f in 0..nf {
        let corners = mesh.face_corners(f);
        let start = corners.start;
        triangles.clear();
        if corners.len() == 3 {
            triangles.push([0, 1, 2]);
        } else {
            points.clear();
            points.extend(mesh.face_points(f).map(luxel_math::Point3::as_f64));
            clipper.run(&points, &mut triangles);
        }
        debug_assert_eq!(triangles.len(), corners.len() - 2);
        for t in &triangles {
            for &local in t {
                let c = start + local;
                corner_positions.push(cp[c]);
                if let (Some(out), Some(inp)) = (&mut uv_indices, uv_in) {
                    out.push(inp[c]);
                }
                if let (Some(out), Some(inp)) = (&mut normal_indices, normal_in) {
                    out.push(inp[c]);
                }
            }
        }
    }
    /// The attribute with new corner indices (per-corner values are kept as they are).
    fn with_indices<T: Clone>(a: &Attribute<T>, new: Option<Vec<u32>>) -> Attribute<T> {
        match (a, new) {
            (Attribute::PerCorner { values, .. }, Some(indices)) => Attribute::PerCorner {
                values: values.clone(),
                indices,
            },
            (a, _) => a.clone(),
        }
    }
    let parts = PolyMeshParts {
        positions: mesh.positions().to_vec(),
        weights: mesh.weights().map(<[f32]>::to_vec),
        colors: mesh.colors().map(<[luxel_math::Rgb]>::to_vec),
        alphas: mesh.alphas().map(<[f32]>::to_vec),
        uvs: with_indices(mesh.uvs(), uv_indices),
        normals: with_indices(mesh.normals(), normal_indices),
        face_starts: (0..=nt).map(|t| idx(3 * t)).collect(),
        corner_positions,
        line_starts: mesh.line_starts().to_vec(),
        line_vertices: mesh.line_vertices().to_vec(),
        points: mesh.points().to_vec(),
        objects: remap(mesh.objects()),
        groups: remap(mesh.groups()),
        smoothing_groups: remap(mesh.smoothing_groups()),
        materials: remap(mesh.materials()),
        material_libs: mesh.material_libs().to_vec(),
        // The polygon edges keep their tags; the new diagonals are smooth.
        edge_sharpness: mesh.edge_sharpness().to_vec(),
        vertex_sharpness: mesh.vertex_sharpness().to_vec(),
    };
    Ok(PolyMesh::from_parts_unchecked(parts))
}

/// Triangulates one polygon given by its corners in order: `n − 2` triangles of corner
/// indices, wound like the polygon (none for fewer than three corners). See the module docs
/// for concave, degenerate and self-intersecting input.
#[must_use]
pub fn triangulate_polygon(points: &[Point3d]) -> Vec<[usize; 3]> {
    let mut out = Vec::with_capacity(points.len().saturating_sub(2));
    EarClipper::default().run(points, &mut out);
    out
}

/// Scratch buffers for ear clipping, reused across polygons.
#[derive(Default)]
struct EarClipper {
    /// Corners projected onto the polygon's plane.
    xy: Vec<[f64; 2]>,
    /// The remaining polygon as a doubly linked ring of corner indices.
    prev: Vec<usize>,
    next: Vec<usize>,
    /// Corners not cut off yet.
    alive: Vec<bool>,
    /// The corners that are or were reflex, bucketed by a uniform grid over the polygon (for
    /// polygons of more than [`SMALL_POLYGON`] corners).
    grid: ReflexGrid,
    use_grid: bool,
    /// Point-in-triangle tests and corner scans done so far, against [`work_budget`].
    work: usize,
}

/// A uniform grid over the projected polygon whose cells list the corners that were reflex at
/// some point (once each). Only reflex corners can lie inside an ear of a simple polygon, so
/// an ear test looks at the cells its triangle's box overlaps and re-checks each corner there.
#[derive(Default)]
struct ReflexGrid {
    origin: [f64; 2],
    inv_cell: [f64; 2],
    side: usize,
    cells: Vec<Vec<u32>>,
    listed: Vec<bool>,
}

impl ReflexGrid {
    fn reset(&mut self, xy: &[[f64; 2]]) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in xy {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        // About one corner per cell, at most 1024 x 1024 cells.
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        let side = ((xy.len() as f64).sqrt().ceil() as usize).clamp(1, 1024);
        self.side = side;
        self.origin = lo;
        for d in 0..2 {
            let extent = hi[d] - lo[d];
            #[allow(clippy::cast_precision_loss)]
            let cells = side as f64;
            self.inv_cell[d] = if extent > 0.0 { cells / extent } else { 0.0 };
        }
        self.cells.iter_mut().for_each(Vec::clear);
        self.cells.resize_with(side * side, Vec::new);
        self.listed.clear();
        self.listed.resize(xy.len(), false);
    }

    /// The cell coordinate of `x` on axis `d`, clamped to the grid.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    fn cell(&self, x: f64, d: usize) -> usize {
        let c = ((x - self.origin[d]) * self.inv_cell[d]).floor();
        if c > 0.0 {
            (c as usize).min(self.side - 1)
        } else {
            0
        }
    }

    fn insert(&mut self, corner: usize, p: [f64; 2]) {
        if !self.listed[corner] {
            self.listed[corner] = true;
            let cell = self.cell(p[1], 1) * self.side + self.cell(p[0], 0);
            self.cells[cell].push(idx(corner));
        }
    }
}

/// Polygons of up to this many corners scan their ring in an ear test instead of a grid.
const SMALL_POLYGON: usize = 24;

/// The most point-in-triangle tests and corner scans ear clipping spends on a polygon of `k`
/// corners before it fans the rest: O(k log k), far above what simple polygons need (a convex
/// one needs none, as it has no reflex corners) but a bound for self-overlapping input, where
/// no ear may exist and every search would otherwise go around the whole polygon.
fn work_budget(k: usize) -> usize {
    let log = (usize::BITS - k.leading_zeros()) as usize;
    32 * k * log + (1 << 16)
}

/// Twice the signed area of the 2D triangle `(a, b, c)`: positive when counter-clockwise.
#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

impl EarClipper {
    fn run(&mut self, points: &[Point3d], out: &mut Vec<[usize; 3]>) {
        let k = points.len();
        if k < 3 {
            return;
        }
        if k == 3 {
            out.push([0, 1, 2]);
            return;
        }
        let normal = polygon_vector_area(points);
        let Some(n) = normal.try_normalize() else {
            fan(k, out);
            return;
        };
        // Plane basis (u, v, n), right-handed, so the projection winds counter-clockwise.
        let helper = if n.x.abs() < 0.6 {
            Vector3d::X
        } else {
            Vector3d::Y
        };
        let u = helper.cross(n).normalize();
        let v = n.cross(u);
        let p0 = points[0];
        self.xy.clear();
        self.xy.extend(points.iter().map(|&p| {
            let d = p - p0;
            [d.dot(u), d.dot(v)]
        }));
        if !self.xy.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
            fan(k, out);
            return;
        }
        self.prev.clear();
        self.prev.extend((0..k).map(|i| (i + k - 1) % k));
        self.next.clear();
        self.next.extend((0..k).map(|i| (i + 1) % k));
        // Small polygons scan their ring; a grid pays off from a few dozen corners.
        self.use_grid = k > SMALL_POLYGON;
        if self.use_grid {
            self.alive.clear();
            self.alive.resize(k, true);
            self.grid.reset(&self.xy);
            for b in 0..k {
                if self.turn(b) <= 0.0 {
                    self.grid.insert(b, self.xy[b]);
                }
            }
        }
        self.work = 0;
        let budget = work_budget(k);

        // Starting at corner 1 and moving on to the next corner after each cut gives the fan
        // from corner 0 for a convex polygon.
        let mut remaining = k;
        let mut cur = 1;
        let mut misses = 0;
        while remaining > 3 {
            if self.work > budget {
                // Self-overlapping input (no simple polygon needs this much): fan the rest
                // from the current corner, so the result still has n - 2 triangles.
                while remaining > 3 {
                    self.cut(self.next[cur], out);
                    remaining -= 1;
                }
                break;
            }
            if self.is_ear(cur) {
                cur = self.cut(cur, out);
                remaining -= 1;
                misses = 0;
            } else {
                cur = self.next[cur];
                misses += 1;
                if misses >= remaining {
                    // No ear in a full turn: not a simple polygon (or rounding). Cut the most
                    // convex corner so the result still has n - 2 triangles.
                    let best = self.most_convex(cur);
                    self.work += remaining;
                    cur = self.cut(best, out);
                    remaining -= 1;
                    misses = 0;
                }
            }
        }
        out.push([self.prev[cur], cur, self.next[cur]]);
    }

    /// Cuts off corner `b`, emitting its triangle; returns the corner after it. Its two
    /// neighbours' turns change: a neighbour that becomes reflex joins the grid.
    fn cut(&mut self, b: usize, out: &mut Vec<[usize; 3]>) -> usize {
        let (a, c) = (self.prev[b], self.next[b]);
        out.push([a, b, c]);
        self.next[a] = c;
        self.prev[c] = a;
        if self.use_grid {
            self.alive[b] = false;
            for corner in [a, c] {
                if self.turn(corner) <= 0.0 {
                    self.grid.insert(corner, self.xy[corner]);
                }
            }
        }
        c
    }

    fn turn(&self, b: usize) -> f64 {
        orient(self.xy[self.prev[b]], self.xy[b], self.xy[self.next[b]])
    }

    /// Whether corner `b` is an ear: strictly convex, and no other reflex corner of the
    /// remaining polygon lies in its triangle (on the edges counts as inside; a corner at the
    /// same position as one of the triangle's does not).
    fn is_ear(&mut self, b: usize) -> bool {
        let (ia, ic) = (self.prev[b], self.next[b]);
        let (a, pb, c) = (self.xy[ia], self.xy[b], self.xy[ic]);
        if orient(a, pb, c) <= 0.0 {
            return false;
        }
        // Whether remaining corner `p` (not a, b or c) blocks the ear.
        let blocks = |p: usize| {
            let q = self.xy[p];
            q != a
                && q != pb
                && q != c
                && orient(a, pb, q) >= 0.0
                && orient(pb, c, q) >= 0.0
                && orient(c, a, q) >= 0.0
                && self.turn(p) <= 0.0
        };
        if !self.use_grid {
            let mut p = self.next[ic];
            let mut work = 0;
            let mut blocked = false;
            while p != ia {
                work += 1;
                if blocks(p) {
                    blocked = true;
                    break;
                }
                p = self.next[p];
            }
            self.work += work;
            return !blocked;
        }
        let g = &self.grid;
        let (x0, x1) = (
            g.cell(a[0].min(pb[0]).min(c[0]), 0),
            g.cell(a[0].max(pb[0]).max(c[0]), 0),
        );
        let (y0, y1) = (
            g.cell(a[1].min(pb[1]).min(c[1]), 1),
            g.cell(a[1].max(pb[1]).max(c[1]), 1),
        );
        let mut work = 0;
        let mut blocked = false;
        'cells: for cy in y0..=y1 {
            for cx in x0..=x1 {
                let cell = &g.cells[cy * g.side + cx];
                work += 1 + cell.len();
                for &p in cell {
                    let p = p as usize;
                    if !self.alive[p] || p == ia || p == b || p == ic {
                        continue;
                    }
                    if blocks(p) {
                        blocked = true;
                        break 'cells;
                    }
                }
            }
        }
        self.work += work;
        !blocked
    }

    /// The remaining corner with the largest turn, starting the search at `start`.
    fn most_convex(&self, start: usize) -> usize {
        let mut best = (start, self.turn(start));
        let mut p = self.next[start];
        while p != start {
            let t = self.turn(p);
            // `!(t <= best)` also prefers a number over a NaN.
            if t > best.1 || best.1.is_nan() {
                best = (p, t);
            }
            p = self.next[p];
        }
        best.0
    }
}

/// The fan from corner 0: `(0, i, i + 1)`.
fn fan(k: usize, out: &mut Vec<[usize; 3]>) {
    out.extend((1..k - 1).map(|i| [0, i, i + 1]));
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Point3;
    use proptest::prelude::*;

    fn planar(xy: &[[f64; 2]]) -> Vec<Point3d> {
        xy.iter().map(|&[x, y]| Point3d::new(x, y, 0.0)).collect()
    }

    /// Checks `n - 2` triangles, each wound like the polygon, inside it, summing to its area.
    fn check(points: &[Point3d], tris: &[[usize; 3]]) {
        assert_eq!(tris.len(), points.len() - 2);
        let normal = polygon_vector_area(points);
        let n = normal.normalize();
        let mut total = 0.0;
        for t in tris {
            let [a, b, c] = t.map(|i| points[i]);
            let area = (b - a).cross(c - a).dot(n) * 0.5;
            assert!(area > -1e-12, "triangle {t:?} is flipped: {area}");
            total += area;
            let centroid = Point3d::new(
                (a.x + b.x + c.x) / 3.0,
                (a.y + b.y + c.y) / 3.0,
                (a.z + b.z + c.z) / 3.0,
            );
            if area > 1e-9 {
                assert!(inside(points, n, centroid), "triangle {t:?} is outside");
            }
        }
        let expected = normal.length();
        assert!(
            (total - expected).abs() <= 1e-9 * expected.max(1.0),
            "{total} != {expected}"
        );
    }

    /// Even-odd point-in-polygon test in the polygon's plane, projected along the normal's
    /// largest axis (another projection than the clipper's, so the check is independent).
    fn inside(points: &[Point3d], n: Vector3d, p: Point3d) -> bool {
        let (ax, ay, az) = (n.x.abs(), n.y.abs(), n.z.abs());
        let xy: Vec<[f64; 2]> = points
            .iter()
            .map(|&q| {
                let d = q - p;
                if ax >= ay && ax >= az {
                    [d.y, d.z]
                } else if ay >= az {
                    [d.z, d.x]
                } else {
                    [d.x, d.y]
                }
            })
            .collect();
        let mut crossings = 0;
        for i in 0..xy.len() {
            let (a, b) = (xy[i], xy[(i + 1) % xy.len()]);
            if (a[1] > 0.0) != (b[1] > 0.0) {
                let x = a[0] + (0.0 - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                if x > 0.0 {
                    crossings += 1;
                }
            }
        }
        crossings % 2 == 1
    }

    fn l_shape() -> Vec<Point3d> {
        crate::shapes::l_polygon().to_vec()
    }

    #[test]
    fn convex_polygon_is_fanned_from_corner_0() {
        let sq = planar(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert_eq!(triangulate_polygon(&sq), vec![[0, 1, 2], [0, 2, 3]]);
        assert!(triangulate_polygon(&sq[..2]).is_empty());
        assert_eq!(triangulate_polygon(&sq[..3]), vec![[0, 1, 2]]);
    }

    #[test]
    fn concave_quad_splits_at_the_reflex_corner() {
        // Arrowheads: the reflex corner (3, then 1) must be on the diagonal.
        let dart = planar(&[[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.7, 1.0]]);
        let t = triangulate_polygon(&dart);
        check(&dart, &t);
        assert!(t.iter().all(|t| t.contains(&1) && t.contains(&3)), "{t:?}");
        let dart2 = planar(&[[0.0, 0.0], [1.0, 0.2], [2.0, 0.0], [1.0, 2.0]]);
        let t = triangulate_polygon(&dart2);
        check(&dart2, &t);
        assert!(t.iter().all(|t| t.contains(&1) && t.contains(&3)), "{t:?}");
    }

    #[test]
    fn l_star_comb_and_collinear() {
        let l = l_shape();
        check(&l, &triangulate_polygon(&l));
        let star: Vec<Point3d> = (0..10)
            .map(|i| {
                let a = f64::from(i) * core::f64::consts::PI / 5.0;
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                Point3d::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect();
        let expected = 10.0 * 0.5 * 0.4 * (core::f64::consts::PI / 5.0).sin();
        assert!((polygon_vector_area(&star).z - expected).abs() < 1e-12);
        check(&star, &triangulate_polygon(&star));
        let comb = planar(&[
            [0.0, 0.0],
            [7.0, 0.0],
            [7.0, 3.0],
            [6.0, 3.0],
            [6.0, 1.0],
            [5.0, 1.0],
            [5.0, 3.0],
            [4.0, 3.0],
            [4.0, 1.0],
            [3.0, 1.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ]);
        assert_eq!(polygon_vector_area(&comb).z, 15.0);
        check(&comb, &triangulate_polygon(&comb));
        // A square with a corner on the middle of every side.
        let collinear = planar(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [2.0, 2.0],
            [1.0, 2.0],
            [0.0, 2.0],
            [0.0, 1.0],
        ]);
        let t = triangulate_polygon(&collinear);
        check(&collinear, &t);
    }

    #[test]
    fn tilted_and_clockwise_polygons_keep_their_winding() {
        // The L rotated out of the xy plane.
        let l: Vec<Point3d> = l_shape()
            .into_iter()
            .map(|p| Point3d::new(p.x, 0.6 * p.y, 0.8 * p.y + 5.0))
            .collect();
        check(&l, &triangulate_polygon(&l));
        let mut cw = l_shape();
        cw.reverse();
        check(&cw, &triangulate_polygon(&cw));
    }

    #[test]
    fn degenerate_and_self_intersecting_do_not_panic() {
        let bowtie = planar(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]);
        assert_eq!(triangulate_polygon(&bowtie), vec![[0, 1, 2], [0, 2, 3]]);
        let line = planar(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]);
        assert_eq!(triangulate_polygon(&line).len(), 2);
        let nan = planar(&[[0.0, 0.0], [f64::NAN, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert_eq!(triangulate_polygon(&nan).len(), 2);
        // A pentagram (self-intersecting, all turns the same way).
        let pentagram: Vec<Point3d> = (0..5)
            .map(|i| {
                let a = f64::from(i * 2) * core::f64::consts::TAU / 5.0;
                Point3d::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        assert_eq!(triangulate_polygon(&pentagram).len(), 3);
        // Repeated points.
        let dup = planar(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        let t = triangulate_polygon(&dup);
        assert_eq!(t.len(), 3);
    }

    #[test]
    fn mesh_triangulation_remaps_corners_and_ranges() {
        let positions: Vec<Point3> = l_shape()
            .iter()
            .map(|p| p.as_f32())
            .chain([Point3::new(3.0, 0.0, 0.0), Point3::new(3.0, 1.0, 0.0)])
            .collect();
        let mut p = PolyMeshParts {
            positions,
            ..PolyMeshParts::default()
        };
        p.push_face(&[1, 6, 7, 2]);
        p.push_face(&[0, 1, 2, 3, 4, 5]);
        p.push_face(&[1, 6, 2]);
        p.uvs = Attribute::PerCorner {
            values: vec![luxel_math::Point2::new(0.0, 0.0); 20],
            indices: (0..13).collect(),
        };
        let range = |name: &str, start| FaceRange {
            name: name.into(),
            start,
        };
        p.groups = vec![range("a", 0), range("b", 1), range("c", 2)];
        p.materials = vec![range("m", 3)];
        p.points = vec![3];
        let m = PolyMesh::from_parts(p).unwrap();
        let t = triangulate(&m).unwrap();
        assert_eq!(t.num_faces(), 2 + 4 + 1);
        assert!(t.is_triangle_mesh());
        let starts: Vec<u32> = t.groups().iter().map(|g| g.start).collect();
        assert_eq!(starts, vec![0, 2, 6]);
        assert_eq!(t.materials()[0].start, 7);
        assert_eq!(t.points(), &[3]);
        // Every new corner carries the uv index of the corner it came from.
        for (c, &p) in t.corner_positions().iter().enumerate() {
            let uv = t.corner_uv_index(c).unwrap() as usize;
            assert_eq!(m.corner_positions()[uv], p);
        }
        let area: f64 = (0..t.num_faces())
            .map(|f| crate::measure::face_area(&t, f))
            .sum();
        assert!((area - (1.0 + 3.0 + 0.5)).abs() < 1e-9);
        assert!((crate::measure::surface_area(&m) - area).abs() < 1e-9);
    }

    /// A tiny file with one face running 10 000 times around the same square took seconds
    /// (every ear search went around the whole face). The work is now bounded; the result
    /// still has n - 2 triangles with the polygon's vector area.
    #[test]
    fn face_circling_a_square_many_times_is_bounded() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let xy: Vec<[f64; 2]> = (0..40_000).map(|i| square[i % 4]).collect();
        let points = planar(&xy);
        let tris = triangulate_polygon(&points);
        assert_eq!(tris.len(), points.len() - 2);
        let total: Vector3d = tris
            .iter()
            .map(|t| polygon_vector_area(&[points[t[0]], points[t[1]], points[t[2]]]))
            .fold(Vector3d::ZERO, |s, a| s + a);
        let expected = polygon_vector_area(&points);
        assert!(
            (total - expected).length() < 1e-6 * expected.length(),
            "{total:?} vs {expected:?}"
        );
        let mut used = vec![0usize; points.len()];
        for t in &tris {
            for &c in t {
                used[c] += 1;
            }
        }
        assert!(
            used.iter().all(|&u| u > 0),
            "every corner is in some triangle"
        );
    }

    /// A comb (many reflex corners) and a large convex polygon triangulate correctly with the
    /// reflex grid.
    #[test]
    fn large_comb_and_convex_polygons() {
        let mut comb = Vec::new();
        for i in 0..3000 {
            let x = f64::from(i) * 2.0;
            comb.push([x, 0.0]);
            comb.push([x + 1.0, 10.0]);
        }
        comb.push([6000.0, -5.0]);
        comb.push([0.0, -5.0]);
        let comb = planar(&comb);
        check(&comb, &triangulate_polygon(&comb));
        // A thick spiral strip of 10 turns: long, winding, half its corners reflex.
        let turns = 10.0;
        let steps = 2000;
        let point = |t: f64, r: f64| [r * t.cos(), r * t.sin()];
        let mut spiral: Vec<[f64; 2]> = (0..=steps)
            .map(|i| {
                let t = f64::from(i) / f64::from(steps) * turns * core::f64::consts::TAU;
                point(t, 1.0 + t)
            })
            .collect();
        spiral.extend((0..=steps).rev().map(|i| {
            let t = f64::from(i) / f64::from(steps) * turns * core::f64::consts::TAU;
            point(t, 1.0 + t + 3.0)
        }));
        let spiral = planar(&spiral);
        check(&spiral, &triangulate_polygon(&spiral));
        let circle: Vec<[f64; 2]> = (0..2000)
            .map(|i| {
                let a = f64::from(i) / 2000.0 * core::f64::consts::TAU;
                [a.cos(), a.sin()]
            })
            .collect();
        let circle = planar(&circle);
        let tris = triangulate_polygon(&circle);
        check(&circle, &tris);
        // Convex: the fan from corner 0.
        assert!(tris.iter().all(|t| t[0] == 0));
    }

    proptest! {
        /// Random star-shaped (generally concave) polygons around the origin, in a random
        /// plane: area preserved, every triangle inside and wound like the polygon.
        #[test]
        fn star_shaped_polygons(
            radii in proptest::collection::vec(0.05f64..1.0, 3..40),
            jitter in proptest::collection::vec(-0.4f64..0.4, 40),
            tilt in -1.5f64..1.5,
            spin in 0.0f64..6.3,
        ) {
            let k = radii.len();
            #[allow(clippy::cast_precision_loss)]
            let points: Vec<Point3d> = radii
                .iter()
                .enumerate()
                .map(|(i, &r)| {
                    let a = (i as f64 + jitter[i]) / k as f64 * core::f64::consts::TAU + spin;
                    let (x, y) = (r * a.cos(), r * a.sin());
                    // Rotate about the x axis by `tilt`.
                    Point3d::new(x, y * tilt.cos(), y * tilt.sin() + 2.0)
                })
                .collect();
            let tris = triangulate_polygon(&points);
            check(&points, &tris);
        }
    }
}
