//! `daf-evt`: extreme-value statistics for any data.
//!
//! Peaks over threshold with the generalized Pareto distribution: threshold tools, maximum
//! likelihood, goodness of fit, Bayesian updating by MCMC with diagnostics, return levels, the
//! equivalent GEV and upper end points; block maxima with the GEV by the same machinery; time
//! indices and runs declustering. It knows nothing of bridges, and it never prints: warnings
//! are returned as data. The entry points are [`fit_pot`] (and [`fit_pot_series`]) and
//! [`fit_bm`], whose stages are public too ([`bm`]).

pub mod bm;
pub mod decluster;
pub mod diagnostics;
pub mod error;
pub mod gev;
pub mod gev_mle;
pub mod gof;
pub mod gpd;
pub mod jet;
pub mod levels;
pub mod mcmc;
pub mod mle;
pub(crate) mod optim;
pub mod pot;
pub mod prior;
pub mod special;
pub mod threshold;
pub mod time;

pub use bm::{
    Blocks, BmFit, BmOptions, GevPosterior, GevPrior, GevPriorSpec, GevReturnLevel, GevUpperBound,
    block_maxima, bm_upper_bound, fit_bm, gev_gof, gev_posterior, gev_return_levels,
};
pub use decluster::{DeclusterInfo, RunLength, extremal_index_intervals, runs_decluster};
pub use diagnostics::{Diagnostics, diagnose};
pub use error::{EvtError, Names, Param, Piece, PlainNames, Reason};
pub use gev_mle::{GevMle, fit_gev_mle, fit_gev_point};
pub use gof::{GofTest, QqPoint};
pub use levels::{
    GEV_FORMULA, GEV_MAP_FORMULA, GevParams, POT_FORMULA, check_period_values, check_periods,
    gev_from_gpd, gev_return_level, gev_upper_bound, gpd_upper_bound, pot_return_level,
    pot_return_level_se,
};
pub use mcmc::{Chain, McmcOptions};
pub use mle::{GpdMle, SeMethod, fit_gpd_mle, profile_ci_return_level};
pub use pot::{
    Formulas, GevLevel, MleReturnLevel, Posterior, PotData, PotFit, PotOptions, PotPosterior,
    ReturnLevel, Summary, UpperBound, fit_pot, fit_pot_series, fit_pot_with_progress, mle_warnings,
    pot_gof, pot_levels, pot_mle, pot_mle_levels, pot_posterior, pot_upper_bound, quantile_select,
    select_threshold,
};
pub use prior::{Prior, PriorSpec};
pub use threshold::{
    AutoThreshold, MrlRow, StabilityRow, ThresholdSpec, mean_residual_life, parameter_stability,
    threshold_grid,
};
