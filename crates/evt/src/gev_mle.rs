//! Maximum-likelihood fit of the GEV to block maxima, with observed-information standard errors
//! and profile-likelihood intervals for `ξ` and for return levels.
//!
//! The GEV is a location–scale family, so the fit runs on `(x − a)/b` with `a` the mean and `b`
//! the standard deviation of the maxima and is mapped back exactly (`μ = a + bμ₁`, `σ = bσ₁`,
//! covariances by `b` and `b²`, `ℓ = ℓ₁ − n ln b`): data in any units are fitted on numbers of
//! order one. The optimiser ([`crate::optim`]) works in `(μ, ln σ, ξ)` with the exact gradient
//! and Hessian of the likelihood, from the Gumbel moment estimates and from two more starting
//! shapes; the best optimum is kept. `ξ` is searched above −0.999: below −1 the GEV likelihood
//! is unbounded (as for the GPD).

// `!(x > 0.0)` is meant where it appears: NaN must fail the test too. Dense small-matrix and lane arithmetic reads best with explicit indices.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)]

use serde::Serialize;

use crate::error::{EvtError, Param};
use crate::gev::{expm1_over_r, log_likelihood_r, return_period_l};
use crate::jet::{Jet, Real};
use crate::mle::{SeMethod, XI_MIN, bisect};
use crate::optim::{inverse_spd, maximize};
use crate::special::{chi2_1_quantile, normal_quantile};

/// Fewest block maxima accepted by [`fit_gev_mle`] and the block-maxima analysis.
pub const MIN_BLOCKS: usize = 10;

/// A GEV maximum-likelihood fit. Serialises to `mle` of `daf fit --method bm --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GevMle {
    /// Location `μ̂`.
    pub mu: f64,
    /// Scale `σ̂`.
    pub sigma: f64,
    /// Shape `ξ̂` (`ξ > 0` heavy tail; scipy's `c` is `−ξ`).
    pub xi: f64,
    /// Standard error of `μ̂` (observed information).
    pub se_mu: f64,
    /// Standard error of `σ̂`.
    pub se_sigma: f64,
    /// Standard error of `ξ̂`.
    pub se_xi: f64,
    /// Covariance of `(μ̂, σ̂, ξ̂)`, the inverse observed information.
    pub cov: [[f64; 3]; 3],
    /// The maximised log-likelihood.
    pub loglik: f64,
    /// 95 % Wald interval of `ξ`.
    pub xi_ci_delta: [f64; 2],
    /// 95 % profile-likelihood interval of `ξ` (`null` where the profile does not fall far
    /// enough within the searched range).
    pub xi_ci_profile: [Option<f64>; 2],
    /// The observed information, or [`SeMethod::NotAvailable`].
    pub se_method: SeMethod,
    /// Number of block maxima.
    pub n: usize,
}

impl GevMle {
    /// The parameters as an array `(μ, σ, ξ)`.
    pub fn params(&self) -> [f64; 3] {
        [self.mu, self.sigma, self.xi]
    }
}

/// The log-likelihood on standardised data in `(μ, ln σ, ξ)`, as a jet; `None` outside the
/// support or the searched `ξ` range.
fn ll_log_sigma(x: &[f64], p: &[f64; 3]) -> Option<Jet<3>> {
    if !(p[2] > XI_MIN && p[2] < 50.0) {
        return None;
    }
    let s = Jet::<3>::var(p[1], 1).exp();
    log_likelihood_r(x, Jet::var(p[0], 0), s, Jet::var(p[2], 2))
}

