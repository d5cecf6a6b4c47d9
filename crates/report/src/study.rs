//! The study report: `report.html` (self-contained, inline SVG, nothing loaded from the network)
//! and `report.md` (the same tables), from a study's [`Analysis`].

use daf_study::Scenario;
use daf_study::analysis::Analysis;
use daf_study::fits::{FitRecord, FitSummary};
use daf_study::scenario::Measure;

use crate::paper;
use crate::study_figures as fig;
use crate::svg::escape;
use crate::tables::{Table, fraction_label, num, opt};

/// What the report is made from.
pub struct ReportInput<'a> {
    /// The resolved scenario.
    pub scenario: &'a Scenario,
    /// Fits, summaries, codes, examples.
    pub analysis: &'a Analysis,
    /// The bridge's first bending frequencies, Hz.
    pub frequencies_hz: &'a [f64],
    /// Whether the physics is the paper's case: then the paper's numbers are shown beside ours.
    pub paper_case: bool,
}

/// The report files.
pub struct Rendered {
    /// `report.html`.
    pub html: String,
    /// `report.md`.
    pub markdown: String,
    /// The data of every figure, to be written beside the report as
    /// [`FIGURE_DIR`]`/<name>` (the names are `fig-07.csv`, …).
    pub figures: Vec<FigureData>,
    /// What the figures drew: the panels' geometry (legends, marks) and sizes.
    pub audit: crate::svg::Audit,
}

/// The folder of the figures' data, beside the report.
pub const FIGURE_DIR: &str = "figures";

/// One figure's data as CSV (`crate::svg::CSV_HEADER`: long form, one row per point, the
/// quantity and unit of x and y in the axis-title columns).
pub struct FigureData {
    /// File name, `fig-NN.csv`.
    pub name: String,
    /// CSV text.
    pub csv: String,
}

/// `fig-08.csv` for "Fig. 8".
pub(crate) fn figure_file(caption: &str) -> String {
    let n: String = caption.chars().filter(char::is_ascii_digit).collect();
    match n.parse::<u32>() {
        Ok(n) => format!("fig-{n:02}.csv"),
        Err(_) => format!("{}.csv", caption.to_lowercase().replace(' ', "-")),
    }
}

/// One block of the report, rendered into both files.
pub(crate) enum Block {
    Heading(String),
    Text(String),
    Table(Table),
    /// An inline SVG figure (HTML only; the Markdown names it).
    Figure {
        caption: String,
        svg: String,
    },
    Pre(String),
}

