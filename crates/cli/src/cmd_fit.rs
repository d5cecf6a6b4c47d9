//! `daf fit`: a peaks-over-threshold (default) or block-maxima analysis of a column of data,
//! optionally time-indexed and declustered (docs/evt.md).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use daf_evt::time::{Duration, TimeKind, TimeUnit, YEAR_S};
use daf_evt::{
    BmFit, BmOptions, EvtError, GevPriorSpec, McmcOptions, Names, Param, PotFit, PotOptions,
    PriorSpec, RunLength, ThresholdSpec,
};
use daf_study::csv_io::{Num, csv_text, csv_writer, opt as opt_num};

use crate::exit::bad_input;
use crate::input::{read_column, read_timed};
use crate::output::{AtomicFile, prepare_out_dir, write_atomic};

/// The most parametric-bootstrap replicates (each refits the model; 10⁵ take minutes).
pub const MAX_BOOTSTRAP: usize = 100_000;

/// Options of `daf fit`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Data file: a CSV with a header row (choose the column with --column) or one value per line.
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Column of the CSV file to fit.
    #[arg(long, value_name = "NAME")]
    pub column: Option<String>,
    /// `pot` (peaks over threshold, GPD) or `bm` (block maxima, GEV).
    #[arg(long, default_value = "pot", value_parser = ["pot", "bm"])]
    pub method: String,
    /// Threshold (pot): a value (1.25), an empirical quantile (q0.85) or `auto` (ForwardStop,
    /// docs/evt.md). Default auto.
    #[arg(long, value_name = "U|qP|auto", allow_hyphen_values = true)]
    pub threshold: Option<String>,
    /// Fewest exceedances accepted (pot); fewer is an error.
    #[arg(long, default_value_t = 20)]
    pub min_exceedances: usize,
    /// Blocks of N consecutive observations (bm).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub block_size: Option<i64>,
    /// Blocks of a duration of the time column (bm): 1y (calendar years for dates), 30d, 1d, 6h….
    #[arg(long, value_name = "DURATION")]
    pub block: Option<String>,
    /// Column of times: ISO dates or date-times, or numbers with --time-unit. Rates are then
    /// per year and return periods in years.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Unit of numeric times: s, min, h, d, w or y.
    #[arg(long, value_name = "UNIT")]
    pub time_unit: Option<String>,
    /// Runs declustering (pot): a run length of R observations, or a duration (2d) with
    /// --time-column. Keeps cluster maxima; levels use the extremal index.
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub decluster: Option<String>,
    /// Prior: `mle` (the paper's MLE-informed Normal priors), `normal` (give the --prior-*
    /// values) or `flat`.
    #[arg(long, default_value = "mle", value_parser = ["mle", "normal", "flat"])]
    pub prior: String,
    /// For `--prior mle`: multiply the MLE standard errors by this to get the prior sds.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub prior_scale: f64,
    /// For `--prior normal` with `--method bm`: mean of μ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_mu_mean: Option<f64>,
    /// For `--prior normal` with `--method bm`: sd of μ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_mu_sd: Option<f64>,
    /// For `--prior normal`: mean of σ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_sigma_mean: Option<f64>,
    /// For `--prior normal`: sd of σ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_sigma_sd: Option<f64>,
    /// For `--prior normal`: mean of ξ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_xi_mean: Option<f64>,
    /// For `--prior normal`: sd of ξ's prior.
    #[arg(long, allow_hyphen_values = true)]
    pub prior_xi_sd: Option<f64>,
    /// MCMC chains.
    #[arg(long, default_value_t = 4)]
    pub chains: usize,
    /// Iterations per chain, burn-in included.
    #[arg(long, default_value_t = 20_000)]
    pub iterations: usize,
    /// Burn-in iterations discarded per chain (proposal scales are tuned during them only).
    #[arg(long, default_value_t = 5_000)]
    pub burn_in: usize,
    /// Keep every N-th draw after burn-in.
    #[arg(long, default_value_t = 1)]
    pub thin: usize,
    /// Random seed (chain k uses stream k of it).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Return periods T, comma-separated (years with --time-column).
    #[arg(long, default_value = "25,50,75,100", value_delimiter = ',', allow_hyphen_values = true)]
    pub periods: Vec<f64>,
    /// Observations per period M (pot; default 1, the paper's convention), or blocks per period
    /// (bm; default 1). Not with --time-column, where periods are years.
    #[arg(long, allow_hyphen_values = true)]
    pub per_period: Option<f64>,
    /// Parametric-bootstrap replicates for the KS and AD p-values (0 = off).
    #[arg(long, default_value_t = 0)]
    pub bootstrap: usize,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write fit.json, chains.csv, qq.csv, return_levels.csv, the method's tables and SVG
    /// figures into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty --out directory.
    #[arg(long)]
    pub force: bool,
}

/// The engine's parameters named as `daf fit`'s flags (`Param::BurnIn` → `--burn-in`).
pub struct Flags;

