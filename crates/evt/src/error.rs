//! The crate's one error type, and the parameters its messages are about.
//!
//! An error about an option names it by [`Param`], never by a command-line flag: each caller
//! names the parameter its own way through [`Names`] (`daf fit` as `--burn-in`, a study
//! scenario as `fit.burn_in`, Python as `burn_in`), and a [`Reason`] that mentions other
//! parameters (`10 is not below --iterations 10`) is rendered with the same names.

use std::fmt;

use thiserror::Error;

/// A parameter of an analysis: an option of [`crate::PotOptions`], [`crate::BmOptions`] or
/// [`crate::McmcOptions`], the data, or an argument of a distribution function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Param {
    /// The data values.
    Data,
    /// The exceedances of the threshold.
    Exceedances,
    /// The threshold rule or value.
    Threshold,
    /// The fewest exceedances accepted.
    MinExceedances,
    /// The prior (as a whole: e.g. one that excludes the MLE).
    Prior,
    /// The scale of the MLE-informed prior.
    PriorScale,
    /// Mean of the Normal prior on μ.
    PriorMuMean,
    /// Standard deviation of the Normal prior on μ.
    PriorMuSd,
    /// Mean of the Normal prior on σ.
    PriorSigmaMean,
    /// Standard deviation of the Normal prior on σ.
    PriorSigmaSd,
    /// Mean of the Normal prior on ξ.
    PriorXiMean,
    /// Standard deviation of the Normal prior on ξ.
    PriorXiSd,
    /// MCMC chains.
    Chains,
    /// MCMC iterations per chain.
    Iterations,
    /// MCMC burn-in iterations.
    BurnIn,
    /// MCMC thinning.
    Thin,
    /// Return periods.
    Periods,
    /// Observations (or blocks) per period.
    PerPeriod,
    /// Bootstrap replicates.
    Bootstrap,
    /// The declustering run length.
    Decluster,
    /// The time index.
    TimeColumn,
    /// The unit of a numeric time index.
    TimeUnit,
    /// A block duration (block maxima by time).
    Block,
    /// A block size in observations.
    BlockSize,
    /// The block maxima (as a whole: too few, all equal).
    Blocks,
    /// A location μ.
    Mu,
    /// A scale σ.
    Sigma,
    /// A shape ξ.
    Xi,
    /// An exceedance rate λ_u.
    Rate,
}

impl Param {
    /// The parameter's name in snake case, as the option structs' fields, the study's `[fit]`
    /// keys and Python's keywords spell it (`burn_in`, `per_period`).
    pub fn name(self) -> &'static str {
        match self {
            Param::Data => "data",
            Param::Exceedances => "exceedances",
            Param::Threshold => "threshold",
            Param::MinExceedances => "min_exceedances",
            Param::Prior => "prior",
            Param::PriorScale => "prior_scale",
            Param::PriorMuMean => "prior_mu_mean",
            Param::PriorMuSd => "prior_mu_sd",
            Param::PriorSigmaMean => "prior_sigma_mean",
            Param::PriorSigmaSd => "prior_sigma_sd",
            Param::PriorXiMean => "prior_xi_mean",
            Param::PriorXiSd => "prior_xi_sd",
            Param::Chains => "chains",
            Param::Iterations => "iterations",
            Param::BurnIn => "burn_in",
            Param::Thin => "thin",
            Param::Periods => "periods",
            Param::PerPeriod => "per_period",
            Param::Bootstrap => "bootstrap",
            Param::Decluster => "decluster",
            Param::TimeColumn => "time_column",
            Param::TimeUnit => "time_unit",
            Param::Block => "block",
            Param::BlockSize => "block_size",
            Param::Blocks => "blocks",
            Param::Mu => "mu",
            Param::Sigma => "sigma",
            Param::Xi => "xi",
            Param::Rate => "rate",
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a caller names parameters in messages.
pub trait Names {
    /// The name of `p` (`--burn-in`, `fit.burn_in`).
    fn name(&self, p: Param) -> String;
    /// `p` set to `value`, as a user would write it, in back-quotes (`` `--threshold auto` ``).
    fn setting(&self, p: Param, value: &str) -> String {
        format!("`{} {value}`", self.name(p))
    }
}

/// The library's own names: [`Param::name`] in back-quotes, settings as `` `threshold = auto` ``.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlainNames;

impl Names for PlainNames {
    fn name(&self, p: Param) -> String {
        format!("`{}`", p.name())
    }
    fn setting(&self, p: Param, value: &str) -> String {
        format!("`{} = {value}`", p.name())
    }
}

/// One piece of a [`Reason`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Piece {
    /// Plain text.
    Text(String),
    /// A parameter, named by the caller.
    Param(Param),
    /// A parameter with a value (`--threshold auto`).
    Setting(Param, String),
}

impl From<&str> for Piece {
    fn from(s: &str) -> Self {
        Piece::Text(s.to_string())
    }
}

impl From<String> for Piece {
    fn from(s: String) -> Self {
        Piece::Text(s)
    }
}

impl From<Param> for Piece {
    fn from(p: Param) -> Self {
        Piece::Param(p)
    }
}

/// What is wrong with a parameter: text that may name other parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Reason(Vec<Piece>);

impl Reason {
    /// A reason from its pieces (see the `reason!` shorthand inside the crate).
    pub fn new(pieces: Vec<Piece>) -> Self {
        Reason(pieces)
    }

