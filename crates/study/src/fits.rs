//! The extreme-value fits of a study: one POT–GPD Bayesian fit (`daf fit`) per class × output
//! location × DAF measure, each with its own MCMC seed from the master seed and its identity.
//! A fit that cannot be made (too few exceedances) is recorded as skipped with its reason.

use daf_evt::{
    EvtError, McmcOptions, Names, Param, PotFit, PotOptions, PriorSpec, ThresholdSpec, fit_pot,
};
use rayon::prelude::*;
use serde::Serialize;

use crate::StudyError;
use crate::samples::SampleRow;
use crate::scenario::{Measure, Scenario};
use crate::seeds::fit_seed;

/// Parse `fit.threshold` (`"auto"`, `"q0.85"` or `"1.25"`) with the engine's own rule, so that
/// `daf fit --threshold` and a scenario accept the same texts.
pub fn parse_threshold(s: &str) -> Result<ThresholdSpec, EvtError> {
    s.parse()
}

/// The outcome of one fit.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum FitOutcome {
    /// Fitted; the `daf fit` JSON.
    Fitted {
        /// The fit.
        fit: Box<FitResult>,
    },
    /// Not fitted, and why.
    Skipped {
        /// Why (e.g. too few exceedances for the threshold rule).
        reason: String,
    },
}

/// The engine's result (`daf fit`'s JSON).
pub type FitResult = PotFit;

/// Most posterior draws kept per return level for the report's density figures: evenly spaced
/// over the chains, enough for a smooth kernel density and small in memory for 42 fits.
pub const DRAWS_KEPT: usize = 4000;

/// The numbers of one fit that the report's tables and figures use, taken from the engine's
/// result (so the report does not depend on the engine's types).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FitSummary {
    /// Threshold u0.
    pub threshold: f64,
    /// How the threshold was chosen.
    pub threshold_rule: String,
    /// Exceedances.
    pub n_exceed: usize,
    /// Exceedance rate λ_u = n_u / n.
    pub rate: f64,
    /// MLE σ and ξ.
    pub mle_sigma: f64,
    /// MLE ξ.
    pub mle_xi: f64,
    /// Posterior mean of σ.
    pub sigma: f64,
    /// Posterior mean of ξ.
    pub xi: f64,
    /// Prior means and sds (σ mean, σ sd, ξ mean, ξ sd).
    pub prior: [f64; 4],
    /// Split-R̂ of σ and ξ.
    pub rhat: [f64; 2],
    /// Bulk ESS of σ and ξ.
    pub ess: [f64; 2],
    /// Mean acceptance rate over chains, σ and ξ.
    pub acceptance: [f64; 2],
    /// Equivalent GEV (μ, σ, ξ) of the per-period maximum.
    pub gev: [f64; 3],
    /// GPD upper end point (MLE) when ξ < 0.
    pub upper_bound_gpd: Option<f64>,
    /// GPD upper end point, posterior median, 2.5 % and 97.5 % (each `None` when the share of
    /// draws with ξ < 0 is too small for it). The median rather than the mean: one draw with
    /// ξ ≥ 0 (no upper end) leaves the mean undefined even at P(ξ < 0) = 0.9999.
    pub upper_bound_posterior: [Option<f64>; 3],
    /// GEV upper end point μ − σ_GEV/ξ when ξ < 0.
    pub upper_bound_gev: Option<f64>,
    /// Posterior probability that ξ < 0.
    pub p_xi_negative: f64,
    /// One entry per return period.
    pub return_levels: Vec<LevelSummary>,
    /// Engine warnings (R̂, ESS).
    pub warnings: Vec<String>,
}

/// A return level: POT (GPD) and GEV forms.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LevelSummary {
    /// Return period.
    pub period: f64,
    /// POT form at the MLE.
    pub mle: f64,
    /// POT form, posterior mean, 2.5 % and 97.5 %.
    pub gpd: [f64; 3],
    /// GEV form, posterior mean, 2.5 % and 97.5 %.
    pub gev: [f64; 3],
    /// Posterior draws of the POT form (for the return-level distributions).
    #[serde(skip)]
    pub draws: Vec<f64>,
    /// Posterior draws of the GEV form.
    #[serde(skip)]
    pub gev_draws: Vec<f64>,
}

/// One fit of `fits.json`.
#[derive(Clone, Debug, Serialize)]
pub struct FitRecord {
    /// Roughness class.
    pub class: String,
    /// Output location, fraction of the span.
    pub fraction: f64,
    /// Which member's series: `"governing"`, `"section"` or `"girder<j>"`.
    #[serde(serialize_with = "target_label")]
    pub target: Target,
    /// `daf` or `daf_n`.
    pub measure: Measure,
    /// MCMC seed of this fit.
    pub seed: u64,
    /// Values fitted (samples of the class).
    pub n: usize,
    /// The result.
    #[serde(flatten)]
    pub outcome: FitOutcome,
    /// The report's numbers (not in `fits.json`: they are read off the fit there).
    #[serde(skip)]
    pub summary: Option<FitSummary>,
}

