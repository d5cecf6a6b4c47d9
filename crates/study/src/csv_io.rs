//! CSV through the `csv` crate, so that quoted fields (a comma inside a name) work both ways,
//! with numbers written as Rust's `{}` prints them: the shortest decimal that reads back to the
//! same `f64`, never an exponent — the format `daf`'s CSV files have always had (the `csv`
//! crate's own float format would write `1.0` for `1` and `1e-7` for `0.0000001`).

use serde::{Serialize, Serializer};

/// A number written with `{}` (`NaN`, `inf` as Rust prints them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&self.0)
    }
}

/// An optional number: empty when `None`.
pub fn opt(v: Option<f64>) -> Option<Num> {
    v.map(Num)
}

/// The CSV text of `header` and `rows` (each a tuple or struct of fields; use [`Num`] for
/// floats), `\n`-terminated, quoting only where a field needs it.
pub fn csv_text<R: Serialize>(header: &[&str], rows: impl IntoIterator<Item = R>) -> String {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    // Writing into memory cannot fail; a row type that does not serialise is a bug.
    w.write_record(header).expect("CSV header into memory");
    for r in rows {
        w.serialize(r).expect("CSV row into memory");
    }
    String::from_utf8(w.into_inner().expect("CSV into memory")).expect("CSV of UTF-8 fields")
}

/// A CSV writer into `w` (for long tables written as they are made) that has written `header`.
pub fn csv_writer<W: std::io::Write>(w: W, header: &[&str]) -> csv::Result<csv::Writer<W>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(w);
    w.write_record(header)?;
    Ok(w)
}

/// The records of CSV `text` with their 1-based line numbers, fields unquoted and trimmed; the
/// header is the first record. Rows may differ in length (the caller checks). The error is a
/// line number and what is wrong.
pub fn csv_records(text: &str) -> Result<Vec<(usize, csv::StringRecord)>, (usize, String)> {
    csv_records_with(text, None)
}

/// [`csv_records`], skipping lines that start with `comment` (e.g. `b'#'`).
pub fn csv_records_with(
    text: &str,
    comment: Option<u8>,
) -> Result<Vec<(usize, csv::StringRecord)>, (usize, String)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(comment)
        .from_reader(text.as_bytes());
    // Which lines are blank: the reader skips them, and a record's position can point at the
    // blank lines before it.
    let blank: Vec<bool> = text.split('\n').map(|l| l.trim().is_empty()).collect();
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            (line, e.to_string())
        })?;
        // The line from the byte offset, past the blank lines the reader skipped.
        let byte = rec.position().map_or(0, |p| p.byte() as usize);
        let mut line =
            1 + text.as_bytes()[..byte.min(text.len())].iter().filter(|&&b| b == b'\n').count();
        while line < blank.len() && blank[line - 1] {
            line += 1;
        }
        out.push((line, rec));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_their_display_format_and_fields_are_quoted_where_needed() {
        let rows = [("A, rough", Num(1.0), Num(1e-7), opt(None), 3usize)];
        let t = csv_text(&["class", "x", "y", "z", "n"], rows);
        assert_eq!(t, "class,x,y,z,n\n\"A, rough\",1,0.0000001,,3\n");
        let r = csv_records(&t).unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!((r[1].0, &r[1].1[0], &r[1].1[2]), (2, "A, rough", "0.0000001"));
        // Lines are counted across the blank lines the reader skips.
        let r = csv_records("a\n\n1\n\n\n2\n").unwrap();
        assert_eq!(r.iter().map(|(l, _)| *l).collect::<Vec<_>>(), [1, 3, 6]);
        assert_eq!(csv_text(&["v"], [(Num(f64::NAN),)]), "v\nNaN\n");
    }
}