/// Build the report.
pub fn render(input: &ReportInput) -> Rendered {
    let (blocks, audit) = crate::svg::audit(|| blocks(input));
    // Every figure block is one SVG document, made in block order.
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

/// The measure the paper's extreme tables are compared with: DAF_N (its proposed definition)
/// when fitted, else the first fitted measure.
fn primary(sc: &Scenario) -> Measure {
    if sc.output.measures.contains(&Measure::DafN) { Measure::DafN } else { sc.output.measures[0] }
}

fn midspan(sc: &Scenario) -> f64 {
    let fr = &sc.output.locations;
    fr[fig::nearest(fr, 0.5).unwrap_or(0)]
}

fn blocks(input: &ReportInput) -> Vec<Block> {
    let sc = input.scenario;
    let an = input.analysis;
    let classes = &sc.study.classes;
    let fr = &sc.output.locations;
    let mid = midspan(sc);
    let mut b = Vec::new();
    b.push(Block::Heading("Extreme dynamic amplification factors — study report".into()));
    b.push(Block::Text(format!(
        "{} roughness class(es) ({}), {} samples each, master seed {}; bridge span {} m, first bending \
         frequencies {} Hz; output locations {}. Scenario hash {}.",
        classes.len(),
        classes.join(", "),
        sc.study.samples,
        sc.study.seed,
        sc.bridge.span,
        input.frequencies_hz.iter().take(3).map(|f| num(*f, 3)).collect::<Vec<_>>().join(", "),
        fig::fraction_labels(fr).join(", "),
        sc.hash()
    )));
    b.push(Block::Text(format!(
        "Return periods are counted in samples: with `fit.per_period` = {} sample(s) per period (the \
         paper's convention is 1), a T-period level is the level exceeded on average once in T·{} samples. \
         A physical reading needs the number of traffic events per year.",
        sc.fit.per_period, sc.fit.per_period
    )));

    let skipped: Vec<&FitRecord> = an.fits.iter().filter(|f| f.skipped().is_some()).collect();
    if !skipped.is_empty() {
        let mut t = Table::new(
            format!("Skipped fits ({} of {})", skipped.len(), an.fits.len()),
            &["class", "location", "measure", "reason"],
        );
        for f in &skipped {
            t.row(vec![
                f.class.clone(),
                fraction_label(f.fraction),
                f.measure.label().into(),
                f.skipped().unwrap_or("").into(),
            ]);
        }
        b.push(Block::Table(t));
    }

    for (k, &m) in sc.output.measures.iter().enumerate() {
        // One number per table: with several measures, Tables 1a, 1b, … and 2a, 2b, ….
        let tag = if sc.output.measures.len() > 1 {
            char::from(b'a' + (k % 26) as u8).to_string()
        } else {
            String::new()
        };
        b.push(Block::Heading(format!(
            "Return levels of {} at midspan ({})",
            m.label(),
            fraction_label(mid)
        )));
        b.push(Block::Table(table1(input, m, mid, &tag)));
        b.push(Block::Table(table2(input, m, mid, &tag)));
    }
    let pm = primary(sc);
    // One 50-period level for Table 4, Fig. 13 and the paper's Table 4: the period nearest 50.
    let t50 = nearest_period(&sc.fit.periods, 50.0);
    b.push(Block::Heading("Design codes against predictions".into()));
    b.push(Block::Table(table3(input, pm, mid)));
    b.push(Block::Table(table4(input, pm, t50)));

    b.push(Block::Heading("The samples".into()));
    b.push(Block::Table(sample_table(input)));
    b.push(Block::Table(totals_table(input)));
    b.extend(crate::lateral::blocks(input, mid, pm));

    b.push(Block::Heading("Figures".into()));
    b.push(Block::Figure {
        caption: "Fig. 7".into(),
        svg: fig::fig7_histories(&an.examples, classes),
    });
    b.push(Block::Figure {
        caption: "Fig. 8".into(),
        svg: fig::fig8_means(&an.summaries, classes, fr),
    });
    for fig in crate::study_fit_figures::fit_figures(input, pm, mid) {
        b.push(fig);
    }
    let mids: Vec<(String, Option<&FitSummary>)> =
        classes.iter().map(|c| (c.clone(), fig::fit_at(&an.fits, c, mid, pm))).collect();
    let t25 = nearest_period(&sc.fit.periods, 25.0);
    let t100 = nearest_period(&sc.fit.periods, 100.0);
    b.push(Block::Figure {
        caption: "Fig. 13".into(),
        svg: fig::fig_return_level_densities(
            &format!("Fig. 13 — posterior of the midspan {} return level, T = {t50}", pm.label()),
            &mids,
            &[t50],
            pm.label(),
        ),
    });
    b.push(Block::Figure {
        caption: "Fig. 14".into(),
        svg: fig::fig_return_level_densities(
            &format!("Fig. 14 — posterior of the midspan {} return level by period", pm.label()),
            &mids,
            &sc.fit.periods,
            pm.label(),
        ),
    });
    b.push(Block::Figure {
        caption: "Fig. 15".into(),
        svg: fig::fig15_spanwise(&an.fits, classes, fr, &sc.fit.periods, pm),
    });
    b.push(Block::Figure {
        caption: "Fig. 16".into(),
        svg: fig::fig16_predicted_vs_sample(&an.fits, &an.summaries, classes, fr, t100, pm),
    });
    b.push(Block::Figure {
        caption: "Fig. 17".into(),
        svg: fig::fig17_gpd_gev(&mids, t25, pm.label()),
    });

    b.push(Block::Heading("Diagnostics".into()));
    b.push(Block::Table(diagnostics_table(input)));

    if input.paper_case {
        b.push(Block::Heading("Beside the paper (Kechine et al. 2026)".into()));
        b.push(Block::Text(paper::REASONS.into()));
        // The paper's Tables 1 and 2 are at midspan: beside any other location they would
        // compare different things.
        if fr.contains(&0.5) {
            b.push(Block::Table(paper_table1(input, pm, 0.5)));
            b.push(Block::Table(paper_table2(input, pm, 0.5)));
        } else {
            b.push(Block::Text(
                "The paper's Tables 1 and 2 are at midspan, which is not among this run's \
                 `output.locations`: they are not set beside ours."
                    .into(),
            ));
        }
        if t50 == 50.0 {
            b.push(Block::Table(paper_table4(input, pm, t50)));
        } else {
            b.push(Block::Text(format!(
                "The paper's Table 4 is for T = 50, which is not among this run's `fit.periods` \
                 (nearest: {t50}): it is not set beside ours."
            )));
        }
    }

    b.push(Block::Heading("Scenario".into()));
    b.push(Block::Pre(sc.to_toml()));
    b
}

fn nearest_period(periods: &[f64], t: f64) -> f64 {
    periods.iter().copied().min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs())).unwrap_or(t)
}

