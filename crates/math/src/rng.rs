//! [`Rng`]: a seeded counter-based random number generator, so that a render's random numbers
//! depend only on `(seed, pixel, sample)` and never on thread scheduling or tile order.
//!
//! A counter-based generator computes draw `i` of a stream as a hash of `(key, i)` instead of
//! stepping a hidden state (Salmon, Moraes, Dror and Shaw, "Parallel Random Numbers: As Easy
//! as 1, 2, 3", SC 2011). Any draw of any stream can therefore be computed directly, in any
//! order, on any thread; [`Rng::for_sample`] gives each `(pixel, sample)` pair its own
//! disjoint range of draws.
//!
//! The hash is two rounds of the SplitMix64 finalizer [`mix64`] (Steele, Lea and Flood, "Fast
//! Splittable Pseudorandom Number Generators", OOPSLA 2014). Its multipliers are David
//! Stafford's "Mix13" constants (Stafford, "Better Bit Mixing: Improving on MurmurHash3's
//! 64-bit Finalizer", 2011), and the counter is spread by the odd golden-ratio constant
//! `2^64 / phi` (Knuth's multiplicative hashing), as in SplitMix64. The first round is
//! SplitMix64 itself, which passes TestU01's BigCrush; the second round keys it by the stream,
//! so that two streams of one seed are not shifted copies of each other.
//!
//! This generator is for Monte Carlo sampling, not for cryptography.

use crate::vector::Point2;

/// The odd constant `floor(2^64 / phi)`, SplitMix64's increment: consecutive multiples of it
/// are spread evenly over the 64-bit range.
const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// Distinct odd constants (digits of pi and e) that separate the seed and stream key words,
/// so that `Rng::new(a, b)` and `Rng::new(b, a)` differ.
const SEED_SALT: u64 = 0x243f_6a88_85a3_08d3;
const STREAM_SALT: u64 = 0xb7e1_5162_8aed_2a6b;

/// Number of draws reserved for each sample by [`Rng::for_sample`]: a sample may use up to
/// `2^32` random numbers before running into the next sample's range.
pub const DRAWS_PER_SAMPLE: u64 = 1 << 32;

