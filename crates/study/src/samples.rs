//! `samples.csv`: one row per class × sample × output location × girder (a grillage's girders,
//! then its section, the mean over the girders; a line beam's section alone), sorted (class in
//! the scenario's order, sample, fraction, girders before the section), floats written with Rust's `{}` so a re-read gives the same value and
//! two runs can be compared byte for byte.

use crate::csv_io::{Num, csv_records, csv_text};

use crate::StudyError;
use crate::physics::SampleResult;

/// The header of `samples.csv`.
pub const HEADER: &str = "class,sample,fraction,x_m,girder,governing,d_max_m,s_max_m,dd_max_m,daf,daf_n,vehicles,max_on_span,heaviest_gvw_kn,heaviest_lane,contact_losses";

/// One row of `samples.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRow {
    /// Roughness class label.
    pub class: String,
    /// Sample index within the class (0-based).
    pub sample: usize,
    /// Output location, fraction of the span.
    pub fraction: f64,
    /// Output location, m from the left support.
    pub x_m: f64,
    /// Girder (1 … n from negative `y`), or `None` for the section (written `section`).
    pub girder: Option<usize>,
    /// Whether this row is the governing member at this location in this sample: on a grillage
    /// the girder with the largest static maximum (the first of equals); on a line beam the
    /// section.
    pub governing: bool,
    /// max D_dyn, m.
    pub d_max_m: f64,
    /// max D_sta, m.
    pub s_max_m: f64,
    /// max (D_dyn − D_sta), m.
    pub dd_max_m: f64,
    /// Conventional DAF.
    pub daf: f64,
    /// DAF_N.
    pub daf_n: f64,
    /// Vehicles that acted on the bridge in the sample.
    pub vehicles: usize,
    /// Most vehicles on the span at once.
    pub max_on_span: usize,
    /// Heaviest gross vehicle weight, kN.
    pub heaviest_gvw_kn: f64,
    /// Lane of the heaviest vehicle (0 = slow lane).
    pub heaviest_lane: usize,
    /// Wheel contact-loss events in the sample.
    pub contact_losses: u64,
}

impl SampleRow {
    /// The value of a DAF measure column.
    pub fn measure(&self, m: crate::scenario::Measure) -> f64 {
        match m {
            crate::scenario::Measure::Daf => self.daf,
            crate::scenario::Measure::DafN => self.daf_n,
        }
    }
}

/// The rows of one sample, one per output (location × girder, and the section).
pub fn rows_of(r: &SampleResult, span: f64) -> Vec<SampleRow> {
    let governing = governing_flags(&r.locations);
    r.locations
        .iter()
        .zip(governing)
        .map(|(l, governing)| SampleRow {
            class: r.class.clone(),
            sample: r.sample,
            fraction: l.fraction,
            x_m: l.fraction * span,
            girder: l.girder,
            governing,
            d_max_m: l.d_max_m,
            s_max_m: l.s_max_m,
            dd_max_m: l.dd_max_m,
            daf: l.daf,
            daf_n: l.daf_n,
            vehicles: r.vehicles,
            max_on_span: r.max_on_span,
            heaviest_gvw_kn: r.heaviest_gvw_n / 1e3,
            heaviest_lane: r.heaviest_lane,
            contact_losses: r.contact_losses,
        })
        .collect()
}

/// Which outputs govern: per location, the girder with the largest static maximum (the first
/// of equals), or the section where there are no girders.
fn governing_flags(outputs: &[daf_sim::response::DafMeasures]) -> Vec<bool> {
    let mut flags = vec![false; outputs.len()];
    let mut k = 0;
    while k < outputs.len() {
        let f = outputs[k].fraction;
        let end = k + outputs[k..].iter().take_while(|o| o.fraction == f).count();
        let best =
            (k..end).filter(|&i| outputs[i].girder.is_some()).fold(None, |b: Option<usize>, i| {
                match b {
                    Some(j) if outputs[j].s_max_m >= outputs[i].s_max_m => Some(j),
                    _ => Some(i),
                }
            });
        match best {
            Some(i) => flags[i] = true,
            None => flags[k..end].iter_mut().for_each(|g| *g = true),
        }
        k = end;
    }
    flags
}

/// Sort key of a girder: girders in order, then the section.
fn girder_key(g: Option<usize>) -> usize {
    g.unwrap_or(usize::MAX)
}

/// The `girder` column: the number, or `section`.
pub fn girder_text(g: Option<usize>) -> String {
    g.map_or_else(|| "section".to_string(), |j| j.to_string())
}

/// Sort rows by (class in `classes` order, sample, fraction, girder, section last).
pub fn sort_rows(rows: &mut [SampleRow], classes: &[String]) {
    let pos = |c: &str| classes.iter().position(|x| x == c).unwrap_or(usize::MAX);
    rows.sort_by(|a, b| {
        (pos(&a.class), a.sample)
            .cmp(&(pos(&b.class), b.sample))
            .then(a.fraction.total_cmp(&b.fraction))
            .then(girder_key(a.girder).cmp(&girder_key(b.girder)))
    });
}

/// `samples.csv` text.
pub fn to_csv(rows: &[SampleRow]) -> String {
    let names: Vec<&str> = HEADER.split(',').collect();
    csv_text(
        &names,
        rows.iter().map(|r| {
            (
                &r.class,
                r.sample,
                Num(r.fraction),
                Num(r.x_m),
                girder_text(r.girder),
                u8::from(r.governing),
                Num(r.d_max_m),
                Num(r.s_max_m),
                Num(r.dd_max_m),
                Num(r.daf),
                Num(r.daf_n),
                r.vehicles,
                r.max_on_span,
                Num(r.heaviest_gvw_kn),
                r.heaviest_lane,
                r.contact_losses,
            )
        }),
    )
}

