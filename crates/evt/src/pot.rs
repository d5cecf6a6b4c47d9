//! The whole peaks-over-threshold analysis of one data set: threshold, MLE, goodness of fit,
//! Bayesian updating, return levels, GEV and upper bound, as one serialisable result.

use rayon::prelude::*;
use serde::Serialize;

use crate::decluster::{
    DeclusterInfo, RunLength, exceedance_indices, extremal_index_intervals, runs_decluster,
};
use crate::diagnostics::diagnose;
use crate::error::{EvtError, Param};
use crate::gof::{self, GofTest, QqPoint};
use crate::gpd::expm1_over;
use crate::levels::{
    GEV_MAP_FORMULA, GevParams, POT_FORMULA, check_periods, gev_from_gpd, gev_return_level,
    gpd_upper_bound, h_and_dh, pot_return_level,
};
use crate::mcmc::{Chain, McmcOptions, StartInfo, sample};
use crate::mle::SeMethod;
use crate::mle::{GpdMle, fit_gpd_mle, profile_ci_return_level, sd_of_pair};
use crate::prior::{Prior, PriorSpec};
use crate::special::normal_quantile;
use crate::threshold::{
    AutoThreshold, MrlRow, StabilityRow, ThresholdSpec, auto_threshold_with, exceedances,
    mean_residual_life, parameter_stability, quantile_sorted, threshold_grid,
};

/// R̂ above this draws a warning (Vehtari et al. 2021).
pub const RHAT_WARN: f64 = 1.01;
/// Bulk or tail ESS below this draws a warning (Vehtari et al. 2021).
pub const ESS_WARN: f64 = 400.0;

/// Options of a POT analysis. `Default` is `daf fit`'s defaults; change fields with the
/// setters (`PotOptions::default().threshold(ThresholdSpec::Quantile(0.8))`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PotOptions {
    /// The threshold rule (default [`ThresholdSpec::Auto`]).
    pub threshold: ThresholdSpec,
    /// Fewest exceedances accepted (default 20); fewer is an error.
    pub min_exceedances: usize,
    /// The prior (default MLE-informed, scale 1).
    pub prior: PriorSpec,
    /// MCMC settings.
    pub mcmc: McmcOptions,
    /// Return periods `T` (default 25, 50, 75, 100).
    pub periods: Vec<f64>,
    /// Observations per period `M` (default 1, the paper's convention).
    pub per_period: f64,
    /// Parametric-bootstrap replicates for the KS/AD p-values (default 0: off).
    pub bootstrap: usize,
    /// Points of the MRL and stability grids (default 50).
    pub mrl_points: usize,
    /// Runs declustering (default none): the GPD is fitted to cluster maxima and the return
    /// levels use `λ_u θ̂` (see [`crate::decluster`]). Needs the data in time order.
    pub decluster: Option<RunLength>,
}

crate::error::setters!(PotOptions {
    threshold: ThresholdSpec,
    min_exceedances: usize,
    prior: PriorSpec,
    mcmc: McmcOptions,
    periods: Vec<f64>,
    per_period: f64,
    bootstrap: usize,
    mrl_points: usize,
    decluster: Option<RunLength>,
});

impl Default for PotOptions {
    fn default() -> Self {
        PotOptions {
            threshold: ThresholdSpec::Auto,
            min_exceedances: 20,
            prior: PriorSpec::default(),
            mcmc: McmcOptions::default(),
            periods: vec![25.0, 50.0, 75.0, 100.0],
            per_period: 1.0,
            bootstrap: 0,
            mrl_points: 50,
            decluster: None,
        }
    }
}

/// Posterior summary of one quantity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
    /// 2.5 % quantile.
    pub q025: f64,
    /// Median.
    pub q50: f64,
    /// 97.5 % quantile.
    pub q975: f64,
}

impl Summary {
    /// Summarise draws (quantiles by linear interpolation, type 7).
    pub fn of(draws: &[f64]) -> Summary {
        let mean = crate::diagnostics::mean(draws);
        let sd = crate::diagnostics::var(draws).sqrt();
        let mut s = draws.to_vec();
        let [q025, q50, q975] = quantiles_select(&mut s, [0.025, 0.5, 0.975]);
        Summary { mean, sd, q025, q50, q975 }
    }
}

/// [`quantile_select`] at several increasing `p`, each selection made in the part of `v` the
/// one before left above its order statistic (the same order statistics, so the same values,
/// for less work). `v` is reordered; NaN when it is empty.
pub fn quantiles_select<const K: usize>(v: &mut [f64], ps: [f64; K]) -> [f64; K] {
    let mut out = [f64::NAN; K];
    if v.is_empty() {
        return out;
    }
    debug_assert!(ps.windows(2).all(|w| w[0] <= w[1]), "increasing p");
    // Every element before `start` is at most every element from it on.
    let mut start = 0;
    for (o, &p) in out.iter_mut().zip(&ps) {
        let h = (v.len() - 1) as f64 * p;
        let i = h.floor() as usize;
        if i >= start {
            v[start..].select_nth_unstable_by(i - start, f64::total_cmp);
            start = i;
        }
        let lo = v[i];
        let hi = v[i + 1..].iter().cloned().min_by(f64::total_cmp).unwrap_or(lo);
        *o = crate::threshold::type7(lo, hi, h - i as f64);
    }
    out
}

