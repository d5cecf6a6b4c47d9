//! Block maxima: the GEV analysis of the largest value of each block, in public stages that a
//! caller can also run one by one:
//!
//! 1. blocks: [`block_maxima`] (by a count of observations) or
//!    [`crate::time::block_maxima_by_time`];
//! 2. maximum likelihood: [`crate::gev_mle::fit_gev_mle`];
//! 3. goodness of fit: [`gev_gof`];
//! 4. Bayesian updating: [`gev_posterior`] (the crate's sampler, priors and diagnostics);
//! 5. return levels and the upper end point: [`gev_return_levels`], [`bm_upper_bound`].
//!
//! [`fit_bm`] runs them all and returns one serialisable [`BmFit`].

// `!(x > 0.0)` is meant where it appears: NaN must fail the test too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use rayon::prelude::*;
use serde::Serialize;

use crate::diagnostics::diagnose;
use crate::error::{EvtError, Param, Reason};
use crate::gev::{self, return_period_l};
use crate::gev_mle::{GevMle, MIN_BLOCKS, fit_gev_mle, profile_ci_return_level, return_level_se};
use crate::gof::{self, GofTest, QqPoint};
use crate::gpd::expm1_over;
use crate::levels::check_period_values;
use crate::mcmc::{ChainK, McmcOptions, sample_target};
use crate::mle::{SeMethod, XI_MIN};
use crate::pot::{Summary, diagnostic_warnings};
use crate::special::normal_quantile;
use crate::threshold::quantile_sorted;

/// The maxima of consecutive blocks and how they were formed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Blocks {
    /// How the blocks were formed (`"40 observations"`, `"1y (calendar years, UTC)"`).
    pub rule: String,
    /// The block maxima, in time order.
    pub maxima: Vec<f64>,
    /// Index in the data of each block's maximum (the first, if tied).
    pub index: Vec<usize>,
    /// Observations in each block.
    pub counts: Vec<usize>,
    /// Block labels (`"1923"`, `"1983-01-05"`, or the block number from 0).
    pub labels: Vec<String>,
    /// Observations left out: a trailing incomplete block of a count rule.
    pub dropped: usize,
    /// Number of observations.
    pub n: usize,
}

/// Blocks of `size` consecutive observations; a trailing incomplete block is dropped (and
/// counted). Errors name the option: `block-size` 0 or larger than the data, non-finite data.
pub fn block_maxima(data: &[f64], size: usize) -> Result<Blocks, EvtError> {
    if size == 0 {
        return Err(EvtError::invalid(Param::BlockSize, "must be at least 1"));
    }
    if size > data.len() {
        return Err(EvtError::invalid(
            Param::BlockSize,
            format!("{size} is larger than the data ({} values)", data.len()),
        ));
    }
    if let Some((i, &v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EvtError::InvalidData { index: i, value: v });
    }
    let mut b = Blocks {
        rule: format!("{size} observation{}", if size == 1 { "" } else { "s" }),
        maxima: vec![],
        index: vec![],
        counts: vec![],
        labels: vec![],
        dropped: data.len() % size,
        n: data.len(),
    };
    for (k, chunk) in data.chunks_exact(size).enumerate() {
        let (i, &m) = chunk
            .iter()
            .enumerate()
            .fold((0, &f64::NEG_INFINITY), |best, (i, v)| if *v > *best.1 { (i, v) } else { best });
        b.maxima.push(m);
        b.index.push(k * size + i);
        b.counts.push(size);
        b.labels.push(k.to_string());
    }
    Ok(b)
}

/// Which GEV prior to use (as [`crate::PriorSpec`], with a location).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GevPriorSpec {
    /// Normal priors centred on the MLE with sds `scale ×` its standard errors (σ's truncated
    /// to `σ > 0`).
    MleInformed {
        /// Multiplier of the standard errors (`--prior-scale`).
        scale: f64,
    },
    /// User-given Normal priors `[mean, sd]` for μ, σ (truncated to `σ > 0`) and ξ.
    Normal {
        /// μ's mean and sd.
        mu: [f64; 2],
        /// σ's mean and sd.
        sigma: [f64; 2],
        /// ξ's mean and sd.
        xi: [f64; 2],
    },
    /// `π ∝ 1` on `σ > 0`, `ξ > −0.999`.
    Flat,
}

