//! `daf-study`: a whole study — the scenario, seeds and shards, running samples in parallel,
//! collecting results, fitting their extremes with `daf-evt`, and merging shards.
//!
//! Data flow: [`scenario::Scenario`] → [`physics::StudyContext`] (bridge built once) →
//! [`runner::run_samples`] (rayon over class × sample, each on its own random streams) →
//! [`samples`] rows (`samples.csv`) → [`analysis::analyse`] (fits, summaries, codes, examples:
//! the one path shared by `daf run` and `daf merge`) → the report (`daf-report`).

pub mod analysis;
pub mod checkpoint;
pub mod codes;
pub mod deck;
pub mod error;
pub mod fits;
pub mod manifest;
pub mod merge;
pub mod pass;
pub mod physics;
pub mod resolution;
pub mod resumable;
pub mod runner;
pub mod samples;
pub mod scenario;
pub mod seeds;
pub mod shard;
pub mod simulation;

pub use error::StudyError;
pub use scenario::Scenario;
