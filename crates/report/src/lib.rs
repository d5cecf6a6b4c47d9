//! `daf-report`: SVG figures and the HTML/Markdown report of a study or a fit.

pub mod fit_figures;
mod lateral;
pub mod paper;
pub mod screened;
pub mod study;
pub mod study_figures;
mod study_fit_figures;
pub mod svg;
pub mod tables;
