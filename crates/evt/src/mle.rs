//! Maximum-likelihood fit of the GPD to exceedances.
//!
//! For a fixed `ξ > −1` the score equation in `σ`, `(1 + ξ) Σ yᵢ/(σ + ξyᵢ) = n`, has a single root
//! (its left side falls monotonically from above `n` to 0 over the support), so the likelihood is
//! profiled in `ξ` with a safeguarded 1-D Newton solve for `σ̂(ξ)`; the profile is scanned on a
//! grid and refined by golden section, and the optimum polished by Newton steps on the analytic
//! Hessian. This is robust through `ξ = 0` and up to the `ξ < 0` boundary where the largest
//! exceedance nears `−σ/ξ`, and the same profile gives the likelihood intervals for `ξ`.
//! Below `ξ = −1` the GPD likelihood is unbounded, so the search is restricted to `ξ > −1`.

use serde::{Deserialize, Serialize};

use crate::error::{EvtError, Param};
use crate::gpd;
use crate::special::{chi2_1_quantile, normal_quantile};

/// The lowest `ξ` searched: just above −1, where the likelihood becomes unbounded.
pub const XI_MIN: f64 = -0.999;

/// Where the standard errors of an MLE come from. Serialises as the words the JSON has always
/// carried (`"observed information"`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum SeMethod {
    /// The inverse observed information (the regular case).
    #[serde(rename = "observed information")]
    ObservedInformation,
    /// The GPD fallback when the information is not positive definite: `se_ξ` from the
    /// profile interval's half-width, `se_σ` from the conditional information.
    #[serde(rename = "fallback: profile interval of ξ")]
    ProfileFallback,
    /// No standard errors (GEV, information not positive definite).
    #[serde(rename = "not available: the observed information is not positive definite at the MLE")]
    NotAvailable,
}

impl SeMethod {
    /// The words it serialises as.
    pub fn as_str(self) -> &'static str {
        match self {
            SeMethod::ObservedInformation => "observed information",
            SeMethod::ProfileFallback => "fallback: profile interval of ξ",
            SeMethod::NotAvailable => {
                "not available: the observed information is not positive definite at the MLE"
            }
        }
    }
}

impl std::fmt::Display for SeMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A GPD maximum-likelihood fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpdMle {
    /// Scale `σ̂`.
    pub sigma: f64,
    /// Shape `ξ̂`.
    pub xi: f64,
    /// Standard error of `σ̂` from the observed information.
    pub se_sigma: f64,
    /// Standard error of `ξ̂` from the observed information.
    pub se_xi: f64,
    /// Covariance of `(σ̂, ξ̂)`: the inverse observed information (its σ entries under- or
    /// overflow for data in units beyond ~1e±150; use `se_*` and `corr` there).
    pub cov: [[f64; 2]; 2],
    /// Correlation of `σ̂` and `ξ̂` (scale-free; 0 under the fallback standard errors).
    pub corr: f64,
    /// The maximised log-likelihood.
    pub loglik: f64,
    /// 95 % delta-method (Wald) interval for `ξ`.
    pub xi_ci_delta: [f64; 2],
    /// 95 % profile-likelihood interval for `ξ` (bounds at −1 or `null` when the profile does not
    /// fall far enough inside the searched range).
    pub xi_ci_profile: [Option<f64>; 2],
    /// Where the standard errors come from: the observed information, or the profile fallback
    /// when the information is not positive definite (see [`fit_gpd_mle`]).
    pub se_method: SeMethod,
    /// Number of exceedances fitted.
    pub n: usize,
}

