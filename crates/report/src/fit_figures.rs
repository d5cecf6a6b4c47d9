//! The figures of a peaks-over-threshold GPD fit: threshold choice (mean residual life,
//! parameter stability), goodness of fit (density, distribution, QQ and PP plots), return levels
//! with their uncertainty, and the Bayesian part (prior against posterior, MCMC traces).
//!
//! Every figure is built from plain data (the tables and vectors of a `daf-evt` fit), so the
//! same panels serve `daf fit --out` (one file per figure) and the study report (panels of
//! several fits side by side). Functions named `*_panel(s)` return [`Chart`]s to compose with
//! [`Grid`]; see `docs/figures.md` for how to read each figure.
//!
//! `var` is the name of the fitted variable as it should appear on axes, with its unit, e.g.
//! `"DAF (–)"` or `"d_max_m"`.

mod kde;
mod pot;

pub use kde::{kernel_density, silverman_bandwidth};
pub use pot::{FitPanels, figures, panels, return_level_posterior_panel};

use daf_evt::{MrlRow, QqPoint, StabilityRow, gpd};

use crate::svg::{Bins, Chart, Color, Dash, Grid, HistScale, LegendPos, Marker, Series};

/// Size of a single-panel figure, px.
const SINGLE: (f64, f64) = (520.0, 340.0);
/// Size of each panel of a two-panel figure, px.
const PAIR: (f64, f64) = (440.0, 320.0);
/// At most this many posterior draws go into each return-level quantile: the 2.5 % quantile
/// from 4000 draws has a Monte-Carlo error below 1/10 of the band's width, invisible in a plot.
const MAX_BAND_DRAWS: usize = 4000;

/// A number with 4 significant digits for labels ("u = 1.254").
pub fn sig4(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    s.replace('-', "\u{2212}")
}

/// `u + label` helper: ", var" when `var` is not empty.
fn with_var(base: &str, var: &str) -> String {
    if var.is_empty() { base.to_string() } else { format!("{base}, {var}") }
}

/// The POT return level for `ml = m·λ_u`: the engine's formula.
pub(crate) use daf_evt::pot_return_level as pot_level;

/// Mean residual life plot: the mean excess `e(u)` with its 95 % interval against candidate
/// thresholds `u`, and the chosen threshold as a vertical line. Above a valid threshold `e(u)`
/// is linear in `u` (slope `ξ/(1 − ξ)`).
pub fn mrl_panel(rows: &[MrlRow], threshold: f64, var: &str) -> Chart {
    let u: Vec<f64> = rows.iter().map(|r| r.threshold).collect();
    let e: Vec<f64> = rows.iter().map(|r| r.mean_excess).collect();
    let lo: Vec<f64> = rows.iter().map(|r| r.lo).collect();
    let hi: Vec<f64> = rows.iter().map(|r| r.hi).collect();
    Chart::new()
        .size(SINGLE.0, SINGLE.1)
        .title("Mean residual life")
        .x_label(with_var("Threshold u", var))
        .y_label(with_var("Mean excess e(u)", var))
        .add(Series::band(&u, &lo, &hi).color(Color::BLUE).label("95 % interval"))
        .add(Series::line(&u, &e).color(Color::BLUE).label("mean excess"))
        .vline(threshold, format!("u = {}", sig4(threshold)))
}

