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
//!
//! The normal is the gradient of `f` by central differences, normalized. Its step defaults
//! to `cbrt(f32::EPSILON) * max(|p|_inf, t |d|, tolerance)`: the truncation error of the
//! central difference grows as `h^2` and the rounding error of `f32` evaluations of `f`
//! (about `eps |p|`) divided by `h` as `1 / h`, and `h ~ eps^(1/3)` times the scale balances
//! them (Press et al., *Numerical Recipes*, 3rd ed., section 5.7). Set `normal_step` for
//! surfaces thinner than that. Where the gradient vanishes or is NaN the normal faces the
//! ray: `-d / |d|`.
//!
//! Work is bounded: both take `max_steps`, the most evaluations of `f` before giving up (the
//! normal takes six more). A NaN value of `f` is a miss. Options outside their ranges give
//! [`AccelError::InvalidOption`]; an invalid ray, an empty or NaN interval, or a non-finite
//! `t_min` is a miss (`Ok(None)`).

use crate::error::AccelError;
use crate::ray::Ray;
use luxel_math::{Normal3, Point3, Point3d, Vector3, Vector3d};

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

/// The hit at `t`, with its normal.
#[allow(clippy::too_many_arguments)]
fn make_hit(
    f: &impl Fn(Point3) -> f32,
    o: Point3d,
    d: Vector3d,
    dlen: f64,
    t: f64,
    evaluations: u32,
    normal_step: Option<f32>,
    scale_floor: f32,
) -> ImplicitHit {
    let p = point_at(o, d, t);
    #[allow(clippy::cast_possible_truncation)]
    let travelled = (t.abs() * dlen) as f32;
    let h = normal_step.unwrap_or_else(|| {
        let scale = p
            .to_vector()
            .abs()
            .max_component()
            .max(travelled)
            .max(scale_floor);
        f32::EPSILON.cbrt() * scale
    });
    let fallback = (-d / dlen).as_f32();
    #[allow(clippy::cast_possible_truncation)]
    ImplicitHit {
        t: t as f32,
        point: p,
        normal: gradient_normal(f, p, h, fallback),
        evaluations,
    }
}

/// Sphere tracing of `ray` against the surface `sdf = 0` of a signed distance function (or
/// any function with Lipschitz bound `opts.lipschitz`), from `t_min` towards `t_max`.
///
/// Steps `|sdf(p)| / L` along the ray (so an origin inside, `sdf < 0`, finds the exit) and
/// reports the first point with `|sdf(p)| / L <= hit_epsilon`, or where the step no longer
/// moves the `f32` point (the surface is then as close as `f32` resolves). `Ok(None)` when
/// it passes `t_max`, when `sdf` returns NaN, after `max_steps` evaluations, and for an
/// invalid ray or interval.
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
    let inv_l = 1.0 / f64::from(opts.lipschitz);
    let eps = f64::from(opts.hit_epsilon);
    let mut t = f64::from(t_min);
    let mut p = point_at(o, d, t);
    for step in 1..=opts.max_steps {
        let dist = f64::from(sdf(p)).abs() * inv_l;
        if dist.is_nan() {
            return Ok(None);
        }
        if dist <= eps {
            return Ok(Some(make_hit(
                &sdf,
                o,
                d,
                dlen,
                t,
                step,
                opts.normal_step,
                opts.hit_epsilon,
            )));
        }
        let next = t + dist / dlen;
        if !(next <= f64::from(t_max)) {
            return Ok(None);
        }
        let q = point_at(o, d, next);
        if q == p {
            // The step is below the resolution of f32 points: the surface is right here.
            return Ok(Some(make_hit(
                &sdf,
                o,
                d,
                dlen,
                t,
                step,
                opts.normal_step,
                opts.hit_epsilon,
            )));
        }
        t = next;
        p = q;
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
    let mut evals = 0_u32;
    let max = opts.max_steps;
    let mut eval = |t: f64| -> Option<f64> {
        if evals >= max {
            return None;
        }
        evals += 1;
        let v = f64::from(f(point_at(o, d, t)));
        (!v.is_nan()).then_some(v)
    };
    // |d/dt f(o + t d)| <= L |d|.
    let lt = f64::from(opts.lipschitz) * dlen;
    let probe = f64::from(opts.tolerance) / dlen;
    let t_end = f64::from(t_max);

    let mut a = f64::from(t_min);
    let Some(mut fa) = eval(a) else {
        return Ok(None);
    };
    let bracket = loop {
        if fa == 0.0 {
            return Ok(Some(make_hit(
                &f,
                o,
                d,
                dlen,
                a,
                evals,
                opts.normal_step,
                opts.tolerance,
            )));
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
        let Some(fb) = eval(b) else {
            return Ok(None);
        };
        if fb == 0.0 {
            return Ok(Some(make_hit(
                &f,
                o,
                d,
                dlen,
                b,
                evals,
                opts.normal_step,
                opts.tolerance,
            )));
        }
        if (fb > 0.0) != (fa > 0.0) {
            break (a, fa, b, fb);
        }
        a = b;
        fa = fb;
    };

    // Refine [a, b], f(a) and f(b) of opposite signs.
    let (mut a, mut fa, mut b, mut fb) = bracket;
    // Illinois: the secant uses these weights, halved at an end that is kept twice running.
    let (mut wa, mut wb) = (fa, fb);
    let mut kept = 0_i8; // -1: a was kept last time, +1: b was.
    let mut width_before = b - a;
    let mut bisect = false;
    for k in 0..200_u32 {
        let (pa, pb) = (point_at(o, d, a), point_at(o, d, b));
        // A new point strictly inside the bracket, and not at an end in f32: the secant
        // point if allowed, else the midpoint; when not even the midpoint is new, the
        // bracket is as small as f32 points resolve.
        let is_new = |m: f64| m > a && m < b && point_at(o, d, m) != pa && point_at(o, d, m) != pb;
        let secant = (a * wb - b * wa) / (wb - wa);
        let m = if !bisect && is_new(secant) {
            secant
        } else {
            0.5 * (a + b)
        };
        if !is_new(m) {
            break;
        }
        let Some(fm) = eval(m) else {
            return Ok(None);
        };
        if fm == 0.0 {
            return Ok(Some(make_hit(
                &f,
                o,
                d,
                dlen,
                m,
                evals,
                opts.normal_step,
                opts.tolerance,
            )));
        }
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
            wa = fm;
            if kept == 1 {
                wb *= 0.5;
            }
            kept = 1;
        } else {
            b = m;
            fb = fm;
            wb = fm;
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
    let t = if fa.abs() <= fb.abs() { a } else { b };
    Ok(Some(make_hit(
        &f,
        o,
        d,
        dlen,
        t,
        evals,
        opts.normal_step,
        opts.tolerance,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // A tiny positive constant: sphere tracing stalls at f32 resolution or runs out of
        // steps; root finding probes but never finds a sign change, within its budget.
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