/// Standardise `x`: `(a, b)` with `x₁ = (x − a)/b`.
fn standardise(x: &[f64]) -> Result<(f64, f64, Vec<f64>), EvtError> {
    if x.len() < MIN_BLOCKS {
        return Err(EvtError::invalid(
            Param::Blocks,
            format!("{} block maxima; at least {MIN_BLOCKS} are needed", x.len()),
        ));
    }
    if let Some((i, &v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EvtError::InvalidData { index: i, value: v });
    }
    let n = x.len() as f64;
    let a = x.iter().sum::<f64>() / n;
    let b = (x.iter().map(|v| (v - a) * (v - a)).sum::<f64>() / (n - 1.0)).sqrt();
    if !(b > 0.0 && b.is_finite()) {
        return Err(EvtError::invalid(
            Param::Blocks,
            "all block maxima are equal (or their spread overflows): no GEV can be fitted",
        ));
    }
    Ok((a, b, x.iter().map(|v| (v - a) / b).collect()))
}

/// The ML point estimate on standardised data, in `(μ, ln σ, ξ)`.
fn fit_standardised(x: &[f64]) -> Result<[f64; 3], EvtError> {
    // Gumbel moments of data with mean 0 and sd 1: σ = √6/π, μ = −γσ.
    let s0 = 6f64.sqrt() / std::f64::consts::PI;
    let m0 = -0.577_215_664_901_532_9 * s0;
    let f = |p: &[f64; 3]| ll_log_sigma(x, p);
    let mut best: Option<([f64; 3], f64)> = None;
    for k0 in [0.0, -0.3, 0.3] {
        let start = [m0, s0.ln(), k0];
        if f(&start).is_none() {
            continue;
        }
        if let Some(o) = maximize(&f, start, 500)
            && o.converged
            && best.is_none_or(|(_, v)| o.f.v > v + 1e-12)
        {
            best = Some((o.x, o.f.v));
        }
    }
    best.map(|b| b.0)
        .ok_or_else(|| EvtError::NoConvergence { what: "GEV maximum likelihood".into() })
}

/// The ML point estimate `[μ̂, σ̂, ξ̂]` only (no information or intervals; the bootstrap).
pub fn fit_gev_point(x: &[f64]) -> Result<[f64; 3], EvtError> {
    let (a, b, xs) = standardise(x)?;
    let p = fit_standardised(&xs)?;
    Ok([a + b * p[0], b * p[1].exp(), p[2]])
}

/// Fit the GEV to block maxima `x` (at least [`MIN_BLOCKS`]) by maximum likelihood.
pub fn fit_gev_mle(x: &[f64]) -> Result<GevMle, EvtError> {
    let (a, b, xs) = standardise(x)?;
    let p = fit_standardised(&xs)?;
    let (m1, s1, k) = (p[0], p[1].exp(), p[2]);
    let j = log_likelihood_r(&xs, Jet::<3>::var(m1, 0), Jet::var(s1, 1), Jet::var(k, 2))
        .ok_or_else(|| EvtError::NoConvergence { what: "GEV maximum likelihood".into() })?;
    let mut info = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            info[r][c] = -j.h[r][c];
        }
    }
    let z = normal_quantile(0.975);
    let (cov1, se_method) = match inverse_spd(info) {
        Some(c) => (c, SeMethod::ObservedInformation),
        None => ([[f64::NAN; 3]; 3], SeMethod::NotAvailable),
    };
    // Back to data units: μ = a + bμ₁, σ = bσ₁.
    let scale = [b, b, 1.0];
    let mut cov = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            cov[r][c] = cov1[r][c] * scale[r] * scale[c];
        }
    }
    let loglik = j.v - x.len() as f64 * b.ln();
    let xi_ci_profile = profile_ci_xi(&xs, &p, j.v, 0.95);
    let se_xi = cov[2][2].sqrt();
    Ok(GevMle {
        mu: a + b * m1,
        sigma: b * s1,
        xi: k,
        se_mu: cov[0][0].sqrt(),
        se_sigma: cov[1][1].sqrt(),
        se_xi,
        cov,
        loglik,
        xi_ci_delta: [k - z * se_xi, k + z * se_xi],
        xi_ci_profile,
        se_method,
        n: x.len(),
    })
}

