//! Typed front-end over `exmex` for the expressions users type: gaits such
//! as `0.3*cos(t)+0.4` and slice values such as `0.5*a1+0.5*a3-0.01`.
//!
//! Adds `pi` (exmex knows `PI` and `π`), accepts scientific notation
//! (`3e-1`, `1.5E+2`), checks the variables against the ones allowed in the
//! context, and bounds what it accepts: at most [`MAX_EXPR_BYTES`] bytes and
//! [`MAX_NESTING`] levels of parentheses, so parsing and evaluation cost is
//! linear in the text and no input can exhaust the stack. Gaits are
//! evaluated on [`Jet`]s ([`TimeExpr`]), which give the value and its first
//! two time derivatives exactly in one pass.

mod jet;

pub use jet::Jet;

use exmex::prelude::*;
use exmex::{FlatEx, FloatOpsFactory, MatchLiteral};
use thiserror::Error;

use jet::{JetOps, Tape, TracedOps};

/// The longest expression accepted, in bytes (a 100-term Fourier series is
/// about 1.5 kB).
pub const MAX_EXPR_BYTES: usize = 8192;

/// The deepest nesting of parentheses accepted.
pub const MAX_NESTING: usize = 64;

/// An expression that did not parse or names an unknown variable.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExprError {
    /// exmex rejected the text.
    #[error("cannot parse expression '{text}': {msg}")]
    Parse {
        /// The text as typed (shortened).
        text: String,
        /// exmex's message.
        msg: String,
    },
    /// A variable the context does not define.
    #[error("expression '{text}' uses unknown variable '{var}' (allowed: {allowed})")]
    UnknownVariable {
        /// The text as typed (shortened).
        text: String,
        /// The variable.
        var: String,
        /// The allowed names, comma separated.
        allowed: String,
    },
    /// Longer than [`MAX_EXPR_BYTES`].
    #[error("expression of {len} bytes is too long (at most {max})", max = MAX_EXPR_BYTES)]
    TooLong {
        /// Its length in bytes.
        len: usize,
    },
    /// Parentheses nested deeper than [`MAX_NESTING`], or unbalanced.
    #[error("cannot parse expression '{text}': {what}")]
    Nesting {
        /// The text as typed (shortened).
        text: String,
        /// What is wrong.
        what: String,
    },
}

/// Number literals as exmex reads them (`12`, `0.5`, `.5`, `5.`), plus an
/// optional exponent (`1e-3`, `2.5E+4`).
#[derive(Clone, Debug, Default)]
pub struct SciNumber;

impl MatchLiteral for SciNumber {
    fn is_literal(text: &str) -> Option<&str> {
        let b = text.as_bytes();
        let (mut digits, mut dots, mut i) = (0, 0, 0);
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            if b[i] == b'.' {
                dots += 1;
            } else {
                digits += 1;
            }
            i += 1;
        }
        if digits == 0 || dots > 1 {
            return None;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                j += 1;
            }
            let exp_digits = b[j..].iter().take_while(|c| c.is_ascii_digit()).count();
            if exp_digits > 0 {
                i = j + exp_digits;
            }
        }
        Some(&text[..i])
    }
}

type FloatEx = FlatEx<f64, FloatOpsFactory<f64>, SciNumber>;
type JetEx = FlatEx<Jet, JetOps, SciNumber>;

/// The text shortened for an error message.
fn shown(text: &str) -> String {
    const KEEP: usize = 60;
    match text.char_indices().nth(KEEP) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// Checks the bounds that keep parsing linear, before exmex sees the text.
fn check_bounds(text: &str) -> Result<(), ExprError> {
    if text.len() > MAX_EXPR_BYTES {
        return Err(ExprError::TooLong { len: text.len() });
    }
    let nesting = |what: String| ExprError::Nesting {
        text: shown(text),
        what,
    };
    let mut depth = 0usize;
    for c in text.chars() {
        match c {
            '(' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(nesting(format!(
                        "parentheses nested deeper than {MAX_NESTING}"
                    )));
                }
            }
            ')' => {
                depth = depth
                    .checked_sub(1)
                    .ok_or_else(|| nesting("a ')' closes nothing".to_string()))?;
            }
            _ => {}
        }
    }
    if depth > 0 {
        return Err(nesting(format!("{depth} '(' not closed")));
    }
    Ok(())
}

