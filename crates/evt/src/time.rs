//! Time-indexed series: parsing times (ISO 8601 dates and date-times, or numbers in a unit),
//! checking their order, the duration actually covered (gaps left out), and blocks by time.
//!
//! Times are held as seconds since 1970-01-01T00:00:00 UTC (ISO input) or as the number times
//! its unit (numeric input). A year is the Julian year, 365.25 days, for rates and durations;
//! `1y` blocks of ISO times are calendar years (UTC), and `Nd`/`Nh`/… blocks are aligned to
//! midnight UTC of 1970-01-01 (numeric times: to 0).
//!
//! A gap is a spacing of more than [`GAP_FACTOR`] = 5 times the median spacing. The covered duration is the
//! span plus one median step, less each gap's excess over the median step; rates per year use
//! it (in the pyextremes sense: return periods in years of record actually observed).

// `!(x > 0.0)` is meant where it appears: NaN must fail the test too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use serde::Serialize;

use crate::error::{EvtError, Param};

/// Seconds in a (Julian) year.
pub const YEAR_S: f64 = 365.25 * 86_400.0;
/// A spacing above this multiple of the median spacing is a gap (5: weekends and holidays of a
/// business-day series are not gaps, a missing week of a daily record is).
pub const GAP_FACTOR: f64 = 5.0;

/// A unit of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    Second,
    /// Minutes.
    Minute,
    /// Hours.
    Hour,
    /// Days.
    Day,
    /// Weeks.
    Week,
    /// Julian years (365.25 days); calendar years for blocks of ISO times.
    Year,
}

impl TimeUnit {
    /// Parse `s`, `min`, `h`, `d`, `w`, `y` (and the words `second(s)`, …, `year(s)`).
    pub fn parse(s: &str) -> Option<TimeUnit> {
        Some(match s.trim() {
            "s" | "sec" | "second" | "seconds" => TimeUnit::Second,
            "min" | "minute" | "minutes" => TimeUnit::Minute,
            "h" | "hour" | "hours" => TimeUnit::Hour,
            "d" | "day" | "days" => TimeUnit::Day,
            "w" | "week" | "weeks" => TimeUnit::Week,
            "y" | "yr" | "year" | "years" => TimeUnit::Year,
            _ => return None,
        })
    }

    /// Parse a `--time-unit` value; the error names the option and the accepted units.
    pub fn parse_option(s: &str) -> Result<TimeUnit, EvtError> {
        Self::parse(s).ok_or_else(|| {
            EvtError::invalid(
                Param::TimeUnit,
                format!("`{s}` is not a unit of time (s, min, h, d, w or y)"),
            )
        })
    }

    /// Its length in seconds.
    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::Second => 1.0,
            TimeUnit::Minute => 60.0,
            TimeUnit::Hour => 3600.0,
            TimeUnit::Day => 86_400.0,
            TimeUnit::Week => 7.0 * 86_400.0,
            TimeUnit::Year => YEAR_S,
        }
    }
}

/// A duration such as `1y`, `2d`, `6h`, `30min`, `1.5d`.
#[derive(Debug, Clone, PartialEq)]
pub struct Duration {
    /// The count of units.
    pub count: f64,
    /// The unit.
    pub unit: TimeUnit,
    /// As written.
    pub label: String,
}

impl Duration {
    /// Parse `<number><unit>`; the error names `option`.
    pub fn parse(s: &str, option: Param) -> Result<Duration, EvtError> {
        let t = s.trim();
        let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
        let (num, unit) = t.split_at(split);
        let bad = |why: String| EvtError::invalid(option, why);
        let unit = TimeUnit::parse(unit).ok_or_else(|| {
            bad(format!("`{s}`: not a duration such as 1y, 30d, 6h, 15min or 10s"))
        })?;
        let count: f64 = if num.trim().is_empty() {
            1.0
        } else {
            num.trim().parse().map_err(|_| bad(format!("`{s}`: `{num}` is not a number")))?
        };
        if !(count > 0.0 && count.is_finite() && count * unit.seconds() < 1e15 * YEAR_S) {
            return Err(bad(format!("`{s}`: the duration must be positive")));
        }
        Ok(Duration { count, unit, label: t.to_string() })
    }