/// Parameter stability: the modified scale `σ* = σ − ξu` and the shape `ξ` of GPD fits above
/// each candidate threshold, with 95 % intervals; both are constant above a valid threshold.
pub fn stability_panels(rows: &[StabilityRow], threshold: f64, var: &str) -> [Chart; 2] {
    let u: Vec<f64> = rows.iter().map(|r| r.threshold).collect();
    let col = |f: fn(&StabilityRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let panel = |title: &str, y_label: String, v: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>| {
        Chart::new()
            .size(PAIR.0, PAIR.1)
            .title(title)
            .x_label(with_var("Threshold u", var))
            .y_label(y_label)
            .legend(LegendPos::Hidden)
            .add(Series::error_bars(&u, &lo, &hi).color(Color::GREY).width(1.0))
            .add(Series::scatter(&u, &v).color(Color::BLUE).marker_size(2.5))
            .vline(threshold, format!("u = {}", sig4(threshold)))
    };
    let sigma = panel(
        "Modified scale",
        with_var("σ* = σ − ξu", var),
        col(|r| r.sigma_star),
        col(|r| r.sigma_star_lo),
        col(|r| r.sigma_star_hi),
    );
    let xi = panel("Shape", "ξ (–)".into(), col(|r| r.xi), col(|r| r.xi_lo), col(|r| r.xi_hi))
        .hline_styled(0.0, "", Color::GREY, Dash::Dotted);
    [sigma, xi]
}

/// Points of the fitted GPD curve on the data scale `u + y`, from `u` to a little beyond the
/// largest exceedance (or to the upper end point for ξ < 0).
fn gpd_curve(
    y_max: f64,
    threshold: f64,
    sigma: f64,
    xi: f64,
    f: fn(f64, f64, f64) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut top = if y_max.is_finite() && y_max > 0.0 { 1.08 * y_max } else { 3.0 * sigma };
    if let Some(end) = gpd::upper_end(sigma, xi) {
        top = top.min(end);
    }
    if !(top.is_finite() && top > 0.0 && sigma > 0.0) {
        return (Vec::new(), Vec::new());
    }
    let n = 200;
    (0..=n)
        .map(|k| {
            let y = top * k as f64 / n as f64;
            (threshold + y, f(y, sigma, xi))
        })
        .unzip()
}

fn max_finite(v: &[f64]) -> f64 {
    v.iter().copied().filter(|x| x.is_finite()).fold(f64::NEG_INFINITY, f64::max)
}

/// GPD density check: a density histogram of the data above the threshold (`u + y`) with the
/// fitted GPD density.
pub fn gpd_density_panel(
    exceedances: &[f64],
    threshold: f64,
    sigma: f64,
    xi: f64,
    var: &str,
) -> Chart {
    let x: Vec<f64> = exceedances.iter().map(|y| threshold + y).collect();
    let (cx, cy) = gpd_curve(max_finite(exceedances), threshold, sigma, xi, gpd::pdf);
    Chart::new()
        .size(PAIR.0, PAIR.1)
        .title("Density of exceedances")
        .x_label(if var.is_empty() { "x = u + y".to_string() } else { var.to_string() })
        .y_label("Probability density")
        .add(
            Series::histogram(&x, Bins::Auto, HistScale::Density)
                .color(Color::SKY)
                .label("data above u"),
        )
        .add(Series::line(&cx, &cy).color(Color::VERMILLION).width(1.8).label("fitted GPD"))
        .note(format!("σ = {}, ξ = {}", sig4(sigma), sig4(xi)))
}

/// GPD distribution check: the empirical CDF of the data above the threshold (a step line)
/// with the fitted GPD CDF.
pub fn gpd_cdf_panel(exceedances: &[f64], threshold: f64, sigma: f64, xi: f64, var: &str) -> Chart {
    let mut y: Vec<f64> = exceedances.iter().copied().filter(|v| v.is_finite()).collect();
    y.sort_by(f64::total_cmp);
    let n = y.len() as f64;
    let mut ex = vec![threshold];
    let mut ey = vec![0.0];
    for (i, v) in y.iter().enumerate() {
        ex.push(threshold + v);
        ey.push((i + 1) as f64 / n);
    }
    let (cx, cy) = gpd_curve(max_finite(&y), threshold, sigma, xi, gpd::cdf);
    let ecdf = if y.is_empty() { Series::step(&[], &[]) } else { Series::step(&ex, &ey) };
    Chart::new()
        .size(PAIR.0, PAIR.1)
        .title("Distribution of exceedances")
        .x_label(if var.is_empty() { "x = u + y".to_string() } else { var.to_string() })
        .y_label("Cumulative probability")
        .y_range(0.0, 1.04)
        .legend(LegendPos::BottomRight)
        .add(ecdf.color(Color::BLACK).width(1.2).label("empirical"))
        .add(Series::line(&cx, &cy).color(Color::VERMILLION).width(1.8).label("fitted GPD"))
}

/// The 1:1 line over the common range of two coordinate sets.
fn diagonal(a: &[f64], b: &[f64]) -> Series {
    let all = a.iter().chain(b).copied().filter(|v| v.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if lo.is_finite() && hi > lo {
        Series::line(&[lo, hi], &[lo, hi])
    } else {
        Series::line(&[], &[])
    }
    .color(Color::GREY)
    .dash(Dash::Dashed)
    .width(1.0)
}

/// Quantile plot: empirical quantiles `u + y_(i)` against the fitted GPD quantiles at the
/// plotting positions `i/(n+1)`; points on the 1:1 line mean a good fit.
pub fn qq_panel(points: &[QqPoint], threshold: f64, var: &str) -> Chart {
    qq_panel_of(points, threshold, var, "data above u")
}

/// [`qq_panel`] with its own label for the data marks (`"block maxima"` for a GEV fit, whose
/// points carry the maxima themselves: `offset` 0).
pub fn qq_panel_of(points: &[QqPoint], offset: f64, var: &str, label: &str) -> Chart {
    let threshold = offset;
    let model: Vec<f64> = points.iter().map(|p| threshold + p.model).collect();
    let emp: Vec<f64> = points.iter().map(|p| threshold + p.empirical).collect();
    Chart::new()
        .size(PAIR.0, PAIR.1)
        .title("Quantile plot")
        .x_label(with_var("Model quantile", var))
        .y_label(with_var("Empirical quantile", var))
        .legend(LegendPos::TopLeft)
        .add(diagonal(&model, &emp).label("1:1"))
        .add(
            Series::scatter(&model, &emp)
                .marker(Marker::OpenCircle)
                .color(Color::BLUE)
                .label(label),
        )
}

/// Probability plot: the fitted GPD CDF at each exceedance against its plotting position
/// `i/(n+1)`.
pub fn pp_panel(points: &[QqPoint]) -> Chart {
    pp_panel_of(points, "data above u")
}

/// [`pp_panel`] with its own label for the data marks.
pub fn pp_panel_of(points: &[QqPoint], label: &str) -> Chart {
    let p: Vec<f64> = points.iter().map(|q| q.p).collect();
    let f: Vec<f64> = points.iter().map(|q| q.model_cdf).collect();
    Chart::new()
        .size(PAIR.0, PAIR.1)
        .title("Probability plot")
        .x_label("Empirical probability i/(n+1)")
        .y_label("Model probability F(y)")
        .x_range(0.0, 1.0)
        .y_range(0.0, 1.0)
        .legend(LegendPos::TopLeft)
        .add(
            Series::line(&[0.0, 1.0], &[0.0, 1.0])
                .color(Color::GREY)
                .dash(Dash::Dashed)
                .width(1.0)
                .label("1:1"),
        )
        .add(Series::scatter(&p, &f).marker(Marker::OpenCircle).color(Color::BLUE).label(label))
}

/// Which GPD parameter a posterior panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// The scale σ (> 0, in data units).
    Sigma,
    /// The shape ξ (dimensionless).
    Xi,
}

impl Param {
    fn symbol(self) -> &'static str {
        match self {
            Param::Sigma => "σ",
            Param::Xi => "ξ",
        }
    }
    /// Axis title: ξ is dimensionless, σ has the data's unit.
    fn axis(self, var: &str) -> String {
        match self {
            Param::Sigma if var.is_empty() => "σ (data units)".into(),
            Param::Sigma => format!("σ, {var}"),
            Param::Xi => "ξ (–)".into(),
        }
    }
    fn title(self) -> &'static str {
        match self {
            Param::Sigma => "Scale σ",
            Param::Xi => "Shape ξ",
        }
    }
}