/// The log-likelihood of `x` at `(μ, σ, ξ)` (−∞ outside the support), for callers that hold a
/// fit: the profile of anything is a maximisation of this.
fn profile_max2(f: &dyn Fn(&[f64; 2]) -> Option<Jet<2>>, start: &mut [f64; 2]) -> f64 {
    match maximize(f, *start, 200) {
        Some(o) => {
            *start = o.x;
            o.f.v
        }
        None => f64::NEG_INFINITY,
    }
}

/// Walk from the estimate `t_hat` in steps of `step` (doubling) until `prof` falls below zero,
/// then bisect; `None` when it does not within `limit`.
fn profile_bound(
    prof: &mut dyn FnMut(f64) -> f64,
    t_hat: f64,
    step: f64,
    limit: f64,
) -> Option<f64> {
    let mut inner = t_hat;
    let mut d = step;
    for _ in 0..60 {
        let mut t = t_hat + d;
        if (d > 0.0 && t > limit) || (d < 0.0 && t < limit) {
            t = limit;
        }
        let v = prof(t);
        if v < 0.0 {
            return Some(root_illinois(prof, inner, t, v));
        }
        if t == limit {
            return None;
        }
        inner = t;
        d *= 1.6;
    }
    None
}

/// The root of `f` between `a` (`f > 0`) and `b` (`f(b) = fb < 0`) by the Illinois variant of
/// regula falsi: superlinear on the smooth profile deviance (≈ 6–10 evaluations to 1e-10
/// against ≈ 35 for bisection), and never leaves the bracket.
fn root_illinois(f: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64, mut fb: f64) -> f64 {
    let mut fa = f(a);
    if !(fa > 0.0) {
        return bisect(f, a, b, 1e-10);
    }
    let mut side = 0;
    for _ in 0..100 {
        let c = b - fb * (b - a) / (fb - fa);
        let c = if c.is_finite() && (c - a) * (c - b) < 0.0 { c } else { 0.5 * (a + b) };
        let fc = f(c);
        if (fc < 0.0) == (fb < 0.0) {
            // c replaces b on b's side; halve the retained end's value when this repeats.
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = b;
            fa = fb;
            b = c;
            fb = fc;
            side = 1;
        }
        if (b - a).abs() < 1e-10 * (1.0 + b.abs()) || fc == 0.0 {
            return c;
        }
    }
    0.5 * (a + b)
}

/// Profile-likelihood interval of `ξ` on standardised data (`p` the optimum in `(μ, ln σ, ξ)`).
fn profile_ci_xi(xs: &[f64], p: &[f64; 3], ll: f64, level: f64) -> [Option<f64>; 2] {
    let cut = ll - 0.5 * chi2_1_quantile(level);
    let bound = |dir: f64, limit: f64| {
        let mut warm = [p[0], p[1]];
        let mut prof = |k: f64| {
            let f = |q: &[f64; 2]| -> Option<Jet<2>> {
                if !(k > XI_MIN) {
                    return None;
                }
                let s = Jet::<2>::var(q[1], 1).exp();
                log_likelihood_r(xs, Jet::var(q[0], 0), s, Jet::cst(k))
            };
            profile_max2(&f, &mut warm) - cut
        };
        profile_bound(&mut prof, p[2], dir * 0.05, limit)
    };
    [bound(-1.0, XI_MIN), bound(1.0, p[2] + 10.0)]
}

/// The `T`-block return level's delta-method standard error from a fit:
/// `∇z = (1, h, σ h'(ξ))` with `h = (e^{ξl} − 1)/ξ`, `l = −ln(−ln(1 − 1/T))`.
pub fn return_level_se(fit: &GevMle, period: f64) -> f64 {
    let l = return_period_l(period);
    let h = expm1_over_r(Jet::<1>::var(fit.xi, 0), l);
    let g = [1.0, h.v, fit.sigma * h.g[0]];
    let mut v = 0.0;
    for r in 0..3 {
        for c in 0..3 {
            v += g[r] * fit.cov[r][c] * g[c];
        }
    }
    v.max(0.0).sqrt()
}

