//! The screened study's extrapolation: the daily maxima of the static and of the total effect,
//! each fitted on its own with the Bayesian POT engine (one observation a day,
//! `study.days_per_year` a year, so return periods are years), and the assessment dynamic
//! ratio `ADR = x_R(total) / x_R(static)` from paired posterior draws.

use std::collections::BTreeMap;

use daf_evt::pot::Summary;
use rayon::prelude::*;
use serde::Serialize;

use crate::StudyError;
use crate::fits::{FitOutcome, FitSummary, Target, fit_one, summarise};
use crate::scenario::Scenario;
use crate::screen::DayResult;
use crate::seeds::fit_seed;

/// The daily series of a screened study, by output.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DailySeries {
    /// Days, increasing.
    pub days: Vec<usize>,
    /// m: per output, each day's static maximum.
    pub statics: Vec<Vec<f64>>,
    /// m: per class, per output, each day's total maximum (over its re-run events).
    pub totals: BTreeMap<String, Vec<Vec<f64>>>,
}

impl DailySeries {
    /// An empty series of `outputs` outputs for `classes`.
    pub fn new(outputs: usize, classes: &[String]) -> Self {
        DailySeries {
            days: Vec::new(),
            statics: vec![Vec::new(); outputs],
            totals: classes.iter().map(|c| (c.clone(), vec![Vec::new(); outputs])).collect(),
        }
    }

    /// Add a day (days are added in increasing order).
    pub fn push(&mut self, d: &DayResult) {
        let outputs = self.statics.len();
        self.days.push(d.day);
        for o in 0..outputs {
            // A day without traffic on the deck has a static maximum of 0.
            let v = d.statics.iter().find(|r| r.output == o).map_or(0.0, |r| r.s_max_m);
            self.statics[o].push(v);
        }
        for (c, series) in self.totals.iter_mut() {
            let mut best = vec![0.0f64; outputs];
            for r in d.rows.iter().filter(|r| &r.class == c) {
                best[r.output] = best[r.output].max(r.d_max_m);
            }
            for o in 0..outputs {
                series[o].push(best[o]);
            }
        }
    }
}

/// One fit of the screened study.
#[derive(Clone, Debug, Serialize)]
pub struct ScreenedFit {
    /// `"static"` or `"total"`.
    pub effect: &'static str,
    /// Roughness class (`None` for the static effect, which has none).
    pub class: Option<String>,
    /// Location, fraction of the span.
    pub fraction: f64,
    /// `"governing"`, `"section"` or `"girder<j>"`.
    pub target: String,
    /// MCMC seed.
    pub seed: u64,
    /// Days fitted.
    pub n: usize,
    /// The result (levels in m at `fit.return_periods_years`).
    #[serde(flatten)]
    pub outcome: FitOutcome,
    /// The report's numbers.
    #[serde(skip)]
    pub summary: Option<FitSummary>,
}

/// The assessment dynamic ratio at one return period.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Adr {
    /// Roughness class.
    pub class: String,
    /// Location, fraction of the span.
    pub fraction: f64,
    /// Fit target.
    pub target: String,
    /// Years.
    pub period_years: f64,
    /// m: posterior mean of the characteristic static effect.
    pub static_m: f64,
    /// m: posterior mean of the characteristic total effect.
    pub total_m: f64,
    /// `total_m / static_m`.
    pub adr: f64,
    /// The ratio's posterior from paired draws: mean, sd, 2.5 %, median, 97.5 %.
    pub posterior: Summary,
}

/// The screened study's fits and ratios (`fits.json`).
#[derive(Clone, Debug, Serialize)]
pub struct ScreenedFits {
    /// `"screened"`.
    pub method: &'static str,
    /// Days screened.
    pub days: usize,
    /// Days per year.
    pub days_per_year: f64,
    /// Every fit.
    pub fits: Vec<ScreenedFit>,
    /// `ADR` per class, location, target and return period.
    pub adr: Vec<Adr>,
}

