//! `daf-report`: SVG figures and the HTML/Markdown report of a study or a fit.
//!
//! It draws; it computes no statistic of its own (return levels, their standard errors, the
//! prior densities and quantiles come from `daf-evt`). The entry points: [`render`] (a study's
//! report from a [`ReportInput`]), [`fit_figures::figures`] (the SVG figures of one fit, as
//! `daf fit --out` writes them), and [`svg::Chart`] for a figure of one's own.
//!
//! The figures of a peaks-over-threshold fit:
//!
//! ```
//! use daf_evt::{McmcOptions, PotOptions, ThresholdSpec, gpd};
//!
//! let data: Vec<f64> = (1..=400).map(|i| gpd::quantile(i as f64 / 401.0, 0.1, 0.05)).collect();
//! let opts = PotOptions::default()
//!     .threshold(ThresholdSpec::Quantile(0.8))
//!     .mcmc(McmcOptions::default().iterations(2000).burn_in(500));
//! let fit = daf_evt::fit_pot(&data, &opts)?;
//! let figures = daf_report::fit_figures::figures(&fit, "DAF (–)");
//! let (name, svg) = &figures[0];
//! assert_eq!(*name, "mrl.svg");
//! assert!(daf_report::svg::well_formed(svg).is_ok());
//! # Ok::<(), daf_evt::EvtError>(())
//! ```

pub mod fit_figures;
mod lateral;
pub mod paper;
pub mod screened;
pub mod study;
pub mod study_figures;
mod study_fit_figures;
pub mod svg;
pub mod tables;

pub use study::{Rendered, ReportInput, render};
