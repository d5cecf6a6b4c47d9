//! `daf run` of a screened study (`study.method = "screened"`): the days of the shard in
//! chunks (screened and their events re-run in parallel), `daily_maxima.csv` and `events.csv`
//! streamed as the chunks finish, then the fits, the ratios and the report.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use daf_study::manifest::{Manifest, ScreeningCounts, Timings, sha256_hex};
use daf_study::physics::StudyContext;
use daf_study::screen::{DayResult, ScreenSetup, run_days, targets};
use daf_study::screen_fits::{DailySeries, ScreenedFits, fit_screened, fits_json};
use daf_study::screen_merge::SHARD_FILES;
use daf_study::shard::Shard;

use crate::output::{AtomicFile, write_atomic};
use crate::progress::Progress;

/// Run the screened study `ctx` (its shard) into `out`; the manifest last.
pub fn run_screened(
    ctx: &StudyContext,
    shard: Shard,
    pool: &rayon::ThreadPool,
    out: &Path,
    build: String,
    total: Instant,
) -> Result<()> {
    let progress = Progress::new();
    let sc = &ctx.scenario;
    let setup = ScreenSetup::new(ctx)?;
    let days = shard.indices(sc.screening.days);
    let label = if shard.is_whole() { "days".to_string() } else { format!("days (shard {shard})") };
    let counter = progress.counter(&label, days.len());
    let t0 = Instant::now();
    let mut daily = csv::Writer::from_writer(AtomicFile::create(&out.join("daily_maxima.csv"))?);
    let mut events = csv::Writer::from_writer(AtomicFile::create(&out.join("events.csv"))?);
    let mut series = DailySeries::new(setup.outputs().len(), &sc.study.classes);
    let (mut crossings, mut n_events, mut reruns) = (0u64, 0u64, 0usize);
    // Chunks of a few days per thread: memory stays that of one chunk however many days run.
    let chunk = 8 * pool.current_num_threads().max(1);
    for block in days.chunks(chunk) {
        let results: Vec<DayResult> =
            pool.install(|| run_days(ctx, &setup, block, &|| counter.inc()))?;
        for d in &results {
            for r in &d.statics {
                daily.serialize(r).context("cannot write daily_maxima.csv")?;
            }
            for r in &d.rows {
                events.serialize(r).context("cannot write events.csv")?;
            }
            crossings += d.crossings;
            n_events += d.events;
            reruns += d.reruns;
            series.push(d);
        }
    }
    counter.finish();
    let finish = |w: csv::Writer<AtomicFile>, name: &str| -> Result<()> {
        w.into_inner().map_err(|e| anyhow::anyhow!("cannot write {name}: {e}"))?.finish()
    };
    finish(daily, "daily_maxima.csv")?;
    finish(events, "events.csv")?;
    let wall = t0.elapsed().as_secs_f64();
    progress.stage(&format!(
        "{} day(s): {crossings} vehicles on the deck, {n_events} events, {reruns} re-run on {} \
         class(es) in {wall:.1} s",
        days.len(),
        sc.study.classes.len()
    ));
    let mut manifest = Manifest::new(
        sc,
        build,
        shard,
        days.clone(),
        pool.current_num_threads(),
        Timings::default(),
    );
    manifest.timings.samples.wall_s = wall;
    manifest.timings.samples.samples = days.len();
    let counts = ScreeningCounts { crossings, events: n_events, reruns };
    manifest.screening = Some(counts);
    for name in SHARD_FILES {
        let path = out.join(name);
        let text =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        manifest.files_sha256.insert(name.to_string(), sha256_hex(&text));
    }
    if shard.is_whole() {
        fit_and_report(ctx, &series, counts, out, pool, &progress, &mut manifest)?;
    } else {
        progress.stage(&format!("shard {shard} done; fits and report come from `daf merge`"));
    }
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    write_atomic(&out.join("manifest.json"), manifest.to_json().as_bytes())?;
    progress.stage(&format!("wrote {}", out.display()));
    Ok(())
}

/// The fits of the daily series, `fits.json` and the report into `out` (a whole run or a
/// merge), their timings and `fitted` in `manifest`.
pub fn fit_and_report(
    ctx: &StudyContext,
    series: &DailySeries,
    counts: ScreeningCounts,
    out: &Path,
    pool: &rayon::ThreadPool,
    progress: &Progress,
    manifest: &mut Manifest,
) -> Result<()> {
    let sc = &ctx.scenario;
    progress.stage("fits");
    let t = Instant::now();
    let girders = ctx.bridge.girders().len();
    let fits: ScreenedFits = pool.install(|| fit_screened(sc, &targets(ctx), girders, series))?;
    manifest.timings.statistics_s = t.elapsed().as_secs_f64();
    write_atomic(&out.join("fits.json"), fits_json(&fits).as_bytes())?;
    progress.stage("report");
    let t = Instant::now();
    let report = daf_report::screened::render(&daf_report::screened::ScreenedInput {
        scenario: sc,
        fits: &fits,
        events_csv: &std::fs::read_to_string(out.join("events.csv"))
            .context("cannot read events.csv")?,
        crossings: counts.crossings,
        events: counts.events,
        reruns: counts.reruns,
    });
    let figures = out.join(crate::cmd_run::FIGURE_DIR);
    std::fs::create_dir_all(&figures)
        .with_context(|| format!("cannot create {}", figures.display()))?;
    for f in &report.figures {
        write_atomic(&figures.join(&f.name), f.csv.as_bytes())?;
    }
    write_atomic(&out.join("report.html"), report.html.as_bytes())?;
    write_atomic(&out.join("report.md"), report.markdown.as_bytes())?;
    manifest.timings.report_s = t.elapsed().as_secs_f64();
    manifest.fitted = true;
    Ok(())
}

/// Write the merged days' `daily_maxima.csv` and `events.csv` into `out`, as an unsharded run
/// writes them (rows in day order), and their checksums into `manifest`.
pub fn write_merged(days: &[DayResult], out: &Path, manifest: &mut Manifest) -> Result<()> {
    let mut daily = csv::Writer::from_writer(Vec::new());
    let mut events = csv::Writer::from_writer(Vec::new());
    for d in days {
        for r in &d.statics {
            daily.serialize(r).context("cannot write daily_maxima.csv")?;
        }
        for r in &d.rows {
            events.serialize(r).context("cannot write events.csv")?;
        }
    }
    for (name, w) in SHARD_FILES.iter().zip([daily, events]) {
        let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("cannot write {name}: {e}"))?;
        write_atomic(&out.join(name), &bytes)?;
        manifest.files_sha256.insert(name.to_string(), sha256_hex(&bytes));
    }
    Ok(())
}