/// The GEV prior actually used. Every prior is restricted to `ξ > −0.999`, the range the MLE
/// searches: below −1 the GEV likelihood is unbounded.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GevPrior {
    /// `mle-informed`, `normal` or `flat`.
    pub kind: String,
    /// μ's prior mean (`null` for flat).
    pub mu_mean: Option<f64>,
    /// μ's prior sd.
    pub mu_sd: Option<f64>,
    /// σ's prior mean (before truncation to σ > 0).
    pub sigma_mean: Option<f64>,
    /// σ's prior sd.
    pub sigma_sd: Option<f64>,
    /// ξ's prior mean.
    pub xi_mean: Option<f64>,
    /// ξ's prior sd.
    pub xi_sd: Option<f64>,
}

impl GevPrior {
    /// Resolve a spec against the MLE; errors name the option.
    pub fn resolve(spec: &GevPriorSpec, mle: &GevMle) -> Result<GevPrior, EvtError> {
        let check = EvtError::check_number;
        let normal = |kind: &str, m: [f64; 3], s: [f64; 3]| GevPrior {
            kind: kind.into(),
            mu_mean: Some(m[0]),
            mu_sd: Some(s[0]),
            sigma_mean: Some(m[1]),
            sigma_sd: Some(s[1]),
            xi_mean: Some(m[2]),
            xi_sd: Some(s[2]),
        };
        match *spec {
            GevPriorSpec::MleInformed { scale } => {
                check(Param::PriorScale, scale, true)?;
                let se = [mle.se_mu, mle.se_sigma, mle.se_xi];
                if !se.iter().all(|v| v.is_finite() && *v > 0.0) {
                    return Err(EvtError::NoConvergence {
                        what: "the GEV MLE's standard errors for the MLE-informed prior \
                               (observed information not positive definite)"
                            .into(),
                    });
                }
                Ok(normal("mle-informed", mle.params(), se.map(|v| v * scale)))
            }
            GevPriorSpec::Normal { mu, sigma, xi } => Ok(normal(
                "normal",
                [
                    check(Param::PriorMuMean, mu[0], false)?,
                    check(Param::PriorSigmaMean, sigma[0], false)?,
                    check(Param::PriorXiMean, xi[0], false)?,
                ],
                [
                    check(Param::PriorMuSd, mu[1], true)?,
                    check(Param::PriorSigmaSd, sigma[1], true)?,
                    check(Param::PriorXiSd, xi[1], true)?,
                ],
            )),
            GevPriorSpec::Flat => Ok(GevPrior {
                kind: "flat".into(),
                mu_mean: None,
                mu_sd: None,
                sigma_mean: None,
                sigma_sd: None,
                xi_mean: None,
                xi_sd: None,
            }),
        }
    }

    /// Log prior density up to a constant (−∞ outside `σ > 0`, `ξ > −0.999`).
    #[inline]
    pub fn log_density(&self, p: &[f64; 3]) -> f64 {
        if !(p[1] > 0.0 && p[2] > XI_MIN) {
            return f64::NEG_INFINITY;
        }
        let term = |v: f64, m: Option<f64>, s: Option<f64>| match (m, s) {
            (Some(m), Some(s)) => -0.5 * ((v - m) / s).powi(2),
            _ => 0.0,
        };
        term(p[0], self.mu_mean, self.mu_sd)
            + term(p[1], self.sigma_mean, self.sigma_sd)
            + term(p[2], self.xi_mean, self.xi_sd)
    }
}

/// The GEV posterior with its diagnostics (names as in the POT [`crate::Posterior`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GevPosterior {
    /// μ.
    pub mu: Summary,
    /// σ.
    pub sigma: Summary,
    /// ξ.
    pub xi: Summary,
    /// Rank-normalised split-R̂ of μ.
    pub rhat_mu: f64,
    /// R̂ of σ.
    pub rhat_sigma: f64,
    /// R̂ of ξ.
    pub rhat_xi: f64,
    /// Bulk ESS of μ.
    pub ess_mu: f64,
    /// Bulk ESS of σ.
    pub ess_sigma: f64,
    /// Bulk ESS of ξ.
    pub ess_xi: f64,
    /// Tail ESS of μ.
    pub ess_tail_mu: f64,
    /// Tail ESS of σ.
    pub ess_tail_sigma: f64,
    /// Tail ESS of ξ.
    pub ess_tail_xi: f64,
    /// Monte-Carlo standard error of μ's posterior mean.
    pub mcse_mu: f64,
    /// MCSE of σ's mean.
    pub mcse_sigma: f64,
    /// MCSE of ξ's mean.
    pub mcse_xi: f64,
    /// Acceptance rate of μ updates per chain (after burn-in).
    pub acceptance_mu: Vec<f64>,
    /// Acceptance of σ updates.
    pub acceptance_sigma: Vec<f64>,
    /// Acceptance of ξ updates.
    pub acceptance_xi: Vec<f64>,
    /// `P(ξ < 0 | data)`.
    pub p_xi_negative: f64,
    /// Kept draws over all chains.
    pub draws: usize,
}