/// The type-7 quantile of unsorted data by selection, O(n) rather than a sort (the summaries run
/// over every kept draw, ten times per fit). `v` is reordered; NaN when it is empty.
pub fn quantile_select(v: &mut [f64], p: f64) -> f64 {
    quantiles_select(v, [p])[0]
}

/// The posterior of `(σ, ξ)` with its diagnostics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Posterior {
    /// σ.
    pub sigma: Summary,
    /// ξ.
    pub xi: Summary,
    /// Rank-normalised split-R̂ of σ.
    pub rhat_sigma: f64,
    /// Rank-normalised split-R̂ of ξ.
    pub rhat_xi: f64,
    /// Bulk ESS of σ.
    pub ess_sigma: f64,
    /// Bulk ESS of ξ.
    pub ess_xi: f64,
    /// Tail ESS of σ.
    pub ess_tail_sigma: f64,
    /// Tail ESS of ξ.
    pub ess_tail_xi: f64,
    /// Monte-Carlo standard error of σ's posterior mean.
    pub mcse_sigma: f64,
    /// Monte-Carlo standard error of ξ's posterior mean.
    pub mcse_xi: f64,
    /// Acceptance rate of σ updates per chain (after burn-in).
    pub acceptance_sigma: Vec<f64>,
    /// Acceptance rate of ξ updates per chain.
    pub acceptance_xi: Vec<f64>,
    /// `P(ξ < 0 | data)`.
    pub p_xi_negative: f64,
    /// Number of kept draws over all chains.
    pub draws: usize,
}

/// The GEV form of one return level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GevLevel {
    /// At the MLE.
    pub mle: f64,
    /// Posterior of the level.
    pub posterior: Summary,
}

/// One return level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReturnLevel {
    /// `T`, in periods.
    pub period: f64,
    /// Observations in `T` periods, `m = T·M`.
    pub m: f64,
    /// Expected exceedances of the threshold in `m` observations, `m·λ_u`.
    pub expected_exceedances: f64,
    /// POT form `u + σ/ξ((mλ_u)^ξ − 1)` at the MLE.
    pub mle: f64,
    /// 95 % delta-method interval (λ_u held fixed).
    pub mle_ci: [f64; 2],
    /// 95 % profile-likelihood interval (λ_u held fixed); `null` where unbounded.
    pub mle_ci_profile: [Option<f64>; 2],
    /// Posterior of the POT level.
    pub posterior: Summary,
    /// The GEV form `μ + σ_G/ξ((−ln(1 − 1/T))^(−ξ) − 1)` (see [`GEV_MAP_FORMULA`]).
    pub gev: GevLevel,
}

/// The upper end point of the distribution (ξ < 0).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UpperBound {
    /// `u − σ̂/ξ̂` if `ξ̂ < 0`, else `null`. The GEV map has the same end point.
    pub mle: Option<f64>,
    /// Posterior mean; `null` unless every draw has `ξ < 0`. Unstable as ξ nears 0 from below.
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

/// The labels of the two return-level formulas.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Formulas {
    /// `return_levels[].mle` and `.posterior`.
    pub pot: String,
    /// `return_levels[].gev`.
    pub gev: String,
}

impl Default for Formulas {
    fn default() -> Self {
        Formulas { pot: POT_FORMULA.into(), gev: GEV_MAP_FORMULA.into() }
    }
}

