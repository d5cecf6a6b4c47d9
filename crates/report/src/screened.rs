//! The report of a screened study: the characteristic static and total effects in years, the
//! assessment dynamic ratio, and the DAF of the critical events against their static effect.

use std::collections::BTreeMap;

use daf_study::Scenario;
use daf_study::screen::EventRow;
use daf_study::screen_fits::ScreenedFits;

use crate::paper;
use crate::study::{Block, FigureData, Rendered, figure_file, to_html, to_markdown};
use crate::svg::{Chart, Color, Series};
use crate::tables::{Table, fraction_label, num};

/// What the screened report is made from.
pub struct ScreenedInput<'a> {
    /// The resolved scenario.
    pub scenario: &'a Scenario,
    /// The fits and ratios.
    pub fits: &'a ScreenedFits,
    /// Per class, each re-run event's (static effect in m, DAF) at [`report_location`], its
    /// governing member ([`governing_events`] of each day's rows, gathered as the days stream).
    pub event_pairs: &'a BTreeMap<String, Vec<(f64, f64)>>,
    /// Vehicles that crossed the deck over all days.
    pub crossings: u64,
    /// Events over all days.
    pub events: u64,
    /// Events re-run (per class).
    pub reruns: usize,
}

/// The location the report's event figure is drawn at: the output location nearest midspan.
pub fn report_location(sc: &Scenario) -> f64 {
    sc.output
        .locations
        .iter()
        .copied()
        .min_by(|a, b| (a - 0.5).abs().total_cmp(&(b - 0.5).abs()))
        .unwrap_or(0.5)
}

/// The most events per class drawn in Fig. S1 (the heaviest): a study of many years re-runs
/// millions, which no figure shows; its statistics use them all.
pub const MAX_PLOTTED: usize = 5000;

/// Per (class, day, event) at one location: the governing member's row (largest static).
pub fn governing_events(rows: &[EventRow], fraction: f64) -> BTreeMap<String, Vec<(f64, f64)>> {
    let mut best: BTreeMap<(String, usize, usize), &EventRow> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.fraction == fraction && r.girder != "section") {
        let k = (r.class.clone(), r.day, r.event);
        if best.get(&k).is_none_or(|b| r.s_max_m > b.s_max_m) {
            best.insert(k, r);
        }
    }
    if best.is_empty() {
        // A line beam: its section is the only member.
        for r in rows.iter().filter(|r| r.fraction == fraction) {
            best.insert((r.class.clone(), r.day, r.event), r);
        }
    }
    let mut out: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for ((c, _, _), r) in best {
        out.entry(c).or_default().push((r.s_max_m, r.daf));
    }
    out
}

/// Spearman's rank correlation of the pairs (average ranks for ties).
pub fn spearman(pairs: &[(f64, f64)]) -> f64 {
    fn ranks(v: &[f64]) -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        let mut i = 0;
        while i < idx.len() {
            let mut j = i;
            while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
                j += 1;
            }
            let avg = (i + j) as f64 / 2.0 + 1.0;
            for &k in &idx[i..=j] {
                r[k] = avg;
            }
            i = j + 1;
        }
        r
    }
    let n = pairs.len();
    if n < 3 {
        return f64::NAN;
    }
    let x = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let y = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let m = (n as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        sxy += (x[i] - m) * (y[i] - m);
        sxx += (x[i] - m) * (x[i] - m);
        syy += (y[i] - m) * (y[i] - m);
    }
    sxy / (sxx * syy).sqrt()
}

const PALETTE: [Color; 4] = [Color::BLUE, Color::VERMILLION, Color::GREEN, Color::PURPLE];

/// Build the report.
pub fn render(input: &ScreenedInput) -> Rendered {
    let (blocks, audit) = crate::svg::audit(|| blocks(input));
    let captions = blocks.iter().filter_map(|b| match b {
        Block::Figure { caption, .. } => Some(caption),
        _ => None,
    });
    let figures = captions
        .zip(&audit.figures)
        .map(|(c, a)| FigureData { name: figure_file(c), csv: a.to_csv() })
        .collect();
    Rendered { html: to_html(&blocks), markdown: to_markdown(&blocks), figures, audit }
}

