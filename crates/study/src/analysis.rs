//! "Fit and report from samples": the one code path shared by `daf run` and `daf merge`. From
//! the rows of `samples.csv` it computes the per-class summaries, the fits, the design codes and
//! the example histories the report draws.

use std::time::Instant;

use serde::Serialize;

use crate::StudyError;
use crate::codes::{CodeFactor, design_codes};
use crate::fits::{FitRecord, fit_all};
use crate::physics::{SampleHistory, StudyContext, run_sample_with_history};
use crate::samples::SampleRow;
use crate::scenario::Measure;

/// Statistics of one measure over the samples of a class at one location.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Roughness class.
    pub class: String,
    /// Output location, fraction of the span.
    pub fraction: f64,
    /// The measure.
    pub measure: Measure,
    /// Samples.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (n − 1).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Per-class totals over its samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClassTotals {
    /// Roughness class.
    pub class: String,
    /// Samples.
    pub samples: usize,
    /// Mean vehicles per sample.
    pub mean_vehicles: f64,
    /// Heaviest GVW over the class, kN.
    pub heaviest_gvw_kn: f64,
    /// Contact-loss events over the class.
    pub contact_losses: u64,
    /// Samples with at least one contact loss.
    pub samples_with_contact_loss: usize,
}

impl Analysis {
    /// The summary of `measure` for `class` at `fraction`, if the class has rows there.
    pub fn summary(&self, class: &str, fraction: f64, measure: Measure) -> Option<&Summary> {
        find_summary(&self.summaries, class, fraction, measure)
    }
}

/// The summary of `measure` for `class` at `fraction` among `summaries`.
pub fn find_summary<'a>(
    summaries: &'a [Summary],
    class: &str,
    fraction: f64,
    measure: Measure,
) -> Option<&'a Summary> {
    summaries.iter().find(|s| s.class == class && s.fraction == fraction && s.measure == measure)
}

/// Everything the report needs besides the scenario.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// All rows, sorted.
    pub rows: Vec<SampleRow>,
    /// Summaries per class × location × measure (both measures always).
    pub summaries: Vec<Summary>,
    /// Totals per class.
    pub totals: Vec<ClassTotals>,
    /// The fits.
    pub fits: Vec<FitRecord>,
    /// Design codes for the bridge's span and first frequency.
    pub codes: Vec<CodeFactor>,
    /// First bending frequency, Hz.
    pub f1_hz: f64,
    /// Example ΔD histories (Fig. 7).
    pub examples: Vec<SampleHistory>,
    /// Wall time of the fits, s.
    pub statistics_s: f64,
    /// Wall time of re-simulating the examples, s.
    pub examples_s: f64,
}

fn stats(v: &[f64]) -> (f64, f64, f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), min, max)
}

/// Summaries of both measures per class × location.
pub fn summarise(ctx: &StudyContext, rows: &[SampleRow]) -> Vec<Summary> {
    let sc = &ctx.scenario;
    let mut out = Vec::new();
    for c in &sc.study.classes {
        for &f in &sc.output.locations {
            for m in [Measure::Daf, Measure::DafN] {
                let v = crate::fits::column(rows, c, f, m);
                if v.is_empty() {
                    continue;
                }
                let (mean, sd, min, max) = stats(&v);
                out.push(Summary {
                    class: c.clone(),
                    fraction: f,
                    measure: m,
                    n: v.len(),
                    mean,
                    sd,
                    min,
                    max,
                });
            }
        }
    }
    out
}

/// Totals per class (taken from the first location's rows: per-sample columns repeat per row).
pub fn totals(ctx: &StudyContext, rows: &[SampleRow]) -> Vec<ClassTotals> {
    let f0 = ctx.scenario.output.locations[0];
    ctx.scenario
        .study
        .classes
        .iter()
        .map(|c| {
            let r: Vec<&SampleRow> =
                rows.iter().filter(|r| &r.class == c && r.fraction == f0).collect();
            ClassTotals {
                class: c.clone(),
                samples: r.len(),
                mean_vehicles: r.iter().map(|r| r.vehicles as f64).sum::<f64>()
                    / r.len().max(1) as f64,
                heaviest_gvw_kn: r.iter().map(|r| r.heaviest_gvw_kn).fold(0.0, f64::max),
                contact_losses: r.iter().map(|r| r.contact_losses).sum(),
                samples_with_contact_loss: r.iter().filter(|r| r.contact_losses > 0).count(),
            }
        })
        .collect()
}

