//! Writes one of every chart kind and every fit figure to a directory, for looking at them.
//!
//! `cargo run -p daf-report --example svg_gallery -- OUT_DIR` (default `target/svg_gallery`)

use std::path::PathBuf;

use daf_evt::{McmcOptions, PotOptions, ThresholdSpec, fit_pot, gpd};
use daf_report::fit_figures;
use daf_report::svg::{Bins, Chart, Color, Dash, Grid, HistScale, LegendPos, Marker, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/svg_gallery".into()));
    std::fs::create_dir_all(&dir)?;

    // Chart kinds.
    let t: Vec<f64> = (0..400).map(|i| f64::from(i) * 0.025).collect();
    let d: Vec<f64> = t.iter().map(|v| 0.002 * (-0.3 * v).exp() * (9.0 * v).sin()).collect();
    let lo: Vec<f64> = d.iter().map(|v| v - 0.0004).collect();
    let hi: Vec<f64> = d.iter().map(|v| v + 0.0004).collect();
    let lines = Chart::new()
        .title("Line, band, reference lines")
        .x_label("t (s)")
        .y_label("ΔD (m)")
        .add(Series::band(&t, &lo, &hi).color(Color::BLUE).label("band"))
        .add(Series::line(&t, &d).color(Color::BLUE).label("ΔD"))
        .vline(3.5, "3.5 s")
        .hline(0.0, "");
    let values: Vec<f64> =
        (0..500).map(|i| gpd::quantile((f64::from(i) + 0.5) / 500.0, 0.1, 0.1)).collect();
    let hist = Chart::new()
        .title("Histogram and scatter")
        .x_label("y (–)")
        .y_label("Probability density")
        .add(Series::histogram(&values, Bins::Auto, HistScale::Density).label("histogram"))
        .add(
            Series::scatter(&[0.1, 0.3, 0.5], &[4.0, 2.0, 1.0])
                .marker(Marker::Diamond)
                .label("points"),
        );
    let bars = Chart::new()
        .title("Grouped bars")
        .x_label("Location")
        .y_label("Mean DAF (–)")
        .x_categories(&["1/8 L", "2/8 L", "3/8 L", "4/8 L", "5/8 L", "6/8 L", "7/8 L"])
        .legend(LegendPos::Right)
        .add(Series::bars(&[1.10, 1.12, 1.13, 1.14, 1.13, 1.12, 1.11]).label("A"))
        .add(Series::bars(&[1.3, 1.33, 1.36, 1.38, 1.37, 1.35, 1.32]).label("B"))
        .add(
            Series::bars_with_errors(
                &[1.9, 2.0, 2.1, 2.2, 2.15, 2.05, 1.95],
                &[1.8, 1.9, 2.0, 2.1, 2.0, 1.9, 1.8],
                &[2.0, 2.1, 2.2, 2.3, 2.3, 2.2, 2.1],
            )
            .label("C"),
        );
    let periods = [1.0, 2.0, 5.0, 10.0, 25.0, 50.0, 100.0, 1000.0];
    let lev: Vec<f64> = periods.iter().map(|p: &f64| 1.2 + 0.1 * p.ln()).collect();
    let log = Chart::new()
        .title("Log axis, steps, dashes")
        .x_log(true)
        .x_label("Return period T (periods)")
        .y_label("Level (–)")
        .gridlines(true)
        .legend(LegendPos::TopLeft)
        .add(Series::line(&periods, &lev).marker(Marker::OpenCircle).label("line with markers"))
        .add(Series::step(&periods, &lev).dash(Dash::Dotted).label("step"));
    let grid = Grid::new(2)
        .title("svg gallery")
        .panel_labels(true)
        .add(lines)
        .add(hist)
        .add(bars)
        .add(log);
    std::fs::write(dir.join("gallery.svg"), grid.to_svg())?;
    std::fs::write(dir.join("empty.svg"), Chart::new().title("Empty").x_label("x (m)").to_svg())?;

    // Fit figures of a fit whose top 40 of 200 values follow a GPD.
    let mut data: Vec<f64> = (0..160).map(|i| 1.0 + 0.2 * (f64::from(i) + 0.5) / 160.0).collect();
    data.extend((0..40).map(|i| 1.2 + gpd::quantile((f64::from(i) + 0.5) / 40.0, 0.1, -0.1)));
    let opts = PotOptions::default()
        .threshold(ThresholdSpec::Value(1.2))
        .mcmc(McmcOptions::default().iterations(6000).burn_in(2000));
    let fit = fit_pot(&data, &opts)?;
    for (name, svg) in fit_figures::figures(&fit, "DAF (–)") {
        std::fs::write(dir.join(name), svg)?;
    }
    let rl = fit_figures::return_level_posterior_panel(&fit, &[25.0, 50.0, 100.0], true, "DAF (–)");
    std::fs::write(dir.join("return_level_posterior.svg"), rl.to_svg())?;
    println!("wrote {}", dir.display());
    Ok(())
}
