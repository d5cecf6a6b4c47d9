//! Threshold tools: the mean residual life plot, parameter stability, and the choice of the
//! threshold by value, by quantile or automatically.
//!
//! The automatic rule is ForwardStop (Bader, Yan & Zhang 2018, *Automated threshold selection for
//! extreme value analysis via ordered goodness-of-fit tests with adjustment for false discovery
//! rate*, Ann. Appl. Stat. 12(1)): Anderson–Darling tests of the GPD at increasing candidate
//! thresholds, with p-values from a parametric bootstrap, and the false-discovery-rate stopping
//! rule of G'Sell et al. (2016). It is a published, reproducible replacement for reading the MRL
//! plot by eye: it picks the lowest threshold above which the GPD is not rejected, while
//! controlling the rate of wrongly rejected lower thresholds. `docs/evt.md` gives the reasons.

use std::str::FromStr;

use serde::Serialize;

use crate::error::{EvtError, Param, Piece, reason};
use crate::gof::{ad_statistic, bootstrap_p_values_with};
use crate::mle::{fit_gpd_mle_with, fit_point, sd_of_pair};
use crate::special::normal_quantile;

/// How the threshold is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThresholdSpec {
    /// A given value `u`.
    Value(f64),
    /// The empirical quantile of the data at probability `p` (`q0.85`).
    Quantile(f64),
    /// ForwardStop with Anderson–Darling tests (see the module docs).
    Auto,
}

impl FromStr for ThresholdSpec {
    type Err = EvtError;
    /// `1.25`, `q0.85` or `auto`.
    fn from_str(s: &str) -> Result<Self, EvtError> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(ThresholdSpec::Auto);
        }
        let bad = || {
            EvtError::invalid(
                Param::Threshold,
                format!("`{s}` is not a number, a quantile like q0.85, or auto"),
            )
        };
        if let Some(q) = t.strip_prefix('q').or_else(|| t.strip_prefix('Q')) {
            let p: f64 = q.parse().map_err(|_| bad())?;
            if !(p > 0.0 && p < 1.0) {
                return Err(EvtError::invalid(
                    Param::Threshold,
                    format!("quantile {p} is not in (0, 1)"),
                ));
            }
            return Ok(ThresholdSpec::Quantile(p));
        }
        let v: f64 = t.parse().map_err(|_| bad())?;
        if !v.is_finite() {
            return Err(bad());
        }
        Ok(ThresholdSpec::Value(v))
    }
}

/// One row of the mean residual life table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MrlRow {
    /// Candidate threshold `u`.
    pub threshold: f64,
    /// Number of data above `u`.
    pub n_exceed: usize,
    /// Mean of `x − u` over `x > u`.
    pub mean_excess: f64,
    /// Lower 95 % bound (normal approximation, `ē − 1.96 s/√n_u`).
    pub lo: f64,
    /// Upper 95 % bound.
    pub hi: f64,
}

/// One row of the parameter-stability table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityRow {
    /// Candidate threshold `u`.
    pub threshold: f64,
    /// Number of data above `u`.
    pub n_exceed: usize,
    /// Modified scale `σ* = σ − ξu`, constant above a valid threshold.
    pub sigma_star: f64,
    /// 95 % delta-method bounds of `σ*`.
    pub sigma_star_lo: f64,
    /// Upper bound of `σ*`.
    pub sigma_star_hi: f64,
    /// Shape `ξ`.
    pub xi: f64,
    /// 95 % Wald bounds of `ξ`.
    pub xi_lo: f64,
    /// Upper bound of `ξ`.
    pub xi_hi: f64,
}

/// The empirical quantile (type 7, linear interpolation) of sorted data; `p` is clamped to
/// `[0, 1]` (NaN gives NaN). At an integer position the order statistic itself is returned, so a
/// finite quantile next to an infinite value stays finite.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() || p.is_nan() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let i = (h.floor() as usize).min(sorted.len() - 1);
    let j = (i + 1).min(sorted.len() - 1);
    type7(sorted[i], sorted[j], h - i as f64)
}

/// Linear interpolation between neighbouring order statistics, exact at `frac = 0` (where
/// `lo + 0·(∞ − lo)` would be NaN).
pub(crate) fn type7(lo: f64, hi: f64, frac: f64) -> f64 {
    if frac == 0.0 { lo } else { lo + frac * (hi - lo) }
}

/// Exceedances `x − u` of `x > u`.
pub fn exceedances(data: &[f64], u: f64) -> Vec<f64> {
    data.iter().filter(|&&x| x > u).map(|&x| x - u).collect()
}

