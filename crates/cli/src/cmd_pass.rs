//! `daf pass`: one deterministic crossing (docs/bridge.md). Reads the scenario, runs it, writes
//! `history.csv` and `summary.json` into `--out`.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use daf_study::csv_io::{Num, csv_writer};
use daf_study::pass::{PassResult, PassScenario, run_pass};

use crate::exit::bad_input;
use crate::output::{AtomicFile, prepare_out_dir, write_atomic};

/// Options of `daf pass`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML: `[bridge]`, `[[vehicle]]`, `[simulation]`, `[output]`, `[roughness]`;
    /// every key in docs/bridge.md).
    #[arg(long, value_name = "FILE")]
    pub config: PathBuf,
    /// Output directory for `history.csv` and `summary.json`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// Also print the summary as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `daf pass`.
pub fn run(args: Args) -> Result<()> {
    let text = std::fs::read_to_string(&args.config)
        .map_err(|e| bad_input(format!("--config {}: cannot read: {e}", args.config.display())))?;
    let scenario = PassScenario::from_toml(&text)
        .with_context(|| format!("--config {}", args.config.display()))?;
    let base = args.config.parent().unwrap_or(Path::new("."));
    // Validation and the run come first: nothing is written when either fails.
    let result =
        run_pass(&scenario, base).with_context(|| format!("--config {}", args.config.display()))?;
    prepare_out_dir(&args.out, args.force)?;
    write_history(&args.out.join("history.csv"), &result, scenario.output.girders.as_deref())?;
    let summary = serde_json::to_string_pretty(&result.summary()).context("summary to JSON")?;
    write_atomic(&args.out.join("summary.json"), format!("{summary}\n").as_bytes())?;
    if args.json {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{summary}").context("cannot write to stdout")?;
    }
    for w in &result.warnings {
        eprintln!("daf pass: warning: {w}");
    }
    let s = result.response.stats;
    eprintln!(
        "daf pass: {} steps, {} coupling passes (at most {} per step), {} contact losses; wrote {}",
        s.steps,
        s.iterations_total,
        s.iterations_max,
        s.contact_losses,
        args.out.display()
    );
    Ok(())
}

/// `history.csv`: `t_s`, then per location (fraction, 3 decimals) `dyn_m_g<j>_<f>`,
/// `sta_m_g<j>_<f>` for each girder written (`output.girders`, default all) and `dyn_m_<f>`,
/// `sta_m_<f>` for the section (a line beam's deflection; a grillage's mean over its girders).
fn write_history(path: &Path, result: &PassResult, girders: Option<&[usize]>) -> Result<()> {
    let r = &result.response;
    let mut f = AtomicFile::create(path)?;
    let err = || format!("cannot write {}", path.display());
    let mut header = vec!["t_s".to_string()];
    let cols: Vec<usize> = (0..r.fractions.len())
        .filter(|&k| match (r.girder.get(k).copied().flatten(), girders) {
            (None, _) | (Some(_), None) => true,
            (Some(j), Some(g)) => g.contains(&j),
        })
        .collect();
    for &k in &cols {
        let fr = r.fractions[k];
        match r.girder.get(k).copied().flatten() {
            Some(j) => {
                header.extend([format!("dyn_m_g{j}_{fr:.3}"), format!("sta_m_g{j}_{fr:.3}")])
            }
            None => header.extend([format!("dyn_m_{fr:.3}"), format!("sta_m_{fr:.3}")]),
        }
    }
    let names: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut w = csv_writer(&mut f, &names).with_context(err)?;
    let mut row = Vec::with_capacity(1 + 2 * cols.len());
    for (i, &t) in r.t_s.iter().enumerate() {
        row.clear();
        row.push(Num(t));
        for &k in &cols {
            row.extend([Num(r.dynamic_m[k][i]), Num(r.static_m[k][i])]);
        }
        w.serialize(&row).with_context(err)?;
    }
    w.flush().with_context(err)?;
    drop(w);
    f.finish()
}
