//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong in `daf-sim`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter is out of its admissible range; `name` is the key a user would write.
    #[error("`{name}`: {reason}")]
    InvalidParameter { name: String, reason: String },
    /// The time integration produced a non-finite state.
    #[error("solver diverged at t = {t} s (step {step})")]
    Diverged { t: f64, step: usize },
    /// The wheel–deck fixed-point iteration did not reach its tolerance.
    #[error("coupling did not converge at t = {t} s after {iterations} iterations")]
    NotConverged { t: f64, iterations: usize },
    /// A prescribed road profile does not cover a wheel's path.
    #[error("road profile covers x = {x_min} .. {x_max} m but a wheel reaches x = {x} m")]
    ProfileTooShort { x: f64, x_min: f64, x_max: f64 },
    /// A line of a weigh-in-motion record is malformed; `origin` names the file, `field` the
    /// field of the line that is wrong.
    #[error("{origin}: line {line}: field `{field}`: {reason}")]
    BadRecord { origin: String, line: usize, field: String, reason: String },
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, reason: impl Into<String>) -> Self {
        SimError::InvalidParameter { name: name.into(), reason: reason.into() }
    }

    /// True when the error is the user's input (exit code 2), false for a failure of the run.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SimError::InvalidParameter { .. }
                | SimError::ProfileTooShort { .. }
                | SimError::BadRecord { .. }
        )
    }
}
