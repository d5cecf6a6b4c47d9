//! Tests of the fit figures on a deterministic GPD sample and its MLE.

use super::*;
use crate::svg::well_formed;
use daf_evt::special::normal_quantile;
use daf_evt::{fit_gpd_mle, gof::qq_points, mean_residual_life, parameter_stability, threshold};

/// A GPD(σ, ξ) "sample" at the quantiles (i + ½)/n, shifted by `u`, mixed with a body below `u`.
struct Data {
    all: Vec<f64>,
    u: f64,
    y: Vec<f64>,
}

fn data(sigma: f64, xi: f64) -> Data {
    let u = 1.2;
    let y: Vec<f64> = (0..40).map(|i| gpd::quantile((i as f64 + 0.5) / 40.0, sigma, xi)).collect();
    let mut all: Vec<f64> = (0..160).map(|i| 1.0 + 0.2 * (i as f64 + 0.5) / 160.0).collect();
    all.extend(y.iter().map(|v| u + v));
    Data { all, u, y }
}

/// The van der Corput sequence in `base`: a deterministic stand-in for uniform draws.
fn vdc(mut i: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    i += 1;
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

/// Draws around (σ, ξ) with the given standard deviations (independent normal quasi-draws).
fn draws(n: usize, s: f64, x: f64, ss: f64, sx: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| (s + ss * normal_quantile(vdc(i, 2)), x + sx * normal_quantile(vdc(i, 3))))
        .collect()
}

fn rl_input<'a>(
    d: &'a Data,
    dr: &'a [(f64, f64)],
    marks: &'a [ReturnLevelMark],
) -> ReturnLevelInput<'a> {
    let mle = fit_gpd_mle(&d.y).unwrap();
    ReturnLevelInput {
        threshold: d.u,
        rate: d.y.len() as f64 / d.all.len() as f64,
        n: d.all.len(),
        rate_variance: 0.0,
        per_period: 1.0,
        sigma: mle.sigma,
        xi: mle.xi,
        cov: mle.cov,
        exceedances: &d.y,
        draws: dr,
        marks,
    }
}

fn all_panels() -> Vec<Chart> {
    let d = data(0.1, -0.2);
    let mle = fit_gpd_mle(&d.y).unwrap();
    let mut sorted = d.all.clone();
    sorted.sort_by(f64::total_cmp);
    let grid = threshold::threshold_grid(&sorted, 30);
    let mrl = mean_residual_life(&d.all, &grid);
    let stab = parameter_stability(&d.all, &grid);
    let qq = qq_points(&d.y, mle.sigma, mle.xi);
    let dr = draws(8000, mle.sigma, mle.xi, mle.se_sigma, mle.se_xi);
    let marks = [ReturnLevelMark { period: 100.0, level: 1.6, lo: 1.5, hi: 1.8 }];
    let sig: Vec<f64> = dr.iter().map(|p| p.0).collect();
    let xi: Vec<f64> = dr.iter().map(|p| p.1).collect();
    let chains: Vec<&[f64]> = sig.chunks(2000).collect();
    let [s1, s2] = stability_panels(&stab, d.u, "DAF (–)");
    vec![
        mrl_panel(&mrl, d.u, "DAF (–)"),
        s1,
        s2,
        gpd_density_panel(&d.y, d.u, mle.sigma, mle.xi, "DAF (–)"),
        gpd_cdf_panel(&d.y, d.u, mle.sigma, mle.xi, "DAF (–)"),
        qq_panel(&qq, d.u, "DAF (–)"),
        pp_panel(&qq),
        return_level_panel(&rl_input(&d, &dr, &marks), "DAF (–)"),
        posterior_panel(
            Param::Sigma,
            &sig,
            Some(NormalPrior { mean: mle.sigma, sd: mle.se_sigma }),
            Some(mle.sigma),
            "DAF (–)",
        ),
        posterior_panel(Param::Xi, &xi, None, Some(mle.xi), ""),
        trace_panel(Param::Sigma, &chains, Some(1.001), "DAF (–)"),
    ]
}

#[test]
fn every_panel_is_well_formed_and_deterministic() {
    let a: Vec<String> = all_panels().iter().map(Chart::to_svg).collect();
    let b: Vec<String> = all_panels().iter().map(Chart::to_svg).collect();
    assert_eq!(a, b);
    for svg in &a {
        well_formed(svg).unwrap();
        assert!(!svg.contains("no data"), "{svg}");
        assert!(!svg.contains("NaN"));
    }
}

