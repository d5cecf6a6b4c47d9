//! Every call from the Python package into the `daf` crates, in one place: plain Rust in, plain
//! Rust out (no pyo3 types), so that when the crates' API changes only this file follows.
//!
//! Each function does what the matching CLI command does, with the same defaults and checks,
//! so that the same inputs give the same numbers; error messages are the CLI's, with the
//! Python argument (`threshold`) where the CLI names its flag (`--threshold`).

use std::collections::BTreeMap;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use daf_evt::{
    EvtError, GEV_FORMULA, GEV_MAP_FORMULA, GevParams, GevPriorSpec, McmcOptions, Names,
    POT_FORMULA, Param, PotOptions, PriorSpec, RunLength, ThresholdSpec,
};
use daf_sim::SimError;
use daf_sim::roughness::{ProfileGenerator, TrackModel};
use daf_study::Scenario;
use daf_study::pass::{PassScenario, run_pass};
use daf_study::physics::StudyContext;
use daf_study::roughness_config::RoughnessConfig;
use daf_study::samples::SampleRow;
use daf_study::shard::Shard;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

/// An error for Python: the one-line message, and whether it is the caller's input (the CLI's
/// exit code 2) rather than a failure of the computation (exit code 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// One line: `<argument>: <what is wrong>`.
    pub message: String,
    /// True for bad input.
    pub bad_input: bool,
}

impl Error {
    /// A bad-input error.
    pub fn bad(message: impl Into<String>) -> Self {
        Error { message: message.into(), bad_input: true }
    }
}

/// Result of the adapter.
pub type Result<T> = std::result::Result<T, Error>;

