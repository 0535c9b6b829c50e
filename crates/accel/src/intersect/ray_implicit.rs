//! Ray–implicit surface intersection: the first `t` with `f(o + t d) = 0`.
//!
//! - [`sphere_trace`] for signed distance functions and, more generally, for any `f` with a
//!   Lipschitz bound `L` (`|f(x) - f(y)| <= L |x - y|`): no surface lies within `|f(x)| / L`
//!   of `x`, so the ray may safely advance that far (Hart, *Sphere Tracing: A Geometric
//!   Method for the Antialiased Ray Tracing of Implicit Surfaces*, The Visual Computer 12(10),
//!   1996). It stops when `|f| / L` falls below an absolute distance `hit_epsilon`.
//! - [`find_root`] for a general `f` with such a bound (on `|grad f|`, in world units): it
//!   marches with the same safe steps `|f| / L`, but never trusts a small value of `f`
//!   alone. Once a safe step falls below the `tolerance`, it probes one `tolerance` ahead;
//!   when the sign of `f` changes it refines the bracket with the Illinois variant of
//!   regula falsi (Dowell and Jarratt, BIT 11, 1971), safeguarded by bisection whenever two
//!   steps fail to halve the bracket (the safeguard of Brent, *Algorithms for Minimization
//!   without Derivatives*, 1973, ch. 4), down to the resolution of `f32` points. Roots
//!   farther apart than `tolerance` are never skipped (the safe steps cannot jump over a
//!   root, and a probe step spans at most `tolerance`); a pair of roots closer than that, or
//!   a tangency, may be.
//! - [`find_root_interval`] for an `f` given with an interval extension (a closure bounding
//!   `f` over a box): segments of the ray whose box provably excludes zero are discarded,
//!   the others halved down to `tolerance` (Mitchell, *Robust Ray Intersection with Interval
//!   Arithmetic*, Graphics Interface 1990), then refined like [`find_root`]. It needs no
//!   global Lipschitz bound, so it suits functions like `|p|^2 - 1` on long rays.
//!
//! The normal is the gradient of `f` by central differences, normalized. Its step defaults
//! to `cbrt(f32::EPSILON) * max(|p|_inf, t |d|, tolerance)`: the truncation error of the
//! central difference grows as `h^2` and the rounding error of `f32` evaluations of `f`
//! (about `eps |p|`) divided by `h` as `1 / h`, and `h ~ eps^(1/3)` times the scale balances
//! them (Press et al., *Numerical Recipes*, 3rd ed., section 5.7). Set `normal_step` for
//! surfaces thinner than that. Where the gradient vanishes or is NaN the normal faces the
//! ray: `-d / |d|`.
//!
//! Work is bounded: each takes `max_steps`, the most evaluations of `f` (and of its range)
//! before giving up (the normal takes six more), and refinement stops at `f32` resolution.
//! A NaN value of `f` is a miss. Options outside their ranges give
//! [`AccelError::InvalidOption`]; an invalid ray, an empty or NaN interval, or a non-finite
//! `t_min` is a miss (`Ok(None)`).

use crate::error::AccelError;
use crate::intersect::rounding::round_bounds_outward;
use crate::ray::Ray;
use luxel_math::{Bounds3, Normal3, Point3, Point3d, Vector3, Vector3d};

/// An intersection with an implicit surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImplicitHit {
    /// Ray parameter.
    pub t: f32,
    /// The point `o + t d` (computed in `f64`, rounded).
    pub point: Point3,
    /// The unit gradient of `f` there (outward for `f > 0` outside), or `-d / |d|` where the
    /// gradient vanishes.
    pub normal: Normal3,
    /// How many times `f` was evaluated to find the hit (not counting the normal's six).
    pub evaluations: u32,
}

/// Options of [`sphere_trace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereTraceOptions {
    /// The most evaluations of the distance function (at least 1).
    pub max_steps: u32,
    /// A hit is declared where `|sdf(p)| / lipschitz <= hit_epsilon`: an absolute distance
    /// in world units (finite, `> 0`).
    pub hit_epsilon: f32,
    /// The Lipschitz bound `L` of the function (finite, `> 0`; `1` for an exact signed
    /// distance): each step advances `|sdf(p)| / L`. A bound that is too small may step
    /// through the surface; a larger one is safe but slower.
    pub lipschitz: f32,
    /// The central-difference step of the normal, in world units (finite, `> 0`); `None`
    /// for the default relative step (see the module documentation).
    pub normal_step: Option<f32>,
}

impl Default for SphereTraceOptions {
    /// 512 steps, `hit_epsilon = 1e-5`, `lipschitz = 1`, the default normal step.
    fn default() -> Self {
        Self {
            max_steps: 512,
            hit_epsilon: 1e-5,
            lipschitz: 1.0,
            normal_step: None,
        }
    }
}

/// Options of [`find_root`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootOptions {
    /// The most evaluations of `f` (at least 1), marching and refinement together.
    pub max_steps: u32,
    /// A bound `L` on `|grad f|` along the searched part of the ray, in world units
    /// (`|f(x) - f(y)| <= L |x - y|`; finite, `> 0`).
    pub lipschitz: f32,
    /// The probe step, in world units (finite, `> 0`): roots farther apart than this are
    /// all found; the refinement itself goes on to `f32` resolution.
    pub tolerance: f32,
    /// The central-difference step of the normal, in world units (finite, `> 0`); `None`
    /// for the default relative step.
    pub normal_step: Option<f32>,
}

impl Default for RootOptions {
    /// 1024 evaluations, `lipschitz = 1`, `tolerance = 1e-4`, the default normal step.
    fn default() -> Self {
        Self {
            max_steps: 1024,
            lipschitz: 1.0,
            tolerance: 1e-4,
            normal_step: None,
        }
    }
}

