//! Floating-point error analysis helpers (Higham's gamma bound and ulp steps), as pbrt-v4
//! uses them to bound the rounding error of computed hit points.

/// Half an ulp at 1: the unit roundoff of `f32` arithmetic.
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// Higham's bound `gamma(n) = n u / (1 - n u)` on the relative error of `n` rounded
/// operations in `f32` (u the unit roundoff). Valid for `n u < 1`, so for `n < 2^23`.
#[inline]
#[must_use]
pub fn gamma(n: u32) -> f32 {
    let nu = n as f32 * MACHINE_EPSILON;
    nu / (1.0 - nu)
}

/// The smallest `f32` greater than `v` (`v` itself for `+inf` and NaN; `-0` steps like `+0`).
#[inline]
#[must_use]
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The largest `f32` less than `v` (`v` itself for `-inf` and NaN; `+0` steps like `-0`).
#[inline]
#[must_use]
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_steps_are_the_neighbouring_floats() {
        for v in [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            1e-30,
            -3.5e20,
            f32::MIN_POSITIVE,
            f32::MAX,
        ] {
            let up = next_float_up(v);
            let down = next_float_down(v);
            assert!(up > v && down < v, "{v}: {down} {up}");
            // Nothing lies strictly between a value and its neighbours.
            assert_eq!(next_float_down(up), if v == -0.0 { 0.0 } else { v });
            assert_eq!(next_float_up(down), if v == 0.0 { -0.0 } else { v });
        }
        assert_eq!(next_float_up(0.0), f32::from_bits(1));
        assert_eq!(next_float_down(0.0), -f32::from_bits(1));
        assert_eq!(next_float_up(f32::MAX), f32::INFINITY);
        assert!(next_float_up(f32::NAN).is_nan());
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
        assert_eq!(next_float_down(f32::NEG_INFINITY), f32::NEG_INFINITY);
    }

    #[test]
    fn gamma_bounds_the_error_of_a_sum() {
        // Summing n terms in f32 differs from the exact (f64) sum by at most gamma(n-1) * sum|x|.
        let xs: Vec<f32> = (0..1000)
            .map(|i| ((i * 7919) % 1000) as f32 * 1.1e-3 - 0.3)
            .collect();
        let exact: f64 = xs.iter().map(|&x| f64::from(x)).sum();
        let abs: f64 = xs.iter().map(|&x| f64::from(x).abs()).sum();
        let sum: f32 = xs.iter().sum();
        let bound = f64::from(gamma(999)) * abs;
        assert!((f64::from(sum) - exact).abs() <= bound);
        assert!(gamma(3) > 3.0 * MACHINE_EPSILON);
    }
}
