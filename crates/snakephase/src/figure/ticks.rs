//! Tick positions and labels: "nice" numbers (1, 2, 2.5, 5 × 10^k) and
//! multiples of π/2 or π/4 for angle axes.

/// A tick: position (data units) and its label (markup).
pub type Tick = (f64, String);

/// The most ticks one axis gets: `nice` and `pi_multiples` never
/// return more, whatever the range.
pub const MAX_TICKS: usize = 64;

/// About `target` nice ticks inside [lo, hi] (ends included when they fall
/// on a tick), labelled with just enough decimals, minus sign U+2212. At
/// most [`MAX_TICKS`]; none when the range is empty, not finite, or too
/// narrow for `f64` to tell its ticks apart (such as `0..5e-324`).
#[must_use]
pub(crate) fn nice(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let target = target.clamp(2, MAX_TICKS / 2);
    let span = hi - lo;
    let step = if span.is_finite() {
        nice_step(span, target)
    } else {
        // hi/2 − lo/2 cannot overflow where hi − lo does (−1e308..1e308).
        2.0 * nice_step(hi / 2.0 - lo / 2.0, target)
    };
    let scale = lo.abs().max(hi.abs());
    if !(step.is_normal() && step > scale * 1e-12) {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    if !(first.is_finite() && last.is_finite()) || last - first >= MAX_TICKS as f64 {
        return Vec::new();
    }
    let decimals = decimals_of(step);
    let scientific = !(1e-6..1e6).contains(&step);
    // `first` and `last` are whole and at most `MAX_TICKS` apart.
    let n = (last - first) as i64;
    (0..=n)
        .map(|i| {
            let v = (first + i as f64) * step;
            let label = if scientific {
                format_scientific(v)
            } else {
                format_number(v, decimals)
            };
            (v, label)
        })
        .collect()
}

/// Like [`nice`], but never a step under 1: ticks at whole numbers, for
/// count axes.
#[must_use]
pub(crate) fn integers(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    let t = nice(lo, hi, target);
    let whole = t.windows(2).all(|w| {
        let step = w[1].0 - w[0].0;
        step >= 1.0 - 1e-9 && (step - step.round()).abs() < 1e-9
    });
    if whole && t.first().is_none_or(|f| (f.0 - f.0.round()).abs() < 1e-9) {
        return t;
    }
    let (first, last) = ((lo - 1e-9).ceil(), (hi + 1e-9).floor());
    if !(first.is_finite() && last.is_finite()) || last < first || last - first >= MAX_TICKS as f64
    {
        return Vec::new();
    }
    // Whole and at most `MAX_TICKS` apart.
    (first as i64..=last as i64)
        .map(|k| (k as f64, format_number(k as f64, 0)))
        .collect()
}

/// Ticks of a log-scale axis whose data are log₁₀ values, over [lo, hi]
/// (log₁₀ units): each decade k labelled 10^k; where fewer than three
/// decades show, also 2 and 5 × 10^k, labelled as plain numbers between
/// 0.01 and 1000.
#[must_use]
pub(crate) fn log10_decades(lo: f64, hi: f64) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) || hi - lo > MAX_TICKS as f64 {
        return Vec::new();
    }
    let (k0, k1) = ((lo - 1.0).floor() as i64, (hi + 1.0).ceil() as i64);
    let inside = |v: f64| v >= lo - 1e-9 && v <= hi + 1e-9;
    let decades: Vec<i64> = (k0..=k1).filter(|&k| inside(k as f64)).collect();
    let sup = |k: i64| {
        if k < 0 {
            format!("10^{{−{}}}", -k)
        } else {
            format!("10^{{{k}}}")
        }
    };
    if decades.len() >= 3 {
        return decades.into_iter().map(|k| (k as f64, sup(k))).collect();
    }
    let mut t = Vec::new();
    for k in k0..=k1 {
        for m in [1.0f64, 2.0, 5.0] {
            let v = k as f64 + m.log10();
            if !inside(v) {
                continue;
            }
            let label = if (-2..=2).contains(&k) {
                format_number(m * 10f64.powi(k as i32), (-k).max(0) as usize)
            } else if m == 1.0 {
                sup(k)
            } else {
                format!("{m}×{}", sup(k))
            };
            t.push((v, label));
        }
    }
    t
}

/// `v` as `m×10^e` markup-free text (`2.5e6`, `−1e-7`, `0`), for ticks whose
/// step is too large or too small for fixed decimals.
#[must_use]
pub(crate) fn format_scientific(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{:e}", v.abs());
    if v < 0.0 {
        format!("−{s}")
    } else {
        s
    }
}

/// The nice step giving about `target` intervals over `span`; not finite
/// or zero only when `span` is.
#[must_use]
pub(crate) fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f < 1.5 {
        1.0
    } else if f < 2.25 {
        2.0
    } else if f < 3.5 {
        2.5
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn decimals_of(step: f64) -> usize {
    (0..8)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.abs().max(1.0)
        })
        .unwrap_or(8)
}

