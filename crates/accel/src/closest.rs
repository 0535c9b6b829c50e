//! Closest-point queries: the nearest point of a triangle to a query point.
//!
//! Ericson, *Real-Time Collision Detection* (2005), section 5.1.5: classify the point
//! against the Voronoi regions of the triangle's vertices, edges and face, then project.
//! Degenerate (zero-area) triangles are handled as the union of their three edges.

use luxel_math::Point3;

/// The nearest surface point to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointHit {
    /// The nearest point on the surface.
    pub point: Point3,
    /// Its triangle.
    pub prim: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of the triangle's third vertex.
    pub v: f32,
    /// Distance from the query point.
    pub distance: f32,
}

/// The point of triangle `abc` nearest to `p`, with its barycentrics `(wa, wb, wc)`; `None`
/// if any input is not finite.
///
/// The point is the barycentric blend `wa a + wb b + wc c` (exact at vertices, unlike
/// `a + (b - a) s`, which can round far off a long edge) clamped to the triangle's bounding
/// box, so that it never lies outside the box a BVH prunes with.
#[must_use]
pub fn closest_point_on_triangle(
    p: Point3,
    a: Point3,
    b: Point3,
    c: Point3,
) -> Option<(Point3, [f32; 3])> {
    let (_, w) = closest_weights(p, a, b, c)?;
    let blend = |i: usize| w[0] * a[i] + w[1] * b[i] + w[2] * c[i];
    let clamp = |i: usize, v: f32| v.clamp(a[i].min(b[i]).min(c[i]), a[i].max(b[i]).max(c[i]));
    let q = Point3::new(clamp(0, blend(0)), clamp(1, blend(1)), clamp(2, blend(2)));
    Some((q, w))
}

/// Ericson's classification; the point it returns is refined by the caller.
fn closest_weights(p: Point3, a: Point3, b: Point3, c: Point3) -> Option<(Point3, [f32; 3])> {
    if !(p.is_finite() && a.is_finite() && b.is_finite() && c.is_finite()) {
        return None;
    }
    let ab = b - a;
    let ac = c - a;
    if ab.cross(ac).length_squared() == 0.0 {
        return Some(closest_on_edges(p, a, b, c));
    }
    // Vertex region of a.
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return Some((a, [1.0, 0.0, 0.0]));
    }
    // Vertex region of b.
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return Some((b, [0.0, 1.0, 0.0]));
    }
    // Edge region of ab.
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return Some((a + ab * v, [1.0 - v, v, 0.0]));
    }
    // Vertex region of c.
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return Some((c, [0.0, 0.0, 1.0]));
    }
    // Edge region of ac.
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return Some((a + ac * w, [1.0 - w, 0.0, w]));
    }
    // Edge region of bc.
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return Some((b + (c - b) * w, [0.0, 1.0 - w, w]));
    }
    // Face region: barycentrics from the signed sub-areas.
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    if !(v.is_finite() && w.is_finite()) {
        return Some(closest_on_edges(p, a, b, c));
    }
    Some((a + ab * v + ac * w, [1.0 - v - w, v, w]))
}

/// The nearest point on segment `ab` as the parameter `s` in `[0, 1]`.
fn segment_parameter(p: Point3, a: Point3, b: Point3) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 == 0.0 {
        return 0.0;
    }
    ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
}

fn closest_on_edges(p: Point3, a: Point3, b: Point3, c: Point3) -> (Point3, [f32; 3]) {
    let s_ab = segment_parameter(p, a, b);
    let s_bc = segment_parameter(p, b, c);
    let s_ca = segment_parameter(p, c, a);
    let candidates = [
        (a.lerp(b, s_ab), [1.0 - s_ab, s_ab, 0.0]),
        (b.lerp(c, s_bc), [0.0, 1.0 - s_bc, s_bc]),
        (c.lerp(a, s_ca), [s_ca, 0.0, 1.0 - s_ca]),
    ];
    let mut best = candidates[0];
    for cand in &candidates[1..] {
        if cand.0.distance_squared(p) < best.0.distance_squared(p) {
            best = *cand;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Rng;

    /// Brute force: the nearest of a dense barycentric sampling of the triangle.
    fn brute(p: Point3, a: Point3, b: Point3, c: Point3) -> f32 {
        let n = 200;
        let mut best = f32::INFINITY;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                let q = a + (b - a) * u + (c - a) * v;
                best = best.min(q.distance(p));
            }
        }
        best
    }

    #[test]
    fn agrees_with_dense_sampling_in_every_region() {
        let mut rng = Rng::for_sample(3, 0, 0);
        let mut r = || rng.uniform_f32() * 4.0 - 2.0;
        for _ in 0..300 {
            let a = Point3::new(r(), r(), r());
            let b = Point3::new(r(), r(), r());
            let c = Point3::new(r(), r(), r());
            let p = Point3::new(r(), r(), r());
            let (q, w) = closest_point_on_triangle(p, a, b, c).unwrap();
            let d = q.distance(p);
            let reference = brute(p, a, b, c);
            // The sampling is within half a grid step of the truth: it can only be farther.
            let step = (b - a).length().max((c - a).length()) / 200.0;
            assert!(d <= reference + 1e-4, "{d} > {reference}");
            assert!(d >= reference - step, "{d} far below {reference}");
            // The barycentrics reproduce the point.
            let rq = Point3::new(
                w[0] * a.x + w[1] * b.x + w[2] * c.x,
                w[0] * a.y + w[1] * b.y + w[2] * c.y,
                w[0] * a.z + w[1] * b.z + w[2] * c.z,
            );
            assert!(rq.distance(q) < 1e-4);
            assert!(w.iter().all(|&x| (-1e-6..=1.0 + 1e-6).contains(&x)));
            assert!((w[0] + w[1] + w[2] - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn degenerate_and_invalid_triangles() {
        let a = Point3::new(0.0, 0.0, 0.0);
        let b = Point3::new(2.0, 0.0, 0.0);
        let c = Point3::new(1.0, 0.0, 0.0); // collinear
        let (q, _) = closest_point_on_triangle(Point3::new(1.5, 1.0, 0.0), a, b, c).unwrap();
        assert!(q.distance(Point3::new(1.5, 0.0, 0.0)) < 1e-6);
        let (q, w) = closest_point_on_triangle(Point3::new(5.0, 5.0, 5.0), a, a, a).unwrap();
        assert_eq!(q, a);
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let nan = Point3::new(f32::NAN, 0.0, 0.0);
        assert!(closest_point_on_triangle(nan, a, b, c).is_none());
        assert!(closest_point_on_triangle(a, nan, b, c).is_none());
    }
}
