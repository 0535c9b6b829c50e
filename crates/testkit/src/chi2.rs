//! Pearson's chi-square goodness-of-fit test, as used to check Monte Carlo sampling routines
//! against their densities (pbrt-v3's `Chi2Test`, Mitsuba 3's `ChiSquareTest`).
//!
//! The caller bins its samples into cells (see [`crate::histogram`]), computes the expected
//! count per cell by integrating the claimed pdf over each cell (see [`crate::integrate`]),
//! and calls [`chi2_test`]. Cells whose expected count is below [`MIN_EXPECTED`] are pooled
//! into one cell so that the chi-square approximation of the statistic's distribution holds.
//!
//! The p-value is the upper tail of the chi-square distribution,
//! `Q(dof / 2, statistic / 2)`, with `Q` the regularized upper incomplete gamma function
//! ([`gamma_q`]), computed by a power series below `x = a + 1` and by a continued fraction
//! above it (the split recommended in Numerical Recipes, 3rd ed., section 6.2).

use std::fmt::Write as _;

/// Cells with an expected count below this are pooled together (the usual rule of thumb for
/// the chi-square approximation; pbrt-v3 and Mitsuba 3 use the same threshold).
pub const MIN_EXPECTED: f64 = 5.0;

/// The outcome of one chi-square test.
#[derive(Clone, Debug, PartialEq)]
pub struct Chi2Result {
    /// Pearson's statistic `sum (observed - expected)^2 / expected` over the cells left after
    /// pooling.
    pub statistic: f64,
    /// Degrees of freedom: cells after pooling minus one.
    pub dof: usize,
    /// Probability of a statistic at least this large if the samples follow the pdf, in
    /// `[0, 1]`.
    pub p_value: f64,
    /// The per-test significance level after the Šidák correction; the test fails when
    /// `p_value < significance`.
    pub significance: f64,
    /// How many input cells were merged into the pooled cell.
    pub pooled_cells: usize,
    /// Sum of all observed counts.
    pub total_observed: u64,
    /// Sum of all expected counts.
    pub total_expected: f64,
    /// Why the test failed, or `None` when it passed.
    failure: Option<String>,
}

impl Chi2Result {
    /// True when the samples are consistent with the pdf at the corrected significance level.
    #[must_use]
    pub fn passed(&self) -> bool {
        self.failure.is_none()
    }

    /// `Ok(())` when the test passed, otherwise a readable message with the statistic,
    /// degrees of freedom and p-value, suitable for `result.verdict().unwrap()` in a test.
    ///
    /// # Errors
    /// Returns the failure message when the samples do not follow the pdf, when a sample fell
    /// into a cell of expected count zero, or when there were too few cells to test.
    pub fn verdict(&self) -> Result<(), String> {
        match &self.failure {
            None => Ok(()),
            Some(msg) => Err(msg.clone()),
        }
    }

    /// Marks the test as failed with `msg` (used by the histograms for samples outside the
    /// grid, which the statistic alone cannot see).
    pub(crate) fn set_failure(&mut self, msg: String) {
        self.failure = Some(msg);
    }
}

/// The per-test significance level that keeps the family-wise level at `alpha` over
/// `num_tests` independent tests (Šidák correction): `1 - (1 - alpha)^(1 / num_tests)`.
///
/// `alpha` is in `(0, 1)`; `num_tests` of zero is treated as one.
#[must_use]
pub fn sidak_significance(alpha: f64, num_tests: usize) -> f64 {
    let n = f64::from(u32::try_from(num_tests.max(1)).unwrap_or(u32::MAX));
    // Computed as -expm1(ln1p(-alpha) / n) so that small alpha keeps its precision.
    -((-alpha).ln_1p() / n).exp_m1()
}