/// The SplitMix64 finalizer (Steele, Lea and Flood 2014, with Stafford's Mix13 constants): a
/// bijection on `u64` in which every input bit affects every output bit with probability
/// close to one half. `mix64(0) == 0`.
#[inline]
#[must_use]
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The `f32` in `[0, 1)` made from the top 24 bits of `bits`: `(bits >> 8) * 2^-24`. Every
/// result is exact and evenly spaced; the largest, for `u32::MAX`, is `1 - 2^-24`, never 1.
#[inline]
#[must_use]
#[allow(clippy::cast_precision_loss)]
pub fn u32_to_unit_f32(bits: u32) -> f32 {
    // 24 bits fit the f32 significand exactly, so the conversion does not round up to 1.
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The `f64` in `[0, 1)` made from the top 53 bits of `bits`: `(bits >> 11) * 2^-53`; the
/// largest is `1 - 2^-53`.
#[inline]
#[must_use]
#[allow(clippy::cast_precision_loss)]
pub fn u64_to_unit_f64(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// A counter-based random number generator: draw `i` of stream `(seed, stream)` is a fixed
/// hash of the key and `i`.
///
/// Cloning an `Rng` forks it: both copies produce the same draws from that point on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    /// Key word from the seed.
    k0: u64,
    /// Key word from the stream.
    k1: u64,
    /// Index of the next draw.
    counter: u64,
}

impl Rng {
    /// The stream `stream` of the generator seeded by `seed`, at its first draw. Distinct
    /// `(seed, stream)` pairs give distinct, statistically independent streams.
    #[must_use]
    pub const fn new(seed: u64, stream: u64) -> Self {
        // mix64 is a bijection, so distinct (seed, stream) pairs give distinct keys.
        Self {
            k0: mix64(seed ^ SEED_SALT),
            k1: mix64(stream ^ STREAM_SALT),
            counter: 0,
        }
    }

    /// The generator for sample `sample_index` of pixel `pixel_index` of a render seeded by
    /// `seed`: stream `pixel_index`, starting at draw `sample_index * 2^32`, as pbrt-v4's
    /// `IndependentSampler` does. Each sample thus owns [`DRAWS_PER_SAMPLE`] draws, and the
    /// result does not depend on which thread renders which pixel. Sample indices at or
    /// above `2^32` wrap around and reuse the draws of lower ones.
    #[must_use]
    pub const fn for_sample(seed: u64, pixel_index: u64, sample_index: u64) -> Self {
        let mut rng = Self::new(seed, pixel_index);
        rng.counter = sample_index.wrapping_mul(DRAWS_PER_SAMPLE);
        rng
    }

    /// Skips `n` draws in O(1) (wrapping around after `2^64`).
    #[inline]
    pub fn advance(&mut self, n: u64) {
        self.counter = self.counter.wrapping_add(n);
    }

    /// Index of the next draw within the stream.
    #[inline]
    #[must_use]
    pub const fn index(&self) -> u64 {
        self.counter
    }

    /// The next 64 uniformly distributed bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        // Round one is SplitMix64's output for state k0 + i * gamma; round two keys it by the
        // stream.
        let x = mix64(
            self.k0
                .wrapping_add(self.counter.wrapping_mul(GOLDEN_GAMMA)),
        );
        self.counter = self.counter.wrapping_add(1);
        mix64(x ^ self.k1)
    }

    /// The next 32 uniformly distributed bits (the high half of one 64-bit draw).
    #[inline]
    #[allow(clippy::cast_possible_truncation)]
    pub fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    /// A uniform `f32` in `[0, 1)`, on the grid of multiples of `2^-24`; never 1.
    #[inline]
    pub fn uniform_f32(&mut self) -> f32 {
        u32_to_unit_f32(self.next_u32())
    }

    /// A uniform `f64` in `[0, 1)`, on the grid of multiples of `2^-53`; never 1.
    #[inline]
    pub fn uniform_f64(&mut self) -> f64 {
        u64_to_unit_f64(self.next_u64())
    }

    /// A uniform point in `[0, 1)^2` (two consecutive [`Rng::uniform_f32`] draws), the input
    /// of the sampling warps.
    #[inline]
    pub fn uniform_2d(&mut self) -> Point2 {
        let x = self.uniform_f32();
        let y = self.uniform_f32();
        Point2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use luxel_testkit::{chi2_test, Histogram2d};

    /// Chi-square tests in this module, for the Šidák correction.
    const NUM_CHI2_TESTS: usize = 2;

    #[test]
    fn mix64_reference_values() {
        // SplitMix64 seeded with 0 outputs mix64(gamma) first; this value appears in the
        // reference implementation's test vectors (Vigna's splitmix64.c).
        assert_eq!(mix64(GOLDEN_GAMMA), 0xe220_a839_7b1d_cdaf);
        assert_eq!(mix64(0), 0);
    }

    #[test]
    fn same_key_gives_the_same_sequence() {
        let mut a = Rng::new(7, 3);
        let mut b = Rng::new(7, 3);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        // Forking by clone continues identically.
        let mut c = a.clone();
        assert_eq!(a.uniform_2d(), c.uniform_2d());
    }

    #[test]
    fn different_keys_give_different_sequences() {
        let first = |mut r: Rng| [r.next_u64(), r.next_u64(), r.next_u64()];
        let base = first(Rng::new(1, 2));
        for other in [
            Rng::new(2, 2),
            Rng::new(1, 3),
            Rng::new(2, 1),
            Rng::for_sample(1, 2, 1),
            Rng::for_sample(1, 3, 0),
        ] {
            let o = first(other);
            for (x, y) in base.iter().zip(&o) {
                assert_ne!(x, y);
            }
        }
    }

    #[test]
    fn samples_are_ranges_of_the_pixel_stream() {
        let mut direct = Rng::for_sample(9, 1234, 5);
        let mut stepped = Rng::new(9, 1234);
        stepped.advance(5 * DRAWS_PER_SAMPLE);
        assert_eq!(direct.index(), stepped.index());
        for _ in 0..10 {
            assert_eq!(direct.next_u64(), stepped.next_u64());
        }
        assert_eq!(Rng::for_sample(9, 1234, 0), Rng::new(9, 1234));
    }

    #[test]
    fn unit_floats_never_reach_one() {
        assert_eq!(u32_to_unit_f32(u32::MAX), 1.0 - 2.0_f32.powi(-24));
        assert!(u32_to_unit_f32(u32::MAX) < 1.0);
        assert_eq!(u32_to_unit_f32(0), 0.0);
        assert_eq!(u32_to_unit_f32(1 << 31), 0.5);
        assert_eq!(u64_to_unit_f64(u64::MAX), 1.0 - 2.0_f64.powi(-53));
        let mut r = Rng::new(0, 0);
        for _ in 0..10_000 {
            let (x, y) = (r.uniform_f32(), r.uniform_f64());
            assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
        }
    }

    #[test]
    fn mean_and_variance_of_uniform_draws() {
        // For U(0, 1): mean 1/2, variance 1/12. With n draws the sample mean has standard
        // deviation sqrt(1/12 / n); the sample variance's is sqrt(1/180 / n). Allow 5 sigma.
        let n = 200_000_u32;
        let mut r = Rng::new(42, 0);
        let (mut s1, mut s2) = (0.0_f64, 0.0_f64);
        for _ in 0..n {
            let x = f64::from(r.uniform_f32());
            s1 += x;
            s2 += x * x;
        }
        let nf = f64::from(n);
        let mean = s1 / nf;
        let var = s2 / nf - mean * mean;
        assert!(
            (mean - 0.5).abs() < 5.0 * (1.0 / 12.0 / nf).sqrt(),
            "mean {mean}"
        );
        assert!(
            (var - 1.0 / 12.0).abs() < 5.0 * (1.0 / 180.0 / nf).sqrt(),
            "var {var}"
        );
    }

    #[test]
    fn bits_are_balanced() {
        let n = 20_000_u32;
        let mut ones = [0_u32; 64];
        let mut r = Rng::new(5, 5);
        for _ in 0..n {
            let v = r.next_u64();
            for (bit, count) in ones.iter_mut().enumerate() {
                *count += u32::from((v >> bit) & 1 == 1);
            }
        }
        // Each bit is Binomial(n, 1/2): standard deviation sqrt(n) / 2; allow 5 sigma.
        let tol = 5.0 * f64::from(n).sqrt() / 2.0;
        for (bit, &count) in ones.iter().enumerate() {
            let dev = (f64::from(count) - f64::from(n) / 2.0).abs();
            assert!(dev < tol, "bit {bit} set {count} times out of {n}");
        }
    }

    #[test]
    fn neighbouring_streams_are_uncorrelated() {
        // Pearson correlation of paired draws from adjacent pixels and adjacent samples;
        // for independent streams it is about N(0, 1/n). Allow 5 sigma.
        let n = 50_000_u32;
        let pairs = [
            (Rng::for_sample(1, 100, 0), Rng::for_sample(1, 101, 0)),
            (Rng::for_sample(1, 100, 0), Rng::for_sample(1, 100, 1)),
            (Rng::new(1, 0), Rng::new(2, 0)),
        ];
        for (mut a, mut b) in pairs {
            let (mut sa, mut sb, mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for _ in 0..n {
                let (x, y) = (a.uniform_f64(), b.uniform_f64());
                sa += x;
                sb += y;
                sab += x * y;
                saa += x * x;
                sbb += y * y;
            }
            let nf = f64::from(n);
            let cov = sab / nf - sa / nf * (sb / nf);
            let r = cov / ((saa / nf - (sa / nf).powi(2)) * (sbb / nf - (sb / nf).powi(2))).sqrt();
            assert!(r.abs() < 5.0 / nf.sqrt(), "correlation {r}");
        }
    }

    #[test]
    fn uniform_f32_passes_chi_square() {
        let n = 200_000_u32;
        let cells = 200_usize;
        let mut counts = vec![0_u64; cells];
        let mut r = Rng::new(2024, 1);
        for _ in 0..n {
            // The cell index is the integer part of x * cells, exact since cells < 2^24.
            let x = r.uniform_f32();
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let i = (x * 200.0) as usize;
            counts[i] += 1;
        }
        let expected = vec![f64::from(n) / 200.0; cells];
        let result = chi2_test(&counts, &expected, 0.01, NUM_CHI2_TESTS);
        result.verdict().unwrap();
    }

    #[test]
    fn uniform_2d_passes_chi_square() {
        // Consecutive pairs must be uniform on the square, which also catches correlation
        // between successive draws.
        let mut hist = Histogram2d::new(32, 32, [0.0, 1.0], [0.0, 1.0]);
        let mut r = Rng::for_sample(77, 12, 3);
        for _ in 0..200_000 {
            let p = r.uniform_2d();
            hist.add(f64::from(p.x), f64::from(p.y));
        }
        let expected = hist.expected_counts(|x, y| (x[1] - x[0]) * (y[1] - y[0]));
        hist.chi2_test(&expected, 0.01, NUM_CHI2_TESTS)
            .verdict()
            .unwrap();
    }
}