impl Names for Flags {
    fn name(&self, p: Param) -> String {
        format!("--{}", p.name().replace('_', "-"))
    }
}

/// An engine error about an option, as `--option: what is wrong`.
fn option_error(e: EvtError) -> anyhow::Error {
    match e {
        EvtError::InvalidParameter { param, reason } => {
            bad_input(format!("{}: {}", Flags.name(param), reason.render(&Flags)))
        }
        e => bad_input(e.to_string()),
    }
}

/// How blocks are formed (bm).
enum BlockRule {
    Count(usize),
    Time(Duration),
}

/// Everything `daf fit` will do, checked before any data are read or fitted.
struct Plan {
    method: Method,
    time_unit: Option<TimeUnit>,
}

enum Method {
    Pot(PotOptions),
    Bm(BmOptions, BlockRule),
}

/// Check every option (issue 13: before any expensive work, so a typo costs nothing).
fn plan(a: &Args) -> Result<Plan> {
    let mcmc = McmcOptions::default()
        .chains(a.chains)
        .iterations(a.iterations)
        .burn_in(a.burn_in)
        .thin(a.thin)
        .seed(a.seed);
    mcmc.validate().map_err(option_error)?;
    if a.bootstrap > MAX_BOOTSTRAP {
        return Err(bad_input(format!(
            "--bootstrap: {} is more than {MAX_BOOTSTRAP} (each replicate refits the model)",
            a.bootstrap
        )));
    }
    if a.prior == "mle" {
        EvtError::check_number(Param::PriorScale, a.prior_scale, true).map_err(option_error)?;
    }
    let timed = a.time_column.is_some();
    let time_unit = match &a.time_unit {
        Some(u) if !timed => {
            return Err(bad_input(format!("--time-unit {u}: needs --time-column")));
        }
        Some(u) => Some(TimeUnit::parse_option(u).map_err(option_error)?),
        None => None,
    };
    if let Some(m) = a.per_period {
        if timed {
            return Err(bad_input(
                "--per-period: not with --time-column (periods are then years)".to_string(),
            ));
        }
        EvtError::check_number(Param::PerPeriod, m, true).map_err(option_error)?;
    }
    let need = |v: Option<f64>, name: &str| {
        v.ok_or_else(|| bad_input(format!("--prior normal needs --{name}")))
    };
    let bm = a.method == "bm";
    let refuse = |cond: bool, flag: &str, why: &str| -> Result<()> {
        if cond { Err(bad_input(format!("{flag}: {why}"))) } else { Ok(()) }
    };
    if bm {
        refuse(a.threshold.is_some(), "--threshold", "not used by --method bm")?;
        refuse(
            a.decluster.is_some(),
            "--decluster",
            "not used by --method bm (block maxima need no declustering)",
        )?;
        let rule = match (a.block_size, &a.block) {
            (Some(_), Some(_)) => {
                return Err(bad_input("--block-size, --block: give one of them, not both"));
            }
            (None, None) => {
                return Err(bad_input(
                    "--method bm: give --block-size N or --block DURATION (with --time-column)",
                ));
            }
            (Some(n), None) if n < 1 => {
                return Err(bad_input(format!("--block-size: {n} must be at least 1")));
            }
            (Some(n), None) => BlockRule::Count(n as usize),
            (None, Some(d)) => {
                refuse(!timed, "--block", "a duration needs --time-column (or use --block-size)")?;
                BlockRule::Time(Duration::parse(d, Param::Block).map_err(option_error)?)
            }
        };
        let prior = match a.prior.as_str() {
            "mle" => GevPriorSpec::MleInformed { scale: a.prior_scale },
            "flat" => GevPriorSpec::Flat,
            _ => GevPriorSpec::Normal {
                mu: [need(a.prior_mu_mean, "prior-mu-mean")?, need(a.prior_mu_sd, "prior-mu-sd")?],
                sigma: [
                    need(a.prior_sigma_mean, "prior-sigma-mean")?,
                    need(a.prior_sigma_sd, "prior-sigma-sd")?,
                ],
                xi: [need(a.prior_xi_mean, "prior-xi-mean")?, need(a.prior_xi_sd, "prior-xi-sd")?],
            },
        };
        let (per_period, unit) = match &rule {
            BlockRule::Time(d) if d.unit == TimeUnit::Year && time_unit.is_none() => {
                (1.0 / d.count, "years")
            }
            BlockRule::Time(d) => (YEAR_S / d.seconds(), "years"),
            BlockRule::Count(_) => {
                (a.per_period.unwrap_or(1.0), if timed { "years" } else { "blocks" })
            }
        };
        let opts = BmOptions::default()
            .prior(prior)
            .mcmc(mcmc)
            .periods(a.periods.clone())
            .per_period(per_period)
            .period_unit(unit.into())
            .bootstrap(a.bootstrap);
        opts.validate().map_err(option_error)?;
        daf_evt::bm::check_bm_periods(&opts.periods, opts.per_period).map_err(option_error)?;
        if let GevPriorSpec::Normal { mu, sigma, xi } = prior {
            let params = [
                (Param::PriorMuMean, Param::PriorMuSd),
                (Param::PriorSigmaMean, Param::PriorSigmaSd),
                (Param::PriorXiMean, Param::PriorXiSd),
            ];
            for ((pm, psd), [m, sd]) in params.into_iter().zip([mu, sigma, xi]) {
                EvtError::check_number(pm, m, false).map_err(option_error)?;
                EvtError::check_number(psd, sd, true).map_err(option_error)?;
            }
        }
        return Ok(Plan { method: Method::Bm(opts, rule), time_unit });
    }
    refuse(a.block_size.is_some(), "--block-size", "only with --method bm")?;
    refuse(a.block.is_some(), "--block", "only with --method bm")?;
    refuse(
        a.prior_mu_mean.is_some() || a.prior_mu_sd.is_some(),
        "--prior-mu-mean, --prior-mu-sd",
        "only with --method bm (the GPD has no location)",
    )?;
    if a.min_exceedances < 3 {
        return Err(bad_input(format!(
            "--min-exceedances: {} must be at least 3",
            a.min_exceedances
        )));
    }
    let threshold: ThresholdSpec =
        a.threshold.as_deref().unwrap_or("auto").parse().map_err(option_error)?;
    let prior = match a.prior.as_str() {
        "mle" => PriorSpec::MleInformed { scale: a.prior_scale },
        "flat" => PriorSpec::Flat,
        _ => PriorSpec::Normal {
            sigma_mean: need(a.prior_sigma_mean, "prior-sigma-mean")?,
            sigma_sd: need(a.prior_sigma_sd, "prior-sigma-sd")?,
            xi_mean: need(a.prior_xi_mean, "prior-xi-mean")?,
            xi_sd: need(a.prior_xi_sd, "prior-xi-sd")?,
        },
    };
    if let PriorSpec::Normal { sigma_mean, sigma_sd, xi_mean, xi_sd } = prior {
        let check = EvtError::check_number;
        check(Param::PriorSigmaMean, sigma_mean, false).map_err(option_error)?;
        check(Param::PriorSigmaSd, sigma_sd, true).map_err(option_error)?;
        check(Param::PriorXiMean, xi_mean, false).map_err(option_error)?;
        check(Param::PriorXiSd, xi_sd, true).map_err(option_error)?;
    }
    daf_evt::check_period_values(&a.periods).map_err(option_error)?;
    let decluster = match &a.decluster {
        None => None,
        Some(r) => Some(parse_run(r, timed)?),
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
    Ok(Plan { method: Method::Pot(opts), time_unit })
}

/// `--decluster`: a whole number of observations ≥ 1, or a duration with --time-column.
fn parse_run(r: &str, timed: bool) -> Result<RunLength> {
    let t = r.trim();
    if let Ok(v) = t.parse::<f64>() {
        if !(v >= 1.0 && v.fract() == 0.0 && v < 1e12) {
            return Err(bad_input(format!(
                "--decluster: run length {t} must be a whole number of observations ≥ 1 (or a \
                 duration such as 2d with --time-column)"
            )));
        }
        return Ok(RunLength::Observations(v as usize));
    }
    let d = Duration::parse(t, Param::Decluster).map_err(option_error)?;
    if !timed {
        return Err(bad_input(format!(
            "--decluster {t}: a duration needs --time-column (or give a number of observations)"
        )));
    }
    Ok(RunLength::Duration { seconds: d.seconds(), label: d.label })
}

/// Check that `--out` can be written before the fit, so that a fit is never lost to an
/// unwritable folder: an existing folder gets a probe file; a new one is checked on the nearest
/// existing parent (it is created only after the fit).
fn check_out(dir: &Path, force: bool) -> Result<()> {
    let unwritable = |what: &Path, e: std::io::Error| {
        bad_input(format!("--out {}: cannot write in {}: {e}", dir.display(), what.display()))
    };
    if dir.exists() {
        prepare_out_dir(dir, force)?;
        let probe = dir.join(format!(".daf-probe-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(|e| unwritable(dir, e))?;
        let _ = std::fs::remove_file(&probe);
        return Ok(());
    }
    let mut parent = dir.parent();
    while let Some(p) = parent {
        let p = if p.as_os_str().is_empty() { Path::new(".") } else { p };
        if p.exists() {
            if !p.is_dir() {
                return Err(bad_input(format!(
                    "--out {}: {} is not a directory",
                    dir.display(),
                    p.display()
                )));
            }
            let probe = p.join(format!(".daf-probe-{}", std::process::id()));
            std::fs::create_dir(&probe).map_err(|e| unwritable(p, e))?;
            let _ = std::fs::remove_dir(&probe);
            return Ok(());
        }
        parent = p.parent();
    }
    Ok(())
}

/// The data, and the times in seconds when a time column is given.
fn read_data(a: &Args, unit: Option<TimeUnit>) -> Result<(Vec<f64>, Option<Vec<f64>>, String)> {
    let Some(tc) = &a.time_column else {
        let data = read_column(&a.input, a.column.as_deref())?;
        return Ok((data, None, a.column.clone().unwrap_or_else(|| "x".to_string())));
    };
    let t = read_timed(&a.input, a.column.as_deref(), tc)?;
    let file = a.input.display();
    let mut secs = Vec::with_capacity(t.times.len());
    for (raw, line) in t.times.iter().zip(&t.lines) {
        let v = daf_evt::time::parse_time(raw, unit)
            .map_err(|m| bad_input(format!("--input {file}: line {line}, column {tc}: {m}")))?;
        secs.push(v);
    }
    if let Some((i, what)) = daf_evt::time::check_increasing(&secs) {
        let (l, l0) = (t.lines[i], t.lines[i - 1]);
        let why = if what == "duplicate" {
            format!("time `{}` repeats line {l0}", t.times[i])
        } else {
            format!(
                "time `{}` is before line {l0}'s `{}` (sort the file by time)",
                t.times[i],
                t.times[i - 1]
            )
        };
        return Err(bad_input(format!("--input {file}: line {l}, column {tc}: {why}")));
    }
    Ok((t.values, Some(secs), t.name))
}

/// Run `daf fit`.
pub fn run(a: Args) -> Result<()> {
    let plan = plan(&a)?;
    if let Some(dir) = &a.out {
        check_out(dir, a.force)?;
    }
    let (data, times, var) = read_data(&a, plan.time_unit)?;
    match plan.method {
        Method::Pot(opts) => run_pot(&a, &opts, &data, times.as_deref(), &var),
        Method::Bm(opts, rule) => {
            let kind = match plan.time_unit {
                Some(u) => TimeKind::Numeric(u),
                None => TimeKind::Iso,
            };
            run_bm(&a, &opts, &rule, &data, times.as_deref(), kind, &var)
        }
    }
}

/// Report the time coverage on stderr (gaps named).
fn note_coverage(c: &daf_evt::time::Coverage, kind: TimeKind) {
    let f = |t: f64| daf_evt::time::format_time(t, kind);
    let mut s = format!(
        "note: time index {} to {}: {:.4} years covered of a {:.4}-year span",
        f(c.start),
        f(c.end),
        c.covered_years,
        c.span_years
    );
    if c.n_gaps > 0 {
        let longest = c.gaps.iter().max_by(|a, b| a.years.total_cmp(&b.years)).unwrap();
        let _ = write!(
            s,
            "; {} gap(s) longer than {} median steps left out, the longest {} to {} ({:.3} years)",
            c.n_gaps,
            daf_evt::time::GAP_FACTOR,
            f(longest.from),
            f(longest.to),
            longest.years
        );
    } else {
        s.push_str("; no gaps");
    }
    eprintln!("{s}");
}

fn run_pot(
    a: &Args,
    opts: &PotOptions,
    data: &[f64],
    times: Option<&[f64]>,
    var: &str,
) -> Result<()> {
    // The automatic threshold is the only long stage (~4000 refits): show its progress.
    let progress = crate::progress::Progress::new();
    let bar: std::sync::OnceLock<crate::progress::Counter> = std::sync::OnceLock::new();
    let tick = |_done: usize, total: usize| {
        bar.get_or_init(|| progress.counter("auto threshold: bootstrap refits", total)).inc();
    };
    let fit = daf_evt::fit_pot_with_progress(data, times, opts, &tick).map_err(|e| match e {
        EvtError::InvalidParameter { .. } => option_error(e),
        e => anyhow::Error::new(e).context("fit"),
    })?;
    if let Some(b) = bar.into_inner() {
        b.finish();
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir, a.force)?;
    }
    for w in &fit.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(c) = &fit.time {
        let kind = a
            .time_unit
            .as_deref()
            .and_then(TimeUnit::parse)
            .map_or(TimeKind::Iso, TimeKind::Numeric);
        note_coverage(c, kind);
    }
    eprintln!("note: {}", fit.period_convention);
    let json = serde_json::to_string_pretty(&fit).context("serialise the fit")?;
    if a.json {
        println!("{json}");
    } else {
        print!("{}", table(&fit, var));
    }
    if let Some(dir) = &a.out {
        write_atomic(&dir.join("fit.json"), format!("{json}\n").as_bytes())?;
        write_chains(&fit, &dir.join("chains.csv"), a.burn_in, a.thin)?;
        write_atomic(&dir.join("mrl.csv"), mrl_csv(&fit).as_bytes())?;
        write_atomic(&dir.join("stability.csv"), stability_csv(&fit).as_bytes())?;
        write_atomic(&dir.join("qq.csv"), qq_csv(&fit.qq).as_bytes())?;
        write_atomic(&dir.join("return_levels.csv"), levels_csv(&fit).as_bytes())?;
        for (name, svg) in daf_report::fit_figures::figures(&fit, &format!("{var} (data units)")) {
            write_atomic(&dir.join(name), svg.as_bytes())?;
        }
        eprintln!("wrote {}", dir.display());
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn run_bm(
    a: &Args,
    opts: &BmOptions,
    rule: &BlockRule,
    data: &[f64],
    times: Option<&[f64]>,
    kind: TimeKind,
    var: &str,
) -> Result<()> {
    let mut warnings = Vec::new();
    let blocks = match (rule, times) {
        (BlockRule::Count(n), _) => daf_evt::block_maxima(data, *n).map_err(option_error)?,
        (BlockRule::Time(d), Some(t)) => {
            daf_evt::time::block_maxima_by_time(t, data, kind, d, &mut warnings)
                .map_err(option_error)?
        }
        (BlockRule::Time(_), None) => unreachable!("checked by plan()"),
    };
    let coverage = match times {
        Some(t) => Some(daf_evt::time::coverage(t).map_err(option_error)?),
        None => None,
    };
    let flag = match rule {
        BlockRule::Count(_) => "block-size",
        BlockRule::Time(_) => "block",
    };
    let mut fit = daf_evt::fit_bm(&blocks, opts).map_err(|e| match e {
        // Too few blocks is about the block option the user gave.
        EvtError::InvalidParameter { param: Param::Blocks, reason } => {
            bad_input(format!("--{flag}: {}", reason.render(&Flags)))
        }
        EvtError::InvalidParameter { .. } => option_error(e),
        e => anyhow::Error::new(e).context("fit"),
    })?;
    fit.time = coverage;
    warnings.extend(fit.warnings.iter().cloned());
    fit.warnings = warnings;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir, a.force)?;
    }
    for w in &fit.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(c) = &fit.time {
        note_coverage(c, kind);
    }
    eprintln!(
        "note: {} blocks ({}), {} per period; periods in {}",
        fit.n_blocks, fit.block_rule, fit.per_period, fit.period_unit
    );
    let json = serde_json::to_string_pretty(&fit).context("serialise the fit")?;
    if a.json {
        println!("{json}");
    } else {
        print!("{}", bm_table(&fit, var));
    }
    if let Some(dir) = &a.out {
        write_atomic(&dir.join("fit.json"), format!("{json}\n").as_bytes())?;
        write_bm_chains(&fit, &dir.join("chains.csv"), a.burn_in, a.thin)?;
        write_atomic(&dir.join("blocks.csv"), blocks_csv(&fit).as_bytes())?;
        write_atomic(&dir.join("qq.csv"), qq_csv(&fit.qq).as_bytes())?;
        write_atomic(&dir.join("return_levels.csv"), bm_levels_csv(&fit).as_bytes())?;
        let label = format!("{var} (data units)");
        let qq = daf_report::fit_figures::qq_panel_of(&fit.qq, 0.0, &label, "block maxima");
        let pp = daf_report::fit_figures::pp_panel_of(&fit.qq, "block maxima");
        write_atomic(&dir.join("qq_pp.svg"), daf_report::fit_figures::pair([qq, pp]).as_bytes())?;
        eprintln!("wrote {}", dir.display());
    }
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.5}"))
}

/// The readable report on stdout.
fn table(f: &PotFit, var: &str) -> String {
    let mut s = String::new();
    let m = &f.mle;
    let p = &f.posterior;
    let _ = writeln!(
        s,
        "POT–GPD fit of {var}: N = {}, threshold u = {} ({})",
        f.n, f.threshold, f.threshold_rule
    );
    let _ = writeln!(s, "exceedances n_u = {}, rate λ_u = {:.5}", f.n_exceed, f.rate);
    let _ = writeln!(s);
    let _ = writeln!(s, "{:<22}{:>12}{:>12}{:>26}", "", "sigma", "xi", "xi 95 % (profile)");
    let _ = writeln!(
        s,
        "{:<22}{:>12.5}{:>12.5}{:>13}{:>13}",
        "MLE",
        m.sigma,
        m.xi,
        opt(m.xi_ci_profile[0]),
        opt(m.xi_ci_profile[1])
    );
    let _ = writeln!(
        s,
        "{:<22}{:>12.5}{:>12.5}   log-likelihood {:.4}",
        "  standard error", m.se_sigma, m.se_xi, m.loglik
    );
    let pr = &f.prior;
    if pr.kind == "flat" {
        let _ = writeln!(s, "{:<22}{:>12}{:>12}", "prior (flat)", "—", "—");
    } else {
        let _ = writeln!(
            s,
            "{:<22}{:>12}{:>12}",
            format!("prior ({}) mean", pr.kind),
            opt(pr.sigma_mean),
            opt(pr.xi_mean)
        );
        let _ = writeln!(s, "{:<22}{:>12}{:>12}", "  sd", opt(pr.sigma_sd), opt(pr.xi_sd));
    }
    let _ = writeln!(s, "{:<22}{:>12.5}{:>12.5}", "posterior mean", p.sigma.mean, p.xi.mean);
    let _ = writeln!(s, "{:<22}{:>12.5}{:>12.5}", "  sd", p.sigma.sd, p.xi.sd);
    let _ = writeln!(s, "{:<22}{:>12.5}{:>12.5}", "  2.5 %", p.sigma.q025, p.xi.q025);
    let _ = writeln!(s, "{:<22}{:>12.5}{:>12.5}", "  50 %", p.sigma.q50, p.xi.q50);
    let _ = writeln!(s, "{:<22}{:>12.5}{:>12.5}", "  97.5 %", p.sigma.q975, p.xi.q975);
    let _ = writeln!(s, "{:<22}{:>12.4}{:>12.4}", "  R-hat", p.rhat_sigma, p.rhat_xi);
    let _ = writeln!(s, "{:<22}{:>12.0}{:>12.0}", "  ESS bulk", p.ess_sigma, p.ess_xi);
    let _ = writeln!(s, "{:<22}{:>12.0}{:>12.0}", "  ESS tail", p.ess_tail_sigma, p.ess_tail_xi);
    let _ = writeln!(s, "{:<22}{:>12.2e}{:>12.2e}", "  MCSE of mean", p.mcse_sigma, p.mcse_xi);
    let acc = |v: &[f64]| v.iter().map(|a| format!("{a:.2}")).collect::<Vec<_>>().join(" ");
    let _ = writeln!(
        s,
        "  acceptance per chain: sigma {}; xi {}",
        acc(&p.acceptance_sigma),
        acc(&p.acceptance_xi)
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "goodness of fit: KS D = {:.4} (asymptotic p = {}{}), AD A² = {:.4}{}",
        f.ks.statistic,
        opt(f.ks.p_value),
        f.ks.p_value_bootstrap.map_or(String::new(), |v| format!(", bootstrap p = {v:.4}")),
        f.ad.statistic,
        f.ad.p_value_bootstrap.map_or(String::new(), |v| format!(" (bootstrap p = {v:.4})")),
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "return levels, M = {} observation(s) per period:", f.per_period);
    let _ = writeln!(
        s,
        "{:>8}{:>10}{:>8} | {:>10}{:>22}{:>22} | {:>10}{:>10}{:>22} | {:>10}{:>10}",
        "T",
        "m",
        "m·λ_u",
        "MLE",
        "delta 95 %",
        "profile 95 %",
        "post mean",
        "median",
        "95 % credible",
        "GEV MLE",
        "GEV mean"
    );
    for r in &f.return_levels {
        let _ = writeln!(
            s,
            "{:>8}{:>10}{:>8.2} | {:>10.5}{:>11.5}{:>11.5}{:>11}{:>11} | {:>10.5}{:>10.5}{:>11.5}{:>11.5} | {:>10.5}{:>10.5}",
            r.period,
            r.m,
            r.expected_exceedances,
            r.mle,
            r.mle_ci[0],
            r.mle_ci[1],
            opt(r.mle_ci_profile[0]),
            opt(r.mle_ci_profile[1]),
            r.posterior.mean,
            r.posterior.q50,
            r.posterior.q025,
            r.posterior.q975,
            r.gev.mle,
            r.gev.posterior.mean
        );
    }
    let _ = writeln!(s, "  {}\n  {}", f.formulas.pot, f.formulas.gev);
    let g = &f.gev;
    let _ = writeln!(
        s,
        "GEV of the per-period maximum (Poisson–GPD map): μ = {:.5}, σ = {:.5}, ξ = {:.5}",
        g.mu, g.sigma, g.xi
    );
    let ub = &f.upper_bound;
    let _ = writeln!(
        s,
        "upper end point: MLE {}, posterior mean {}, median {}, 95 % [{}, {}], P(ξ < 0) = {:.4}",
        opt(ub.mle),
        opt(ub.posterior_mean),
        opt(ub.posterior_median),
        opt(ub.posterior_q025),
        opt(ub.posterior_q975),
        ub.p_xi_negative
    );
    s
}

fn write_chains(f: &PotFit, path: &std::path::Path, burn_in: usize, thin: usize) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    let err = || format!("cannot write {}", path.display());
    let mut w = csv_writer(&mut file, &["chain", "iteration", "sigma", "xi"]).with_context(err)?;
    // `iteration` is the sampler's 1-based iteration number of the kept draw, burn-in included.
    for (c, ch) in f.chains.iter().enumerate() {
        for (i, (&s, &k)) in ch.sigma.iter().zip(&ch.xi).enumerate() {
            w.serialize((c + 1, burn_in + i * thin + 1, Num(s), Num(k))).with_context(err)?;
        }
    }
    w.flush().with_context(err)?;
    drop(w);
    file.finish()
}

