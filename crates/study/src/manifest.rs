//! `manifest.json`: what a run (or a shard) holds — version, scenario hash, seed, shard and
//! sample indices — and where its time went. Written last, so a folder without it is not a
//! finished run.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::StudyError;
use crate::runner::SampleTimings;
use crate::scenario::Scenario;
use crate::shard::Shard;

/// The manifest of a run or a shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always `"daf-study"`.
    pub kind: String,
    /// `daf` version that wrote it.
    pub version: String,
    /// Build identity: SHA-256 of the `daf` executable that wrote it (two builds of one version
    /// may differ in their last digits; `daf merge` refuses shards of different builds).
    #[serde(default)]
    pub build: String,
    /// SHA-256 of the resolved scenario (`scenario.toml`).
    pub scenario_hash: String,
    /// Master seed.
    pub seed: u64,
    /// Roughness classes.
    pub classes: Vec<String>,
    /// Samples per class of the whole study.
    pub samples_per_class: usize,
    /// This folder's shard (`1/1` for an unsharded run or a merge).
    pub shard: Shard,
    /// The sample indices (per class) this folder holds.
    pub sample_indices: Vec<usize>,
    /// Whether fits and the report were made (false for a shard of several).
    pub fitted: bool,
    /// SHA-256 (hex) of this folder's `samples.csv`, which `daf merge` checks before using it.
    #[serde(default)]
    pub samples_sha256: String,
    /// SHA-256 (hex) of the screened study's result files (`daily_maxima.csv`, `events.csv`),
    /// which `daf merge` checks; empty for a study of windows.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub files_sha256: BTreeMap<String, String>,
    /// The screened study's traffic counts (none for a study of windows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub screening: Option<ScreeningCounts>,
    /// Shard folders merged into this one (empty unless made by `daf merge`).
    pub merged_from: Vec<String>,
    /// Worker threads.
    pub threads: usize,
    /// Per-stage timings, s.
    pub timings: Timings,
}

/// What a screened study's days held (summed over the shards by `daf merge`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScreeningCounts {
    /// Vehicles that reached the deck.
    pub crossings: u64,
    /// Events: spells of an occupied deck.
    pub events: u64,
    /// Events re-run with the coupled dynamics.
    pub reruns: usize,
}

/// Per-stage timings of a run (s). The sample stage is split by thread time into traffic and
/// dynamics; statistics is the fits; report is building and writing the report.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// The sample stage.
    pub samples: SampleTimings,
    /// Fits (wall), s.
    pub statistics_s: f64,
    /// Report (wall, including the re-simulated example histories), s.
    pub report_s: f64,
    /// Whole command (wall), s.
    pub total_s: f64,
}

impl Manifest {
    /// The manifest of a folder holding `sample_indices` (per class) of `scenario` as `shard`,
    /// not yet fitted: the one constructor `daf run` and `daf merge` share.
    pub fn new(
        scenario: &Scenario,
        build: String,
        shard: Shard,
        sample_indices: Vec<usize>,
        threads: usize,
        timings: Timings,
    ) -> Self {
        Self {
            kind: "daf-study".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            build,
            scenario_hash: scenario.hash(),
            seed: scenario.study.seed,
            classes: scenario.study.classes.clone(),
            samples_per_class: scenario.study.samples,
            shard,
            sample_indices,
            fitted: false,
            samples_sha256: String::new(),
            files_sha256: BTreeMap::new(),
            screening: None,
            merged_from: Vec::new(),
            threads,
            timings,
        }
    }

    /// Parse a manifest; `origin` names the file in errors.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, StudyError> {
        let m: Manifest = serde_json::from_str(text).map_err(|e| StudyError::Data {
            origin: origin.to_string(),
            line: e.line(),
            reason: e.to_string(),
        })?;
        if m.kind != "daf-study" {
            return Err(StudyError::Data {
                origin: origin.into(),
                line: 1,
                reason: format!("kind `{}` is not a daf-study manifest", m.kind),
            });
        }
        Ok(m)
    }

    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("a manifest serializes");
        s.push('\n');
        s
    }
}

/// SHA-256 of `bytes` as lowercase hex: the scenario hash of a resolved scenario's text, and the
/// build identity of an executable's contents.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes).as_slice().iter().map(|b| format!("{b:02x}")).collect()
}