    /// In seconds.
    pub fn seconds(&self) -> f64 {
        self.count * self.unit.seconds()
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date (the era arithmetic of the civil
/// calendar: 400-year cycles of 146 097 days, years starting in March so that the leap day is
/// last).
pub fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12; // March = 0
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The calendar date `(y, m, d)` of a day count since 1970-01-01 (inverse of
/// [`days_from_civil`]).
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    (y, m, d)
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        _ => 28,
    }
}

/// Parse an ISO 8601 date or date-time: `YYYY-MM-DD`, then optionally `T` or a space and
/// `HH:MM`, `:SS`, `.fraction`, and `Z` or an offset `±HH:MM`. Seconds since 1970 UTC.
pub fn parse_iso(s: &str) -> Option<f64> {
    let s = s.trim();
    let b = s.as_bytes();
    let num = |r: std::ops::Range<usize>| -> Option<i64> {
        let t = s.get(r)?;
        t.bytes().all(|c| c.is_ascii_digit()).then(|| t.parse().ok())?
    };
    if b.len() < 10 || b[4] != b'-' || b[7] != b'-' {
        return None;
    }
    let (y, m, d) = (num(0..4)?, num(5..7)? as u32, num(8..10)? as u32);
    if !(1..=12).contains(&m) || d == 0 || d > days_in_month(y, m) {
        return None;
    }
    let mut secs = days_from_civil(y, m, d) as f64 * 86_400.0;
    let mut rest = &s[10..];
    if rest.is_empty() {
        return Some(secs);
    }
    if !(rest.starts_with('T') || rest.starts_with(' ')) {
        return None;
    }
    rest = &rest[1..];
    let (clock, zone) = match rest.find(['Z', '+', '-']) {
        Some(i) => (&rest[..i], &rest[i..]),
        None => (rest, ""),
    };
    let mut parts = clock.split(':');
    let hh: u32 = parts.next()?.parse().ok()?;
    let mm: u32 = parts.next()?.parse().ok()?;
    let ss: f64 = match parts.next() {
        Some(v) if !v.is_empty() && v.bytes().all(|c| c.is_ascii_digit() || c == b'.') => {
            v.parse().ok()?
        }
        Some(_) => return None,
        None => 0.0,
    };
    if parts.next().is_some() || hh > 23 || mm > 59 || !(0.0..61.0).contains(&ss) {
        return None;
    }
    secs += hh as f64 * 3600.0 + mm as f64 * 60.0 + ss;
    match zone {
        "" | "Z" => {}
        z => {
            let sign = if z.starts_with('-') { -1.0 } else { 1.0 };
            let (zh, zm) = z[1..].split_once(':').unwrap_or((&z[1..], "0"));
            let (zh, zm): (u32, u32) = (zh.parse().ok()?, zm.parse().ok()?);
            if zh > 23 || zm > 59 {
                return None;
            }
            secs -= sign * (zh as f64 * 3600.0 + zm as f64 * 60.0);
        }
    }
    Some(secs)
}

/// How the times were given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeKind {
    /// ISO dates or date-times (seconds since 1970 UTC).
    Iso,
    /// Numbers times a unit.
    Numeric(TimeUnit),
}

/// Parse one time value: with `unit` a number in that unit, else an ISO date or date-time.
/// The error says what is wrong (the caller adds the line).
pub fn parse_time(s: &str, unit: Option<TimeUnit>) -> Result<f64, String> {
    match unit {
        Some(u) => {
            let v: f64 = s.trim().parse().map_err(|_| {
                format!("`{s}` is not a number (times in {:?}s from --time-unit)", u).to_lowercase()
            })?;
            if !v.is_finite() {
                return Err(format!("`{s}` is not a finite number"));
            }
            Ok(v * u.seconds())
        }
        None => parse_iso(s).ok_or_else(|| {
            format!(
                "`{s}` is not an ISO date or date-time (YYYY-MM-DD[THH:MM[:SS]]); give \
                 --time-unit for numeric times"
            )
        }),
    }
}

/// The first time that is not after the one before it: `(index, "duplicate" | "unsorted")`.
pub fn check_increasing(times: &[f64]) -> Option<(usize, &'static str)> {
    times.windows(2).position(|w| !(w[1] > w[0])).map(|i| {
        let what = if times[i + 1] == times[i] { "duplicate" } else { "unsorted" };
        (i + 1, what)
    })
}

/// A gap in the record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gap {
    /// Index of the last observation before the gap.
    pub after: usize,
    /// Its time (seconds).
    pub from: f64,
    /// The next observation's time.
    pub to: f64,
    /// `to − from` in years.
    pub years: f64,
}

/// The time coverage of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coverage {
    /// First time (seconds).
    pub start: f64,
    /// Last time.
    pub end: f64,
    /// Median spacing (seconds).
    pub median_step_s: f64,
    /// `end − start + median step`, in years.
    pub span_years: f64,
    /// The covered duration in years (gaps left out): what rates per year divide by.
    pub covered_years: f64,
    /// Number of gaps.
    pub n_gaps: usize,
    /// The gaps (the 20 longest, in time order).
    pub gaps: Vec<Gap>,
}

