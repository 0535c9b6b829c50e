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
//! Cost: O(n²) per polygon in the worst case, O(n) for convex ones.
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
    let src = mesh.clone().into_parts();
    let mut corner_positions = Vec::with_capacity(3 * nt);
    let mut uv_indices = src.uvs.corner_indices().map(|_| Vec::with_capacity(3 * nt));
    let mut normal_indices = src
        .normals
        .corner_indices()
        .map(|_| Vec::with_capacity(3 * nt));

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
                corner_positions.push(src.corner_positions[c]);
                if let (Some(out), Some(inp)) = (&mut uv_indices, src.uvs.corner_indices()) {
                    out.push(inp[c]);
                }
                if let (Some(out), Some(inp)) = (&mut normal_indices, src.normals.corner_indices())
                {
                    out.push(inp[c]);
                }
            }
        }
    }
    fn with_indices<T>(a: Attribute<T>, new: Option<Vec<u32>>) -> Attribute<T> {
        match (a, new) {
            (Attribute::PerCorner { values, .. }, Some(indices)) => {
                Attribute::PerCorner { values, indices }
            }
            (a, _) => a,
        }
    }
    let parts = PolyMeshParts {
        face_starts: (0..=nt).map(|t| idx(3 * t)).collect(),
        corner_positions,
        objects: remap(mesh.objects()),
        groups: remap(mesh.groups()),
        smoothing_groups: remap(mesh.smoothing_groups()),
        materials: remap(mesh.materials()),
        uvs: with_indices(src.uvs, uv_indices),
        normals: with_indices(src.normals, normal_indices),
        ..src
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

        // Starting at corner 1 and moving on to the next corner after each cut gives the fan
        // from corner 0 for a convex polygon.
        let mut remaining = k;
        let mut cur = 1;
        let mut misses = 0;
        while remaining > 3 {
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
                    cur = self.cut(best, out);
                    remaining -= 1;
                    misses = 0;
                }
            }
        }
        out.push([self.prev[cur], cur, self.next[cur]]);
    }

    /// Cuts off corner `b`, emitting its triangle; returns the corner after it.
    fn cut(&mut self, b: usize, out: &mut Vec<[usize; 3]>) -> usize {
        let (a, c) = (self.prev[b], self.next[b]);
        out.push([a, b, c]);
        self.next[a] = c;
        self.prev[c] = a;
        c
    }

    fn turn(&self, b: usize) -> f64 {
        orient(self.xy[self.prev[b]], self.xy[b], self.xy[self.next[b]])
    }

    fn is_ear(&self, b: usize) -> bool {
        let (ia, ic) = (self.prev[b], self.next[b]);
        let (a, pb, c) = (self.xy[ia], self.xy[b], self.xy[ic]);
        if orient(a, pb, c) <= 0.0 {
            return false;
        }
        // Only non-convex corners can lie inside an ear of a simple polygon.
        let mut p = self.next[ic];
        while p != ia {
            let q = self.xy[p];
            if q != a
                && q != pb
                && q != c
                && self.turn(p) <= 0.0
                && orient(a, pb, q) >= 0.0
                && orient(pb, c, q) >= 0.0
                && orient(c, a, q) >= 0.0
            {
                return false;
            }
            p = self.next[p];
        }
        true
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

    /// Even-odd point-in-polygon test in the polygon's plane.
    fn inside(points: &[Point3d], n: Vector3d, p: Point3d) -> bool {
        let helper = if n.x.abs() < 0.6 {
            Vector3d::X
        } else {
            Vector3d::Y
        };
        let u = helper.cross(n).normalize();
        let v = n.cross(u);
        let xy: Vec<[f64; 2]> = points
            .iter()
            .map(|&q| [(q - p).dot(u), (q - p).dot(v)])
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