fn sample_stats(input: &ReportInput, c: &str, f: f64, m: Measure) -> (f64, f64, f64) {
    input
        .analysis
        .summary(c, f, m)
        .map_or((f64::NAN, f64::NAN, f64::NAN), |s| (s.mean, s.min, s.max))
}

fn table1(input: &ReportInput, m: Measure, mid: f64, tag: &str) -> Table {
    let sc = input.scenario;
    let mut t = Table::new(
        format!(
            "Table 1{tag} — {} return levels at {} (posterior mean and 95 % interval), GPD and GEV forms",
            m.label(),
            fraction_label(mid)
        ),
        &[
            "class",
            "T",
            "GPD mean",
            "GPD 2.5 %",
            "GPD 97.5 %",
            "GEV mean",
            "GEV 2.5 %",
            "GEV 97.5 %",
            "MLE (GPD)",
            "samples' mean",
            "min",
            "max",
        ],
    );
    for c in &sc.study.classes {
        let (mean, min, max) = sample_stats(input, c, mid, m);
        match fig::fit_at(&input.analysis.fits, c, mid, m) {
            None => {
                let mut row = vec![c.clone(), "–".into(), "skipped".into()];
                row.extend(std::iter::repeat_n(String::new(), 6));
                row.extend([num(mean, 3), num(min, 3), num(max, 3)]);
                t.row(row);
            }
            Some(s) => {
                for l in &s.return_levels {
                    t.row(vec![
                        c.clone(),
                        num(l.period, 0),
                        num(l.gpd[0], 3),
                        num(l.gpd[1], 3),
                        num(l.gpd[2], 3),
                        num(l.gev[0], 3),
                        num(l.gev[1], 3),
                        num(l.gev[2], 3),
                        num(l.mle, 3),
                        num(mean, 3),
                        num(min, 3),
                        num(max, 3),
                    ]);
                }
            }
        }
    }
    t.with_note("GPD: the POT form u0 + σ/ξ((mλ)^ξ − 1) per posterior draw; GEV: the Poisson–GPD map's level μ + σ_GEV/ξ((−ln(1 − 1/T))^(−ξ) − 1). The samples' columns are this run's own values.")
}

fn table2(input: &ReportInput, m: Measure, mid: f64, tag: &str) -> Table {
    let mut t = Table::new(
        format!(
            "Table 2{tag} — {} parameters and upper bounds at {}",
            m.label(),
            fraction_label(mid)
        ),
        &[
            "class",
            "u0",
            "n_u",
            "λ_u",
            "σ̂ (MLE)",
            "ξ̂ (MLE)",
            "σ (post. mean)",
            "ξ (post. mean)",
            "P(ξ<0)",
            "GPD upper bound",
            "upper bound (post. median [95 %])",
            "GEV μ",
            "GEV σ",
            "GEV upper bound",
        ],
    );
    for c in &input.scenario.study.classes {
        match fig::fit_at(&input.analysis.fits, c, mid, m) {
            None => {
                let mut row = vec![c.clone(), "skipped".into()];
                row.resize(14, String::new());
                t.row(row);
            }
            Some(s) => t.row(vec![
                c.clone(),
                num(s.threshold, 5),
                s.n_exceed.to_string(),
                num(s.rate, 3),
                num(s.mle_sigma, 5),
                num(s.mle_xi, 5),
                num(s.sigma, 5),
                num(s.xi, 5),
                num(s.p_xi_negative, 3),
                opt(s.upper_bound_gpd, 3),
                posterior_bound(s.upper_bound_posterior),
                num(s.gev[0], 5),
                num(s.gev[1], 5),
                opt(s.upper_bound_gev, 3),
            ]),
        }
    }
    t.with_note(
        "Upper bounds u0 − σ̂/ξ̂ (GPD) and μ − σ_GEV/ξ (GEV) from the MLE, defined for ξ < 0; the GEV is \
         the Poisson–GPD map at the MLE. The posterior bound u0 − σ/ξ is given by its median and \
         95 % interval over the draws: a draw with ξ ≥ 0 has no upper end, so the posterior mean is \
         undefined as soon as one draw has ξ ≥ 0 while the median needs only P(ξ < 0) > 0.5 (and \
         the 97.5 % point P(ξ < 0) ≥ 0.975; \"∞\" otherwise). Read it with P(ξ < 0).",
    )
}

/// `median [q025, q975]` of the posterior upper bound; a missing upper quantile is unbounded.
fn posterior_bound(b: [Option<f64>; 3]) -> String {
    match b {
        [None, ..] => "–".into(),
        [Some(m), lo, hi] => format!(
            "{} [{}, {}]",
            num(m, 3),
            opt(lo, 3),
            hi.map_or_else(|| "∞".to_string(), |h| num(h, 3))
        ),
    }
}

