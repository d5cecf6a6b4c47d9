//! Priors for the GPD parameters `(σ, ξ)`.

use serde::Serialize;

use crate::error::{EvtError, Param};
use crate::mle::GpdMle;
use crate::special::{normal_cdf, normal_pdf};

/// Which prior to use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PriorSpec {
    /// The paper's MLE-informed prior: `σ ~ N(σ̂, (scale·se_σ)²)` truncated to `σ > 0`,
    /// `ξ ~ N(ξ̂, (scale·se_ξ)²)`, with the standard errors of the MLE.
    MleInformed {
        /// Multiplier of the MLE standard errors (`--prior-scale`, default 1).
        scale: f64,
    },
    /// User-given Normal priors (σ's truncated to `σ > 0`).
    Normal {
        /// Mean of σ's prior.
        sigma_mean: f64,
        /// Standard deviation of σ's prior.
        sigma_sd: f64,
        /// Mean of ξ's prior.
        xi_mean: f64,
        /// Standard deviation of ξ's prior.
        xi_sd: f64,
    },
    /// `π(σ, ξ) ∝ 1` on `σ > 0`: the posterior is the normalised likelihood.
    Flat,
}

impl Default for PriorSpec {
    fn default() -> Self {
        PriorSpec::MleInformed { scale: 1.0 }
    }
}

/// The prior actually used, with its parameters resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prior {
    /// `mle-informed`, `normal` or `flat`.
    pub kind: String,
    /// Mean of σ's (truncated) Normal prior; `null` for the flat prior.
    pub sigma_mean: Option<f64>,
    /// Standard deviation of σ's Normal prior (before truncation).
    pub sigma_sd: Option<f64>,
    /// Mean of ξ's Normal prior.
    pub xi_mean: Option<f64>,
    /// Standard deviation of ξ's Normal prior.
    pub xi_sd: Option<f64>,
}

impl Prior {
    /// Resolve a spec against the MLE.
    pub fn resolve(spec: &PriorSpec, mle: &GpdMle) -> Result<Prior, EvtError> {
        let check = EvtError::check_number;
        match *spec {
            PriorSpec::MleInformed { scale } => {
                check(Param::PriorScale, scale, true)?;
                if !(mle.se_sigma.is_finite() && mle.se_xi.is_finite()) {
                    return Err(EvtError::NoConvergence {
                        what: "the MLE's standard errors for the MLE-informed prior (observed \
                               information not positive definite)"
                            .into(),
                    });
                }
                Ok(Prior {
                    kind: "mle-informed".into(),
                    sigma_mean: Some(mle.sigma),
                    sigma_sd: Some(scale * mle.se_sigma),
                    xi_mean: Some(mle.xi),
                    xi_sd: Some(scale * mle.se_xi),
                })
            }
            PriorSpec::Normal { sigma_mean, sigma_sd, xi_mean, xi_sd } => Ok(Prior {
                kind: "normal".into(),
                sigma_mean: Some(check(Param::PriorSigmaMean, sigma_mean, false)?),
                sigma_sd: Some(check(Param::PriorSigmaSd, sigma_sd, true)?),
                xi_mean: Some(check(Param::PriorXiMean, xi_mean, false)?),
                xi_sd: Some(check(Param::PriorXiSd, xi_sd, true)?),
            }),
            PriorSpec::Flat => Ok(Prior {
                kind: "flat".into(),
                sigma_mean: None,
                sigma_sd: None,
                xi_mean: None,
                xi_sd: None,
            }),
        }
    }

    /// Log prior density of σ up to a constant (−∞ for σ ≤ 0).
    #[inline]
    pub fn log_sigma(&self, sigma: f64) -> f64 {
        if sigma <= 0.0 {
            return f64::NEG_INFINITY;
        }
        match (self.sigma_mean, self.sigma_sd) {
            (Some(m), Some(s)) => -0.5 * ((sigma - m) / s).powi(2),
            _ => 0.0,
        }
    }

    /// Log prior density of ξ up to a constant.
    #[inline]
    pub fn log_xi(&self, xi: f64) -> f64 {
        match (self.xi_mean, self.xi_sd) {
            (Some(m), Some(s)) => -0.5 * ((xi - m) / s).powi(2),
            _ => 0.0,
        }
    }

    /// The normalised prior density of σ (truncated Normal), for plots; `None` for flat.
    pub fn sigma_density(&self, sigma: f64) -> Option<f64> {
        Some(normal_prior_density(sigma, self.sigma_mean?, self.sigma_sd?, true))
    }

    /// The normalised prior density of ξ, for plots; `None` for flat.
    pub fn xi_density(&self, xi: f64) -> Option<f64> {
        Some(normal_prior_density(xi, self.xi_mean?, self.xi_sd?, false))
    }
}

/// The density at `x` of the Normal prior `N(mean, sd²)`, truncated to `x > 0` (and
/// renormalised by `P(x > 0) = Φ(mean/sd)`) when `positive`, as the prior on a scale is.
pub fn normal_prior_density(x: f64, mean: f64, sd: f64, positive: bool) -> f64 {
    if !positive {
        return normal_pdf((x - mean) / sd) / sd;
    }
    if x <= 0.0 {
        return 0.0;
    }
    normal_pdf((x - mean) / sd) / (sd * normal_cdf(mean / sd))
}