/// The coverage of increasing `times` (at least two).
pub fn coverage(times: &[f64]) -> Result<Coverage, EvtError> {
    if times.len() < 2 {
        return Err(EvtError::invalid(Param::TimeColumn, "fewer than two times"));
    }
    if let Some((i, what)) = check_increasing(times) {
        return Err(EvtError::invalid(Param::TimeColumn, format!("value {i} (from 0) is {what}")));
    }
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = steps.clone();
    sorted.sort_unstable_by(f64::total_cmp);
    let med = crate::threshold::quantile_sorted(&sorted, 0.5);
    let mut gaps = Vec::new();
    let mut excess = 0.0;
    for (i, &s) in steps.iter().enumerate() {
        if s > GAP_FACTOR * med {
            excess += s - med;
            gaps.push(Gap { after: i, from: times[i], to: times[i + 1], years: s / YEAR_S });
        }
    }
    let n_gaps = gaps.len();
    if gaps.len() > 20 {
        gaps.sort_by(|a, b| b.years.total_cmp(&a.years));
        gaps.truncate(20);
        gaps.sort_by_key(|g| g.after);
    }
    steps.clear();
    let span = times[times.len() - 1] - times[0] + med;
    Ok(Coverage {
        start: times[0],
        end: times[times.len() - 1],
        median_step_s: med,
        span_years: span / YEAR_S,
        covered_years: (span - excess) / YEAR_S,
        n_gaps,
        gaps,
    })
}

/// Format a time for a label: an ISO date (or date-time when not at midnight) for ISO times,
/// the number in its unit otherwise.
pub fn format_time(t: f64, kind: TimeKind) -> String {
    match kind {
        TimeKind::Numeric(u) => format!("{}", t / u.seconds()),
        TimeKind::Iso => {
            let days = (t / 86_400.0).floor();
            let (y, m, d) = civil_from_days(days as i64);
            let rem = t - days * 86_400.0;
            if rem == 0.0 {
                format!("{y:04}-{m:02}-{d:02}")
            } else {
                let (h, mi) = ((rem / 3600.0) as u32, ((rem % 3600.0) / 60.0) as u32);
                format!("{y:04}-{m:02}-{d:02}T{h:02}:{mi:02}")
            }
        }
    }
}