/// `σ̂(ξ)`: the root of the σ-score for fixed `ξ`. `y_max` is the largest exceedance.
pub(crate) fn sigma_hat(y: &[f64], y_max: f64, xi: f64) -> f64 {
    let n = y.len() as f64;
    // h(σ) = (1+ξ)Σ y/(σ+ξy) − n, decreasing in σ on σ > max(0, −ξ y_max).
    let h = |s: f64| (1.0 + xi) * y.iter().map(|&v| v / (s + xi * v)).sum::<f64>() - n;
    // h and h' at once, one pass over the data: each sum takes the terms h and h' would.
    let h_dh = |s: f64| {
        let (mut a, mut b) = (0.0, 0.0);
        for &v in y {
            let d = s + xi * v;
            a += v / d;
            b += v / (d * d);
        }
        ((1.0 + xi) * a - n, -(1.0 + xi) * b)
    };
    let lo0 = if xi < 0.0 { -xi * y_max } else { 0.0 };
    let mut lo = lo0;
    let mean = y.iter().sum::<f64>() / n;
    let mut hi = (lo0 + mean.max(y_max)).max(1e-300);
    while h(hi) > 0.0 {
        hi = lo0 + 2.0 * (hi - lo0);
        if !hi.is_finite() {
            return f64::NAN;
        }
    }
    let mut s = hi;
    for _ in 0..200 {
        let (v, dv) = h_dh(s);
        if v > 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let step = s - v / dv;
        s = if step > lo && step < hi && step.is_finite() { step } else { 0.5 * (lo + hi) };
        if (hi - lo) <= 1e-15 * hi || v.abs() < 1e-13 * n {
            break;
        }
    }
    s
}

/// The profile log-likelihood of `ξ`, with the maximising `σ`.
pub(crate) fn profile_xi(y: &[f64], y_max: f64, xi: f64) -> (f64, f64) {
    let s = sigma_hat(y, y_max, xi);
    if !s.is_finite() {
        return (f64::NEG_INFINITY, s);
    }
    (gpd::log_likelihood(y, s, xi), s)
}

/// Maximise a 1-D function on `[a, b]`: a grid scan, then golden section around the best point.
pub(crate) fn maximize_1d(
    f: &mut dyn FnMut(f64) -> f64,
    a: f64,
    b: f64,
    grid: usize,
    tol: f64,
) -> (f64, f64) {
    let mut best_x = a;
    let mut best_f = f64::NEG_INFINITY;
    let step = (b - a) / grid as f64;
    let mut k_best = 0;
    for k in 0..=grid {
        let x = a + step * k as f64;
        let v = f(x);
        if v > best_f {
            best_f = v;
            best_x = x;
            k_best = k;
        }
    }
    let mut lo = a + step * (k_best.saturating_sub(1)) as f64;
    let mut hi = (a + step * (k_best + 1) as f64).min(b);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    for _ in 0..200 {
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
        if hi - lo < tol * (1.0 + lo.abs()) {
            break;
        }
    }
    let (x, v) = if f1 > f2 { (x1, f1) } else { (x2, f2) };
    if v >= best_f { (x, v) } else { (best_x, best_f) }
}

/// Find `x` in `[a, b]` with `f(x) = 0` by bisection, given `f(a)` and `f(b)` of opposite signs.
pub(crate) fn bisect(f: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let fa = f(a);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        let fm = f(m);
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
        if (b - a).abs() < tol * (1.0 + m.abs()) {
            break;
        }
    }
    0.5 * (a + b)
}

/// Check exceedances and return the scale `c` (their largest value) that [`fit_point`] and
/// [`fit_gpd_mle`] divide them by: the GPD is a scale family (`y/c ~ GPD(σ/c, ξ)`), and on data
/// of order one the sums of the information (`σ²(σ + ξy)²`, `1/σ²`) neither overflow nor
/// underflow, whatever the data's units (1e-300 or 1e150).
fn check_and_scale(y: &[f64]) -> Result<f64, EvtError> {
    if y.len() < 3 {
        return Err(EvtError::invalid(
            Param::Exceedances,
            format!("{} values; at least 3 are needed", y.len()),
        ));
    }
    if let Some((i, &v)) = y.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v > 0.0)) {
        return Err(EvtError::InvalidData { index: i, value: v });
    }
    Ok(y.iter().cloned().fold(f64::MIN, f64::max))
}

