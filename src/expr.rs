//! Typed front-end over `exmex` for the expressions users type: gaits such
//! as `0.3*cos(t)+0.4` and slice values such as `0.5*a1+0.5*a3-0.01`.
//!
//! Adds `pi` (exmex knows `PI` and `π`), checks the variables against the
//! ones allowed in the context, and differentiates exactly via exmex's
//! symbolic partial derivatives.

use exmex::prelude::*;
use exmex::{Differentiate, FlatEx};
use thiserror::Error;

/// An expression that did not parse or names an unknown variable.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExprError {
    /// exmex rejected the text.
    #[error("cannot parse expression '{text}': {msg}")]
    Parse {
        /// The text as typed.
        text: String,
        /// exmex's message.
        msg: String,
    },
    /// A variable the context does not define.
    #[error("expression '{text}' uses unknown variable '{var}' (allowed: {allowed})")]
    UnknownVariable {
        /// The text as typed.
        text: String,
        /// The variable.
        var: String,
        /// The allowed names, comma separated.
        allowed: String,
    },
    /// Differentiation failed.
    #[error("cannot differentiate '{text}': {msg}")]
    Derivative {
        /// The text as typed.
        text: String,
        /// exmex's message.
        msg: String,
    },
}

/// A parsed expression over named variables.
#[derive(Clone, Debug)]
pub struct Expr {
    text: String,
    ex: FlatEx<f64>,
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

impl Expr {
    /// Parses `text`, allowing only the variables in `allowed`.
    ///
    /// # Errors
    /// [`ExprError::Parse`] or [`ExprError::UnknownVariable`].
    pub fn parse(text: &str, allowed: &[&str]) -> Result<Self, ExprError> {
        let ex = exmex::parse::<f64>(&with_pi(text)).map_err(|e| ExprError::Parse {
            text: text.to_string(),
            msg: e.msg().to_string(),
        })?;
        if let Some(var) = ex
            .var_names()
            .iter()
            .find(|v| !allowed.contains(&v.as_str()))
        {
            return Err(ExprError::UnknownVariable {
                text: text.to_string(),
                var: var.clone(),
                allowed: allowed.join(", "),
            });
        }
        Ok(Self {
            text: text.to_string(),
            ex,
        })
    }

    /// The text as typed.
    #[must_use]
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The variables it uses, in exmex's (alphabetical) order.
    #[must_use]
    pub fn variables(&self) -> &[String] {
        self.ex.var_names()
    }

    /// Evaluates with each variable's value from `value_of`. Non-finite
    /// results (a division by zero, a log of a negative) come back as they
    /// are: callers check `is_finite`.
    #[must_use]
    pub fn eval(&self, value_of: impl Fn(&str) -> f64) -> f64 {
        let vals: Vec<f64> = self.ex.var_names().iter().map(|v| value_of(v)).collect();
        self.ex.eval(&vals).unwrap_or(f64::NAN)
    }

    /// The exact partial derivative in `var` (zero if `var` does not occur).
    ///
    /// # Errors
    /// [`ExprError::Derivative`] if exmex cannot differentiate an operator.
    pub fn derivative(&self, var: &str) -> Result<Self, ExprError> {
        let err = |msg: String| ExprError::Derivative {
            text: self.text.clone(),
            msg,
        };
        let Some(idx) = self.ex.var_names().iter().position(|v| v == var) else {
            let zero = exmex::parse::<f64>("0").map_err(|e| err(e.msg().to_string()))?;
            return Ok(Self {
                text: format!("d({})/d{var}", self.text),
                ex: zero,
            });
        };
        let d = self
            .ex
            .clone()
            .partial(idx)
            .map_err(|e| err(e.msg().to_string()))?;
        Ok(Self {
            text: format!("d({})/d{var}", self.text),
            ex: d,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pi_and_derivative() {
        let e = Expr::parse("0.3*cos(t+4*pi/3)-0.4", &["t"]).unwrap();
        let t = 0.7;
        let want = 0.3 * (t + 4.0 * std::f64::consts::PI / 3.0).cos() - 0.4;
        assert!((e.eval(|_| t) - want).abs() < 1e-14);
        let d = e.derivative("t").unwrap();
        let dwant = -0.3 * (t + 4.0 * std::f64::consts::PI / 3.0).sin();
        assert!((d.eval(|_| t) - dwant).abs() < 1e-14);
    }

    #[test]
    fn unknown_variable_and_bad_text() {
        assert!(matches!(
            Expr::parse("a1+q", &["a1"]),
            Err(ExprError::UnknownVariable { .. })
        ));
        assert!(matches!(
            Expr::parse("0.3*(", &["t"]),
            Err(ExprError::Parse { .. })
        ));
        // `pi` inside a word is left alone.
        assert!(matches!(
            Expr::parse("spin", &["t"]),
            Err(ExprError::UnknownVariable { .. })
        ));
    }
}