/// The result of [`fit_pot`]. Serialises to the JSON of `daf fit --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PotFit {
    /// The threshold `u`.
    pub threshold: f64,
    /// How `u` was chosen (`value`, `quantile 0.85`, `auto: ForwardStop …`).
    pub threshold_rule: String,
    /// Details of the automatic choice, when used.
    pub auto_threshold: Option<AutoThreshold>,
    /// Number of observations `N`.
    pub n: usize,
    /// Number of exceedances `n_u`.
    pub n_exceed: usize,
    /// Exceedance rate `λ_u = n_u/N`.
    pub rate: f64,
    /// Observations per period `M`.
    pub per_period: f64,
    /// The period convention in words.
    pub period_convention: String,
    /// Which formula gives which level in `return_levels`.
    pub formulas: Formulas,
    /// Maximum likelihood.
    pub mle: GpdMle,
    /// Kolmogorov–Smirnov test of the MLE fit.
    pub ks: GofTest,
    /// Anderson–Darling test of the MLE fit.
    pub ad: GofTest,
    /// The prior used.
    pub prior: Prior,
    /// The posterior.
    pub posterior: Posterior,
    /// Return levels.
    pub return_levels: Vec<ReturnLevel>,
    /// GEV of the per-period maximum from the Poisson–GPD map at the MLE.
    pub gev: GevParams,
    /// Upper end point.
    pub upper_bound: UpperBound,
    /// Mean residual life table.
    pub mrl: Vec<MrlRow>,
    /// Parameter-stability table.
    pub stability: Vec<StabilityRow>,
    /// Exceedances `x − u`, ascending.
    pub exceedances: Vec<f64>,
    /// QQ/PP data against the MLE fit.
    pub qq: Vec<QqPoint>,
    /// Warnings (R̂, ESS, irregular MLE); the CLI prints them to stderr.
    pub warnings: Vec<String>,
    /// Declustering, when asked for (absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decluster: Option<DeclusterInfo>,
    /// The time index, when given (absent otherwise): periods are then years.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<crate::time::Coverage>,
    /// The kept draws per chain (not serialised: `daf fit --out` writes `chains.csv`).
    #[serde(skip)]
    pub chains: Vec<Chain>,
    /// The rate the return levels use: `λ_u`, times θ̂ when declustered.
    #[serde(skip)]
    pub level_rate: f64,
}

impl PotFit {
    /// All kept draws `(σ, ξ)`, chains in order.
    pub fn draws(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.chains.iter().flat_map(|c| c.sigma.iter().cloned().zip(c.xi.iter().cloned()))
    }

    /// Posterior draws of the POT return level for `period` periods.
    pub fn return_level_draws(&self, period: f64) -> Vec<f64> {
        let ml = period * self.per_period * self.level_rate;
        self.draws().map(|(s, k)| pot_return_level(self.threshold, s, k, ml)).collect()
    }

    /// Posterior draws of the GEV return level for `period` periods.
    pub fn gev_return_level_draws(&self, period: f64) -> Vec<f64> {
        self.draws()
            .map(|(s, k)| {
                let g = gev_from_gpd(self.threshold, s, k, self.level_rate, self.per_period);
                gev_return_level(&g, period)
            })
            .collect()
    }
}

/// Warnings for one parameter's diagnostics: R̂ above [`RHAT_WARN`], bulk or tail ESS below
/// [`ESS_WARN`] (shared by the POT and block-maxima posteriors).
pub(crate) fn diagnostic_warnings(
    name: &str,
    d: &crate::diagnostics::Diagnostics,
    warnings: &mut Vec<String>,
) {
    if d.rhat.is_nan() || d.rhat > RHAT_WARN {
        warnings.push(format!(
            "R̂ of {name} = {:.4} > {RHAT_WARN}: chains have not mixed; run longer",
            d.rhat
        ));
    }
    if d.ess_bulk.is_nan() || d.ess_tail.is_nan() || d.ess_bulk.min(d.ess_tail) < ESS_WARN {
        warnings.push(format!(
            "ESS of {name} (bulk {:.0}, tail {:.0}) < {ESS_WARN}: posterior summaries are noisy; \
             run longer",
            d.ess_bulk, d.ess_tail
        ));
    }
}

/// Check data: finite values, enough of them.
fn check_data(data: &[f64]) -> Result<(), EvtError> {
    if let Some((i, &v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EvtError::InvalidData { index: i, value: v });
    }
    if data.len() < 3 {
        return Err(EvtError::invalid(
            Param::Data,
            format!("{} values; at least 3 are needed", data.len()),
        ));
    }
    Ok(())
}

/// Run the whole POT analysis of `data`. Deterministic: the same data and options give the same
/// result on any number of threads.
///
/// It composes the public stages, which a caller can run alone (e.g. the MLE and its levels
/// without MCMC): [`select_threshold`], [`pot_mle`] (with [`mle_warnings`]), [`pot_gof`],
/// [`pot_posterior`], [`pot_mle_levels`] / [`pot_levels`] and [`pot_upper_bound`].
pub fn fit_pot(data: &[f64], opts: &PotOptions) -> Result<PotFit, EvtError> {
    fit_pot_series(data, None, opts)
}

/// [`fit_pot`] of a series in time order with an optional time index (seconds, increasing):
/// with `times`, `per_period` is replaced by the observations per year of record actually
/// covered (gaps left out), so periods are in years, and a duration run length can be used.
pub fn fit_pot_series(
    data: &[f64],
    times: Option<&[f64]>,
    opts: &PotOptions,
) -> Result<PotFit, EvtError> {
    fit_pot_with_progress(data, times, opts, &|_, _| {})
}

