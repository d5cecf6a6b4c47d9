//! One entry point per file format that `daf` reads, each calling the parser (and the
//! validation) the command uses. Errors are the expected outcome for most inputs; what must
//! never happen is a panic, an abort or a hang.
//!
//! This file is compiled twice: into the fuzz crate (`fuzz/src/lib.rs`) and into the `daf`
//! binary's tests (`crates/cli/src/fuzz_replay.rs`), where `crate::input` is the CLI's own
//! module in both cases.

/// Finite elements (per girder) and girders of a deck that the targets build, and the modes
/// they ask of it: the eigen-solution of a larger deck costs milliseconds, which would hold the
/// fuzzer to a few hundred inputs a second. A file asking for more is validated with these
/// (the bounds on the counts themselves are plain comparisons, tested in the scenario's own
/// tests).
const ELEMENTS: usize = 8;
const GIRDERS: usize = 6;
const MODES: usize = 4;

/// A `daf run --config` scenario: parse, resolve to TOML and back, validate.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(mut sc) = daf_study::Scenario::from_toml_str(text) else { return };
    let _ = sc.hash();
    // The resolved form a run writes must read back as the same scenario.
    let again = daf_study::Scenario::from_toml_str(&sc.to_toml());
    assert!(again.is_ok_and(|a| a == sc), "the resolved scenario does not read back");
    sc.bridge.elements = sc.bridge.elements.min(ELEMENTS);
    sc.bridge.girders = sc.bridge.girders.min(GIRDERS);
    sc.simulation.modes = sc.simulation.modes.min(MODES);
    let _ = sc.validate();
}

/// A `daf pass --config` file: parse, then build what the run builds before it integrates:
/// the vehicles and the bridge.
pub fn pass(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(mut sc) = daf_study::pass::PassScenario::from_toml(text) else { return };
    for (i, v) in sc.vehicles.iter().enumerate() {
        let _ = v.build(i);
    }
    sc.bridge.elements = sc.bridge.elements.min(ELEMENTS);
    sc.bridge.girders = sc.bridge.girders.min(GIRDERS);
    let _ = sc.bridge.build(MODES);
}

/// The data file of `daf fit --input`: one column, or a named column of a CSV.
pub fn fit_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = crate::input::parse_column(text, None);
    if let Ok(v) = crate::input::parse_column(text, Some("daf")) {
        assert!(v.iter().all(|x| x.is_finite()), "a non-finite value was accepted");
    }
}

/// A `[roughness] profile` file of `daf pass`.
pub fn profile_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = daf_study::pass::parse_profile_csv(text, "fuzz.csv");
}

/// What `daf merge` and `daf run --resume` read from a folder: the manifest, `samples.csv` and
/// the checkpoint journal. The input is split at the first two form feeds into the three.
pub fn merge_inputs(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let mut parts = text.splitn(3, '\u{c}');
    let (m, s, c) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""), parts.next());
    let _ = daf_study::manifest::Manifest::from_json(m, "manifest.json");
    if let Ok(rows) = daf_study::samples::from_csv(s, "samples.csv") {
        // NaN only as the undefined DAF of a row whose static deflection is never positive.
        assert!(
            rows.iter().all(|r| r.d_max_m.is_finite()
                && r.s_max_m.is_finite()
                && (r.daf.is_finite() || (r.daf.is_nan() && r.s_max_m <= 0.0))),
            "a non-finite value was accepted"
        );
        // Written back, the rows read the same (as text: NaN is not equal to itself): the
        // resume and merge contract.
        let text = daf_study::samples::to_csv(&rows);
        let back =
            daf_study::samples::from_csv(&text, "again").map(|b| daf_study::samples::to_csv(&b));
        assert!(back.is_ok_and(|b| b == text), "samples.csv does not round-trip");
    }
    let _ = daf_study::checkpoint::parse(c.unwrap_or(m), "checkpoint.jsonl");
}