impl FitRecord {
    /// The fit, when made.
    pub fn fitted(&self) -> Option<&FitResult> {
        match &self.outcome {
            FitOutcome::Fitted { fit } => Some(fit),
            FitOutcome::Skipped { .. } => None,
        }
    }

    /// The report's numbers of the fit, when made.
    pub fn summary(&self) -> Option<&FitSummary> {
        self.summary.as_ref()
    }

    /// Why the fit was skipped, if it was.
    pub fn skipped(&self) -> Option<&str> {
        match &self.outcome {
            FitOutcome::Fitted { .. } => None,
            FitOutcome::Skipped { reason } => Some(reason),
        }
    }
}

/// Whose series a fit takes at a location: the governing member of each sample, the section
/// (the mean over the girders), or one girder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Target {
    /// Per sample, the girder with the largest static maximum there (a beam's section).
    Governing,
    /// The section: the mean over the girders (a beam's only output).
    Section,
    /// Girder `j` (1 … n).
    Girder(usize),
}

impl Target {
    /// Parse `"governing"`, `"section"` or `"girder<j>"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "governing" => Some(Target::Governing),
            "section" => Some(Target::Section),
            g => g
                .strip_prefix("girder")
                .and_then(|j| j.parse::<usize>().ok())
                .filter(|&j| j >= 1)
                .map(Target::Girder),
        }
    }

    /// The name used in `fits.json` and the scenario.
    pub fn label(self) -> String {
        match self {
            Target::Governing => "governing".into(),
            Target::Section => "section".into(),
            Target::Girder(j) => format!("girder{j}"),
        }
    }

    /// Whether a row belongs to this target's series.
    pub fn takes(self, r: &SampleRow) -> bool {
        match self {
            Target::Governing => r.governing,
            Target::Section => r.girder.is_none(),
            Target::Girder(j) => r.girder == Some(j),
        }
    }
}

fn target_label<S: serde::Serializer>(t: &Target, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&t.label())
}

/// The values of `measure` at `fraction` for `class` of the governing member (a grillage's
/// governing girder, a beam's section), in sample order.
pub fn column(rows: &[SampleRow], class: &str, fraction: f64, measure: Measure) -> Vec<f64> {
    column_of(rows, class, fraction, measure, Target::Governing)
}

/// The values of `measure` at `fraction` for `class` of `target`, in sample order.
pub fn column_of(
    rows: &[SampleRow],
    class: &str,
    fraction: f64,
    measure: Measure,
    target: Target,
) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.class == class && r.fraction == fraction && target.takes(r))
        .map(|r| r.measure(measure))
        .collect()
}

/// The targets fitted: `fit.targets` in order, on a line beam (no girder rows) only the
/// section, which is its governing member too.
pub fn targets(sc: &Scenario, rows: &[SampleRow]) -> Vec<Target> {
    let girders = rows.iter().any(|r| r.girder.is_some());
    if !girders {
        return vec![Target::Section];
    }
    let mut t: Vec<Target> = sc.fit.targets.iter().filter_map(|s| Target::parse(s)).collect();
    t.dedup();
    t
}

/// Every fit of the scenario, in (class, location, target, measure) order; fits run in
/// parallel. A fit the data do not allow is a skip; an invalid option is an error naming its
/// `fit.*` key.
pub fn fit_all(sc: &Scenario, rows: &[SampleRow]) -> Result<Vec<FitRecord>, StudyError> {
    let mut ids = Vec::new();
    let targets = targets(sc, rows);
    for c in &sc.study.classes {
        for &f in &sc.output.locations {
            for (ti, &t) in targets.iter().enumerate() {
                for &m in &sc.output.measures {
                    ids.push((c.clone(), f, ti, t, m));
                }
            }
        }
    }
    ids.par_iter()
        .map(|(c, f, ti, t, m)| {
            let data = column_of(rows, c, *f, *m, *t);
            // The first target keeps the measure's own stream (a beam's fits are those of
            // before the grillage); the others have their own.
            let id =
                if *ti == 0 { m.name().to_string() } else { format!("{}@{}", m.name(), t.label()) };
            let seed = fit_seed(sc.study.seed, c, *f, &id);
            let outcome = fit_one(sc, &data, seed)?;
            let summary = match &outcome {
                FitOutcome::Fitted { fit } => Some(summarise(fit)),
                FitOutcome::Skipped { .. } => None,
            };
            Ok(FitRecord {
                class: c.clone(),
                fraction: *f,
                target: *t,
                measure: *m,
                seed,
                n: data.len(),
                outcome,
                summary,
            })
        })
        .collect()
}