/// Runs Pearson's chi-square test of `observed` counts against `expected` counts, cell by
/// cell (both slices have one entry per cell, in the same order).
///
/// `alpha` is the family-wise significance level (for example `0.01`) and `num_tests` the
/// number of chi-square tests in the suite, for the Šidák correction.
///
/// Cells with expected count below [`MIN_EXPECTED`] are pooled into one cell (Mitsuba 3's
/// rule); when the pooled cell still has an expected count below the threshold it is merged
/// into the cell with the smallest expected count above it. A cell with expected count zero
/// but observed samples fails the test at once: the sampler produced a value where the pdf is
/// zero.
///
/// # Panics
/// Panics when the two slices differ in length (a bug in the calling test).
#[must_use]
pub fn chi2_test(observed: &[u64], expected: &[f64], alpha: f64, num_tests: usize) -> Chi2Result {
    assert_eq!(
        observed.len(),
        expected.len(),
        "chi2_test: {} observed cells but {} expected cells",
        observed.len(),
        expected.len()
    );
    let significance = sidak_significance(alpha, num_tests);
    let total_observed: u64 = observed.iter().sum();
    let total_expected: f64 = expected.iter().sum();
    let mut result = Chi2Result {
        statistic: 0.0,
        dof: 0,
        p_value: 1.0,
        significance,
        pooled_cells: 0,
        total_observed,
        total_expected,
        failure: None,
    };

    // Visit cells by increasing expected count, so that the pooled cell can be merged into
    // the smallest regular cell if it stays below the threshold.
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));

    let mut cells: Vec<(f64, f64)> = Vec::with_capacity(expected.len());
    let mut pool = (0.0_f64, 0.0_f64);
    for &i in &order {
        let (obs, exp) = (count_as_f64(observed[i]), expected[i]);
        if !(exp >= 0.0 && exp.is_finite()) {
            result.failure = Some(format!(
                "chi-square test: expected count of cell {i} is {exp}, not a finite value >= 0"
            ));
            return result;
        }
        if exp == 0.0 {
            if observed[i] > 0 {
                result.failure = Some(format!(
                    "chi-square test: cell {i} has expected count 0 but {} observed samples \
                     (the sampler produces values where the pdf is zero)",
                    observed[i]
                ));
                return result;
            }
            continue;
        }
        if exp < MIN_EXPECTED {
            pool.0 += obs;
            pool.1 += exp;
            result.pooled_cells += 1;
        } else {
            cells.push((obs, exp));
        }
    }
    if pool.1 >= MIN_EXPECTED || (pool.1 > 0.0 && cells.is_empty()) {
        cells.push(pool);
    } else if pool.1 > 0.0 {
        // `cells` is sorted by expected count, so cells[0] is the smallest regular cell.
        cells[0].0 += pool.0;
        cells[0].1 += pool.1;
    }

    if cells.len() < 2 {
        result.failure = Some(format!(
            "chi-square test: only {} cell(s) left after pooling; draw more samples or use \
             more cells",
            cells.len()
        ));
        return result;
    }
    result.statistic = cells
        .iter()
        .map(|&(obs, exp)| (obs - exp) * (obs - exp) / exp)
        .sum();
    result.dof = cells.len() - 1;
    result.p_value = chi2_p_value(result.statistic, result.dof);
    if result.p_value.is_nan() || result.p_value < significance {
        let mut msg = format!(
            "chi-square test rejected the pdf: statistic {:.3} with {} degrees of freedom has \
             p-value {:.3e} < significance {:.3e} (alpha {alpha} over {num_tests} tests)",
            result.statistic, result.dof, result.p_value, significance
        );
        let _ = write!(
            msg,
            "; {total_observed} samples observed, {total_expected:.1} expected, {} cells pooled",
            result.pooled_cells
        );
        result.failure = Some(msg);
    }
    result
}

/// The p-value of a chi-square `statistic` with `dof` degrees of freedom: the probability
/// that a chi-square variable exceeds it, `Q(dof / 2, statistic / 2)`.
///
/// Returns NaN for a NaN statistic and 1 for `dof == 0` or a statistic `<= 0`.
#[must_use]
pub fn chi2_p_value(statistic: f64, dof: usize) -> f64 {
    if statistic.is_nan() {
        return f64::NAN;
    }
    if dof == 0 || statistic <= 0.0 {
        return 1.0;
    }
    let dof = f64::from(u32::try_from(dof).unwrap_or(u32::MAX));
    gamma_q(0.5 * dof, 0.5 * statistic)
}

