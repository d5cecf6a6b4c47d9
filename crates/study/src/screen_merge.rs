//! Shards of a screened study (`daf run --shard K/N` with `study.method = "screened"`) joined
//! into the files and the daily series an unsharded run has. Shard `K` holds the days `d` with
//! `d mod N = K − 1`, each of its files in day order, so the merge reads all shards at once, a
//! day at a time, in turn: memory stays that of one day, however many days the study has. The
//! numbers round-trip exactly through the files, so the fits of the merged series are those of
//! the unsharded run.

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::PathBuf;

use serde::de::DeserializeOwned;
use sha2::{Digest, Sha256};

use crate::StudyError;
use crate::manifest::Manifest;
use crate::merge::check_shard_set;
use crate::samples::girder_text;
use crate::screen::{DailyRow, DayResult, EventRow};
use crate::screen_fits::DailySeries;

/// The files of a screened shard the merge reads, by name.
pub const SHARD_FILES: [&str; 2] = ["daily_maxima.csv", "events.csv"];

/// A shard folder of a screened study.
pub struct ScreenShard {
    /// The folder, for messages.
    pub name: String,
    /// Its manifest.
    pub manifest: Manifest,
    /// The folder.
    pub dir: PathBuf,
}

/// Join `shards` of one screened study of `days` days whose outputs are `outputs` (fraction,
/// girder or section) and classes `classes`, calling `on_day` with each day's rows in day order
/// (to write the merged files), and return the daily series to fit. Checks: one scenario, one
/// build, every shard once; each row at a day of its shard, in order, at an output and a class
/// of the study; each file the one its manifest's checksum names (known once the file is read
/// to its end: the caller writes to temporary files and keeps them only on success).
pub fn merge_screened(
    shards: &[ScreenShard],
    outputs: &[(f64, Option<usize>)],
    classes: &[String],
    days: usize,
    on_day: &mut dyn FnMut(&DayResult) -> Result<(), StudyError>,
) -> Result<DailySeries, StudyError> {
    let named: Vec<(&str, &Manifest)> =
        shards.iter().map(|s| (s.name.as_str(), &s.manifest)).collect();
    check_shard_set(&named)?;
    let mut order: Vec<&ScreenShard> = shards.iter().collect();
    order.sort_by_key(|s| s.manifest.shard.k);
    let n = order.len();
    let mut readers = Vec::with_capacity(n);
    for s in &order {
        let m = &s.manifest;
        if m.sample_indices != m.shard.indices(days) {
            return Err(shard_error(
                s,
                format!(
                    "manifest.json lists days that are not shard {}'s share of {days} days",
                    m.shard
                ),
            ));
        }
        readers.push((
            Rows::<DailyRow>::open(s, SHARD_FILES[0])?,
            Rows::<EventRow>::open(s, SHARD_FILES[1])?,
        ));
    }
    let mut series = DailySeries::new(outputs.len(), classes);
    for d in 0..days {
        let s = order[d % n];
        let (daily, events) = &mut readers[d % n];
        let mut day = DayResult {
            day: d,
            crossings: 0,
            events: 0,
            reruns: 0,
            statics: Vec::new(),
            rows: Vec::new(),
            occupied: 0,
            evaluated: 0,
        };
        while let Some((line, mut r)) = daily.next_of_day(d)? {
            r.output = output_of(s, outputs, r.fraction, &r.girder, SHARD_FILES[0], line)?;
            if day.statics.iter().any(|x| x.output == r.output) {
                return Err(shard_error(
                    s,
                    format!(
                        "{} line {line}: day {d} at fraction {}, girder {} is there twice",
                        SHARD_FILES[0], r.fraction, r.girder
                    ),
                ));
            }
            day.statics.push(r);
        }
        while let Some((line, mut r)) = events.next_of_day(d)? {
            r.output = output_of(s, outputs, r.fraction, &r.girder, SHARD_FILES[1], line)?;
            if !classes.contains(&r.class) {
                return Err(shard_error(
                    s,
                    format!(
                        "{} line {line}: class `{}` is not one of the study's",
                        SHARD_FILES[1], r.class
                    ),
                ));
            }
            day.rows.push(r);
        }
        series.push(&day);
        on_day(&day)?;
    }
    for (s, (daily, events)) in order.iter().zip(readers) {
        daily.finish(s)?;
        events.finish(s)?;
    }
    Ok(series)
}

