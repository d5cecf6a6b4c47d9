//! Reading a column of numbers: a named column of a CSV file with a header row, or a file with
//! one value per line (an optional non-numeric first line is taken as a header). Every bad value
//! is reported with its file, line and column.

use std::path::Path;

use anyhow::Result;

use crate::exit::bad_input;

/// Read `column` of the CSV file `path` (or, with `column = None`, its only column).
pub fn read_column(path: &Path, column: Option<&str>) -> Result<Vec<f64>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        // A missing, unreadable or non-UTF-8 file is the user's input (exit 2), named.
        Err(e) => return Err(bad_input(format!("--input {}: cannot read: {e}", path.display()))),
    };
    parse_column(&text, column)
        .map_err(|msg| bad_input(format!("--input {}: {msg}", path.display())))
}

/// The records of a CSV text with their 1-based line numbers, fields trimmed and unquoted by
/// the `csv` crate (so a quoted field may hold a comma); whitespace-only records at the end are
/// dropped. A blank line before the end, which the `csv` crate skips, is kept as an empty
/// record, so that it is reported (a lost value must not pass silently). A UTF-8 byte-order
/// mark (spreadsheet exports) is not part of the first field.
fn records(text: &str) -> std::result::Result<Vec<(usize, Vec<String>)>, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out: Vec<(usize, Vec<String>)> = daf_study::csv_io::csv_records(text)
        .map_err(|(line, e)| format!("line {line}: {e}"))?
        .into_iter()
        .map(|(line, rec)| (line, rec.iter().map(str::to_string).collect()))
        .collect();
    // Blank lines outside quotes (an even number of quotes before them).
    let mut quotes = 0usize;
    for (i, l) in text.lines().enumerate() {
        if quotes % 2 == 0 && l.trim().is_empty() {
            out.push((i + 1, vec![String::new()]));
        }
        quotes += l.matches('"').count();
    }
    out.sort_by_key(|(line, _)| *line);
    while out.last().is_some_and(|(_, f)| f.iter().all(|v| v.is_empty())) {
        out.pop();
    }
    Ok(out)
}

/// Parse `text` (see [`read_column`]); the error is a message naming line and column.
pub fn parse_column(text: &str, column: Option<&str>) -> std::result::Result<Vec<f64>, String> {
    let lines = records(text)?;
    if lines.is_empty() {
        return Err("the file is empty".into());
    }
    let (index, name, body) = match column {
        Some(col) => {
            let header = &lines[0].1;
            let Some(i) = header.iter().position(|h| *h == col) else {
                return Err(format!(
                    "--column {col}: no such column in the header (columns: {})",
                    header.join(", ")
                ));
            };
            (i, col.to_string(), &lines[1..])
        }
        None => {
            let first = &lines[0].1;
            if first.len() > 1 {
                return Err(format!(
                    "line {}: {} columns; name one with --column (columns: {})",
                    lines[0].0,
                    first.len(),
                    first.join(", ")
                ));
            }
            let is_header = first[0].parse::<f64>().is_err() && !first[0].is_empty();
            let name = if is_header { first[0].to_string() } else { "1".to_string() };
            (0, name, if is_header { &lines[1..] } else { &lines[..] })
        }
    };
    let mut out = Vec::with_capacity(body.len());
    for (lineno, f) in body {
        let lineno = *lineno;
        if column.is_none() && f.len() != 1 {
            return Err(format!(
                "line {lineno}: {} fields in a one-column file; name a column with --column \
                 (and give the file a header row)",
                f.len()
            ));
        }
        let Some(raw) = f.get(index) else {
            return Err(format!("line {lineno}: no value in column {name} ({} fields)", f.len()));
        };
        if raw.is_empty() {
            return Err(format!("line {lineno}, column {name}: empty value"));
        }
        let v: f64 = raw
            .parse()
            .map_err(|_| format!("line {lineno}, column {name}: `{raw}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("line {lineno}, column {name}: `{raw}` is not a finite number"));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err(format!("column {name} has no values"));
    }
    Ok(out)
}

/// A value column with its time column, both from one CSV file with a header row.
pub struct TimedColumn {
    /// The values.
    pub values: Vec<f64>,
    /// The times as written.
    pub times: Vec<String>,
    /// The 1-based line of each row (for messages).
    pub lines: Vec<usize>,
    /// The value column's name.
    pub name: String,
}

/// Read `column` (or, when the file has two columns, the one that is not `time`) and the time
/// column `time` of the CSV file `path`.
pub fn read_timed(path: &Path, column: Option<&str>, time: &str) -> Result<TimedColumn> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => return Err(bad_input(format!("--input {}: cannot read: {e}", path.display()))),
    };
    parse_timed(&text, column, time)
        .map_err(|msg| bad_input(format!("--input {}: {msg}", path.display())))
}