fn mrl_csv(f: &PotFit) -> String {
    let rows = f
        .mrl
        .iter()
        .map(|r| (Num(r.threshold), r.n_exceed, Num(r.mean_excess), Num(r.lo), Num(r.hi)));
    csv_text(&["threshold", "n_exceed", "mean_excess", "lo", "hi"], rows)
}

fn stability_csv(f: &PotFit) -> String {
    let header = [
        "threshold",
        "n_exceed",
        "sigma_star",
        "sigma_star_lo",
        "sigma_star_hi",
        "xi",
        "xi_lo",
        "xi_hi",
    ];
    let rows = f.stability.iter().map(|r| {
        (
            Num(r.threshold),
            r.n_exceed,
            Num(r.sigma_star),
            Num(r.sigma_star_lo),
            Num(r.sigma_star_hi),
            Num(r.xi),
            Num(r.xi_lo),
            Num(r.xi_hi),
        )
    });
    csv_text(&header, rows)
}

fn qq_csv(qq: &[daf_evt::QqPoint]) -> String {
    let rows = qq.iter().map(|q| (Num(q.p), Num(q.empirical), Num(q.model), Num(q.model_cdf)));
    csv_text(&["p", "empirical", "model", "model_cdf"], rows)
}

fn levels_csv(f: &PotFit) -> String {
    let header = [
        "period",
        "m",
        "expected_exceedances",
        "mle",
        "mle_lo",
        "mle_hi",
        "profile_lo",
        "profile_hi",
        "post_mean",
        "post_q025",
        "post_q50",
        "post_q975",
        "gev_mle",
        "gev_post_mean",
        "gev_post_q025",
        "gev_post_q50",
        "gev_post_q975",
    ];
    let rows = f.return_levels.iter().map(|r| {
        let (p, g) = (&r.posterior, &r.gev.posterior);
        [
            Some(r.period),
            Some(r.m),
            Some(r.expected_exceedances),
            Some(r.mle),
            Some(r.mle_ci[0]),
            Some(r.mle_ci[1]),
            r.mle_ci_profile[0],
            r.mle_ci_profile[1],
            Some(p.mean),
            Some(p.q025),
            Some(p.q50),
            Some(p.q975),
            Some(r.gev.mle),
            Some(g.mean),
            Some(g.q025),
            Some(g.q50),
            Some(g.q975),
        ]
        .map(opt_num)
    });
    csv_text(&header, rows)
}

