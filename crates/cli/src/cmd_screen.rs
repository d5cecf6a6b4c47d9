//! `daf run` of a screened study (`study.method = "screened"`): the days of the shard in
//! chunks (screened and their events re-run in parallel), `daily_maxima.csv` and `events.csv`
//! streamed as the chunks finish, then the fits, the ratios and the report.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use daf_study::Scenario;
use daf_study::manifest::{Manifest, ScreeningCounts, Timings, sha256_hex};
use daf_study::physics::StudyContext;
use daf_study::screen::{DayResult, EventRow, ScreenSetup, run_days, targets};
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
    let mut pairs = EventPairs::new(sc);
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
            pairs.add(d);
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
        let days = Gathered { series: &series, events: &pairs.0, counts };
        fit_and_report(ctx, days, out, pool, &progress, &mut manifest)?;
    } else {
        progress.stage(&format!("shard {shard} done; fits and report come from `daf merge`"));
    }
    manifest.timings.total_s = total.elapsed().as_secs_f64();
    write_atomic(&out.join("manifest.json"), manifest.to_json().as_bytes())?;
    progress.stage(&format!("wrote {}", out.display()));
    Ok(())
}

/// What the days of a screened study gave the fits and the report.
pub struct Gathered<'a> {
    /// The daily maxima.
    pub series: &'a DailySeries,
    /// The events' (static, DAF) pairs (Fig. S1).
    pub events: &'a BTreeMap<String, Vec<(f64, f64)>>,
    /// The traffic counts.
    pub counts: ScreeningCounts,
}

/// The fits of the daily series, `fits.json` and the report into `out` (a whole run or a
/// merge), their timings and `fitted` in `manifest`.
pub fn fit_and_report(
    ctx: &StudyContext,
    days: Gathered<'_>,
    out: &Path,
    pool: &rayon::ThreadPool,
    progress: &Progress,
    manifest: &mut Manifest,
) -> Result<()> {
    let sc = &ctx.scenario;
    progress.stage("fits");
    let t = Instant::now();
    let girders = ctx.bridge.girders().len();
    let fits: ScreenedFits =
        pool.install(|| fit_screened(sc, &targets(ctx), girders, days.series))?;
    manifest.timings.statistics_s = t.elapsed().as_secs_f64();
    write_atomic(&out.join("fits.json"), fits_json(&fits).as_bytes())?;
    progress.stage("report");
    let t = Instant::now();
    let report = daf_report::screened::render(&daf_report::screened::ScreenedInput {
        scenario: sc,
        fits: &fits,
        event_pairs: days.events,
        crossings: days.counts.crossings,
        events: days.counts.events,
        reruns: days.counts.reruns,
    });
    crate::cmd_run::write_report(out, &report)?;
    manifest.timings.report_s = t.elapsed().as_secs_f64();
    manifest.fitted = true;
    Ok(())
}

/// The re-run events' (static effect, DAF) at the report's location, per class, gathered a
/// day at a time (docs/screening.md: the report's Fig. S1).
pub struct EventPairs(pub BTreeMap<String, Vec<(f64, f64)>>, f64);

impl EventPairs {
    /// None yet, for the report location of `sc`.
    pub fn new(sc: &Scenario) -> Self {
        EventPairs(BTreeMap::new(), daf_report::screened::report_location(sc))
    }

    /// Add a day's events.
    pub fn add(&mut self, d: &DayResult) {
        let day: Vec<EventRow> = d.rows.iter().filter(|r| r.fraction == self.1).cloned().collect();
        for (c, p) in daf_report::screened::governing_events(&day, self.1) {
            self.0.entry(c).or_default().extend(p);
        }
    }
}

/// `daily_maxima.csv` and `events.csv` of a merge, written a day at a time.
pub struct MergedFiles {
    daily: csv::Writer<AtomicFile>,
    events: csv::Writer<AtomicFile>,
}

impl MergedFiles {
    /// Start both files in `out` (under temporary names until [`MergedFiles::finish`]).
    pub fn create(out: &Path) -> Result<Self> {
        Ok(MergedFiles {
            daily: csv::Writer::from_writer(AtomicFile::create(&out.join(SHARD_FILES[0]))?),
            events: csv::Writer::from_writer(AtomicFile::create(&out.join(SHARD_FILES[1]))?),
        })
    }

    /// Write a day's rows.
    pub fn add(&mut self, d: &DayResult) -> std::result::Result<(), csv::Error> {
        for r in &d.statics {
            self.daily.serialize(r)?;
        }
        for r in &d.rows {
            self.events.serialize(r)?;
        }
        Ok(())
    }

    /// Rename both files into place and record their checksums in `manifest`.
    pub fn finish(self, out: &Path, manifest: &mut Manifest) -> Result<()> {
        for (name, w) in SHARD_FILES.iter().zip([self.daily, self.events]) {
            w.into_inner().map_err(|e| anyhow::anyhow!("cannot write {name}: {e}"))?.finish()?;
            let path = out.join(name);
            let bytes =
                std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
            manifest.files_sha256.insert(name.to_string(), sha256_hex(&bytes));
        }
        Ok(())
    }
}