/// Parse `text` (see [`read_timed`]); the error names the line and column.
pub fn parse_timed(
    text: &str,
    column: Option<&str>,
    time: &str,
) -> std::result::Result<TimedColumn, String> {
    let lines = records(text)?;
    if lines.is_empty() {
        return Err("the file is empty".into());
    }
    let header = &lines[0].1;
    let Some(ti) = header.iter().position(|h| *h == time) else {
        return Err(format!(
            "--time-column {time}: no such column in the header (columns: {})",
            header.join(", ")
        ));
    };
    let vi = match column {
        Some(col) => header.iter().position(|h| *h == col).ok_or_else(|| {
            format!("--column {col}: no such column in the header (columns: {})", header.join(", "))
        })?,
        None if header.len() == 2 => 1 - ti,
        None => {
            return Err(format!(
                "{} columns; name the data column with --column (columns: {})",
                header.len(),
                header.join(", ")
            ));
        }
    };
    let name = header[vi].to_string();
    let mut out = TimedColumn { values: vec![], times: vec![], lines: vec![], name: name.clone() };
    for (lineno, f) in &lines[1..] {
        let lineno = *lineno;
        let (Some(raw), Some(t)) = (f.get(vi), f.get(ti)) else {
            return Err(format!("line {lineno}: {} fields, fewer than the header's", f.len()));
        };
        if raw.is_empty() {
            return Err(format!("line {lineno}, column {name}: empty value"));
        }
        let v: f64 = raw
            .parse()
            .map_err(|_| format!("line {lineno}, column {name}: `{raw}` is not a number"))?;
        if !v.is_finite() {
            return Err(format!("line {lineno}, column {name}: `{raw}` is not a finite number"));
        }
        out.values.push(v);
        out.times.push(t.to_string());
        out.lines.push(lineno);
    }
    if out.values.is_empty() {
        return Err(format!("column {name} has no values"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_named_and_single_columns() {
        assert_eq!(parse_column("a,b\n1,2\n3,4.5\n", Some("b")).unwrap(), vec![2.0, 4.5]);
        assert_eq!(parse_column("daf\n1.2\n1.3\n\n", None).unwrap(), vec![1.2, 1.3]);
        assert_eq!(parse_column("1.2\r\n1.3\r\n", None).unwrap(), vec![1.2, 1.3]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_column("a,b\n1,2\n3,\n", Some("b")).unwrap_err();
        assert!(e.contains("line 3") && e.contains("empty"), "{e}");
        let e = parse_column("x\n1.2\n\n1.3\n", None).unwrap_err();
        assert!(e.contains("line 3") && e.contains("empty"), "{e}");
        let e = parse_column("x\n1\nabc\n", None).unwrap_err();
        assert!(e.contains("line 3") && e.contains("abc"), "{e}");
        let e = parse_column("x\n1\nNaN\n", None).unwrap_err();
        assert!(e.contains("line 3") && e.contains("NaN"), "{e}");
        let e = parse_column("a,b\n1,2\n", Some("c")).unwrap_err();
        assert!(e.contains("--column c"), "{e}");
        assert!(parse_column("", None).unwrap_err().contains("empty"));
        // Without --column every line must hold exactly one field: `2,3` is not read as 2.
        let e = parse_column("x\n1\n2,3\n", None).unwrap_err();
        assert!(e.contains("line 3") && e.contains("2 fields"), "{e}");
    }

    #[test]
    fn strips_a_byte_order_mark() {
        assert_eq!(parse_column("\u{feff}x\n1.5\n", None).unwrap(), vec![1.5]);
        assert_eq!(parse_column("\u{feff}a,b\n1,2\n", Some("a")).unwrap(), vec![1.0]);
        assert_eq!(parse_column("\u{feff}1.5\n2\n", None).unwrap(), vec![1.5, 2.0]);
    }

    #[test]
    fn quoted_fields_may_hold_commas() {
        let text = "\"name, with comma\",\"daf\"\n\"a,b\",1.25\nc,\"1.5\"\n";
        assert_eq!(parse_column(text, Some("daf")).unwrap(), vec![1.25, 1.5]);
        let t = parse_timed("time,\"x, m\"\n2020-01-01,\"2\"\n", Some("x, m"), "time").unwrap();
        assert_eq!((t.values, t.times, t.lines), (vec![2.0], vec!["2020-01-01".into()], vec![2]));
    }
}