/// Stage 3: KS and AD of the maxima against the fitted GEV, with parametric-bootstrap p-values
/// when `bootstrap > 0` (each replicate refitted by ML, on its own stream of `seed`, in
/// parallel: the p-values do not depend on the thread count), and the QQ/PP data.
pub fn gev_gof(
    maxima: &[f64],
    mle: &GevMle,
    bootstrap: usize,
    seed: u64,
) -> (GofTest, GofTest, Vec<QqPoint>) {
    let mut s = maxima.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    let [m, sg, k] = mle.params();
    let ks_stat = gof::ks_sorted_cdf(&s, &|x| gev::cdf(x, m, sg, k));
    let ad_stat =
        gof::ad_sorted_cdf(&s, &|x| gev::cdf(x, m, sg, k), &|x| gev::survival(x, m, sg, k));
    let (ks_b, ad_b) = if bootstrap > 0 {
        let res: Vec<Option<(bool, bool)>> = (0..bootstrap as u64)
            .into_par_iter()
            .map(|r| {
                use rand::{RngExt, SeedableRng};
                let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed ^ 0xB007_6E70);
                rng.set_stream(r);
                let mut x: Vec<f64> = (0..s.len())
                    .map(|_| gev::quantile(rng.random::<f64>().max(f64::MIN_POSITIVE), m, sg, k))
                    .collect();
                let f = crate::gev_mle::fit_gev_point(&x).ok()?;
                x.sort_unstable_by(f64::total_cmp);
                let ks = gof::ks_sorted_cdf(&x, &|v| gev::cdf(v, f[0], f[1], f[2]));
                let ad = gof::ad_sorted_cdf(&x, &|v| gev::cdf(v, f[0], f[1], f[2]), &|v| {
                    gev::survival(v, f[0], f[1], f[2])
                });
                Some((ks >= ks_stat, ad >= ad_stat))
            })
            .collect();
        let used = res.iter().flatten().count();
        let ks_ge = res.iter().flatten().filter(|r| r.0).count();
        let ad_ge = res.iter().flatten().filter(|r| r.1).count();
        let p = |c: usize| (1 + c) as f64 / (used + 1) as f64;
        (Some(p(ks_ge)), Some(p(ad_ge)))
    } else {
        (None, None)
    };
    let ks = GofTest {
        statistic: ks_stat,
        p_value: Some(gof::ks_p_value(ks_stat, s.len())),
        p_value_bootstrap: ks_b,
        bootstrap,
    };
    let ad = GofTest { statistic: ad_stat, p_value: None, p_value_bootstrap: ad_b, bootstrap };
    let n = s.len() as f64;
    let qq = s
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let p = (i as f64 + 1.0) / (n + 1.0);
            QqPoint {
                p,
                empirical: v,
                model: gev::quantile(p, m, sg, k),
                model_cdf: gev::cdf(v, m, sg, k),
            }
        })
        .collect();
    (ks, ad, qq)
}

/// The outcome of [`gev_posterior`].
#[derive(Debug, Clone, PartialEq)]
pub struct GevSamples {
    /// The prior used.
    pub prior: GevPrior,
    /// Summaries and diagnostics.
    pub posterior: GevPosterior,
    /// The chains (`draws` = `[μ, σ, ξ]`).
    pub chains: Vec<ChainK<3>>,
    /// R̂/ESS warnings.
    pub warnings: Vec<String>,
}

