//! Declustering of threshold exceedances of a dependent series: the runs method, which keeps
//! each cluster's maximum, and the intervals estimator of the extremal index θ (Ferro & Segers
//! 2003, *Inference for clusters of extreme values*, JRSS B 65(2), 545–556).
//!
//! Runs (Coles 2001, §5.3.2): exceedances of `u` separated by fewer than `r` consecutive
//! non-exceedances belong to one cluster; with a time index, exceedances more than a duration
//! `R` apart start a new cluster (for a regular series with step `Δ` the two agree for
//! `R = rΔ`). The intervals estimator uses the gaps `T_i` between successive exceedance indices
//! (`N` exceedances, `N − 1` gaps):
//!
//! `θ̂ = min(1, 2(Σ T_i)² / ((N − 1) Σ T_i²))` if `max T_i ≤ 2`, else
//! `θ̂ = min(1, 2(Σ (T_i − 1))² / ((N − 1) Σ (T_i − 1)(T_i − 2)))`.
//!
//! It needs no run length; the declustered return level `u + σ/ξ((m λ_u θ̂)^ξ − 1)` (Coles 2001,
//! eq. 5.4 with θ̂ in place of `n_c/n_u`) then uses the GPD of the cluster maxima.

// `!(x > 0.0)` is meant where it appears: NaN must fail the test too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use serde::Serialize;

use crate::error::{EvtError, Param, reason};

/// The run length of the runs method.
#[derive(Debug, Clone, PartialEq)]
pub enum RunLength {
    /// `r ≥ 1` consecutive non-exceedances end a cluster.
    Observations(usize),
    /// Exceedances more than this many seconds apart start a new cluster (needs times).
    Duration {
        /// The duration in seconds.
        seconds: f64,
        /// As the user wrote it (`2d`).
        label: String,
    },
}

/// The clusters of one threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct Clusters {
    /// Each cluster's maximum, in time order.
    pub maxima: Vec<f64>,
    /// Index of each cluster's maximum in the series (the first, if tied).
    pub index: Vec<usize>,
    /// Exceedances in each cluster.
    pub sizes: Vec<usize>,
    /// All exceedances `n_u`.
    pub n_exceed: usize,
}

/// What `decluster` in the JSON reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeclusterInfo {
    /// The run length as given (`3` observations, or a duration such as `2d`).
    pub run: String,
    /// Number of clusters (cluster maxima fitted).
    pub n_clusters: usize,
    /// Exceedances of the threshold before declustering.
    pub n_exceedances: usize,
    /// θ̂ by the intervals estimator (Ferro & Segers 2003).
    pub extremal_index: f64,
    /// `n_clusters/n_exceedances`, the runs estimate of θ, for comparison.
    pub runs_extremal_index: f64,
    /// Mean cluster size `n_u/n_c`.
    pub mean_cluster_size: f64,
}

/// Runs declustering of `series` (in time order) above `u`. `times` (seconds, increasing) are
/// needed for a [`RunLength::Duration`].
pub fn runs_decluster(
    series: &[f64],
    times: Option<&[f64]>,
    u: f64,
    run: &RunLength,
) -> Result<Clusters, EvtError> {
    let new_cluster: Box<dyn Fn(usize, usize) -> bool + '_> = match *run {
        RunLength::Observations(0) => {
            return Err(EvtError::invalid(Param::Decluster, "run length 0; it must be at least 1"));
        }
        RunLength::Observations(r) => Box::new(move |prev, i| i - prev > r),
        RunLength::Duration { seconds, ref label } => {
            if !(seconds > 0.0 && seconds.is_finite()) {
                return Err(EvtError::invalid(
                    Param::Decluster,
                    format!("run length {label} is not a positive duration"),
                ));
            }
            let Some(t) = times else {
                return Err(EvtError::invalid(
                    Param::Decluster,
                    reason!(
                        format!("a duration ({label}) needs a time index ("),
                        Param::TimeColumn,
                        ")"
                    ),
                ));
            };
            if t.len() != series.len() {
                return Err(EvtError::invalid(Param::TimeColumn, "not one time per value"));
            }
            Box::new(move |prev, i| t[i] - t[prev] > seconds)
        }
    };
    let mut c = Clusters { maxima: vec![], index: vec![], sizes: vec![], n_exceed: 0 };
    let mut prev: Option<usize> = None;
    for (i, &x) in series.iter().enumerate() {
        if !(x > u) {
            continue;
        }
        c.n_exceed += 1;
        match prev {
            Some(p) if !new_cluster(p, i) => {
                let k = c.maxima.len() - 1;
                c.sizes[k] += 1;
                if x > c.maxima[k] {
                    c.maxima[k] = x;
                    c.index[k] = i;
                }
            }
            _ => {
                c.maxima.push(x);
                c.index.push(i);
                c.sizes.push(1);
            }
        }
        prev = Some(i);
    }
    Ok(c)
}

