//! `daf merge DIR… --out DIR`: shards of one study → the same outputs as an unsharded run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use daf_study::Scenario;
use daf_study::StudyError;
use daf_study::manifest::{Manifest, ScreeningCounts, Timings};
use daf_study::merge::{ShardInput, merge_shards};
use daf_study::physics::StudyContext;
use daf_study::samples::{from_csv, to_csv};
use daf_study::scenario::StudyMethod;
use daf_study::screen::ScreenSetup;
use daf_study::screen_merge::{ScreenShard, merge_screened};
use daf_study::shard::Shard;

use crate::cmd_run::{build_id, clear_outputs, fit_and_report, thread_pool};
use crate::cmd_screen::{EventPairs, Gathered, MergedFiles};
use crate::exit::bad_input;
use crate::lock::lock_dir;
use crate::output::{prepare_out_dir, write_atomic};
use crate::progress::Progress;

/// Options of `daf merge`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shard folders written by `daf run --shard K/N` (all N of them, once each).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Worker threads for the fits (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    force: bool,
    /// Print the merged folder's manifest (JSON) on stdout when done.
    #[arg(long)]
    json: bool,
}

/// Run `daf merge`.
pub fn run(a: Args) -> Result<()> {
    let total = Instant::now();
    let progress = Progress::new();
    refuse_out_among_inputs(&a.out, &a.dirs)?;
    let mut shards = Vec::new();
    let mut scenario: Option<(Scenario, String)> = None;
    let mut incomplete = Vec::new();
    let mut screened = Vec::new();
    for dir in &a.dirs {
        let name = dir.display().to_string();
        // A typo is not a shard that died: only an existing folder can be an incomplete shard.
        if !dir.is_dir() {
            return Err(bad_input(format!(
                "{name}: {}",
                if dir.exists() { "not a directory" } else { "no such shard folder" }
            )));
        }
        let mpath = dir.join("manifest.json");
        if !mpath.is_file() {
            // A task that died leaves no manifest: count it as missing, named below.
            incomplete.push(name);
            continue;
        }
        let manifest = Manifest::from_json(&read(&mpath)?, &mpath.display().to_string())?;
        let spath = dir.join("scenario.toml");
        let sc = Scenario::from_toml_str(&read(&spath)?)
            .map_err(|e| anyhow::Error::new(e).context(spath.display().to_string()))?;
        if sc.hash() != manifest.scenario_hash {
            return Err(bad_input(format!(
                "{}: scenario.toml does not match the manifest's scenario hash {}",
                name, manifest.scenario_hash
            )));
        }
        if sc.study.method == StudyMethod::Screened {
            screened.push(ScreenShard { name: name.clone(), manifest, dir: dir.clone() });
            if scenario.is_none() {
                scenario = Some((sc, name.clone()));
            }
            continue;
        }
        let cpath = dir.join("samples.csv");
        let text = read(&cpath)?;
        check_samples_checksum(&name, &manifest, &text)?;
        let rows = from_csv(&text, &cpath.display().to_string())?;
        if scenario.is_none() {
            scenario = Some((sc, name.clone()));
        }
        shards.push(ShardInput { name, manifest, rows });
    }
    if !incomplete.is_empty() {
        progress.stage(&format!(
            "incomplete (no manifest.json), counted as missing: {}",
            incomplete.join(", ")
        ));
    }
    let Some((sc, _)) = scenario else {
        return Err(bad_input(format!(
            "no finished shard among {} (none has a manifest.json)",
            a.dirs.len()
        )));
    };
    let ctx = StudyContext::new(sc)?;
    if ctx.scenario.study.method == StudyMethod::Screened {
        if !shards.is_empty() {
            return Err(bad_input(format!(
                "{}: a study of windows among the shards of a screened study",
                shards[0].name
            )));
        }
        return merge_screened_dirs(&ctx, &screened, &a, &progress, total);
    }
    if let Some(s) = screened.first() {
        return Err(bad_input(format!(
            "{}: a screened study among the shards of a study of windows",
            s.name
        )));
    }
    let rows = merge_shards(&shards, &ctx.scenario.output.locations, ctx.outputs_per_location())?;
    if shards[0].manifest.build != build_id() {
        progress.stage(
            "note: the shards were written by another build of daf than this one; the fits and \
             the report's example histories are made by this build",
        );
    }
    let pool = thread_pool(a.jobs)?;
    let _lock = lock_dir(&a.out, "--out")?;
    prepare_out_dir(&a.out, a.force)?;
    clear_outputs(&a.out)?;
    write_atomic(&a.out.join("scenario.toml"), ctx.scenario.to_toml().as_bytes())?;
    let csv = to_csv(&rows);
    write_atomic(&a.out.join("samples.csv"), csv.as_bytes())?;
    progress.stage(&format!("merged {} shards, {} rows", shards.len(), rows.len()));
    let mut timings = Timings::default();
    for s in &shards {
        let t = &s.manifest.timings.samples;
        timings.samples.wall_s = timings.samples.wall_s.max(t.wall_s);
        timings.samples.traffic_cpu_s += t.traffic_cpu_s;
        timings.samples.dynamics_cpu_s += t.dynamics_cpu_s;
        timings.samples.samples += t.samples;
        timings.samples.steps += t.steps;
    }
    let mut manifest = Manifest::new(
        &ctx.scenario,
        build_id(),
        Shard::WHOLE,
        Shard::WHOLE.indices(ctx.scenario.study.samples),
        pool.current_num_threads(),
        timings,
    );
    manifest.samples_sha256 = daf_study::manifest::sha256_hex(csv.as_bytes());
    manifest.merged_from =
        shards.iter().map(|s| format!("{} ({})", s.name, s.manifest.shard)).collect();
    fit_and_report(&ctx, rows, Vec::new(), &a.out, &pool, &progress, &mut manifest)?;
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    write_atomic(&a.out.join("manifest.json"), manifest.to_json().as_bytes())?;
    progress.stage(&format!("wrote {}", a.out.display()));
    crate::cmd_run::print_json(a.json, &a.out)
}

