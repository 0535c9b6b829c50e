//! Linear RGB colour, and the sRGB transfer curve for reading and writing 8-bit images.
//!
//! [`Rgb`] always holds linear values (radiance, reflectance). sRGB-encoded values only
//! exist at the edges, as `[f32; 3]` or `[u8; 3]`, so that an encoded colour cannot be mixed
//! into lighting computations by accident.

use core::ops::{Add, AddAssign, Div, Mul, MulAssign};

/// A linear-RGB triple (not sRGB-encoded). Radiance, reflectance and vertex colours use it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct Rgb {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
}

impl Rgb {
    /// Black.
    pub const BLACK: Self = Self::new(0.0, 0.0, 0.0);
    /// White.
    pub const WHITE: Self = Self::new(1.0, 1.0, 1.0);

    /// Builds a colour from its three linear components.
    #[inline]
    #[must_use]
    pub const fn new(r: f32, g: f32, b: f32) -> Self {
        Self { r, g, b }
    }

    /// A grey with all components `v`.
    #[inline]
    #[must_use]
    pub const fn splat(v: f32) -> Self {
        Self::new(v, v, v)
    }

    /// True when all three components are finite (not NaN or infinite).
    #[inline]
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.r.is_finite() && self.g.is_finite() && self.b.is_finite()
    }

    /// The components as `[r, g, b]`.
    #[inline]
    #[must_use]
    pub const fn to_array(self) -> [f32; 3] {
        [self.r, self.g, self.b]
    }

    /// Relative luminance `Y` with the Rec. 709 / sRGB primaries' weights
    /// `0.2126 r + 0.7152 g + 0.0722 b` (ITU-R BT.709-6, item 3.2).
    #[inline]
    #[must_use]
    pub fn luminance(self) -> f32 {
        0.2126 * self.r + 0.7152 * self.g + 0.0722 * self.b
    }

    /// The sRGB-encoded components, each by [`srgb_encode`] (not clamped).
    #[inline]
    #[must_use]
    pub fn to_srgb(self) -> [f32; 3] {
        self.to_array().map(srgb_encode)
    }

    /// The linear colour of sRGB-encoded components, each by [`srgb_decode`].
    #[inline]
    #[must_use]
    pub fn from_srgb(encoded: [f32; 3]) -> Self {
        Self::from(encoded.map(srgb_decode))
    }

    /// 8-bit sRGB for an image file: each component encoded, clamped to `[0, 1]`, scaled by
    /// 255 and rounded to nearest. NaN gives 0.
    #[inline]
    #[must_use]
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    pub fn to_srgb8(self) -> [u8; 3] {
        // The clamp keeps the product in [0, 255], and a float-to-int `as` cast maps NaN to 0.
        self.to_srgb()
            .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
    }

    /// The linear colour of 8-bit sRGB components (`v / 255`, decoded). Round-trips exactly
    /// through [`Rgb::to_srgb8`].
    #[inline]
    #[must_use]
    pub fn from_srgb8(encoded: [u8; 3]) -> Self {
        Self::from_srgb(encoded.map(|v| f32::from(v) / 255.0))
    }
}

/// The sRGB transfer function (linear to encoded) of IEC 61966-2-1:1999:
/// `12.92 x` for `x <= 0.0031308`, else `1.055 x^(1/2.4) - 0.055`.
///
/// Values outside `[0, 1]` are not clamped: negative inputs follow the linear segment, inputs
/// above 1 the power segment. NaN stays NaN.
#[inline]
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse sRGB transfer function (encoded to linear) of IEC 61966-2-1:1999:
/// `x / 12.92` for `x <= 0.04045`, else `((x + 0.055) / 1.055)^2.4`.
///
/// Not clamped, like [`srgb_encode`]. NaN stays NaN.
#[inline]
#[must_use]
pub fn srgb_decode(encoded: f32) -> f32 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

impl From<[f32; 3]> for Rgb {
    #[inline]
    fn from(a: [f32; 3]) -> Self {
        Self::new(a[0], a[1], a[2])
    }
}

impl Add for Rgb {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::new(self.r + o.r, self.g + o.g, self.b + o.b)
    }
}

