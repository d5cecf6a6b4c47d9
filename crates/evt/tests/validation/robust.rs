//! Fits at the edges: ξ near −1 (where the observed information stops being positive definite),
//! ties, data in extreme units, and options at the limits of memory or of f64. Each must give a
//! result or a bad-input error naming the option, never a panic or a "did not converge".

use daf_evt::threshold::quantile_sorted;
use daf_evt::{
    EvtError, McmcOptions, PotOptions, PriorSpec, ThresholdSpec, fit_gpd_mle, fit_pot, gpd,
};

use crate::common::gpd_sample;

fn at(threshold: ThresholdSpec) -> PotOptions {
    PotOptions::default().threshold(threshold)
}

/// The invariants of any fit: finite standard errors, and (ξ̂ < 0) an end point at or above the
/// largest observation, since the likelihood is zero beyond the end point.
fn check_fit(data: &[f64], opts: &PotOptions) -> daf_evt::PotFit {
    let fit = fit_pot(data, opts).unwrap_or_else(|e| panic!("{e}"));
    let m = &fit.mle;
    assert!(m.se_sigma.is_finite() && m.se_sigma > 0.0, "{m:?}");
    assert!(m.se_xi.is_finite() && m.se_xi > 0.0, "{m:?}");
    assert!(m.xi > -1.0, "{m:?}");
    let top = data.iter().cloned().fold(f64::MIN, f64::max);
    if let Some(ub) = fit.upper_bound.mle {
        assert!(ub >= top * (1.0 - 1e-12) - 1e-300, "end point {ub} below the data max {top}");
    }
    assert!(fit.posterior.sigma.mean.is_finite() && fit.posterior.xi.mean.is_finite());
    fit
}

#[test]
fn gpd_near_minus_one() {
    // 100 draws of GPD(1, −0.95): the end point −σ/ξ ≈ 1.05 is nearly reached, the information
    // matrix is often singular there (ξ ≤ −0.5 is not regular, Smith 1985).
    let y = gpd_sample(100, 1.0, -0.95, 21, 0);
    let fit = check_fit(&y, &at(ThresholdSpec::Value(0.0)));
    // ξ̂ within a generous 0.3 of the truth (se ≈ (1+ξ)/√n is meaningless this close to −1).
    assert!((fit.mle.xi + 0.95).abs() < 0.3, "{:?}", fit.mle);
    assert!(fit.warnings.iter().any(|w| w.contains("not regular")), "{:?}", fit.warnings);
}

#[test]
fn uniform_data_above_the_median() {
    // Exceedances of q0.5 of uniform data are uniform: GPD with ξ = −1, end point 1.
    let data: Vec<f64> = (0..400).map(|i| (i as f64 + 0.5) / 400.0).collect();
    let fit = check_fit(&data, &at(ThresholdSpec::Quantile(0.5)));
    assert!(fit.mle.xi < -0.8, "{:?}", fit.mle);
    let ub = fit.upper_bound.mle.unwrap();
    assert!((0.99875..1.05).contains(&ub), "end point {ub}");
}

#[test]
fn tied_exceedances_fall_back_with_a_warning() {
    // Two-valued data: every exceedance of any threshold between the values is the same number,
    // the profile likelihood rises to the ξ = −1 boundary and the information is singular there.
    let data: Vec<f64> = (0..100).map(|i| if i < 50 { 0.0 } else { 1.0 }).collect();
    for spec in [ThresholdSpec::Value(0.5), ThresholdSpec::Quantile(0.3), ThresholdSpec::Auto] {
        let fit = check_fit(&data, &at(spec));
        assert_eq!(fit.n_exceed, 50);
        assert_eq!(fit.mle.se_method, daf_evt::SeMethod::ProfileFallback, "{:?}", fit.mle);
        assert!(
            fit.warnings.iter().any(|w| w.contains("not positive definite")),
            "{:?}",
            fit.warnings
        );
    }
}

#[test]
fn negated_pareto_data() {
    // −Pareto(1) data are bounded above at −1 with a tail like ξ = −1 near the bound.
    let data: Vec<f64> = (1..=300).map(|i| -300.0 / i as f64).collect();
    check_fit(&data, &at(ThresholdSpec::Quantile(0.8)));
}