/// `daf merge` of the shards of a screened study: the days joined in order, then the fits and
/// the report of the whole study.
fn merge_screened_dirs(
    ctx: &StudyContext,
    shards: &[ScreenShard],
    a: &Args,
    progress: &Progress,
    total: Instant,
) -> Result<()> {
    let sc = &ctx.scenario;
    let setup = ScreenSetup::new(ctx)?;
    let pool = thread_pool(a.jobs)?;
    let _lock = lock_dir(&a.out, "--out")?;
    prepare_out_dir(&a.out, a.force)?;
    clear_outputs(&a.out)?;
    write_atomic(&a.out.join("scenario.toml"), sc.to_toml().as_bytes())?;
    let mut timings = Timings::default();
    let mut counts = ScreeningCounts::default();
    for s in shards {
        let t = &s.manifest.timings.samples;
        timings.samples.wall_s = timings.samples.wall_s.max(t.wall_s);
        timings.samples.samples += t.samples;
        let c = s.manifest.screening.unwrap_or_default();
        counts.crossings += c.crossings;
        counts.events += c.events;
        counts.reruns += c.reruns;
    }
    let mut manifest = Manifest::new(
        sc,
        build_id(),
        Shard::WHOLE,
        Shard::WHOLE.indices(sc.screening.days),
        pool.current_num_threads(),
        timings,
    );
    manifest.screening = Some(counts);
    manifest.merged_from =
        shards.iter().map(|s| format!("{} ({})", s.name, s.manifest.shard)).collect();
    let mut files = MergedFiles::create(&a.out)?;
    let mut pairs = EventPairs::new(sc);
    let series =
        merge_screened(shards, setup.outputs(), &sc.study.classes, sc.screening.days, &mut |d| {
            pairs.add(d);
            files.add(d).map_err(|e| StudyError::Io(format!("cannot write the merged files: {e}")))
        })?;
    files.finish(&a.out, &mut manifest)?;
    progress.stage(&format!("merged {} shards, {} days", shards.len(), sc.screening.days));
    let days = Gathered { series: &series, events: &pairs.0, counts };
    crate::cmd_screen::fit_and_report(ctx, days, &a.out, &pool, progress, &mut manifest)?;
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    write_atomic(&a.out.join("manifest.json"), manifest.to_json().as_bytes())?;
    progress.stage(&format!("wrote {}", a.out.display()));
    crate::cmd_run::print_json(a.json, &a.out)
}

fn read(p: &Path) -> Result<String> {
    std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
}

/// `--out` must not be one of the shard folders: clearing it would destroy an input.
fn refuse_out_among_inputs(out: &Path, dirs: &[PathBuf]) -> Result<()> {
    let Ok(o) = out.canonicalize() else { return Ok(()) };
    for d in dirs {
        if d.canonicalize().is_ok_and(|d| d == o) {
            return Err(bad_input(format!(
                "--out {}: is one of the shard folders being merged; choose another folder",
                out.display()
            )));
        }
    }
    Ok(())
}

/// A shard's `samples.csv` must be the file its run wrote: the manifest's checksum of it.
fn check_samples_checksum(name: &str, m: &Manifest, text: &str) -> Result<()> {
    if m.samples_sha256.is_empty() {
        return Err(bad_input(format!(
            "{name}: manifest.json: samples_sha256: missing (written by an older daf); rerun this \
             shard"
        )));
    }
    let got = daf_study::manifest::sha256_hex(text.as_bytes());
    if got != m.samples_sha256 {
        return Err(bad_input(format!(
            "{name}: samples.csv: checksum: SHA-256 {} is not the manifest's {} (the file was \
             changed or cut after the run); rerun this shard",
            &got[..12],
            &m.samples_sha256[..m.samples_sha256.len().min(12)]
        )));
    }
    Ok(())
}
