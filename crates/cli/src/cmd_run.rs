//! `daf run`: the whole study, or one shard of it (`--shard K/N`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use daf_study::Scenario;
use daf_study::analysis::analyse_with;
use daf_study::checkpoint;
use daf_study::manifest::{Manifest, Timings, sha256_hex};
use daf_study::physics::StudyContext;
use daf_study::resumable::{done_count, header, run_samples_journaled};
use daf_study::samples::{SampleRow, to_csv};
use daf_study::shard::Shard;

use crate::cmd_config::load_scenario;
use crate::exit::bad_input;
use crate::interrupt;
use crate::lock::lock_dir;
use crate::output::{prepare_out_dir, write_atomic};
use crate::progress::Progress;

/// Options of `daf run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML); default: the built-in paper case (`daf config default`).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output folder (created if missing; refused when non-empty unless --force).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Samples per roughness class (overrides `study.samples`).
    #[arg(long)]
    samples: Option<usize>,
    /// Master seed (overrides `study.seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only shard K of N: the samples with index % N == K − 1 of every class; no fits.
    #[arg(long)]
    shard: Option<String>,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    force: bool,
    /// Continue the killed or interrupted run in DIR from its checkpoint (its scenario, seed and
    /// shard; --config, --samples, --seed and --shard, if given, must be the same).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "force"])]
    resume: Option<PathBuf>,
    /// Print the folder's manifest (JSON) on stdout when done.
    #[arg(long)]
    json: bool,
}

/// Every file a run writes; `manifest.json` last, so its presence marks a finished run.
pub const OUTPUTS: [&str; 8] = [
    "manifest.json",
    "samples.csv",
    "fits.json",
    "report.html",
    "report.md",
    "scenario.toml",
    "daily_maxima.csv",
    "events.csv",
];

/// The folder of the report's figure data (one CSV per figure), beside the report.
pub const FIGURE_DIR: &str = daf_report::study::FIGURE_DIR;

/// Run `daf run`.
pub fn run(a: Args) -> Result<()> {
    let total = Instant::now();
    if let Some(dir) = a.resume.clone() {
        return resume(a, &dir, total);
    }
    let (ctx, shard) = study_of(&a, None)?;
    let pool = thread_pool(a.jobs)?;
    let _lock = lock_dir(&a.out, "--out")?;
    prepare_out_dir(&a.out, a.force)?;
    clear_outputs(&a.out)?;
    let build = build_id();
    if ctx.scenario.study.method == daf_study::scenario::StudyMethod::Screened {
        write_atomic(&a.out.join("scenario.toml"), ctx.scenario.to_toml().as_bytes())?;
        crate::cmd_screen::run_screened(&ctx, shard, &pool, &a.out, build, total)?;
        return print_json(a.json, &a.out);
    }
    // The journal first: from here on a kill leaves a folder that `--resume` can continue.
    let journal =
        checkpoint::Writer::create(&a.out.join(checkpoint::FILE), &header(&ctx, shard, &build))?;
    interrupt::resumable_on_sigint(&a.out);
    write_atomic(&a.out.join("scenario.toml"), ctx.scenario.to_toml().as_bytes())?;
    let done = BTreeMap::new();
    finish(&ctx, shard, &pool, &a.out, &journal, &done, build, total)?;
    print_json(a.json, &a.out)
}

/// With `--json`, the manifest just written, on stdout.
pub fn print_json(json: bool, out: &Path) -> Result<()> {
    if json {
        let m = std::fs::read_to_string(out.join("manifest.json"))
            .with_context(|| format!("cannot read {}", out.join("manifest.json").display()))?;
        print!("{m}");
    }
    Ok(())
}

/// The scenario of `a` (its file or the default, with the overrides) and its shard; `resumed`
/// supplies the folder's own scenario text and shard when --config and --shard are absent.
fn study_of(a: &Args, resumed: Option<&checkpoint::Header>) -> Result<(StudyContext, Shard)> {
    let mut sc = match (resumed, &a.config) {
        (Some(h), None) => Scenario::from_toml_str(&h.scenario).map_err(|e| {
            anyhow::Error::new(e).context(format!("--resume: {}: scenario", checkpoint::FILE))
        })?,
        _ => load_scenario(a.config.as_ref())?,
    };
    if let Some(n) = a.samples {
        sc.study.samples = n;
    }
    if let Some(s) = a.seed {
        sc.study.seed = s;
    }
    let shard = match (&a.shard, resumed) {
        (Some(s), _) => s.parse::<Shard>().map_err(bad_input)?,
        (None, Some(h)) => h.shard.parse::<Shard>().map_err(bad_input)?,
        (None, None) => Shard::WHOLE,
    };
    let ctx = StudyContext::new(sc).map_err(|e| {
        // Name where the bad value came from: the flag that overrode the key, else the file.
        let origin = match &e {
            daf_study::StudyError::Scenario { key, .. } if key == "study.samples" => {
                a.samples.map(|n| format!("--samples {n}"))
            }
            _ => None,
        };
        let origin = origin.or_else(|| a.config.as_ref().map(|f| f.display().to_string()));
        match origin {
            Some(o) => anyhow::Error::new(e).context(o),
            None => anyhow::Error::new(e),
        }
    })?;
    let screened = ctx.scenario.study.method == daf_study::scenario::StudyMethod::Screened;
    if screened && shard.n > ctx.scenario.screening.days {
        return Err(bad_input(format!(
            "--shard {shard}: more shards than days (screening.days = {})",
            ctx.scenario.screening.days
        )));
    }
    if !screened && shard.n > ctx.scenario.study.samples {
        return Err(bad_input(format!(
            "--shard {shard}: more shards than samples per class ({})",
            ctx.scenario.study.samples
        )));
    }
    for w in &ctx.warnings {
        eprintln!("daf run: warning: {w}");
    }
    Ok((ctx, shard))
}