/// Profile-likelihood interval (level `level`) of the `T`-block return level of the maxima
/// `x`: for each candidate level `z` the likelihood is maximised over `(σ, ξ)` with
/// `μ = z − σ(e^{ξl} − 1)/ξ`. A bound is `None` where the profile does not fall below the cut
/// within 50 delta-method standard errors (or 10 σ̂ without them).
pub fn profile_ci_return_level(
    x: &[f64],
    fit: &GevMle,
    period: f64,
    level: f64,
) -> Result<[Option<f64>; 2], EvtError> {
    let (a, b, xs) = standardise(x)?;
    let l = return_period_l(period);
    let (m1, s1, k) = ((fit.mu - a) / b, fit.sigma / b, fit.xi);
    let z_hat = m1 + s1 * expm1_over_r(k, l);
    let ll = log_likelihood_r(&xs, m1, s1, k).ok_or_else(|| EvtError::NoConvergence {
        what: "the GEV fit is outside its own support".into(),
    })?;
    let cut = ll - 0.5 * chi2_1_quantile(level);
    let se = return_level_se(fit, period) / b;
    let step = if se.is_finite() && se > 0.0 { 0.5 * se } else { 0.1 * s1 };
    let reach = 100.0 * step;
    let bound = |dir: f64| {
        let mut warm = [s1.ln(), k];
        let mut prof = |z: f64| {
            let f = |q: &[f64; 2]| -> Option<Jet<2>> {
                if !(q[1] > XI_MIN && q[1] < 50.0) {
                    return None;
                }
                let s = Jet::<2>::var(q[0], 0).exp();
                let xi = Jet::<2>::var(q[1], 1);
                let mu = Jet::cst(z) - s * expm1_over_r(xi, l);
                log_likelihood_r(&xs, mu, s, xi)
            };
            profile_max2(&f, &mut warm) - cut
        };
        profile_bound(&mut prof, z_hat, dir * step, z_hat + dir * reach)
    };
    let (lo, hi) = (bound(-1.0), bound(1.0));
    Ok([lo.map(|v| a + b * v), hi.map(|v| a + b * v)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gumbel_quantiles_fit_near_xi_zero() {
        // Maxima at the Gumbel(10, 2) quantiles i/(n+1): ξ̂ near 0, μ̂ and σ̂ near the truth, and
        // the optimum is stationary (gradient of the likelihood ≈ 0).
        let n = 200;
        let x: Vec<f64> =
            (1..=n).map(|i| 10.0 - 2.0 * (-(i as f64 / (n as f64 + 1.0)).ln()).ln()).collect();
        let f = fit_gev_mle(&x).unwrap();
        assert!(f.xi.abs() < 0.05, "{f:?}");
        assert!((f.mu - 10.0).abs() < 0.1 && (f.sigma - 2.0).abs() < 0.1, "{f:?}");
        let j =
            log_likelihood_r(&x, Jet::<3>::var(f.mu, 0), Jet::var(f.sigma, 1), Jet::var(f.xi, 2))
                .unwrap();
        assert!(j.g.iter().all(|g| g.abs() < 1e-6), "{:?}", j.g);
        let [lo, hi] = f.xi_ci_profile;
        assert!(lo.unwrap() < f.xi && f.xi < hi.unwrap());
        assert_eq!(f.se_method, SeMethod::ObservedInformation);
    }

    #[test]
    fn too_few_or_equal_maxima_are_errors() {
        assert!(fit_gev_mle(&[1.0; 9]).is_err());
        assert!(fit_gev_mle(&[1.0; 12]).unwrap_err().to_string().contains("equal"));
    }
}
