//! What work reports beside its results: the time of each named stage
//! (for `--timing`) and problems with the input that only show once the
//! work starts, which a command line reports as bad input.

use std::time::Duration;

/// A problem with what was asked for that only shows once work starts (an
/// adapter without f64, a start configuration the model rejects). The
/// command line reports it like bad input (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl InputError {
    /// Wraps any error's message as an [`InputError`].
    pub fn of(e: impl std::fmt::Display) -> anyhow::Error {
        anyhow::Error::new(Self(e.to_string()))
    }
}

/// Named stage times of one job, in the order they ran.
#[derive(Debug, Clone, Default)]
pub struct Stages(pub Vec<(&'static str, Duration)>);

impl Stages {
    /// Records a stage.
    pub fn push(&mut self, name: &'static str, d: Duration) {
        self.0.push((name, d));
    }

    /// Records a stage given in seconds.
    pub fn push_secs(&mut self, name: &'static str, secs: f64) {
        self.0.push((name, Duration::from_secs_f64(secs.max(0.0))));
    }
}

/// A number to 4 decimals with its sign; one that rounds to zero is written
/// +0.0000, so rounding noise of order 1e-14 never flips the text.
pub fn signed4(x: f64) -> String {
    let x = if (x * 1e4).round() == 0.0 { 0.0 } else { x };
    format!("{x:+.4}")
}

/// Three numbers as [`signed4`] writes them, in parentheses, or
/// "not defined".
pub(crate) fn triple(v: Option<[f64; 3]>) -> String {
    v.map_or_else(
        || "not defined".into(),
        |[x, y, t]| format!("({}, {}, {})", signed4(x), signed4(y), signed4(t)),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_value_rounding_to_zero_has_no_negative_sign() {
        assert_eq!(
            super::triple(Some([-2.34424, -3e-14, -0.02791])),
            "(-2.3442, +0.0000, -0.0279)"
        );
        assert_eq!(
            super::triple(Some([4e-5, -4e-5, 6e-5])),
            "(+0.0000, +0.0000, +0.0001)"
        );
        assert_eq!(super::triple(None), "not defined");
        assert_eq!(super::signed4(-0.0), "+0.0000");
    }
}