/// The error and its causes on one line, `outer: inner: …`, each text once (as the CLI does).
fn one_line(context: Option<&str>, err: &(dyn std::error::Error + 'static)) -> String {
    let mut parts: Vec<String> = context.into_iter().map(str::to_string).collect();
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(err);
    while let Some(c) = cause {
        let s = c.to_string().replace('\n', " ");
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
        cause = c.source();
    }
    parts.join(": ")
}

/// The engine's parameters named as the Python keywords: the option's own name (`burn_in`),
/// and a Normal prior's mean and sd as the items of its `(mean, sd)` pair (`prior_sigma[1]`).
struct Keywords;

impl Names for Keywords {
    fn name(&self, p: Param) -> String {
        match p {
            Param::PriorMuMean => "prior_mu[0] (mean)".into(),
            Param::PriorMuSd => "prior_mu[1] (sd)".into(),
            Param::PriorSigmaMean => "prior_sigma[0] (mean)".into(),
            Param::PriorSigmaSd => "prior_sigma[1] (sd)".into(),
            Param::PriorXiMean => "prior_xi[0] (mean)".into(),
            Param::PriorXiSd => "prior_xi[1] (sd)".into(),
            p => p.name().into(),
        }
    }
    fn setting(&self, p: Param, value: &str) -> String {
        format!("`{}={value}`", self.name(p))
    }
}

fn evt_error(e: EvtError) -> Error {
    let bad_input = e.is_bad_input();
    let message = match e {
        EvtError::InvalidParameter { param, reason } => {
            format!("{}: {}", Keywords.name(param), reason.render(&Keywords))
        }
        EvtError::InvalidData { index, value } => {
            format!("values: element {index} is {value} (every value must be a finite number)")
        }
        e => e.to_string(),
    };
    Error { message, bad_input }
}

fn sim_error(context: Option<&str>, e: SimError) -> Error {
    Error { bad_input: e.is_bad_input(), message: one_line(context, &e) }
}

fn study_error(context: Option<&str>, e: daf_study::StudyError) -> Error {
    Error { bad_input: e.is_bad_input(), message: one_line(context, &e) }
}

fn check_number(param: Param, v: f64, positive: bool) -> Result<f64> {
    EvtError::check_number(param, v, positive).map_err(evt_error)
}

// ---------------------------------------------------------------------------------------------
// daf fit

/// The options of `daf fit` that a Python caller gives (no files, no time column).
#[derive(Debug, Clone)]
pub struct FitArgs {
    /// `pot` or `bm`.
    pub method: String,
    /// `auto`, `qP` or a value (pot).
    pub threshold: Option<String>,
    /// Fewest exceedances (pot).
    pub min_exceedances: usize,
    /// Block size (bm).
    pub block_size: Option<i64>,
    /// Runs declustering, a run length in observations (pot).
    pub decluster: Option<i64>,
    /// `mle`, `normal` or `flat`.
    pub prior: String,
    /// For `mle`: multiplies the MLE standard errors.
    pub prior_scale: f64,
    /// For `normal` (bm): (mean, sd) of μ.
    pub prior_mu: Option<[f64; 2]>,
    /// For `normal`: (mean, sd) of σ.
    pub prior_sigma: Option<[f64; 2]>,
    /// For `normal`: (mean, sd) of ξ.
    pub prior_xi: Option<[f64; 2]>,
    /// MCMC chains.
    pub chains: usize,
    /// Iterations per chain, burn-in included.
    pub iterations: usize,
    /// Burn-in per chain.
    pub burn_in: usize,
    /// Thinning.
    pub thin: usize,
    /// Seed.
    pub seed: u64,
    /// Return periods.
    pub periods: Vec<f64>,
    /// Observations (pot) or blocks (bm) per period; default 1.
    pub per_period: Option<f64>,
    /// Parametric-bootstrap replicates.
    pub bootstrap: usize,
}

/// A fit: the JSON of `daf fit --json` and the kept MCMC draws.
#[derive(Debug, Clone)]
pub struct FitOutput {
    /// Exactly what `daf fit --json` prints (without the trailing newline).
    pub json: String,
    /// Parameter names of `draws`: `sigma, xi` (pot) or `mu, sigma, xi` (bm).
    pub names: Vec<&'static str>,
    /// Kept draws per parameter, chains one after the other.
    pub draws: Vec<Vec<f64>>,
    /// Chain of each draw, from 1 (as in `chains.csv`).
    pub chain: Vec<i64>,
    /// The sampler's iteration of each draw, from 1, burn-in included (as in `chains.csv`).
    pub iteration: Vec<i64>,
    /// Warnings the CLI prints on stderr.
    pub warnings: Vec<String>,
}

/// The Normal prior's parameters on σ and ξ.
const SIGMA: (Param, Param) = (Param::PriorSigmaMean, Param::PriorSigmaSd);
const XI: (Param, Param) = (Param::PriorXiMean, Param::PriorXiSd);

/// The most parametric-bootstrap replicates (as `daf fit`).
const MAX_BOOTSTRAP: usize = 100_000;

/// A Normal prior's `(mean, sd)` for the parameters `mean` and `sd`, named `name` in Python.
fn pair(v: Option<[f64; 2]>, name: &str, (mean, sd): (Param, Param)) -> Result<[f64; 2]> {
    let [m, s] =
        v.ok_or_else(|| Error::bad(format!("prior=\"normal\" needs {name}=(mean, sd)")))?;
    check_number(mean, m, false)?;
    check_number(sd, s, true)?;
    Ok([m, s])
}

/// `daf fit` of `values`: the same checks, options and result as the CLI.
pub fn fit(values: &[f64], a: &FitArgs) -> Result<FitOutput> {
    let mcmc = McmcOptions::default()
        .chains(a.chains)
        .iterations(a.iterations)
        .burn_in(a.burn_in)
        .thin(a.thin)
        .seed(a.seed);
    mcmc.validate().map_err(evt_error)?;
    if a.bootstrap > MAX_BOOTSTRAP {
        return Err(Error::bad(format!(
            "bootstrap: {} is more than {MAX_BOOTSTRAP} (each replicate refits the model)",
            a.bootstrap
        )));
    }
    if !["mle", "normal", "flat"].contains(&a.prior.as_str()) {
        return Err(Error::bad(format!("prior: `{}` is not mle, normal or flat", a.prior)));
    }
    if a.prior == "mle" {
        check_number(Param::PriorScale, a.prior_scale, true)?;
    }
    if let Some(m) = a.per_period {
        check_number(Param::PerPeriod, m, true)?;
    }
    let refuse = |cond: bool, arg: &str, why: &str| -> Result<()> {
        if cond { Err(Error::bad(format!("{arg}: {why}"))) } else { Ok(()) }
    };
    if let Some((i, _)) = a.periods.iter().enumerate().find(|(_, t)| !t.is_finite()) {
        return Err(Error::bad(format!("periods: element {i} is not a finite number")));
    }
    match a.method.as_str() {
        "pot" => {}
        "bm" => return fit_bm(values, a, mcmc),
        m => return Err(Error::bad(format!("method: `{m}` is not pot or bm"))),
    }
    refuse(a.block_size.is_some(), "block_size", "only with method=\"bm\"")?;
    refuse(a.prior_mu.is_some(), "prior_mu", "only with method=\"bm\" (the GPD has no location)")?;
    if a.min_exceedances < 3 {
        return Err(Error::bad(format!(
            "min_exceedances: {} must be at least 3",
            a.min_exceedances
        )));
    }
    let threshold: ThresholdSpec =
        a.threshold.as_deref().unwrap_or("auto").parse().map_err(evt_error)?;
    let prior = match a.prior.as_str() {
        "mle" => PriorSpec::MleInformed { scale: a.prior_scale },
        "flat" => PriorSpec::Flat,
        _ => {
            let [sigma_mean, sigma_sd] = pair(a.prior_sigma, "prior_sigma", SIGMA)?;
            let [xi_mean, xi_sd] = pair(a.prior_xi, "prior_xi", XI)?;
            PriorSpec::Normal { sigma_mean, sigma_sd, xi_mean, xi_sd }
        }
    };
    daf_evt::check_period_values(&a.periods).map_err(evt_error)?;
    let decluster = match a.decluster {
        None => None,
        Some(r) if r >= 1 => Some(RunLength::Observations(r as usize)),
        Some(r) => {
            return Err(Error::bad(format!(
                "decluster: run length {r} must be a whole number of observations ≥ 1"
            )));
        }
    };
    let opts = PotOptions::default()
        .threshold(threshold)
        .min_exceedances(a.min_exceedances)
        .prior(prior)
        .mcmc(mcmc)
        .periods(a.periods.clone())
        .per_period(a.per_period.unwrap_or(1.0))
        .bootstrap(a.bootstrap)
        .mrl_points(50)
        .decluster(decluster);
    let fit = daf_evt::fit_pot(values, &opts).map_err(evt_error)?;
    let json = serde_json::to_string_pretty(&fit)
        .map_err(|e| Error { message: format!("serialise the fit: {e}"), bad_input: false })?;
    let (mut sigma, mut xi, mut chain, mut iteration) = (vec![], vec![], vec![], vec![]);
    for (c, ch) in fit.chains.iter().enumerate() {
        sigma.extend_from_slice(&ch.sigma);
        xi.extend_from_slice(&ch.xi);
        for i in 0..ch.sigma.len() {
            chain.push(c as i64 + 1);
            iteration.push((a.burn_in + i * a.thin + 1) as i64);
        }
    }
    Ok(FitOutput {
        json,
        names: vec!["sigma", "xi"],
        draws: vec![sigma, xi],
        chain,
        iteration,
        warnings: fit.warnings,
    })
}

fn fit_bm(values: &[f64], a: &FitArgs, mcmc: McmcOptions) -> Result<FitOutput> {
    let refuse = |cond: bool, arg: &str, why: &str| -> Result<()> {
        if cond { Err(Error::bad(format!("{arg}: {why}"))) } else { Ok(()) }
    };
    refuse(a.threshold.is_some(), "threshold", "not used by method=\"bm\"")?;
    refuse(
        a.decluster.is_some(),
        "decluster",
        "not used by method=\"bm\" (block maxima need no declustering)",
    )?;
    let size = match a.block_size {
        None => return Err(Error::bad("method=\"bm\": give block_size=N")),
        Some(n) if n < 1 => {
            return Err(Error::bad(format!("block_size: {n} must be at least 1")));
        }
        Some(n) => n as usize,
    };
    let prior = match a.prior.as_str() {
        "mle" => GevPriorSpec::MleInformed { scale: a.prior_scale },
        "flat" => GevPriorSpec::Flat,
        _ => GevPriorSpec::Normal {
            mu: pair(a.prior_mu, "prior_mu", (Param::PriorMuMean, Param::PriorMuSd))?,
            sigma: pair(a.prior_sigma, "prior_sigma", SIGMA)?,
            xi: pair(a.prior_xi, "prior_xi", XI)?,
        },
    };
    let opts = daf_evt::BmOptions::default()
        .prior(prior)
        .mcmc(mcmc)
        .periods(a.periods.clone())
        .per_period(a.per_period.unwrap_or(1.0))
        .period_unit("blocks".into())
        .bootstrap(a.bootstrap);
    opts.validate().map_err(evt_error)?;
    daf_evt::bm::check_bm_periods(&opts.periods, opts.per_period).map_err(evt_error)?;
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(evt_error(EvtError::InvalidData { index, value }));
    }
    let blocks = daf_evt::block_maxima(values, size).map_err(|e| match e {
        EvtError::InvalidParameter { reason, .. } => {
            Error::bad(format!("block_size: {}", reason.render(&Keywords)))
        }
        e => evt_error(e),
    })?;
    let fit = daf_evt::fit_bm(&blocks, &opts).map_err(|e| match e {
        EvtError::InvalidParameter { param: Param::Blocks, reason } => {
            Error::bad(format!("block_size: {}", reason.render(&Keywords)))
        }
        e => evt_error(e),
    })?;
    let json = serde_json::to_string_pretty(&fit)
        .map_err(|e| Error { message: format!("serialise the fit: {e}"), bad_input: false })?;
    let mut draws = vec![vec![], vec![], vec![]];
    let (mut chain, mut iteration) = (vec![], vec![]);
    for (c, ch) in fit.chains.iter().enumerate() {
        for (d, p) in draws.iter_mut().zip(&ch.draws) {
            d.extend_from_slice(p);
        }
        for i in 0..ch.draws[0].len() {
            chain.push(c as i64 + 1);
            iteration.push((a.burn_in + i * a.thin + 1) as i64);
        }
    }
    Ok(FitOutput {
        json,
        names: vec!["mu", "sigma", "xi"],
        draws,
        chain,
        iteration,
        warnings: fit.warnings,
    })
}