/// The daily values of `target` at location `loc` from per-output series (`per` outputs a
/// location, `girders` of them girders).
fn target_series(
    series: &[Vec<f64>],
    loc: usize,
    per: usize,
    girders: usize,
    target: Target,
) -> Vec<f64> {
    let base = loc * per;
    match target {
        Target::Governing if girders > 0 => (0..series[base].len())
            .map(|d| (0..girders).map(|g| series[base + g][d]).fold(f64::NEG_INFINITY, f64::max))
            .collect(),
        Target::Girder(j) if girders > 0 => series[base + j - 1].clone(),
        _ => series[base + per - 1].clone(),
    }
}

/// The scenario whose `[fit]` table fits daily maxima: one observation a day, periods in years.
fn daily_scenario(sc: &Scenario) -> Scenario {
    let mut s = sc.clone();
    s.fit.periods = sc.fit.return_periods_years.clone();
    s.fit.per_period = sc.study.days_per_year;
    s
}

/// Fit every series and form the ratios.
pub fn fit_screened(
    sc: &Scenario,
    targets: &[Target],
    girders: usize,
    series: &DailySeries,
) -> Result<ScreenedFits, StudyError> {
    let dsc = daily_scenario(sc);
    let per = if girders == 0 { 1 } else { girders + 1 };
    let mut jobs: Vec<(Option<String>, usize, Target)> = Vec::new();
    for (l, _) in sc.output.locations.iter().enumerate() {
        for &t in targets {
            jobs.push((None, l, t));
            for c in &sc.study.classes {
                jobs.push((Some(c.clone()), l, t));
            }
        }
    }
    let fits: Vec<ScreenedFit> = jobs
        .par_iter()
        .map(|(class, l, t)| {
            let data = match class {
                None => target_series(&series.statics, *l, per, girders, *t),
                Some(c) => target_series(&series.totals[c], *l, per, girders, *t),
            };
            let fraction = sc.output.locations[*l];
            let effect = if class.is_some() { "total" } else { "static" };
            let who = class.clone().unwrap_or_else(|| "static".into());
            let seed = fit_seed(
                sc.study.seed,
                &who,
                fraction,
                &format!("screened/{effect}/{}", t.label()),
            );
            let outcome = fit_one(&dsc, &data, seed)?;
            let summary = match &outcome {
                FitOutcome::Fitted { fit } => Some(summarise(fit)),
                FitOutcome::Skipped { .. } => None,
            };
            Ok(ScreenedFit {
                effect,
                class: class.clone(),
                fraction,
                target: t.label(),
                seed,
                n: data.len(),
                outcome,
                summary,
            })
        })
        .collect::<Result<_, StudyError>>()?;
    let mut adr = Vec::new();
    for f in fits.iter().filter(|f| f.effect == "total") {
        let Some(st) = fits
            .iter()
            .find(|s| s.effect == "static" && s.fraction == f.fraction && s.target == f.target)
        else {
            continue;
        };
        let (FitOutcome::Fitted { fit: tot }, FitOutcome::Fitted { fit: sta }) =
            (&f.outcome, &st.outcome)
        else {
            continue;
        };
        for &r in &sc.fit.return_periods_years {
            let a = tot.return_level_draws(r);
            let b = sta.return_level_draws(r);
            let ratio: Vec<f64> = a.iter().zip(&b).map(|(t, s)| t / s).collect();
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            let (tm, sm) = (mean(&a), mean(&b));
            adr.push(Adr {
                class: f.class.clone().unwrap_or_default(),
                fraction: f.fraction,
                target: f.target.clone(),
                period_years: r,
                static_m: sm,
                total_m: tm,
                adr: tm / sm,
                posterior: Summary::of(&ratio),
            });
        }
    }
    Ok(ScreenedFits {
        method: "screened",
        days: series.days.len(),
        days_per_year: sc.study.days_per_year,
        fits,
        adr,
    })
}

/// `fits.json` text of a screened study, with a final newline.
pub fn fits_json(f: &ScreenedFits) -> String {
    let mut s = serde_json::to_string_pretty(f).expect("fits serialize");
    s.push('\n');
    s
}