/// A Normal prior `N(mean, sd²)`; for σ it is truncated to σ > 0 (and renormalised).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalPrior {
    /// Prior mean.
    pub mean: f64,
    /// Prior standard deviation.
    pub sd: f64,
}

/// Prior against posterior: a kernel density of the pooled posterior draws, the prior density
/// (dashed; none for a flat prior), and the MLE as a vertical line.
pub fn posterior_panel(
    param: Param,
    draws: &[f64],
    prior: Option<NormalPrior>,
    mle: Option<f64>,
    var: &str,
) -> Chart {
    let (px, pd) = kernel_density(draws, 256);
    let mut chart = Chart::new()
        .size(PAIR.0, PAIR.1)
        .title(param.title())
        .x_label(param.axis(var))
        .y_label("Probability density")
        .add(Series::line(&px, &pd).color(Color::BLUE).width(1.8).label("posterior (KDE)"));
    if let Some(p) = prior.filter(|p| p.sd > 0.0 && p.sd.is_finite() && p.mean.is_finite()) {
        // Over the posterior's range and ±4 prior sd, so a wide prior is still seen as wide.
        let lo0 = px.first().copied().unwrap_or(p.mean).min(p.mean - 4.0 * p.sd);
        let hi = px.last().copied().unwrap_or(p.mean).max(p.mean + 4.0 * p.sd);
        let lo = if param == Param::Sigma { lo0.max(0.0) } else { lo0 };
        let n = 200;
        let (x, d): (Vec<f64>, Vec<f64>) = (0..=n)
            .map(|k| {
                let x = lo + (hi - lo) * k as f64 / n as f64;
                let positive = param == Param::Sigma;
                (x, daf_evt::prior::normal_prior_density(x, p.mean, p.sd, positive))
            })
            .unzip();
        chart = chart
            .add(Series::line(&x, &d).color(Color::VERMILLION).dash(Dash::Dashed).label("prior"));
    } else {
        chart = chart.note("flat prior");
    }
    if let Some(m) = mle {
        chart = chart.vline_styled(m, "MLE", Color::GREY, Dash::Dotted);
    }
    chart
}

