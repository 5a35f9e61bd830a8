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

use std::cell::RefCell;
use std::rc::Rc;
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
    pub(crate) const fn variable(v: f64) -> Self {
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

/// The one- and two-argument operations of the operator table, by name:
/// a [`Tape`] stores these, so that evaluating it is a `match` the
/// compiler can inline rather than a call through a pointer.
macro_rules! operations {
    (
        one: $($v1:ident => $f1:ident),* ;
        two: $($v2:ident => $f2:ident),* $(;)?
    ) => {
        /// A one-argument operation on jets.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(super) enum Op1 { $($v1),* }

        impl Op1 {
            /// The operation on one jet.
            #[inline]
            pub(super) fn apply(self, x: Jet) -> Jet {
                match self { $(Self::$v1 => x.$f1()),* }
            }

            /// The operation on each jet of `src`, into `dst`.
            fn map(self, src: &[Jet], dst: &mut [Jet]) {
                match self {
                    $(Self::$v1 => {
                        for (d, s) in dst.iter_mut().zip(src) {
                            *d = s.$f1();
                        }
                    })*
                }
            }
        }

        /// A two-argument operation on jets.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(super) enum Op2 { $($v2),* }

        impl Op2 {
            /// The operation on two jets.
            #[inline]
            pub(super) fn apply(self, a: Jet, b: Jet) -> Jet {
                match self { $(Self::$v2 => a.$f2(b)),* }
            }

            /// The operation on each pair of jets of `a` and `b`, into `dst`.
            fn map(self, a: &[Jet], b: &[Jet], dst: &mut [Jet]) {
                match self {
                    $(Self::$v2 => {
                        for ((d, x), y) in dst.iter_mut().zip(a).zip(b) {
                            *d = x.$f2(*y);
                        }
                    })*
                }
            }
        }
    };
}

operations! {
    one: Identity => identity, Neg => neg, Abs => abs, Signum => signum, Sin => sin,
        Cos => cos, Tan => tan, Asin => asin, Acos => acos, Atan => atan, Sinh => sinh,
        Cosh => cosh, Tanh => tanh, Asinh => asinh, Acosh => acosh, Atanh => atanh,
        Floor => floor, Round => round, Ceil => ceil, Trunc => trunc, Exp => exp,
        Fract => fract, Sqrt => sqrt, Cbrt => cbrt, Ln => ln, Log2 => log2, Log10 => log10;
    two: Pow => pow, Mul => mul, Div => div, Add => add, Sub => sub, Atan2 => atan2,
        Min => min, Max => max;
}

/// Numbers an exmex expression over jets can be evaluated on: jets
/// themselves, or [`Traced`] values that record the operations.
pub(super) trait JetArith: Clone {
    /// A constant.
    fn constant(j: Jet) -> Self;
    /// `op` applied to one argument.
    fn lift1(self, op: Op1) -> Self;
    /// `op` applied to two arguments.
    fn lift2(self, o: Self, op: Op2) -> Self;
}

impl JetArith for Jet {
    fn constant(j: Jet) -> Self {
        j
    }

    #[inline]
    fn lift1(self, op: Op1) -> Self {
        op.apply(self)
    }

    #[inline]
    fn lift2(self, o: Self, op: Op2) -> Self {
        op.apply(self, o)
    }
}

impl Jet {
    fn identity(self) -> Self {
        self
    }

    fn signum(self) -> Self {
        self.step(f64::signum)
    }

    fn floor(self) -> Self {
        self.step(f64::floor)
    }

    fn round(self) -> Self {
        self.step(f64::round)
    }

    fn ceil(self) -> Self {
        self.step(f64::ceil)
    }

    fn trunc(self) -> Self {
        self.step(f64::trunc)
    }

    fn fract(self) -> Self {
        Self {
            v: self.v.fract(),
            ..self
        }
    }

    fn log2(self) -> Self {
        self.ln().scale(std::f64::consts::LOG2_E)
    }

    fn log10(self) -> Self {
        self.ln().scale(std::f64::consts::LOG10_E)
    }
}

fn bin<T: JetArith>(
    repr: &str,
    prio: i64,
    commutative: bool,
    apply: fn(T, T) -> T,
) -> Operator<'_, T> {
    Operator::make_bin(
        repr,
        BinOp {
            apply,
            prio,
            is_commutative: commutative,
        },
    )
}

/// A binary operator as a function pointer on `T`.
macro_rules! lift2 {
    ($op:ident) => {
        |a: T, b: T| a.lift2(b, Op2::$op)
    };
}

/// A unary operator as a function pointer on `T`.
macro_rules! lift1 {
    ($op:ident) => {
        |a: T| a.lift1(Op1::$op)
    };
}

