//! Fast decimal text of `f64` in exactly the form of Rust's `Display`
//! (`format!("{v}")`): the shortest digits that read back to the same
//! number, laid out without an exponent (`0.000025`, `13.6`, `-0`, `1e16`
//! as `10000000000000000`). The digits come from the Żmij algorithm (the
//! `zmij` crate, Schubfach-based), which finds the same shortest, closest
//! digit string as the standard library's Grisu/Dragon formatting at a
//! fraction of the cost; only the layout is redone here. The two could
//! differ only where two shortest digit strings are equally close to the
//! number (the standard library rounds such a tie up); those few numbers,
//! which have an exact decimal expansion of at most 18 digits ending in 5,
//! are written by the standard library.

use std::io::Write as _;

/// Most significant digits plus padding a finite `f64` needs here (Żmij
/// writes at most 17 significant digits; trailing zeros of its decimal
/// form are dropped before they are stored).
const MAX_DIGITS: usize = 40;

/// Appends `v` to `out` as `format!("{v}")` writes it.
pub(crate) fn push_f64(out: &mut Vec<u8>, v: f64) {
    if !v.is_finite() {
        // "NaN", "inf", "-inf": rare, and a non-finite table is refused
        // before it is written anyway.
        let _ = write!(out, "{v}");
        return;
    }
    let mut buf = zmij::Buffer::new();
    let full = buf.format_finite(v).as_bytes();
    // Without an exponent Żmij's text is Display's, but for the `.0` it
    // gives whole numbers; a tie needs at least 16 significant digits.
    // (Żmij writes an exponent only outside 1e-5 ≤ |v| < 1e16.)
    let plain = (1e-5..1e15).contains(&v.abs()) || !full.contains(&b'e');
    if plain && (full.len() < 17 || !tie_possible(v)) {
        out.extend_from_slice(full.strip_suffix(b".0").unwrap_or(full));
        return;
    }
    let (negative, text) = match full.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, full),
    };
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(i) => (&text[..i], parse_exponent(&text[i + 1..])),
        None => (text, 0),
    };
    // Significant digits (leading zeros dropped) and the position of the
    // decimal point relative to the first of them: v = 0.d₁d₂… × 10^point.
    let mut digits = [0u8; MAX_DIGITS];
    let mut len = 0;
    let mut point = exponent;
    let mut in_fraction = false;
    for &c in mantissa {
        if c == b'.' {
            in_fraction = true;
            continue;
        }
        if !in_fraction {
            point += 1;
        }
        if len == 0 && c == b'0' {
            point -= 1;
            continue;
        }
        if len == MAX_DIGITS {
            let _ = write!(out, "{v}");
            return;
        }
        digits[len] = c;
        len += 1;
    }
    while len > 0 && digits[len - 1] == b'0' {
        len -= 1;
    }
    if len >= 16 && tie_possible(v) {
        let _ = write!(out, "{v}");
        return;
    }
    if negative {
        out.push(b'-');
    }
    if len == 0 {
        out.push(b'0');
        return;
    }
    let digits = &digits[..len];
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', point.unsigned_abs() as usize));
        out.extend_from_slice(digits);
    } else {
        let p = point as usize;
        if p < len {
            out.extend_from_slice(&digits[..p]);
            out.push(b'.');
            out.extend_from_slice(&digits[p..]);
        } else {
            out.extend_from_slice(digits);
            out.extend(std::iter::repeat_n(b'0', p - len));
        }
    }
}

/// Whether |v| could lie exactly halfway between two shortest decimal
/// strings: its exact decimal expansion has at most 18 significant digits
/// and ends in 5 (only then can a 16- or 17-digit string sit half a unit
/// away on either side). Conservative: `true` for every |v| ≥ 2⁶⁴.
fn tie_possible(v: f64) -> bool {
    let a = v.abs();
    if a >= 18_446_744_073_709_551_616.0 {
        return true;
    }
    let bits = a.to_bits();
    let biased = (bits >> 52) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    // a = n · 2^e exactly.
    let (mut n, mut e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if n == 0 {
        return false;
    }
    let tz = n.trailing_zeros();
    n >>= tz;
    e += tz as i32;
    const LIMIT: u128 = 1_000_000_000_000_000_000;
    if e >= 0 {
        // An integer below 2⁶⁴: its digits without trailing zeros.
        let mut x = a as u64;
        while x.is_multiple_of(10) {
            x /= 10;
        }
        u128::from(x) < LIMIT && x % 10 == 5
    } else {
        // n / 2^j = n · 5^j / 10^j with n odd: n · 5^j digits, ending in 5.
        let j = e.unsigned_abs();
        j <= 26 && u128::from(n) * 5u128.pow(j) < LIMIT
    }
}

/// The decimal exponent after Żmij's `e` (an optional sign, then digits).
fn parse_exponent(s: &[u8]) -> i32 {
    let (sign, digits) = match s.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, s),
    };
    sign * digits
        .iter()
        .fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'))
}

#[cfg(test)]
mod tests {
    use super::push_f64;

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn same_text_as_display() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            2.5e-3,
            1e-7,
            1.2345e-7,
            -0.000000025330120281631782,
            13.611075366623641,
            123.0,
            1e15,
            1e16,
            1e17,
            1.7976931348623157e308,
            f64::MIN_POSITIVE,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            9007199254740993.0,
            0.30000000000000004,
            1.6900607208313233e15,
            12_345_678.0 + 1.0 / 1024.0,
        ];
        for v in special {
            assert_eq!(text(v), format!("{v}"), "{v:e}");
        }
        // Dyadic numbers with short exact expansions, where two shortest
        // strings can tie.
        for j in 1..=30 {
            for top in [
                1e6, 1.5e9, 7e12, 1.4e14, 1.69e15, 8e15, 3e16, 1.2e18, 9e18, 4e19,
            ] {
                for k in 0..64u32 {
                    let v = f64::from(k) / 2f64.powi(j);
                    let (small, big) = ((top / 2f64.powi(j)).floor() + v, top.floor() + v);
                    for v in [small, -small, big, -big, small * 2f64.powi(j)] {
                        assert_eq!(text(v), format!("{v}"), "{v:e} ({:#x})", v.to_bits());
                    }
                }
            }
        }
        // Pseudo-random bit patterns (every exponent) and values of the
        // magnitudes a trajectory has.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let v = if i % 2 == 0 {
                f64::from_bits(s)
            } else {
                (s >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0
            };
            assert_eq!(text(v), format!("{v}"), "{v:e} ({:#x})", v.to_bits());
        }
    }
}
