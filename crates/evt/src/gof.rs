//! Goodness of fit of a GPD to exceedances: Kolmogorov–Smirnov and Anderson–Darling statistics,
//! the asymptotic KS p-value, parametric-bootstrap p-values, and QQ/PP data.

use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde::Serialize;

use crate::gpd;
use crate::mle::fit_point_from;
use crate::special::kolmogorov_survival;

/// A goodness-of-fit test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GofTest {
    /// The test statistic.
    pub statistic: f64,
    /// The asymptotic p-value for a fully specified distribution (KS); it ignores that the
    /// parameters were estimated and so is conservative. `None` where no such form is used (AD).
    pub p_value: Option<f64>,
    /// The parametric-bootstrap p-value, which accounts for the estimated parameters.
    pub p_value_bootstrap: Option<f64>,
    /// Bootstrap replicates used (0 when not run).
    pub bootstrap: usize,
}

/// One point of the QQ/PP data.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QqPoint {
    /// Plotting position `i/(n+1)`.
    pub p: f64,
    /// The `i`-th smallest exceedance.
    pub empirical: f64,
    /// The fitted GPD's quantile at `p`.
    pub model: f64,
    /// The fitted cdf at the empirical value (PP plot).
    pub model_cdf: f64,
}

/// The KS statistic `D = sup |F_n − F|` of `y` against the GPD(σ, ξ); `y` need not be sorted.
pub fn ks_statistic(y: &[f64], sigma: f64, xi: f64) -> f64 {
    let mut s: Vec<f64> = y.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    ks_sorted(&s, sigma, xi)
}

fn ks_sorted(s: &[f64], sigma: f64, xi: f64) -> f64 {
    ks_sorted_cdf(s, &|v| gpd::cdf(v, sigma, xi))
}

/// The KS statistic of sorted data `s` against any continuous `cdf`.
pub fn ks_sorted_cdf(s: &[f64], cdf: &dyn Fn(f64) -> f64) -> f64 {
    let n = s.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &v) in s.iter().enumerate() {
        let f = cdf(v);
        d = d.max((i as f64 + 1.0) / n - f).max(f - i as f64 / n);
    }
    d
}

/// The Anderson–Darling statistic `A² = −n − (1/n) Σ (2i−1)[ln Fᵢ + ln(1 − F_{n+1−i})]`.
pub fn ad_statistic(y: &[f64], sigma: f64, xi: f64) -> f64 {
    let mut s: Vec<f64> = y.to_vec();
    s.sort_unstable_by(f64::total_cmp);
    ad_sorted(&s, sigma, xi)
}

fn ad_sorted(s: &[f64], sigma: f64, xi: f64) -> f64 {
    ad_sorted_cdf(s, &|v| gpd::cdf(v, sigma, xi), &|v| gpd::survival(v, sigma, xi))
}

/// The AD statistic of sorted data `s` against any continuous distribution, given its `cdf`
/// and its survival function `surv` (accurate in the upper tail).
pub fn ad_sorted_cdf(s: &[f64], cdf: &dyn Fn(f64) -> f64, surv: &dyn Fn(f64) -> f64) -> f64 {
    let n = s.len();
    let nf = n as f64;
    // Clamp away from 0 and 1 so that a point on the support's edge gives a large, finite A².
    let eps = 1e-300;
    let mut acc = 0.0;
    for i in 0..n {
        let f = cdf(s[i]).max(eps);
        let sj = surv(s[n - 1 - i]).max(eps);
        acc += (2.0 * i as f64 + 1.0) * (f.ln() + sj.ln());
    }
    -nf - acc / nf
}

/// The asymptotic KS p-value `P(K > √n D)`.
pub fn ks_p_value(d: f64, n: usize) -> f64 {
    kolmogorov_survival((n as f64).sqrt() * d)
}

