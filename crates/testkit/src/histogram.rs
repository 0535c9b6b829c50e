//! Histograms of samples over 2D grids, and the spherical grid used to test directional
//! sampling routines.
//!
//! A [`Histogram2d`] bins points of a rectangle into `nx` by `ny` equal cells. A
//! [`DirectionHistogram`] bins unit directions by `(cos theta, phi)`: because the solid angle
//! is `d omega = d(cos theta) d phi`, every cell of that grid has the exact solid angle
//! `delta(cos theta) * delta(phi)`, and the expected count of a cell is the integral of the
//! pdf over a plain rectangle (Mitsuba 3's `SphericalDomain` does the same).

use std::f64::consts::TAU;

use crate::chi2::{chi2_test, Chi2Result};
use crate::integrate::integrate_2d_simpson;

/// Relative accuracy used when a histogram integrates a density over its cells.
const CELL_REL_TOL: f64 = 1e-7;

/// Counts of 2D samples over an `nx` by `ny` grid of equal cells covering
/// `x_range[0]..=x_range[1]` by `y_range[0]..=y_range[1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram2d {
    nx: usize,
    ny: usize,
    x_range: [f64; 2],
    y_range: [f64; 2],
    /// Row-major counts: cell `(ix, iy)` is at `iy * nx + ix`.
    counts: Vec<u64>,
    outside: u64,
}

impl Histogram2d {
    /// An empty histogram of `nx` by `ny` cells over the given ranges.
    ///
    /// # Panics
    /// Panics when `nx` or `ny` is zero or a range is empty or not finite: those are bugs in
    /// the calling test.
    #[must_use]
    pub fn new(nx: usize, ny: usize, x_range: [f64; 2], y_range: [f64; 2]) -> Self {
        assert!(
            nx > 0 && ny > 0,
            "histogram needs at least one cell, got {nx} x {ny}"
        );
        for r in [x_range, y_range] {
            assert!(
                r[0] < r[1] && r[0].is_finite() && r[1].is_finite(),
                "histogram range {r:?} is empty or not finite"
            );
        }
        Self {
            nx,
            ny,
            x_range,
            y_range,
            counts: vec![0; nx * ny],
            outside: 0,
        }
    }

    /// Cells along x.
    #[must_use]
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Cells along y.
    #[must_use]
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// Adds one sample. Ranges are closed, so a sample on the upper boundary lands in the last
    /// cell; a NaN sample or one outside the ranges is counted by [`Self::outside`].
    pub fn add(&mut self, x: f64, y: f64) {
        match (bin(x, self.x_range, self.nx), bin(y, self.y_range, self.ny)) {
            (Some(ix), Some(iy)) => self.counts[iy * self.nx + ix] += 1,
            _ => self.outside += 1,
        }
    }

    /// Records a sample that has no place in the grid (for example a direction that is not of
    /// unit length), so that the chi-square test fails.
    pub fn add_outside(&mut self) {
        self.outside += 1;
    }

    /// Row-major counts: cell `(ix, iy)` is at `iy * nx + ix`.
    #[must_use]
    pub fn counts(&self) -> &[u64] {
        &self.counts
    }

    /// Samples that fell outside the grid or were NaN.
    #[must_use]
    pub fn outside(&self) -> u64 {
        self.outside
    }

    /// All samples added, inside the grid or not.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.outside
    }

    /// The extent `([x0, x1], [y0, y1])` of cell `(ix, iy)`.
    #[must_use]
    pub fn cell_rect(&self, ix: usize, iy: usize) -> ([f64; 2], [f64; 2]) {
        (
            edges(self.x_range, self.nx, ix),
            edges(self.y_range, self.ny, iy),
        )
    }

    /// Expected counts per cell, in the order of [`Self::counts`]: the number of samples
    /// added times `cell_integral(x_edges, y_edges)`, which must return the probability of a
    /// sample falling into that cell (the pdf integrated over it, exactly or numerically).
    #[must_use]
    pub fn expected_counts(&self, cell_integral: impl Fn([f64; 2], [f64; 2]) -> f64) -> Vec<f64> {
        let n = count_as_f64(self.total());
        let mut out = Vec::with_capacity(self.counts.len());
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let (x, y) = self.cell_rect(ix, iy);
                out.push(n * cell_integral(x, y));
            }
        }
        out
    }

    /// Expected counts per cell for samples with density `pdf(x, y)` (with respect to
    /// `dx dy`), integrated over each cell by adaptive Simpson quadrature. `pdf` should be
    /// smooth inside each cell; see [`crate::integrate`].
    #[must_use]
    pub fn expected_counts_from_pdf(&self, pdf: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        self.expected_counts(|x, y| integrate_2d_simpson(&pdf, x, y, CELL_REL_TOL))
    }

    /// Chi-square test of the counts against `expected` (one entry per cell, as returned by
    /// [`Self::expected_counts`]); see [`chi2_test`] for `alpha` and `num_tests`. Any sample
    /// outside the grid fails the test.
    #[must_use]
    pub fn chi2_test(&self, expected: &[f64], alpha: f64, num_tests: usize) -> Chi2Result {
        let mut result = chi2_test(&self.counts, expected, alpha, num_tests);
        if self.outside > 0 {
            let prefix = format!(
                "{} of {} samples fell outside the histogram domain x in {:?}, y in {:?} \
                 (or were NaN)",
                self.outside,
                self.total(),
                self.x_range,
                self.y_range
            );
            result.set_failure(match result.verdict() {
                Ok(()) => prefix,
                Err(msg) => format!("{prefix}; {msg}"),
            });
        }
        result
    }
}

