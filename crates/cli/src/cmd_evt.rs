//! `daf evt params gpd|gev`: return levels, the GEV map and the upper end point from given
//! parameters rather than data (docs/evt.md).

use std::fmt::Write as _;

use anyhow::Result;
use daf_evt::{
    GEV_FORMULA, GEV_MAP_FORMULA, GevParams, POT_FORMULA, check_period_values, check_periods,
    gev_from_gpd, gev_return_level, gev_upper_bound, gpd_upper_bound, pot_return_level,
};
use serde::Serialize;

use crate::exit::bad_input;
use daf_report::tables::sig;

/// Subcommands of `daf evt`.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Return levels and upper bound from given distribution parameters.
    #[command(subcommand)]
    Params(Params),
}

/// The distribution of `daf evt params`.
#[derive(clap::Subcommand, Debug)]
pub enum Params {
    /// Peaks over threshold: GPD(σ, ξ) above u with exceedance rate λ_u.
    Gpd(GpdArgs),
    /// GEV(μ, σ, ξ) of the per-period maximum.
    Gev(GevArgs),
}

/// Options of `daf evt params gpd`.
#[derive(clap::Args, Debug)]
pub struct GpdArgs {
    /// Threshold u.
    #[arg(long, allow_hyphen_values = true)]
    pub threshold: f64,
    /// GPD scale σ (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub sigma: f64,
    /// GPD shape ξ.
    #[arg(long, allow_hyphen_values = true)]
    pub xi: f64,
    /// Exceedance rate λ_u = n_u/N per observation, in (0, 1].
    #[arg(long, allow_hyphen_values = true)]
    pub rate: f64,
    /// Observations per period M (default 1, the paper's convention).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub per_period: f64,
    /// Return periods T, comma-separated.
    #[arg(long, default_value = "25,50,75,100", value_delimiter = ',')]
    pub periods: Vec<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Options of `daf evt params gev`.
#[derive(clap::Args, Debug)]
pub struct GevArgs {
    /// GEV location μ.
    #[arg(long, allow_hyphen_values = true)]
    pub mu: f64,
    /// GEV scale σ (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub sigma: f64,
    /// GEV shape ξ.
    #[arg(long, allow_hyphen_values = true)]
    pub xi: f64,
    /// Return periods T, comma-separated.
    #[arg(long, default_value = "25,50,75,100", value_delimiter = ',')]
    pub periods: Vec<f64>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct GpdLevel {
    period: f64,
    m: f64,
    expected_exceedances: f64,
    pot: f64,
    gev: f64,
}

#[derive(Serialize)]
struct GpdOut {
    distribution: &'static str,
    threshold: f64,
    sigma: f64,
    xi: f64,
    rate: f64,
    per_period: f64,
    return_levels: Vec<GpdLevel>,
    gev: GevParams,
    upper_bound: Option<f64>,
    gev_upper_bound: Option<f64>,
    formulas: [&'static str; 2],
}

#[derive(Serialize)]
struct GevLevelOut {
    period: f64,
    gev: f64,
}

#[derive(Serialize)]
struct GevOut {
    distribution: &'static str,
    mu: f64,
    sigma: f64,
    xi: f64,
    return_levels: Vec<GevLevelOut>,
    upper_bound: Option<f64>,
    formula: &'static str,
}

fn check(param: daf_evt::Param, v: f64, positive: bool) -> Result<()> {
    use daf_evt::Names;
    let flags = crate::cmd_fit::Flags;
    daf_evt::EvtError::check_number(param, v, positive).map(|_| ()).map_err(|e| {
        // One shape for every error: `--flag value: what is wrong`.
        match e {
            daf_evt::EvtError::InvalidParameter { reason, .. } => {
                bad_input(format!("{} {v}: {}", flags.name(param), reason.render(&flags)))
            }
            other => bad_input(other.to_string()),
        }
    })
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "null (ξ ≥ 0: unbounded)".to_string(), |v| format!("{v:.4}"))
}

/// Run `daf evt`.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Params(Params::Gpd(a)) => gpd(a),
        Command::Params(Params::Gev(a)) => gev(a),
    }
}