fn shard_error(s: &ScreenShard, what: String) -> StudyError {
    StudyError::Merge(format!("{}: {what} (shard {}); rerun this shard", s.name, s.manifest.shard))
}

fn output_of(
    s: &ScreenShard,
    outputs: &[(f64, Option<usize>)],
    fraction: f64,
    girder: &str,
    file: &str,
    line: usize,
) -> Result<usize, StudyError> {
    outputs.iter().position(|&(f, g)| f == fraction && girder_text(g) == girder).ok_or_else(|| {
        shard_error(
            s,
            format!("{file} line {line}: fraction {fraction}, girder {girder} is not an output"),
        )
    })
}

/// A row that knows its day.
trait DayRow {
    fn day(&self) -> usize;
}

impl DayRow for DailyRow {
    fn day(&self) -> usize {
        self.day
    }
}

impl DayRow for EventRow {
    fn day(&self) -> usize {
        self.day
    }
}

/// A reader that hashes what it reads.
struct Hashing<R> {
    inner: R,
    hash: Sha256,
}

impl<R: Read> Read for Hashing<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.inner.read(buf)?;
        self.hash.update(&buf[..k]);
        Ok(k)
    }
}

type Records<T> = csv::DeserializeRecordsIntoIter<Hashing<BufReader<File>>, T>;

/// The rows of one file of a shard, read in order, with their line numbers.
struct Rows<T> {
    file: &'static str,
    path: PathBuf,
    want: String,
    rows: Records<T>,
    /// The next record, read ahead.
    peeked: Option<csv::Result<T>>,
    line: usize,
    last_day: Option<usize>,
}

impl<T: DeserializeOwned + DayRow> Rows<T> {
    fn open(s: &ScreenShard, file: &'static str) -> Result<Self, StudyError> {
        let path = s.dir.join(file);
        let f = File::open(&path)
            .map_err(|e| StudyError::Merge(format!("{}: cannot read {file}: {e}", s.name)))?;
        let want = s.manifest.files_sha256.get(file).cloned().unwrap_or_default();
        let reader = Hashing { inner: BufReader::new(f), hash: Sha256::new() };
        let mut rows = csv::Reader::from_reader(reader).into_deserialize::<T>();
        let peeked = rows.next();
        Ok(Rows { file, path, want, rows, peeked, line: 1, last_day: None })
    }

    /// The next row if it is of day `d` (rows of earlier days, or days not of this shard, are
    /// errors found when they come up).
    fn next_of_day(&mut self, d: usize) -> Result<Option<(usize, T)>, StudyError> {
        match &self.peeked {
            None => return Ok(None),
            Some(Ok(r)) if r.day() != d => {
                if r.day() < d || self.last_day.is_some_and(|l| r.day() < l) {
                    return Err(self.bad(format!(
                        "line {}: day {} is out of order or not one of the shard's",
                        self.line + 1,
                        r.day()
                    )));
                }
                return Ok(None);
            }
            _ => {}
        }
        self.line += 1;
        let next = std::mem::replace(&mut self.peeked, self.rows.next());
        match next.expect("a record is there") {
            Ok(r) => {
                self.last_day = Some(r.day());
                Ok(Some((self.line, r)))
            }
            Err(e) => Err(self.bad(format!("line {}: {e}", self.line))),
        }
    }

    fn bad(&self, what: String) -> StudyError {
        StudyError::Merge(format!(
            "{}: {}: {what}; rerun this shard",
            self.path.display(),
            self.file
        ))
    }

    /// The whole file must have been used, and be the one the manifest's checksum names.
    fn finish(mut self, s: &ScreenShard) -> Result<(), StudyError> {
        if let Some(r) = self.peeked.take() {
            let what = match r {
                Ok(r) => format!("day {} is not one of the shard's", r.day()),
                Err(e) => e.to_string(),
            };
            return Err(self.bad(format!("line {}: {what}", self.line + 1)));
        }
        // The records are exhausted, so the reader has seen every byte (read the rest anyway).
        let mut inner = self.rows.into_reader().into_inner();
        let mut rest = Vec::new();
        let _ = inner.read_to_end(&mut rest);
        let got: String = inner.hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
        if got != self.want {
            return Err(shard_error(
                s,
                format!(
                    "{}: SHA-256 {} is not the manifest's {} (the file was changed or cut after \
                     the run)",
                    self.file,
                    &got[..12],
                    if self.want.is_empty() {
                        "(none)"
                    } else {
                        &self.want[..self.want.len().min(12)]
                    }
                ),
            ));
        }
        Ok(())
    }
}