/// The cell of `v` among `n` equal cells of the closed range `r`, or `None` when outside or
/// NaN.
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
fn bin(v: f64, r: [f64; 2], n: usize) -> Option<usize> {
    if !(v >= r[0] && v <= r[1]) {
        return None;
    }
    let t = (v - r[0]) / (r[1] - r[0]) * n as f64;
    // `t` is in [0, n]; the cast truncates towards zero, and `min` puts the upper boundary
    // into the last cell.
    Some((t as usize).min(n - 1))
}

/// The edges of cell `i` among `n` equal cells of `r`, exactly `r[1]` at the top.
#[allow(clippy::cast_precision_loss)]
fn edges(r: [f64; 2], n: usize, i: usize) -> [f64; 2] {
    let at = |k: usize| {
        if k == n {
            r[1]
        } else {
            r[0] + (r[1] - r[0]) * (k as f64 / n as f64)
        }
    };
    [at(i), at(i + 1)]
}

#[allow(clippy::cast_precision_loss)]
fn count_as_f64(n: u64) -> f64 {
    n as f64
}

/// Which part of the unit sphere a [`DirectionHistogram`] covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphereDomain {
    /// The whole sphere: `cos theta` in `[-1, 1]`.
    Sphere,
    /// The upper hemisphere about `+z`: `cos theta` in `[0, 1]`. Samples with `z < 0` count
    /// as outside and fail the test.
    Hemisphere,
}

impl SphereDomain {
    /// The range of `cos theta` the domain covers.
    #[must_use]
    pub fn cos_theta_range(self) -> [f64; 2] {
        match self {
            Self::Sphere => [-1.0, 1.0],
            Self::Hemisphere => [0.0, 1.0],
        }
    }
}

/// Spherical coordinates `(cos theta, phi)` of a direction, with theta measured from `+z` and
/// `phi = atan2(y, x)` wrapped to `[0, 2 pi)`. The direction need not be normalized; the
/// result is NaN for a zero or NaN direction.
#[must_use]
pub fn cos_theta_phi(d: [f64; 3]) -> (f64, f64) {
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if len.is_nan() || len == 0.0 {
        return (f64::NAN, f64::NAN);
    }
    let cos_theta = (d[2] / len).clamp(-1.0, 1.0);
    let mut phi = d[1].atan2(d[0]);
    if phi < 0.0 {
        phi += TAU;
    }
    // A tiny negative angle plus 2 pi can round up to exactly 2 pi.
    if phi >= TAU {
        phi = 0.0;
    }
    (cos_theta, phi)
}

/// The unit direction with spherical coordinates `(cos theta, phi)`; inverse of
/// [`cos_theta_phi`].
#[must_use]
pub fn direction_from_cos_theta_phi(cos_theta: f64, phi: f64) -> [f64; 3] {
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    [sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta]
}

/// Counts of unit directions over a grid in `(cos theta, phi)`, for chi-square tests of
/// sampling routines on the sphere or hemisphere.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionHistogram {
    domain: SphereDomain,
    hist: Histogram2d,
}

impl DirectionHistogram {
    /// Directions that are further than this from unit length count as outside: they are
    /// bugs of the sampler, not samples.
    pub const UNIT_TOLERANCE: f64 = 1e-4;

    /// An empty histogram over `domain` with `n_cos_theta` cells in `cos theta` and `n_phi`
    /// cells in `phi`, all of equal solid angle.
    ///
    /// # Panics
    /// Panics when either cell count is zero.
    #[must_use]
    pub fn new(domain: SphereDomain, n_cos_theta: usize, n_phi: usize) -> Self {
        Self {
            domain,
            hist: Histogram2d::new(n_cos_theta, n_phi, domain.cos_theta_range(), [0.0, TAU]),
        }
    }

    /// Adds one direction; a direction that is NaN, not of unit length (within
    /// [`Self::UNIT_TOLERANCE`]) or outside the domain counts as outside.
    pub fn add(&mut self, d: [f64; 3]) {
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if len.is_nan() || (len - 1.0).abs() > Self::UNIT_TOLERANCE {
            self.hist.add_outside();
            return;
        }
        let (cos_theta, phi) = cos_theta_phi(d);
        self.hist.add(cos_theta, phi);
    }

