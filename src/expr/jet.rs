//! Second-order forward-mode numbers ("jets") over one variable, and the
//! exmex operator set that evaluates a parsed expression on them.
//!
//! A gait `a1 = f(t)` needs f, f′ and f″ at every right-hand-side call.
//! exmex can differentiate symbolically, but its symbolic derivative is a
//! recursive tree rewrite whose size and stack depth grow with the
//! expression (a 100-term Fourier series overflows the stack; nested powers
//! grow exponentially). Evaluating the same flat expression once on jets
//! gives all three exactly, in time linear in its length and with no
//! recursion, so this small number type is written here rather than taken
//! from a crate: exmex only needs `Clone + FromStr + Debug + Default`.

use std::str::FromStr;

use exmex::{BinOp, MakeOperators, Operator};

/// A value with its first and second derivative in one variable:
/// (f, f′, f″).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Jet {
    /// The value f.
    pub v: f64,
    /// The first derivative f′.
    pub d1: f64,
    /// The second derivative f″.
    pub d2: f64,
}

impl Jet {
    /// A constant (zero derivatives).
    #[must_use]
    pub const fn constant(v: f64) -> Self {
        Self {
            v,
            d1: 0.0,
            d2: 0.0,
        }
    }

    /// The variable itself at `v` (f′ = 1, f″ = 0).
    #[must_use]
    pub const fn variable(v: f64) -> Self {
        Self {
            v,
            d1: 1.0,
            d2: 0.0,
        }
    }

    /// The chain rule for a scalar function with value `f`, first
    /// derivative `df` and second derivative `ddf` at `self.v`.
    fn chain(self, f: f64, df: f64, ddf: f64) -> Self {
        Self {
            v: f,
            d1: df * self.d1,
            d2: ddf * self.d1 * self.d1 + df * self.d2,
        }
    }

    fn is_constant(self) -> bool {
        self.d1 == 0.0 && self.d2 == 0.0
    }

    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            d1: self.d1 + o.d1,
            d2: self.d2 + o.d2,
        }
    }

    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            d1: self.d1 - o.d1,
            d2: self.d2 - o.d2,
        }
    }

    fn neg(self) -> Self {
        Self {
            v: -self.v,
            d1: -self.d1,
            d2: -self.d2,
        }
    }

    fn mul(self, o: Self) -> Self {
        Self {
            v: self.v * o.v,
            d1: self.d1 * o.v + self.v * o.d1,
            d2: self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2,
        }
    }

    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let q1 = (self.d1 - q * o.d1) / o.v;
        let q2 = (self.d2 - 2.0 * q1 * o.d1 - q * o.d2) / o.v;
        Self {
            v: q,
            d1: q1,
            d2: q2,
        }
    }

    /// `self ^ o`: the power rule for a constant exponent (so negative
    /// bases with integer exponents work), exp(o·ln self) otherwise.
    fn pow(self, o: Self) -> Self {
        if o.is_constant() {
            let n = o.v;
            let f = self.v.powf(n);
            let df = n * self.v.powf(n - 1.0);
            let ddf = n * (n - 1.0) * self.v.powf(n - 2.0);
            // x^0 and x^1 have exact derivatives even at x = 0.
            let (df, ddf) = match n {
                0.0 => (0.0, 0.0),
                1.0 => (1.0, 0.0),
                _ => (df, ddf),
            };
            self.chain(f, df, ddf)
        } else {
            let l = self.ln();
            l.mul(o).exp()
        }
    }

    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }

    fn ln(self) -> Self {
        let x = self.v;
        self.chain(x.ln(), 1.0 / x, -1.0 / (x * x))
    }

    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }

    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }

    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }

    fn tan(self) -> Self {
        let t = self.v.tan();
        let sec2 = 1.0 + t * t;
        self.chain(t, sec2, 2.0 * t * sec2)
    }

    fn asin(self) -> Self {
        let x = self.v;
        let r = 1.0 / (1.0 - x * x).sqrt();
        self.chain(x.asin(), r, x * r * r * r)
    }

    fn acos(self) -> Self {
        let x = self.v;
        let r = 1.0 / (1.0 - x * x).sqrt();
        self.chain(x.acos(), -r, -x * r * r * r)
    }

    fn atan(self) -> Self {
        let x = self.v;
        let r = 1.0 / (1.0 + x * x);
        self.chain(x.atan(), r, -2.0 * x * r * r)
    }

    fn sinh(self) -> Self {
        let (s, c) = (self.v.sinh(), self.v.cosh());
        self.chain(s, c, s)
    }

    fn cosh(self) -> Self {
        let (s, c) = (self.v.sinh(), self.v.cosh());
        self.chain(c, s, c)
    }

    fn tanh(self) -> Self {
        let t = self.v.tanh();
        let d = 1.0 - t * t;
        self.chain(t, d, -2.0 * t * d)
    }

    fn abs(self) -> Self {
        let s = if self.v < 0.0 { -1.0 } else { 1.0 };
        self.chain(self.v.abs(), s, 0.0)
    }

    /// A function that is piecewise constant (floor, signum, …): zero
    /// derivatives away from its jumps.
    fn step(self, f: fn(f64) -> f64) -> Self {
        Self::constant(f(self.v))
    }

    fn scale(self, k: f64) -> Self {
        Self {
            v: self.v * k,
            d1: self.d1 * k,
            d2: self.d2 * k,
        }
    }

    fn cbrt(self) -> Self {
        let c = self.v.cbrt();
        let df = 1.0 / (3.0 * c * c);
        self.chain(c, df, -2.0 * df / (3.0 * self.v))
    }

    fn asinh(self) -> Self {
        let x = self.v;
        let r = 1.0 / (x * x + 1.0).sqrt();
        self.chain(x.asinh(), r, -x * r * r * r)
    }

    fn acosh(self) -> Self {
        let x = self.v;
        let r = 1.0 / (x * x - 1.0).sqrt();
        self.chain(x.acosh(), r, -x * r * r * r)
    }

    fn atanh(self) -> Self {
        let x = self.v;
        let r = 1.0 / (1.0 - x * x);
        self.chain(x.atanh(), r, 2.0 * x * r * r)
    }

    /// atan2(y = self, x = o) = atan(y/x) with the quadrant of (x, y).
    /// θ′ = (x y′ − y x′)/(x² + y²), θ″ by the quotient rule.
    fn atan2(self, o: Self) -> Self {
        let (y, x) = (self, o);
        let n = x.v * y.d1 - y.v * x.d1;
        let d = x.v * x.v + y.v * y.v;
        let n1 = x.v * y.d2 - y.v * x.d2;
        let d1 = 2.0 * (x.v * x.d1 + y.v * y.d1);
        Self {
            v: y.v.atan2(x.v),
            d1: n / d,
            d2: (n1 * d - n * d1) / (d * d),
        }
    }

    fn min(self, o: Self) -> Self {
        if o.v < self.v {
            o
        } else {
            self
        }
    }

    fn max(self, o: Self) -> Self {
        if o.v > self.v {
            o
        } else {
            self
        }
    }
}