// ---------------------------------------------------------------------------------------------
// daf evt params

/// The parameters of `daf evt params gpd|gev`.
#[derive(Debug, Clone)]
pub enum EvtParams {
    /// GPD(σ, ξ) above `threshold` with exceedance rate `rate`.
    Gpd {
        /// u.
        threshold: f64,
        /// σ.
        sigma: f64,
        /// ξ.
        xi: f64,
        /// λ_u.
        rate: f64,
        /// M.
        per_period: f64,
        /// T.
        periods: Vec<f64>,
    },
    /// GEV(μ, σ, ξ).
    Gev {
        /// μ.
        mu: f64,
        /// σ.
        sigma: f64,
        /// ξ.
        xi: f64,
        /// T.
        periods: Vec<f64>,
    },
}

/// The JSON of `daf evt params gpd|gev --json`. The CLI builds the same document field by field
/// (crates/cli/src/cmd_evt.rs); the tests compare the two.
pub fn evt_params(p: &EvtParams) -> Result<String> {
    let value = match p {
        EvtParams::Gpd { threshold, sigma, xi, rate, per_period, periods } => {
            let (u, s, k, r, m) = (*threshold, *sigma, *xi, *rate, *per_period);
            check_number(Param::Threshold, u, false)?;
            check_number(Param::Sigma, s, true)?;
            check_number(Param::Xi, k, false)?;
            check_number(Param::Rate, r, true)?;
            if r > 1.0 {
                return Err(Error::bad(format!(
                    "rate: {r}: a fraction of observations must be ≤ 1"
                )));
            }
            daf_evt::check_periods(periods, m, r).map_err(evt_error)?;
            let g = daf_evt::gev_from_gpd(u, s, k, r, m);
            let levels: Vec<serde_json::Value> = periods
                .iter()
                .map(|&t| {
                    let mt = t * m;
                    serde_json::json!({
                        "period": t,
                        "m": mt,
                        "expected_exceedances": mt * r,
                        "pot": daf_evt::pot_return_level(u, s, k, mt * r),
                        "gev": daf_evt::gev_return_level(&g, t),
                    })
                })
                .collect();
            serde_json::json!({
                "distribution": "gpd",
                "threshold": u,
                "sigma": s,
                "xi": k,
                "rate": r,
                "per_period": m,
                "return_levels": levels,
                "gev": g,
                "upper_bound": daf_evt::gpd_upper_bound(u, s, k),
                "gev_upper_bound": daf_evt::gev_upper_bound(&g),
                "formulas": [POT_FORMULA, GEV_MAP_FORMULA],
            })
        }
        EvtParams::Gev { mu, sigma, xi, periods } => {
            check_number(Param::Mu, *mu, false)?;
            check_number(Param::Sigma, *sigma, true)?;
            check_number(Param::Xi, *xi, false)?;
            daf_evt::check_period_values(periods).map_err(evt_error)?;
            let g = GevParams { mu: *mu, sigma: *sigma, xi: *xi };
            let levels: Vec<serde_json::Value> = periods
                .iter()
                .map(|&t| serde_json::json!({"period": t, "gev": daf_evt::gev_return_level(&g, t)}))
                .collect();
            serde_json::json!({
                "distribution": "gev",
                "mu": mu,
                "sigma": sigma,
                "xi": xi,
                "return_levels": levels,
                "upper_bound": daf_evt::gev_upper_bound(&g),
                "formula": GEV_FORMULA,
            })
        }
    };
    Ok(value.to_string())
}

