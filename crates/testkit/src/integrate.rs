//! Numerical integration of densities over rectangular cells, to compute the expected counts
//! of a chi-square test.
//!
//! [`integrate_2d_simpson`] is nested adaptive Simpson quadrature (Lyness, "Notes on the
//! Adaptive Simpson Quadrature Routine", J. ACM 16(3), 1969): accurate and cheap for the
//! smooth densities of sampling warps. For integrands with a discontinuity inside the cell
//! (the indicator of a disk or triangle on a Cartesian grid) adaptive Simpson refines
//! towards the discontinuity to its depth limit and gets slow; use
//! [`integrate_2d_midpoint`] or, better, a grid whose cell boundaries follow the
//! discontinuity.

/// Subintervals the range is split into before adaptive refinement starts, so that a bump
/// between the first five sample points is not missed.
const INITIAL_PANELS: u32 = 4;
/// Maximum recursion depth of each adaptive Simpson panel.
const MAX_DEPTH: u32 = 12;

/// Integral of `f` over `[a, b]` by adaptive Simpson quadrature, to roughly `rel_tol`
/// relative accuracy (for example `1e-10`). `a > b` gives the negated integral.
#[must_use]
pub fn simpson_1d(f: impl Fn(f64) -> f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    simpson_1d_dyn(&f, a, b, rel_tol)
}

fn simpson_1d_dyn(f: &dyn Fn(f64) -> f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    let h = (b - a) / f64::from(INITIAL_PANELS);
    // A coarse composite-Simpson estimate sets the absolute tolerance for the refinement.
    let mut panels = Vec::with_capacity(INITIAL_PANELS as usize);
    let mut estimate = 0.0;
    for i in 0..INITIAL_PANELS {
        let lo = a + h * f64::from(i);
        let hi = if i + 1 == INITIAL_PANELS { b } else { lo + h };
        let (flo, fmid, fhi) = (f(lo), f(0.5 * (lo + hi)), f(hi));
        let whole = (hi - lo) / 6.0 * (flo + 4.0 * fmid + fhi);
        estimate += whole;
        panels.push((lo, hi, flo, fmid, fhi, whole));
    }
    let tol = (rel_tol * estimate.abs()).max(f64::MIN_POSITIVE) / f64::from(INITIAL_PANELS);
    panels
        .into_iter()
        .map(|(lo, hi, flo, fmid, fhi, whole)| {
            simpson_rec(f, lo, hi, flo, fmid, fhi, whole, tol, MAX_DEPTH)
        })
        .sum()
}

/// One adaptive Simpson step on `[a, b]` given `f` at both ends and the midpoint, and the
/// Simpson estimate `whole` over the interval.
#[allow(clippy::too_many_arguments)]
fn simpson_rec(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    let delta = left + right - whole;
    // The halved estimate's error is about delta / 15; adding it is Richardson extrapolation.
    if depth == 0 || delta.abs() <= 15.0 * tol {
        return left + right + delta / 15.0;
    }
    simpson_rec(f, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1)
        + simpson_rec(f, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1)
}

/// Integral of `f(x, y)` over the rectangle `x[0]..x[1]` by `y[0]..y[1]`, by nested adaptive
/// Simpson quadrature to roughly `rel_tol` relative accuracy (for example `1e-10`).
#[must_use]
pub fn integrate_2d_simpson(
    f: impl Fn(f64, f64) -> f64,
    x: [f64; 2],
    y: [f64; 2],
    rel_tol: f64,
) -> f64 {
    let inner = |yv: f64| simpson_1d_dyn(&|xv| f(xv, yv), x[0], x[1], rel_tol);
    simpson_1d_dyn(&inner, y[0], y[1], rel_tol)
}

/// Integral of `f(x, y)` over the rectangle `x[0]..x[1]` by `y[0]..y[1]` by the midpoint
/// rule on an `n` by `n` grid (`n >= 1`). Its error is `O(1 / n^2)` for smooth integrands and
/// `O(1 / n)` across a discontinuity, without the cost blow-up of adaptive refinement.
#[must_use]
pub fn integrate_2d_midpoint(f: impl Fn(f64, f64) -> f64, x: [f64; 2], y: [f64; 2], n: u32) -> f64 {
    let n = n.max(1);
    let hx = (x[1] - x[0]) / f64::from(n);
    let hy = (y[1] - y[0]) / f64::from(n);
    let mut sum = 0.0;
    for j in 0..n {
        let yv = y[0] + hy * (f64::from(j) + 0.5);
        for i in 0..n {
            sum += f(x[0] + hx * (f64::from(i) + 0.5), yv);
        }
    }
    sum * hx * hy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simpson_is_exact_for_cubics_and_accurate_for_smooth_functions() {
        let cubic = simpson_1d(|x| 2.0 * x * x * x - x + 1.0, -1.0, 2.0, 1e-12);
        // Antiderivative x^4/2 - x^2/2 + x from -1 to 2.
        assert!((cubic - (8.0 - 2.0 + 2.0 - (0.5 - 0.5 - 1.0))).abs() < 1e-12);
        let sin = simpson_1d(f64::sin, 0.0, std::f64::consts::PI, 1e-12);
        assert!((sin - 2.0).abs() < 1e-10);
    }

    #[test]
    fn simpson_2d_integrates_a_gaussian_bump() {
        let f = |x: f64, y: f64| (-(x * x + y * y)).exp();
        let got = integrate_2d_simpson(f, [-6.0, 6.0], [-6.0, 6.0], 1e-11);
        assert!((got - std::f64::consts::PI).abs() < 1e-8, "{got}");
    }

    #[test]
    fn midpoint_converges_across_a_discontinuity() {
        // Area of the unit quarter disk.
        let inside = |x: f64, y: f64| if x * x + y * y <= 1.0 { 1.0 } else { 0.0 };
        let got = integrate_2d_midpoint(inside, [0.0, 1.0], [0.0, 1.0], 1000);
        assert!((got - std::f64::consts::FRAC_PI_4).abs() < 1e-4, "{got}");
    }
}