/// `daf run --resume DIR`: check that DIR holds an unfinished run of this build, then run the
/// samples its journal lacks and everything after them.
fn resume(a: Args, dir: &Path, total: Instant) -> Result<()> {
    let flag = format!("--resume {}", dir.display());
    if !dir.is_dir() {
        return Err(bad_input(format!("{flag}: not a directory")));
    }
    let _lock = lock_dir(dir, "--resume")?;
    if dir.join("manifest.json").exists() {
        return Err(bad_input(format!(
            "{flag}: manifest.json: the run is finished; there is nothing to resume"
        )));
    }
    let path = dir.join(checkpoint::FILE);
    if !path.is_file() {
        return Err(bad_input(format!(
            "{flag}: {}: no checkpoint, so not resumable (a folder of `daf merge` or of another              command, or a run stopped before it started); rerun with `daf run --out {} --force`",
            checkpoint::FILE,
            dir.display()
        )));
    }
    let journal = checkpoint::read(&path).map_err(|e| {
        anyhow::Error::new(e).context(format!("{flag}: not resumable (rerun with --force)"))
    })?;
    let (ctx, shard) = study_of(&a, Some(&journal.header))?;
    let build = build_id();
    if let Some(why) = journal.header.mismatch(&header(&ctx, shard, &build)) {
        return Err(bad_input(format!("{flag}: {}: not resumable: {why}", checkpoint::FILE)));
    }
    let pool = thread_pool(a.jobs)?;
    // Whatever a killed run may have left besides its journal is made again.
    clear_outputs(dir)?;
    let writer = checkpoint::Writer::append_to(&path, Some(journal.valid_len))?;
    interrupt::resumable_on_sigint(dir);
    write_atomic(&dir.join("scenario.toml"), ctx.scenario.to_toml().as_bytes())?;
    let n_done = done_count(&ctx, shard, &journal.units);
    Progress::new()
        .stage(&format!("resuming {}: {n_done} sample(s) done in the checkpoint", dir.display()));
    finish(&ctx, shard, &pool, dir, &writer, &journal.units, build, total)?;
    print_json(a.json, dir)
}

/// From the journal on: the samples not in `done`, `samples.csv`, the fits and report (whole
/// runs), the manifest, and last the journal's removal.
#[allow(clippy::too_many_arguments)]
fn finish(
    ctx: &StudyContext,
    shard: Shard,
    pool: &rayon::ThreadPool,
    out: &Path,
    journal: &checkpoint::Writer,
    done: &BTreeMap<String, checkpoint::Unit>,
    build: String,
    total: Instant,
) -> Result<()> {
    let progress = Progress::new();
    let st = &ctx.scenario.study;
    let n_jobs = st.classes.len() * shard.indices(st.samples).len();
    let n_left = n_jobs - done_count(ctx, shard, done);
    let label =
        if shard.is_whole() { "samples".to_string() } else { format!("samples (shard {shard})") };
    let counter = progress.counter(&label, n_left);
    let set =
        pool.install(|| run_samples_journaled(ctx, shard, journal, done, &|| counter.inc()))?;
    counter.finish();
    let csv = to_csv(&set.rows);
    write_atomic(&out.join("samples.csv"), csv.as_bytes())?;

    let mut manifest = Manifest::new(
        &ctx.scenario,
        build,
        shard,
        set.indices.clone(),
        pool.current_num_threads(),
        Timings { samples: set.timings.clone(), ..Default::default() },
    );
    manifest.samples_sha256 = sha256_hex(csv.as_bytes());
    if shard.is_whole() {
        fit_and_report(ctx, set.rows, set.examples, out, pool, &progress, &mut manifest)?;
    } else {
        progress.stage(&format!("shard {shard} done; fits and report come from `daf merge`"));
    }
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    write_atomic(&out.join("manifest.json"), manifest.to_json().as_bytes())?;
    // The manifest now marks the run finished; the journal only repeats samples.csv.
    let _ = std::fs::remove_file(journal.path());
    progress.stage(&format!("wrote {}", out.display()));
    Ok(())
}

