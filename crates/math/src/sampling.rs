//! Sampling warps: maps from uniform samples `u` in `[0, 1)^2` to distributions over the
//! sphere, hemisphere, disk and triangle, each with its pdf (names as in pbrt-v4's
//! `sampling.h`).
//!
//! Directional pdfs are with respect to solid angle; the disk's with respect to area in the
//! unit disk; the triangle's with respect to area on the triangle. Hemispheres are about
//! `+z`: use a [`Frame`](crate::Frame) to orient them around a surface normal.
//!
//! Every warp is checked by a chi-square goodness-of-fit test against its pdf in
//! `tests/sampling_chi2.rs`.

use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, TAU};

use crate::vector::{Point2, Vector3};
use crate::{INV_2PI, INV_4PI, INV_PI};

/// A direction uniformly distributed over the unit sphere (pdf [`uniform_sphere_pdf`]).
///
/// `u.x` picks `z = 1 - 2 u.x`, uniform in `(-1, 1]` (Archimedes: equal slabs of a sphere
/// have equal areas), and `u.y` the azimuth `phi = 2 pi u.y` (pbrt-v4, section A.5.2).
#[inline]
#[must_use]
pub fn sample_uniform_sphere(u: Point2) -> Vector3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (TAU * u.y).sin_cos();
    Vector3::new(r * cos_phi, r * sin_phi, z)
}

/// The pdf of [`sample_uniform_sphere`] with respect to solid angle: `1 / (4 pi)`.
#[inline]
#[must_use]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

/// A direction uniformly distributed over the hemisphere `z >= 0` (pdf
/// [`uniform_hemisphere_pdf`]): `z = u.x`, `phi = 2 pi u.y`.
#[inline]
#[must_use]
pub fn sample_uniform_hemisphere(u: Point2) -> Vector3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (TAU * u.y).sin_cos();
    Vector3::new(r * cos_phi, r * sin_phi, z)
}

/// The pdf of [`sample_uniform_hemisphere`] with respect to solid angle: `1 / (2 pi)`.
#[inline]
#[must_use]
pub fn uniform_hemisphere_pdf() -> f32 {
    INV_2PI
}

/// A direction on the hemisphere `z >= 0` with density proportional to `cos theta = z` (pdf
/// [`cosine_hemisphere_pdf`]), the importance sampling of a diffuse BRDF.
///
/// Malley's method: a point uniform on the unit disk, lifted vertically onto the hemisphere,
/// is cosine-distributed (pbrt-v4, section A.5.3). The concentric disk map keeps nearby `u`
/// nearby on the hemisphere, which stratified samples need.
#[inline]
#[must_use]
pub fn sample_cosine_hemisphere(u: Point2) -> Vector3 {
    let d = sample_uniform_disk_concentric(u);
    let z = (1.0 - d.x * d.x - d.y * d.y).max(0.0).sqrt();
    Vector3::new(d.x, d.y, z)
}

/// The pdf of [`sample_cosine_hemisphere`] with respect to solid angle: `cos theta / pi`,
/// zero below the horizon (`cos_theta <= 0`).
#[inline]
#[must_use]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

/// A point uniformly distributed on the unit disk (pdf [`uniform_disk_pdf`]), by Shirley and
/// Chiu's concentric map (Shirley and Chiu, "A Low Distortion Map Between Disk and Square",
/// Journal of Graphics Tools 2(3), 1997; the form of pbrt-v4's `SampleUniformDiskConcentric`).
///
/// The map sends concentric squares of `[-1, 1]^2` to concentric circles, so it preserves
/// adjacency and fractional area with little distortion, unlike `r = sqrt(u.x)`.
#[inline]
#[must_use]
pub fn sample_uniform_disk_concentric(u: Point2) -> Point2 {
    // Map u to [-1, 1]^2.
    let ox = 2.0 * u.x - 1.0;
    let oy = 2.0 * u.y - 1.0;
    // The centre would divide zero by zero below.
    if ox == 0.0 && oy == 0.0 {
        return Point2::new(0.0, 0.0);
    }
    // In the wedges |x| > |y| the square's half-side x becomes the radius and y / x the
    // angle within the wedge; the other wedges swap the roles of x and y.
    let (r, theta) = if ox.abs() > oy.abs() {
        (ox, FRAC_PI_4 * (oy / ox))
    } else {
        (oy, FRAC_PI_2 - FRAC_PI_4 * (ox / oy))
    };
    let (sin_t, cos_t) = theta.sin_cos();
    Point2::new(r * cos_t, r * sin_t)
}

/// The pdf of [`sample_uniform_disk_concentric`] with respect to area: `1 / pi`.
#[inline]
#[must_use]
pub fn uniform_disk_pdf() -> f32 {
    INV_PI
}

