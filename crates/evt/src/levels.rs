//! Return levels, the GEV of the per-period maximum from the Poisson–GPD map, and upper end
//! points.
//!
//! Conventions (docs/model.md §6): `λ_u = n_u/N` is the fraction of observations above `u`; a period
//! holds `M` observations (`--per-period`, default 1, the paper's convention), so `T` periods hold
//! `m = T·M` observations.
//! - POT form: `x_T = u + σ/ξ((mλ_u)^ξ − 1)`, the level exceeded once on average in `m`
//!   observations (an expected count of 1 per `T` periods).
//! - GEV form: the per-period maximum is GEV with `ξ_G = ξ`, `σ_G = σ(Mλ_u)^ξ`,
//!   `μ = u − σ/ξ(1 − (Mλ_u)^ξ)`, and `x_T = μ + σ_G/ξ((−ln(1 − 1/T))^(−ξ) − 1)`, the level
//!   exceeded by the per-period maximum with probability `1/T` *under the Poisson approximation*
//!   of the map (exceedances of `u` a Poisson process with `Mλ_u` expected per period, each
//!   GPD). Equivalently it is the level exceeded `−ln(1 − 1/T)` times per period on average;
//!   for `M = 1` the exact count of observations above a level is binomial, not Poisson, and the
//!   level with exceedance probability exactly `1/T` per observation is the POT form with
//!   `m = T`. The two forms differ by O(1/T).

use serde::Serialize;

use crate::error::{EvtError, Param, reason};
use crate::gpd::expm1_over;

/// The label of the POT form, as printed and written to JSON.
pub const POT_FORMULA: &str = "POT: x_T = u + σ/ξ((m λ_u)^ξ − 1), m = T·M: exceeded once on \
     average in m observations (an expected count of 1 per T periods)";
/// The label of the GEV form reached through the Poisson–GPD map.
pub const GEV_MAP_FORMULA: &str = "GEV: x_T = μ + σ_G/ξ((−ln(1 − 1/T))^(−ξ) − 1) with the \
     Poisson–GPD map: an expected count of −ln(1 − 1/T) per period, so the per-period maximum \
     exceeds it with probability 1/T under the Poisson approximation (for M = 1 the exact \
     probability is −ln(1 − 1/T))";
/// The label of a GEV return level from given GEV parameters.
pub const GEV_FORMULA: &str = "GEV: x_T = μ + σ/ξ((−ln(1 − 1/T))^(−ξ) − 1): the per-period \
     maximum exceeds it with probability 1/T";

/// GEV parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GevParams {
    /// Location `μ`.
    pub mu: f64,
    /// Scale `σ`.
    pub sigma: f64,
    /// Shape `ξ`.
    pub xi: f64,
}

/// The POT return level `u + σ/ξ((mλ)^ξ − 1)` (`u + σ ln(mλ)` at `ξ = 0`), `m_lambda = m·λ_u`.
pub fn pot_return_level(u: f64, sigma: f64, xi: f64, m_lambda: f64) -> f64 {
    u + sigma * expm1_over(xi, m_lambda.ln())
}

/// The delta-method standard error of the POT return level for `m` observations,
/// `Var x = ∇ᵀ V ∇` over `(λ_u, σ, ξ)` with `V = diag(rate_variance, cov(σ, ξ))` (Coles 2001,
/// §4.3.3). `rate_variance = 0` holds `λ_u` fixed, as [`crate::ReturnLevel::mle_ci`] does;
/// Coles uses `λ_u(1 − λ_u)/n`.
pub fn pot_return_level_se(
    sigma: f64,
    xi: f64,
    rate: f64,
    rate_variance: f64,
    cov: &[[f64; 2]; 2],
    m: f64,
) -> f64 {
    let (s, lam) = (sigma, rate);
    let l = (m * lam).ln();
    let d_sigma = expm1_over(xi, l);
    let d_xi = if (xi * l).abs() < 1e-6 {
        // Series of d/dξ[(e^{ξl} − 1)/ξ] = l²/2 + ξl³/3 + …
        s * l * l * (0.5 + xi * l / 3.0)
    } else {
        s * (xi * l * (xi * l).exp() - (xi * l).exp_m1()) / (xi * xi)
    };
    let d_lam = s * (xi * l).exp() / lam;
    let var_lam = rate_variance.max(0.0);
    let c = cov;
    let v = d_lam * d_lam * var_lam
        + d_sigma * d_sigma * c[0][0]
        + 2.0 * d_sigma * d_xi * c[0][1]
        + d_xi * d_xi * c[1][1];
    v.max(0.0).sqrt()
}

/// The GEV of the maximum of `per_period` observations from the Poisson–GPD map.
pub fn gev_from_gpd(u: f64, sigma: f64, xi: f64, rate: f64, per_period: f64) -> GevParams {
    let l = (per_period * rate).ln();
    // σ_G = σ e^{ξ l}; μ = u + σ (e^{ξ l} − 1)/ξ, continuous at ξ = 0 (μ = u + σ l).
    GevParams { mu: u + sigma * expm1_over(xi, l), sigma: sigma * (xi * l).exp(), xi }
}

/// The GEV return level for `period` periods: `μ + σ/ξ((−ln(1 − 1/T))^(−ξ) − 1)`.
pub fn gev_return_level(g: &GevParams, period: f64) -> f64 {
    let y = -(-1.0 / period).ln_1p(); // −ln(1 − 1/T), accurate for large T
    g.mu + g.sigma * expm1_over(g.xi, -y.ln())
}