impl AddAssign for Rgb {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl Mul for Rgb {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self::new(self.r * o.r, self.g * o.g, self.b * o.b)
    }
}

impl Mul<f32> for Rgb {
    type Output = Self;
    #[inline]
    fn mul(self, s: f32) -> Self {
        Self::new(self.r * s, self.g * s, self.b * s)
    }
}

impl MulAssign<f32> for Rgb {
    #[inline]
    fn mul_assign(&mut self, s: f32) {
        *self = *self * s;
    }
}

impl Div<f32> for Rgb {
    type Output = Self;
    #[inline]
    fn div(self, s: f32) -> Self {
        Self::new(self.r / s, self.g / s, self.b / s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        // 1.055 * 0.5^(1 / 2.4) - 0.055, evaluated in f64.
        let half = 0.735_356_983_052_449_5_f64;
        assert!((f64::from(srgb_encode(0.5)) - half).abs() < 1e-6);
        #[allow(clippy::cast_possible_truncation)]
        let half_f32 = half as f32;
        assert!((srgb_decode(half_f32) - 0.5).abs() < 1e-6);
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_decode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.001) - 0.012_92).abs() < 1e-9);
        // 18% grey encodes to about 46% (a well-known value: 118 / 255).
        assert_eq!(Rgb::splat(0.18).to_srgb8(), [118; 3]);
        assert!(srgb_encode(f32::NAN).is_nan() && srgb_decode(f32::NAN).is_nan());
    }

    #[test]
    fn curve_is_continuous_at_the_break() {
        // The published constants make the two pieces meet to within about 3e-8.
        let x = 0.003_130_8_f32;
        let linear_piece = 12.92 * x;
        let power_piece = 1.055 * x.powf(1.0 / 2.4) - 0.055;
        assert!((linear_piece - power_piece).abs() < 1e-7);
        assert!((srgb_encode(x) - srgb_encode(x * (1.0 + 1e-6))).abs() < 1e-7);
        let y = 0.040_45_f32;
        assert!((y / 12.92 - ((y + 0.055) / 1.055).powf(2.4)).abs() < 1e-8);
        assert!((srgb_decode(y) - srgb_decode(y * (1.0 + 1e-6))).abs() < 1e-8);
    }

    #[test]
    fn decode_inverts_encode() {
        for i in 0..=1000_u16 {
            let x = f32::from(i) / 1000.0;
            let back = srgb_decode(srgb_encode(x));
            assert!((back - x).abs() <= 1e-6 * (1.0 + x), "{x} -> {back}");
        }
        let c = Rgb::new(0.1, 0.5, 0.9);
        let back = Rgb::from_srgb(c.to_srgb());
        assert!((back.r - c.r).abs() < 1e-6 && (back.g - c.g).abs() < 1e-6);
        assert!((back.b - c.b).abs() < 1e-6);
    }

    #[test]
    fn all_8_bit_values_round_trip() {
        for v in 0..=255_u8 {
            let rgb = Rgb::from_srgb8([v, 255 - v, v / 2]);
            assert_eq!(rgb.to_srgb8(), [v, 255 - v, v / 2]);
        }
    }

    #[test]
    fn srgb8_clamps_and_rounds() {
        assert_eq!(Rgb::new(-1.0, 2.0, f32::NAN).to_srgb8(), [0, 255, 0]);
        assert_eq!(
            Rgb::new(f32::INFINITY, f32::NEG_INFINITY, 1.0).to_srgb8(),
            [255, 0, 255]
        );
        // Just below and above the midpoint between codes 127 and 128.
        let mid = srgb_decode(127.5 / 255.0);
        assert_eq!(Rgb::splat(mid * 0.9999).to_srgb8(), [127; 3]);
        assert_eq!(Rgb::splat(mid * 1.0001).to_srgb8(), [128; 3]);
    }

    #[test]
    fn luminance_weights() {
        assert!((Rgb::WHITE.luminance() - 1.0).abs() < 1e-6);
        assert_eq!(Rgb::new(1.0, 0.0, 0.0).luminance(), 0.2126);
        assert_eq!(Rgb::new(0.0, 1.0, 0.0).luminance(), 0.7152);
        assert_eq!(Rgb::new(0.0, 0.0, 1.0).luminance(), 0.0722);
    }
}