/// Barycentric coordinates `[b0, b1, b2]` (non-negative, summing to 1) of a point uniformly
/// distributed over a triangle (pdf [`uniform_triangle_pdf`]); the point is
/// `b0 p0 + b1 p1 + b2 p2`.
///
/// Heitz's low-distortion map (Eric Heitz, "A Low-Distortion Map Between Triangle and
/// Square", Unity Technologies technical report, 2019; pbrt-v4's `SampleUniformTriangle`):
/// it shears the square's two halves onto the triangle, area-preserving and without the
/// square root of the classic `1 - sqrt(u.x)` map.
#[inline]
#[must_use]
pub fn sample_uniform_triangle(u: Point2) -> [f32; 3] {
    let (b0, b1) = if u.x < u.y {
        let b0 = u.x / 2.0;
        (b0, u.y - b0)
    } else {
        let b1 = u.y / 2.0;
        (u.x - b1, b1)
    };
    [b0, b1, 1.0 - b0 - b1]
}

/// The pdf of [`sample_uniform_triangle`] with respect to area, for a triangle of area
/// `area > 0`: `1 / area`.
#[inline]
#[must_use]
pub fn uniform_triangle_pdf(area: f32) -> f32 {
    1.0 / area
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Uniform samples plus the corners and edges of the unit square, where the warps
    /// branch or divide.
    fn samples() -> Vec<Point2> {
        let one_minus = 1.0 - f32::EPSILON / 2.0;
        let mut v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(0.5, 0.5),
            Point2::new(one_minus, one_minus),
            Point2::new(0.0, one_minus),
            Point2::new(one_minus, 0.0),
            Point2::new(0.5, 0.0),
            Point2::new(0.25, 0.25),
        ];
        let mut rng = Rng::new(3, 3);
        v.extend((0..10_000).map(|_| rng.uniform_2d()));
        v
    }

    #[test]
    fn sphere_directions_are_unit() {
        for u in samples() {
            for d in [sample_uniform_sphere(u), sample_uniform_hemisphere(u)] {
                assert!((d.length() - 1.0).abs() < 1e-6, "{u:?} -> {d:?}");
            }
            assert!(sample_uniform_hemisphere(u).z >= 0.0);
        }
        assert_eq!(sample_uniform_sphere(Point2::new(0.0, 0.0)), Vector3::Z);
    }

    #[test]
    fn cosine_directions_are_unit_and_above_the_horizon() {
        for u in samples() {
            let d = sample_cosine_hemisphere(u);
            assert!((d.length() - 1.0).abs() < 1e-6, "{u:?} -> {d:?}");
            assert!(d.z >= 0.0);
        }
        assert_eq!(sample_cosine_hemisphere(Point2::new(0.5, 0.5)), Vector3::Z);
    }

    #[test]
    fn disk_points_are_inside_the_disk() {
        for u in samples() {
            let p = sample_uniform_disk_concentric(u);
            assert!(p.x * p.x + p.y * p.y <= 1.0 + 1e-6, "{u:?} -> {p:?}");
        }
        assert_eq!(
            sample_uniform_disk_concentric(Point2::new(0.5, 0.5)),
            Point2::new(0.0, 0.0)
        );
        // The square's edge midpoints land on the circle's axis points.
        let p = sample_uniform_disk_concentric(Point2::new(1.0, 0.5));
        assert!((p.x - 1.0).abs() < 1e-6 && p.y.abs() < 1e-6);
        let p = sample_uniform_disk_concentric(Point2::new(0.5, 0.0));
        assert!(p.x.abs() < 1e-6 && (p.y + 1.0).abs() < 1e-6);
    }

    #[test]
    fn barycentrics_are_valid() {
        for u in samples() {
            let b = sample_uniform_triangle(u);
            assert!(
                b.iter().all(|&x| (0.0..=1.0).contains(&x)),
                "{u:?} -> {b:?}"
            );
            assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-6);
        }
        assert_eq!(
            sample_uniform_triangle(Point2::new(0.0, 0.0)),
            [0.0, 0.0, 1.0]
        );
    }

    #[test]
    fn pdf_values() {
        use core::f32::consts::PI;
        assert!((uniform_sphere_pdf() - 1.0 / (4.0 * PI)).abs() < 1e-9);
        assert!((uniform_hemisphere_pdf() - 1.0 / (2.0 * PI)).abs() < 1e-9);
        assert!((uniform_disk_pdf() - 1.0 / PI).abs() < 1e-9);
        assert!((cosine_hemisphere_pdf(1.0) - 1.0 / PI).abs() < 1e-9);
        assert_eq!(cosine_hemisphere_pdf(-0.5), 0.0);
        assert_eq!(uniform_triangle_pdf(0.5), 2.0);
    }
}