fn table3(input: &ReportInput, m: Measure, mid: f64) -> Table {
    let sc = input.scenario;
    let mut header = vec!["code".to_string(), "factor".into(), "paper (30 m)".into()];
    let t_max = sc.fit.periods.iter().copied().fold(f64::NAN, f64::max);
    for c in &sc.study.classes {
        header.push(format!("{c}: T = {t_max} {} (mean)", m.label()));
    }
    let mut t = Table::new(
        format!(
            "Table 3 — design-code DAF for a {} m span against the predicted midspan levels",
            sc.bridge.span
        ),
        &header,
    );
    let preds: Vec<Option<f64>> = sc
        .study
        .classes
        .iter()
        .map(|c| {
            fig::fit_at(&input.analysis.fits, c, mid, m)
                .and_then(|s| s.return_levels.iter().find(|l| l.period == t_max).map(|l| l.gpd[0]))
        })
        .collect();
    for code in &input.analysis.codes {
        let mut row = vec![code.code.clone(), num(code.factor, 3), num(code.paper_30m, 2)];
        for p in &preds {
            row.push(match p {
                Some(p) if code.factor >= *p => {
                    format!("{} ≥ {}: covered", num(code.factor, 2), num(*p, 3))
                }
                Some(p) => format!("{} < {}: NOT covered", num(code.factor, 2), num(*p, 3)),
                None => "–".into(),
            });
        }
        t.row(row);
    }
    let f1 = input.analysis.f1_hz;
    let paper = if input.paper_case { "; the paper's 1.36 implies f1 ≈ 8.4 Hz" } else { "" };
    t.with_note(format!(
        "JTG D60-2015 uses this bridge's own f1 = {} Hz{paper}. Rules: {}",
        num(f1, 3),
        input
            .analysis
            .codes
            .iter()
            .map(|c| format!("{}: {}", c.code, c.rule))
            .collect::<Vec<_>>()
            .join("; ")
    ))
}

fn table4(input: &ReportInput, m: Measure, t50: f64) -> Table {
    let sc = input.scenario;
    let mut header = vec!["location".to_string()];
    header.extend(sc.study.classes.iter().cloned());
    let mut t = Table::new(
        format!("Table 4 — mean {} for a {t50}-period return level along the span", m.label()),
        &header,
    );
    for &f in &sc.output.locations {
        let mut row = vec![fraction_label(f)];
        for c in &sc.study.classes {
            row.push(
                fig::fit_at(&input.analysis.fits, c, f, m)
                    .and_then(|s| {
                        s.return_levels.iter().find(|l| l.period == t50).map(|l| num(l.gpd[0], 3))
                    })
                    .unwrap_or_else(|| "–".into()),
            );
        }
        t.row(row);
    }
    let codes: Vec<String> =
        input.analysis.codes.iter().map(|c| format!("{} {}", c.code, num(c.factor, 2))).collect();
    t.with_note(format!("Codes for comparison: {}.", codes.join(", ")))
}

fn sample_table(input: &ReportInput) -> Table {
    let mut t = Table::new(
        "The samples' DAF and DAF_N per class and location (mean, sd, min, max)",
        &[
            "class",
            "location",
            "n",
            "DAF mean",
            "DAF sd",
            "DAF min",
            "DAF max",
            "DAF_N mean",
            "DAF_N sd",
            "DAF_N min",
            "DAF_N max",
        ],
    );
    let sc = input.scenario;
    for c in &sc.study.classes {
        for &f in &sc.output.locations {
            let g = |m| input.analysis.summary(c, f, m);
            let (Some(a), Some(n)) = (g(Measure::Daf), g(Measure::DafN)) else { continue };
            t.row(vec![
                c.clone(),
                fraction_label(f),
                a.n.to_string(),
                num(a.mean, 4),
                num(a.sd, 4),
                num(a.min, 4),
                num(a.max, 4),
                num(n.mean, 4),
                num(n.sd, 4),
                num(n.min, 4),
                num(n.max, 4),
            ]);
        }
    }
    t
}

fn totals_table(input: &ReportInput) -> Table {
    let mut t = Table::new(
        "Traffic and contact per class",
        &[
            "class",
            "samples",
            "mean vehicles per sample",
            "heaviest GVW (kN)",
            "contact-loss events",
            "samples with contact loss",
        ],
    );
    for c in &input.analysis.totals {
        t.row(vec![
            c.class.clone(),
            c.samples.to_string(),
            num(c.mean_vehicles, 2),
            num(c.heaviest_gvw_kn, 1),
            c.contact_losses.to_string(),
            c.samples_with_contact_loss.to_string(),
        ]);
    }
    t.with_note("A contact-loss event is a wheel whose force on the deck would have become a pull (docs/vehicles.md says how it is treated).")
}