/// Replaces the whole word `pi` by exmex's `PI`.
fn with_pi(text: &str) -> String {
    let b = text.as_bytes();
    let is_ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"pi")
            && (i == 0 || !is_ident(b[i - 1]))
            && (i + 2 >= b.len() || !is_ident(b[i + 2]))
        {
            out.push_str("PI");
            i += 2;
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

/// Checks the variables of a parsed expression against `allowed`.
fn check_variables(text: &str, names: &[String], allowed: &[&str]) -> Result<(), ExprError> {
    match names.iter().find(|v| !allowed.contains(&v.as_str())) {
        Some(var) => Err(ExprError::UnknownVariable {
            text: shown(text),
            var: var.clone(),
            allowed: allowed.join(", "),
        }),
        None => Ok(()),
    }
}

/// exmex's message about `text`, in the user's spelling: exmex saw `pi`
/// as `PI` ([`with_pi`]), so where the user typed no `PI` every `PI` in
/// the message was their `pi`.
///
/// Some of exmex's messages end in the debug form of the numbers involved
/// (`left: Jet { v: 3.14… }`), which is not what the user typed: that
/// part is cut.
fn parse_error(text: &str, e: &exmex::ExError) -> ExprError {
    let msg = e.msg();
    let msg = msg.split(", left: ").next().unwrap_or(msg);
    let msg = if text.contains("PI") {
        msg.to_string()
    } else {
        msg.replace("PI", "pi")
    };
    ExprError::Parse {
        text: shown(text),
        msg,
    }
}

/// Checks the bounds, replaces `pi`, parses on numbers `T` with the
/// operators `OF`, and checks the variables against `allowed`.
fn parse_flat<T, OF>(text: &str, allowed: &[&str]) -> Result<FlatEx<T, OF, SciNumber>, ExprError>
where
    T: exmex::DataType,
    <T as std::str::FromStr>::Err: std::fmt::Debug,
    OF: exmex::MakeOperators<T>,
{
    check_bounds(text)?;
    let ex =
        FlatEx::<T, OF, SciNumber>::parse(&with_pi(text)).map_err(|e| parse_error(text, &e))?;
    check_variables(text, ex.var_names(), allowed)?;
    Ok(ex)
}

/// A parsed expression over named variables, evaluated in `f64`.
#[derive(Clone, Debug)]
pub struct Expr {
    ex: FloatEx,
}

impl Expr {
    /// Parses `text`, allowing only the variables in `allowed`.
    ///
    /// # Errors
    /// [`ExprError`] when it is too long, nests too deep, does not parse or
    /// names another variable.
    pub fn parse(text: &str, allowed: &[&str]) -> Result<Self, ExprError> {
        let ex = parse_flat(text, allowed)?;
        Ok(Self { ex })
    }

    /// Evaluates with each variable's value from `value_of`. Non-finite
    /// results (a division by zero, a log of a negative) come back as they
    /// are: callers check `is_finite`.
    #[must_use]
    pub fn eval(&self, value_of: impl Fn(&str) -> f64) -> f64 {
        let vals: Vec<f64> = self.ex.var_names().iter().map(|v| value_of(v)).collect();
        self.ex.eval(&vals).unwrap_or(f64::NAN)
    }
}

/// Records exmex's evaluation of `text` (already parsed on jets) as a
/// [`Tape`]: the same parse on numbers that trace the operations, evaluated
/// once. None if that fails (it cannot, as the parse is the same).
fn record(text: &str, constant: bool) -> Option<Tape> {
    let ex = FlatEx::<jet::Traced, TracedOps, SciNumber>::parse(&with_pi(text)).ok()?;
    let (tape, var) = Tape::variable();
    let out = if constant {
        ex.eval(&[]).ok()?
    } else {
        ex.eval(&[var]).ok()?
    };
    Some(Tape::from_traced(out, &tape))
}

/// A parsed expression of one variable whose value, first and second
/// derivative are evaluated together and exactly (forward mode, see
/// [`Jet`]); the gaits' `aK = f(t)`.
#[derive(Clone, Debug)]
pub struct TimeExpr {
    text: String,
    ex: JetEx,
    /// exmex's evaluation of `ex`, recorded once (None if recording failed:
    /// then `ex` is evaluated).
    tape: Option<Tape>,
}

impl TimeExpr {
    /// Parses `text`, an expression of the variable `var` (or a constant).
    ///
    /// # Errors
    /// As [`Expr::parse`].
    pub fn parse(text: &str, var: &str) -> Result<Self, ExprError> {
        let ex: JetEx = parse_flat(text, &[var])?;
        let tape = record(text, ex.var_names().is_empty());
        Ok(Self {
            text: text.to_string(),
            ex,
            tape,
        })
    }

    /// The text as typed.
    #[must_use]
    pub(crate) fn text(&self) -> &str {
        &self.text
    }

    /// The named functions it applies (`sin`, `abs`, `atan2`, …; not the
    /// operators `+ - * / ^`), sorted, each once. A function applied to
    /// constants only may have been folded into a number by the parse and
    /// is then not listed.
    #[must_use]
    pub(crate) fn functions(&self) -> Vec<String> {
        self.ex
            .operator_reprs()
            .into_iter()
            .filter(|r| r.chars().all(|c| c.is_alphanumeric() || c == '_'))
            .collect()
    }

    /// (f, f′, f″) at `x`; non-finite parts come back as they are.
    #[must_use]
    pub fn eval(&self, x: f64) -> Jet {
        match &self.tape {
            Some(tape) => tape.eval(x),
            None => self.eval_exmex(x),
        }
    }

    /// [`Self::eval`] at each of `xs`, appended to `out` (the same values;
    /// faster than one call per point).
    pub(crate) fn eval_many(&self, xs: &[f64], out: &mut Vec<Jet>) {
        match &self.tape {
            Some(tape) => tape.eval_many(xs, out),
            None => out.extend(xs.iter().map(|&x| self.eval_exmex(x))),
        }
    }

    /// (f, f′, f″) at `x` by exmex's own evaluation.
    fn eval_exmex(&self, x: f64) -> Jet {
        let nan = Jet {
            v: f64::NAN,
            d1: f64::NAN,
            d2: f64::NAN,
        };
        if self.ex.var_names().is_empty() {
            self.ex.eval(&[]).unwrap_or(nan)
        } else {
            self.ex.eval(&[Jet::variable(x)]).unwrap_or(nan)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fourier(terms: usize) -> String {
        let mut s = String::from("0.4");
        for k in 1..=terms {
            s.push_str(&format!("+0.01*cos({k}*t)"));
        }
        s
    }

    #[test]
    fn pi_and_derivatives() {
        let e = TimeExpr::parse("0.3*cos(t+4*pi/3)-0.4", "t").unwrap();
        let t = 0.7;
        let p = t + 4.0 * std::f64::consts::PI / 3.0;
        let j = e.eval(t);
        assert!((j.v - (0.3 * p.cos() - 0.4)).abs() < 1e-14);
        assert!((j.d1 + 0.3 * p.sin()).abs() < 1e-14);
        assert!((j.d2 + 0.3 * p.cos()).abs() < 1e-14);
    }

    #[test]
    fn jets_match_central_differences() {
        let cases = [
            "t^3-2*t^2+t",
            "exp(-t)*sin(3*t)",
            "sqrt(1+t^2)/(2+cos(t))",
            "atan(t)+tan(0.3*t)-ln(2+t)",
            "atan2(sin(t), 2+cos(t))",
            "(t-3)^2 + 2^t + t^t",
            "asin(0.4*t)+acos(0.3*t)+sinh(t)/cosh(t)-tanh(t)",
            "cbrt(2+t)+log10(3+t)+log2(1+t)+asinh(t)+acosh(2+t)+atanh(0.2*t)",
        ];
        for text in cases {
            let e = TimeExpr::parse(text, "t").unwrap();
            for &t in &[0.4, 1.1, 1.7] {
                let h = 1e-4;
                let (a, b, c) = (e.eval(t - h), e.eval(t), e.eval(t + h));
                let d1 = (c.v - a.v) / (2.0 * h);
                let d2 = (c.v - 2.0 * b.v + a.v) / (h * h);
                assert!(
                    (d1 - b.d1).abs() < 1e-6 * (1.0 + d1.abs()),
                    "{text} d1 at {t}"
                );
                assert!(
                    (d2 - b.d2).abs() < 1e-4 * (1.0 + d2.abs()),
                    "{text} d2 at {t}"
                );
            }
        }
    }

    /// Bitwise equality of two jets, NaN equal to NaN.
    fn same(a: Jet, b: Jet) -> bool {
        let eq = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        eq(a.v, b.v) && eq(a.d1, b.d1) && eq(a.d2, b.d2)
    }

    #[test]
    fn tape_is_bitwise_exmex() {
        let mut cases: Vec<String> = [
            "0.3*cos(t)+0.4",
            "0.3*cos(t+pi/6)-0.4",
            "0.3*cos(t+4*pi/3)-0.4",
            "t^3-2*t^2+t",
            "-t^2+-2*-t/3*t-t-t+t",
            "2^3^2*t/4/5*6",
            "exp(-t)*sin(3*t)",
            "sqrt(1+t^2)/(2+cos(t))",
            "atan(t)+tan(0.3*t)-ln(2+t)",
            "atan2(sin(t), 2+cos(t))",
            "min(t, 1)+max(2*t, -1)+abs(t-1)+signum(t-1)",
            "(t-3)^2 + 2^t + t^t",
            "floor(t)+round(t)+ceil(t)+trunc(t)+fract(t)",
            "asin(0.4*t)+acos(0.3*t)+sinh(t)/cosh(t)-tanh(t)",
            "cbrt(2+t)+log10(3+t)+log2(1+t)+asinh(t)+acosh(2+t)+atanh(0.2*t)+log(t)",
            "2*pi*e/TAU",
            "1/0*t",
            "ln(-t)",
        ]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
        cases.push(fourier(100));
        // Random sums and products of terms, seeded.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = |k: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % k
        };
        let terms = [
            "t", "0.5", "sin(t)", "cos(2*t)", "(t-1)", "exp(-t)", "t^2", "pi",
        ];
        let ops = ["+", "-", "*", "/", "^"];
        for _ in 0..200 {
            let mut s = terms[next(8) as usize].to_string();
            for _ in 0..next(8) {
                s.push_str(ops[next(5) as usize]);
                if next(4) == 0 {
                    s.push('-');
                }
                s.push_str(terms[next(8) as usize]);
            }
            cases.push(s);
        }
        for text in &cases {
            let e = TimeExpr::parse(text, "t").unwrap();
            assert!(e.tape.is_some(), "{text}");
            for &t in &[-1.3, 0.0, 0.4, 1.1, 1.7, 25.0] {
                assert!(same(e.eval(t), e.eval_exmex(t)), "{text} at {t}");
            }
            // Many points at once: the same values (more points than a
            // block, and a block left part-full).
            let ts: Vec<f64> = (0..150).map(|k| -2.0 + 0.037 * f64::from(k)).collect();
            let mut many = Vec::new();
            e.eval_many(&ts, &mut many);
            assert_eq!(many.len(), ts.len());
            for (&t, &j) in ts.iter().zip(&many) {
                assert!(same(j, e.eval(t)), "{text} at {t}, many at once");
            }
        }
    }

    #[test]
    fn constants_have_zero_derivatives() {
        let e = TimeExpr::parse("2*pi", "t").unwrap();
        let j = e.eval(5.0);
        assert_eq!((j.d1, j.d2), (0.0, 0.0));
        assert!((j.v - 2.0 * std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn long_series_is_linear_and_exact() {
        let text = fourier(100);
        let e = TimeExpr::parse(&text, "t").unwrap();
        let t = 0.3;
        let j = e.eval(t);
        let want: f64 = (1..=100)
            .map(|k| -0.01 * f64::from(k) * (f64::from(k) * t).sin())
            .sum();
        assert!((j.d1 - want).abs() < 1e-12);
    }

    #[test]
    fn scientific_notation() {
        let e = Expr::parse("3e-1*cos(0)+1.5E+1-2e0", &[]).unwrap();
        assert!((e.eval(|_| 0.0) - 13.3).abs() < 1e-12);
        let j = TimeExpr::parse("1e-3*t", "t").unwrap().eval(2.0);
        assert!((j.v - 2e-3).abs() < 1e-15 && (j.d1 - 1e-3).abs() < 1e-18);
        // `e` alone is still Euler's number.
        assert!((Expr::parse("e", &[]).unwrap().eval(|_| 0.0) - std::f64::consts::E).abs() < 1e-15);
    }

    #[test]
    fn bounds() {
        let deep = format!(
            "{}t{}",
            "sin(".repeat(MAX_NESTING + 1),
            ")".repeat(MAX_NESTING + 1)
        );
        assert!(matches!(
            TimeExpr::parse(&deep, "t"),
            Err(ExprError::Nesting { .. })
        ));
        let ok = format!("{}t{}", "sin(".repeat(MAX_NESTING), ")".repeat(MAX_NESTING));
        assert!(TimeExpr::parse(&ok, "t").is_ok());
        let long = "t+".repeat(MAX_EXPR_BYTES);
        assert!(matches!(
            Expr::parse(&long, &["t"]),
            Err(ExprError::TooLong { .. })
        ));
        assert!(matches!(
            Expr::parse("(t", &["t"]),
            Err(ExprError::Nesting { .. })
        ));
        assert!(matches!(
            Expr::parse("t)", &["t"]),
            Err(ExprError::Nesting { .. })
        ));
    }

    #[test]
    fn messages_in_the_users_spelling() {
        let e = Expr::parse("2@pi", &["t"]).unwrap_err().to_string();
        assert!(e.contains("@pi") && !e.contains("PI"), "{e}");
        let e = TimeExpr::parse("pi(t)", "t").unwrap_err().to_string();
        assert!(!e.contains("Jet"), "{e}");
        let f = TimeExpr::parse("abs(sin(t))+atan2(t, 1)*2", "t")
            .unwrap()
            .functions();
        assert_eq!(f, ["abs", "atan2", "sin"]);
    }

    #[test]
    fn unknown_variable_and_bad_text() {
        assert!(matches!(
            Expr::parse("a1+q", &["a1"]),
            Err(ExprError::UnknownVariable { .. })
        ));
        assert!(matches!(
            Expr::parse("0.3*+", &["t"]),
            Err(ExprError::Parse { .. })
        ));
        // `pi` inside a word is left alone.
        assert!(matches!(
            Expr::parse("spin", &["t"]),
            Err(ExprError::UnknownVariable { .. })
        ));
    }
}