/// The posterior draws of the GPD and GEV return levels for `period`, every `step`-th of
/// the fit's draws so that at most [`DRAWS_KEPT`] remain: the same values as thinning
/// [`FitResult::return_level_draws`] and [`FitResult::gev_return_level_draws`], computed for
/// the kept draws only (each full set costs several transcendental functions per draw).
fn thinned_level_draws(fit: &FitResult, period: f64) -> (Vec<f64>, Vec<f64>) {
    let step = fit.draws().count().div_ceil(DRAWS_KEPT).max(1);
    let ml = period * fit.per_period * fit.level_rate;
    let gpd = fit
        .draws()
        .step_by(step)
        .map(|(s, k)| daf_evt::pot_return_level(fit.threshold, s, k, ml))
        .collect();
    let gev = fit
        .draws()
        .step_by(step)
        .map(|(s, k)| {
            let g = daf_evt::gev_from_gpd(fit.threshold, s, k, fit.level_rate, fit.per_period);
            daf_evt::gev_return_level(&g, period)
        })
        .collect();
    (gpd, gev)
}

/// The report's numbers from an engine result.
pub fn summarise(fit: &FitResult) -> FitSummary {
    let p = &fit.posterior;
    let mean =
        |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 };
    let nan = f64::NAN;
    FitSummary {
        threshold: fit.threshold,
        threshold_rule: fit.threshold_rule.clone(),
        n_exceed: fit.n_exceed,
        rate: fit.rate,
        mle_sigma: fit.mle.sigma,
        mle_xi: fit.mle.xi,
        sigma: p.sigma.mean,
        xi: p.xi.mean,
        prior: [
            fit.prior.sigma_mean.unwrap_or(nan),
            fit.prior.sigma_sd.unwrap_or(nan),
            fit.prior.xi_mean.unwrap_or(nan),
            fit.prior.xi_sd.unwrap_or(nan),
        ],
        rhat: [p.rhat_sigma, p.rhat_xi],
        ess: [p.ess_sigma, p.ess_xi],
        acceptance: [mean(&p.acceptance_sigma), mean(&p.acceptance_xi)],
        gev: [fit.gev.mu, fit.gev.sigma, fit.gev.xi],
        upper_bound_gpd: fit.upper_bound.mle,
        upper_bound_posterior: [
            fit.upper_bound.posterior_median,
            fit.upper_bound.posterior_q025,
            fit.upper_bound.posterior_q975,
        ],
        upper_bound_gev: daf_evt::gev_upper_bound(&fit.gev),
        p_xi_negative: fit.upper_bound.p_xi_negative,
        return_levels: fit
            .return_levels
            .iter()
            .map(|l| {
                let (draws, gev_draws) = thinned_level_draws(fit, l.period);
                LevelSummary {
                    period: l.period,
                    mle: l.mle,
                    gpd: [l.posterior.mean, l.posterior.q025, l.posterior.q975],
                    gev: [l.gev.posterior.mean, l.gev.posterior.q025, l.gev.posterior.q975],
                    draws,
                    gev_draws,
                }
            })
            .collect(),
        warnings: fit.warnings.clone(),
    }
}

/// The engine's options for this scenario's `[fit]` table and the fit's own seed.
pub fn pot_options(sc: &Scenario, seed: u64) -> PotOptions {
    let f = &sc.fit;
    // A validated scenario always parses; `auto` is only a fallback for an unvalidated one.
    let threshold = parse_threshold(&f.threshold).unwrap_or(ThresholdSpec::Auto);
    PotOptions::default()
        .threshold(threshold)
        .min_exceedances(f.min_exceedances)
        .prior(PriorSpec::MleInformed { scale: f.prior_scale })
        .mcmc(
            McmcOptions::default()
                .chains(f.chains)
                .iterations(f.iterations)
                .burn_in(f.burn_in)
                .thin(f.thin)
                .seed(seed),
        )
        .periods(f.periods.clone())
        .per_period(f.per_period)
        .bootstrap(0)
}

