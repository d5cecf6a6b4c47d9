//! Shards of a screened study (`daf run --shard K/N` with `study.method = "screened"`) joined
//! into the files and the daily series an unsharded run has: each shard holds every N-th day,
//! its `daily_maxima.csv` and `events.csv` are read back (the numbers round-trip exactly), and
//! the rows are put in day order. The fits of the merged series are those of the unsharded run.

use std::collections::{BTreeMap, BTreeSet};

use serde::Deserialize;

use crate::StudyError;
use crate::manifest::{Manifest, sha256_hex};
use crate::merge::check_shard_set;
use crate::samples::girder_text;
use crate::screen::{DailyRow, DayResult, EventRow};
use crate::screen_fits::DailySeries;

/// The files of a screened shard the merge reads, by name.
pub const SHARD_FILES: [&str; 2] = ["daily_maxima.csv", "events.csv"];

/// A shard folder's screened outputs as read.
pub struct ScreenShard {
    /// The folder, for messages.
    pub name: String,
    /// Its manifest.
    pub manifest: Manifest,
    /// Text of its `daily_maxima.csv`.
    pub daily_csv: String,
    /// Text of its `events.csv`.
    pub events_csv: String,
}

/// What a merge gives: the day-ordered rows and the daily series to fit.
pub struct MergedScreen {
    /// The days' results, in day order (counts from the shards' manifests are not per day: 0).
    pub days: Vec<DayResult>,
    /// The series for the fits.
    pub series: DailySeries,
}

/// Join `shards` of one screened study of `days` days whose outputs are `outputs` (fraction,
/// girder or section) and classes `classes`. Checks: one scenario, one build, every shard once,
/// each shard's files the ones its manifest's checksums name, each row at a day of its shard and
/// an output of the study.
pub fn merge_screened(
    shards: &[ScreenShard],
    outputs: &[(f64, Option<usize>)],
    classes: &[String],
    days: usize,
) -> Result<MergedScreen, StudyError> {
    let named: Vec<(&str, &Manifest)> =
        shards.iter().map(|s| (s.name.as_str(), &s.manifest)).collect();
    check_shard_set(&named)?;
    let mut by_day: BTreeMap<usize, DayResult> = BTreeMap::new();
    for s in shards {
        let m = &s.manifest;
        let bad = |what: String| {
            StudyError::Merge(format!("{}: {what} (shard {}); rerun this shard", s.name, m.shard))
        };
        if m.sample_indices != m.shard.indices(days) {
            return Err(bad(format!(
                "manifest.json lists days that are not shard {}'s share of {days} days",
                m.shard
            )));
        }
        for (file, text) in [(SHARD_FILES[0], &s.daily_csv), (SHARD_FILES[1], &s.events_csv)] {
            let want = m.files_sha256.get(file).map(String::as_str).unwrap_or("");
            let got = sha256_hex(text.as_bytes());
            if want != got {
                return Err(bad(format!(
                    "{file}: SHA-256 {} is not the manifest's {} (the file was changed or cut \
                     after the run)",
                    &got[..12],
                    if want.is_empty() { "(none)" } else { &want[..want.len().min(12)] }
                )));
            }
        }
        for &d in &m.sample_indices {
            by_day.insert(d, empty_day(d));
        }
        let output_of = |fraction: f64, girder: &str, line: usize, file: &str| {
            outputs.iter().position(|&(f, g)| f == fraction && girder_text(g) == girder).ok_or_else(
                || {
                    bad(format!(
                        "{file} line {line}: fraction {fraction}, girder {girder} is not an output \
                         of the study"
                    ))
                },
            )
        };
        for (line, mut r) in rows::<DailyRow>(&s.daily_csv, &s.name, SHARD_FILES[0])? {
            r.output = output_of(r.fraction, &r.girder, line, SHARD_FILES[0])?;
            let day = by_day.get_mut(&r.day).ok_or_else(|| {
                bad(format!(
                    "{} line {line}: day {} is not one of the shard's",
                    SHARD_FILES[0], r.day
                ))
            })?;
            if day.statics.iter().any(|x| x.output == r.output) {
                return Err(bad(format!(
                    "{} line {line}: day {} at fraction {}, girder {} is there twice",
                    SHARD_FILES[0], r.day, r.fraction, r.girder
                )));
            }
            day.statics.push(r);
        }
        for (line, mut r) in rows::<EventRow>(&s.events_csv, &s.name, SHARD_FILES[1])? {
            r.output = output_of(r.fraction, &r.girder, line, SHARD_FILES[1])?;
            if !classes.contains(&r.class) {
                return Err(bad(format!(
                    "{} line {line}: class `{}` is not one of the study's",
                    SHARD_FILES[1], r.class
                )));
            }
            let day = by_day.get_mut(&r.day).ok_or_else(|| {
                bad(format!(
                    "{} line {line}: day {} is not one of the shard's",
                    SHARD_FILES[1], r.day
                ))
            })?;
            day.rows.push(r);
        }
    }
    let expected: BTreeSet<usize> = (0..days).collect();
    let have: BTreeSet<usize> = by_day.keys().copied().collect();
    if expected != have {
        return Err(StudyError::Merge(format!(
            "the shards hold {} of the study's {days} days",
            have.intersection(&expected).count()
        )));
    }
    let mut series = DailySeries::new(outputs.len(), classes);
    let days: Vec<DayResult> = by_day.into_values().collect();
    for d in &days {
        series.push(d);
    }
    Ok(MergedScreen { days, series })
}

fn empty_day(day: usize) -> DayResult {
    DayResult {
        day,
        crossings: 0,
        events: 0,
        reruns: 0,
        statics: Vec::new(),
        rows: Vec::new(),
        occupied: 0,
        evaluated: 0,
    }
}

/// The records of a CSV text with a header, with their 1-based line numbers.
fn rows<T: for<'de> Deserialize<'de>>(
    text: &str,
    shard: &str,
    file: &str,
) -> Result<Vec<(usize, T)>, StudyError> {
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let mut out = Vec::new();
    for rec in rdr.deserialize::<T>() {
        let rec = rec.map_err(|e| StudyError::Data {
            origin: format!("{shard}/{file}"),
            line: e.position().map_or(0, |p| p.line() as usize),
            reason: e.to_string(),
        })?;
        out.push((out.len() + 2, rec));
    }
    Ok(out)
}