fn invalid(
    option: &'static str,
    value: impl std::fmt::Debug,
    expected: &'static str,
) -> AccelError {
    AccelError::InvalidOption {
        option,
        value: format!("{value:?}"),
        expected,
    }
}

fn check_positive(option: &'static str, v: f32) -> Result<(), AccelError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(option, v, "a finite number > 0"))
    }
}

fn check_common(
    max_steps: u32,
    lipschitz: f32,
    normal_step: Option<f32>,
) -> Result<(), AccelError> {
    if max_steps == 0 {
        return Err(invalid("max_steps", max_steps, "at least 1"));
    }
    check_positive("lipschitz", lipschitz)?;
    if let Some(h) = normal_step {
        check_positive("normal_step", h)?;
    }
    Ok(())
}

impl SphereTraceOptions {
    /// Checks every option's range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_common(self.max_steps, self.lipschitz, self.normal_step)?;
        check_positive("hit_epsilon", self.hit_epsilon)
    }
}

impl RootOptions {
    /// Checks every option's range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_common(self.max_steps, self.lipschitz, self.normal_step)?;
        check_positive("tolerance", self.tolerance)
    }
}

/// The ray in `f64`, and the length of its direction; `None` where nothing can be hit.
fn prepare(ray: &Ray, t_min: f32, t_max: f32) -> Option<(Point3d, Vector3d, f64)> {
    if !ray.is_valid() || !(t_min <= t_max) || !t_min.is_finite() {
        return None;
    }
    let d = ray.dir.as_f64();
    Some((ray.origin.as_f64(), d, d.length()))
}

/// The `f32` point at `t`.
#[inline]
fn point_at(o: Point3d, d: Vector3d, t: f64) -> Point3 {
    (o + d * t).as_f32()
}

/// The unit gradient of `f` at `p` by central differences with step `h`, or `fallback` where
/// it vanishes or is not finite.
fn gradient_normal(f: &impl Fn(Point3) -> f32, p: Point3, h: f32, fallback: Vector3) -> Normal3 {
    let mut g = Vector3d::ZERO;
    for axis in 0..3 {
        let (mut hi, mut lo) = (p, p);
        hi[axis] += h;
        lo[axis] -= h;
        // Divide by the step actually taken between the two f32 points.
        let span = f64::from(hi[axis]) - f64::from(lo[axis]);
        if span > 0.0 {
            g[axis] = (f64::from(f(hi)) - f64::from(f(lo))) / span;
        }
    }
    let len = g.length();
    let n = if len > 0.0 && len.is_finite() {
        (g / len).as_f32()
    } else {
        fallback
    };
    Normal3::new(n.x, n.y, n.z)
}

/// A ray being searched for a root of `f`, with the count of evaluations against the budget.
struct Search<F> {
    f: F,
    o: Point3d,
    d: Vector3d,
    dlen: f64,
    evals: u32,
    max_evals: u32,
    normal_step: Option<f32>,
    /// The smallest scale of the default normal step (`hit_epsilon` or `tolerance`).
    scale_floor: f32,
}

impl<F: Fn(Point3) -> f32> Search<F> {
    fn point(&self, t: f64) -> Point3 {
        point_at(self.o, self.d, t)
    }

    /// `f` at `t`, or `None` when the budget is spent or `f` is NaN there.
    fn eval(&mut self, t: f64) -> Option<f64> {
        if self.evals >= self.max_evals {
            return None;
        }
        self.evals += 1;
        let v = f64::from((self.f)(self.point(t)));
        (!v.is_nan()).then_some(v)
    }

    /// The hit at `t`, with its normal.
    fn hit(&self, t: f64) -> ImplicitHit {
        let p = self.point(t);
        #[allow(clippy::cast_possible_truncation)]
        let travelled = (t.abs() * self.dlen) as f32;
        let h = self.normal_step.unwrap_or_else(|| {
            let scale = p.to_vector().abs().max_component();
            f32::EPSILON.cbrt() * scale.max(travelled).max(self.scale_floor)
        });
        let fallback = (-self.d / self.dlen).as_f32();
        #[allow(clippy::cast_possible_truncation)]
        ImplicitHit {
            t: t as f32,
            point: p,
            normal: gradient_normal(&self.f, p, h, fallback),
            evaluations: self.evals,
        }
    }

    /// The root in the bracket `[a, b]` (`f(a)` and `f(b)` of opposite signs, neither zero)
    /// to the resolution of `f32` points: the Illinois method (regula falsi with the weight
    /// of an end kept twice running halved; Dowell and Jarratt 1971), bisecting whenever
    /// two steps did not halve the bracket (Brent 1973, ch. 4). `None` when the budget runs
    /// out or `f` is NaN.
    fn refine(&mut self, mut a: f64, mut fa: f64, mut b: f64, mut fb: f64) -> Option<f64> {
        let (mut wa, mut wb) = (fa, fb);
        let mut kept = 0_i8; // +1: a was kept last time, -1: b was.
        let mut width_before = b - a;
        let mut bisect = false;
        for k in 0..MAX_REFINE {
            let (pa, pb) = (self.point(a), self.point(b));
            // A new point strictly inside the bracket and not at an end in f32: the secant
            // point if allowed, else the midpoint. When not even the midpoint is new, the
            // bracket is as small as f32 points resolve.
            let is_new = |m: f64| {
                let pm = point_at(self.o, self.d, m);
                m > a && m < b && pm != pa && pm != pb
            };
            let secant = (a * wb - b * wa) / (wb - wa);
            let m = if !bisect && is_new(secant) {
                secant
            } else {
                0.5 * (a + b)
            };
            if !is_new(m) {
                break;
            }
            let fm = self.eval(m)?;
            if fm == 0.0 {
                return Some(m);
            }
            if (fm > 0.0) == (fa > 0.0) {
                (a, fa, wa) = (m, fm, fm);
                if kept == 1 {
                    wb *= 0.5;
                }
                kept = 1;
            } else {
                (b, fb, wb) = (m, fm, fm);
                if kept == -1 {
                    wa *= 0.5;
                }
                kept = -1;
            }
            // Every second step the bracket must have halved, or the next step bisects.
            if k % 2 == 1 {
                bisect = b - a > 0.5 * width_before;
                width_before = b - a;
            } else {
                bisect = false;
            }
        }
        Some(if fa.abs() <= fb.abs() { a } else { b })
    }
}