/// Parametric-bootstrap p-values of KS and AD: `b` samples of `n` from the fitted GPD, each refitted
/// by ML, so that the reference distribution includes the estimation of `(σ, ξ)`.
/// `p = (1 + #{T* ≥ T})/(b + 1)`. Replicate `r` draws from stream `r` of `seed` and the
/// replicates run in parallel: deterministic in `seed` whatever the thread count.
pub fn bootstrap_p_values(
    n: usize,
    sigma: f64,
    xi: f64,
    ks: f64,
    ad: f64,
    b: usize,
    seed: u64,
) -> (f64, f64) {
    bootstrap_p_values_with(n, sigma, xi, ks, ad, b, seed, &|| {})
}

/// [`bootstrap_p_values`], calling `tick` after each replicate (from any thread).
#[allow(clippy::too_many_arguments)]
pub(crate) fn bootstrap_p_values_with(
    n: usize,
    sigma: f64,
    xi: f64,
    ks: f64,
    ad: f64,
    b: usize,
    seed: u64,
    tick: &(dyn Fn() + Sync),
) -> (f64, f64) {
    use rayon::prelude::*;
    let res: Vec<Option<(bool, bool)>> = (0..b as u64)
        .into_par_iter()
        .map(|r| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(r);
            let mut sample: Vec<f64> = (0..n)
                .map(|_| gpd::quantile(rng.random::<f64>(), sigma, xi).max(f64::MIN_POSITIVE))
                .collect();
            let fit = fit_point_from(&sample, (sigma, xi));
            tick();
            let (fs, fx) = fit.ok()?;
            sample.sort_unstable_by(f64::total_cmp);
            // ks = ∞ (the automatic threshold tests AD only): no KS statistic needed.
            let ks_ge = ks.is_finite() && ks_sorted(&sample, fs, fx) >= ks;
            Some((ks_ge, ad_sorted(&sample, fs, fx) >= ad))
        })
        .collect();
    let used = res.iter().flatten().count();
    let ks_ge = res.iter().flatten().filter(|r| r.0).count();
    let ad_ge = res.iter().flatten().filter(|r| r.1).count();
    ((1 + ks_ge) as f64 / (used + 1) as f64, (1 + ad_ge) as f64 / (used + 1) as f64)
}

/// QQ and PP data of sorted exceedances against the GPD(σ, ξ).
pub fn qq_points(y_sorted: &[f64], sigma: f64, xi: f64) -> Vec<QqPoint> {
    let n = y_sorted.len() as f64;
    y_sorted
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let p = (i as f64 + 1.0) / (n + 1.0);
            QqPoint {
                p,
                empirical: v,
                model: gpd::quantile(p, sigma, xi),
                model_cdf: gpd::cdf(v, sigma, xi),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_perfect_sample() {
        // Data at the model's quantiles i/(n+1): D = 1/(n+1) exactly (max gap at the ends).
        let n = 99;
        let y: Vec<f64> = (1..=n).map(|i| gpd::quantile(i as f64 / 100.0, 1.0, 0.2)).collect();
        let d = ks_statistic(&y, 1.0, 0.2);
        assert!((d - 0.01).abs() < 1e-12, "{d}");
        // A² of uniform plotting positions is small (< 0.2 for n = 99 by direct evaluation of
        // the sum), far below the 5 % point ≈ 2.5.
        assert!(ad_statistic(&y, 1.0, 0.2) < 0.2);
    }

    #[test]
    fn ad_matches_hand_computation() {
        // Three points with F = 0.2, 0.5, 0.9 (exponential σ = 1):
        // A² = −3 − (1/3)[1(ln .2 + ln .1) + 3(ln .5 + ln .5) + 5(ln .9 + ln .8)].
        let y: Vec<f64> = [0.2f64, 0.5, 0.9].iter().map(|p| -(1.0 - p).ln()).collect();
        let want = -3.0
            - ((0.2f64.ln() + 0.1f64.ln())
                + 3.0 * (2.0 * 0.5f64.ln())
                + 5.0 * (0.9f64.ln() + 0.8f64.ln()))
                / 3.0;
        assert!((ad_statistic(&y, 1.0, 0.0) - want).abs() < 1e-12);
    }
}
