//! Where the data marks of a chart fall on the page, so that nothing drawn over the plot area
//! (the legend box, with the labels of the reference lines in it) covers one: the legend goes to
//! the first corner free of marks, or outside the plot when no corner is.
//!
//! [`audit`] records, for every panel drawn while it runs, the legend's box, how many marks it
//! covers, the size of each SVG document, and the data of every series — what the report's
//! geometry test checks and what the report writes beside itself as CSV.

use std::cell::RefCell;
use std::fmt::Write as _;

use super::render::Frame;
use super::{Chart, Kind, LegendPos};

/// A box in panel pixels: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left edge, px.
    pub x: f64,
    /// Top edge, px.
    pub y: f64,
    /// Width, px.
    pub w: f64,
    /// Height, px.
    pub h: f64,
}

impl Rect {
    /// Whether `(px, py)` lies inside the box grown by `margin` on every side.
    pub fn contains(&self, (px, py): (f64, f64), margin: f64) -> bool {
        px >= self.x - margin
            && px <= self.x + self.w + margin
            && py >= self.y - margin
            && py <= self.y + self.h + margin
    }
}

/// Spacing of the points sampled along lines and across filled areas, px.
const STEP: f64 = 3.0;
/// Clearance kept between the legend box and the nearest mark, px.
pub(super) const CLEARANCE: f64 = 2.0;

/// Points (panel px) covering every data mark of `c` inside the plot area: the vertices of lines
/// and markers, points every few px along line segments and reference lines, and a grid over
/// bands, bars and histogram bins.
pub(super) fn mark_points(f: &Frame, c: &Chart) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    let nbars = c.series.iter().filter(|s| matches!(s.kind, Kind::Bars { .. })).count();
    let mut bar_index = 0;
    for s in &c.series {
        match &s.kind {
            Kind::Line { x, y } | Kind::Step { x, y } => {
                let step = matches!(s.kind, Kind::Step { .. });
                let p: Vec<Option<(f64, f64)>> =
                    x.iter().zip(y).map(|(&a, &b)| f.point(a, b)).collect();
                for w in p.windows(2) {
                    if let [Some(a), Some(b)] = *w {
                        if step {
                            segment(&mut pts, a, (b.0, a.1));
                            segment(&mut pts, (b.0, a.1), b);
                        } else {
                            segment(&mut pts, a, b);
                        }
                    }
                }
                pts.extend(p.iter().flatten());
            }
            Kind::Scatter { x, y } => {
                let r = s.marker_size;
                for (&a, &b) in x.iter().zip(y) {
                    if let Some((px, py)) = f.point(a, b) {
                        pts.extend([
                            (px, py),
                            (px - r, py),
                            (px + r, py),
                            (px, py - r),
                            (px, py + r),
                        ]);
                    }
                }
            }
            Kind::Band { x, lo, hi } | Kind::ErrorBars { x, lo, hi } => {
                let band = matches!(s.kind, Kind::Band { .. });
                let cols: Vec<Option<(f64, f64, f64)>> = x
                    .iter()
                    .zip(lo)
                    .zip(hi)
                    .map(|((&a, &l), &h)| Some((f.px_x(a)?, f.px_y(l)?, f.px_y(h)?)))
                    .collect();
                for c in cols.iter().flatten() {
                    column(&mut pts, c.0, c.1, c.2);
                }
                if band {
                    // Between two columns the band is a trapezoid: sample columns across it.
                    for w in cols.windows(2) {
                        if let [Some(a), Some(b)] = *w {
                            let n = ((b.0 - a.0).abs() / STEP).ceil().max(1.0) as usize;
                            for k in 1..n {
                                let t = k as f64 / n as f64;
                                let lerp = |u: f64, v: f64| u + t * (v - u);
                                column(&mut pts, lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2));
                            }
                        }
                    }
                }
            }
            Kind::Hist { edges, heights } => {
                let base = f.base_y();
                for (e, &v) in edges.windows(2).zip(heights) {
                    if let (Some(x0), Some(x1), Some(y)) = (f.px_x(e[0]), f.px_x(e[1]), f.px_y(v)) {
                        area(&mut pts, x0, x1, y, base);
                    }
                }
            }
            Kind::Bars { values, lo, hi } => {
                let bw = 0.8 / nbars.max(1) as f64;
                let base = f.base_y();
                for (i, &v) in values.iter().enumerate() {
                    let cx = i as f64 - 0.4 + (bar_index as f64 + 0.5) * bw;
                    if let (Some(x0), Some(x1), Some(y)) =
                        (f.px_x(cx - bw / 2.0), f.px_x(cx + bw / 2.0), f.px_y(v))
                    {
                        area(&mut pts, x0, x1, y, base);
                        if let (Some(l), Some(h)) =
                            (lo.get(i).and_then(|&l| f.px_y(l)), hi.get(i).and_then(|&h| f.px_y(h)))
                        {
                            column(&mut pts, (x0 + x1) / 2.0, l, h);
                        }
                    }
                }
                bar_index += 1;
            }
        }
    }
    // Reference lines (thresholds, bounds) are marks too: a legend must not cut them.
    for r in &c.refs {
        if r.vertical {
            if let Some(x) = f.px_x(r.at) {
                column(&mut pts, x, f.top, f.top + f.h);
            }
        } else if let Some(y) = f.px_y(r.at) {
            segment(&mut pts, (f.left, y), (f.left + f.w, y));
        }
    }
    let inside = |p: &(f64, f64)| {
        p.0.is_finite()
            && p.1.is_finite()
            && p.0 >= f.left
            && p.0 <= f.left + f.w
            && p.1 >= f.top
            && p.1 <= f.top + f.h
    };
    pts.retain(inside);
    pts
}