/// The most refinement steps: enough to bisect an `f64` bracket down to one ulp.
const MAX_REFINE: u32 = 1100;

/// Sphere tracing of `ray` against the surface `sdf = 0` of a signed distance function (or
/// any function with Lipschitz bound `opts.lipschitz`), from `t_min` towards `t_max`.
///
/// Steps `|sdf(p)| / L` along the ray (so an origin inside, `sdf < 0`, finds the exit) and
/// reports the first point with `|sdf(p)| / L <= hit_epsilon`, or, where `f32` rounding of
/// the points lets a step cross the surface (`sdf` changes sign), the better of the two
/// points around the crossing. `Ok(None)` when it passes `t_max`, when `sdf` returns NaN,
/// after `max_steps` evaluations, and for an invalid ray or interval.
///
/// # Errors
/// [`AccelError::InvalidOption`] when `opts` is out of range (see
/// [`SphereTraceOptions::validate`]).
pub fn sphere_trace(
    ray: &Ray,
    sdf: impl Fn(Point3) -> f32,
    opts: SphereTraceOptions,
    t_min: f32,
    t_max: f32,
) -> Result<Option<ImplicitHit>, AccelError> {
    opts.validate()?;
    let Some((o, d, dlen)) = prepare(ray, t_min, t_max) else {
        return Ok(None);
    };
    let mut s = Search {
        f: sdf,
        o,
        d,
        dlen,
        evals: 0,
        max_evals: opts.max_steps,
        normal_step: opts.normal_step,
        scale_floor: opts.hit_epsilon,
    };
    let inv_l = 1.0 / f64::from(opts.lipschitz);
    let eps = f64::from(opts.hit_epsilon);
    let t_end = f64::from(t_max);
    let mut t = f64::from(t_min);
    let mut previous: Option<(f64, f64)> = None;
    while let Some(value) = s.eval(t) {
        let dist = value.abs() * inv_l;
        if dist <= eps {
            return Ok(Some(s.hit(t)));
        }
        if let Some((tp, vp)) = previous {
            if (vp > 0.0) != (value > 0.0) {
                // Hart's steps never cross the surface; rounding of the f32 points did.
                let best = if vp.abs() <= value.abs() { tp } else { t };
                return Ok(Some(s.hit(best)));
            }
        }
        previous = Some((t, value));
        t += dist / dlen;
        if !(t <= t_end) {
            return Ok(None);
        }
    }
    Ok(None)
}

/// The first root of `t -> f(o + t d)` in `[t_min, t_max]`, for an `f` whose gradient is
/// bounded by `opts.lipschitz` (see the module documentation for the method and what it
/// guarantees).
///
/// Returns the bracket end with the smaller `|f|` once the bracket cannot shrink further at
/// `f32` resolution, or a point where `f` is exactly zero (so `f = 0` everywhere gives
/// `t_min`). `Ok(None)` when no sign change is found up to `t_max`, when `f` returns NaN,
/// after `max_steps` evaluations, and for an invalid ray or interval.
///
/// # Errors
/// [`AccelError::InvalidOption`] when `opts` is out of range (see [`RootOptions::validate`]).
pub fn find_root(
    ray: &Ray,
    f: impl Fn(Point3) -> f32,
    opts: RootOptions,
    t_min: f32,
    t_max: f32,
) -> Result<Option<ImplicitHit>, AccelError> {
    opts.validate()?;
    let Some((o, d, dlen)) = prepare(ray, t_min, t_max) else {
        return Ok(None);
    };
    let mut s = Search {
        f,
        o,
        d,
        dlen,
        evals: 0,
        max_evals: opts.max_steps,
        normal_step: opts.normal_step,
        scale_floor: opts.tolerance,
    };
    // |d/dt f(o + t d)| <= L |d|.
    let lt = f64::from(opts.lipschitz) * dlen;
    let probe = f64::from(opts.tolerance) / dlen;
    let t_end = f64::from(t_max);

    let mut a = f64::from(t_min);
    let Some(mut fa) = s.eval(a) else {
        return Ok(None);
    };
    loop {
        if fa == 0.0 {
            return Ok(Some(s.hit(a)));
        }
        if a >= t_end {
            return Ok(None);
        }
        // No root within |f| / L|d| of a (Lipschitz); below the tolerance, probe ahead.
        let step = (fa.abs() / lt).max(probe);
        let b = (a + step).min(t_end);
        if !(b > a) {
            // The step is below the resolution of f64 at a: no progress is possible.
            return Ok(None);
        }
        let Some(fb) = s.eval(b) else {
            return Ok(None);
        };
        if fb == 0.0 {
            return Ok(Some(s.hit(b)));
        }
        if (fb > 0.0) != (fa > 0.0) {
            return Ok(s.refine(a, fa, b, fb).map(|t| s.hit(t)));
        }
        a = b;
        fa = fb;
    }
}

/// Options of [`find_root_interval`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntervalOptions {
    /// The most evaluations of `f` and of its range together (at least 1).
    pub max_steps: u32,
    /// Segments of the ray this short (world units; finite, `> 0`) are not split further:
    /// roots farther apart than this are all found.
    pub tolerance: f32,
    /// The central-difference step of the normal, in world units (finite, `> 0`); `None`
    /// for the default relative step.
    pub normal_step: Option<f32>,
}