/// Natural logarithm of the gamma function for `x > 0`, by the Lanczos approximation with
/// `g = 7` and nine coefficients (the coefficient set published by Paul Godfrey, also given on
/// Wikipedia's "Lanczos approximation" page); relative error around `1e-15`.
///
/// Returns NaN for `x <= 0` or NaN.
#[must_use]
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x < 0.5 {
        // Reflection formula Gamma(x) Gamma(1 - x) = pi / sin(pi x) keeps the series in the
        // range where it is accurate.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = COEFFS[0];
    let mut denom = x;
    for &c in &COEFFS[1..] {
        denom += 1.0;
        sum += c / denom;
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// Regularized lower incomplete gamma function `P(a, x) = gamma(a, x) / Gamma(a)`, for
/// `a > 0` and `x >= 0`. Returns NaN outside that domain.
#[must_use]
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) || a.is_infinite() {
        return f64::NAN;
    }
    if x < a + 1.0 {
        gamma_p_series(a, x)
    } else {
        1.0 - gamma_q_continued_fraction(a, x)
    }
}

/// Regularized upper incomplete gamma function `Q(a, x) = 1 - P(a, x)`, for `a > 0` and
/// `x >= 0`. Returns NaN outside that domain. `Q(1, x) = exp(-x)`.
#[must_use]
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) || a.is_infinite() {
        return f64::NAN;
    }
    if x < a + 1.0 {
        1.0 - gamma_p_series(a, x)
    } else {
        gamma_q_continued_fraction(a, x)
    }
}

/// Relative accuracy at which the series and the continued fraction stop.
const GAMMA_EPS: f64 = 1e-15;
/// Iteration cap; both expansions converge in about `sqrt(a)` terms where they are used.
const GAMMA_MAX_ITER: usize = 10_000;

/// `P(a, x)` by the series `e^-x x^a / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n))`,
/// which converges quickly for `x < a + 1`.
fn gamma_p_series(a: f64, x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let mut term = 1.0 / a;
    let mut sum = term;
    let mut denom = a;
    for _ in 0..GAMMA_MAX_ITER {
        denom += 1.0;
        term *= x / denom;
        sum += term;
        if term.abs() < sum.abs() * GAMMA_EPS {
            break;
        }
    }
    (sum.ln() - x + a * x.ln() - ln_gamma(a)).exp()
}

/// `Q(a, x)` by the continued fraction
/// `e^-x x^a / Gamma(a) * 1 / (x + 1 - a - 1 (1 - a) / (x + 3 - a - 2 (2 - a) / (x + 5 - a - ...)))`,
/// evaluated with the modified Lentz method; it converges quickly for `x >= a + 1`.
fn gamma_q_continued_fraction(a: f64, x: f64) -> f64 {
    // Lentz's method replaces zero denominators by this tiny value so that it never divides
    // by zero.
    const TINY: f64 = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    let mut i = 0.0_f64;
    for _ in 0..GAMMA_MAX_ITER {
        i += 1.0;
        let an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < GAMMA_EPS {
            break;
        }
    }
    (h.ln() - x + a * x.ln() - ln_gamma(a)).exp()
}