/// The ML point estimate `(σ̂, ξ̂)` only: no information or intervals (used by the bootstrap and
/// the automatic threshold).
pub(crate) fn fit_point(y: &[f64]) -> Result<(f64, f64), EvtError> {
    let c = check_and_scale(y)?;
    let ys: Vec<f64> = y.iter().map(|v| v / c).collect();
    let (s, k) = fit_point_unit(&ys);
    Ok((s * c, k))
}

/// [`fit_point`] started from a nearby `(σ, ξ)` (a bootstrap sample drawn from that fit):
/// damped Newton steps on the exact derivatives in `(ln σ, ξ)`, a few likelihood passes instead
/// of the profile scan; falls back to [`fit_point`] when they do not converge inside the
/// searched range, so the result is the same maximum either way.
pub(crate) fn fit_point_from(y: &[f64], start: (f64, f64)) -> Result<(f64, f64), EvtError> {
    use crate::jet::{Jet, Real};
    let c = check_and_scale(y)?;
    let ys: Vec<f64> = y.iter().map(|v| v / c).collect();
    let f = |p: &[f64; 2]| -> Option<Jet<2>> {
        if !(p[1] > XI_MIN && p[1] < 20.0) {
            return None;
        }
        gpd::log_likelihood_r(&ys, Jet::<2>::var(p[0], 0).exp(), Jet::var(p[1], 1))
    };
    let x0 = [(start.0 / c).ln(), start.1];
    if f(&x0).is_some()
        && let Some(o) = crate::optim::maximize(&f, x0, 100)
        && o.converged
        && o.x[1] > XI_MIN + 1e-3
    {
        return Ok((o.x[0].exp() * c, o.x[1]));
    }
    let (s, k) = fit_point_unit(&ys);
    Ok((s * c, k))
}

/// [`fit_point`] on checked data scaled to a largest value of 1.
fn fit_point_unit(y: &[f64]) -> (f64, f64) {
    let y_max = y.iter().cloned().fold(f64::MIN, f64::max);
    let mut prof = |xi: f64| profile_xi(y, y_max, xi).0;
    let mut hi = 1.5;
    let (mut xi, mut _l) = maximize_1d(&mut prof, XI_MIN, hi, 25, 1e-9);
    // A heavier tail than the grid: widen until the optimum is interior.
    while xi > hi - 0.1 && hi < 20.0 {
        hi *= 2.0;
        (xi, _l) = maximize_1d(&mut prof, XI_MIN, hi, 25, 1e-9);
    }
    let mut sigma = sigma_hat(y, y_max, xi);
    // Newton polish on the full likelihood (two or three steps from a 1e-12 bracket).
    for _ in 0..5 {
        let Some((l0, g, h)) = gpd::log_likelihood_derivatives(y, sigma, xi) else { break };
        let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
        if !(det > 0.0 && h[0][0] < 0.0) {
            break;
        }
        let ds = -(h[1][1] * g[0] - h[0][1] * g[1]) / det;
        let dk = -(-h[1][0] * g[0] + h[0][0] * g[1]) / det;
        let (s1, k1) = (sigma + ds, xi + dk);
        if k1 > XI_MIN && gpd::log_likelihood(y, s1, k1) >= l0 - 1e-12 {
            sigma = s1;
            xi = k1;
        } else {
            break;
        }
        if ds.abs() < 1e-14 * sigma && dk.abs() < 1e-14 {
            break;
        }
    }
    (sigma, xi)
}

/// Fit the GPD to exceedances `y` (all > 0) by maximum likelihood.
///
/// The fit runs on `y/c` with `c = max y` and is scaled back exactly (`σ̂ = c·σ̂₁`,
/// `Cov(σ̂, ξ̂)` by `c` and `c²`, `ℓ = ℓ₁ − n ln c`). Where the observed information is not
/// positive definite (ξ̂ at the −1 boundary: uniform-like, two-valued or all-equal exceedances)
/// the standard errors fall back to the profile-likelihood interval's half-width / 1.96 for `ξ`
/// and the conditional information `1/√(−ℓ_σσ)` for `σ`, and `se_method` says so.
pub fn fit_gpd_mle(y: &[f64]) -> Result<GpdMle, EvtError> {
    fit_gpd_mle_with(y, true)
}