/// A grid of `points` thresholds from the 5 % quantile to the value leaving 10 exceedances
/// (or as close as the data allow).
pub fn threshold_grid(sorted: &[f64], points: usize) -> Vec<f64> {
    let n = sorted.len();
    if n < 3 || points == 0 {
        return Vec::new();
    }
    let lo = quantile_sorted(sorted, 0.05);
    let hi = sorted[n.saturating_sub(11).max(1)];
    if hi.is_nan() || hi <= lo || points == 1 {
        return vec![lo];
    }
    (0..points).map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64).collect()
}

/// The mean residual life (mean excess) with 95 % intervals at each threshold with ≥ 2 exceedances.
pub fn mean_residual_life(data: &[f64], thresholds: &[f64]) -> Vec<MrlRow> {
    let z = normal_quantile(0.975);
    thresholds
        .iter()
        .filter_map(|&u| {
            let e = exceedances(data, u);
            if e.len() < 2 {
                return None;
            }
            let n = e.len() as f64;
            let m = crate::diagnostics::mean(&e);
            let var = crate::diagnostics::var(&e);
            let h = z * (var / n).sqrt();
            Some(MrlRow { threshold: u, n_exceed: e.len(), mean_excess: m, lo: m - h, hi: m + h })
        })
        .collect()
}

/// GPD fits over thresholds with at least 10 exceedances: `σ*` and `ξ` with 95 % intervals.
pub fn parameter_stability(data: &[f64], thresholds: &[f64]) -> Vec<StabilityRow> {
    use rayon::prelude::*;
    let z = normal_quantile(0.975);
    // Independent fits: parallel, collected in order, so the table does not depend on threads.
    thresholds
        .par_iter()
        .filter_map(|&u| {
            let e = exceedances(data, u);
            if e.len() < 10 {
                return None;
            }
            let f = fit_gpd_mle_with(&e, false).ok()?;
            let ss = f.sigma - f.xi * u;
            // Var(σ − ξu) = Var σ − 2u Cov + u² Var ξ, in sds and the correlation (no under- or
            // overflow of the variances in extreme units).
            let hs = z * sd_of_pair(f.se_sigma, -u * f.se_xi, f.corr);
            let hx = z * f.se_xi;
            Some(StabilityRow {
                threshold: u,
                n_exceed: e.len(),
                sigma_star: ss,
                sigma_star_lo: ss - hs,
                sigma_star_hi: ss + hs,
                xi: f.xi,
                xi_lo: f.xi - hx,
                xi_hi: f.xi + hx,
            })
        })
        .collect()
}

/// The outcome of ForwardStop: the chosen threshold and the tests behind it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutoThreshold {
    /// The chosen threshold.
    pub threshold: f64,
    /// Candidate thresholds, ascending.
    pub candidates: Vec<f64>,
    /// Bootstrap AD p-value at each candidate.
    pub p_values: Vec<f64>,
    /// Number of rejected (lowest) candidates.
    pub rejected: usize,
    /// True when ForwardStop rejected every candidate and the highest was taken anyway.
    pub all_rejected: bool,
}

/// ForwardStop level α (Bader et al. use 0.05 and 0.10).
pub const FORWARD_STOP_ALPHA: f64 = 0.05;
/// Candidate thresholds tried by the automatic rule.
pub const AUTO_CANDIDATES: usize = 20;
/// Bootstrap replicates per candidate in the automatic rule.
pub const AUTO_BOOTSTRAP: usize = 199;

/// The error for data too short for the automatic rule, whose candidates run from `n/2` down
/// to `min_exceedances` exceedances.
fn too_few_for_auto(n: usize, min_exceedances: usize) -> EvtError {
    EvtError::invalid(
        Param::Threshold,
        reason!(
            Piece::Setting(Param::Threshold, "auto".into()),
            format!(
                " needs at least 2×min-exceedances = {} values; got {n} (give a value or a \
                 quantile, or lower ",
                2 * min_exceedances
            ),
            Param::MinExceedances,
            ")"
        ),
    )
}

/// Choose a threshold by ForwardStop over candidates at equally spaced exceedance counts from
/// half the data down to `min_exceedances`.
pub fn auto_threshold(
    sorted: &[f64],
    min_exceedances: usize,
    seed: u64,
) -> Result<AutoThreshold, EvtError> {
    auto_threshold_with(sorted, min_exceedances, seed, &|_, _| {})
}