/// Stage 4: the posterior of `(μ, σ, ξ)` by the crate's sampler (joint random-walk proposals
/// shaped by the MLE covariance, see [`sample_target`]; chains from the MLE, one ChaCha8 stream
/// per chain), with the same diagnostics and warnings as
/// the POT posterior.
pub fn gev_posterior(
    maxima: &[f64],
    mle: &GevMle,
    spec: &GevPriorSpec,
    mcmc: &McmcOptions,
) -> Result<GevSamples, EvtError> {
    mcmc.validate()?;
    let prior = GevPrior::resolve(spec, mle)?;
    let target = |p: &[f64; 3]| {
        let lp = prior.log_density(p);
        if !lp.is_finite() {
            return f64::NEG_INFINITY;
        }
        lp + gev::log_likelihood(maxima, p[0], p[1], p[2])
    };
    let ok = |v: f64| v.is_finite() && v > 0.0;
    let se = [
        if ok(mle.se_mu) { mle.se_mu } else { 0.1 * mle.sigma },
        if ok(mle.se_sigma) { mle.se_sigma } else { 0.1 * mle.sigma },
        if ok(mle.se_xi) { mle.se_xi } else { 0.1 },
    ];
    let fallback = match (prior.mu_mean, prior.sigma_mean, prior.xi_mean) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    // μ, σ and ξ are strongly correlated: joint proposals shaped by the MLE's covariance
    // (one likelihood per iteration); coordinate-wise updates when it is not available.
    let joint = crate::mcmc::cholesky(&mle.cov);
    let chains = sample_target(&target, mle.params(), se, fallback, joint, mcmc).map_err(|_| {
        let text = format!(
            "the posterior is zero at the MLE (μ = {}, σ = {}, ξ = {}) and at the prior mean: the \
             prior ({}) does not overlap the likelihood; check ",
            mle.mu, mle.sigma, mle.xi, prior.kind
        );
        let params = [
            Param::PriorMuMean,
            Param::PriorMuSd,
            Param::PriorSigmaMean,
            Param::PriorSigmaSd,
            Param::PriorXiMean,
            Param::PriorXiSd,
            Param::PriorScale,
        ];
        EvtError::invalid(Param::Prior, Reason::listing(text, &params))
    })?;
    let refs = |k: usize| chains.iter().map(|c| c.draws[k].as_slice()).collect::<Vec<_>>();
    let all = |k: usize| chains.iter().flat_map(|c| c.draws[k].iter().cloned()).collect::<Vec<_>>();
    let d: Vec<_> = (0..3).into_par_iter().map(|k| diagnose(&refs(k))).collect();
    let (am, as_, ax) = (all(0), all(1), all(2));
    let mut warnings = Vec::new();
    for (name, di) in [("μ", &d[0]), ("σ", &d[1]), ("ξ", &d[2])] {
        diagnostic_warnings(name, di, &mut warnings);
    }
    let acc = |k: usize| chains.iter().map(|c| c.acceptance[k]).collect::<Vec<_>>();
    let posterior = GevPosterior {
        mu: Summary::of(&am),
        sigma: Summary::of(&as_),
        xi: Summary::of(&ax),
        rhat_mu: d[0].rhat,
        rhat_sigma: d[1].rhat,
        rhat_xi: d[2].rhat,
        ess_mu: d[0].ess_bulk,
        ess_sigma: d[1].ess_bulk,
        ess_xi: d[2].ess_bulk,
        ess_tail_mu: d[0].ess_tail,
        ess_tail_sigma: d[1].ess_tail,
        ess_tail_xi: d[2].ess_tail,
        mcse_mu: d[0].mcse_mean,
        mcse_sigma: d[1].mcse_mean,
        mcse_xi: d[2].mcse_mean,
        acceptance_mu: acc(0),
        acceptance_sigma: acc(1),
        acceptance_xi: acc(2),
        p_xi_negative: ax.iter().filter(|&&k| k < 0.0).count() as f64 / ax.len() as f64,
        draws: ax.len(),
    };
    Ok(GevSamples { prior, posterior, chains, warnings })
}

/// One GEV return level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GevReturnLevel {
    /// `T`, in periods (`period_unit`).
    pub period: f64,
    /// The same period in blocks, `T·(blocks per period)`.
    pub blocks: f64,
    /// `μ + σ/ξ((−ln(1 − 1/T_b))^(−ξ) − 1)` at the MLE.
    pub mle: f64,
    /// 95 % delta-method interval.
    pub mle_ci: [f64; 2],
    /// 95 % profile-likelihood interval (`null` where unbounded in the searched range).
    pub mle_ci_profile: [Option<f64>; 2],
    /// Posterior of the level.
    pub posterior: Summary,
}