/// A rendered report into `out`: the figures' data CSVs under [`FIGURE_DIR`], `report.html`
/// and `report.md` (the windows and the screened study alike).
pub fn write_report(out: &Path, report: &daf_report::Rendered) -> Result<()> {
    let figures = out.join(FIGURE_DIR);
    std::fs::create_dir_all(&figures)
        .with_context(|| format!("cannot create {}", figures.display()))?;
    for f in &report.figures {
        write_atomic(&figures.join(&f.name), f.csv.as_bytes())?;
    }
    write_atomic(&out.join("report.html"), report.html.as_bytes())?;
    write_atomic(&out.join("report.md"), report.markdown.as_bytes())?;
    Ok(())
}

/// SHA-256 (hex) of this executable: the build identity recorded in a manifest, so that
/// `daf merge` can refuse shards written by different builds of one version. Empty when the
/// executable cannot be read.
pub fn build_id() -> String {
    let Ok(bytes) = std::env::current_exe().and_then(std::fs::read) else { return String::new() };
    daf_study::manifest::sha256_hex(&bytes)
}

/// Most worker threads `--jobs` may ask for: more than any machine's cores only costs memory
/// and start-up time.
pub const MAX_JOBS: usize = 1024;

/// A rayon pool of `jobs` threads (default: all cores).
pub fn thread_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        if j == 0 {
            return Err(bad_input("--jobs 0: needs at least one thread"));
        }
        if j > MAX_JOBS {
            return Err(bad_input(format!(
                "--jobs {j}: at most {MAX_JOBS} threads (one per core is the fastest)"
            )));
        }
        b = b.num_threads(j);
    }
    b.build().context("cannot start worker threads")
}

/// Remove the result files of an earlier run in `dir` (manifest first), so a failing rerun
/// cannot leave an old manifest that makes the folder look finished; also its figure data and
/// the temporary files a killed writer may have left (`.NAME.tmp-PID`). The journal is left:
/// a new run replaces it, a resume reads it.
pub fn clear_outputs(dir: &Path) -> Result<()> {
    for name in OUTPUTS {
        let p = dir.join(name);
        if p.exists() {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove {}", p.display()))?;
        }
    }
    let figures = dir.join(FIGURE_DIR);
    if figures.is_dir() {
        std::fs::remove_dir_all(&figures)
            .with_context(|| format!("cannot remove {}", figures.display()))?;
    }
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let ours = OUTPUTS.iter().any(|o| name.starts_with(&format!(".{o}.tmp-")))
            || name.starts_with(&format!("{}.tmp-", checkpoint::FILE));
        if ours {
            let _ = std::fs::remove_file(e.path());
        }
    }
    Ok(())
}

/// "Fit and report from samples" — shared by `daf run` and `daf merge`: fits, `fits.json`,
/// `report.html`, `report.md`, and the statistics and report timings in `manifest`. The
/// report's example samples come from `examples` where they are there (kept by the sample
/// stage), else they are re-simulated.
#[allow(clippy::too_many_arguments)]
pub fn fit_and_report(
    ctx: &StudyContext,
    rows: Vec<SampleRow>,
    examples: Vec<daf_study::physics::SampleHistory>,
    out: &Path,
    pool: &rayon::ThreadPool,
    progress: &Progress,
    manifest: &mut Manifest,
) -> Result<()> {
    progress.stage("fits");
    let analysis = pool.install(|| analyse_with(ctx, rows, examples))?;
    manifest.timings.statistics_s = analysis.statistics_s;
    write_atomic(&out.join("fits.json"), daf_study::fits::fits_json(&analysis.fits).as_bytes())?;
    let skipped = analysis.fits.iter().filter(|f| f.fitted().is_none()).count();
    if skipped > 0 {
        progress.stage(&format!(
            "{skipped} of {} fits skipped (reasons in fits.json)",
            analysis.fits.len()
        ));
    }
    let warned = analysis
        .fits
        .iter()
        .filter(|f| f.summary().is_some_and(|s| !s.warnings.is_empty()))
        .count();
    if warned > 0 {
        progress.stage(&format!(
            "warning: {warned} fit(s) carry warnings (R̂, ESS, irregular MLE): see the report's diagnostics"
        ));
    }
    progress.stage(&format!(
        "note: a return period counts fit.per_period = {} sample(s); a physical reading needs the \
         number of traffic events per year",
        ctx.scenario.fit.per_period
    ));
    progress.stage("report");
    let t = Instant::now();
    let report = daf_report::study::render(&daf_report::study::ReportInput {
        scenario: &ctx.scenario,
        analysis: &analysis,
        frequencies_hz: &ctx.frequencies(),
        paper_case: ctx.scenario.is_paper_case(),
    });
    write_report(out, &report)?;
    manifest.timings.report_s = analysis.examples_s + t.elapsed().as_secs_f64();
    manifest.fitted = true;
    Ok(())
}