    /// The underlying histogram over `(cos theta, phi)`.
    #[must_use]
    pub fn histogram(&self) -> &Histogram2d {
        &self.hist
    }

    /// Expected counts per cell for directions with density `pdf(direction)` with respect to
    /// solid angle, integrated over each cell in `(cos theta, phi)` by adaptive Simpson
    /// quadrature (exact in measure, since `d omega = d(cos theta) d phi`).
    #[must_use]
    pub fn expected_counts(&self, pdf: impl Fn([f64; 3]) -> f64) -> Vec<f64> {
        self.hist
            .expected_counts_from_pdf(|c, p| pdf(direction_from_cos_theta_phi(c, p)))
    }

    /// Chi-square test of the counts against `expected`; see [`Histogram2d::chi2_test`].
    #[must_use]
    pub fn chi2_test(&self, expected: &[f64], alpha: f64, num_tests: usize) -> Chi2Result {
        self.hist.chi2_test(expected, alpha, num_tests)
    }

    /// The domain the histogram covers.
    #[must_use]
    pub fn domain(&self) -> SphereDomain {
        self.domain
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn binning_is_closed_and_rejects_nan() {
        let mut h = Histogram2d::new(4, 2, [0.0, 1.0], [-1.0, 1.0]);
        h.add(0.0, -1.0);
        h.add(1.0, 1.0);
        h.add(0.26, 0.0);
        h.add(f64::NAN, 0.0);
        h.add(1.01, 0.0);
        assert_eq!(h.counts()[0], 1);
        assert_eq!(h.counts()[7], 1);
        assert_eq!(h.counts()[5], 1);
        assert_eq!(h.outside(), 2);
        assert_eq!(h.total(), 5);
        assert_eq!(h.cell_rect(3, 1), ([0.75, 1.0], [0.0, 1.0]));
    }

    #[test]
    fn outside_samples_fail_the_test() {
        let mut h = Histogram2d::new(2, 1, [0.0, 1.0], [0.0, 1.0]);
        for _ in 0..100 {
            h.add(0.25, 0.5);
            h.add(0.75, 0.5);
        }
        h.add(2.0, 0.5);
        let expected = h.expected_counts(|x, y| (x[1] - x[0]) * (y[1] - y[0]));
        let msg = h.chi2_test(&expected, 0.01, 1).verdict().unwrap_err();
        assert!(msg.contains("1 of 201 samples fell outside"), "{msg}");
    }

    #[test]
    fn spherical_coordinates_round_trip() {
        for &(c, p) in &[(0.3, 0.1), (-0.9, 3.0), (1.0, 0.0), (0.0, 6.0)] {
            let (c2, p2) = cos_theta_phi(direction_from_cos_theta_phi(c, p));
            assert!((c - c2).abs() < 1e-12);
            if c < 1.0 {
                assert!((p - p2).abs() < 1e-12, "{p} vs {p2}");
            }
        }
        let (_, phi) = cos_theta_phi([1.0, -1e-300, 0.0]);
        assert!((0.0..TAU).contains(&phi));
    }

    #[test]
    fn direction_cells_have_exact_solid_angle() {
        let h = DirectionHistogram::new(SphereDomain::Sphere, 10, 20);
        // A constant pdf of 1 / (4 pi) integrates to 1 over the sphere; every cell has the
        // same solid angle, so each gets 1 / 200.
        let mut h2 = h.clone();
        h2.add([0.0, 0.0, 1.0]);
        let e = h2.expected_counts(|_| 1.0 / (4.0 * PI));
        assert!(e.iter().all(|&v| (v - 1.0 / 200.0).abs() < 1e-12));

        // The cosine pdf over the hemisphere: the cell [c0, c1] x [p0, p1] has probability
        // (c1^2 - c0^2) / 2 * (p1 - p0) / pi.
        let mut h = DirectionHistogram::new(SphereDomain::Hemisphere, 8, 6);
        h.add([0.0, 0.0, 1.0]);
        let e = h.expected_counts(|d| d[2].max(0.0) / PI);
        for (i, &v) in e.iter().enumerate() {
            let (c, p) = h.histogram().cell_rect(i % 8, i / 8);
            let want = (c[1] * c[1] - c[0] * c[0]) / 2.0 * (p[1] - p[0]) / PI;
            assert!((v - want).abs() < 1e-12, "cell {i}: {v} vs {want}");
        }
    }

    #[test]
    fn non_unit_and_lower_hemisphere_directions_are_outside() {
        let mut h = DirectionHistogram::new(SphereDomain::Hemisphere, 2, 2);
        h.add([0.0, 0.0, 2.0]);
        h.add([0.0, 0.6, -0.8]);
        h.add([f64::NAN, 0.0, 1.0]);
        h.add([0.6, 0.0, 0.8]);
        assert_eq!(h.histogram().outside(), 3);
        assert_eq!(h.domain(), SphereDomain::Hemisphere);
    }
}