fn diagnostics_table(input: &ReportInput) -> Table {
    let mut t = Table::new(
        "MCMC diagnostics of every fit",
        &[
            "class",
            "location",
            "measure",
            "u0",
            "n_u",
            "R̂ σ",
            "R̂ ξ",
            "ESS σ",
            "ESS ξ",
            "accept σ",
            "accept ξ",
            "warnings",
        ],
    );
    for f in &input.analysis.fits {
        let head = vec![f.class.clone(), fraction_label(f.fraction), f.measure.label().to_string()];
        let mut row = head;
        match f.summary() {
            None => {
                row.push("skipped".to_string());
                row.extend(std::iter::repeat_n(String::new(), 7));
                row.push(f.skipped().unwrap_or("").to_string());
            }
            Some(s) => row.extend([
                num(s.threshold, 4),
                s.n_exceed.to_string(),
                num(s.rhat[0], 4),
                num(s.rhat[1], 4),
                num(s.ess[0], 0),
                num(s.ess[1], 0),
                num(s.acceptance[0], 2),
                num(s.acceptance[1], 2),
                s.warnings.join("; "),
            ]),
        }
        t.row(row);
    }
    t.with_note("R̂: rank-normalised split-R̂; ESS: bulk effective sample size (Vehtari et al. 2021). A warning is raised when R̂ > 1.01 or ESS < 400.")
}

fn paper_table1(input: &ReportInput, m: Measure, mid: f64) -> Table {
    let mut t = Table::new(
        format!("Paper's Table 1 beside ours ({} at {})", m.label(), fraction_label(mid)),
        &[
            "class",
            "T",
            "paper GPD mean [95 %]",
            "ours GPD mean [95 %]",
            "paper GEV mean [95 %]",
            "ours GEV mean [95 %]",
        ],
    );
    for (c, period, p) in paper::TABLE1 {
        let ours = fig::fit_at(&input.analysis.fits, c, mid, m)
            .and_then(|s| s.return_levels.iter().find(|l| l.period == period));
        let fmt = |v: [f64; 3]| format!("{} [{}, {}]", num(v[0], 3), num(v[1], 3), num(v[2], 3));
        t.row(vec![
            c.into(),
            num(period, 0),
            fmt([p[0], p[1], p[2]]),
            ours.as_ref().map_or("–".into(), |l| fmt(l.gpd)),
            fmt([p[3], p[4], p[5]]),
            ours.as_ref().map_or("–".into(), |l| fmt(l.gev)),
        ]);
    }
    let stats: Vec<String> = paper::SAMPLE_STATS
        .iter()
        .map(|(c, mean, min, max)| {
            let (a, b, d) = sample_stats(input, c, mid, m);
            format!("{c}: paper {mean}/{min}/{max}, ours {}/{}/{}", num(a, 3), num(b, 3), num(d, 3))
        })
        .collect();
    t.with_note(format!("Samples' own mean/min/max — {}.", stats.join("; ")))
}

fn paper_table2(input: &ReportInput, m: Measure, mid: f64) -> Table {
    let mut t = Table::new(
        "Paper's Table 2 beside ours (paper / ours)",
        &["class", "u0", "σ", "ξ", "GPD upper bound", "GEV μ", "GEV σ", "GEV upper bound"],
    );
    for (c, p) in paper::TABLE2 {
        let s = fig::fit_at(&input.analysis.fits, c, mid, m);
        let pair = |pv: f64, ov: Option<f64>, d: usize| format!("{} / {}", num(pv, d), opt(ov, d));
        t.row(vec![
            c.into(),
            pair(p[0], s.as_ref().map(|s| s.threshold), 4),
            pair(p[1], s.as_ref().map(|s| s.sigma), 4),
            pair(p[2], s.as_ref().map(|s| s.xi), 4),
            pair(p[3], s.as_ref().and_then(|s| s.upper_bound_gpd), 3),
            pair(p[4], s.as_ref().map(|s| s.gev[0]), 4),
            pair(p[5], s.as_ref().map(|s| s.gev[1]), 4),
            pair(p[6], s.as_ref().and_then(|s| s.upper_bound_gev), 3),
        ]);
    }
    t
}