// ---------------------------------------------------------------------------------------------
// daf roughness

/// The options of `daf roughness` (no file: the profile is returned).
#[derive(Debug, Clone)]
pub struct RoughnessArgs {
    /// `A` … `H` or `custom`.
    pub class: String,
    /// G_d(n0), m³, for `custom`.
    pub gd_n0: Option<f64>,
    /// Waviness.
    pub waviness: f64,
    /// m.
    pub length: f64,
    /// m.
    pub dx: f64,
    /// m.
    pub x_start: f64,
    /// Seed.
    pub seed: u64,
    /// `identical`, `independent` or `coherent`.
    pub tracks: String,
    /// m.
    pub wheel_gauge: Option<f64>,
    /// cycle/m.
    pub n_min: Option<f64>,
    /// cycle/m.
    pub n_max: Option<f64>,
    /// m.
    pub patch_length: Option<f64>,
}

/// A road profile: `x_m`, `left_m`, `right_m`, and the band's standard deviation, m.
#[derive(Debug, Clone)]
pub struct Profile {
    /// m.
    pub x_m: Vec<f64>,
    /// m.
    pub left_m: Vec<f64>,
    /// m.
    pub right_m: Vec<f64>,
    /// G_d(n0), m³.
    pub gd_n0_m3: f64,
    /// m: the standard deviation of the band.
    pub band_sigma_m: f64,
}

