//! Reconstruction filters by importance sampling: each sample's offset from its pixel's
//! centre is drawn from the filter itself, so every sample has weight 1, a pixel is the
//! plain mean of its samples, and no sample touches another pixel (tiles stay independent,
//! and the image is bit-identical whatever the thread count).
//!
//! Box and tent offsets are drawn exactly (the tent by inverting its cumulative
//! distribution). The Gaussian `exp(−d²/2σ²) − exp(−8)` on `[−4σ, 4σ]` is drawn from its
//! piecewise-linear interpolation at [`GAUSSIAN_KNOTS`] knots (relative error below `1e-4`).

use luxel_scene::Filter;

/// Knots of the tabulated Gaussian.
pub const GAUSSIAN_KNOTS: usize = 257;

/// A filter ready to sample one axis's offset.
#[derive(Clone, Debug)]
pub(crate) enum FilterSampler {
    Box,
    Tent {
        radius: f32,
    },
    /// Piecewise-linear density over `[-radius, radius]`: knot values and the running sum of
    /// segment areas (in units of the segment width).
    Table {
        radius: f32,
        values: Vec<f32>,
        cdf: Vec<f32>,
    },
}

impl FilterSampler {
    pub(crate) fn new(filter: Filter) -> Self {
        match filter {
            Filter::Box => Self::Box,
            Filter::Tent { radius } => Self::Tent { radius },
            Filter::Gaussian { stddev } => {
                let radius = 4.0 * f64::from(stddev);
                let floor = (-8.0f64).exp();
                let n = GAUSSIAN_KNOTS;
                let values: Vec<f32> = (0..n)
                    .map(|i| {
                        let x = -radius + 2.0 * radius * i as f64 / (n - 1) as f64;
                        let s = f64::from(stddev);
                        ((-x * x / (2.0 * s * s)).exp() - floor).max(0.0) as f32
                    })
                    .collect();
                let mut cdf = Vec::with_capacity(n - 1);
                let mut sum = 0.0f64;
                for w in values.windows(2) {
                    sum += 0.5 * f64::from(w[0] + w[1]);
                    cdf.push(sum as f32);
                }
                Self::Table {
                    radius: radius as f32,
                    values,
                    cdf,
                }
            }
        }
    }

    /// The offset from the pixel centre for the uniform number `u` in `[0, 1)`.
    pub(crate) fn offset(&self, u: f32) -> f32 {
        match self {
            Self::Box => u - 0.5,
            Self::Tent { radius } => {
                if u < 0.5 {
                    radius * ((2.0 * u).sqrt() - 1.0)
                } else {
                    radius * (1.0 - (2.0 - 2.0 * u).max(0.0).sqrt())
                }
            }
            Self::Table {
                radius,
                values,
                cdf,
            } => {
                let total = *cdf.last().unwrap_or(&1.0);
                let target = u * total;
                let i = cdf.partition_point(|&c| c <= target).min(cdf.len() - 1);
                let before = if i == 0 { 0.0 } else { cdf[i - 1] };
                let rest = (target - before).max(0.0);
                let (f0, f1) = (values[i], values[i + 1]);
                let df = f1 - f0;
                // Solve f0 t + df t² / 2 = rest for t in [0, 1].
                let t = if df.abs() < 1e-6 * f0.max(1e-30) {
                    if f0 > 0.0 {
                        rest / f0
                    } else {
                        0.5
                    }
                } else {
                    let disc = (f0 * f0 + 2.0 * df * rest).max(0.0);
                    (disc.sqrt() - f0) / df
                };
                let width = 2.0 * radius / (values.len() - 1) as f32;
                (-radius + (i as f32 + t.clamp(0.0, 1.0)) * width).clamp(-*radius, *radius)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_math::Rng;
    use luxel_testkit::chi2::chi2_test;

    /// The exact filter weight at `x`.
    fn weight(filter: Filter, x: f64) -> f64 {
        match filter {
            Filter::Box => f64::from(u8::from(x.abs() <= 0.5)),
            Filter::Tent { radius } => (1.0 - x.abs() / f64::from(radius)).max(0.0),
            Filter::Gaussian { stddev } => {
                let s = f64::from(stddev);
                if x.abs() > 4.0 * s {
                    0.0
                } else {
                    (-x * x / (2.0 * s * s)).exp() - (-8.0f64).exp()
                }
            }
        }
    }

    /// Offsets drawn from each filter follow the exact filter (chi-square over 64 bins whose
    /// expected counts integrate the exact weight), and stay within its radius.
    #[test]
    fn offsets_follow_the_filter() {
        let filters = [
            Filter::Box,
            Filter::Tent { radius: 1.0 },
            Filter::Tent { radius: 2.5 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Gaussian { stddev: 1.3 },
        ];
        let n = 400_000u32;
        let bins = 64usize;
        for f in filters {
            let s = FilterSampler::new(f);
            let r = f64::from(f.radius());
            let mut counts = vec![0u64; bins];
            let mut rng = Rng::new(5, 1);
            for _ in 0..n {
                let x = f64::from(s.offset(rng.uniform_f32()));
                assert!(x.abs() <= r * (1.0 + 1e-6), "{f:?}: {x} beyond the radius");
                let b = (((x + r) / (2.0 * r)) * bins as f64).floor() as usize;
                counts[b.min(bins - 1)] += 1;
            }
            // Expected counts: the exact weight integrated over each bin (Simpson, 64 steps).
            let mut expected: Vec<f64> = (0..bins)
                .map(|b| {
                    let (a, c) = (
                        -r + 2.0 * r * b as f64 / bins as f64,
                        -r + 2.0 * r * (b + 1) as f64 / bins as f64,
                    );
                    let m = 64;
                    let h = (c - a) / m as f64;
                    (0..=m)
                        .map(|i| {
                            let wgt = if i == 0 || i == m {
                                1.0
                            } else if i % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            };
                            wgt * weight(f, a + i as f64 * h)
                        })
                        .sum::<f64>()
                        * h
                        / 3.0
                })
                .collect();
            let total: f64 = expected.iter().sum();
            for e in &mut expected {
                *e *= f64::from(n) / total;
            }
            chi2_test(&counts, &expected, 0.01, filters.len())
                .verdict()
                .unwrap_or_else(|e| panic!("{f:?}: {e}"));
        }
    }
}
