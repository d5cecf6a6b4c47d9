//! The fit figures straight from a [`PotFit`]: every panel at once ([`panels`]), or the
//! files `daf fit --out` writes ([`figures`]).

use daf_evt::PotFit;

use super::{
    NormalPrior, Param, ReturnLevelInput, ReturnLevelMark, gpd_cdf_panel, gpd_density_panel,
    kernel_density, mrl_panel, posterior_panel, pp_panel, qq_panel, return_level_panel,
    stability_panels, trace_panel,
};
use crate::svg::{Bins, Chart, Color, Dash, Grid, HistScale, Series};

/// Every panel of one fit, for composing figures (e.g. one column per roughness class).
/// Titles are generic ("Mean residual life"); re-title with `chart.title(…)`.
#[derive(Clone, Debug)]
pub struct FitPanels {
    /// Mean residual life with the chosen threshold.
    pub mrl: Chart,
    /// Modified scale σ* against the threshold.
    pub stability_sigma: Chart,
    /// Shape ξ against the threshold.
    pub stability_xi: Chart,
    /// Histogram of the data above u with the fitted GPD density.
    pub density: Chart,
    /// Empirical against fitted CDF of the data above u.
    pub cdf: Chart,
    /// Quantile plot.
    pub qq: Chart,
    /// Probability plot.
    pub pp: Chart,
    /// Return levels against the period, MLE and posterior.
    pub return_levels: Chart,
    /// Prior and posterior of σ.
    pub posterior_sigma: Chart,
    /// Prior and posterior of ξ.
    pub posterior_xi: Chart,
    /// Traces of σ per chain.
    pub trace_sigma: Chart,
    /// Traces of ξ per chain.
    pub trace_xi: Chart,
}

/// The return-level figure's inputs taken from a fit (λ_u held fixed in the delta band, as in
/// the fit's own `mle_ci`; profile intervals at the requested periods).
fn rl_marks(fit: &PotFit) -> Vec<ReturnLevelMark> {
    fit.return_levels
        .iter()
        .map(|r| ReturnLevelMark {
            period: r.period,
            level: r.mle,
            // An unbounded profile end is drawn as no whisker rather than a misleading one.
            lo: r.mle_ci_profile[0].unwrap_or(f64::NAN),
            hi: r.mle_ci_profile[1].unwrap_or(f64::NAN),
        })
        .collect()
}

/// All panels of `fit`; `var` names the fitted variable with its unit (e.g. `"DAF (–)"`).
pub fn panels(fit: &PotFit, var: &str) -> FitPanels {
    let u = fit.threshold;
    let (s, x) = (fit.mle.sigma, fit.mle.xi);
    let [stability_sigma, stability_xi] = stability_panels(&fit.stability, u, var);
    let draws: Vec<(f64, f64)> = fit.draws().collect();
    let marks = rl_marks(fit);
    let rl = ReturnLevelInput {
        threshold: u,
        // λ_u, times the extremal index when declustered (the rate the levels use).
        rate: fit.level_rate,
        n: fit.n,
        rate_variance: 0.0,
        per_period: fit.per_period,
        sigma: s,
        xi: x,
        cov: fit.mle.cov,
        exceedances: &fit.exceedances,
        draws: &draws,
        marks: &marks,
    };
    let sig: Vec<f64> = draws.iter().map(|d| d.0).collect();
    let xi: Vec<f64> = draws.iter().map(|d| d.1).collect();
    let p = &fit.prior;
    let prior_of = |m: Option<f64>, sd: Option<f64>| match (m, sd) {
        (Some(mean), Some(sd)) => Some(NormalPrior { mean, sd }),
        _ => None,
    };
    let chains_s: Vec<&[f64]> = fit.chains.iter().map(|c| c.sigma.as_slice()).collect();
    let chains_x: Vec<&[f64]> = fit.chains.iter().map(|c| c.xi.as_slice()).collect();
    let mut density = gpd_density_panel(&fit.exceedances, u, s, x, var);
    if let Some(pv) = fit.ks.p_value {
        let p = if pv < 0.001 { "< 0.001".to_string() } else { format!("= {pv:.3}") };
        density = density.note(format!("KS D = {:.3}, p {p}", fit.ks.statistic));
    }
    FitPanels {
        mrl: mrl_panel(&fit.mrl, u, var),
        stability_sigma,
        stability_xi,
        density,
        cdf: gpd_cdf_panel(&fit.exceedances, u, s, x, var),
        qq: qq_panel(&fit.qq, u, var),
        pp: pp_panel(&fit.qq),
        return_levels: return_level_panel(&rl, var),
        posterior_sigma: posterior_panel(
            Param::Sigma,
            &sig,
            prior_of(p.sigma_mean, p.sigma_sd),
            Some(s),
            var,
        ),
        posterior_xi: posterior_panel(Param::Xi, &xi, prior_of(p.xi_mean, p.xi_sd), Some(x), var),
        trace_sigma: trace_panel(Param::Sigma, &chains_s, Some(fit.posterior.rhat_sigma), var),
        trace_xi: trace_panel(Param::Xi, &chains_x, Some(fit.posterior.rhat_xi), var),
    }
}

/// Two or more panels as one figure with "(a)", "(b)" labels.
fn grid(cols: usize, charts: Vec<Chart>) -> String {
    let mut g = Grid::new(cols).panel_labels(true);
    for c in charts {
        g.push(c);
    }
    g.to_svg()
}