fn segment(pts: &mut Vec<(f64, f64)>, a: (f64, f64), b: (f64, f64)) {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if !len.is_finite() {
        return;
    }
    // Long off-scale segments are clipped by the frame; cap the count so they cost little.
    let n = (len / STEP).ceil().clamp(1.0, 2000.0) as usize;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        pts.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
    }
}

fn column(pts: &mut Vec<(f64, f64)>, x: f64, y0: f64, y1: f64) {
    segment(pts, (x, y0), (x, y1));
}

fn area(pts: &mut Vec<(f64, f64)>, x0: f64, x1: f64, y0: f64, y1: f64) {
    let (xa, xb) = (x0.min(x1), x0.max(x1));
    let n = ((xb - xa) / STEP).ceil().clamp(1.0, 400.0) as usize;
    for k in 0..=n {
        column(pts, xa + (xb - xa) * k as f64 / n as f64, y0, y1);
    }
}

/// The legend box at `pos` for a plot area `f` and a box of `size`.
pub(super) fn legend_rect(f: &Frame, pos: LegendPos, size: (f64, f64)) -> Rect {
    let (bw, bh) = size;
    let inset = 6.0;
    let x = match pos {
        LegendPos::TopLeft | LegendPos::BottomLeft => f.left + inset,
        LegendPos::Right => f.left + f.w + super::legend::LEGEND_GAP,
        _ => f.left + f.w - inset - bw,
    };
    let y = match pos {
        LegendPos::BottomLeft | LegendPos::BottomRight => f.top + f.h - inset - bh,
        _ => f.top + inset,
    };
    Rect { x, y, w: bw, h: bh }
}

/// Marks of `pts` inside `r` (with the clearance).
pub(super) fn covered(r: &Rect, pts: &[(f64, f64)]) -> usize {
    pts.iter().filter(|p| r.contains(**p, CLEARANCE)).count()
}

/// The first inside corner, starting with `wanted`, where a legend of `size` covers no mark;
/// `None` when every corner covers one (the legend then goes outside, to the right).
pub(super) fn free_corner(
    f: &Frame,
    wanted: LegendPos,
    size: (f64, f64),
    pts: &[(f64, f64)],
) -> Option<LegendPos> {
    let corners =
        [LegendPos::TopRight, LegendPos::TopLeft, LegendPos::BottomRight, LegendPos::BottomLeft];
    std::iter::once(wanted)
        .chain(corners)
        .filter(|p| corners.contains(p))
        .find(|&p| covered(&legend_rect(f, p, size), pts) == 0)
}

/// One series' data as a figure's CSV holds it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeriesData {
    /// Legend label (empty when unlabelled).
    pub label: String,
    /// `line`, `step`, `scatter`, `band`, `histogram`, `bars` or `error_bars`.
    pub kind: &'static str,
    /// x (a bin's left edge; a bar's category index).
    pub x: Vec<f64>,
    /// A bin's right edge (histograms only).
    pub x_hi: Vec<f64>,
    /// Category names of bars.
    pub category: Vec<String>,
    /// y (a bin's height, a bar's value).
    pub y: Vec<f64>,
    /// Lower end of a band or whisker.
    pub y_lo: Vec<f64>,
    /// Upper end of a band or whisker.
    pub y_hi: Vec<f64>,
}

/// What [`audit`] records of one panel.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelAudit {
    /// The panel's title (with its "(a)" label in a grid).
    pub title: String,
    /// The x axis title (quantity and unit).
    pub x_label: String,
    /// The y axis title.
    pub y_label: String,
    /// The legend box drawn over or beside the plot (panel px), if any.
    pub legend: Option<Rect>,
    /// Whether the legend box lies inside the plot area.
    pub legend_inside: bool,
    /// Data marks the legend box covers (must be 0).
    pub covered_marks: usize,
    /// Data marks sampled in the plot area.
    pub marks: usize,
    /// The series' data.
    pub data: Vec<SeriesData>,
}

/// One SVG document (a chart or a grid) made while [`audit`] ran.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FigureAudit {
    /// Width of the document, px.
    pub width: f64,
    /// Height of the document, px.
    pub height: f64,
    /// Its panels, in order.
    pub panels: Vec<PanelAudit>,
}