/// `daf roughness`: the same profile as the CLI writes for the same options.
pub fn roughness(a: &RoughnessArgs) -> Result<Profile> {
    let tracks = TrackModel::parse(&a.tracks).ok_or_else(|| {
        Error::bad(format!("tracks: `{}`: expected identical, independent or coherent", a.tracks))
    })?;
    let d = RoughnessConfig::default();
    let cfg = RoughnessConfig {
        class: a.class.clone(),
        gd_n0: a.gd_n0,
        waviness: a.waviness,
        n_min: a.n_min.unwrap_or(d.n_min),
        n_max: a.n_max.unwrap_or(d.n_max),
        dx: a.dx,
        tracks,
        lanes: 1,
        wheel_gauge: a.wheel_gauge.unwrap_or(d.wheel_gauge),
        patch_length: a.patch_length,
        ..d
    };
    let arg_error = |e: SimError| match e {
        SimError::InvalidParameter { name, reason } => {
            let name = name.trim_start_matches("roughness.");
            // `class` is a Python keyword: the argument is `road_class`.
            let name = if name == "class" { "road_class" } else { name };
            Error::bad(format!("{name}: {reason}"))
        }
        e => sim_error(None, e),
    };
    let spec = cfg
        .spec()
        .map_err(arg_error)?
        .ok_or_else(|| Error::bad("road_class: a smooth road has no profile"))?;
    let generator = ProfileGenerator::new(&spec, a.x_start, a.length).map_err(arg_error)?;
    let profile = generator.sample(&mut ChaCha8Rng::seed_from_u64(a.seed));
    Ok(Profile {
        x_m: (0..profile.len()).map(|i| profile.x(i)).collect(),
        left_m: profile.track(0).to_vec(),
        right_m: profile.track(1).to_vec(),
        gd_n0_m3: spec.spectrum.gd_n0,
        band_sigma_m: spec.spectrum.band_variance().sqrt(),
    })
}