    /// The pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.0
    }

    /// The reason as text, with parameters named by `names`.
    pub fn render(&self, names: &dyn Names) -> String {
        let mut s = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Param(p) => s.push_str(&names.name(*p)),
                Piece::Setting(p, v) => s.push_str(&names.setting(*p, v)),
            }
        }
        s
    }
}

impl From<&str> for Reason {
    fn from(s: &str) -> Self {
        Reason(vec![s.into()])
    }
}

impl From<String> for Reason {
    fn from(s: String) -> Self {
        Reason(vec![s.into()])
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&PlainNames))
    }
}

/// Builder-style setters for an options struct, one per field (`opts.chains(8)`): the structs
/// are `#[non_exhaustive]`, so other crates start from `Default` and set what they change.
macro_rules! setters {
    ($t:ty { $($field:ident: $ty:ty),* $(,)? }) => {
        impl $t {
            $(
                #[doc = concat!("Set `", stringify!($field), "`.")]
                #[must_use]
                pub fn $field(mut self, v: $ty) -> Self {
                    self.$field = v;
                    self
                }
            )*
        }
    };
}
pub(crate) use setters;

/// A [`Reason`] from pieces: text (`&str`, `String`) and [`Param`]s, e.g.
/// `reason!(format!("{n} is not below "), Param::Iterations)`.
macro_rules! reason {
    ($($piece:expr),* $(,)?) => {
        $crate::error::Reason::new(vec![$($crate::error::Piece::from($piece)),*])
    };
}
pub(crate) use reason;

impl Reason {
    /// `text` followed by `params` separated by commas (`check --prior-xi-mean, --prior-xi-sd`).
    pub(crate) fn listing(text: String, params: &[Param]) -> Reason {
        let mut pieces = vec![Piece::Text(text)];
        for (i, &p) in params.iter().enumerate() {
            if i > 0 {
                pieces.push(", ".into());
            }
            pieces.push(p.into());
        }
        Reason(pieces)
    }
}

/// Everything that can go wrong in `daf-evt`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum EvtError {
    /// A parameter or option is out of range.
    #[error("invalid `{param}`: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// What is wrong with it.
        reason: Reason,
    },
    /// Data contain a value that cannot be used (NaN, infinite).
    #[error("invalid data value at index {index}: {value}")]
    InvalidData {
        /// Index of the value (from 0).
        index: usize,
        /// The value.
        value: f64,
    },
    /// Too few exceedances of the threshold for a fit.
    #[error(
        "only {found} exceedances of the threshold {threshold}; at least {required} are needed"
    )]
    TooFewExceedances {
        /// Exceedances found.
        found: usize,
        /// Exceedances required.
        required: usize,
        /// The threshold.
        threshold: f64,
    },
    /// An optimisation failed to converge.
    #[error("{what} did not converge")]
    NoConvergence {
        /// What did not converge.
        what: String,
    },
}

impl EvtError {
    /// Shorthand for [`EvtError::InvalidParameter`].
    pub fn invalid(param: Param, reason: impl Into<Reason>) -> Self {
        EvtError::InvalidParameter { param, reason: reason.into() }
    }

    /// Check that `v` is finite (and `> 0` when `positive`), naming `param` otherwise.
    pub fn check_number(param: Param, v: f64, positive: bool) -> Result<f64, EvtError> {
        if !v.is_finite() || (positive && v <= 0.0) {
            let what = if positive { "positive finite" } else { "finite" };
            return Err(EvtError::invalid(param, format!("{v} is not a {what} number")));
        }
        Ok(v)
    }

    /// The parameter the error is about, if any.
    pub fn param(&self) -> Option<Param> {
        match self {
            EvtError::InvalidParameter { param, .. } => Some(*param),
            _ => None,
        }
    }

    /// The one-line message with parameters named by `names` (the [`fmt::Display`] form uses
    /// [`PlainNames`]).
    pub fn message(&self, names: &dyn Names) -> String {
        match self {
            EvtError::InvalidParameter { param, reason } => {
                format!("invalid {}: {}", names.name(*param), reason.render(names))
            }
            other => other.to_string(),
        }
    }

    /// True when the error is the user's input (exit code 2).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, EvtError::NoConvergence { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Flags;
    impl Names for Flags {
        fn name(&self, p: Param) -> String {
            format!("--{}", p.name().replace('_', "-"))
        }
    }

    #[test]
    fn reasons_name_parameters_the_callers_way() {
        let e = EvtError::invalid(
            Param::BurnIn,
            reason!(
                "10 is not below ",
                Param::Iterations,
                " 10 (",
                Piece::Setting(Param::Threshold, "auto".into()),
                ")"
            ),
        );
        assert_eq!(
            e.to_string(),
            "invalid `burn_in`: 10 is not below `iterations` 10 (`threshold = auto`)"
        );
        assert_eq!(
            e.message(&Flags),
            "invalid --burn-in: 10 is not below --iterations 10 (`--threshold auto`)"
        );
        assert_eq!(e.param(), Some(Param::BurnIn));
        assert!(e.is_bad_input());
    }
}