/// [`fit_gpd_mle`], optionally without the profile interval of ξ (left `[None, None]`), which
/// costs more than the fit itself (the stability table needs only the covariance).
pub(crate) fn fit_gpd_mle_with(y: &[f64], profile: bool) -> Result<GpdMle, EvtError> {
    let c = check_and_scale(y)?;
    let ys: Vec<f64> = y.iter().map(|v| v / c).collect();
    let (s1, xi) = fit_point_unit(&ys);
    let loglik1 = gpd::log_likelihood(&ys, s1, xi);
    if !loglik1.is_finite() {
        return Err(EvtError::NoConvergence { what: "GPD maximum likelihood".into() });
    }
    let z = normal_quantile(0.975);
    let info = gpd::log_likelihood_derivatives(&ys, s1, xi).map(|(_, _, h)| h);
    // Observed information I = −H; its inverse is the asymptotic covariance.
    let regular = info.and_then(|h| {
        let (a, b, d) = (-h[0][0], -h[0][1], -h[1][1]);
        let det = a * d - b * b;
        (det > 0.0 && a > 0.0).then(|| [[d / det, -b / det], [-b / det, a / det]])
    });
    // The profile interval is needed for the fallback even when not asked for.
    let need_profile = profile || regular.is_none();
    let xi_ci_profile =
        if need_profile { profile_ci_xi(&ys, 1.0, xi, loglik1, 0.95) } else { [None, None] };
    let (cov1, se_method) = match regular {
        Some(cv) => (cv, SeMethod::ObservedInformation),
        None => {
            // Half-width of the profile interval; one-sided where the other bound is missing
            // (at the −1 boundary the lower bound is), and 0.1 when neither exists.
            let half = match xi_ci_profile {
                [Some(lo), Some(hi)] => 0.5 * (hi - lo),
                [None, Some(hi)] => hi - xi,
                [Some(lo), None] => xi - lo,
                [None, None] => 0.1 * z,
            };
            let se_x = (half / z).max(1e-3);
            let hss = info.map_or(f64::NAN, |h| h[0][0]);
            let se_s = if hss < 0.0 { (-1.0 / hss).sqrt() } else { 0.1 * s1 };
            ([[se_s * se_s, 0.0], [0.0, se_x * se_x]], SeMethod::ProfileFallback)
        }
    };
    // In units of 1e-300 the variance of σ̂ (~1e-600) underflows while its sd does not: scale the
    // standard errors, not the variances, and keep the scale-free correlation.
    let cov = [[cov1[0][0] * c * c, cov1[0][1] * c], [cov1[1][0] * c, cov1[1][1]]];
    let (se1, se_xi) = (cov1[0][0].sqrt(), cov1[1][1].sqrt());
    let se_sigma = se1 * c;
    let corr = (cov1[0][1] / (se1 * se_xi)).clamp(-1.0, 1.0);
    let xi_ci_delta = [xi - z * se_xi, xi + z * se_xi];
    Ok(GpdMle {
        sigma: s1 * c,
        xi,
        se_sigma,
        se_xi,
        cov,
        corr,
        loglik: loglik1 - y.len() as f64 * c.ln(),
        xi_ci_delta,
        xi_ci_profile: if profile { xi_ci_profile } else { [None, None] },
        se_method,
        n: y.len(),
    })
}

/// The sd of `a·Z₁ + b·Z₂` for unit-variance `Z₁, Z₂` with correlation `corr`:
/// `√(a² + 2ab·corr + b²)`, factored by `max(|a|, |b|)` so that it neither under- nor overflows
/// when `a`, `b` carry the data's units (delta-method intervals at 1e-300 or 1e200).
pub(crate) fn sd_of_pair(a: f64, b: f64, corr: f64) -> f64 {
    let m = a.abs().max(b.abs());
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let (x, y) = (a / m, b / m);
    m * (x * x + 2.0 * x * y * corr + y * y).max(0.0).sqrt()
}