/// Fit one column. What makes a fit impossible for *these data* — too few values or
/// exceedances, a non-finite value, a period whose level falls below a data-dependent threshold,
/// an MLE the prior cannot reach, no convergence — is a skip with its reason, not an error of
/// the run: small runs still run (docs/cli.md). An invalid option is an error (exit 2) naming its key;
/// [`Scenario::validate`] catches those before any sample runs.
pub(crate) fn fit_one(sc: &Scenario, data: &[f64], seed: u64) -> Result<FitOutcome, StudyError> {
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Ok(FitOutcome::Skipped {
            reason: format!("value {} of the column is not finite", i + 1),
        });
    }
    // A screened study fits daily maxima: its data come from days, its periods are years.
    let screened = sc.study.method == crate::scenario::StudyMethod::Screened;
    let screened_key = |k: String| match k.as_str() {
        "fit.periods" if screened => "fit.return_periods_years".to_string(),
        "fit.per_period" if screened => "study.days_per_year".to_string(),
        _ => k,
    };
    match fit_pot(data, &pot_options(sc, seed)) {
        Ok(fit) => Ok(FitOutcome::Fitted { fit: Box::new(fit) }),
        Err(e) if is_data_limit(&e) => {
            let reason = skip_reason(&e);
            let reason = if screened {
                reason.replace("`study.samples`", "`screening.days`")
            } else {
                reason
            };
            Ok(FitOutcome::Skipped { reason })
        }
        Err(EvtError::InvalidParameter { param, reason }) => Err(StudyError::Scenario {
            key: screened_key(FitKeys.key(param)),
            reason: reason.render(&FitKeys),
        }),
        Err(e) => Err(e.into()),
    }
}

/// Whether an engine error is a limit of the data rather than of the options.
fn is_data_limit(e: &EvtError) -> bool {
    match e {
        EvtError::TooFewExceedances { .. }
        | EvtError::NoConvergence { .. }
        | EvtError::InvalidData { .. } => true,
        // Too few values or exceedances; a period below a threshold whose rate the data set
        // (a value or automatic threshold: quantile thresholds are checked up front); a prior
        // built from the data's own MLE that excludes it.
        EvtError::InvalidParameter { param, .. } => {
            matches!(param, Param::Data | Param::Exceedances | Param::Periods | Param::Prior)
        }
        _ => false,
    }
}

/// The engine's message with its command-line option names turned into scenario keys.
fn skip_reason(e: &EvtError) -> String {
    // Name the scenario key that would let the fit be made (issue 13 §6).
    let hint = match e {
        EvtError::TooFewExceedances { .. } => {
            " (raise `study.samples` for more data, or lower `fit.threshold` for more exceedances)"
        }
        EvtError::InvalidParameter { param: Param::Data | Param::Exceedances, .. } => {
            " (raise `study.samples`)"
        }
        EvtError::NoConvergence { .. } => {
            " (try another `fit.threshold`, or raise `study.samples`)"
        }
        _ => "",
    };
    let text = match e {
        EvtError::InvalidParameter { param, reason } => {
            format!("invalid `{}`: {}", FitKeys.key(*param), reason.render(&FitKeys))
        }
        e => e.to_string(),
    };
    format!("{text}{hint}")
}

/// The engine's parameters named as this file's `[fit]` keys (`Param::BurnIn` → `fit.burn_in`),
/// so a message about a scenario names what the user wrote.
pub struct FitKeys;

impl FitKeys {
    /// The key of `p` (`fit.burn_in`); the data and the prior as a whole have no key and keep
    /// the engine's name.
    pub fn key(&self, p: Param) -> String {
        match p {
            Param::Data | Param::Exceedances | Param::Prior | Param::Blocks => p.name().to_string(),
            p => format!("fit.{}", p.name()),
        }
    }
}

impl Names for FitKeys {
    fn name(&self, p: Param) -> String {
        self.key(p)
    }
    fn setting(&self, p: Param, value: &str) -> String {
        format!("`{} = \"{value}\"`", self.key(p))
    }
}

/// `fits.json` text: `{"fits": [...]}` with a final newline; no timings or paths, so an unsharded
/// run and a merge of its shards give the same bytes.
pub fn fits_json(fits: &[FitRecord]) -> String {
    #[derive(Serialize)]
    struct Doc<'a> {
        fits: &'a [FitRecord],
    }
    let mut s = serde_json::to_string_pretty(&Doc { fits }).expect("fits serialize");
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report's thinned return-level draws are exactly every `step`-th of the engine's
    /// full sets (computed for the kept draws only).
    #[test]
    fn thinned_level_draws_are_the_engine_draws_thinned() {
        let data: Vec<f64> =
            (0..200).map(|i| 1.0 + 0.3 * ((i * 37 % 200) as f64 / 200.0)).collect();
        let opts = PotOptions::default()
            .mcmc(McmcOptions::default().chains(2).iterations(6000).burn_in(1000).thin(1).seed(5));
        let fit = fit_pot(&data, &opts).unwrap();
        let thin = |v: Vec<f64>| -> Vec<f64> {
            let step = v.len().div_ceil(DRAWS_KEPT).max(1);
            v.into_iter().step_by(step).collect()
        };
        for &t in &[25.0, 100.0] {
            let (gpd, gev) = thinned_level_draws(&fit, t);
            assert_eq!(gpd.len(), 3334.min(DRAWS_KEPT));
            assert_eq!(gpd, thin(fit.return_level_draws(t)));
            assert_eq!(gev, thin(fit.gev_return_level_draws(t)));
        }
    }
}
