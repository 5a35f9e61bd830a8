//! Slice values of the joints that are not grid axes: a constant, or an affine
//! expression of the two commanded angles (Fig 9 uses
//! α_i = ½(α_{i−1} + α_{i+1}) − ε).

use crate::expr::Expr;
use crate::model::Commanded;

/// The value of a non-axis joint over the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slice {
    /// The joint is one of the two grid axes.
    Commanded,
    /// c0 + ci·α_i + cj·α_j (radians).
    Affine {
        /// Constant term.
        c0: f64,
        /// Coefficient of α_i.
        ci: f64,
        /// Coefficient of α_j.
        cj: f64,
    },
}

/// Errors of slice expressions.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SliceError {
    /// The expression did not parse or used another joint.
    #[error(transparent)]
    Expr(#[from] crate::expr::ExprError),
    /// The expression is not affine in the commanded angles.
    #[error(
        "slice '{0}' is not affine in the commanded angles (only c0 + ci*ai + cj*aj is supported)"
    )]
    NotAffine(String),
    /// The expression is not finite.
    #[error("slice '{0}' is not a finite number")]
    NotFinite(String),
}

impl Slice {
    /// A constant slice value.
    #[must_use]
    pub fn constant(v: f64) -> Self {
        Self::Affine {
            c0: v,
            ci: 0.0,
            cj: 0.0,
        }
    }

    /// Parses `text` as an affine expression of the commanded joints
    /// (named `a<i>`, `a<j>`; `pi` allowed).
    ///
    /// # Errors
    /// [`SliceError`] when it does not parse, names another joint, is not
    /// affine, or is not finite.
    pub fn parse(text: &str, commanded: Commanded) -> Result<Self, SliceError> {
        let (ni, nj) = (commanded.first.to_string(), commanded.second.to_string());
        let expr = Expr::parse(text, &[ni.as_str(), nj.as_str()])?;
        let at = |ai: f64, aj: f64| expr.eval(|v| if v == ni { ai } else { aj });
        let c0 = at(0.0, 0.0);
        let ci = at(1.0, 0.0) - c0;
        let cj = at(0.0, 1.0) - c0;
        if ![c0, ci, cj].iter().all(|v| v.is_finite()) {
            return Err(SliceError::NotFinite(text.to_string()));
        }
        // Affine iff it agrees with the plane at a few other points.
        for &(ai, aj) in &[(0.37, -1.91), (-2.3, 0.61), (1.7, 2.9)] {
            let want = c0 + ci * ai + cj * aj;
            // A NaN (e.g. a sqrt of a negative away from the origin) is
            // not affine either: the comparison must not let it through.
            let got = at(ai, aj);
            if !got.is_finite() || (got - want).abs() > 1e-9 * (1.0 + want.abs()) {
                return Err(SliceError::NotAffine(text.to_string()));
            }
        }
        Ok(Self::Affine { c0, ci, cj })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Snake;

    fn pair() -> Commanded {
        let snake = Snake::new(4, 1.0).unwrap();
        Commanded::new(&snake, 1, 2).unwrap()
    }

    #[test]
    fn affine_slices_parse() {
        let s = Slice::parse("0.5*a1-2e-1*a2+pi", pair()).unwrap();
        let Slice::Affine { c0, ci, cj } = s else {
            panic!("a slice expression is affine, got {s:?}");
        };
        assert!((c0 - std::f64::consts::PI).abs() < 1e-12);
        assert!((ci - 0.5).abs() < 1e-12 && (cj + 0.2).abs() < 1e-12);
    }

    #[test]
    fn non_affine_slices_are_refused() {
        for text in ["a1*a2", "sin(a1)", "a1+sqrt(-(a1*(a1-1)+a2*(a2-1)))"] {
            assert!(
                matches!(Slice::parse(text, pair()), Err(SliceError::NotAffine(_))),
                "{text}"
            );
        }
    }
}