// ---------------------------------------------------------------------------------------------
// daf pass

/// A scenario's TOML text and where it came from (for error messages and relative paths).
#[derive(Debug, Clone)]
pub struct Config {
    /// The TOML text.
    pub text: String,
    /// `config <path>` or `config`.
    pub origin: String,
    /// The directory relative file names in the scenario are taken from.
    pub base_dir: PathBuf,
}

/// One crossing: `summary.json` and the columns of `history.csv`.
#[derive(Debug, Clone)]
pub struct Crossing {
    /// The text `daf pass` writes to `summary.json` (without the trailing newline).
    pub summary_json: String,
    /// `history.csv`'s columns in order: `t_s`, then `dyn_m_…`, `sta_m_…` per location.
    pub columns: Vec<(String, Vec<f64>)>,
    /// Keys given without effect (the CLI prints them).
    pub warnings: Vec<String>,
}

/// `daf pass` of a scenario.
pub fn crossing(c: &Config) -> Result<Crossing> {
    let ctx = Some(c.origin.as_str());
    let scenario = PassScenario::from_toml(&c.text).map_err(|e| study_error(ctx, e))?;
    let result = run_pass(&scenario, &c.base_dir).map_err(|e| study_error(ctx, e))?;
    let summary_json = serde_json::to_string_pretty(&result.summary())
        .map_err(|e| Error { message: format!("summary to JSON: {e}"), bad_input: false })?;
    let r = &result.response;
    let girders = scenario.output.girders.as_deref();
    // The columns and names of `daf pass`'s history.csv (crates/cli/src/cmd_pass.rs).
    let mut columns = vec![("t_s".to_string(), r.t_s.clone())];
    for k in 0..r.fractions.len() {
        let fr = r.fractions[k];
        let (dyn_name, sta_name) = match (r.girder.get(k).copied().flatten(), girders) {
            (Some(j), Some(g)) if !g.contains(&j) => continue,
            (Some(j), _) => (format!("dyn_m_g{j}_{fr:.3}"), format!("sta_m_g{j}_{fr:.3}")),
            (None, _) => (format!("dyn_m_{fr:.3}"), format!("sta_m_{fr:.3}")),
        };
        columns.push((dyn_name, r.dynamic_m[k].clone()));
        columns.push((sta_name, r.static_m[k].clone()));
    }
    Ok(Crossing { summary_json, columns, warnings: result.warnings })
}

// ---------------------------------------------------------------------------------------------
// daf run

/// A whole study's results.
#[derive(Debug, Clone)]
pub struct Study {
    /// The rows of `samples.csv`.
    pub rows: Vec<SampleRow>,
    /// `fits.json`.
    pub fits_json: String,
    /// `manifest.json`.
    pub manifest_json: String,
    /// The resolved scenario (`scenario.toml`).
    pub scenario_toml: String,
    /// Warnings about the scenario.
    pub warnings: Vec<String>,
}

/// The options of `daf run` a Python caller gives.
#[derive(Debug, Clone, Default)]
pub struct RunArgs {
    /// The scenario; the built-in default when `None`.
    pub config: Option<Config>,
    /// Overrides `study.samples`.
    pub samples: Option<usize>,
    /// Overrides `study.seed`.
    pub seed: Option<u64>,
    /// Write the CLI's result files here.
    pub out: Option<PathBuf>,
    /// Write into a non-empty `out`.
    pub force: bool,
    /// Stage and sample progress on stderr.
    pub progress: bool,
}