/// The operators of exmex's float set on jet-like numbers `T` (same names,
/// priorities and commutativity, so an expression parses the same way).
fn operators<'a, T: JetArith>() -> Vec<Operator<'a, T>> {
    use std::f64::consts::{E, PI, TAU};
    let sign = |repr, prio, apply: fn(T, T) -> T, unary: fn(T) -> T| {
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
    let c = |v: f64| T::constant(Jet::constant(v));
    vec![
        bin("^", 4, false, lift2!(Pow)),
        bin("*", 2, true, lift2!(Mul)),
        bin("/", 3, false, lift2!(Div)),
        sign("+", 0, lift2!(Add), lift1!(Identity)),
        sign("-", 1, lift2!(Sub), lift1!(Neg)),
        bin("atan2", 0, false, lift2!(Atan2)),
        bin("min", 0, false, lift2!(Min)),
        bin("max", 0, false, lift2!(Max)),
        Operator::make_unary("abs", lift1!(Abs)),
        Operator::make_unary("signum", lift1!(Signum)),
        Operator::make_unary("sin", lift1!(Sin)),
        Operator::make_unary("cos", lift1!(Cos)),
        Operator::make_unary("tan", lift1!(Tan)),
        Operator::make_unary("asin", lift1!(Asin)),
        Operator::make_unary("acos", lift1!(Acos)),
        Operator::make_unary("atan", lift1!(Atan)),
        Operator::make_unary("sinh", lift1!(Sinh)),
        Operator::make_unary("cosh", lift1!(Cosh)),
        Operator::make_unary("tanh", lift1!(Tanh)),
        Operator::make_unary("asinh", lift1!(Asinh)),
        Operator::make_unary("acosh", lift1!(Acosh)),
        Operator::make_unary("atanh", lift1!(Atanh)),
        Operator::make_unary("floor", lift1!(Floor)),
        Operator::make_unary("round", lift1!(Round)),
        Operator::make_unary("ceil", lift1!(Ceil)),
        Operator::make_unary("trunc", lift1!(Trunc)),
        Operator::make_unary("exp", lift1!(Exp)),
        Operator::make_unary("fract", lift1!(Fract)),
        Operator::make_unary("sqrt", lift1!(Sqrt)),
        Operator::make_unary("cbrt", lift1!(Cbrt)),
        Operator::make_unary("ln", lift1!(Ln)),
        Operator::make_unary("log2", lift1!(Log2)),
        Operator::make_unary("log10", lift1!(Log10)),
        Operator::make_unary("log", lift1!(Ln)),
        Operator::make_constant("PI", c(PI)),
        Operator::make_constant("π", c(PI)),
        Operator::make_constant("E", c(E)),
        Operator::make_constant("e", c(E)),
        Operator::make_constant("TAU", c(TAU)),
        Operator::make_constant("τ", c(TAU)),
    ]
}

/// The operators of exmex's float set, on jets.
#[derive(Clone, Debug)]
pub struct JetOps;

impl MakeOperators<Jet> for JetOps {
    fn make<'a>() -> Vec<Operator<'a, Jet>> {
        operators()
    }
}

/// One step of a [`Tape`]: its value is a constant, the variable, or an
/// operation on the values of earlier steps (by index).
#[derive(Clone, Copy, Debug)]
pub(super) enum Step {
    Const(Jet),
    Var,
    Un(Op1, usize),
    Bin(Op2, usize, usize),
}

/// A number that records the operations exmex performs on it: a constant
/// (folded on the spot with the jet operation itself) or a step of a
/// shared recording. Only used while compiling a [`Tape`].
#[derive(Clone, Debug)]
pub(super) enum Traced {
    Const(Jet),
    Step(Rc<RefCell<Vec<Step>>>, usize),
}

impl Default for Traced {
    fn default() -> Self {
        Self::Const(Jet::default())
    }
}

impl FromStr for Traced {
    type Err = std::num::ParseFloatError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Jet::from_str(s).map(Self::Const)
    }
}

impl Traced {
    /// The index of this value's step on `tape`, recording a constant.
    fn index_on(self, tape: &RefCell<Vec<Step>>) -> usize {
        match self {
            Self::Step(_, i) => i,
            Self::Const(j) => {
                let mut t = tape.borrow_mut();
                t.push(Step::Const(j));
                t.len() - 1
            }
        }
    }

    fn record(tape: Rc<RefCell<Vec<Step>>>, step: Step) -> Self {
        let i = {
            let mut t = tape.borrow_mut();
            t.push(step);
            t.len() - 1
        };
        Self::Step(tape, i)
    }
}

impl JetArith for Traced {
    fn constant(j: Jet) -> Self {
        Self::Const(j)
    }