/// Blocks of a time-indexed series by `block` (see the module docs for their alignment).
/// Empty blocks (in gaps) are absent; a block holding less than half the median count is kept
/// and reported in `warnings`.
pub fn block_maxima_by_time(
    times: &[f64],
    data: &[f64],
    kind: TimeKind,
    block: &Duration,
    warnings: &mut Vec<String>,
) -> Result<crate::bm::Blocks, EvtError> {
    if times.len() != data.len() {
        return Err(EvtError::invalid(Param::TimeColumn, "not one time per value"));
    }
    if let Some((i, &v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(EvtError::InvalidData { index: i, value: v });
    }
    if let Some((i, what)) = check_increasing(times) {
        return Err(EvtError::invalid(Param::TimeColumn, format!("value {i} (from 0) is {what}")));
    }
    let cal_years = kind == TimeKind::Iso && block.unit == TimeUnit::Year;
    let len = block.seconds();
    if times.len() >= 2 && len > times[times.len() - 1] - times[0] + 1.0 && !cal_years {
        return Err(EvtError::invalid(
            Param::Block,
            format!("{} is longer than the record", block.label),
        ));
    }
    // The key of each observation's block, and the start of that block (for its label).
    let key = |t: f64| -> (i64, f64) {
        if cal_years {
            let (y, _, _) = civil_from_days((t / 86_400.0).floor() as i64);
            let k = (y as f64 / block.count).floor() as i64;
            let y0 = (k as f64 * block.count).ceil() as i64;
            (k, days_from_civil(y0, 1, 1) as f64 * 86_400.0)
        } else {
            let k = (t / len).floor() as i64;
            (k, k as f64 * len)
        }
    };
    let mut b = crate::bm::Blocks {
        rule: if cal_years {
            format!("{} (calendar years, UTC)", block.label)
        } else {
            format!("{} (aligned to time 0)", block.label)
        },
        maxima: vec![],
        index: vec![],
        counts: vec![],
        labels: vec![],
        dropped: 0,
        n: data.len(),
    };
    let mut current: Option<i64> = None;
    for (i, (&t, &x)) in times.iter().zip(data).enumerate() {
        let (k, start) = key(t);
        if current != Some(k) {
            current = Some(k);
            b.maxima.push(x);
            b.index.push(i);
            b.counts.push(1);
            b.labels.push(if cal_years && block.count == 1.0 {
                format_time(start, kind)[..4].to_string()
            } else {
                format_time(start, kind)
            });
        } else {
            let j = b.maxima.len() - 1;
            b.counts[j] += 1;
            if x > b.maxima[j] {
                b.maxima[j] = x;
                b.index[j] = i;
            }
        }
    }
    if b.maxima.len() == 1 {
        return Err(EvtError::invalid(
            Param::Block,
            format!("{} puts the whole record in one block", block.label),
        ));
    }
    let mut counts = b.counts.clone();
    counts.sort_unstable();
    let med = counts[counts.len() / 2];
    let short: Vec<&str> = b
        .counts
        .iter()
        .zip(&b.labels)
        .filter(|(c, _)| 2 * **c < med)
        .map(|(_, l)| l.as_str())
        .collect();
    if !short.is_empty() {
        warnings.push(format!(
            "{} of {} blocks hold less than half the median {med} observations ({}{}): their \
             maxima may be low",
            short.len(),
            b.maxima.len(),
            short.iter().take(5).cloned().collect::<Vec<_>>().join(", "),
            if short.len() > 5 { ", …" } else { "" }
        ));
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_calendar_round_trips_and_known_dates() {
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(days_from_civil(1923, 1, 1), -17_167);
        for z in (-800_000..800_000).step_by(997) {
            let (y, m, d) = civil_from_days(z);
            assert_eq!(days_from_civil(y, m, d), z);
        }
        assert_eq!(parse_iso("1995-09-11 02:00:00"), Some(9384.0 * 86_400.0 + 7200.0));
        assert_eq!(parse_iso("2000-02-29"), Some(11_016.0 * 86_400.0));
        assert_eq!(parse_iso("2000-02-29T01:00+01:00"), Some(11_016.0 * 86_400.0));
        assert_eq!(parse_iso("1999-02-29"), None);
        assert_eq!(parse_iso("2000-13-01"), None);
        assert_eq!(parse_iso("2000-01-01T25:00"), None);
        assert_eq!(parse_iso("1983"), None);
    }

    #[test]
    fn coverage_leaves_gaps_out() {
        // Daily record of 13 days with days 4–9 missing: median step 1 d, one gap of 7 d
        // (> 5 median steps), covered 13 − 6 = 7 days; a 3-day weekend step is not a gap.
        let t: Vec<f64> =
            [0, 1, 2, 3, 10, 11, 12, 13, 16].iter().map(|d| *d as f64 * 86_400.0).collect();
        let c = coverage(&t).unwrap();
        assert_eq!(c.n_gaps, 1);
        assert!((c.covered_years * 365.25 - 11.0).abs() < 1e-12, "{c:?}");
        assert!((c.span_years * 365.25 - 17.0).abs() < 1e-12);
        assert_eq!(check_increasing(&[1.0, 2.0, 2.0]), Some((2, "duplicate")));
        assert_eq!(check_increasing(&[1.0, 3.0, 2.0]), Some((2, "unsorted")));
    }

    #[test]
    fn durations_and_units_parse() {
        assert_eq!(Duration::parse("2d", Param::Block).unwrap().seconds(), 172_800.0);
        assert_eq!(Duration::parse("1y", Param::Block).unwrap().seconds(), YEAR_S);
        assert_eq!(Duration::parse("30min", Param::Block).unwrap().seconds(), 1800.0);
        assert!(Duration::parse("0d", Param::Block).is_err());
        assert!(Duration::parse("-1d", Param::Block).is_err());
        assert!(Duration::parse("3 fortnights", Param::Block).is_err());
        assert!(TimeUnit::parse_option("parsec").unwrap_err().param() == Some(Param::TimeUnit));
    }

    #[test]
    fn calendar_year_blocks() {
        // Two years of daily data: 1983 has 365 days, 1984 366.
        let t: Vec<f64> =
            (0..731).map(|i| (days_from_civil(1983, 1, 1) + i) as f64 * 86_400.0).collect();
        let x: Vec<f64> = (0..731).map(|i| ((i * 37) % 101) as f64).collect();
        let d = Duration::parse("1y", Param::Block).unwrap();
        let mut w = vec![];
        let b = block_maxima_by_time(&t, &x, TimeKind::Iso, &d, &mut w).unwrap();
        assert_eq!(b.labels, vec!["1983", "1984"]);
        assert_eq!(b.counts, vec![365, 366]);
        assert_eq!(b.maxima[0], x[..365].iter().cloned().fold(0.0, f64::max));
        assert!(w.is_empty());
    }
}