/// The data of a POT analysis once the threshold is chosen: the first stage, from
/// [`select_threshold`]; the later stages take it.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PotData {
    /// The threshold `u`.
    pub threshold: f64,
    /// How `u` was chosen (`value`, `quantile 0.85`, `auto: ForwardStop …`).
    pub threshold_rule: String,
    /// Details of the automatic choice, when used.
    pub auto_threshold: Option<AutoThreshold>,
    /// The data, ascending.
    pub sorted: Vec<f64>,
    /// The excesses `x − u` fitted (of the cluster maxima when declustered), ascending.
    pub exceedances: Vec<f64>,
    /// Exceedance rate `λ_u = n_u/N` (every exceedance counted).
    pub rate: f64,
    /// The rate the return levels use: `λ_u`, times θ̂ when declustered.
    pub level_rate: f64,
    /// Observations per period `M` (from the time index when given).
    pub per_period: f64,
    /// Declustering, when asked for.
    pub decluster: Option<DeclusterInfo>,
    /// The time index's coverage, when given.
    pub time: Option<crate::time::Coverage>,
    /// Warnings of the threshold choice.
    pub warnings: Vec<String>,
}

impl PotData {
    /// Number of observations `N`.
    pub fn n(&self) -> usize {
        self.sorted.len()
    }

    /// The GEV of the per-period maximum from the Poisson–GPD map at `(σ, ξ)`.
    pub fn gev(&self, sigma: f64, xi: f64) -> GevParams {
        gev_from_gpd(self.threshold, sigma, xi, self.level_rate, self.per_period)
    }

    /// The mean-residual-life and parameter-stability tables on `points` candidate thresholds.
    pub fn threshold_tables(&self, points: usize) -> (Vec<MrlRow>, Vec<StabilityRow>) {
        let grid = threshold_grid(&self.sorted, points);
        (mean_residual_life(&self.sorted, &grid), parameter_stability(&self.sorted, &grid))
    }

    /// The period convention in words (the `period_convention` of `daf fit --json`).
    pub fn period_convention(&self) -> String {
        let mut s = format!(
            "T periods hold m = T·M observations with M = {} per period{}; the POT level is \
             exceeded once on average in m observations (an expected count of 1 per T periods), \
             the GEV level −ln(1 − 1/T) times per period on average (per-period exceedance \
             probability 1/T under the Poisson approximation)",
            self.per_period,
            if self.time.is_some() {
                " (periods are years: M = N / the years of record covered, gaps left out)"
            } else if self.per_period == 1.0 {
                " (the paper's convention: one sample per period); for a physical reading set M to \
                 the number of traffic events per period"
            } else {
                ""
            }
        );
        if let Some(d) = &self.decluster {
            s.push_str(&format!(
                "; declustered: the GPD is fitted to {} cluster maxima and the levels use λ_u·θ̂ \
                 with the extremal index θ̂ = {:.4} (Ferro & Segers 2003), the expected number of \
                 clusters",
                d.n_clusters, d.extremal_index
            ));
        }
        s
    }
}