/// The GPD upper end point `u − σ/ξ` for `ξ < 0`; `None` for `ξ ≥ 0` (unbounded).
pub fn gpd_upper_bound(u: f64, sigma: f64, xi: f64) -> Option<f64> {
    (xi < 0.0).then(|| u - sigma / xi)
}

/// The GEV upper end point `μ − σ/ξ` for `ξ < 0`; `None` for `ξ ≥ 0`.
pub fn gev_upper_bound(g: &GevParams) -> Option<f64> {
    (g.xi < 0.0).then(|| g.mu - g.sigma / g.xi)
}

/// Check a set of periods against the rate: each must be > 1 with `m·λ_u > 1`, else the level
/// would fall below the threshold.
pub fn check_periods(periods: &[f64], per_period: f64, rate: f64) -> Result<(), EvtError> {
    if !(per_period.is_finite() && per_period > 0.0) {
        return Err(EvtError::invalid(
            Param::PerPeriod,
            format!("{per_period} is not a positive number"),
        ));
    }
    check_period_values(periods)?;
    for &t in periods {
        let ml = t * per_period * rate;
        if !ml.is_finite() {
            return Err(EvtError::invalid(
                Param::Periods,
                reason!(
                    format!(
                        "period {t}: m·λ_u = {t}·{per_period}·{rate} overflows; lower the period \
                         or "
                    ),
                    Param::PerPeriod
                ),
            ));
        }
        if ml <= 1.0 {
            return Err(EvtError::invalid(
                Param::Periods,
                reason!(
                    format!(
                        "period {t}: m·λ_u = {t}·{per_period}·{rate} = {ml} ≤ 1, the level would \
                         fall below the threshold (raise the period or "
                    ),
                    Param::PerPeriod,
                    ")"
                ),
            ));
        }
    }
    Ok(())
}

/// Check return periods on their own (the GEV form needs no rate): at least one, each a finite
/// number > 1.
pub fn check_period_values(periods: &[f64]) -> Result<(), EvtError> {
    if periods.is_empty() {
        return Err(EvtError::invalid(Param::Periods, "no period given"));
    }
    for &t in periods {
        if !(t.is_finite() && t > 1.0) {
            return Err(EvtError::invalid(
                Param::Periods,
                format!("{t} is not a finite number > 1"),
            ));
        }
    }
    Ok(())
}

/// `h(ξ) = (z^ξ − 1)/ξ` and `h'(ξ)` for `l = ln z`, by series near `ξl = 0`.
pub(crate) fn h_and_dh(xi: f64, l: f64) -> (f64, f64) {
    let x = xi * l;
    if x.abs() < 0.5 {
        // h = Σₙ≥₁ ξⁿ⁻¹ lⁿ/n!, h' = Σₙ≥₂ (n−1) ξⁿ⁻² lⁿ/n!; 30 terms leave < 0.5³⁰/30!.
        let mut h = 0.0;
        let mut term = l; // ξⁿ⁻¹ lⁿ/n!
        for n in 1..31 {
            h += term;
            term *= x / (n as f64 + 1.0);
        }
        let mut dh = 0.0;
        let mut term = l * l / 2.0; // ξⁿ⁻² lⁿ/n!
        for n in 2..32 {
            dh += (n as f64 - 1.0) * term;
            term *= x / (n as f64 + 1.0);
        }
        (h, dh)
    } else {
        let e = x.exp();
        let h = (e - 1.0) / xi;
        (h, (x * e - (e - 1.0)) / (xi * xi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn h_series_matches_closed_form() {
        // Where both forms are accurate (|ξl| just above and below 0.5) they agree to 1e-12.
        for &(xi, l) in &[(0.1, 4.9), (0.1, 5.1), (-0.12, 4.0), (0.3, 1.0)] {
            let (h, dh) = h_and_dh(xi, l);
            let hc = (f64::exp(xi * l) - 1.0) / xi;
            let e = 1e-6;
            let dn = ((f64::exp((xi + e) * l) - 1.0) / (xi + e)
                - (f64::exp((xi - e) * l) - 1.0) / (xi - e))
                / (2.0 * e);
            assert!((h - hc).abs() < 1e-9 * hc.abs(), "{xi} {l}");
            assert!((dh - dn).abs() < 1e-6 * dn.abs(), "{xi} {l}: {dh} vs {dn}");
        }
        // The limit at ξ → 0: h = l + ξl²/2 + …, h' = l²/2 + ξl³/3 + …; at ξ = 1e-9 the first
        // neglected terms are ~1e-9 relative.
        let (h, dh) = h_and_dh(1e-9, 3.0);
        assert!((h - 3.0).abs() < 1e-8 && (dh - 4.5).abs() < 1e-8, "{h} {dh}");
        assert_eq!(h_and_dh(0.0, 3.0), (3.0, 4.5));
    }

    #[test]
    fn gev_map_reproduces_the_pot_level_asymptotically() {
        // The two forms differ by O(1/T): at T = 1e6 they agree to ~1e-6 relative.
        let (u, s, k, rate) = (1.2, 0.05, -0.3, 0.2);
        let g = gev_from_gpd(u, s, k, rate, 1.0);
        let t = 1e6;
        let a = pot_return_level(u, s, k, t * rate);
        let b = gev_return_level(&g, t);
        assert!((a - b).abs() < 1e-6, "{a} {b}");
        // The end points coincide exactly under the map.
        assert!((gpd_upper_bound(u, s, k).unwrap() - gev_upper_bound(&g).unwrap()).abs() < 1e-12);
    }
}
