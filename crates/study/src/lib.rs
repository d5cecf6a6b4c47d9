//! `daf-study`: a whole study — the scenario, seeds and shards, running samples in parallel,
//! collecting results, fitting their extremes with `daf-evt`, and merging shards.
//!
//! Data flow: [`scenario::Scenario`] → [`physics::StudyContext`] (bridge built once) →
//! [`runner::run_samples`] (rayon over class × sample, each on its own random streams) →
//! [`samples`] rows (`samples.csv`) → [`analysis::analyse`] (fits, summaries, codes, examples:
//! the one path shared by `daf run` and `daf merge`) → the report (`daf-report`).
//!
//! The entry points are re-exported here: [`Scenario`] (a study's TOML) with [`StudyContext`],
//! [`run_samples`] and [`analyse`]; [`PassScenario`] and [`run_pass`] for one crossing
//! (`daf pass`); [`pot_options`] and [`FitKeys`] (the engine's parameters named as the
//! scenario's `[fit]` keys). [`csv_io`] reads and writes CSV with the `csv` crate.
//!
//! One crossing from a `daf pass` scenario — Yang & Yau's (1997) beam and sprung mass, whose
//! midspan deflection is 2.407 mm — and the fit options of the default study:
//!
//! ```
//! let text = r#"
//! [bridge]
//! span = 25.0
//! elements = 20
//! youngs_modulus = 2.87e9
//! inertia = 2.9
//! mass_per_length = 2303.0
//! damping_ratio = 0.0
//!
//! [[vehicle]]
//! model = "sprung_mass"
//! mass = 5750.0
//! stiffness = 1.595e6
//! damping = 0.0
//! speed = 27.7778
//!
//! [simulation]
//! dt = 0.001
//! duration = 0.9
//! "#;
//! let pass = daf_study::PassScenario::from_toml(text)?;
//! let r = daf_study::run_pass(&pass, std::path::Path::new("."))?;
//! assert!((r.measures[0].d_max_m * 1e3 - 2.407).abs() < 0.01, "{:?}", r.measures[0]);
//!
//! let sc = daf_study::Scenario::default();
//! sc.validate()?;
//! let opts = daf_study::pot_options(&sc, 7);
//! assert_eq!((opts.mcmc.chains, opts.mcmc.seed), (sc.fit.chains, 7));
//! # Ok::<(), daf_study::StudyError>(())
//! ```

pub mod analysis;
pub mod checkpoint;
pub mod codes;
pub mod csv_io;
pub mod deck;
pub mod error;
pub mod fits;
pub mod fleet_config;
pub mod keys;
pub mod manifest;
pub mod merge;
pub mod pass;
pub mod physics;
pub mod resolution;
pub mod resumable;
pub mod roughness_config;
pub mod runner;
pub mod samples;
pub mod scenario;
pub mod screen;
pub mod screen_fits;
pub mod screen_merge;
pub mod seeds;
pub mod shard;
pub mod simulation;
pub mod traffic_config;
pub mod vehicle_config;

pub use analysis::{Analysis, analyse};
pub use error::StudyError;
pub use fits::{FitKeys, pot_options};
pub use pass::{PassResult, PassScenario, run_pass};
pub use physics::StudyContext;
pub use runner::run_samples;
pub use samples::SampleRow;
pub use scenario::Scenario;