/// What [`audit`] records while it runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Audit {
    /// Every SVG document made, in order, with its panels.
    pub figures: Vec<FigureAudit>,
}

thread_local! {
    static AUDIT: RefCell<Option<Audit>> = const { RefCell::new(None) };
}

/// Run `f` and return what it drew: every chart and grid made in it (on this thread), one
/// [`FigureAudit`] per SVG document. Audits nest: the outer one also gets the inner's figures.
pub fn audit<R>(f: impl FnOnce() -> R) -> (R, Audit) {
    let outer = AUDIT.with(|a| a.borrow_mut().replace(Audit::default()));
    let r = f();
    let mine = AUDIT.with(|a| std::mem::replace(&mut *a.borrow_mut(), outer));
    let mine = mine.unwrap_or_default();
    AUDIT.with(|a| {
        if let Some(o) = a.borrow_mut().as_mut() {
            o.figures.extend(mine.figures.iter().cloned());
        }
    });
    (r, mine)
}

pub(super) fn record_panel(p: impl FnOnce() -> PanelAudit) {
    AUDIT.with(|a| {
        if let Some(a) = a.borrow_mut().as_mut() {
            let panel = p();
            match a.figures.last_mut() {
                Some(fig) => fig.panels.push(panel),
                None => a.figures.push(FigureAudit { panels: vec![panel], ..Default::default() }),
            }
        }
    });
}

pub(super) fn record_document(width: f64, height: f64) {
    AUDIT.with(|a| {
        if let Some(a) = a.borrow_mut().as_mut() {
            a.figures.push(FigureAudit { width, height, panels: Vec::new() });
        }
    });
}

/// The data of `c`'s series.
pub(super) fn series_data(c: &Chart) -> Vec<SeriesData> {
    c.series
        .iter()
        .map(|s| {
            let label = s.label.clone().unwrap_or_default();
            let mut d = SeriesData { label, ..Default::default() };
            match &s.kind {
                Kind::Line { x, y } | Kind::Step { x, y } | Kind::Scatter { x, y } => {
                    d.kind = match s.kind {
                        Kind::Line { .. } => "line",
                        Kind::Step { .. } => "step",
                        _ => "scatter",
                    };
                    d.x = x.clone();
                    d.y = y.clone();
                }
                Kind::Band { x, lo, hi } | Kind::ErrorBars { x, lo, hi } => {
                    d.kind =
                        if matches!(s.kind, Kind::Band { .. }) { "band" } else { "error_bars" };
                    d.x = x.clone();
                    d.y_lo = lo.clone();
                    d.y_hi = hi.clone();
                }
                Kind::Hist { edges, heights } => {
                    d.kind = "histogram";
                    d.x = edges.iter().take(heights.len()).copied().collect();
                    d.x_hi = edges.iter().skip(1).take(heights.len()).copied().collect();
                    d.y = heights.clone();
                }
                Kind::Bars { values, lo, hi } => {
                    d.kind = "bars";
                    d.x = (0..values.len()).map(|i| i as f64).collect();
                    d.category = (0..values.len())
                        .map(|i| c.x.categories.get(i).cloned().unwrap_or_default())
                        .collect();
                    d.y = values.clone();
                    d.y_lo = lo.clone();
                    d.y_hi = hi.clone();
                }
            }
            d
        })
        .collect()
}

/// The header of a figure's data CSV.
pub const CSV_HEADER: &str =
    "panel,panel_title,x_quantity,y_quantity,series,kind,x,x_hi,category,y,y_lo,y_hi";

impl FigureAudit {
    /// The data of every panel as one CSV table (long form, one row per point; the quantities
    /// and units are the axis titles). Floats keep their round-trip form.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(CSV_HEADER);
        s.push('\n');
        let q = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
        // The columns that repeat on every row of a series, formatted once per series: the
        // trace figures hold hundreds of thousands of rows.
        fn num(s: &mut String, v: Option<&f64>) {
            if let Some(v) = v {
                let _ = write!(s, "{v}");
            }
        }
        for (k, p) in self.panels.iter().enumerate() {
            let panel = format!("{},{},{},{}", k + 1, q(&p.title), q(&p.x_label), q(&p.y_label));
            for d in &p.data {
                let prefix = format!("{panel},{},{},", q(&d.label), d.kind);
                let n = d.x.len().max(d.y.len()).max(d.y_lo.len());
                s.reserve(n * (prefix.len() + 48));
                for i in 0..n {
                    s.push_str(&prefix);
                    num(&mut s, d.x.get(i));
                    s.push(',');
                    num(&mut s, d.x_hi.get(i));
                    s.push(',');
                    if let Some(c) = d.category.get(i) {
                        s.push_str(&q(c));
                    }
                    s.push(',');
                    num(&mut s, d.y.get(i));
                    s.push(',');
                    num(&mut s, d.y_lo.get(i));
                    s.push(',');
                    num(&mut s, d.y_hi.get(i));
                    s.push('\n');
                }
            }
        }
        s
    }
}
