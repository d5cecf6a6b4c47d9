//! End-to-end tests of the `daf` binary: one test binary, one module per subcommand family.

mod common;
mod fit;
mod fit_bm;
mod pass;
mod roughness;
mod runs;
mod screened;
mod study;
mod traffic;
mod wim;