/// Profile-likelihood interval for `ξ` at level `level`.
fn profile_ci_xi(y: &[f64], y_max: f64, xi: f64, loglik: f64, level: f64) -> [Option<f64>; 2] {
    let cut = loglik - 0.5 * chi2_1_quantile(level);
    let mut f = |k: f64| profile_xi(y, y_max, k).0 - cut;
    let lo = if f(XI_MIN) < 0.0 { Some(bisect(&mut f, XI_MIN, xi, 1e-10)) } else { None };
    let mut top = xi + 0.5;
    while f(top) > 0.0 && top < xi + 50.0 {
        top = xi + 2.0 * (top - xi);
    }
    let hi = if f(top) < 0.0 { Some(bisect(&mut f, xi, top, 1e-10)) } else { None };
    [lo, hi]
}

/// Profile-likelihood interval (level `level`) of the return level `x = u + σ h(ξ)` with
/// `h(ξ) = ((mλ)^ξ − 1)/ξ`, `λ` held fixed: for each candidate `x` the likelihood is maximised over
/// `ξ` with `σ = (x − u)/h(ξ)`. Bounds are `None` where the profile does not fall below the cut
/// within three orders of magnitude of the estimate (typically the upper bound for heavy tails).
pub fn profile_ci_return_level(
    y: &[f64],
    fit: &GpdMle,
    u: f64,
    m_lambda: f64,
    level: f64,
) -> [Option<f64>; 2] {
    let l = m_lambda.ln();
    let r_hat = fit.sigma * crate::gpd::expm1_over(fit.xi, l);
    if r_hat.is_nan() || r_hat <= 0.0 {
        return [None, None];
    }
    let cut = fit.loglik - 0.5 * chi2_1_quantile(level);
    let xi_hi = (fit.xi + 1.5).max(1.5);
    let mut prof = |r: f64| -> f64 {
        let mut f = |k: f64| gpd::log_likelihood(y, r / crate::gpd::expm1_over(k, l), k);
        maximize_1d(&mut f, XI_MIN, xi_hi, 16, 1e-7).1 - cut
    };
    let lo = if prof(r_hat * 1e-3) < 0.0 {
        Some(u + bisect(&mut prof, r_hat * 1e-3, r_hat, 1e-9))
    } else {
        None
    };
    let mut top = r_hat * 1.5;
    while prof(top) > 0.0 && top < r_hat * 1e3 {
        top *= 2.0;
    }
    let hi = if prof(top) < 0.0 { Some(u + bisect(&mut prof, r_hat, top, 1e-9)) } else { None };
    [lo, hi]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_data_give_xi_near_zero_and_mean_sigma() {
        // Exceedances at the exponential quantiles i/(n+1): the fit is close to ξ = 0 and σ̂ is
        // close to the mean; the profile at ξ = 0 is exactly the exponential MLE σ = ȳ.
        let y: Vec<f64> = (1..=200).map(|i| -(1.0 - i as f64 / 201.0f64).ln() * 2.0).collect();
        let mean = y.iter().sum::<f64>() / 200.0;
        let s0 = sigma_hat(&y, y.iter().cloned().fold(0.0, f64::max), 0.0);
        assert!((s0 - mean).abs() < 1e-10 * mean);
        let fit = fit_gpd_mle(&y).unwrap();
        assert!(fit.xi.abs() < 0.1, "xi {}", fit.xi);
        assert!((fit.sigma - 2.0).abs() < 0.2, "sigma {}", fit.sigma);
        // MLE is a stationary point: the gradient vanishes.
        let (_, g, _) = gpd::log_likelihood_derivatives(&y, fit.sigma, fit.xi).unwrap();
        assert!(g[0].abs() < 1e-6 && g[1].abs() < 1e-6, "{g:?}");
    }
}