/// Stage 5: return levels for `periods` (each `T·per_period > 1` blocks) with delta, profile
/// and posterior intervals. `draws` are posterior `(μ, σ, ξ)` draws (may be empty: then the
/// posterior summaries are NaN).
pub fn gev_return_levels(
    maxima: &[f64],
    mle: &GevMle,
    draws: &[[f64; 3]],
    periods: &[f64],
    per_period: f64,
) -> Result<Vec<GevReturnLevel>, EvtError> {
    check_bm_periods(periods, per_period)?;
    let profiles = level_profiles(maxima, mle, periods, per_period)?;
    Ok(levels_with(mle, draws, periods, per_period, &profiles))
}

/// The profile intervals of the levels (the costly, draw-independent part of the levels).
fn level_profiles(
    maxima: &[f64],
    mle: &GevMle,
    periods: &[f64],
    per_period: f64,
) -> Result<Vec<[Option<f64>; 2]>, EvtError> {
    periods
        .par_iter()
        .map(|&t| profile_ci_return_level(maxima, mle, t * per_period, 0.95))
        .collect()
}

fn levels_with(
    mle: &GevMle,
    draws: &[[f64; 3]],
    periods: &[f64],
    per_period: f64,
    profiles: &[[Option<f64>; 2]],
) -> Vec<GevReturnLevel> {
    let z = normal_quantile(0.975);
    periods
        .par_iter()
        .zip(profiles)
        .map(|(&t, prof)| {
            let tb = t * per_period;
            let x = gev::return_level(mle.mu, mle.sigma, mle.xi, tb);
            let half = z * return_level_se(mle, tb);
            let l = return_period_l(tb);
            let post: Vec<f64> = draws.iter().map(|d| d[0] + d[1] * expm1_over(d[2], l)).collect();
            let posterior = if post.is_empty() {
                Summary {
                    mean: f64::NAN,
                    sd: f64::NAN,
                    q025: f64::NAN,
                    q50: f64::NAN,
                    q975: f64::NAN,
                }
            } else {
                Summary::of(&post)
            };
            GevReturnLevel {
                period: t,
                blocks: tb,
                mle: x,
                mle_ci: [x - half, x + half],
                mle_ci_profile: *prof,
                posterior,
            }
        })
        .collect()
}

/// Check return periods for block maxima: finite, `> 0`, and more than one block each.
pub fn check_bm_periods(periods: &[f64], per_period: f64) -> Result<(), EvtError> {
    if !(per_period.is_finite() && per_period > 0.0) {
        return Err(EvtError::invalid(
            Param::PerPeriod,
            format!("{per_period} is not a positive number"),
        ));
    }
    if periods.is_empty() {
        return Err(EvtError::invalid(Param::Periods, "no period given"));
    }
    for &t in periods {
        if !(t.is_finite() && t > 0.0 && t * per_period > 1.0) {
            return Err(EvtError::invalid(
                Param::Periods,
                format!(
                    "{t} is not a period of more than one block ({per_period} block(s) per \
                     period)"
                ),
            ));
        }
    }
    Ok(())
}

/// The GEV upper end point `μ − σ/ξ` (ξ < 0): MLE and posterior.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GevUpperBound {
    /// At the MLE; `null` for `ξ̂ ≥ 0`.
    pub mle: Option<f64>,
    /// Posterior mean; `null` unless every draw has `ξ < 0`.
    pub posterior_mean: Option<f64>,
    /// Posterior median (`null` when `P(ξ < 0) ≤ 0.5`).
    pub posterior_median: Option<f64>,
    /// 2.5 % posterior quantile.
    pub posterior_q025: Option<f64>,
    /// 97.5 % posterior quantile (`null` when `P(ξ < 0) < 0.975`).
    pub posterior_q975: Option<f64>,
    /// `P(ξ < 0 | data)`.
    pub p_xi_negative: f64,
}