    fn lift1(self, op: Op1) -> Self {
        match self {
            Self::Const(j) => Self::Const(op.apply(j)),
            Self::Step(tape, i) => Self::record(tape, Step::Un(op, i)),
        }
    }

    fn lift2(self, o: Self, op: Op2) -> Self {
        let tape = match (&self, &o) {
            (Self::Const(a), Self::Const(b)) => return Self::Const(op.apply(*a, *b)),
            (Self::Step(t, _), _) | (_, Self::Step(t, _)) => Rc::clone(t),
        };
        let a = self.index_on(&tape);
        let b = o.index_on(&tape);
        Self::record(tape, Step::Bin(op, a, b))
    }
}

/// The operators on [`Traced`] numbers (the same table as [`JetOps`]).
#[derive(Clone, Debug)]
pub(super) struct TracedOps;

impl MakeOperators<Traced> for TracedOps {
    fn make<'a>() -> Vec<Operator<'a, Traced>> {
        operators()
    }
}

/// An expression of one variable compiled to a straight-line list of jet
/// operations: exactly the operations, in exactly the order, that exmex's
/// evaluation on [`Jet`]s performs (recorded by evaluating it once on
/// [`Traced`] numbers), so the results are bitwise the same, without
/// exmex's per-call bookkeeping.
#[derive(Clone, Debug)]
pub(super) struct Tape {
    steps: Vec<Step>,
}

impl Tape {
    /// The tape of an evaluation's result `out`, recorded on `tape`.
    pub(super) fn from_traced(out: Traced, tape: &Rc<RefCell<Vec<Step>>>) -> Self {
        let steps = match out {
            Traced::Const(j) => vec![Step::Const(j)],
            Traced::Step(_, i) => {
                let mut steps = tape.borrow().clone();
                steps.truncate(i + 1);
                steps
            }
        };
        Self { steps }
    }

    /// A fresh recording holding the variable (step 0), and its value.
    pub(super) fn variable() -> (Rc<RefCell<Vec<Step>>>, Traced) {
        let tape = Rc::new(RefCell::new(vec![Step::Var]));
        let var = Traced::Step(Rc::clone(&tape), 0);
        (tape, var)
    }

    /// The value of the last step with the variable at `x`.
    pub(super) fn eval(&self, x: f64) -> Jet {
        const SHORT: usize = 12;
        const LONG: usize = 64;
        let n = self.steps.len();
        if n <= SHORT {
            let mut vals = [Jet::default(); SHORT];
            self.run(x, &mut vals[..n])
        } else if n <= LONG {
            let mut vals = [Jet::default(); LONG];
            self.run(x, &mut vals[..n])
        } else {
            self.run(x, &mut vec![Jet::default(); n])
        }
    }

    fn run(&self, x: f64, vals: &mut [Jet]) -> Jet {
        for (i, step) in self.steps.iter().enumerate() {
            vals[i] = match *step {
                Step::Const(j) => j,
                Step::Var => Jet::variable(x),
                Step::Un(op, a) => op.apply(vals[a]),
                Step::Bin(op, a, b) => op.apply(vals[a], vals[b]),
            };
        }
        vals.last().copied().unwrap_or_default()
    }

    /// [`Self::eval`] at each of `xs`, appended to `out`: the tape is run
    /// over blocks of points, one step at a time, so that each step's
    /// operation is chosen once per block. Every point goes through the
    /// same operations as in [`Self::eval`], so the values are the same,
    /// bit for bit.
    pub(super) fn eval_many(&self, xs: &[f64], out: &mut Vec<Jet>) {
        /// Points per block.
        const BLOCK: usize = 64;
        let n = self.steps.len();
        if n == 0 {
            out.extend(xs.iter().map(|_| Jet::default()));
            return;
        }
        let mut vals = vec![Jet::default(); n * BLOCK];
        for chunk in xs.chunks(BLOCK) {
            let len = chunk.len();
            for (i, step) in self.steps.iter().enumerate() {
                // Steps read only earlier steps' values.
                let (done, rest) = vals.split_at_mut(i * BLOCK);
                let dst = &mut rest[..len];
                let arg = |a: usize| &done[a * BLOCK..a * BLOCK + len];
                match *step {
                    Step::Const(j) => dst.fill(j),
                    Step::Var => {
                        for (d, &x) in dst.iter_mut().zip(chunk) {
                            *d = Jet::variable(x);
                        }
                    }
                    Step::Un(op, a) => op.map(arg(a), dst),
                    Step::Bin(op, a, b) => op.map(arg(a), arg(b), dst),
                }
            }
            out.extend_from_slice(&vals[(n - 1) * BLOCK..(n - 1) * BLOCK + len]);
        }
    }
}