/// Parse `samples.csv` text; errors name the file, line and column.
pub fn from_csv(text: &str, origin: &str) -> Result<Vec<SampleRow>, StudyError> {
    let err =
        |line: usize, reason: String| StudyError::Data { origin: origin.to_string(), line, reason };
    let names: Vec<&str> = HEADER.split(',').collect();
    let records = csv_records(text).map_err(|(line, e)| err(line, e))?;
    let mut records = records.into_iter();
    match records.next() {
        Some((_, h)) if h.iter().eq(names.iter().copied()) => {}
        Some((_, h)) => {
            let h = h.iter().collect::<Vec<_>>().join(",");
            return Err(err(1, format!("header `{h}` is not `{HEADER}`")));
        }
        None => return Err(err(1, "empty file".into())),
    }
    let mut rows = Vec::new();
    for (n, rec) in records {
        if rec.iter().all(str::is_empty) {
            continue;
        }
        let f: Vec<&str> = rec.iter().collect();
        if f.len() != names.len() {
            return Err(err(n, format!("{} fields, expected {}", f.len(), names.len())));
        }
        let num = |k: usize| -> Result<f64, StudyError> {
            match f[k].parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => {
                    Err(err(n, format!("column `{}`: `{}` is not a finite number", names[k], f[k])))
                }
                Err(_) => Err(err(n, format!("column `{}`: `{}` is not a number", names[k], f[k]))),
            }
        };
        // A DAF is undefined (NaN, as written) where the static deflection never becomes
        // positive — a girder a load lifts all along — and nowhere else.
        let s_max_positive = f[7].parse::<f64>().is_ok_and(|s| s > 0.0);
        let ratio = |k: usize| -> Result<f64, StudyError> {
            match f[k].parse::<f64>() {
                Ok(v) if v.is_nan() && !s_max_positive => Ok(v),
                _ => num(k),
            }
        };
        let int = |k: usize| -> Result<u64, StudyError> {
            f[k].parse::<u64>()
                .map_err(|_| err(n, format!("column `{}`: `{}` is not a count", names[k], f[k])))
        };
        let girder = match f[4] {
            "section" => None,
            g => Some(g.parse::<usize>().ok().filter(|&j| j >= 1).ok_or_else(|| {
                err(n, format!("column `girder`: `{g}` is neither a girder number nor `section`"))
            })?),
        };
        let governing = match f[5] {
            "0" => false,
            "1" => true,
            g => return Err(err(n, format!("column `governing`: `{g}` is not 0 or 1"))),
        };
        rows.push(SampleRow {
            class: f[0].to_string(),
            sample: int(1)? as usize,
            fraction: num(2)?,
            x_m: num(3)?,
            girder,
            governing,
            d_max_m: num(6)?,
            s_max_m: num(7)?,
            dd_max_m: num(8)?,
            daf: ratio(9)?,
            daf_n: ratio(10)?,
            vehicles: int(11)? as usize,
            max_on_span: int(12)? as usize,
            heaviest_gvw_kn: num(13)?,
            heaviest_lane: int(14)? as usize,
            contact_losses: int(15)?,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_exactly() {
        let r = SampleRow {
            class: "B".into(),
            sample: 7,
            fraction: 0.125,
            x_m: 3.75,
            girder: Some(3),
            governing: true,
            d_max_m: 0.1 + 0.2,
            s_max_m: 1.0 / 3.0,
            dd_max_m: -1e-9,
            daf: 1.2345678901234567,
            daf_n: 1.1,
            vehicles: 9,
            max_on_span: 3,
            heaviest_gvw_kn: 412.3455,
            heaviest_lane: 2,
            contact_losses: 2,
        };
        let text = to_csv(std::slice::from_ref(&r));
        let back = from_csv(&text, "x").unwrap();
        assert_eq!(back, vec![r]);
        assert_eq!(to_csv(&back), text);
    }

    #[test]
    fn bad_cell_is_named() {
        let text = format!("{HEADER}\nA,0,0.5,15,section,1,x,1,1,1,1,1,1,1,0,0\n");
        let e = from_csv(&text, "s.csv").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("d_max_m") && e.contains("s.csv"), "{e}");
        for bad in ["NaN", "inf", "-inf"] {
            let text = format!(
                "{HEADER}\nA,0,0.5,15,section,1,1,1,1,1,1,1,1,1,0,0\nA,1,0.5,15,section,1,1,1,1,{bad},1,1,1,1,0,0\n"
            );
            let e = from_csv(&text, "s.csv").unwrap_err().to_string();
            assert!(e.contains("line 3") && e.contains("`daf`") && e.contains("finite"), "{e}");
        }
        // Undefined where max D_sta is not positive: NaN is then the value, and reads back.
        let text = format!("{HEADER}\nA,0,0.5,15,1,0,0,0,0,NaN,NaN,1,1,1,0,0\n");
        let rows = from_csv(&text, "s.csv").unwrap();
        assert!(rows[0].daf.is_nan() && rows[0].daf_n.is_nan());
        assert_eq!(to_csv(&rows), text);
        let text = format!("{HEADER}\nA,0,0.5,15,1,0,NaN,0,0,NaN,NaN,1,1,1,0,0\n");
        assert!(from_csv(&text, "s.csv").unwrap_err().to_string().contains("`d_max_m`"));
    }
}