/// [`auto_threshold`], reporting `(bootstrap replicates done, total)` to `progress` (from any
/// thread). Candidates and their replicates run in parallel; each candidate has its own seed
/// and each replicate its own stream of it, so the choice does not depend on the thread count.
pub fn auto_threshold_with(
    sorted: &[f64],
    min_exceedances: usize,
    seed: u64,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<AutoThreshold, EvtError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let n = sorted.len();
    let k_hi = n / 2;
    if k_hi < min_exceedances || n < 2 {
        return Err(too_few_for_auto(n, min_exceedances));
    }
    // Candidate with k exceedances: midway between the (k+1)-th and k-th largest values.
    let mut ks: Vec<usize> = (0..AUTO_CANDIDATES)
        .map(|i| {
            let t = i as f64 / (AUTO_CANDIDATES - 1) as f64;
            (k_hi as f64 + t * (min_exceedances as f64 - k_hi as f64)).round() as usize
        })
        .collect();
    ks.dedup();
    let total = ks.len() * AUTO_BOOTSTRAP;
    let done = AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let tested: Vec<Option<(f64, f64)>> = ks
        .par_iter()
        .enumerate()
        .map(|(i, &k)| {
            let u = 0.5 * (sorted[n - k - 1] + sorted[n - k]);
            let e = exceedances(sorted, u);
            if e.len() < min_exceedances.max(3) {
                for _ in 0..AUTO_BOOTSTRAP {
                    tick();
                }
                return Ok(None);
            }
            // The point estimate is all the test needs (no information or profile interval).
            let (sigma, xi) = fit_point(&e)?;
            let a2 = ad_statistic(&e, sigma, xi);
            // Each candidate has its own seed, so the choice is reproducible.
            let (_, p) = bootstrap_p_values_with(
                e.len(),
                sigma,
                xi,
                f64::INFINITY,
                a2,
                AUTO_BOOTSTRAP,
                seed ^ (0x5EED_0000 + i as u64),
                &tick,
            );
            Ok(Some((u, p)))
        })
        .collect::<Result<_, EvtError>>()?;
    let (candidates, p_values): (Vec<f64>, Vec<f64>) = tested.into_iter().flatten().unzip();
    if candidates.is_empty() {
        // Ties: no candidate leaves enough values strictly above it.
        return Err(EvtError::invalid(
            Param::Threshold,
            reason!(
                Piece::Setting(Param::Threshold, "auto".into()),
                format!(
                    ": no candidate threshold leaves {min_exceedances} values above it (too many \
                     tied values among the largest {k_hi}); give a value or a quantile"
                )
            ),
        ));
    }
    // ForwardStop: reject the first k̂ = max{k : −(1/k) Σ_{i≤k} ln(1 − pᵢ) ≤ α} hypotheses.
    let mut rejected = 0;
    let mut acc = 0.0;
    for (k, &p) in p_values.iter().enumerate() {
        acc += -(1.0 - p).ln();
        if acc / (k as f64 + 1.0) <= FORWARD_STOP_ALPHA {
            rejected = k + 1;
        }
    }
    let all_rejected = rejected >= candidates.len();
    let pick = rejected.min(candidates.len() - 1);
    Ok(AutoThreshold { threshold: candidates[pick], candidates, p_values, rejected, all_rejected })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_threshold_specs() {
        assert_eq!("1.25".parse::<ThresholdSpec>().unwrap(), ThresholdSpec::Value(1.25));
        assert_eq!("q0.85".parse::<ThresholdSpec>().unwrap(), ThresholdSpec::Quantile(0.85));
        assert_eq!("auto".parse::<ThresholdSpec>().unwrap(), ThresholdSpec::Auto);
        assert!("q1.5".parse::<ThresholdSpec>().is_err());
        assert!("abc".parse::<ThresholdSpec>().is_err());
        assert!("NaN".parse::<ThresholdSpec>().is_err());
    }

    #[test]
    fn mrl_of_exponential_is_flat_at_sigma() {
        // Exponential data have mean excess σ at every threshold (memorylessness); with the
        // data at exact quantiles of σ = 2 the mean excess stays within 10 % of 2 until few
        // points remain.
        let data: Vec<f64> = (1..=2000).map(|i| -2.0 * (1.0 - i as f64 / 2001.0f64).ln()).collect();
        let rows = mean_residual_life(&data, &[0.5, 1.0, 2.0, 4.0]);
        for r in rows {
            assert!((r.mean_excess - 2.0).abs() < 0.2, "{r:?}");
            assert!(r.lo < r.mean_excess && r.mean_excess < r.hi);
        }
    }
}
