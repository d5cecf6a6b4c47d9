//! `daf-evt`: extreme-value statistics for any data.
//!
//! Peaks over threshold with the generalized Pareto distribution: threshold tools, maximum
//! likelihood, goodness of fit, Bayesian updating by MCMC with diagnostics, return levels, the
//! equivalent GEV and upper end points; block maxima with the GEV by the same machinery; time
//! indices and runs declustering. It knows nothing of bridges, and it never prints: warnings
//! are returned as data. The entry points are [`fit_pot`] (and [`fit_pot_series`]) and
//! [`fit_bm`], whose stages are public too ([`bm`]).
//!
//! [`fit_pot`] composes public stages, so a caller can stop early: [`select_threshold`] (the
//! threshold, declustering, the exceedances: a [`PotData`]), [`pot_mle`] (with
//! [`mle_warnings`]), [`pot_gof`], [`pot_posterior`] (MCMC), [`pot_mle_levels`] or
//! [`pot_levels`], and [`pot_upper_bound`]. Options are built from `Default` with setters; errors
//! name a [`Param`], which a caller names its own way through [`Names`].
//!
//! The MLE and its return levels without MCMC, then the whole analysis:
//!
//! ```
//! use daf_evt::{McmcOptions, PotOptions, ThresholdSpec, gpd};
//!
//! // 200 values of a GPD(σ = 1, ξ = 0.1) at their plotting positions above u = 2, and 800
//! // values below it: λ_u = 0.2.
//! let above = (1..=200).map(|i| 2.0 + gpd::quantile(i as f64 / 201.0, 1.0, 0.1));
//! let below = (0..800).map(|i| 2.0 * i as f64 / 800.0);
//! let data: Vec<f64> = above.chain(below).collect();
//! let opts = PotOptions::default().threshold(ThresholdSpec::Value(2.0)).periods(vec![100.0]);
//!
//! let d = daf_evt::select_threshold(&data, None, &opts, &|_, _| {})?;
//! assert_eq!((d.exceedances.len(), d.rate), (200, 0.2));
//! let mle = daf_evt::pot_mle(&d)?;
//! assert!((mle.sigma - 1.0).abs() < 0.05 && (mle.xi - 0.1).abs() < 0.05, "{mle:?}");
//! let level = &daf_evt::pot_mle_levels(&d, &mle, &opts.periods)?[0];
//! // The true 100-period level: u + σ/ξ((Tλ_u)^ξ − 1) = 2 + 10 (20^0.1 − 1) = 5.4928.
//! assert!((level.mle - 5.4928).abs() < 0.2, "{}", level.mle);
//! assert!(level.mle_ci[0] < 5.4928 && 5.4928 < level.mle_ci[1]);
//!
//! // The same MLE and level inside the whole analysis, with its posterior.
//! let opts = opts.mcmc(McmcOptions::default().iterations(4000).burn_in(1000));
//! let fit = daf_evt::fit_pot(&data, &opts)?;
//! assert_eq!(fit.mle, mle);
//! assert_eq!(fit.return_levels[0].mle, level.mle);
//! assert!(fit.posterior.rhat_xi < 1.05);
//! # Ok::<(), daf_evt::EvtError>(())
//! ```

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