/// Stage 1: check the data and the POT options that do not concern MCMC, choose the threshold
/// (the automatic rule reports its progress as in [`fit_pot_with_progress`]), decluster if
/// asked, and check that enough exceedances remain. `opts.mcmc.seed` seeds the automatic
/// rule's bootstrap.
pub fn select_threshold(
    data: &[f64],
    times: Option<&[f64]>,
    opts: &PotOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<PotData, EvtError> {
    check_data(data)?;
    let coverage = match times {
        Some(t) => {
            if t.len() != data.len() {
                return Err(EvtError::invalid(Param::TimeColumn, "not one time per value"));
            }
            Some(crate::time::coverage(t)?)
        }
        None => None,
    };
    let per_period = match &coverage {
        Some(c) => data.len() as f64 / c.covered_years,
        None => opts.per_period,
    };
    if opts.min_exceedances < 3 {
        return Err(EvtError::invalid(Param::MinExceedances, "must be at least 3"));
    }
    let mut sorted = data.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    let n = data.len();

    let (u, rule, auto) = match opts.threshold {
        ThresholdSpec::Quantile(p) => {
            if !(p > 0.0 && p < 1.0) {
                return Err(EvtError::invalid(
                    Param::Threshold,
                    format!("quantile {p} is not in (0, 1)"),
                ));
            }
            (quantile_sorted(&sorted, p), format!("quantile {p}"), None)
        }
        ThresholdSpec::Value(u) if !u.is_finite() => {
            return Err(EvtError::invalid(Param::Threshold, format!("{u} is not a finite number")));
        }
        ThresholdSpec::Value(u) => (u, "value".to_string(), None),
        ThresholdSpec::Auto => {
            let a = auto_threshold_with(&sorted, opts.min_exceedances, opts.mcmc.seed, progress)?;
            let rule = format!(
                "auto: ForwardStop (Bader et al. 2018), Anderson–Darling bootstrap p-values, α = {}",
                crate::threshold::FORWARD_STOP_ALPHA
            );
            (a.threshold, rule, Some(a))
        }
    };
    let mut y = exceedances(&sorted, u);
    let n_all = y.len();
    let mut decluster = None;
    let mut theta = 1.0;
    if let Some(run) = &opts.decluster {
        let c = runs_decluster(data, times, u, run)?;
        let idx = exceedance_indices(data, u);
        theta = extremal_index_intervals(&idx).unwrap_or(1.0);
        decluster = Some(DeclusterInfo {
            run: match run {
                RunLength::Observations(r) => format!("{r} observations"),
                RunLength::Duration { label, .. } => label.clone(),
            },
            n_clusters: c.maxima.len(),
            n_exceedances: c.n_exceed,
            extremal_index: theta,
            runs_extremal_index: c.maxima.len() as f64 / c.n_exceed.max(1) as f64,
            mean_cluster_size: c.n_exceed as f64 / c.maxima.len().max(1) as f64,
        });
        y = c.maxima.iter().map(|x| x - u).collect();
    }
    y.sort_unstable_by(f64::total_cmp);
    if y.len() < opts.min_exceedances {
        return Err(EvtError::TooFewExceedances {
            found: y.len(),
            required: opts.min_exceedances,
            threshold: u,
        });
    }
    let mut warnings = Vec::new();
    if let Some(a) = auto.as_ref().filter(|a| a.all_rejected) {
        warnings.push(format!(
            "`--threshold auto`: ForwardStop rejected the GPD at every one of the {} candidate \
             thresholds; the highest ({}) was used. Check the MRL and stability plots, or give \
             a threshold",
            a.candidates.len(),
            a.threshold
        ));
    }
    // λ_u counts every exceedance; declustered levels use λ_u θ̂ (expected clusters).
    let rate = n_all as f64 / n as f64;
    Ok(PotData {
        threshold: u,
        threshold_rule: rule,
        auto_threshold: auto,
        sorted,
        exceedances: y,
        rate,
        level_rate: rate * theta,
        per_period,
        decluster,
        time: coverage,
        warnings,
    })
}

/// Stage 2: the GPD maximum-likelihood fit of the exceedances.
pub fn pot_mle(d: &PotData) -> Result<GpdMle, EvtError> {
    fit_gpd_mle(&d.exceedances)
}

/// The warnings an MLE draws: a fallback for the standard errors, an irregular `ξ̂ < −0.5`.
pub fn mle_warnings(mle: &GpdMle) -> Vec<String> {
    let mut warnings = Vec::new();
    if mle.se_method != SeMethod::ObservedInformation {
        warnings.push(format!(
            "the observed information is not positive definite at the MLE (σ̂ = {}, ξ̂ = {}): \
             standard errors, delta intervals and the MLE-informed prior use the fallback \
             se_ξ = {} (profile-interval half-width / 1.96) and se_σ = {} (conditional \
             information)",
            mle.sigma, mle.xi, mle.se_xi, mle.se_sigma
        ));
    }
    if mle.xi < -0.5 {
        warnings.push(format!(
            "ξ̂ = {:.3} < −0.5: the MLE is not regular there (Smith 1985); standard errors and \
             delta intervals are unreliable",
            mle.xi
        ));
    }
    warnings
}

/// Stage 3: Kolmogorov–Smirnov and Anderson–Darling tests of the MLE fit, `[ks, ad]`, with
/// parametric-bootstrap p-values from `bootstrap` replicates (0: off) seeded by `seed`.
pub fn pot_gof(d: &PotData, mle: &GpdMle, bootstrap: usize, seed: u64) -> [GofTest; 2] {
    let y = &d.exceedances;
    let ks_stat = gof::ks_statistic(y, mle.sigma, mle.xi);
    let ad_stat = gof::ad_statistic(y, mle.sigma, mle.xi);
    let (ks_boot, ad_boot) = if bootstrap > 0 {
        let (a, b) = gof::bootstrap_p_values(
            y.len(),
            mle.sigma,
            mle.xi,
            ks_stat,
            ad_stat,
            bootstrap,
            seed ^ 0xB007_0000,
        );
        (Some(a), Some(b))
    } else {
        (None, None)
    };
    let ks = GofTest {
        statistic: ks_stat,
        p_value: Some(gof::ks_p_value(ks_stat, y.len())),
        p_value_bootstrap: ks_boot,
        bootstrap,
    };
    let ad = GofTest { statistic: ad_stat, p_value: None, p_value_bootstrap: ad_boot, bootstrap };
    [ks, ad]
}

/// The result of [`pot_posterior`]: the prior, the kept draws and their summary.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PotPosterior {
    /// The prior used.
    pub prior: Prior,
    /// The summary with its diagnostics.
    pub posterior: Posterior,
    /// The kept draws per chain.
    pub chains: Vec<Chain>,
    /// Warnings (R̂, ESS).
    pub warnings: Vec<String>,
}