fn paper_table4(input: &ReportInput, m: Measure, t50: f64) -> Table {
    let mut t = Table::new(
        "Paper's Table 4 beside ours: mean 50-period level along the span (paper / ours)",
        &["location", "A", "B", "C"],
    );
    for (f, p) in paper::TABLE4 {
        let mut row = vec![fraction_label(f)];
        for (k, c) in ["A", "B", "C"].iter().enumerate() {
            let ours = fig::fit_at(&input.analysis.fits, c, f, m)
                .and_then(|s| s.return_levels.iter().find(|l| l.period == t50).map(|l| l.gpd[0]));
            row.push(format!("{} / {}", num(p[k], 3), opt(ours, 3)));
        }
        t.row(row);
    }
    t
}

const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#111;line-height:1.45}\
table{border-collapse:collapse;margin:1em 0;font-size:13px}caption{font-weight:600;text-align:left;padding:0.3em 0}\
th,td{border-top:1px solid #bbb;border-bottom:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#f3f3f3}\
td:first-child,th:first-child{text-align:left}.note{font-size:12px;color:#444;max-width:60em}\
figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}pre{background:#f7f7f7;padding:1em;overflow-x:auto;font-size:12px}";

pub(crate) fn to_html(blocks: &[Block]) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>daf study report</title>\n",
    );
    s.push_str(&format!("<style>{STYLE}</style>\n</head>\n<body>\n"));
    let mut first = true;
    for b in blocks {
        match b {
            Block::Heading(h) => {
                s.push_str(&if first {
                    format!("<h1>{}</h1>\n", escape(h))
                } else {
                    format!("<h2>{}</h2>\n", escape(h))
                });
                first = false;
            }
            Block::Text(t) => s.push_str(&format!("<p>{}</p>\n", inline_code(t))),
            Block::Table(t) => s.push_str(&t.to_html()),
            Block::Figure { caption, svg } => s.push_str(&format!(
                "<figure aria-label=\"{}\">\n{svg}\n<figcaption class=\"note\">Data: \
                 <a href=\"{FIGURE_DIR}/{f}\">{FIGURE_DIR}/{f}</a></figcaption>\n</figure>\n",
                escape(caption),
                f = figure_file(caption)
            )),
            // `escape` folds line breaks (right for SVG text); a scenario keeps its lines.
            Block::Pre(p) => s.push_str(&format!(
                "<pre>{}</pre>\n",
                p.lines().map(escape).collect::<Vec<_>>().join("\n")
            )),
        }
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// Escape `t` for HTML, turning Markdown's `code` spans into `<code>` elements.
fn inline_code(t: &str) -> String {
    t.split('`')
        .enumerate()
        .map(
            |(i, part)| {
                if i % 2 == 1 { format!("<code>{}</code>", escape(part)) } else { escape(part) }
            },
        )
        .collect()
}

pub(crate) fn to_markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    let mut first = true;
    for b in blocks {
        match b {
            Block::Heading(h) => {
                s.push_str(&if first { format!("# {h}\n\n") } else { format!("## {h}\n\n") });
                first = false;
            }
            Block::Text(t) => s.push_str(&format!("{t}\n\n")),
            Block::Table(t) => s.push_str(&t.to_markdown()),
            Block::Figure { caption, .. } => s.push_str(&format!(
                "*{caption}: see report.html; data in {FIGURE_DIR}/{}.*\n\n",
                figure_file(caption)
            )),
            Block::Pre(p) => s.push_str(&format!("```toml\n{p}```\n\n")),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use daf_study::analysis::analyse;
    use daf_study::physics::StudyContext;
    use daf_study::samples::SampleRow;

    /// A default-physics study of 200 synthetic samples per class at midspan (GPD tails of the
    /// paper's shape, larger for rougher classes), so the fits are made and every table filled.
    fn input_parts() -> (StudyContext, Analysis) {
        input_at(0.5)
    }

    /// As [`input_parts`], with the one output location at `fraction`.
    fn input_at(fraction: f64) -> (StudyContext, Analysis) {
        let mut sc = Scenario::default();
        sc.study.examples = 0;
        sc.output.locations = vec![fraction];
        synthetic(sc)
    }

    /// Synthetic samples (see [`input_parts`]) at every location of `sc`, analysed with short
    /// chains.
    fn synthetic(mut sc: Scenario) -> (StudyContext, Analysis) {
        sc.fit.iterations = 3000;
        sc.fit.burn_in = 1000;
        let ctx = StudyContext::new(sc).unwrap();
        let mut rows = Vec::new();
        let locations = ctx.scenario.output.locations.clone();
        for (k, c) in ["A", "B", "C"].iter().enumerate() {
            for (i, &fraction) in (0..200).flat_map(|i| locations.iter().map(move |f| (i, f))) {
                // Larger towards midspan, so that the spanwise figures have a shape.
                let shape = 1.0 - 0.3 * (fraction - 0.5f64).abs();
                let p = ((i * 37) % 200) as f64 / 200.0 + 0.0025;
                let base = 1.1 + 0.2 * k as f64;
                let x = base * shape + 0.05 * (1 + k) as f64 / -0.35 * ((1.0 - p).powf(0.35) - 1.0);
                rows.push(SampleRow {
                    class: c.to_string(),
                    sample: i,
                    fraction,
                    x_m: 30.0 * fraction,
                    girder: None,
                    governing: true,
                    d_max_m: x * 1e-3,
                    s_max_m: 1e-3,
                    dd_max_m: (x - 1.0) * 1e-3,
                    daf: x,
                    daf_n: x + 0.02,
                    vehicles: 4,
                    max_on_span: 2,
                    heaviest_gvw_kn: 400.0,
                    heaviest_lane: 0,
                    contact_losses: i as u64 % 3,
                });
            }
        }
        let an = analyse(&ctx, rows).unwrap();
        (ctx, an)
    }

    #[test]
    fn report_is_self_contained_and_carries_the_tables() {
        let (ctx, an) = input_parts();
        assert!(an.fits.iter().all(|f| f.summary().is_some()), "every synthetic fit is made");
        let input = ReportInput {
            scenario: &ctx.scenario,
            analysis: &an,
            frequencies_hz: &ctx.frequencies(),
            paper_case: ctx.scenario.is_paper_case(),
        };
        let r = render(&input);
        let again = render(&input);
        assert!(r.html == again.html && r.markdown == again.markdown, "deterministic");
        // Nothing loaded from the network; every inline SVG well formed.
        // (The SVG namespace URI is a name, not a load.)
        let html = r.html.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
        for bad in ["<script", "src=", "<link", "http://", "https://", "url(http"] {
            assert!(!html.contains(bad), "report.html contains {bad}");
        }
        let mut n_svg = 0;
        let mut rest = r.html.as_str();
        while let Some(a) = rest.find("<svg") {
            let b = rest[a..].find("</svg>").expect("closed svg") + a + 6;
            crate::svg::well_formed(&rest[a..b]).unwrap();
            n_svg += 1;
            rest = &rest[b..];
        }
        // Figs. 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17.
        assert_eq!(n_svg, 11);
        for t in [
            "Table 1",
            "Table 2",
            "Table 3",
            "Table 4",
            "Table 1 beside ours",
            "MCMC diagnostics",
            "AASHTO",
            "JTG",
        ] {
            assert!(r.html.contains(t) && r.markdown.contains(t), "{t}");
        }
        // The Markdown and the HTML carry the same numbers: the first Table 1 row of class A.
        let s = fig::fit_at(&an.fits, "A", 0.5, Measure::Daf).unwrap();
        let cell = num(s.return_levels[0].gpd[0], 3);
        assert!(r.markdown.contains(&format!("| A | 25 | {cell} |")), "{cell}");
        assert!(r.html.contains(&format!("<td>A</td><td>25</td><td>{cell}</td>")));
        // The scenario is shown in full.
        assert!(r.markdown.contains("[fit]") && r.html.contains("[simulation]"));
    }

    fn render_of(ctx: &StudyContext, an: &Analysis) -> Rendered {
        render(&ReportInput {
            scenario: &ctx.scenario,
            analysis: an,
            frequencies_hz: &ctx.frequencies(),
            paper_case: ctx.scenario.is_paper_case(),
        })
    }

    /// Table 2 gives the posterior upper bound as median [2.5 %, 97.5 %], the cells the fit's own
    /// (these synthetic tails have ξ ≈ −0.35, so P(ξ < 0) ≈ 1 and all three exist).
    #[test]
    fn table2_gives_the_posterior_median_bound() {
        let (ctx, an) = input_parts();
        let md = render_of(&ctx, &an).markdown;
        let s = fig::fit_at(&an.fits, "B", 0.5, Measure::Daf).unwrap();
        let [Some(m), Some(lo), Some(hi)] = s.upper_bound_posterior else {
            panic!("bound missing: {:?} at P(ξ<0) = {}", s.upper_bound_posterior, s.p_xi_negative)
        };
        assert!(lo < m && m < hi, "{lo} {m} {hi}");
        let cell = format!("{} [{}, {}]", num(m, 3), num(lo, 3), num(hi, 3));
        assert!(md.contains(&cell), "{cell}");
        assert!(md.contains("upper bound (post. median [95 %])"));
        assert_eq!(posterior_bound([Some(1.5), Some(1.4), None]), "1.500 [1.400, ∞]");
        assert_eq!(posterior_bound([None, None, None]), "–");
    }

    /// The paper's midspan Tables 1 and 2 are set beside ours only when 0.5 is an output location:
    /// at 1/4 L they would compare different things.
    #[test]
    fn paper_midspan_tables_need_midspan() {
        let (ctx, an) = input_at(0.25);
        assert!(ctx.scenario.is_paper_case());
        let md = render_of(&ctx, &an).markdown;
        assert!(!md.contains("Paper's Table 1") && !md.contains("Paper's Table 2"));
        assert!(md.contains("not among this run's `output.locations`"));
        // The paper's Table 4 is along the span: still shown, for T = 50.
        assert!(md.contains("Paper's Table 4"));
        let (ctx, an) = input_parts();
        let md = render_of(&ctx, &an).markdown;
        assert!(md.contains("Paper's Table 1") && md.contains("Paper's Table 2"));
        // The paper's JTG remark is made on the paper's case.
        assert!(md.contains("the paper's 1.36 implies f1"));
    }

    /// CSA S6 uses the most common axle count of the traffic mix when `codes.csa_axles` is absent
    /// (the default mix: truck_5, 40.5 % → 5 axles → 1.25), and the key when given.
    #[test]
    fn csa_axles_come_from_the_mix_or_the_key() {
        let (ctx, an) = input_parts();
        let csa = an.codes.iter().find(|c| c.code.contains("CSA")).unwrap();
        assert_eq!(csa.factor, 1.25);
        assert!(csa.rule.contains("5 axle(s)") && csa.rule.contains("40.5 %"), "{}", csa.rule);
        let mut sc = ctx.scenario.clone();
        sc.codes.csa_axles = Some(2);
        let ctx2 = StudyContext::new(sc).unwrap();
        let (n, source) = daf_study::analysis::csa_axles(&ctx2);
        assert_eq!((n, source.as_str()), (2, "codes.csa_axles"));
    }

    /// Every figure of a report of the default scenario (its seven locations, both measures,
    /// one example history per class): no legend covers a data mark, no figure is wider than
    /// the page (so text stays 11 px in a 1 400 px window), every figure's data comes as CSV;
    /// the tables have unique numbers and the scenario keeps its lines.
    #[test]
    fn default_report_figures_hide_nothing() {
        let mut sc = Scenario::default();
        sc.study.examples = 1;
        let (ctx, an) = synthetic(sc);
        let input = ReportInput {
            scenario: &ctx.scenario,
            analysis: &an,
            frequencies_hz: &ctx.frequencies(),
            paper_case: ctx.scenario.is_paper_case(),
        };
        let r = render(&input);
        assert_eq!(r.audit.figures.len(), 11, "Figs. 7–17");
        assert!(STYLE.contains(&format!("max-width:{}px", crate::svg::MAX_WIDTH)));
        let mut legends = 0;
        for (k, fig) in r.audit.figures.iter().enumerate() {
            assert!(
                fig.width <= crate::svg::MAX_WIDTH,
                "figure {k} is {} px wide: its 11 px text would shrink",
                fig.width
            );
            assert!(!fig.panels.is_empty());
            for p in &fig.panels {
                assert_eq!(
                    p.covered_marks, 0,
                    "figure {k}, panel `{}`: legend covers data",
                    p.title
                );
                if p.legend.is_some_and(|_| p.legend_inside) {
                    assert!(p.marks > 0);
                }
                legends += usize::from(p.legend.is_some());
            }
        }
        assert!(legends > 20, "the check saw {legends} legends");
        assert_eq!(r.figures.len(), 11);
        for f in &r.figures {
            let mut lines = f.csv.lines();
            assert_eq!(lines.next(), Some(crate::svg::CSV_HEADER));
            assert!(lines.count() > 5, "{}: no data", f.name);
            assert!(r.html.contains(&format!("figures/{}", f.name)), "{} not linked", f.name);
        }
        let names: std::collections::BTreeSet<_> = r.figures.iter().map(|f| &f.name).collect();
        assert_eq!(names.len(), 11, "figure files are named uniquely");
        // Table numbers: "Table N…" at the start of a caption, each once.
        let mut numbers = Vec::new();
        for line in r.markdown.lines().filter(|l| l.starts_with("**Table ")) {
            numbers.push(line.trim_start_matches("**").split(' ').nth(1).unwrap().to_string());
        }
        let unique: std::collections::BTreeSet<_> = numbers.iter().collect();
        assert_eq!(unique.len(), numbers.len(), "table numbers repeat: {numbers:?}");
        assert!(numbers.contains(&"1a".to_string()) && numbers.contains(&"2b".to_string()));
        // The scenario block keeps its line breaks.
        let pre = r.html.split("<pre>").nth(1).unwrap().split("</pre>").next().unwrap();
        assert!(pre.lines().count() > 20 && pre.contains("\n\n[bridge]\n"), "{pre}");
    }
}