/// Every file a run writes; `manifest.json` last (the CLI's list, crates/cli/src/cmd_run.rs).
const OUTPUTS: [&str; 6] =
    ["manifest.json", "samples.csv", "fits.json", "report.html", "report.md", "scenario.toml"];

/// `daf run`: samples, fits and (with `out`) the CLI's result files.
pub fn run(a: &RunArgs) -> Result<Study> {
    let total = Instant::now();
    let mut sc = match &a.config {
        None => Scenario::default(),
        Some(c) => {
            Scenario::from_toml_str(&c.text).map_err(|e| study_error(Some(c.origin.as_str()), e))?
        }
    };
    if let Some(n) = a.samples {
        sc.study.samples = n;
    }
    if let Some(s) = a.seed {
        sc.study.seed = s;
    }
    let ctx = StudyContext::new(sc).map_err(|e| {
        let origin = match (&e, a.samples) {
            (daf_study::StudyError::Scenario { key, .. }, Some(n)) if key == "study.samples" => {
                Some(format!("samples={n}"))
            }
            _ => a.config.as_ref().map(|c| c.origin.clone()),
        };
        study_error(origin.as_deref(), e)
    })?;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir, a.force)?;
    }
    let st = &ctx.scenario.study;
    let n_jobs = st.classes.len() * st.samples;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let step = (n_jobs / 20).max(1);
    // One line redrawn on a terminal; a line per 5 % where stderr is a file or a notebook.
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let tick = || {
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if a.progress && (k % step == 0 || k == n_jobs) {
            if terminal {
                eprint!("\rdaf: samples {k}/{n_jobs}{}", if k == n_jobs { "\n" } else { "" });
            } else {
                eprintln!("daf: samples {k}/{n_jobs}");
            }
        }
    };
    let mut set = daf_study::runner::run_samples(&ctx, Shard::WHOLE, &tick)
        .map_err(|e| study_error(None, e))?;
    let csv = daf_study::samples::to_csv(&set.rows);
    let mut manifest = daf_study::manifest::Manifest::new(
        &ctx.scenario,
        String::new(),
        Shard::WHOLE,
        set.indices.clone(),
        rayon_threads(),
        daf_study::manifest::Timings { samples: set.timings.clone(), ..Default::default() },
    );
    manifest.samples_sha256 = daf_study::manifest::sha256_hex(csv.as_bytes());
    if a.progress {
        eprintln!("daf: fits");
    }
    let analysis = daf_study::analysis::analyse_with(
        &ctx,
        set.rows.clone(),
        std::mem::take(&mut set.examples),
    )
    .map_err(|e| study_error(None, e))?;
    manifest.timings.statistics_s = analysis.statistics_s;
    manifest.fitted = true;
    let fits_json = daf_study::fits::fits_json(&analysis.fits);
    let scenario_toml = ctx.scenario.to_toml();
    if let Some(dir) = &a.out {
        // The CLI's order: stale results out first, so a failure leaves no old manifest.
        for name in OUTPUTS {
            let p = dir.join(name);
            if p.exists() {
                fs::remove_file(&p).map_err(|e| io_error(&p, e))?;
            }
        }
        write_atomic(&dir.join("scenario.toml"), scenario_toml.as_bytes())?;
        write_atomic(&dir.join("samples.csv"), csv.as_bytes())?;
        write_atomic(&dir.join("fits.json"), fits_json.as_bytes())?;
        if a.progress {
            eprintln!("daf: report");
        }
        let t = Instant::now();
        let report = daf_report::study::render(&daf_report::study::ReportInput {
            scenario: &ctx.scenario,
            analysis: &analysis,
            frequencies_hz: &ctx.frequencies(),
            paper_case: ctx.scenario.is_paper_case(),
        });
        let figures = dir.join(daf_report::study::FIGURE_DIR);
        fs::create_dir_all(&figures).map_err(|e| io_error(&figures, e))?;
        for f in &report.figures {
            write_atomic(&figures.join(&f.name), f.csv.as_bytes())?;
        }
        write_atomic(&dir.join("report.html"), report.html.as_bytes())?;
        write_atomic(&dir.join("report.md"), report.markdown.as_bytes())?;
        manifest.timings.report_s = analysis.examples_s + t.elapsed().as_secs_f64();
    }
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    let manifest_json = manifest.to_json();
    if let Some(dir) = &a.out {
        write_atomic(&dir.join("manifest.json"), manifest_json.as_bytes())?;
        if a.progress {
            eprintln!("daf: wrote {}", dir.display());
        }
    }
    Ok(Study {
        rows: analysis.rows,
        fits_json,
        manifest_json,
        scenario_toml,
        warnings: ctx.warnings.clone(),
    })
}

