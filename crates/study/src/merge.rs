//! Merging shards: every shard `1..=N` of one scenario (by hash) exactly once, or a refusal
//! that names the missing or doubled shard numbers so a user can resubmit only those.

use crate::StudyError;
use crate::manifest::Manifest;
use crate::samples::{SampleRow, sort_rows};

/// One shard folder as read by the caller.
pub struct ShardInput {
    /// The folder (for messages).
    pub name: String,
    /// Its manifest.
    pub manifest: Manifest,
    /// Its `samples.csv` rows.
    pub rows: Vec<SampleRow>,
}

/// Check that `shards` are every shard of one study exactly once, each holding exactly its rows
/// at the study's output `locations`, and return all rows, sorted.
pub fn merge_shards(
    shards: &[ShardInput],
    locations: &[f64],
    outputs: usize,
) -> Result<Vec<SampleRow>, StudyError> {
    let named: Vec<(&str, &Manifest)> =
        shards.iter().map(|s| (s.name.as_str(), &s.manifest)).collect();
    check_shard_set(&named)?;
    let m0 = &shards[0].manifest;
    let mut rows = Vec::new();
    for s in shards {
        check_rows(s, m0, locations, outputs)?;
        rows.extend(s.rows.iter().cloned());
    }
    sort_rows(&mut rows, &m0.classes);
    Ok(rows)
}

/// A shard's manifest must list exactly its share of the indices, and its `samples.csv` must hold
/// exactly one row per (class, sample, location, output) of them (`outputs` per location: the
/// girders and the section): none missing, none doubled, none at a
/// location the scenario does not have.
fn check_rows(
    s: &ShardInput,
    m0: &Manifest,
    locations: &[f64],
    outputs: usize,
) -> Result<(), StudyError> {
    let m = &s.manifest;
    let bad = |what: String| {
        StudyError::Merge(format!("{}: {what} (shard {}); rerun this shard", s.name, m.shard))
    };
    if m.sample_indices != m.shard.indices(m0.samples_per_class) {
        return Err(bad(format!(
            "manifest.json lists sample indices that are not shard {}'s share of {} samples",
            m.shard, m0.samples_per_class
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    for r in &s.rows {
        let Some(c) = m0.classes.iter().position(|c| *c == r.class) else {
            return Err(bad(format!(
                "samples.csv has a row of class `{}`, not in the study",
                r.class
            )));
        };
        if m.sample_indices.binary_search(&r.sample).is_err() {
            return Err(bad(format!(
                "samples.csv has a row of {} sample {}, which the manifest does not list",
                r.class, r.sample
            )));
        }
        let Some(k) = locations.iter().position(|&f| f == r.fraction) else {
            return Err(bad(format!(
                "samples.csv has a row of {} sample {} at fraction {}, not one of output.locations",
                r.class, r.sample, r.fraction
            )));
        };
        if !seen.insert((c, r.sample, k, r.girder)) {
            return Err(bad(format!(
                "samples.csv holds {} sample {} at fraction {} (girder {}) more than once",
                r.class,
                r.sample,
                r.fraction,
                crate::samples::girder_text(r.girder)
            )));
        }
    }
    let want = m0.classes.len() * m.sample_indices.len() * locations.len() * outputs;
    if seen.len() != want {
        return Err(bad(format!(
            "samples.csv has {} of the {want} rows (classes × samples × locations × girders and \
             section) it should hold",
            seen.len()
        )));
    }
    Ok(())
}

/// The first 12 hex digits of a hash, for messages.
fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

/// The manifests of a set of shards (each with its folder's name) must be of one scenario and
/// one build, of one shard count, each shard once and none missing.
pub fn check_shard_set(shards: &[(&str, &Manifest)]) -> Result<(), StudyError> {
    let (first_name, m0) =
        *shards.first().ok_or_else(|| StudyError::Merge("no shard folders given".into()))?;
    for &(name, m) in &shards[1..] {
        if m.scenario_hash != m0.scenario_hash {
            return Err(StudyError::Merge(format!(
                "{} has scenario hash {} but {} has {}: they are not shards of one study",
                name, m.scenario_hash, first_name, m0.scenario_hash
            )));
        }
        if m.build != m0.build {
            return Err(StudyError::Merge(format!(
                "{} was written by build {} but {} by build {}: shards of one study must come from \
                 one `daf` binary (rerun the odd ones with the same binary)",
                name,
                short(&m.build),
                first_name,
                short(&m0.build)
            )));
        }
        if m.shard.n != m0.shard.n {
            return Err(StudyError::Merge(format!(
                "{} is shard {} but {} is shard {}: different shard counts",
                name, m.shard, first_name, m0.shard
            )));
        }
    }
    let n = m0.shard.n;
    if let Some((name, m)) = shards.iter().find(|(_, m)| m.shard.k == 0 || m.shard.k > n) {
        return Err(StudyError::Merge(format!(
            "{name}: manifest names shard {}, not K/N with 1 <= K <= N",
            m.shard
        )));
    }
    let mut seen: Vec<Vec<&str>> = vec![Vec::new(); n];
    for &(name, m) in shards {
        seen[m.shard.k - 1].push(name);
    }
    let doubled: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.len() > 1)
        .map(|(k, v)| format!("{}/{n} ({})", k + 1, v.join(", ")))
        .collect();
    if !doubled.is_empty() {
        return Err(StudyError::Merge(format!(
            "shard(s) given more than once: {}",
            doubled.join("; ")
        )));
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_empty())
        .map(|(k, _)| format!("{}/{n}", k + 1))
        .collect();
    if !missing.is_empty() {
        return Err(StudyError::Merge(format!(
            "shard(s) missing: {} (scenario {}); rerun them with `daf run --shard K/{n}`",
            missing.join(", "),
            m0.scenario_hash
        )));
    }
    Ok(())
}