/// Trace plot: the kept draws of each chain against the draw number, one colour per chain.
/// Well-mixed chains overlap as stationary noise around the same level.
pub fn trace_panel(param: Param, chains: &[&[f64]], rhat: Option<f64>, var: &str) -> Chart {
    let mut chart = Chart::new()
        .size(2.0 * PAIR.0, 240.0)
        .title(format!("Trace of {}", param.symbol()))
        .x_label("Draw (after burn-in and thinning)")
        .y_label(param.axis(var))
        .legend(LegendPos::Right);
    for (k, c) in chains.iter().enumerate() {
        let x: Vec<f64> = (1..=c.len()).map(|i| i as f64).collect();
        chart.push(
            Series::line(&x, c)
                .color(Color::PALETTE[k % Color::PALETTE.len()])
                .width(0.6)
                .opacity(0.8)
                .label(format!("chain {}", k + 1)),
        );
    }
    if let Some(r) = rhat.filter(|r| r.is_finite()) {
        chart = chart.note(format!("R̂ = {r:.3}"));
    }
    chart
}

/// Inputs of the return-level figure, all from one POT fit.
#[derive(Clone, Copy, Debug)]
pub struct ReturnLevelInput<'a> {
    /// Threshold `u`.
    pub threshold: f64,
    /// Fraction of observations above `u`, `λ_u`.
    pub rate: f64,
    /// Number of observations `n` (for the data's plotting positions).
    pub n: usize,
    /// Sampling variance of `λ_u` in the delta band: 0 holds `λ_u` fixed, as `daf fit`'s
    /// `mle_ci` does; Coles (2001, §4.3.3) uses `λ_u(1 − λ_u)/n`.
    pub rate_variance: f64,
    /// Observations per period `M`.
    pub per_period: f64,
    /// MLE scale.
    pub sigma: f64,
    /// MLE shape.
    pub xi: f64,
    /// Covariance of (σ, ξ) at the MLE (inverse observed information).
    pub cov: [[f64; 2]; 2],
    /// Exceedances `y = x − u` (any order).
    pub exceedances: &'a [f64],
    /// Posterior draws `(σ, ξ)`, pooled over chains.
    pub draws: &'a [(f64, f64)],
    /// Requested periods with their MLE level and profile-likelihood 95 % interval.
    pub marks: &'a [ReturnLevelMark],
}