/// The SVG files of `daf fit --out DIR`, as `(file name, contents)`, in a fixed order:
/// `mrl.svg`, `stability.svg`, `gpd_fit.svg`, `qq_pp.svg`, `return_levels.svg`,
/// `prior_posterior.svg`, `traces.svg`.
pub fn figures(fit: &PotFit, var: &str) -> Vec<(&'static str, String)> {
    let p = panels(fit, var);
    vec![
        ("mrl.svg", p.mrl.to_svg()),
        ("stability.svg", grid(2, vec![p.stability_sigma, p.stability_xi])),
        ("gpd_fit.svg", grid(2, vec![p.density, p.cdf])),
        ("qq_pp.svg", grid(2, vec![p.qq, p.pp])),
        ("return_levels.svg", p.return_levels.to_svg()),
        ("prior_posterior.svg", grid(2, vec![p.posterior_sigma, p.posterior_xi])),
        ("traces.svg", grid(1, vec![p.trace_sigma, p.trace_xi])),
    ]
}

/// The posterior distribution of the return level for each of `periods` (kernel densities of
/// the draws, paper Figs. 13–14); with `gev`, the GEV-form levels as dashed lines of the same
/// colour (Fig. 17). With a single period, a histogram of the draws is drawn behind the curve.
pub fn return_level_posterior_panel(fit: &PotFit, periods: &[f64], gev: bool, var: &str) -> Chart {
    let mut chart = Chart::new()
        .size(520.0, 340.0)
        .title("Posterior of the return level")
        .x_label(if var.is_empty() {
            "Return level".to_string()
        } else {
            format!("Return level, {var}")
        })
        .y_label("Probability density");
    for (k, &t) in periods.iter().enumerate() {
        let color = Color::PALETTE[k % Color::PALETTE.len()];
        let draws = fit.return_level_draws(t);
        if periods.len() == 1 {
            chart.push(Series::histogram(&draws, Bins::Auto, HistScale::Density).color(Color::SKY));
        }
        let (x, d) = kernel_density(&draws, 256);
        chart.push(Series::line(&x, &d).color(color).width(1.6).label(format!("T = {t} (GPD)")));
        if gev {
            let (x, d) = kernel_density(&fit.gev_return_level_draws(t), 256);
            chart.push(
                Series::line(&x, &d)
                    .color(color)
                    .dash(Dash::Dashed)
                    .label(format!("T = {t} (GEV)")),
            );
        }
    }
    chart
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::svg::well_formed;

    /// A POT fit of 200 values whose top 40 follow a GPD exactly (quantiles at (i + ½)/40).
    fn fit() -> PotFit {
        use daf_evt::{McmcOptions, PotOptions, ThresholdSpec, fit_pot, gpd};
        let mut data: Vec<f64> = (0..160).map(|i| 1.0 + 0.2 * (i as f64 + 0.5) / 160.0).collect();
        data.extend((0..40).map(|i| 1.2 + gpd::quantile((i as f64 + 0.5) / 40.0, 0.1, -0.1)));
        let opts = PotOptions::default()
            .threshold(ThresholdSpec::Value(1.2))
            .mcmc(McmcOptions::default().iterations(3000).burn_in(1000));
        fit_pot(&data, &opts).unwrap()
    }

    #[test]
    fn figures_of_a_fit_are_well_formed_and_named() {
        let f = fit();
        let (figs, audit) = crate::svg::audit(|| figures(&f, "DAF (–)"));
        // `daf fit`'s figures, the MRL plot among them: no legend over a data mark.
        assert_eq!(audit.figures.len(), figs.len());
        for (fig, (name, _)) in audit.figures.iter().zip(&figs) {
            for p in &fig.panels {
                assert_eq!(p.covered_marks, 0, "{name}, panel `{}`: legend covers data", p.title);
            }
        }
        let names: Vec<&str> = figs.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            names,
            [
                "mrl.svg",
                "stability.svg",
                "gpd_fit.svg",
                "qq_pp.svg",
                "return_levels.svg",
                "prior_posterior.svg",
                "traces.svg"
            ]
        );
        for (name, svg) in &figs {
            well_formed(svg).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!svg.contains("no data"), "{name}");
            // 4 chains × 2000 kept draws, decimated: traces stay small.
            assert!(svg.len() < 400_000, "{name} is {} bytes", svg.len());
        }
        assert_eq!(figs, figures(&f, "DAF (–)"), "deterministic");
        let p = return_level_posterior_panel(&f, &[25.0, 100.0], true, "DAF (–)").to_svg();
        well_formed(&p).unwrap();
        assert!(p.contains("T = 100 (GEV)"));
    }

    #[test]
    fn delta_band_matches_the_fits_own_intervals() {
        // Two independent implementations of the delta method (daf-evt's mle_ci and this
        // figure's band, both with λ_u fixed) must agree at the requested periods.
        let f = fit();
        let marks = rl_marks(&f);
        let rl = ReturnLevelInput {
            threshold: f.threshold,
            rate: f.rate,
            n: f.n,
            rate_variance: 0.0,
            per_period: f.per_period,
            sigma: f.mle.sigma,
            xi: f.mle.xi,
            cov: f.mle.cov,
            exceedances: &f.exceedances,
            draws: &[],
            marks: &marks,
        };
        for r in &f.return_levels {
            let se = super::super::return_level_se(&rl, r.m);
            let z = daf_evt::special::normal_quantile(0.975);
            let (lo, hi) = (r.mle - z * se, r.mle + z * se);
            assert!(
                (lo - r.mle_ci[0]).abs() < 1e-9 && (hi - r.mle_ci[1]).abs() < 1e-9,
                "T = {}: [{lo}, {hi}] vs {:?}",
                r.period,
                r.mle_ci
            );
        }
    }
}
