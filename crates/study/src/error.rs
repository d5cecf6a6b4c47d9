//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong in `daf-study`.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A scenario key is malformed or out of range; `key` is its dotted path.
    #[error("`{key}`: {reason}")]
    Scenario { key: String, reason: String },
    /// A study file (`samples.csv`, a manifest) is malformed; `origin` names the file.
    #[error("{origin}: line {line}: {reason}")]
    Data { origin: String, line: usize, reason: String },
    /// Shards cannot be merged (missing, doubled, or of different scenarios).
    #[error("merge: {0}")]
    Merge(String),
    /// A study file could not be written or read for a reason outside the input (disk full,
    /// permissions); the text names the file.
    #[error("{0}")]
    Io(String),
    /// The physics failed (a bad parameter of the physics is a [`StudyError::Scenario`] naming
    /// its key: see [`crate::keys`]).
    #[error(transparent)]
    Sim(daf_sim::SimError),
    /// The statistics failed.
    #[error(transparent)]
    Evt(#[from] daf_evt::EvtError),
}

impl From<daf_sim::SimError> for StudyError {
    /// A bad physical parameter becomes an error about the scenario key that sets it; every
    /// other physics error is kept as it is.
    fn from(e: daf_sim::SimError) -> Self {
        match e {
            daf_sim::SimError::InvalidParameter { param, reason } => StudyError::Scenario {
                key: crate::keys::key(&param),
                reason: reason.render(&crate::keys::ScenarioKeys),
            },
            other => StudyError::Sim(other),
        }
    }
}

impl StudyError {
    /// A scenario error about `key`.
    pub fn scenario(key: impl Into<String>, reason: impl Into<String>) -> Self {
        StudyError::Scenario { key: key.into(), reason: reason.into() }
    }

    /// True when the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        match self {
            StudyError::Scenario { .. } | StudyError::Data { .. } | StudyError::Merge(_) => true,
            StudyError::Io(_) => false,
            StudyError::Sim(e) => e.is_bad_input(),
            StudyError::Evt(e) => e.is_bad_input(),
        }
    }
}