impl FromStr for Jet {
    type Err = std::num::ParseFloatError;

    /// A literal is a constant.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.parse::<f64>().map(Self::constant)
    }
}

/// The operators of exmex's float set, on jets (same names, priorities
/// and commutativity, so an expression parses the same either way).
#[derive(Clone, Debug)]
pub struct JetOps;

fn bin(repr: &str, prio: i64, commutative: bool, apply: fn(Jet, Jet) -> Jet) -> Operator<'_, Jet> {
    Operator::make_bin(
        repr,
        BinOp {
            apply,
            prio,
            is_commutative: commutative,
        },
    )
}

impl MakeOperators<Jet> for JetOps {
    fn make<'a>() -> Vec<Operator<'a, Jet>> {
        use std::f64::consts::{E, PI, TAU};
        let sign = |repr, prio, apply: fn(Jet, Jet) -> Jet, unary: fn(Jet) -> Jet| {
            Operator::make_bin_unary(
                repr,
                BinOp {
                    apply,
                    prio,
                    is_commutative: repr == "+",
                },
                unary,
            )
        };
        vec![
            bin("^", 4, false, Jet::pow),
            bin("*", 2, true, Jet::mul),
            bin("/", 3, false, Jet::div),
            sign("+", 0, Jet::add, |a| a),
            sign("-", 1, Jet::sub, Jet::neg),
            bin("atan2", 0, false, Jet::atan2),
            bin("min", 0, false, Jet::min),
            bin("max", 0, false, Jet::max),
            Operator::make_unary("abs", Jet::abs),
            Operator::make_unary("signum", |a| a.step(f64::signum)),
            Operator::make_unary("sin", Jet::sin),
            Operator::make_unary("cos", Jet::cos),
            Operator::make_unary("tan", Jet::tan),
            Operator::make_unary("asin", Jet::asin),
            Operator::make_unary("acos", Jet::acos),
            Operator::make_unary("atan", Jet::atan),
            Operator::make_unary("sinh", Jet::sinh),
            Operator::make_unary("cosh", Jet::cosh),
            Operator::make_unary("tanh", Jet::tanh),
            Operator::make_unary("asinh", Jet::asinh),
            Operator::make_unary("acosh", Jet::acosh),
            Operator::make_unary("atanh", Jet::atanh),
            Operator::make_unary("floor", |a| a.step(f64::floor)),
            Operator::make_unary("round", |a| a.step(f64::round)),
            Operator::make_unary("ceil", |a| a.step(f64::ceil)),
            Operator::make_unary("trunc", |a| a.step(f64::trunc)),
            Operator::make_unary("exp", Jet::exp),
            Operator::make_unary("fract", |a| Jet {
                v: a.v.fract(),
                ..a
            }),
            Operator::make_unary("sqrt", Jet::sqrt),
            Operator::make_unary("cbrt", Jet::cbrt),
            Operator::make_unary("ln", Jet::ln),
            Operator::make_unary("log2", |a| a.ln().scale(std::f64::consts::LOG2_E)),
            Operator::make_unary("log10", |a| a.ln().scale(std::f64::consts::LOG10_E)),
            Operator::make_unary("log", Jet::ln),
            Operator::make_constant("PI", Jet::constant(PI)),
            Operator::make_constant("π", Jet::constant(PI)),
            Operator::make_constant("E", Jet::constant(E)),
            Operator::make_constant("e", Jet::constant(E)),
            Operator::make_constant("TAU", Jet::constant(TAU)),
            Operator::make_constant("τ", Jet::constant(TAU)),
        ]
    }
}