impl PotPosterior {
    /// The kept draws of σ over all chains, chains in order.
    pub fn sigma_draws(&self) -> Vec<f64> {
        self.chains.iter().flat_map(|c| c.sigma.iter().cloned()).collect()
    }

    /// The kept draws of ξ over all chains, chains in order.
    pub fn xi_draws(&self) -> Vec<f64> {
        self.chains.iter().flat_map(|c| c.xi.iter().cloned()).collect()
    }
}

/// Stage 4: Bayesian updating by MCMC from the MLE (the prior `spec` is resolved against it).
pub fn pot_posterior(
    d: &PotData,
    mle: &GpdMle,
    spec: &PriorSpec,
    mcmc: &McmcOptions,
) -> Result<PotPosterior, EvtError> {
    mcmc.validate()?;
    let prior = Prior::resolve(spec, mle)?;
    let start =
        StartInfo { sigma: mle.sigma, xi: mle.xi, se_sigma: mle.se_sigma, se_xi: mle.se_xi };
    let chains = sample(&d.exceedances, &prior, &start, mcmc)?;
    let s_refs: Vec<&[f64]> = chains.iter().map(|c| c.sigma.as_slice()).collect();
    let x_refs: Vec<&[f64]> = chains.iter().map(|c| c.xi.as_slice()).collect();
    let all_s: Vec<f64> = s_refs.iter().flat_map(|c| c.iter().cloned()).collect();
    let all_x: Vec<f64> = x_refs.iter().flat_map(|c| c.iter().cloned()).collect();
    let (ds, dx) = rayon::join(|| diagnose(&s_refs), || diagnose(&x_refs));
    let p_neg = all_x.iter().filter(|&&k| k < 0.0).count() as f64 / all_x.len() as f64;
    let mut warnings = Vec::new();
    for (name, d) in [("σ", &ds), ("ξ", &dx)] {
        diagnostic_warnings(name, d, &mut warnings);
    }
    let posterior = Posterior {
        sigma: Summary::of(&all_s),
        xi: Summary::of(&all_x),
        rhat_sigma: ds.rhat,
        rhat_xi: dx.rhat,
        ess_sigma: ds.ess_bulk,
        ess_xi: dx.ess_bulk,
        ess_tail_sigma: ds.ess_tail,
        ess_tail_xi: dx.ess_tail,
        mcse_sigma: ds.mcse_mean,
        mcse_xi: dx.mcse_mean,
        acceptance_sigma: chains.iter().map(|c| c.acceptance_sigma).collect(),
        acceptance_xi: chains.iter().map(|c| c.acceptance_xi).collect(),
        p_xi_negative: p_neg,
        draws: all_x.len(),
    };
    Ok(PotPosterior { prior, posterior, chains, warnings })
}

/// One return level at the MLE alone (no posterior): what [`pot_mle_levels`] gives.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct MleReturnLevel {
    /// `T`, in periods.
    pub period: f64,
    /// Observations in `T` periods, `m = T·M`.
    pub m: f64,
    /// Expected exceedances of the threshold in `m` observations, `m·λ_u`.
    pub expected_exceedances: f64,
    /// POT form `u + σ/ξ((mλ_u)^ξ − 1)` at the MLE.
    pub mle: f64,
    /// 95 % delta-method interval (λ_u held fixed).
    pub mle_ci: [f64; 2],
    /// 95 % profile-likelihood interval (λ_u held fixed); `null` where unbounded.
    pub mle_ci_profile: [Option<f64>; 2],
    /// The GEV form at the MLE (see [`GEV_MAP_FORMULA`]).
    pub gev: f64,
}

/// Stage 5a: the return levels for `periods` at the MLE, with their delta and profile
/// intervals. Checks the periods against the rate first (each level must lie above `u`).
pub fn pot_mle_levels(
    d: &PotData,
    mle: &GpdMle,
    periods: &[f64],
) -> Result<Vec<MleReturnLevel>, EvtError> {
    check_periods(periods, d.per_period, d.level_rate)?;
    let (u, lrate) = (d.threshold, d.level_rate);
    let gev = d.gev(mle.sigma, mle.xi);
    let z = normal_quantile(0.975);
    let level = |t: f64| -> MleReturnLevel {
        let m = t * d.per_period;
        let ml = m * lrate;
        let x_mle = pot_return_level(u, mle.sigma, mle.xi, ml);
        let (h, dh) = h_and_dh(mle.xi, ml.ln());
        // Var = gᵀ Cov g with g = (h, σ h'), written with sds and the correlation so that it
        // neither under- nor overflows in extreme data units.
        let half = z * sd_of_pair(h * mle.se_sigma, mle.sigma * dh * mle.se_xi, mle.corr);
        MleReturnLevel {
            period: t,
            m,
            expected_exceedances: ml,
            mle: x_mle,
            mle_ci: [x_mle - half, x_mle + half],
            mle_ci_profile: profile_ci_return_level(&d.exceedances, mle, u, ml, 0.95),
            gev: gev_return_level(&gev, t),
        }
    };
    Ok(periods.par_iter().map(|&t| level(t)).collect())
}