/// The readable report of a block-maxima fit.
fn bm_table(f: &BmFit, var: &str) -> String {
    let mut s = String::new();
    let m = &f.mle;
    let p = &f.posterior;
    let _ = writeln!(
        s,
        "Block maxima–GEV fit of {var}: N = {}, {} blocks of {}{}",
        f.n,
        f.n_blocks,
        f.block_rule,
        if f.dropped > 0 {
            format!(" ({} trailing observations left out)", f.dropped)
        } else {
            String::new()
        }
    );
    let _ = writeln!(s);
    let _ =
        writeln!(s, "{:<22}{:>12}{:>12}{:>12}{:>26}", "", "mu", "sigma", "xi", "xi 95 % (profile)");
    let _ = writeln!(
        s,
        "{:<22}{:>12.5}{:>12.5}{:>12.5}{:>13}{:>13}",
        "MLE",
        m.mu,
        m.sigma,
        m.xi,
        opt(m.xi_ci_profile[0]),
        opt(m.xi_ci_profile[1])
    );
    let _ = writeln!(
        s,
        "{:<22}{:>12.5}{:>12.5}{:>12.5}   log-likelihood {:.4}",
        "  standard error", m.se_mu, m.se_sigma, m.se_xi, m.loglik
    );
    let pr = &f.prior;
    if pr.kind == "flat" {
        let _ = writeln!(s, "{:<22}{:>12}{:>12}{:>12}", "prior (flat)", "—", "—", "—");
    } else {
        let _ = writeln!(
            s,
            "{:<22}{:>12}{:>12}{:>12}",
            format!("prior ({}) mean", pr.kind),
            opt(pr.mu_mean),
            opt(pr.sigma_mean),
            opt(pr.xi_mean)
        );
        let _ = writeln!(
            s,
            "{:<22}{:>12}{:>12}{:>12}",
            "  sd",
            opt(pr.mu_sd),
            opt(pr.sigma_sd),
            opt(pr.xi_sd)
        );
    }
    let row = |s: &mut String, name: &str, a: f64, b: f64, c: f64| {
        let _ = writeln!(s, "{name:<22}{a:>12.5}{b:>12.5}{c:>12.5}");
    };
    row(&mut s, "posterior mean", p.mu.mean, p.sigma.mean, p.xi.mean);
    row(&mut s, "  sd", p.mu.sd, p.sigma.sd, p.xi.sd);
    row(&mut s, "  2.5 %", p.mu.q025, p.sigma.q025, p.xi.q025);
    row(&mut s, "  50 %", p.mu.q50, p.sigma.q50, p.xi.q50);
    row(&mut s, "  97.5 %", p.mu.q975, p.sigma.q975, p.xi.q975);
    let _ = writeln!(
        s,
        "{:<22}{:>12.4}{:>12.4}{:>12.4}",
        "  R-hat", p.rhat_mu, p.rhat_sigma, p.rhat_xi
    );
    let _ = writeln!(
        s,
        "{:<22}{:>12.0}{:>12.0}{:>12.0}",
        "  ESS bulk", p.ess_mu, p.ess_sigma, p.ess_xi
    );
    let _ = writeln!(
        s,
        "{:<22}{:>12.0}{:>12.0}{:>12.0}",
        "  ESS tail", p.ess_tail_mu, p.ess_tail_sigma, p.ess_tail_xi
    );
    let acc = |v: &[f64]| v.iter().map(|a| format!("{a:.2}")).collect::<Vec<_>>().join(" ");
    let _ = writeln!(s, "  acceptance per chain (joint proposals): {}", acc(&p.acceptance_mu));
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "goodness of fit: KS D = {:.4} (asymptotic p = {}{}), AD A² = {:.4}{}",
        f.ks.statistic,
        opt(f.ks.p_value),
        f.ks.p_value_bootstrap.map_or(String::new(), |v| format!(", bootstrap p = {v:.4}")),
        f.ad.statistic,
        f.ad.p_value_bootstrap.map_or(String::new(), |v| format!(" (bootstrap p = {v:.4})")),
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "return levels, T in {} ({} block(s) per period):",
        f.period_unit, f.per_period
    );
    let _ = writeln!(
        s,
        "{:>8}{:>10} | {:>10}{:>22}{:>22} | {:>10}{:>10}{:>22}",
        "T", "blocks", "MLE", "delta 95 %", "profile 95 %", "post mean", "median", "95 % credible"
    );
    for r in &f.return_levels {
        let _ = writeln!(
            s,
            "{:>8}{:>10} | {:>10.5}{:>11.5}{:>11.5}{:>11}{:>11} | {:>10.5}{:>10.5}{:>11.5}{:>11.5}",
            r.period,
            r.blocks,
            r.mle,
            r.mle_ci[0],
            r.mle_ci[1],
            opt(r.mle_ci_profile[0]),
            opt(r.mle_ci_profile[1]),
            r.posterior.mean,
            r.posterior.q50,
            r.posterior.q025,
            r.posterior.q975
        );
    }
    let _ = writeln!(s, "  {}", f.formula);
    let ub = &f.upper_bound;
    let _ = writeln!(
        s,
        "upper end point μ − σ/ξ: MLE {}, posterior median {}, 95 % [{}, {}], P(ξ < 0) = {:.4}",
        opt(ub.mle),
        opt(ub.posterior_median),
        opt(ub.posterior_q025),
        opt(ub.posterior_q975),
        ub.p_xi_negative
    );
    s
}

