//! Byte-level tokenising and number parsing shared by the text formats (OBJ, MTL, ASCII PLY).

/// True for the bytes that separate tokens inside a line.
#[inline]
pub(crate) fn is_ws(b: u8) -> bool {
    WS[b as usize]
}

/// Strips leading and trailing whitespace.
#[inline]
pub(crate) fn trim_ws(s: &[u8]) -> &[u8] {
    let start = s.iter().position(|&b| !is_ws(b)).unwrap_or(s.len());
    let end = s.iter().rposition(|&b| !is_ws(b)).map_or(start, |p| p + 1);
    &s[start..end.max(start)]
}

/// The UTF-8 byte-order mark that some editors put before the first byte of a text file.
pub(crate) const BOM: &[u8] = b"\xEF\xBB\xBF";

/// `bytes` without a leading UTF-8 byte-order mark. Places in the result are counted from the
/// first byte after the mark (which is invisible in editors), so a column on line 1 is the one
/// an editor shows.
pub(crate) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(BOM).unwrap_or(bytes)
}

/// The end of the token that starts at `s[i]`: the first whitespace or `#` (a comment may
/// follow a value directly), or the end of `s`.
#[inline]
pub(crate) fn token_end(s: &[u8], i: usize) -> usize {
    s[i..]
        .iter()
        .position(|&b| is_ws(b) || b == b'#')
        .map_or(s.len(), |p| i + p)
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

/// Exact powers of ten in `f64` (5^22 < 2^53).
const POW10_F64: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a decimal floating-point number, correctly rounded to `f32`.
///
/// Numbers of the usual shapes (`-0.0378297`, `552.8`, `1.5e-3`, up to 15 significant digits)
/// take Clinger's fast path: when the decimal mantissa and the power of ten are both exact in
/// floating point, one multiplication or division rounds correctly (W. D. Clinger, How to
/// Read Floating Point Numbers Accurately, PLDI 1990). Up to 7 digits this happens in `f32`
/// directly. Longer mantissas are computed in `f64` and then rounded to `f32`; that double
/// rounding can only go wrong when the `f64` result lies within one `f64` ulp of a point
/// halfway between two `f32` values, and those rare cases, like everything else (`inf`, `nan`,
/// 16+ digits, huge exponents), go to the standard library's parser, which is also correctly
/// rounded. Returns `None` for anything that is not a number.
#[inline]
pub(crate) fn parse_f32(tok: &[u8]) -> Option<f32> {
    parse_f32_fast(tok).or_else(|| core::str::from_utf8(tok).ok()?.parse::<f32>().ok())
}

/// Whitespace lookup: `is_ws` as a table, for the inner loops.
const WS: [bool; 256] = {
    let mut t = [false; 256];
    t[b' ' as usize] = true;
    t[b'\t' as usize] = true;
    t[b'\r' as usize] = true;
    t[0x0b] = true;
    t[0x0c] = true;
    t
};

/// [`parse_f32`]'s fast path without the fallback: `None` means "ask the standard parser".
#[inline]
fn parse_f32_fast(tok: &[u8]) -> Option<f32> {
    match scan_f32(tok, 0) {
        Some((v, end)) if end == tok.len() => Some(v),
        _ => None,
    }
}

/// Parses a number of the usual shapes (see [`parse_f32`]) that starts at `s[start]` and ends
/// at whitespace, a `#` (a comment right after the number) or the end of `s`: returns the value and the index where it ends. `None`
/// when the token is anything else (an unusual form, garbage, or a value the fast path cannot
/// round correctly); the caller then finds the token's end and uses [`parse_f32`].
#[inline]
#[allow(clippy::cast_precision_loss, clippy::cast_possible_truncation)]
pub(crate) fn scan_f32(s: &[u8], start: usize) -> Option<(f32, usize)> {
    let mut i = start;
    let neg = match s.get(i) {
        Some(b'-') => {
            i += 1;
            true
        }
        Some(b'+') => {
            i += 1;
            false
        }
        _ => false,
    };
    let mut mantissa: u64 = 0;
    let mut sig = 0u32;
    let mut exp10: i64 = 0;
    let mut any = false;
    let mut seen_dot = false;
    while i < s.len() {
        let b = s[i];
        let d = b.wrapping_sub(b'0');
        if d <= 9 {
            any = true;
            if mantissa != 0 || d != 0 {
                sig += 1;
                if sig > 15 {
                    return None;
                }
                mantissa = mantissa * 10 + u64::from(d);
            }
            exp10 -= i64::from(seen_dot);
        } else if b == b'.' && !seen_dot {
            seen_dot = true;
        } else if (b == b'e' || b == b'E') && any {
            let e_start = i + 1;
            let mut j = e_start;
            while j < s.len() && !WS[s[j] as usize] && s[j] != b'#' {
                j += 1;
            }
            let e = parse_i64(&s[e_start..j])?;
            if e.abs() > 400 {
                return None;
            }
            exp10 += e;
            i = j;
            break;
        } else if WS[b as usize] || b == b'#' {
            // A comment may follow a number directly (`v 1 2 3#c`).
            break;
        } else {
            return None;
        }
        i += 1;
    }
    if !any {
        return None;
    }
    let v = if mantissa == 0 {
        0.0
    } else if mantissa < (1 << 24) && exp10.abs() <= 10 {
        // Both operands exact in f32: one correctly rounded operation.
        let m = mantissa as f32;
        let p = POW10_F32[exp10.unsigned_abs() as usize];
        if exp10 >= 0 {
            m * p
        } else {
            m / p
        }
    } else if exp10.abs() <= 22 {
        // mantissa < 10^15 < 2^53: exact in f64.
        let m = mantissa as f64;
        let p = POW10_F64[exp10.unsigned_abs() as usize];
        let d = if exp10 >= 0 { m * p } else { m / p };
        if !(f64::from(f32::MIN_POSITIVE)..f64::from(f32::MAX)).contains(&d) {
            return None;
        }
        // The 29 low mantissa bits are those that rounding to f32 drops; a value at (or one
        // ulp from) the halfway pattern 1000...0 might round differently from the exact one.
        let low = d.to_bits() & ((1 << 29) - 1);
        if low.abs_diff(1 << 28) <= 1 {
            return None;
        }
        d as f32
    } else {
        return None;
    };
    Some((if neg { -v } else { v }, i))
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
            "0",
            "-0",
            "1",
            "552.8",
            "-0.0378297",
            "0.000000",
            "3.14159265358979",
            "1e-7",
            "1.5E3",
            "-2.5e+2",
            ".5",
            "5.",
            "16777217",
            "0.1",
            "123456.7",
            "9999999",
            "0.0000000001",
            "340282346638528859811704183484516925440",
            "1.17549435e-38",
            "inf",
            "-inf",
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
        // Decimals of 1 to 17 digits with and without exponents, compared bit for bit with the
        // standard parser.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in 0..300_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = 1 + (x >> 58) % 17;
            let mant = x % 10u64.pow(u32::try_from(digits).unwrap());
            let frac = (x >> 40) % (digits + 1);
            let s = if frac == 0 {
                format!("{mant}")
            } else {
                let digits = format!("{mant:0>width$}", width = frac as usize + 1);
                let (a, b) = digits.split_at(digits.len() - frac as usize);
                format!("{a}.{b}")
            };
            let s = if i % 3 == 0 {
                format!("{s}e{}", (x >> 20) % 60)
            } else if i % 3 == 1 {
                format!("{s}e-{}", (x >> 20) % 60)
            } else {
                s
            };
            let want: f32 = s.parse().unwrap();
            assert_eq!(
                parse_f32(s.as_bytes()).unwrap().to_bits(),
                want.to_bits(),
                "{s}"
            );
        }
        // Values whose f64 rounding lands exactly halfway between two f32 values.
        for s in [
            "1.00000005960464477539",
            "16777217",
            "0.100000001490116119384765625",
            "33554431e-1",
        ] {
            let want: f32 = s.parse().unwrap();
            assert_eq!(
                parse_f32(s.as_bytes()).unwrap().to_bits(),
                want.to_bits(),
                "{s}"
            );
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
        assert_eq!(token_end(b"12#c", 0), 2);
        assert_eq!(token_end(b"a b", 0), 1);
        assert_eq!(strip_bom(b"\xEF\xBB\xBFv 1"), b"v 1");
        assert_eq!(strip_bom(b"v 1"), b"v 1");
    }

    /// `v 1 2 3#c` is a vertex and a comment, as other readers take it.
    #[test]
    fn comment_right_after_a_number_ends_it() {
        assert_eq!(scan_f32(b"3#c", 0), Some((3.0, 1)));
        assert_eq!(scan_f32(b"1.5e3#", 0), Some((1500.0, 5)));
    }
}