/// Stage 5b: the return levels for `periods` at the MLE and over the posterior draws.
pub fn pot_levels(
    d: &PotData,
    mle: &GpdMle,
    post: &PotPosterior,
    periods: &[f64],
) -> Result<Vec<ReturnLevel>, EvtError> {
    let at_mle = pot_mle_levels(d, mle, periods)?;
    let (all_s, all_x) = (post.sigma_draws(), post.xi_draws());
    let u = d.threshold;
    let with_posterior = |l: &MleReturnLevel| -> ReturnLevel {
        // Per draw, with the logarithms hoisted out of the loop (these loops run over every
        // kept draw for every period): POT x = u + σ h(ξ; ln mλ); GEV, through the map,
        // x = u + σ [h(ξ; ln Mλ) + e^{ξ ln Mλ} h(ξ; −ln y_T)] with y_T = −ln(1 − 1/T).
        let l_pot = l.expected_exceedances.ln();
        let l_m = (d.per_period * d.level_rate).ln();
        let l_t = -(-(-1.0 / l.period).ln_1p()).ln();
        let mut buf: Vec<f64> =
            all_s.iter().zip(&all_x).map(|(&s, &k)| u + s * expm1_over(k, l_pot)).collect();
        let post = Summary::of(&buf);
        for (b, (&s, &k)) in buf.iter_mut().zip(all_s.iter().zip(&all_x)) {
            *b = u + s * (expm1_over(k, l_m) + (k * l_m).exp() * expm1_over(k, l_t));
        }
        let gev_post = Summary::of(&buf);
        ReturnLevel {
            period: l.period,
            m: l.m,
            expected_exceedances: l.expected_exceedances,
            mle: l.mle,
            mle_ci: l.mle_ci,
            mle_ci_profile: l.mle_ci_profile,
            posterior: post,
            gev: GevLevel { mle: l.gev, posterior: gev_post },
        }
    };
    Ok(at_mle.par_iter().map(with_posterior).collect())
}

/// Stage 6: the upper end point at the MLE and, with a posterior, over its draws (draws with
/// `ξ ≥ 0` are unbounded, +∞, which the quantiles respect).
pub fn pot_upper_bound(d: &PotData, mle: &GpdMle, post: Option<&PotPosterior>) -> UpperBound {
    let u = d.threshold;
    let at_mle = gpd_upper_bound(u, mle.sigma, mle.xi);
    let Some(post) = post else {
        // No posterior, no posterior probability: NaN (`null` in JSON).
        let p = f64::NAN;
        return UpperBound {
            mle: at_mle,
            posterior_mean: None,
            posterior_median: None,
            posterior_q025: None,
            posterior_q975: None,
            p_xi_negative: p,
        };
    };
    let p_neg = post.posterior.p_xi_negative;
    let mut ends: Vec<f64> =
        post.draws().map(|(s, k)| gpd_upper_bound(u, s, k).unwrap_or(f64::INFINITY)).collect();
    ends.sort_unstable_by(f64::total_cmp);
    let finite_q = |p: f64| Some(quantile_sorted(&ends, p)).filter(|v| v.is_finite());
    UpperBound {
        mle: at_mle,
        posterior_mean: (p_neg == 1.0).then(|| ends.iter().sum::<f64>() / ends.len() as f64),
        posterior_median: finite_q(0.5),
        posterior_q025: finite_q(0.025),
        posterior_q975: finite_q(0.975),
        p_xi_negative: p_neg,
    }
}

impl PotPosterior {
    /// All kept draws `(σ, ξ)`, chains in order.
    pub fn draws(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.chains.iter().flat_map(|c| c.sigma.iter().cloned().zip(c.xi.iter().cloned()))
    }
}