/// Fit and summarise `rows` (all samples of the study), and re-simulate the example samples.
pub fn analyse(ctx: &StudyContext, rows: Vec<SampleRow>) -> Result<Analysis, StudyError> {
    analyse_with(ctx, rows, Vec::new())
}

/// [`analyse`] given the example histories already at hand (those the sample stage kept,
/// [`crate::runner::SampleSet::examples`]): only the missing ones are re-simulated.
pub fn analyse_with(
    ctx: &StudyContext,
    rows: Vec<SampleRow>,
    kept: Vec<SampleHistory>,
) -> Result<Analysis, StudyError> {
    let sc = &ctx.scenario;
    let t0 = Instant::now();
    let fits = fit_all(sc, &rows)?;
    let statistics_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let examples = example_histories_with(ctx, kept)?;
    let examples_s = t1.elapsed().as_secs_f64();
    let (axles, source) = csa_axles(ctx);
    let mut codes = design_codes(ctx.span(), ctx.f1_hz, axles, sc.is_paper_case());
    if let Some(c) = codes.iter_mut().find(|c| c.code.starts_with("CSA")) {
        c.rule.push_str(&format!(" ({source})"));
    }
    Ok(Analysis {
        summaries: summarise(ctx, &rows),
        totals: totals(ctx, &rows),
        fits,
        codes,
        f1_hz: ctx.f1_hz,
        examples,
        rows,
        statistics_s,
        examples_s,
    })
}

/// The design-vehicle axle count of CSA S6 and where it came from: `codes.csa_axles` when set,
/// else the axle count with the largest share of the traffic mix, or of the WIM record's
/// vehicles (ties: fewer axles).
pub fn csa_axles(ctx: &StudyContext) -> (usize, String) {
    if let Some(n) = ctx.scenario.codes.csa_axles {
        return (n, "codes.csa_axles".into());
    }
    if let Some(w) = &ctx.wim {
        let counts = w.by_axles();
        let total: usize = counts.values().sum();
        let (n, c) = counts
            .iter()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            .map_or((2, 0), |(&a, &c)| (a, c));
        let pct = 100.0 * c as f64 / total.max(1) as f64;
        return (n, format!("the most common axle count of the WIM record, {pct:.1} % of it"));
    }
    let mut by_axles: Vec<(usize, f64)> = Vec::new();
    for (class, ty) in ctx.scenario.traffic.classes.iter().zip(&ctx.types) {
        let n = ty.params.axles.len();
        match by_axles.iter_mut().find(|(a, _)| *a == n) {
            Some((_, s)) => *s += class.share,
            None => by_axles.push((n, class.share)),
        }
    }
    let total: f64 = by_axles.iter().map(|(_, s)| s).sum();
    let best = by_axles
        .iter()
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .unwrap_or((2, 0.0));
    let pct = if total > 0.0 { 100.0 * best.1 / total } else { 0.0 };
    (best.0, format!("the most common axle count of the traffic mix, {pct:.1} % of it"))
}

/// The ΔD histories of the first `study.examples` samples of each class, re-simulated from their
/// seeds (identical to the runs that produced their rows).
pub fn example_histories(ctx: &StudyContext) -> Result<Vec<SampleHistory>, StudyError> {
    example_histories_with(ctx, Vec::new())
}

/// [`example_histories`], taking those in `kept` as they are (the same histories: a sample is
/// a pure function of its seeds) and re-simulating the others.
pub fn example_histories_with(
    ctx: &StudyContext,
    mut kept: Vec<SampleHistory>,
) -> Result<Vec<SampleHistory>, StudyError> {
    use rayon::prelude::*;
    let st = &ctx.scenario.study;
    let n = st.examples.min(st.samples);
    let jobs: Vec<(String, usize)> =
        st.classes.iter().flat_map(|c| (0..n).map(move |i| (c.clone(), i))).collect();
    let missing: Vec<&(String, usize)> = jobs
        .iter()
        .filter(|(c, i)| !kept.iter().any(|h| &h.class == c && h.sample == *i))
        .collect();
    let fresh: Vec<SampleHistory> = missing
        .par_iter()
        .map(|(c, i)| run_sample_with_history(ctx, c, *i).map(|(_, h)| h))
        .collect::<Result<_, _>>()?;
    kept.extend(fresh);
    // In the order the report expects: class by class, then by sample.
    let order = |h: &SampleHistory| {
        (st.classes.iter().position(|c| *c == h.class).unwrap_or(usize::MAX), h.sample)
    };
    kept.retain(|h| order(h).0 != usize::MAX && h.sample < n);
    kept.sort_by_key(order);
    kept.dedup_by_key(|h| order(h));
    Ok(kept)
}
