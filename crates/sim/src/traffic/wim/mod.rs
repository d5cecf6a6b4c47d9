//! Weigh-in-motion (WIM) records as a traffic source: each passing vehicle's time, lane,
//! speed, axle loads and spacings, read from a file's bytes and turned into rigid-body
//! vehicles that cross the bridge as recorded.
//!
//! - [`castor`]: the fixed-width CASTOR format that BTLS reads;
//! - [`csv_form`]: a CSV form with a header;
//! - [`vehicles`]: the rule that turns a record into [`crate::vehicle::RigidBodyParams`] from the
//!   fleet library, and the records it cannot represent;
//! - [`windows`]: the record as the study's traffic: windows with a vehicle on the deck;
//! - [`days`]: the record's calendar days as the screened study's days;
//! - [`summary`]: counts per lane and axle count, GVW histogram, hourly flows.
//!
//! No I/O here: the caller reads the file and hands over its bytes and its name (for the
//! messages). `docs/traffic.md` documents both formats field by field.

pub mod calendar;
pub mod castor;
pub mod csv_form;
pub mod days;
pub mod summary;
pub mod vehicles;
pub mod windows;

use serde::{Deserialize, Serialize};

use crate::SimError;

pub use days::RecordDay;
pub use summary::{WimSummary, summarise};
pub use vehicles::{GROUP_SPACING_M, Unrepresentable, axle_groups, record_params};
pub use windows::{WimSource, WimSourceOptions, WimWindow, WimWindowVehicle, WindowChoice};

/// Seconds in a day: a record's days are `floor(time_s / DAY_S)`.
pub const DAY_S: f64 = 86_400.0;

/// Most axles a line may list (CASTOR holds 9; the CSV form is bounded so that a malformed list
/// cannot ask for unbounded memory).
pub const MAX_RECORD_AXLES: usize = 20;

/// The file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WimFormat {
    /// The CASTOR fixed-width format ([`castor`]).
    Castor,
    /// The CSV form ([`csv_form`]).
    Csv,
}

impl WimFormat {
    /// The name as written in a scenario or on the command line.
    pub fn name(self) -> &'static str {
        match self {
            WimFormat::Castor => "castor",
            WimFormat::Csv => "csv",
        }
    }
}

/// One recorded vehicle, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct WimRecord {
    /// 1-based line of the file it was read from.
    pub line: usize,
    /// When the front axle passed the sensor, s: from 1970-01-01 00:00 of the record's own
    /// clock for dated records (CASTOR, CSV `datetime`), as given for the CSV `time_s`.
    pub time_s: f64,
    /// Direction of travel, 1 or 2.
    pub direction: u8,
    /// Lane within the direction, 0-based (the record's lane 1 is 0, the slow lane).
    pub lane: usize,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Axle loads, N, front first.
    pub axle_loads_n: Vec<f64>,
    /// Spacing from each axle to the next, m (one fewer than the axles).
    pub axle_spacings_m: Vec<f64>,
    /// Gross weight, N: as recorded (CASTOR's GVW field) or the sum of the axle loads.
    pub gvw_n: f64,
    /// Bumper-to-bumper length, m, when the record gives one.
    pub length_m: Option<f64>,
    /// Transverse position across the lane, m, when the record gives one (the record's own
    /// datum; see [`WimSourceOptions::centre_transverse_m`]).
    pub transverse_m: Option<f64>,
}

impl WimRecord {
    /// Number of axles.
    pub fn axles(&self) -> usize {
        self.axle_loads_n.len()
    }

    /// Front to last axle, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.axle_spacings_m.iter().sum()
    }

    /// The record's day, `floor(time_s / DAY_S)`.
    pub fn day(&self) -> i64 {
        (self.time_s / DAY_S).floor() as i64
    }

    /// Sum of the axle loads, N.
    pub fn axle_sum_n(&self) -> f64 {
        self.axle_loads_n.iter().sum()
    }
}