/// The intervals estimator of the extremal index from the indices of the exceedances (in
/// increasing order); `None` with fewer than two exceedances.
pub fn extremal_index_intervals(exceedance_index: &[usize]) -> Option<f64> {
    let n = exceedance_index.len();
    if n < 2 {
        return None;
    }
    let gaps = exceedance_index.windows(2).map(|w| (w[1] - w[0]) as f64);
    let max = gaps.clone().fold(0.0f64, f64::max);
    let m = (n - 1) as f64;
    let theta = if max <= 2.0 {
        let (s1, s2) = gaps.fold((0.0, 0.0), |(a, b), t| (a + t, b + t * t));
        2.0 * s1 * s1 / (m * s2)
    } else {
        let (s1, s2) =
            gaps.fold((0.0, 0.0), |(a, b), t| (a + (t - 1.0), b + (t - 1.0) * (t - 2.0)));
        if s2 > 0.0 { 2.0 * s1 * s1 / (m * s2) } else { 1.0 }
    };
    Some(theta.min(1.0))
}

/// The indices of the exceedances of `u` in `series`.
pub fn exceedance_indices(series: &[f64], u: f64) -> Vec<usize> {
    series.iter().enumerate().filter(|(_, x)| **x > u).map(|(i, _)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_by_count_and_by_duration_agree_on_a_regular_series() {
        // Exceedances at 1, 2, 5, 9, 10: with r = 2, the gap 2 → 5 holds 2 non-exceedances
        // (3, 4) and ends the cluster; 5 → 9 holds 3. Clusters {1, 2}, {5}, {9, 10}.
        let x = [0.0, 3.0, 2.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.5, 5.0, 0.0];
        let c = runs_decluster(&x, None, 1.0, &RunLength::Observations(2)).unwrap();
        assert_eq!(c.maxima, vec![3.0, 4.0, 5.0]);
        assert_eq!(c.index, vec![1, 5, 10]);
        assert_eq!(c.sizes, vec![2, 1, 2]);
        // r = 3: 2 → 5 (two in between) no longer ends the cluster.
        let c3 = runs_decluster(&x, None, 1.0, &RunLength::Observations(3)).unwrap();
        assert_eq!(c3.maxima, vec![4.0, 5.0]);
        let t: Vec<f64> = (0..x.len()).map(|i| 3600.0 * i as f64).collect();
        for r in [1usize, 2, 3, 4] {
            let a = runs_decluster(&x, None, 1.0, &RunLength::Observations(r)).unwrap();
            let d = RunLength::Duration { seconds: 3600.0 * r as f64, label: "r h".into() };
            let b = runs_decluster(&x, Some(&t), 1.0, &d).unwrap();
            assert_eq!(a, b, "r = {r}");
        }
        assert!(runs_decluster(&x, None, 1.0, &RunLength::Observations(0)).is_err());
    }

    #[test]
    fn intervals_estimator_by_hand() {
        // Gaps 1, 3, 4, 1 (max > 2): Σ(T−1) = 0+2+3+0 = 5, Σ(T−1)(T−2) = 0+2+6+0 = 8,
        // θ = 2·25/(4·8) = 1.5625 → 1. Gaps 1, 1, 6: Σ(T−1) = 5, Σ(T−1)(T−2) = 20,
        // θ = 2·25/(3·20) = 0.8333. Gaps ≤ 2 (1, 2, 1): 2·16/(3·6) = 1.78 → 1; (1, 1, 1): 2·9/9 → 1.
        assert_eq!(extremal_index_intervals(&[0, 1, 4, 8, 9]), Some(1.0));
        let t = extremal_index_intervals(&[0, 1, 2, 8]).unwrap();
        assert!((t - 50.0 / 60.0).abs() < 1e-15);
        assert_eq!(extremal_index_intervals(&[3]), None);
    }
}
