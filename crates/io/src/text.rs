//! Byte-level tokenising and number parsing shared by the text formats (OBJ, MTL, ASCII PLY).

/// True for the bytes that separate tokens inside a line.
#[inline]
pub(crate) fn is_ws(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

/// Strips leading and trailing whitespace.
#[inline]
pub(crate) fn trim_ws(s: &[u8]) -> &[u8] {
    let start = s.iter().position(|&b| !is_ws(b)).unwrap_or(s.len());
    let end = s.iter().rposition(|&b| !is_ws(b)).map_or(start, |p| p + 1);
    &s[start..end.max(start)]
}

/// Splits off the first whitespace-separated token: returns `(token, rest)`; the token is
/// empty at the end of the line. `rest` starts right after the token.
#[inline]
pub(crate) fn split_token(s: &[u8]) -> (&[u8], &[u8]) {
    let mut i = 0;
    while i < s.len() && is_ws(s[i]) {
        i += 1;
    }
    let start = i;
    while i < s.len() && !is_ws(s[i]) {
        i += 1;
    }
    (&s[start..i], &s[i..])
}

/// Exact powers of ten in `f32` (10^10 = 2^10 * 5^10 and 5^10 < 2^24, so all are exact).
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Parses a decimal floating-point number, correctly rounded to `f32`.
///
/// Plain decimals with at most 7 significant digits (`-0.0378297`, `552.8`) take Clinger's
/// fast path: the mantissa and the power of ten are both exact in `f32`, so one division
/// rounds correctly (W. D. Clinger, How to Read Floating Point Numbers Accurately, PLDI 1990).
/// Everything else (exponents, long mantissas, `inf`, `nan`) goes to the standard library's
/// parser, which is also correctly rounded. Returns `None` for anything that is not a number.
#[inline]
pub(crate) fn parse_f32(tok: &[u8]) -> Option<f32> {
    let (neg, digits) = match tok.first() {
        Some(b'-') => (true, &tok[1..]),
        Some(b'+') => (false, &tok[1..]),
        _ => (false, tok),
    };
    let mut mantissa: u32 = 0;
    let mut sig = 0u32;
    let mut frac = 0usize;
    let mut seen_dot = false;
    let mut any = false;
    let mut simple = true;
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                any = true;
                if mantissa == 0 && b == b'0' {
                    // Leading zeros are not significant.
                } else {
                    sig += 1;
                    if sig > 7 {
                        simple = false;
                        break;
                    }
                    mantissa = mantissa * 10 + u32::from(b - b'0');
                }
                if seen_dot {
                    frac += 1;
                }
            }
            b'.' if !seen_dot => seen_dot = true,
            _ => {
                simple = false;
                break;
            }
        }
    }
    if simple && any && frac <= 10 {
        // mantissa < 10^7 < 2^24: exact.
        #[allow(clippy::cast_precision_loss)]
        let m = mantissa as f32;
        let v = m / POW10_F32[frac];
        return Some(if neg { -v } else { v });
    }
    let s = core::str::from_utf8(tok).ok()?;
    // The standard parser accepts forms OBJ writers never produce but that are harmless
    // ("inf", "1e5"); it rejects garbage.
    s.parse::<f32>().ok()
}

/// Parses a decimal integer with an optional sign. `None` on overflow or garbage.
#[inline]
pub(crate) fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first() {
        Some(b'-') => (true, &tok[1..]),
        Some(b'+') => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut v: i64 = 0;
    for &b in digits {
        if !b.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i64::from(b - b'0');
    }
    Some(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_parse_correctly_rounded() {
        for s in [
            "0", "-0", "1", "552.8", "-0.0378297", "0.000000", "3.14159265358979", "1e-7", "1.5E3",
            "-2.5e+2", ".5", "5.", "16777217", "0.1", "123456.7", "9999999", "0.0000000001",
            "340282346638528859811704183484516925440", "1.17549435e-38", "inf", "-inf",
        ] {
            let want: f32 = s.parse().unwrap();
            let got = parse_f32(s.as_bytes()).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{s}");
        }
        assert!(parse_f32(b"nan").unwrap().is_nan());
        for bad in ["", "-", ".", "1.2.3", "abc", "1,5", "--1", "1e", "0x10"] {
            assert!(parse_f32(bad.as_bytes()).is_none(), "{bad}");
        }
    }

    #[test]
    fn fast_path_matches_std_on_many_values() {
        // Every 7-digit decimal pattern class, compared bit for bit with the standard parser.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mant = x % 10_000_000;
            let frac = (x >> 40) % 11;
            let s = if frac == 0 { format!("{mant}") } else {
                let digits = format!("{mant:0>width$}", width = frac as usize + 1);
                let (a, b) = digits.split_at(digits.len() - frac as usize);
                format!("{a}.{b}")
            };
            let want: f32 = s.parse().unwrap();
            assert_eq!(parse_f32(s.as_bytes()).unwrap().to_bits(), want.to_bits(), "{s}");
        }
    }

    #[test]
    fn integers_and_tokens() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"+7"), Some(7));
        assert_eq!(parse_i64(b"1x"), None);
        assert_eq!(parse_i64(b"9999999999999999999999"), None);
        assert_eq!(split_token(b"  f 1 2"), (&b"f"[..], &b" 1 2"[..]));
        assert_eq!(split_token(b" \t "), (&b""[..], &b""[..]));
        assert_eq!(trim_ws(b" \tab c \r"), b"ab c");
    }
}