/// Stage 5b: the upper end point; draws with `ξ ≥ 0` count as +∞.
pub fn bm_upper_bound(mle: &GevMle, draws: &[[f64; 3]]) -> GevUpperBound {
    let mut ends: Vec<f64> =
        draws.iter().map(|d| gev::upper_end(d[0], d[1], d[2]).unwrap_or(f64::INFINITY)).collect();
    ends.sort_unstable_by(f64::total_cmp);
    let p_neg = if draws.is_empty() {
        f64::NAN
    } else {
        draws.iter().filter(|d| d[2] < 0.0).count() as f64 / draws.len() as f64
    };
    let q = |p: f64| Some(quantile_sorted(&ends, p)).filter(|v| v.is_finite());
    GevUpperBound {
        mle: gev::upper_end(mle.mu, mle.sigma, mle.xi),
        posterior_mean: (p_neg == 1.0).then(|| ends.iter().sum::<f64>() / ends.len() as f64),
        posterior_median: q(0.5),
        posterior_q025: q(0.025),
        posterior_q975: q(0.975),
        p_xi_negative: p_neg,
    }
}

/// Options of [`fit_bm`]. `Default` is `daf fit --method bm`'s defaults; change fields with the
/// setters (`BmOptions::default().periods(vec![50.0])`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BmOptions {
    /// The prior (default MLE-informed, scale 1).
    pub prior: GevPriorSpec,
    /// MCMC settings.
    pub mcmc: McmcOptions,
    /// Return periods `T` (default 10, 25, 50, 100).
    pub periods: Vec<f64>,
    /// Blocks per period (default 1: periods in blocks; with annual blocks, years).
    pub per_period: f64,
    /// The unit of the periods, for the output (`"blocks"`, `"years"`).
    pub period_unit: String,
    /// Parametric-bootstrap replicates for the KS/AD p-values (default 0: off).
    pub bootstrap: usize,
}

crate::error::setters!(BmOptions {
    prior: GevPriorSpec,
    mcmc: McmcOptions,
    periods: Vec<f64>,
    per_period: f64,
    period_unit: String,
    bootstrap: usize,
});

impl Default for BmOptions {
    fn default() -> Self {
        BmOptions {
            prior: GevPriorSpec::MleInformed { scale: 1.0 },
            mcmc: McmcOptions::default(),
            periods: vec![10.0, 25.0, 50.0, 100.0],
            per_period: 1.0,
            period_unit: "blocks".into(),
            bootstrap: 0,
        }
    }
}

impl BmOptions {
    /// Check every option that does not depend on the data (before any blocks are formed).
    pub fn validate(&self) -> Result<(), EvtError> {
        self.mcmc.validate()?;
        check_period_values_any(&self.periods)?;
        if !(self.per_period.is_finite() && self.per_period > 0.0) {
            return Err(EvtError::invalid(
                Param::PerPeriod,
                format!("{} is not a positive number", self.per_period),
            ));
        }
        if let GevPriorSpec::MleInformed { scale } = self.prior {
            EvtError::check_number(Param::PriorScale, scale, true)?;
        }
        Ok(())
    }
}

/// Periods must be finite and positive (whether a period is more than a block depends on the
/// blocks per period).
fn check_period_values_any(periods: &[f64]) -> Result<(), EvtError> {
    if periods.is_empty() {
        return check_period_values(periods);
    }
    for &t in periods {
        if !(t.is_finite() && t > 0.0) {
            return Err(EvtError::invalid(Param::Periods, format!("{t} is not a positive number")));
        }
    }
    Ok(())
}

/// The result of [`fit_bm`]. Serialises to the JSON of `daf fit --method bm --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BmFit {
    /// `"bm"`.
    pub method: &'static str,
    /// Number of observations.
    pub n: usize,
    /// Number of blocks (maxima fitted).
    pub n_blocks: usize,
    /// How the blocks were formed.
    pub block_rule: String,
    /// Observations left out (a trailing incomplete block).
    pub dropped: usize,
    /// Blocks per period.
    pub per_period: f64,
    /// Unit of `period`.
    pub period_unit: String,
    /// The return-level formula in words.
    pub formula: String,
    /// Maximum likelihood.
    pub mle: GevMle,
    /// Kolmogorov–Smirnov test of the MLE fit.
    pub ks: GofTest,
    /// Anderson–Darling test.
    pub ad: GofTest,
    /// The prior used.
    pub prior: GevPrior,
    /// The posterior.
    pub posterior: GevPosterior,
    /// Return levels.
    pub return_levels: Vec<GevReturnLevel>,
    /// Upper end point.
    pub upper_bound: GevUpperBound,
    /// The block maxima with their labels.
    pub blocks: Vec<BlockRow>,
    /// QQ/PP data against the MLE fit.
    pub qq: Vec<QqPoint>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// The time index, when the caller had one (absent otherwise; [`fit_bm`] leaves it
    /// `None`: blocks carry no times).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<crate::time::Coverage>,
    /// The kept draws per chain (`[μ, σ, ξ]`; not serialised, `--out` writes `chains.csv`).
    #[serde(skip)]
    pub chains: Vec<ChainK<3>>,
}