/// The default scenario's TOML, every key commented (`daf config default`).
pub fn default_config() -> &'static str {
    daf_study::scenario::DEFAULT_TOML
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn io_error(p: &Path, e: std::io::Error) -> Error {
    Error { message: format!("out: {}: {e}", p.display()), bad_input: false }
}

/// Create `dir` if missing; refuse a non-empty one unless `force` (as `daf run --out`).
fn prepare_out_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::bad(format!(
                "out {}: exists and is not a directory",
                dir.display()
            )));
        }
        let non_empty = fs::read_dir(dir).map_err(|e| io_error(dir, e))?.next().is_some();
        if non_empty && !force {
            return Err(Error::bad(format!(
                "out {}: directory is not empty (use force=True to overwrite)",
                dir.display()
            )));
        }
        Ok(())
    } else {
        fs::create_dir_all(dir).map_err(|e| io_error(dir, e))
    }
}

/// Write under a temporary name beside `path`, then rename: an interrupted write never leaves a
/// file that looks complete.
fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    written.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_error(path, e)
    })
}

/// Sample rows as columns, for Python: numbers, and text for `class` and `girder`.
pub struct SampleColumns {
    /// Column names in `samples.csv` order, with their values.
    pub floats: BTreeMap<&'static str, Vec<f64>>,
    /// Integer columns.
    pub ints: BTreeMap<&'static str, Vec<i64>>,
    /// Text columns.
    pub text: BTreeMap<&'static str, Vec<String>>,
    /// `governing`.
    pub governing: Vec<bool>,
}

/// The columns of `samples.csv` (`daf_study::samples::HEADER`), by kind.
pub fn sample_columns(rows: &[SampleRow]) -> SampleColumns {
    let f = |g: fn(&SampleRow) -> f64| rows.iter().map(g).collect::<Vec<_>>();
    let i = |g: fn(&SampleRow) -> i64| rows.iter().map(g).collect::<Vec<_>>();
    let floats = BTreeMap::from([
        ("fraction", f(|r| r.fraction)),
        ("x_m", f(|r| r.x_m)),
        ("d_max_m", f(|r| r.d_max_m)),
        ("s_max_m", f(|r| r.s_max_m)),
        ("dd_max_m", f(|r| r.dd_max_m)),
        ("daf", f(|r| r.daf)),
        ("daf_n", f(|r| r.daf_n)),
        ("heaviest_gvw_kn", f(|r| r.heaviest_gvw_kn)),
    ]);
    let ints = BTreeMap::from([
        ("sample", i(|r| r.sample as i64)),
        ("vehicles", i(|r| r.vehicles as i64)),
        ("max_on_span", i(|r| r.max_on_span as i64)),
        ("heaviest_lane", i(|r| r.heaviest_lane as i64)),
        ("contact_losses", i(|r| r.contact_losses as i64)),
    ]);
    let text = BTreeMap::from([
        ("class", rows.iter().map(|r| r.class.clone()).collect()),
        ("girder", rows.iter().map(|r| daf_study::samples::girder_text(r.girder)).collect()),
    ]);
    SampleColumns { floats, ints, text, governing: rows.iter().map(|r| r.governing).collect() }
}

/// The column names of `samples.csv`, in order.
pub fn sample_header() -> Vec<&'static str> {
    daf_study::samples::HEADER.split(',').collect()
}