fn gpd(a: GpdArgs) -> Result<()> {
    check(daf_evt::Param::Threshold, a.threshold, false)?;
    check(daf_evt::Param::Sigma, a.sigma, true)?;
    check(daf_evt::Param::Xi, a.xi, false)?;
    check(daf_evt::Param::Rate, a.rate, true)?;
    if a.rate > 1.0 {
        return Err(bad_input(format!(
            "--rate {}: a fraction of observations must be ≤ 1",
            a.rate
        )));
    }
    check_periods(&a.periods, a.per_period, a.rate).map_err(|e| bad_input(e.to_string()))?;
    let g = gev_from_gpd(a.threshold, a.sigma, a.xi, a.rate, a.per_period);
    let levels: Vec<GpdLevel> = a
        .periods
        .iter()
        .map(|&t| {
            let m = t * a.per_period;
            GpdLevel {
                period: t,
                m,
                expected_exceedances: m * a.rate,
                pot: pot_return_level(a.threshold, a.sigma, a.xi, m * a.rate),
                gev: gev_return_level(&g, t),
            }
        })
        .collect();
    let out = GpdOut {
        distribution: "gpd",
        threshold: a.threshold,
        sigma: a.sigma,
        xi: a.xi,
        rate: a.rate,
        per_period: a.per_period,
        return_levels: levels,
        gev: g,
        upper_bound: gpd_upper_bound(a.threshold, a.sigma, a.xi),
        gev_upper_bound: gev_upper_bound(&g),
        formulas: [POT_FORMULA, GEV_MAP_FORMULA],
    };
    if a.per_period == 1.0 {
        eprintln!(
            "note: M = 1 observation per period (the paper's convention); for a physical reading \
             set --per-period to the number of traffic events per period"
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "GPD above u = {}: σ = {}, ξ = {}, λ_u = {}, M = {}",
        a.threshold, a.sigma, a.xi, a.rate, a.per_period
    );
    let _ =
        writeln!(s, "{:>10}{:>12}{:>10}{:>14}{:>14}", "T", "m", "m·λ_u", "POT level", "GEV level");
    for r in &out.return_levels {
        let _ = writeln!(
            s,
            "{:>10}{:>12}{:>10.3}{:>14.4}{:>14.4}",
            r.period, r.m, r.expected_exceedances, r.pot, r.gev
        );
    }
    let _ = writeln!(s, "  {POT_FORMULA}\n  {GEV_MAP_FORMULA}");
    let _ = writeln!(
        s,
        "GEV map (M = {}): μ = {}, σ = {}, ξ = {}",
        a.per_period,
        sig(g.mu, 4),
        sig(g.sigma, 4),
        sig(g.xi, 4)
    );
    let _ = writeln!(s, "upper_bound: {}", opt(out.upper_bound));
    print!("{s}");
    Ok(())
}

fn gev(a: GevArgs) -> Result<()> {
    check(daf_evt::Param::Mu, a.mu, false)?;
    check(daf_evt::Param::Sigma, a.sigma, true)?;
    check(daf_evt::Param::Xi, a.xi, false)?;
    check_period_values(&a.periods).map_err(|e| bad_input(e.to_string()))?;
    let g = GevParams { mu: a.mu, sigma: a.sigma, xi: a.xi };
    let out = GevOut {
        distribution: "gev",
        mu: a.mu,
        sigma: a.sigma,
        xi: a.xi,
        return_levels: a
            .periods
            .iter()
            .map(|&t| GevLevelOut { period: t, gev: gev_return_level(&g, t) })
            .collect(),
        upper_bound: gev_upper_bound(&g),
        formula: GEV_FORMULA,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let mut s = String::new();
    let _ = writeln!(s, "GEV: μ = {}, σ = {}, ξ = {}", a.mu, a.sigma, a.xi);
    let _ = writeln!(s, "{:>10}{:>14}", "T", "GEV level");
    for r in &out.return_levels {
        let _ = writeln!(s, "{:>10}{:>14.4}", r.period, r.gev);
    }
    let _ = writeln!(s, "  {GEV_FORMULA}");
    let _ = writeln!(s, "upper_bound: {}", opt(out.upper_bound));
    print!("{s}");
    Ok(())
}
