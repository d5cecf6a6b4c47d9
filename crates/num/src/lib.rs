//! `daf-num`: the few numerical routines that both `daf-sim` and `daf-evt` need, written once.
//!
//! It sits under both crates and depends on nothing, so the architecture's one-way arrows hold
//! (`daf-sim` and `daf-evt` still never import each other). It holds:
//!
//! - [`normal`]: the standard normal cdf, density and quantile (accurate, and the cheap
//!   approximations the sampler and the fleet use);
//! - [`Newmark`]: the constants of Newmark's average-acceleration rule;
//! - [`dense`]: small dense Cholesky factorisations.
//!
//! ```
//! use daf_num::{Newmark, normal_cdf, normal_quantile};
//!
//! // Φ⁻¹(0.975) = 1.959963984540054 (tables), and Φ undoes it.
//! let z = normal_quantile(0.975);
//! assert!((z - 1.959963984540054).abs() < 1e-14);
//! assert!((normal_cdf(z) - 0.975).abs() < 1e-15);
//!
//! // Newmark's rule for dt = 1 ms: 4/dt², 2/dt, 4/dt.
//! let rule = Newmark::new(1e-3);
//! assert_eq!((rule.c0, rule.c1, rule.c2), (4e6, 2e3, 4e3));
//! ```

pub mod dense;
pub mod newmark;
pub mod normal;

pub use dense::{cholesky, cholesky_psd, cholesky_row_major};
pub use newmark::Newmark;
pub use normal::{
    erf, erfc, normal_cdf, normal_cdf_approx, normal_pdf, normal_quantile, normal_quantile_approx,
};