/// A count as `f64`; exact below `2^53`, which any histogram in a test stays under.
#[allow(clippy::cast_precision_loss)]
fn count_as_f64(n: u64) -> f64 {
    n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1e-300)
    }

    #[test]
    fn ln_gamma_matches_factorials() {
        let mut factorial = 1.0_f64;
        for n in 1..30_u32 {
            // Gamma(n) = (n - 1)!
            let (got, want) = (ln_gamma(f64::from(n)), factorial.ln());
            assert!(
                (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                "ln_gamma({n}) = {got}, want {want}"
            );
            factorial *= f64::from(n);
        }
        // Gamma(1/2) = sqrt(pi).
        assert!(close(
            ln_gamma(0.5),
            std::f64::consts::PI.sqrt().ln(),
            1e-14
        ));
        assert!(ln_gamma(0.0).is_nan() && ln_gamma(-1.0).is_nan());
    }

    #[test]
    fn q_of_one_is_exponential() {
        for &x in &[0.0, 1e-3, 0.5, 1.0, 1.999, 2.0, 5.0, 20.0, 100.0] {
            let q = gamma_q(1.0, x);
            assert!(close(q, (-x).exp(), 1e-12), "Q(1, {x}) = {q}");
        }
    }

    #[test]
    fn q_of_integer_a_matches_poisson_sum() {
        // Q(n, x) = e^-x sum_{k < n} x^k / k! for integer n.
        for n in 1..12_u32 {
            for &x in &[0.3, 2.0, 7.5, 15.0, 40.0] {
                let mut term = 1.0;
                let mut sum = 0.0;
                for k in 0..n {
                    if k > 0 {
                        term *= x / f64::from(k);
                    }
                    sum += term;
                }
                let want = (-x).exp() * sum;
                let got = gamma_q(f64::from(n), x);
                assert!(close(got, want, 1e-11), "Q({n}, {x}) = {got}, want {want}");
                assert!((gamma_p(f64::from(n), x) + got - 1.0).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn chi2_table_values() {
        // Upper critical values of the chi-square distribution (NIST/SEMATECH e-Handbook,
        // table 1.3.6.7.4).
        let table: [(usize, f64, f64); 7] = [
            (1, 3.841, 0.05),
            (2, 5.991, 0.05),
            (5, 15.086, 0.01),
            (10, 18.307, 0.05),
            (10, 23.209, 0.01),
            (30, 43.773, 0.05),
            (100, 124.342, 0.05),
        ];
        for (dof, stat, p) in table {
            let got = chi2_p_value(stat, dof);
            assert!(
                close(got, p, 2e-3),
                "dof {dof}, statistic {stat}: p = {got}"
            );
        }
        assert!(chi2_p_value(f64::NAN, 3).is_nan());
        assert!((chi2_p_value(0.0, 3) - 1.0).abs() < f64::EPSILON);
    }

    #[test]
    fn sidak_correction() {
        assert!(close(sidak_significance(0.01, 1), 0.01, 1e-14));
        let s = sidak_significance(0.01, 5);
        assert!(close(1.0 - (1.0 - s).powi(5), 0.01, 1e-12));
        assert!(s < 0.01 / 5.0 * 1.01 && s > 0.01 / 5.0);
    }

    #[test]
    fn exact_counts_pass_and_skewed_counts_fail() {
        let expected = vec![1000.0; 20];
        let observed = vec![1000_u64; 20];
        let r = chi2_test(&observed, &expected, 0.01, 1);
        assert!(r.passed());
        assert_eq!(r.dof, 19);
        assert!(r.statistic.abs() < 1e-12);

        let mut skewed = observed.clone();
        skewed[0] = 1200;
        skewed[1] = 800;
        let r = chi2_test(&skewed, &expected, 0.01, 1);
        assert!((r.statistic - 80.0).abs() < 1e-9);
        let msg = r.verdict().unwrap_err();
        assert!(msg.contains("19 degrees of freedom"), "{msg}");
    }

    #[test]
    fn small_cells_are_pooled() {
        // Four cells below the threshold pool into one of expected count 8.
        let expected = [2.0, 2.0, 2.0, 2.0, 100.0, 100.0];
        let observed = [3, 1, 2, 2, 101, 99];
        let r = chi2_test(&observed, &expected, 0.01, 1);
        assert_eq!(r.pooled_cells, 4);
        assert_eq!(r.dof, 2);
        assert!((r.statistic - (0.0 + 0.01 + 0.01)).abs() < 1e-12);

        // A pool that stays below the threshold merges into the smallest regular cell.
        let expected = [1.0, 1.0, 10.0, 100.0];
        let observed = [1, 1, 10, 100];
        let r = chi2_test(&observed, &expected, 0.01, 1);
        assert_eq!(r.dof, 1);
        assert!(r.statistic.abs() < 1e-12);
    }

    #[test]
    fn samples_where_the_pdf_is_zero_fail() {
        let r = chi2_test(&[10, 10, 1], &[10.5, 10.5, 0.0], 0.01, 1);
        assert!(r.verdict().unwrap_err().contains("expected count 0"));
        let r = chi2_test(&[10, 10, 0], &[10.0, 10.0, 0.0], 0.01, 1);
        assert!(r.passed());
        assert_eq!(r.dof, 1);
    }

    #[test]
    fn too_few_cells_fail() {
        let r = chi2_test(&[3], &[3.0], 0.01, 1);
        assert!(r.verdict().unwrap_err().contains("only 1 cell"));
    }
}