fn write_bm_chains(f: &BmFit, path: &Path, burn_in: usize, thin: usize) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    let err = || format!("cannot write {}", path.display());
    let header = ["chain", "iteration", "mu", "sigma", "xi"];
    let mut w = csv_writer(&mut file, &header).with_context(err)?;
    for (c, ch) in f.chains.iter().enumerate() {
        let [m, s, k] = &ch.draws;
        for i in 0..m.len() {
            let row = (c + 1, burn_in + i * thin + 1, Num(m[i]), Num(s[i]), Num(k[i]));
            w.serialize(row).with_context(err)?;
        }
    }
    w.flush().with_context(err)?;
    drop(w);
    file.finish()
}

fn blocks_csv(f: &BmFit) -> String {
    let rows = f.blocks.iter().map(|b| (&b.label, b.count, Num(b.maximum)));
    csv_text(&["block", "count", "maximum"], rows)
}

fn bm_levels_csv(f: &BmFit) -> String {
    let header = [
        "period",
        "blocks",
        "mle",
        "mle_lo",
        "mle_hi",
        "profile_lo",
        "profile_hi",
        "post_mean",
        "post_q025",
        "post_q50",
        "post_q975",
    ];
    let rows = f.return_levels.iter().map(|r| {
        let p = &r.posterior;
        [
            Some(r.period),
            Some(r.blocks),
            Some(r.mle),
            Some(r.mle_ci[0]),
            Some(r.mle_ci[1]),
            r.mle_ci_profile[0],
            r.mle_ci_profile[1],
            Some(p.mean),
            Some(p.q025),
            Some(p.q50),
            Some(p.q975),
        ]
        .map(opt_num)
    });
    csv_text(&header, rows)
}