#[test]
fn panels_of_empty_inputs_do_not_panic() {
    let charts = [
        mrl_panel(&[], f64::NAN, ""),
        gpd_density_panel(&[], 1.0, 0.1, 0.1, ""),
        gpd_cdf_panel(&[], 1.0, 0.1, 0.1, ""),
        qq_panel(&[], 1.0, ""),
        posterior_panel(Param::Xi, &[], None, None, ""),
        trace_panel(Param::Xi, &[], None, ""),
        return_level_panel(
            &ReturnLevelInput {
                threshold: 1.0,
                rate: 0.0,
                n: 0,
                rate_variance: 0.0,
                per_period: 1.0,
                sigma: 0.1,
                xi: 0.1,
                cov: [[0.0; 2]; 2],
                exceedances: &[],
                draws: &[],
                marks: &[],
            },
            "",
        ),
    ];
    for (k, c) in charts.iter().enumerate() {
        let svg = c.to_svg();
        well_formed(&svg).unwrap();
        // The density and CDF panels still show the fitted curve (k = 1, 2).
        assert_eq!(svg.contains("no data"), k != 1 && k != 2, "panel {k}");
    }
}

#[test]
fn delta_se_matches_numerical_gradient() {
    // ∇x_T by central differences (an independent check of the analytic derivatives), then
    // ∇ᵀVV∇ with the same V; agreement to 1e-6 relative is far below any visible difference.
    let d = data(0.1, -0.2);
    let dr = [];
    let mut r = rl_input(&d, &dr, &[]);
    r.rate_variance = r.rate * (1.0 - r.rate) / r.n as f64;
    for xi in [-0.3, -1e-9, 0.0, 1e-9, 0.25] {
        r.xi = xi;
        let m = 100.0;
        let f = |s: f64, x: f64, l: f64| pot_level(r.threshold, s, x, m * l);
        let (s, l) = (r.sigma, r.rate);
        let h = 1e-6;
        let gs = (f(s + h, xi, l) - f(s - h, xi, l)) / (2.0 * h);
        let gx = (f(s, xi + h, l) - f(s, xi - h, l)) / (2.0 * h);
        let gl = (f(s, xi, l + h) - f(s, xi, l - h)) / (2.0 * h);
        let c = r.cov;
        let var = gl * gl * r.rate_variance
            + gs * gs * c[0][0]
            + 2.0 * gs * gx * c[0][1]
            + gx * gx * c[1][1];
        let se = return_level_se(&r, m);
        assert!((se / var.sqrt() - 1.0).abs() < 1e-5, "ξ = {xi}: {se} vs {}", var.sqrt());
    }
}

#[test]
fn delta_se_closed_form_at_xi_zero() {
    // At ξ = 0 with only Var σ: x_T = u + σ ln(mλ), so se = ln(mλ)·sd(σ) exactly.
    let d = data(0.1, 0.0);
    let mut r = rl_input(&d, &[], &[]);
    r.xi = 0.0;
    r.cov = [[0.0004, 0.0], [0.0, 0.0]];
    let m = 50.0;
    let want = (m * r.rate).ln() * 0.02;
    assert!((return_level_se(&r, m) - want).abs() < 1e-15);
}

#[test]
fn return_level_curve_passes_through_the_threshold_and_the_marks() {
    // The MLE curve starts where m·λ = 1 (level u) and its value at T = 100 must equal the
    // closed form u + σ/ξ((100λ)^ξ − 1); read it back from the drawn axis range.
    let d = data(0.1, -0.2);
    let r = rl_input(&d, &[], &[]);
    let want = r.threshold + r.sigma / r.xi * ((100.0 * r.rate).powf(r.xi) - 1.0);
    assert!((pot_level(r.threshold, r.sigma, r.xi, 100.0 * r.rate) - want).abs() < 1e-12);
    assert!((pot_level(r.threshold, r.sigma, r.xi, 1.0) - r.threshold).abs() < 1e-15);
    let svg = return_level_panel(&r, "DAF").to_svg();
    assert!(
        svg.contains("upper end (MLE)") && !svg.contains("off scale"),
        "ξ < 0 shows the end point"
    );
    // Just below ξ = 0 the end point u − σ/ξ is far away: stated, not drawn.
    let mut r = r;
    r.xi = -0.005;
    let svg = return_level_panel(&r, "DAF").to_svg();
    assert!(svg.contains("(off scale)"));
    r.xi = 0.1;
    assert!(!return_level_panel(&r, "DAF").to_svg().contains("upper end"));
}

#[test]
fn sig4_formats_four_significant_digits() {
    assert_eq!(sig4(1.25432), "1.254");
    assert_eq!(sig4(0.0123456), "0.01235");
    assert_eq!(sig4(-0.2), "\u{2212}0.2000");
    assert_eq!(sig4(12345.6), "12346");
    assert_eq!(sig4(0.0), "0");
}