/// A requested return period and its MLE level with a 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReturnLevelMark {
    /// Return period `T` (in periods).
    pub period: f64,
    /// MLE return level.
    pub level: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
}

/// The delta-method standard error of the POT return level for `m` observations:
/// `Var x = ∇ᵀ V ∇` over `(λ_u, σ, ξ)` with `V = diag(rate_variance, cov(σ, ξ))`
/// (Coles 2001, §4.3.3).
pub fn return_level_se(r: &ReturnLevelInput<'_>, m: f64) -> f64 {
    daf_evt::pot_return_level_se(r.sigma, r.xi, r.rate, r.rate_variance, &r.cov, m)
}

/// Return levels against the return period (log axis): the MLE curve with its 95 % delta band,
/// the posterior median with its 95 % credible band, the requested periods with their profile
/// intervals, and the data at their empirical return periods `T_k = (n + 1)/(k·M)` for the k-th
/// largest value.
pub fn return_level_panel(r: &ReturnLevelInput<'_>, var: &str) -> Chart {
    let ml_of = |t: f64| t * r.per_period * r.rate;
    let mut y: Vec<f64> = r.exceedances.iter().copied().filter(|v| v.is_finite()).collect();
    y.sort_by(|a, b| b.total_cmp(a));
    // Periods: from where the level equals u (m·λ = 1) to beyond the largest requested period.
    let t_min = 1.0 / (r.per_period * r.rate);
    let t_data = (r.n as f64 + 1.0) / r.per_period;
    let t_req = r.marks.iter().map(|m| m.period).fold(0.0, f64::max);
    let t_max = (2.0 * t_req).max(1.5 * t_data).max(10.0 * t_min);
    let mut chart = Chart::new()
        .size(SINGLE.0, SINGLE.1)
        .title("Return levels")
        .x_log(true)
        .x_label(format!(
            "Return period T (periods of M = {} observation{})",
            r.per_period,
            if r.per_period == 1.0 { "" } else { "s" }
        ))
        .y_label(if var.is_empty() {
            "Return level".to_string()
        } else {
            format!("Return level, {var}")
        })
        .legend(LegendPos::TopLeft);
    if !(t_min.is_finite() && t_min > 0.0 && r.sigma > 0.0) {
        return chart;
    }
    let t_lo = t_min * 1.02;
    let k = 80;
    let periods: Vec<f64> =
        (0..=k).map(|i| t_lo * (t_max / t_lo).powf(i as f64 / k as f64)).collect();
    // Posterior band from (at most MAX_BAND_DRAWS evenly strided) draws.
    let stride = r.draws.len().div_ceil(MAX_BAND_DRAWS).max(1);
    let draws: Vec<(f64, f64)> = r.draws.iter().step_by(stride).copied().collect();
    let mut top_level = f64::NEG_INFINITY;
    if !draws.is_empty() {
        let mut lo = Vec::with_capacity(periods.len());
        let mut med = Vec::with_capacity(periods.len());
        let mut hi = Vec::with_capacity(periods.len());
        let mut levels = Vec::with_capacity(draws.len());
        for &t in &periods {
            levels.clear();
            levels.extend(
                draws
                    .iter()
                    .map(|&(s, x)| pot_level(r.threshold, s, x, ml_of(t)))
                    .filter(|v| v.is_finite()),
            );
            lo.push(daf_evt::quantile_select(&mut levels, 0.025));
            med.push(daf_evt::quantile_select(&mut levels, 0.5));
            hi.push(daf_evt::quantile_select(&mut levels, 0.975));
        }
        top_level = max_finite(&hi);
        chart.push(
            Series::band(&periods, &lo, &hi)
                .color(Color::VERMILLION)
                .opacity(0.2)
                .label("posterior 95 %"),
        );
        chart.push(
            Series::line(&periods, &med)
                .color(Color::VERMILLION)
                .dash(Dash::Dashed)
                .label("posterior median"),
        );
    }
    let mle: Vec<f64> =
        periods.iter().map(|&t| pot_level(r.threshold, r.sigma, r.xi, ml_of(t))).collect();
    let se: Vec<f64> = periods.iter().map(|&t| return_level_se(r, t * r.per_period)).collect();
    let dlo: Vec<f64> = mle.iter().zip(&se).map(|(m, s)| m - 1.96 * s).collect();
    let dhi: Vec<f64> = mle.iter().zip(&se).map(|(m, s)| m + 1.96 * s).collect();
    // The delta interval as two thin lines, so that it stays readable where it overlaps the
    // posterior band.
    chart.push(
        Series::line(&periods, &dlo)
            .color(Color::BLUE)
            .width(1.0)
            .dash(Dash::Dashed)
            .label("MLE 95 % (delta)"),
    );
    chart.push(Series::line(&periods, &dhi).color(Color::BLUE).width(1.0).dash(Dash::Dashed));
    top_level = top_level.max(max_finite(&dhi));
    chart.push(Series::line(&periods, &mle).color(Color::BLUE).width(1.8).label("MLE"));
    if !r.marks.is_empty() {
        let t: Vec<f64> = r.marks.iter().map(|m| m.period).collect();
        let lo: Vec<f64> = r.marks.iter().map(|m| m.lo).collect();
        let hi: Vec<f64> = r.marks.iter().map(|m| m.hi).collect();
        let lv: Vec<f64> = r.marks.iter().map(|m| m.level).collect();
        top_level = top_level.max(max_finite(&hi));
        chart.push(
            Series::error_bars(&t, &lo, &hi).color(Color::BLACK).width(1.2).label("profile 95 %"),
        );
        chart.push(
            Series::scatter(&t, &lv).color(Color::BLACK).marker(Marker::Square).marker_size(2.5),
        );
    }
    let tk: Vec<f64> =
        (1..=y.len()).map(|k| (r.n as f64 + 1.0) / (k as f64 * r.per_period)).collect();
    let xk: Vec<f64> = y.iter().map(|v| r.threshold + v).collect();
    chart.push(
        Series::scatter(&tk, &xk)
            .color(Color::BLACK)
            .marker(Marker::OpenCircle)
            .marker_size(2.5)
            .label("data"),
    );
    if let Some(end) = gpd::upper_end(r.sigma, r.xi) {
        // Drawn only when it does not squash the curves: as ξ → 0⁻ the end point runs off to
        // infinity, and then it is stated in the legend instead.
        let b = r.threshold + end;
        let top = top_level.max(max_finite(&xk));
        if b - r.threshold <= 1.5 * (top - r.threshold) {
            chart = chart.hline_styled(
                b,
                format!("upper end (MLE) {}", sig4(b)),
                Color::GREY,
                Dash::Dotted,
            );
        } else {
            chart = chart.note(format!("upper end (MLE) {} (off scale)", sig4(b)));
        }
    }
    chart
}

/// Two panels side by side as one figure.
pub fn pair(panels: [Chart; 2]) -> String {
    let [a, b] = panels;
    Grid::new(2).panel_labels(true).add(a).add(b).to_svg()
}

#[cfg(test)]
mod tests;