/// [`fit_pot_series`], reporting the automatic threshold's progress as `(bootstrap replicates
/// done, total)` (from any thread; the only long stage: ~4000 refits). The library never
/// prints; a caller draws a bar.
pub fn fit_pot_with_progress(
    data: &[f64],
    times: Option<&[f64]>,
    opts: &PotOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<PotFit, EvtError> {
    // Every cheap check before the expensive stages (the automatic threshold, the sampler).
    check_data(data)?;
    opts.mcmc.validate()?;
    let d = select_threshold(data, times, opts, progress)?;
    check_periods(&opts.periods, d.per_period, d.level_rate)?;
    let mle = pot_mle(&d)?;
    let mut warnings = d.warnings.clone();
    warnings.extend(mle_warnings(&mle));
    let [ks, ad] = pot_gof(&d, &mle, opts.bootstrap, opts.mcmc.seed);
    // The sampler and the threshold tables are independent: run them side by side.
    let (post, (mrl, stability)) = rayon::join(
        || pot_posterior(&d, &mle, &opts.prior, &opts.mcmc),
        || d.threshold_tables(opts.mrl_points),
    );
    let post = post?;
    warnings.extend(post.warnings.iter().cloned());
    let return_levels = pot_levels(&d, &mle, &post, &opts.periods)?;
    let upper_bound = pot_upper_bound(&d, &mle, Some(&post));
    let qq = gof::qq_points(&d.exceedances, mle.sigma, mle.xi);
    let period_convention = d.period_convention();
    let gev = d.gev(mle.sigma, mle.xi);
    Ok(PotFit {
        threshold: d.threshold,
        threshold_rule: d.threshold_rule,
        auto_threshold: d.auto_threshold,
        n: d.sorted.len(),
        n_exceed: d.exceedances.len(),
        rate: d.rate,
        per_period: d.per_period,
        period_convention,
        formulas: Formulas::default(),
        mle,
        ks,
        ad,
        prior: post.prior,
        posterior: post.posterior,
        return_levels,
        gev,
        upper_bound,
        mrl,
        stability,
        exceedances: d.exceedances,
        qq,
        warnings,
        decluster: d.decluster,
        time: d.time,
        chains: post.chains,
        level_rate: d.level_rate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hoisted_level_formulas_equal_the_library_ones() {
        // The per-draw shortcuts in `fit_pot` are algebraically the library's formulas; they
        // agree to rounding (1e-13 relative) over ξ from −0.9 to 0.9, through 0.
        let (u, rate, m1) = (1.2, 0.2, 3.0);
        for &k in &[-0.9, -0.3, -1e-9, 0.0, 1e-9, 0.2, 0.9] {
            for &t in &[25.0, 100.0] {
                let s = 0.07;
                let g = gev_return_level(&gev_from_gpd(u, s, k, rate, m1), t);
                let l_m = (m1 * rate).ln();
                let l_t = -(-(-1.0f64 / t).ln_1p()).ln();
                let h = u + s * (expm1_over(k, l_m) + (k * l_m).exp() * expm1_over(k, l_t));
                assert!((g - h).abs() < 1e-13 * g.abs(), "{k} {t}: {g} {h}");
                let p = pot_return_level(u, s, k, t * m1 * rate);
                let q = u + s * expm1_over(k, (t * m1 * rate).ln());
                assert_eq!(p, q);
            }
        }
    }

    #[test]
    fn nested_selections_equal_sorted_quantiles() {
        // Ties, repeated indices and the ends: the same values as the sorted type-7 quantiles.
        for n in [1usize, 2, 7, 1001] {
            let v: Vec<f64> = (0..n).map(|i| ((i * 7919) % 97) as f64 * 0.37).collect();
            let mut s = v.clone();
            s.sort_unstable_by(f64::total_cmp);
            let ps = [0.0, 0.025, 0.025, 0.5, 0.975, 1.0];
            let got = quantiles_select(&mut v.clone(), ps);
            for (g, p) in got.iter().zip(ps) {
                assert_eq!(g.to_bits(), quantile_sorted(&s, p).to_bits(), "n {n} p {p}");
            }
        }
    }

    #[test]
    fn selection_quantiles_equal_sorted_ones() {
        // The same type-7 definition as `quantile_sorted`, exactly (same two order statistics).
        let v: Vec<f64> = (0..1001).map(|i| ((i * 7919) % 1009) as f64 * 0.37).collect();
        let mut s = v.clone();
        s.sort_unstable_by(f64::total_cmp);
        for p in [0.0, 0.025, 0.5, 0.975, 1.0] {
            let mut w = v.clone();
            assert_eq!(quantile_select(&mut w, p), quantile_sorted(&s, p));
        }
    }

    #[test]
    fn quantile_select_is_type_7() {
        // Type 7 on 1..=10 (R's default): q(0.025) = 1 + 0.225 = 1.225, q(0.5) = 5.5, q(0.975) = 9.775.
        let mut v: Vec<f64> = [7.0, 3.0, 10.0, 1.0, 5.0, 9.0, 2.0, 8.0, 4.0, 6.0].to_vec();
        for (p, want) in [(0.025, 1.225), (0.5, 5.5), (0.975, 9.775), (0.0, 1.0), (1.0, 10.0)] {
            assert!((quantile_select(&mut v, p) - want).abs() < 1e-12, "p = {p}");
        }
        assert!(quantile_select(&mut [], 0.5).is_nan());
        assert_eq!(quantile_select(&mut [3.0], 0.9), 3.0);
    }
}