impl Default for IntervalOptions {
    /// 4096 evaluations, `tolerance = 1e-4`, the default normal step.
    fn default() -> Self {
        Self {
            max_steps: 4096,
            tolerance: 1e-4,
            normal_step: None,
        }
    }
}

impl IntervalOptions {
    /// Checks every option's range.
    ///
    /// # Errors
    /// [`AccelError::InvalidOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), AccelError> {
        check_common(self.max_steps, 1.0, self.normal_step)?;
        check_positive("tolerance", self.tolerance)
    }
}

/// The first root of `t -> f(o + t d)` in `[t_min, t_max]` by interval bisection (Mitchell,
/// *Robust Ray Intersection with Interval Arithmetic*, Graphics Interface 1990), for an `f`
/// without a useful global Lipschitz bound.
///
/// `range(b)` must enclose `f` over the box `b`: `lo <= f(x) <= hi` for every `x` in `b`
/// (an interval extension, evaluated with outward rounding). Segments of the ray, nearest
/// first, whose box's range excludes zero are discarded; others are halved down to
/// `tolerance`, where a sign change of `f` between the ends is refined as in [`find_root`].
/// A segment whose range contains zero without a sign change at that size (a tangency, two
/// roots closer than `tolerance`, or a loose enclosure) is passed over. A NaN bound counts
/// as enclosing zero. `Ok(None)` as for [`find_root`].
///
/// # Errors
/// [`AccelError::InvalidOption`] when `opts` is out of range (see
/// [`IntervalOptions::validate`]).
pub fn find_root_interval(
    ray: &Ray,
    f: impl Fn(Point3) -> f32,
    range: impl Fn(Bounds3) -> (f32, f32),
    opts: IntervalOptions,
    t_min: f32,
    t_max: f32,
) -> Result<Option<ImplicitHit>, AccelError> {
    opts.validate()?;
    let Some((o, d, dlen)) = prepare(ray, t_min, t_max) else {
        return Ok(None);
    };
    let mut s = Search {
        f,
        o,
        d,
        dlen,
        evals: 0,
        max_evals: opts.max_steps,
        normal_step: opts.normal_step,
        scale_floor: opts.tolerance,
    };
    let min_width = f64::from(opts.tolerance) / dlen;
    // The segment [t_min, t_max] clipped to where the f32 points stay finite.
    let t_end = f64::from(t_max).min(f64::from(f32::MAX) / dlen);
    if !(f64::from(t_min) <= t_end) {
        return Ok(None);
    }
    // Nearest first: a stack with the near half pushed last.
    let mut stack = vec![(f64::from(t_min), t_end)];
    while let Some((a, b)) = stack.pop() {
        if s.evals >= s.max_evals {
            return Ok(None);
        }
        s.evals += 1;
        // Every point of the exact segment, and every f32 point rounded from it, lies in
        // the box of the end points rounded outward.
        let (pa, pb) = (o + d * a, o + d * b);
        let bounds = round_bounds_outward(pa.min(pb), pa.max(pb));
        let (lo, hi) = range(bounds);
        if lo > 0.0 || hi < 0.0 {
            continue;
        }
        let mid = 0.5 * (a + b);
        let splittable =
            mid > a && mid < b && s.point(mid) != s.point(a) && s.point(mid) != s.point(b);
        if b - a > min_width && splittable {
            stack.push((mid, b));
            stack.push((a, mid));
            continue;
        }
        // A short segment: look for a sign change between its ends.
        let Some(fa) = s.eval(a) else {
            return Ok(None);
        };
        if fa == 0.0 {
            return Ok(Some(s.hit(a)));
        }
        let Some(fb) = s.eval(b) else {
            return Ok(None);
        };
        if fb == 0.0 {
            return Ok(Some(s.hit(b)));
        }
        if (fa > 0.0) != (fb > 0.0) {
            return Ok(s.refine(a, fa, b, fb).map(|t| s.hit(t)));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intersect::rounding::{f32_down, f32_up};

    const INF: f32 = f32::INFINITY;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray::new(Point3::from_array(o), Vector3::from_array(d))
    }

    fn len(p: Point3) -> f32 {
        p.to_vector().length()
    }

    fn sphere(c: Point3, r: f32) -> impl Fn(Point3) -> f32 {
        move |p| (p - c).length() - r
    }

    /// Torus around the z axis: major radius `big`, minor `small` (an exact SDF).
    fn torus(big: f32, small: f32) -> impl Fn(Point3) -> f32 {
        move |p| {
            let q = (p.x * p.x + p.y * p.y).sqrt() - big;
            (q * q + p.z * p.z).sqrt() - small
        }
    }

    /// The near root of |o + t d - c| = r in f64 (the reference).
    fn sphere_t(o: Point3, d: Vector3, c: Point3, r: f64) -> f64 {
        let f = o.as_f64() - c.as_f64();
        let d = d.as_f64();
        let (a, b, cc) = (d.dot(d), f.dot(d), f.dot(f) - r * r);
        (-b - (b * b - a * cc).sqrt()) / a
    }

    fn rel_err(got: f32, want: f64) -> f64 {
        (f64::from(got) - want).abs() / want.abs()
    }

    #[test]
    fn sphere_sdf_hits_at_the_analytic_t() {
        let c = Point3::new(0.5, -0.25, 3.0);
        let opts = SphereTraceOptions::default();
        for (o, d) in [
            ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 0.0], [0.3, -0.2, 1.0]),
            ([-4.0, 1.0, 0.0], [1.0, -0.3, 0.7]),
            ([0.5, -0.25, -10.0], [0.0, 0.0, 0.25]),
        ] {
            let r = ray(o, d);
            let hit = sphere_trace(&r, sphere(c, 1.0), opts, 0.0, INF)
                .unwrap()
                .unwrap();
            let want = sphere_t(r.origin, r.dir, c, 1.0);
            assert!(
                rel_err(hit.t, want) < 1e-4,
                "{o:?} {d:?}: {} vs {want}",
                hit.t
            );
            let radial = (hit.point - c).normalize();
            assert!(
                (hit.normal.to_vector() - radial).length() < 1e-3,
                "{:?}",
                hit.normal
            );
        }
        // The same with find_root on the (non-SDF) f = |p - c|^2 - 1: |grad f| = 2 |p - c|,
        // and t_max = 6 keeps |p - c| <= |c| + 6 |d| < 9.5, so L = 24 bounds it.
        let quad = |p: Point3| (p - c).length_squared() - 1.0;
        let opts = RootOptions {
            lipschitz: 24.0,
            tolerance: 1e-5,
            ..RootOptions::default()
        };
        for (o, d) in [
            ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 0.0], [0.3, -0.2, 1.0]),
        ] {
            let r = ray(o, d);
            let hit = find_root(&r, quad, opts, 0.0, 6.0).unwrap().unwrap();
            let want = sphere_t(r.origin, r.dir, c, 1.0);
            assert!(rel_err(hit.t, want) < 1e-6, "{} vs {want}", hit.t);
            let radial = (hit.point - c).normalize();
            assert!((hit.normal.to_vector() - radial).length() < 1e-3);
        }
    }

    #[test]
    fn unit_quadric_x2_y2_z2_minus_1() {
        // f = x^2 + y^2 + z^2 - 1 from (0, 0, -5): |grad f| = 2 |p| <= 2 * 5.2 for t in
        // [0, 10].
        let f = |p: Point3| p.x * p.x + p.y * p.y + p.z * p.z - 1.0;
        let opts = RootOptions {
            lipschitz: 12.0,
            tolerance: 1e-4,
            ..RootOptions::default()
        };
        let r = ray([0.0, 0.0, -5.0], [0.1, 0.05, 1.0]);
        let hit = find_root(&r, f, opts, 0.0, 10.0).unwrap().unwrap();
        let want = sphere_t(r.origin, r.dir, Point3::ORIGIN, 1.0);
        assert!(rel_err(hit.t, want) < 1e-6, "{} vs {want}", hit.t);
        assert!(f(hit.point).abs() < 1e-5);
        // A miss: the line passes at distance 1.5.
        let r = ray([1.5, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert_eq!(find_root(&r, f, opts, 0.0, 10.0).unwrap(), None);
        // From inside (f < 0) at (0, 0, 0.5) along +z: the exit at t = 0.5.
        let r = ray([0.0, 0.0, 0.5], [0.0, 0.0, 1.0]);
        let hit = find_root(&r, f, opts, 0.0, 4.0).unwrap().unwrap();
        assert!((hit.t - 0.5).abs() < 1e-6);
        assert!((hit.normal.z - 1.0).abs() < 1e-4);
    }

    #[test]
    fn torus_plane_union_and_intersection() {
        let opts = SphereTraceOptions::default();
        let tor = torus(2.0, 0.5);
        // Along +x from (-5, 0, 0): the outer equator at x = -2.5, t = 2.5.
        let hit = sphere_trace(
            &ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            &tor,
            opts,
            0.0,
            INF,
        )
        .unwrap()
        .unwrap();
        assert!(rel_err(hit.t, 2.5) < 1e-4, "{}", hit.t);
        assert!((hit.normal.x + 1.0).abs() < 1e-3);
        // Down the z axis through the hole: a miss.
        let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        assert_eq!(sphere_trace(&r, &tor, opts, 0.0, 100.0).unwrap(), None);
        // Down through the tube's top at (2, 0, 0.5): t = 4.5, normal +z.
        let hit = sphere_trace(
            &ray([2.0, 0.0, 5.0], [0.0, 0.0, -1.0]),
            &tor,
            opts,
            0.0,
            INF,
        )
        .unwrap()
        .unwrap();
        assert!(rel_err(hit.t, 4.5) < 1e-4, "{}", hit.t);
        assert!((hit.normal.z - 1.0).abs() < 1e-3);
        // Obliquely into the tube: the tube is the set at distance 0.5 from the circle of
        // radius 2; check the hit point is on it, and t against brute-force sampling of f.
        // Aimed at (-2, 0, 0.3), inside the tube (0.3 from the core circle).
        let r = ray([-4.0, 0.5, 1.5], [2.0, -0.5, -1.2]);
        let hit = sphere_trace(&r, &tor, opts, 0.0, INF).unwrap().unwrap();
        assert!(tor(hit.point).abs() < 2e-5);
        let first_inside = (0..200_000)
            .map(|i| f64::from(i) * 1e-4)
            .find(|&t| tor(point_at(r.origin.as_f64(), r.dir.as_f64(), t)) < 0.0)
            .unwrap();
        assert!(
            (f64::from(hit.t) - first_inside).abs() < 2e-4,
            "{} vs {first_inside}",
            hit.t
        );

        // The plane z = 1 as an SDF, with |n| = 1.
        let plane = |p: Point3| p.z - 1.0;
        let hit = sphere_trace(
            &ray([0.3, 0.4, -1.0], [0.0, 0.6, 0.8]),
            plane,
            opts,
            0.0,
            INF,
        )
        .unwrap()
        .unwrap();
        assert!(rel_err(hit.t, 2.5) < 1e-4, "{}", hit.t);
        assert!((hit.normal.z - 1.0).abs() < 1e-4);

        // Union (min) of two spheres: the nearer one; intersection (max): the lens.
        let (c1, c2) = (Point3::new(0.0, 0.0, 5.0), Point3::new(0.0, 0.0, 6.5));
        let (s1, s2) = (sphere(c1, 1.0), sphere(c2, 1.0));
        let union = |p: Point3| s1(p).min(s2(p));
        let inter = |p: Point3| s1(p).max(s2(p));
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let hit = sphere_trace(&r, union, opts, 0.0, INF).unwrap().unwrap();
        assert!(rel_err(hit.t, 4.0) < 1e-4, "{}", hit.t);
        // The lens spans z in [5.5, 6]: entered at z = 5.5 (on sphere 2).
        let hit = sphere_trace(&r, inter, opts, 0.0, INF).unwrap().unwrap();
        assert!(rel_err(hit.t, 5.5) < 1e-4, "{}", hit.t);
        assert!((hit.normal.z + 1.0).abs() < 1e-3);
        // Off axis, at x = 0.9: sphere 1 is hit (0.9 < 1) but the lens is not (the lens'
        // radius is sqrt(1 - 0.75^2) = 0.661).
        let r = ray([0.9, 0.0, 0.0], [0.0, 0.0, 1.0]);
        assert!(sphere_trace(&r, union, opts, 0.0, INF).unwrap().is_some());
        assert_eq!(sphere_trace(&r, inter, opts, 0.0, 20.0).unwrap(), None);
        // A conservative Lipschitz bound (L = 3) converges to the same point, more slowly.
        let slow = SphereTraceOptions {
            lipschitz: 3.0,
            ..opts
        };
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let fast_hit = sphere_trace(&r, union, opts, 0.0, INF).unwrap().unwrap();
        let slow_hit = sphere_trace(&r, union, slow, 0.0, INF).unwrap().unwrap();
        assert!(rel_err(slow_hit.t, 4.0) < 1e-4);
        assert!(slow_hit.evaluations > fast_hit.evaluations);
    }

    #[test]
    fn starting_inside_finds_the_exit() {
        let hit = sphere_trace(
            &ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            sphere(Point3::ORIGIN, 2.0),
            SphereTraceOptions::default(),
            0.0,
            INF,
        )
        .unwrap()
        .unwrap();
        assert!(rel_err(hit.t, 2.0) < 1e-4);
        assert!((hit.normal.y - 1.0).abs() < 1e-3);
    }

    /// A shell of thickness `w` around the sphere |p| = 1: f = ||p| - 1| - w / 2, Lipschitz 1.
    fn shell(w: f32) -> impl Fn(Point3) -> f32 {
        move |p| (len(p) - 1.0).abs() - 0.5 * w
    }

    /// Naive marching with a fixed step: the first sample with f < 0.
    fn fixed_step(f: &impl Fn(Point3) -> f32, r: &Ray, step: f64, t_max: f64) -> Option<f64> {
        (0..)
            .map(|i| f64::from(i) * step)
            .take_while(|&t| t <= t_max)
            .find(|&t| f(point_at(r.origin.as_f64(), r.dir.as_f64(), t)) <= 0.0)
    }

    #[test]
    fn thin_shell_is_not_skipped() {
        let w = 1e-3;
        let f = shell(w);
        // Head on from z = -3: the shell occupies t in [1.9995, 2.0005].
        let r = ray([0.0, 0.0, -3.0], [0.0, 0.0, 1.0]);
        // Fixed steps of 0.007 sample t = 1.995 and 2.002 around the near wall, and 3.997 and
        // 4.004 around the far one (t in [3.9995, 4.0005]): both walls are skipped.
        let naive = fixed_step(&f, &r, 0.007, 6.0);
        assert!(naive.is_none(), "naive marching found {naive:?}");
        let opts = RootOptions {
            tolerance: 1e-4,
            ..RootOptions::default()
        };
        let hit = find_root(&r, &f, opts, 0.0, 6.0).unwrap().unwrap();
        assert!((f64::from(hit.t) - 1.9995).abs() < 1e-6, "{}", hit.t);
        let hit = sphere_trace(&r, &f, SphereTraceOptions::default(), 0.0, 6.0)
            .unwrap()
            .unwrap();
        assert!((f64::from(hit.t) - 1.9995).abs() < 2e-5, "{}", hit.t);
        // Grazing: the line at distance b = 1 from the centre crosses only the outer sphere
        // of the shell, over a chord of 2 sqrt(1.0005^2 - 1) = 0.0632 around t = 3.
        let r = ray([1.0, 0.0, -3.0], [0.0, 0.0, 1.0]);
        // Steps of 0.08 sample z = -0.04 and 0.04, both outside the shell.
        let naive = fixed_step(&f, &r, 0.08, 6.0);
        assert!(naive.is_none(), "naive marching found {naive:?}");
        // The default normal step (~0.015 here) is wider than the shell: set a finer one.
        let opts = RootOptions {
            normal_step: Some(1e-4),
            ..opts
        };
        let hit = find_root(&r, &f, opts, 0.0, 6.0).unwrap().unwrap();
        let want = 3.0 - (1.0005_f64.powi(2) - 1.0).sqrt();
        assert!(
            (f64::from(hit.t) - want).abs() < 1e-5,
            "{} vs {want}",
            hit.t
        );
        // Outward normal of the outer sphere there.
        let radial = hit.point.to_vector().normalize();
        assert!(
            (hit.normal.to_vector() - radial).length() < 1e-2,
            "{:?}",
            hit.normal
        );
    }

    #[test]
    fn bounded_work_on_pathological_functions() {
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let st = SphereTraceOptions {
            max_steps: 100,
            ..SphereTraceOptions::default()
        };
        let ro = RootOptions {
            max_steps: 100,
            ..RootOptions::default()
        };
        // NaN everywhere: a miss.
        assert_eq!(sphere_trace(&r, |_| f32::NAN, st, 0.0, INF).unwrap(), None);
        assert_eq!(find_root(&r, |_| f32::NAN, ro, 0.0, INF).unwrap(), None);
        // Zero everywhere: a hit at t_min.
        let hit = sphere_trace(&r, |_| 0.0, st, 1.0, 5.0).unwrap().unwrap();
        assert_eq!(hit.t, 1.0);
        // The gradient vanishes: the normal faces the ray.
        assert_eq!(hit.normal, Normal3::new(0.0, 0.0, -1.0));
        assert_eq!(
            find_root(&r, |_| 0.0, ro, 1.0, 5.0).unwrap().unwrap().t,
            1.0
        );
        // A tiny positive constant: sphere tracing and root finding creep on until their
        // budgets run out.
        let tiny = |_: Point3| 1e-3;
        let got = sphere_trace(
            &r,
            tiny,
            SphereTraceOptions {
                hit_epsilon: 1e-6,
                ..st
            },
            0.0,
            INF,
        );
        assert_eq!(got.unwrap(), None);
        assert_eq!(find_root(&r, tiny, ro, 0.0, 1e6).unwrap(), None);
        // Infinite values: one step to t_max.
        assert_eq!(
            find_root(&r, |_| f32::INFINITY, ro, 0.0, 10.0).unwrap(),
            None
        );
        assert_eq!(
            sphere_trace(&r, |_| f32::INFINITY, st, 0.0, 10.0).unwrap(),
            None
        );
        // NaN only past the surface: the surface is still found.
        let half = |p: Point3| if p.z > 3.0 { f32::NAN } else { 2.0 - p.z };
        assert!(find_root(&r, half, ro, 0.0, 10.0).unwrap().is_some());
        // Invalid ray and intervals: misses, not errors.
        let s = sphere(Point3::new(0.0, 0.0, 5.0), 1.0);
        assert_eq!(
            sphere_trace(&ray([0.0; 3], [0.0; 3]), &s, st, 0.0, INF).unwrap(),
            None
        );
        assert_eq!(sphere_trace(&r, &s, st, 5.0, 1.0).unwrap(), None);
        assert_eq!(sphere_trace(&r, &s, st, f32::NAN, 1.0).unwrap(), None);
        assert_eq!(find_root(&r, &s, ro, -INF, 10.0).unwrap(), None);
        // The interval is respected: the sphere at t = 4 is outside [0, 3.9].
        assert_eq!(sphere_trace(&r, &s, st, 0.0, 3.9).unwrap(), None);
        assert_eq!(find_root(&r, &s, ro, 0.0, 3.9).unwrap(), None);
        assert!(find_root(&r, &s, ro, 0.0, 4.0).unwrap().is_some());
    }

    /// `[lo, hi]` of `x^2` for `x` in `[l, h]`, in f64.
    fn square_range(l: f32, h: f32) -> (f64, f64) {
        let (l, h) = (f64::from(l), f64::from(h));
        let (a, b) = (l * l, h * h);
        if l <= 0.0 && h >= 0.0 {
            (0.0, a.max(b))
        } else {
            (a.min(b), a.max(b))
        }
    }

    /// The range of `|p|^2 - 1` over a box, rounded outward to f32.
    fn quadric_range(b: Bounds3) -> (f32, f32) {
        let (xl, xh) = square_range(b.min.x, b.max.x);
        let (yl, yh) = square_range(b.min.y, b.max.y);
        let (zl, zh) = square_range(b.min.z, b.max.z);
        // f64 sums of f32 squares: within 2^-50 relative; widen by that, then round out.
        let (lo, hi) = (xl + yl + zl - 1.0, xh + yh + zh - 1.0);
        let pad = 1e-14 * (xh + yh + zh + 1.0);
        (f32_down(lo - pad), f32_up(hi + pad))
    }

    /// The range of `||p| - 1| - w/2` over a box, rounded outward to f32.
    fn shell_range(w: f32) -> impl Fn(Bounds3) -> (f32, f32) {
        move |b| {
            let near = Point3::new(
                0.0_f32.clamp(b.min.x, b.max.x),
                0.0_f32.clamp(b.min.y, b.max.y),
                0.0_f32.clamp(b.min.z, b.max.z),
            );
            let far = b.min.to_vector().abs().max(b.max.to_vector().abs());
            let (dmin, dmax) = (near.as_f64().to_vector().length(), far.as_f64().length());
            let (lo, hi) = if dmin <= 1.0 && dmax >= 1.0 {
                (0.0, (1.0 - dmin).max(dmax - 1.0))
            } else {
                let (a, c) = ((dmin - 1.0).abs(), (dmax - 1.0).abs());
                (a.min(c), a.max(c))
            };
            let half = 0.5 * f64::from(w);
            (f32_down(lo - half - 1e-12), f32_up(hi - half + 1e-12))
        }
    }

    #[test]
    fn interval_bisection_needs_no_lipschitz_bound() {
        let f = |p: Point3| p.x * p.x + p.y * p.y + p.z * p.z - 1.0;
        let r = ray([0.0, 0.0, -5.0], [0.1, 0.05, 1.0]);
        let want = sphere_t(r.origin, r.dir, Point3::ORIGIN, 1.0);
        // Searching to t = 1e6, |grad f| reaches 2e6: the Lipschitz march crawls and runs out
        // of its budget...
        let lip = RootOptions {
            lipschitz: 2.1e6,
            ..RootOptions::default()
        };
        assert_eq!(find_root(&r, f, lip, 0.0, 1e6).unwrap(), None);
        // ...while interval bisection discards the empty segments wholesale.
        let opts = IntervalOptions::default();
        let hit = find_root_interval(&r, f, quadric_range, opts, 0.0, 1e6)
            .unwrap()
            .unwrap();
        assert!(rel_err(hit.t, want) < 1e-6, "{} vs {want}", hit.t);
        assert!(hit.evaluations < 500, "{}", hit.evaluations);
        assert!((hit.normal.to_vector() - hit.point.to_vector().normalize()).length() < 1e-3);
        // A miss at distance 1.5 is proved quickly.
        let miss = ray([1.5, 0.0, -5.0], [0.0, 0.0, 1.0]);
        assert_eq!(
            find_root_interval(&miss, f, quadric_range, opts, 0.0, 1e6).unwrap(),
            None
        );
        // The thin shell, head on and grazing, as with the Lipschitz march.
        let w = 1e-3;
        let head_on = ray([0.0, 0.0, -3.0], [0.0, 0.0, 1.0]);
        let hit = find_root_interval(&head_on, shell(w), shell_range(w), opts, 0.0, 6.0)
            .unwrap()
            .unwrap();
        assert!((f64::from(hit.t) - 1.9995).abs() < 1e-6, "{}", hit.t);
        let grazing = ray([1.0, 0.0, -3.0], [0.0, 0.0, 1.0]);
        let hit = find_root_interval(&grazing, shell(w), shell_range(w), opts, 0.0, 6.0)
            .unwrap()
            .unwrap();
        let want = 3.0 - (1.0005_f64.powi(2) - 1.0).sqrt();
        assert!(
            (f64::from(hit.t) - want).abs() < 1e-5,
            "{} vs {want}",
            hit.t
        );
    }

    #[test]
    fn interval_bisection_work_is_bounded() {
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let opts = IntervalOptions {
            max_steps: 1000,
            ..IntervalOptions::default()
        };
        // A useless enclosure of a function without roots: everything is subdivided down to
        // the tolerance, until the budget runs out.
        let useless = |_: Bounds3| (-1.0, 1.0);
        assert_eq!(
            find_root_interval(&r, |_| 1.0, useless, opts, 0.0, 1e6).unwrap(),
            None
        );
        let nan = |_: Bounds3| (f32::NAN, f32::NAN);
        assert_eq!(
            find_root_interval(&r, |_| 1.0, nan, opts, 0.0, 1e6).unwrap(),
            None
        );
        assert_eq!(
            find_root_interval(&r, |_| f32::NAN, useless, opts, 0.0, 1.0).unwrap(),
            None
        );
        // f = 0 everywhere: t_min.
        let hit = find_root_interval(&r, |_| 0.0, useless, opts, 2.0, 3.0)
            .unwrap()
            .unwrap();
        assert_eq!(hit.t, 2.0);
        // Invalid input.
        assert_eq!(
            find_root_interval(&r, |_| 0.0, useless, opts, 3.0, 2.0).unwrap(),
            None
        );
        let bad = IntervalOptions {
            tolerance: 0.0,
            ..opts
        };
        assert!(find_root_interval(&r, |_| 0.0, useless, bad, 0.0, 1.0).is_err());
        let bad = IntervalOptions {
            max_steps: 0,
            ..opts
        };
        assert!(find_root_interval(&r, |_| 0.0, useless, bad, 0.0, 1.0).is_err());
    }

    #[test]
    fn invalid_options_are_errors() {
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let s = sphere(Point3::new(0.0, 0.0, 5.0), 1.0);
        let base = SphereTraceOptions::default();
        for bad in [
            SphereTraceOptions {
                max_steps: 0,
                ..base
            },
            SphereTraceOptions {
                lipschitz: 0.0,
                ..base
            },
            SphereTraceOptions {
                lipschitz: -1.0,
                ..base
            },
            SphereTraceOptions {
                lipschitz: f32::NAN,
                ..base
            },
            SphereTraceOptions {
                lipschitz: INF,
                ..base
            },
            SphereTraceOptions {
                hit_epsilon: 0.0,
                ..base
            },
            SphereTraceOptions {
                hit_epsilon: f32::NAN,
                ..base
            },
            SphereTraceOptions {
                normal_step: Some(0.0),
                ..base
            },
        ] {
            let err = sphere_trace(&r, &s, bad, 0.0, INF).unwrap_err();
            assert!(matches!(err, AccelError::InvalidOption { .. }), "{err}");
        }
        let base = RootOptions::default();
        for bad in [
            RootOptions {
                max_steps: 0,
                ..base
            },
            RootOptions {
                lipschitz: 0.0,
                ..base
            },
            RootOptions {
                tolerance: -1.0,
                ..base
            },
            RootOptions {
                tolerance: INF,
                ..base
            },
            RootOptions {
                normal_step: Some(f32::NAN),
                ..base
            },
        ] {
            assert!(find_root(&r, &s, bad, 0.0, INF).is_err());
        }
        let msg = sphere_trace(
            &r,
            &s,
            SphereTraceOptions {
                lipschitz: 0.0,
                ..SphereTraceOptions::default()
            },
            0.0,
            1.0,
        )
        .unwrap_err()
        .to_string();
        assert!(msg.contains("lipschitz"), "{msg}");
    }

    #[test]
    fn refinement_is_safeguarded_on_a_flat_then_steep_function() {
        // g(t) = (t - 2)^9 along z (a very flat root: regula falsi alone stalls at one end):
        // the root is still found to f32 resolution. |g'| = 9 |t - 2|^8 <= 9 * 2^8 on [0, 4].
        let f = |p: Point3| (p.z - 2.0).powi(9);
        let opts = RootOptions {
            lipschitz: 2304.0,
            tolerance: 1e-2,
            max_steps: 5000,
            ..RootOptions::default()
        };
        let r = ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let hit = find_root(&r, f, opts, 0.0, 4.0).unwrap().unwrap();
        // f underflows to zero for |t - 2| < ~1e-5 (f32: 1e-45^(1/9)): t is within that.
        assert!((hit.t - 2.0).abs() < 1e-4, "{}", hit.t);
    }
}
