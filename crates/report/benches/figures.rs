//! Speed of the fit figures and of the SVG writer.
//!
//! `cargo bench -p daf-report --bench figures`

use daf_evt::{PotFit, PotOptions, ThresholdSpec, fit_pot, gpd};
use daf_report::fit_figures;
use daf_report::svg::{Chart, Series};

fn main() {
    divan::main();
}

/// A default fit (4 chains × 20 000 iterations, 5000 burn-in: 60 000 kept draws) of 200 values
/// whose top 40 follow a GPD: the size of one class × location of the study.
fn study_sized_fit() -> PotFit {
    let mut data: Vec<f64> = (0..160).map(|i| 1.0 + 0.2 * (i as f64 + 0.5) / 160.0).collect();
    data.extend((0..40).map(|i| 1.2 + gpd::quantile((i as f64 + 0.5) / 40.0, 0.1, -0.1)));
    let opts = PotOptions::default().threshold(ThresholdSpec::Value(1.2));
    fit_pot(&data, &opts).expect("fit")
}

/// All seven files of `daf fit --out` from one fit.
#[divan::bench]
fn all_fit_figures(bencher: divan::Bencher) {
    let fit = study_sized_fit();
    bencher.bench(|| fit_figures::figures(divan::black_box(&fit), "DAF (–)"));
}

/// One 80 000-point line (a trace) to SVG, including the pixel-resolution reduction.
#[divan::bench]
fn long_line_to_svg(bencher: divan::Bencher) {
    let x: Vec<f64> = (0..80_000).map(f64::from).collect();
    let y: Vec<f64> = x.iter().map(|v| (v * 0.37).sin()).collect();
    bencher.bench(|| Chart::new().add(Series::line(&x, &y)).to_svg());
}