fn blocks(input: &ScreenedInput) -> Vec<Block> {
    let sc = input.scenario;
    let f = input.fits;
    let mid = report_location(sc);
    let mut b = Vec::new();
    b.push(Block::Heading("Characteristic dynamic effects — screened study report".into()));
    let years = f.days as f64 / f.days_per_year;
    b.push(Block::Text(format!(
        "{} day(s) of {} s of traffic screened statically ({} years of {} days): {} vehicles \
         crossed the deck in {} events; the {} largest events of each day per location and fit \
         target ({} in all) were re-run with the coupled dynamics on roughness class(es) {}. \
         Master seed {}; scenario hash {}.",
        f.days,
        num(sc.screening.day_length, 0),
        num(years, 2),
        num(f.days_per_year, 0),
        input.crossings,
        input.events,
        sc.screening.top_per_day,
        input.reruns,
        sc.study.classes.join(", "),
        sc.study.seed,
        sc.hash()
    )));
    b.push(Block::Text(
        "Each day's largest static effect and largest total (dynamic) effect are fitted on their \
         own by the Bayesian peaks-over-threshold model, one observation a day and \
         `study.days_per_year` days a year, so return periods are years. The assessment dynamic \
         ratio ADR = x_R(total) / x_R(static) compares the two characteristic values at the same \
         return period; its interval comes from paired posterior draws of the two fits, which \
         are independent chains, so it is wider than the correlation of the two series would \
         allow."
            .into(),
    ));
    let mut t = Table::new(
        "Characteristic effects (posterior means, mm) and ADR [95 % interval]",
        &["class", "location", "target", "years", "static, mm", "total, mm", "ADR"],
    );
    for a in &f.adr {
        t.row(vec![
            a.class.clone(),
            fraction_label(a.fraction),
            a.target.clone(),
            num(a.period_years, 0),
            num(a.static_m * 1e3, 3),
            num(a.total_m * 1e3, 3),
            format!(
                "{} [{}, {}]",
                num(a.adr, 3),
                num(a.posterior.q025, 3),
                num(a.posterior.q975, 3)
            ),
        ]);
    }
    b.push(Block::Table(t));
    // Skips of many fits share one reason up to their numbers: name every fit, and give each
    // kind of reason once, with the first fit that has it.
    let mut skipped: Vec<String> = Vec::new();
    let mut kinds: Vec<(String, String)> = Vec::new();
    for x in &f.fits {
        if let daf_study::fits::FitOutcome::Skipped { reason } = &x.outcome {
            let name = format!(
                "{} {} {} {}",
                x.effect,
                x.class.as_deref().unwrap_or("-"),
                fraction_label(x.fraction),
                x.target
            );
            let kind: String =
                reason.chars().filter(|c| !c.is_ascii_digit() && *c != '.').collect();
            if !kinds.iter().any(|(k, _)| *k == kind) {
                kinds.push((kind, format!("{name}: {reason}")));
            }
            skipped.push(name);
        }
    }
    if !skipped.is_empty() {
        let examples: Vec<&str> = kinds.iter().map(|(_, e)| e.as_str()).collect();
        b.push(Block::Text(format!(
            "Fits skipped ({} of {}): {}. Why, for the first of each kind: {}.",
            skipped.len(),
            f.fits.len(),
            skipped.join(", "),
            examples.join("; ")
        )));
    }
    let gov = input.event_pairs;
    let mut chart = Chart::new()
        .title(format!(
            "DAF of the re-run events against their static effect, {}",
            fraction_label(mid)
        ))
        .x_label("static effect s_max (mm)")
        .y_label("DAF = d_max / s_max");
    let mut trend = Vec::new();
    let mut capped = false;
    for (i, (c, pts)) in gov.iter().enumerate() {
        let mut shown: Vec<(f64, f64)> = pts.clone();
        if shown.len() > MAX_PLOTTED {
            shown.sort_by(|a, b| b.0.total_cmp(&a.0));
            shown.truncate(MAX_PLOTTED);
            capped = true;
        }
        let x: Vec<f64> = shown.iter().map(|p| p.0 * 1e3).collect();
        let y: Vec<f64> = shown.iter().map(|p| p.1).collect();
        chart.push(
            Series::scatter(&x, &y).color(PALETTE[i % PALETTE.len()]).label(format!("class {c}")),
        );
        let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let rho = spearman(pts);
        let word = if rho < -0.1 {
            "falls"
        } else if rho > 0.1 {
            "rises"
        } else {
            "shows no clear trend"
        };
        let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
        let top = pts.iter().max_by(|a, b| a.0.total_cmp(&b.0)).map_or(f64::NAN, |p| p.1);
        trend.push(format!(
            "class {c}: {} events, mean DAF {}, DAF of the heaviest event {}; Spearman ρ(DAF, \
             static) = {} — the DAF {word} as the static effect grows",
            pts.len(),
            num(mean, 3),
            num(top, 3),
            num(rho, 3)
        ));
    }
    b.push(Block::Figure { caption: "Fig. S1".into(), svg: chart.to_svg() });
    b.push(Block::Text(format!(
        "Fig. S1: each point is a re-run event at {} (its governing member){}. The known finding \
         (OBrien, Caprani and co-workers) is that the DAF falls as the static effect grows: \
         heavy events are less amplified. Here: {}.",
        fraction_label(mid),
        if capped {
            format!(", the {MAX_PLOTTED} heaviest of each class (the statistics use every event)")
        } else {
            String::new()
        },
        trend.join("; ")
    )));
    if let Some((_, p)) = paper::TABLE4.iter().find(|(f, _)| (*f - mid).abs() < 1e-9) {
        let adr_at = |c: &str| {
            f.adr
                .iter()
                .filter(|a| a.class == c && a.fraction == mid)
                .max_by(|a, b| a.period_years.total_cmp(&b.period_years))
                .map(|a| num(a.adr, 3))
                .unwrap_or_else(|| "-".into())
        };
        b.push(Block::Text(format!(
            "Beside the paper's extreme DAF (its 50-sample return level of DAF_N at {}: class A \
             {}, B {}, C {}), the ADR at the longest return period here is A {}, B {}, C {}: the \
             dynamic share of the characteristic load effect, far below the extreme of the \
             windows' DAFs because the heaviest events are the least amplified.",
            fraction_label(mid),
            num(p[0], 3),
            num(p[1], 3),
            num(p[2], 3),
            adr_at("A"),
            adr_at("B"),
            adr_at("C")
        )));
    }
    b.push(Block::Heading("Scenario".into()));
    b.push(Block::Pre(sc.to_toml()));
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_pairs_is_one_and_minus_one() {
        let up: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, (i as f64).exp())).collect();
        assert!((spearman(&up) - 1.0).abs() < 1e-12);
        let down: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, -(i as f64).powi(3))).collect();
        assert!((spearman(&down) + 1.0).abs() < 1e-12);
    }
}
