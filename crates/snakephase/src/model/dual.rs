//! Forward-mode dual numbers with two infinitesimal directions.
//!
//! The height functions need the partial derivatives of the connection in the
//! two commanded angles (α_i, α_j). Every geometric quantity of the constraint
//! system is carried as `Dual2 { v, di, dj }`, so the derivatives of the
//! constraint matrices are exact to floating point (no finite differences).
//! Hand-written because the few operations needed here (sin, cos, products)
//! are simpler than adapting a general autodiff crate's types to nalgebra.

use std::ops::{Add, Mul, Neg, Sub};

/// A value with its partial derivatives along the two commanded angles.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual2 {
    /// The value.
    pub v: f64,
    /// ∂/∂α_i (first commanded joint).
    pub di: f64,
    /// ∂/∂α_j (second commanded joint).
    pub dj: f64,
}

impl Dual2 {
    /// A constant (zero derivatives).
    #[must_use]
    pub const fn constant(v: f64) -> Self {
        Self {
            v,
            di: 0.0,
            dj: 0.0,
        }
    }

    /// A value with the given derivatives.
    #[must_use]
    pub const fn new(v: f64, di: f64, dj: f64) -> Self {
        Self { v, di, dj }
    }

    /// Sine and cosine together.
    #[must_use]
    pub(crate) fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (
            Self::new(s, c * self.di, c * self.dj),
            Self::new(c, -s * self.di, -s * self.dj),
        )
    }

    /// Multiplication by a plain number.
    #[must_use]
    pub(crate) fn scale(self, k: f64) -> Self {
        Self::new(self.v * k, self.di * k, self.dj * k)
    }
}

/// The arithmetic the constraint geometry needs, for plain values (`f64`)
/// and for values with derivatives ([`Dual2`]): the same code builds both,
/// and the values it computes are bitwise the same.
pub trait Scalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// A constant.
    fn constant(v: f64) -> Self;
    /// A value with derivatives `di`, `dj` (ignored by `f64`).
    fn seeded(v: f64, di: f64, dj: f64) -> Self;
    /// Sine and cosine together.
    fn sin_cos(self) -> (Self, Self);
    /// Multiplication by a plain number.
    #[must_use]
    fn scale(self, k: f64) -> Self;
    /// The value.
    fn value(self) -> f64;
}

impl Scalar for f64 {
    fn constant(v: f64) -> Self {
        v
    }
    fn seeded(v: f64, _di: f64, _dj: f64) -> Self {
        v
    }
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    fn scale(self, k: f64) -> Self {
        self * k
    }
    fn value(self) -> f64 {
        self
    }
}

impl Scalar for Dual2 {
    fn constant(v: f64) -> Self {
        Dual2::constant(v)
    }
    fn seeded(v: f64, di: f64, dj: f64) -> Self {
        Dual2::new(v, di, dj)
    }
    fn sin_cos(self) -> (Self, Self) {
        Dual2::sin_cos(self)
    }
    fn scale(self, k: f64) -> Self {
        Dual2::scale(self, k)
    }
    fn value(self) -> f64 {
        self.v
    }
}

impl Add for Dual2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.di + o.di, self.dj + o.dj)
    }
}

impl Sub for Dual2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.di - o.di, self.dj - o.dj)
    }
}

impl Neg for Dual2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.v, -self.di, -self.dj)
    }
}

impl Mul for Dual2 {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.v * o.v,
            self.di * o.v + self.v * o.di,
            self.dj * o.v + self.v * o.dj,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_and_trig_rules() {
        let x = Dual2::new(0.7, 1.0, 0.0);
        let y = Dual2::new(-0.3, 0.0, 1.0);
        let (s, _) = (x * y).sin_cos();
        // d/dx sin(xy) = y cos(xy), d/dy = x cos(xy)
        let c = (0.7f64 * -0.3).cos();
        assert!((s.di - (-0.3 * c)).abs() < 1e-15);
        assert!((s.dj - (0.7 * c)).abs() < 1e-15);
    }
}