#[test]
fn fit_is_equivariant_under_extreme_scaling() {
    // The GPD is a scale family: y·c gives σ̂·c, the same ξ̂, se_σ·c, the same se_ξ and
    // ℓ − n ln c. The fit runs on data scaled to max 1, so these hold to rounding (1e-9) even at
    // c = 1e150 and 1e-300, where the information's sums (σ²(σ+ξy)², 1/σ²) would over- or
    // underflow in the data's own units.
    let y = gpd_sample(60, 1.0, 0.2, 31, 0);
    let base = fit_gpd_mle(&y).unwrap();
    for c in [1e150, 1e-300, 1e100] {
        let yc: Vec<f64> = y.iter().map(|v| v * c).collect();
        let f = fit_gpd_mle(&yc).unwrap();
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(f.sigma, base.sigma * c) < 1e-9, "c {c}: {f:?}");
        assert!((f.xi - base.xi).abs() < 1e-9, "c {c}: {f:?}");
        assert!(rel(f.se_sigma, base.se_sigma * c) < 1e-6, "c {c}: {f:?}");
        assert!(rel(f.se_xi, base.se_xi) < 1e-6, "c {c}: {f:?}");
        let shift = 60.0 * c.ln();
        assert!((f.loglik - (base.loglik - shift)).abs() < 1e-9 * shift.abs(), "c {c}");
        // And the whole analysis runs (the sampler works in the data's units).
        let fit = check_fit(&yc, &at(ThresholdSpec::Value(0.0)));
        // Delta intervals scale with the data too (computed from sds and the correlation).
        let base_fit = fit_pot(&y, &at(ThresholdSpec::Value(0.0))).unwrap();
        for (r, r0) in fit.return_levels.iter().zip(&base_fit.return_levels) {
            let (w, w0) = (r.mle_ci[1] - r.mle_ci[0], r0.mle_ci[1] - r0.mle_ci[0]);
            assert!(w0 > 0.0 && rel(w, w0 * c) < 1e-6, "c {c}: {w} vs {w0}");
        }
        assert!(rel(fit.posterior.xi.mean.abs() + 1.0, base.xi.abs() + 1.0) < 0.2);
        assert!(gpd::log_likelihood(&yc, fit.mle.sigma, fit.mle.xi).is_finite());
    }
}

#[test]
fn huge_mcmc_settings_are_refused_by_name() {
    let y = gpd_sample(60, 1.0, 0.1, 1, 0);
    let cases = [
        (McmcOptions::default().iterations(usize::MAX).burn_in(0), "iterations"),
        (McmcOptions::default().iterations(4_000_000_000_000).burn_in(0), "iterations"),
        (McmcOptions::default().chains(usize::MAX), "iterations"),
        (McmcOptions::default().chains(1_000_000).iterations(100).burn_in(0), "chains"),
    ];
    for (mcmc, name) in cases {
        let opts = PotOptions::default().threshold(ThresholdSpec::Value(0.0)).mcmc(mcmc);
        let e = fit_pot(&y, &opts).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains(name), "{name}: {e}");
    }
}

#[test]
fn quantile_thresholds_out_of_range_are_errors() {
    let y = gpd_sample(60, 1.0, 0.1, 1, 0);
    for p in [1.0, 1.5, f64::NAN, 0.0, -0.1] {
        let e = fit_pot(&y, &at(ThresholdSpec::Quantile(p))).unwrap_err();
        assert!(e.to_string().contains("threshold"), "{p}: {e}");
    }
    let e = fit_pot(&y, &at(ThresholdSpec::Value(f64::INFINITY))).unwrap_err();
    assert!(e.to_string().contains("threshold"), "{e}");
    // The quantile itself clamps p and keeps a finite order statistic next to +∞: at an
    // integer position it is that order statistic, not lo + 0·∞ = NaN.
    let s = [1.0, 2.0, 3.0];
    assert_eq!(quantile_sorted(&s, 1.5), 3.0);
    assert_eq!(quantile_sorted(&s, -1.0), 1.0);
    assert!(quantile_sorted(&s, f64::NAN).is_nan());
    assert_eq!(quantile_sorted(&[1.0, 2.0, f64::INFINITY], 0.5), 2.0);
}

#[test]
fn auto_threshold_on_short_data_says_how_many_values_it_needs() {
    let y = gpd_sample(30, 1.0, 0.1, 1, 0);
    let e = fit_pot(&y, &PotOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("needs at least 2×min-exceedances = 40 values; got 30"), "{msg}");
    assert!(!msg.contains("NaN"), "{msg}");
}

#[test]
fn a_prior_that_excludes_the_likelihood_is_bad_input() {
    let y = gpd_sample(60, 1.0, 0.1, 1, 0);
    let prior = PriorSpec::Normal { sigma_mean: -5.0, sigma_sd: 1e-200, xi_mean: 0.0, xi_sd: 1.0 };
    let opts = PotOptions::default().threshold(ThresholdSpec::Value(0.0)).prior(prior);
    let e = fit_pot(&y, &opts).unwrap_err();
    assert!(matches!(e, EvtError::InvalidParameter { .. }), "{e:?}");
    assert_eq!(e.param(), Some(daf_evt::Param::Prior), "{e}");
    assert!(e.to_string().contains("`prior_sigma_sd`"), "{e}");
    // A tiny sd at a mean inside the support is a legitimate, very strong prior: the sampler
    // starts at the prior mean and σ stays there.
    let prior = PriorSpec::Normal { sigma_mean: 1.0, sigma_sd: 1e-200, xi_mean: 0.1, xi_sd: 1.0 };
    let opts = PotOptions::default().threshold(ThresholdSpec::Value(0.0)).prior(prior);
    let fit = fit_pot(&y, &opts).unwrap();
    assert_eq!(fit.posterior.sigma.mean, 1.0);
}

#[test]
fn periods_that_overflow_are_refused() {
    let y = gpd_sample(60, 1.0, 0.1, 1, 0);
    for (periods, per_period) in [(vec![1e308], 10.0), (vec![100.0], 1e307)] {
        let opts = PotOptions::default()
            .threshold(ThresholdSpec::Value(0.0))
            .periods(periods)
            .per_period(per_period);
        let e = fit_pot(&y, &opts).unwrap_err();
        assert!(e.to_string().contains("overflows"), "{e}");
    }
}