/// `v` with `decimals` decimals, "−" for negatives and no "−0".
#[must_use]
pub(crate) fn format_number(v: f64, decimals: usize) -> String {
    let s = format!("{:.*}", decimals, v.abs());
    let zero = s.chars().all(|c| c == '0' || c == '.');
    if v < 0.0 && !zero {
        format!("−{s}")
    } else {
        s
    }
}

/// Multiples of π/2 inside [lo, hi] (π/4 when fewer than three would show,
/// π when more than nine would), labelled 0, π/2, π, 3π/2, −π/4 ….
#[must_use]
pub(crate) fn pi_multiples(lo: f64, hi: f64) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let pi = std::f64::consts::PI;
    // Multiples of π/d in [lo, hi], as whole floats (never overflowing).
    let span = |d: f64| {
        let first = (lo * d / pi - 1e-9).ceil();
        let last = (hi * d / pi + 1e-9).floor();
        (first, last)
    };
    let count = |d: f64| {
        let (first, last) = span(d);
        last - first + 1.0
    };
    let denom: i64 = if count(2.0) < 3.0 {
        4
    } else if count(2.0) > 9.0 {
        1
    } else {
        2
    };
    let (first, last) = span(denom as f64);
    if !(first.is_finite() && last.is_finite()) || last - first >= MAX_TICKS as f64 {
        return Vec::new();
    }
    // Whole, finite and at most `MAX_TICKS` apart: the casts are exact.
    let (first, last) = (first as i64, last as i64);
    (first..=last)
        .map(|k| (k as f64 * pi / denom as f64, pi_label(k, denom)))
        .collect()
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 {
        a.abs()
    } else {
        gcd(b, a % b)
    }
}

/// The label of k·π/d in lowest terms: "0", "π", "−π/2", "3π/4".
#[must_use]
pub(crate) fn pi_label(k: i64, d: i64) -> String {
    if k == 0 {
        return "0".into();
    }
    let g = gcd(k, d);
    let (n, d) = (k / g, d / g);
    let sign = if n < 0 { "−" } else { "" };
    let n = n.abs();
    let num = if n == 1 {
        "π".to_string()
    } else {
        format!("{n}π")
    };
    if d == 1 {
        format!("{sign}{num}")
    } else {
        format!("{sign}{num}/{d}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks_are_round() {
        let t = nice(-2.5, 2.5, 6);
        let v: Vec<f64> = t.iter().map(|x| x.0).collect();
        assert_eq!(v, vec![-2.0, -1.0, 0.0, 1.0, 2.0]);
        let t = nice(0.0, 0.157, 5);
        assert_eq!(t[1].1, "0.025");
        assert_eq!(t[2].1, "0.050");
        assert_eq!(nice(-0.1, 0.1, 4)[0].1, "−0.10");
        assert_eq!(format_number(-0.0001, 2), "0.00");
    }

    #[test]
    fn integer_ticks_are_whole() {
        let v: Vec<String> = integers(0.8, 4.2, 8).into_iter().map(|t| t.1).collect();
        assert_eq!(v, vec!["1", "2", "3", "4"]);
        let v: Vec<f64> = integers(0.0, 100.0, 5).into_iter().map(|t| t.0).collect();
        assert_eq!(v, vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        assert!(integers(0.2, 0.8, 5).is_empty());
    }

    #[test]
    fn log_ticks_are_decades_or_one_two_five() {
        let l: Vec<String> = log10_decades(-3.2, 0.1).into_iter().map(|t| t.1).collect();
        assert_eq!(l, vec!["10^{−3}", "10^{−2}", "10^{−1}", "10^{0}"]);
        let l: Vec<String> = log10_decades(0.25, 1.6).into_iter().map(|t| t.1).collect();
        assert_eq!(l, vec!["2", "5", "10", "20"]);
    }

    #[test]
    fn pi_ticks() {
        let t = pi_multiples(-2.5, 2.5);
        let l: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(l, vec!["−π/2", "0", "π/2"]);
        let t = pi_multiples(-3.2, 3.2);
        let l: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(l, vec!["−π", "−π/2", "0", "π/2", "π"]);
        assert_eq!(pi_label(3, 4), "3π/4");
        assert_eq!(pi_multiples(0.0, 1.0).len(), 2);
    }

    #[test]
    fn any_finite_range_gives_a_bounded_tick_list() {
        let ranges = [
            (-1e6, 1e6),
            (-1e15, 1e15),
            (-1e308, 1e308),
            (-f64::MAX, f64::MAX),
            (0.0, 5e-324),
            (1.0, 1.0 + f64::EPSILON),
            (1e300, 1.0000001e300),
            (-1e-300, 1e-300),
        ];
        for (lo, hi) in ranges {
            for t in [nice(lo, hi, 6), pi_multiples(lo, hi)] {
                assert!(t.len() <= MAX_TICKS, "{lo}..{hi}: {}", t.len());
                for (v, label) in &t {
                    assert!(v.is_finite() && !label.is_empty(), "{lo}..{hi}");
                }
            }
        }
        let big = nice(-1e15, 1e15, 6);
        assert!(big.len() >= 3 && big.iter().any(|t| t.1.contains('e')));
        assert!(pi_multiples(-1e6, 1e6).is_empty());
    }
}