/// A line that was skipped (`skip_bad`), and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rejected {
    /// 1-based line.
    pub line: usize,
    /// The field that is wrong.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

/// A bad field of a line, before it is placed in its file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FieldError {
    pub field: String,
    pub reason: String,
}

impl FieldError {
    pub(crate) fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { field: field.into(), reason: reason.into() }
    }
}

/// How to read a record.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Name of the file, for the messages.
    pub origin: String,
    /// Most malformed lines skipped (and reported in [`WimSet::rejected`]); one more is an
    /// error. 0: the first malformed line is the error.
    pub skip_bad: usize,
}

/// A whole record: its vehicles sorted by time (ties keep the file's order) and the lines
/// skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct WimSet {
    /// Name of the file.
    pub origin: String,
    /// The format it was read in.
    pub format: WimFormat,
    /// The vehicles, by increasing `time_s`.
    pub records: Vec<WimRecord>,
    /// Malformed lines skipped, in file order.
    pub rejected: Vec<Rejected>,
}

impl WimSet {
    /// The record's days in order, each with its vehicles (a day with no vehicle is absent):
    /// what a study over the whole record iterates.
    pub fn days(&self) -> impl Iterator<Item = (i64, &[WimRecord])> + '_ {
        let mut rest: &[WimRecord] = &self.records;
        std::iter::from_fn(move || {
            let first = rest.first()?;
            let day = first.day();
            let n = rest.iter().take_while(|r| r.day() == day).count();
            let (head, tail) = rest.split_at(n);
            rest = tail;
            Some((day, head))
        })
    }
}

/// Collects the lines of one file: good records, skipped lines, and the error once more than
/// `skip_bad` lines are bad.
pub(crate) struct Collector<'a> {
    opts: &'a ReadOptions,
    records: Vec<WimRecord>,
    rejected: Vec<Rejected>,
}

impl<'a> Collector<'a> {
    pub(crate) fn new(opts: &'a ReadOptions, capacity: usize) -> Self {
        Self { opts, records: Vec::with_capacity(capacity), rejected: Vec::new() }
    }

    /// Take the outcome of line `line`.
    pub(crate) fn push(
        &mut self,
        line: usize,
        r: Result<WimRecord, FieldError>,
    ) -> Result<(), SimError> {
        match r {
            Ok(mut rec) => {
                rec.line = line;
                self.records.push(rec);
            }
            Err(e) => {
                if self.rejected.len() >= self.opts.skip_bad {
                    let reason = if self.opts.skip_bad > 0 {
                        format!(
                            "{} (bad line {}, more than the {} that may be skipped)",
                            e.reason,
                            self.rejected.len() + 1,
                            self.opts.skip_bad
                        )
                    } else {
                        e.reason
                    };
                    return Err(SimError::BadRecord {
                        origin: self.opts.origin.clone(),
                        line,
                        field: e.field,
                        reason,
                    });
                }
                self.rejected.push(Rejected { line, field: e.field, reason: e.reason });
            }
        }
        Ok(())
    }

    pub(crate) fn finish(self, format: WimFormat) -> Result<WimSet, SimError> {
        let Collector { opts, mut records, rejected } = self;
        if records.is_empty() {
            return Err(SimError::BadRecord {
                origin: opts.origin.clone(),
                line: 0,
                field: "-".into(),
                reason: "the record holds no vehicle".into(),
            });
        }
        // Stable: vehicles recorded at the same instant keep the file's order.
        if !records.is_sorted_by(|a, b| a.time_s <= b.time_s) {
            records.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        }
        Ok(WimSet { origin: opts.origin.clone(), format, records, rejected })
    }
}

/// Read a whole record from the bytes of its file.
pub fn parse(bytes: &[u8], format: WimFormat, opts: &ReadOptions) -> Result<WimSet, SimError> {
    match format {
        WimFormat::Castor => castor::parse(bytes, opts),
        WimFormat::Csv => csv_form::parse(bytes, opts),
    }
}