/// One block in [`BmFit::blocks`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlockRow {
    /// Its label.
    pub label: String,
    /// Observations in it.
    pub count: usize,
    /// Its maximum.
    pub maximum: f64,
}

impl BmFit {
    /// All kept draws `(μ, σ, ξ)`, chains in order.
    pub fn draws(&self) -> Vec<[f64; 3]> {
        all_draws(&self.chains)
    }
}

fn all_draws(chains: &[ChainK<3>]) -> Vec<[f64; 3]> {
    chains
        .iter()
        .flat_map(|c| {
            (0..c.draws[0].len()).map(move |i| [c.draws[0][i], c.draws[1][i], c.draws[2][i]])
        })
        .collect()
}

/// The label of the GEV return level.
pub const BM_FORMULA: &str = "GEV: x_T = μ + σ/ξ((−ln(1 − 1/T_b))^(−ξ) − 1), T_b = T × blocks \
     per period: one block maximum exceeds it with probability 1/T_b";

/// Run the whole block-maxima analysis of `blocks`. Deterministic: the same blocks and options
/// give the same result on any number of threads.
pub fn fit_bm(blocks: &Blocks, opts: &BmOptions) -> Result<BmFit, EvtError> {
    opts.validate()?;
    let x = &blocks.maxima;
    if x.len() < MIN_BLOCKS {
        return Err(EvtError::invalid(
            Param::Blocks,
            format!(
                "{} blocks ({}); at least {MIN_BLOCKS} are needed (use smaller blocks)",
                x.len(),
                blocks.rule
            ),
        ));
    }
    check_bm_periods(&opts.periods, opts.per_period)?;
    let mle = fit_gev_mle(x)?;
    let mut warnings = Vec::new();
    if mle.se_method != SeMethod::ObservedInformation {
        warnings.push(format!(
            "GEV MLE: standard errors {}; delta intervals are not available",
            mle.se_method
        ));
    }
    if mle.xi < -0.5 {
        warnings.push(format!(
            "ξ̂ = {:.3} < −0.5: the MLE is not regular there (Smith 1985); standard errors and \
             delta intervals are unreliable",
            mle.xi
        ));
    }
    // The sampler, the goodness of fit and the levels' profile intervals are independent.
    let (((ks, ad, qq), profiles), samples) = rayon::join(
        || {
            rayon::join(
                || gev_gof(x, &mle, opts.bootstrap, opts.mcmc.seed),
                || level_profiles(x, &mle, &opts.periods, opts.per_period),
            )
        },
        || gev_posterior(x, &mle, &opts.prior, &opts.mcmc),
    );
    let samples = samples?;
    warnings.extend(samples.warnings.iter().cloned());
    let draws = all_draws(&samples.chains);
    let return_levels = levels_with(&mle, &draws, &opts.periods, opts.per_period, &profiles?);
    let upper_bound = bm_upper_bound(&mle, &draws);
    let rows = (0..x.len())
        .map(|i| BlockRow {
            label: blocks.labels[i].clone(),
            count: blocks.counts[i],
            maximum: x[i],
        })
        .collect();
    Ok(BmFit {
        method: "bm",
        n: blocks.n,
        n_blocks: x.len(),
        block_rule: blocks.rule.clone(),
        dropped: blocks.dropped,
        per_period: opts.per_period,
        period_unit: opts.period_unit.clone(),
        formula: BM_FORMULA.into(),
        mle,
        ks,
        ad,
        prior: samples.prior,
        posterior: samples.posterior,
        return_levels,
        upper_bound,
        blocks: rows,
        qq,
        warnings,
        time: None,
        chains: samples.chains,
    })
}
