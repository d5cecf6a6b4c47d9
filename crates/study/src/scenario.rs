//! The study's scenario: a TOML file whose every key has a default (the paper's case), parsed
//! with `deny_unknown_fields` and validated into a checked value before anything runs.
//!
//! Errors name the key (`study.samples`) and the line. The physics sections are this crate's
//! tables (`deck`, `traffic_config`, `roughness_config`, `fleet_config`, `physics`), mapped onto
//! `daf-sim`'s typed parameters; `daf pass` and `daf run` share them where their keys agree.

use serde::{Deserialize, Serialize};

use crate::StudyError;
use crate::deck::BridgeSection;
use crate::physics::{FleetSection, RoughnessSection, SimulationSection, TrafficSection};

/// The default scenario file, every key commented (`daf config default`); it parses to
/// [`Scenario::default`] (tested).
pub const DEFAULT_TOML: &str = include_str!("../../../scenarios/default.toml");

/// A whole study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Classes, samples, seed.
    pub study: StudySection,
    /// The bridge (`daf pass`'s `[bridge]`). A scenario without a `[bridge]` table has the
    /// key's own default, the line beam; the built-in scenario sets the paper's grillage.
    #[serde(default)]
    pub bridge: BridgeSection,
    /// Road-profile options shared by every class (the class itself comes from `study.classes`).
    pub roughness: RoughnessSection,
    /// The traffic cellular automaton and the sample window.
    pub traffic: TrafficSection,
    /// The vehicle fleet and its per-sample variation.
    pub fleet: FleetSection,
    /// Time stepping of the coupled solver.
    pub simulation: SimulationSection,
    /// Where and what to measure.
    pub output: OutputSection,
    /// The extreme-value fits.
    pub fit: FitSection,
    /// The design codes set beside the predictions.
    pub codes: CodesSection,
    /// The static screening of a screened study (`study.method = "screened"`).
    pub screening: crate::screen::ScreeningSection,
}

impl Default for Scenario {
    /// The built-in scenario: the paper's study on its five-girder deck.
    fn default() -> Self {
        Self {
            study: StudySection::default(),
            bridge: BridgeSection::paper_deck(),
            roughness: RoughnessSection::default(),
            traffic: TrafficSection::default(),
            fleet: FleetSection::default(),
            simulation: SimulationSection::paper_deck(),
            output: OutputSection::default(),
            fit: FitSection::default(),
            codes: CodesSection::default(),
            screening: crate::screen::ScreeningSection::default(),
        }
    }
}

/// Most samples per class a scenario may ask for: the index lists of a run hold
/// `classes × samples` entries, and 10⁶ samples of ~40 ms each is already ~11 CPU-hours per class.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Most posterior draws one fit may keep (`chains × (iterations − burn_in) / thin`): 10⁸ draws of
/// (σ, ξ) are 1.6 GB, and the study runs several fits at once.
pub const MAX_DRAWS: usize = 100_000_000;

/// `[codes]`: what the design-code factors need beyond the bridge.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CodesSection {
    /// Axles of the design vehicle for CSA S6 (0.40 one axle, 0.30 two, 0.25 three or more).
    /// Absent: the axle count with the largest share of the traffic mix (`[[traffic.class]]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csa_axles: Option<usize>,
}

/// `[study]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudySection {
    /// Master seed: every random number of the study descends from it.
    pub seed: u64,
    /// ISO 8608 roughness classes, one set of samples each (`"A"` … `"H"`, or `"none"`).
    pub classes: Vec<String>,
    /// Samples per class (the paper: 200).
    pub samples: usize,
    /// Example samples per class whose ΔD(t) history the report draws (Fig. 7); re-simulated from
    /// their seeds when the report is made, so they need no storage in a shard.
    pub examples: usize,
    /// `"windows"` (the paper's: independent traffic windows, the extremes of their DAFs) or
    /// `"screened"` (days of traffic screened statically, their critical events re-run, the
    /// characteristic static and total effects and the assessment dynamic ratio).
    pub method: StudyMethod,
    /// Days of traffic in a year: return periods in years count `days_per_year` days each
    /// (250 working days, the BTLS and Eurocode convention).
    pub days_per_year: f64,
}

/// How a study samples the traffic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyMethod {
    /// Independent windows of `traffic.duration` s (the paper).
    #[default]
    Windows,
    /// Days of traffic screened statically (`[screening]`).
    Screened,
}

impl Default for StudySection {
    fn default() -> Self {
        Self {
            seed: 2026,
            classes: vec!["A".into(), "B".into(), "C".into()],
            samples: 200,
            examples: 10,
            method: StudyMethod::Windows,
            days_per_year: 250.0,
        }
    }
}

/// A DAF definition (docs/model.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// `DAF = max D_dyn / max D_sta`.
    Daf,
    /// `DAF_N = 1 + max ΔD / max D_sta`.
    DafN,
}

impl Measure {
    /// The column name in `samples.csv` and the key in `fits.json`.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Daf => "daf",
            Measure::DafN => "daf_n",
        }
    }

    /// The symbol used in the report.
    pub fn label(self) -> &'static str {
        match self {
            Measure::Daf => "DAF",
            Measure::DafN => "DAF_N",
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSection {
    /// Output locations as fractions of the span, strictly between 0 and 1 (the paper: 1/8 … 7/8).
    pub locations: Vec<f64>,
    /// The DAF definitions to fit (both are always written to `samples.csv`).
    pub measures: Vec<Measure>,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            locations: (1..8).map(|k| k as f64 / 8.0).collect(),
            measures: vec![Measure::Daf, Measure::DafN],
        }
    }
}

/// `[fit]`: the POT–GPD Bayesian fit of each class × location × measure (`daf fit`'s options).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSection {
    /// Threshold: `"auto"`, a quantile `"q0.85"`, or a value `"1.25"`.
    pub threshold: String,
    /// Fewest exceedances for a fit; below it the fit is skipped with its reason.
    pub min_exceedances: usize,
    /// MCMC chains.
    pub chains: usize,
    /// Iterations per chain, burn-in included.
    pub iterations: usize,
    /// Iterations discarded at the start of each chain.
    pub burn_in: usize,
    /// Keep every `thin`-th draw.
    pub thin: usize,
    /// Prior standard deviations = MLE standard errors × this.
    pub prior_scale: f64,
    /// Return periods (in periods of `per_period` samples).
    pub periods: Vec<f64>,
    /// Samples per period (the paper: 1).
    pub per_period: f64,
    /// Whose series are fitted at each location on a grillage: `"governing"` (per sample the
    /// girder with the largest static maximum), `"section"` (the mean over the girders) and
    /// `"girder<j>"`; a line beam fits its section alone.
    pub targets: Vec<String>,
    /// Return periods in years of `study.days_per_year` days (the screened study's levels, and
    /// the windows study's levels in years where traffic makes windows physical).
    pub return_periods_years: Vec<f64>,
}

impl Default for FitSection {
    fn default() -> Self {
        Self {
            threshold: "q0.8".into(),
            min_exceedances: 20,
            chains: 4,
            iterations: 20_000,
            burn_in: 5_000,
            thin: 1,
            prior_scale: 1.0,
            periods: vec![25.0, 50.0, 75.0, 100.0],
            per_period: 1.0,
            targets: vec!["governing".into(), "section".into()],
            return_periods_years: vec![50.0, 100.0, 1000.0],
        }
    }
}

fn bad(key: &str, reason: impl Into<String>) -> StudyError {
    StudyError::Scenario { key: key.into(), reason: reason.into() }
}

impl Scenario {
    /// Parse a scenario from TOML text. Errors name the key and its line.
    pub fn from_toml_str(text: &str) -> Result<Self, StudyError> {
        let mut sc: Scenario = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        // With a record, a screened study takes all its calendar days unless `screening.days`
        // is given: 0 says so until the study context reads the record and counts them.
        // (A study of windows keeps the default: its resolved scenario, and hash, are unchanged.)
        if sc.traffic.source == crate::traffic_config::TrafficSource::Wim
            && sc.study.method == StudyMethod::Screened
        {
            let given = text
                .parse::<toml::Table>()
                .ok()
                .and_then(|t| t.get("screening").and_then(|s| s.get("days")).cloned())
                .is_some();
            if !given {
                sc.screening.days = 0;
            }
        }
        Ok(sc)
    }

    /// The resolved scenario as TOML (every key, defaults filled in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes")
    }

    /// SHA-256 (hex) of the resolved scenario: shards of one study share it.
    pub fn hash(&self) -> String {
        crate::manifest::sha256_hex(self.to_toml().as_bytes())
    }

    /// Whether the physics is the paper's case (bridge, road, traffic, fleet and time stepping at
    /// their defaults), so the report may set the paper's numbers beside ours. Classes, samples,
    /// seed, locations and fit options may differ.
    pub fn is_paper_case(&self) -> bool {
        let d = Scenario::default();
        self.bridge == d.bridge
            && self.roughness == d.roughness
            && self.traffic == d.traffic
            && self.fleet == d.fleet
            && self.simulation == d.simulation
    }

    /// Check every key's range; the error names the first key at fault.
    pub fn validate(&self) -> Result<(), StudyError> {
        self.validate_keys()?;
        crate::physics::validate(self)
    }

    /// The checks of [`Scenario::validate`] that need no physics built (the study context
    /// builds the deck once and checks the physics then).
    pub fn validate_keys(&self) -> Result<(), StudyError> {
        for (i, t) in self.fit.targets.iter().enumerate() {
            if crate::fits::Target::parse(t).is_none() {
                return Err(bad(
                    &format!("fit.targets[{i}]"),
                    format!("`{t}` is not \"governing\", \"section\" or \"girder<j>\""),
                ));
            }
        }
        if self.fit.targets.is_empty() {
            return Err(bad("fit.targets", "needs at least one target"));
        }
        let dpy = self.study.days_per_year;
        if !(dpy.is_finite() && dpy > 0.0 && dpy <= 366.0) {
            return Err(bad("study.days_per_year", format!("{dpy} is not in (0, 366]")));
        }
        if self.fit.return_periods_years.is_empty() {
            return Err(bad("fit.return_periods_years", "needs at least one return period"));
        }
        for (i, &r) in self.fit.return_periods_years.iter().enumerate() {
            if !(r.is_finite() && r > 1.0) {
                return Err(bad(
                    &format!("fit.return_periods_years[{i}]"),
                    format!("{r} years: a return period must exceed 1 year"),
                ));
            }
        }
        self.screening
            .validate(self.traffic.source == crate::traffic_config::TrafficSource::Wim)?;
        if self.study.method == StudyMethod::Screened
            && self.traffic.boundary == daf_sim::traffic::Boundary::Ring
        {
            return Err(bad(
                "traffic.boundary",
                "the screened study runs days of traffic on the open road; a ring has no \
                 arrivals (set boundary = \"open\")",
            ));
        }
        let st = &self.study;
        if st.classes.is_empty() {
            return Err(bad("study.classes", "needs at least one roughness class"));
        }
        for (i, c) in st.classes.iter().enumerate() {
            if !crate::physics::is_known_class(c) {
                return Err(bad(
                    &format!("study.classes[{i}]"),
                    format!("unknown roughness class `{c}` (expected A … H or none)"),
                ));
            }
            if st.classes[..i].contains(c) {
                return Err(bad(
                    &format!("study.classes[{i}]"),
                    format!("class `{c}` is listed twice"),
                ));
            }
        }
        if st.samples == 0 {
            return Err(bad("study.samples", "must be at least 1"));
        }
        if st.samples > MAX_SAMPLES {
            return Err(bad(
                "study.samples",
                format!("{} is more than {MAX_SAMPLES} samples per class", st.samples),
            ));
        }
        let out = &self.output;
        if out.locations.is_empty() {
            return Err(bad("output.locations", "needs at least one location"));
        }
        for (i, &f) in out.locations.iter().enumerate() {
            let key = format!("output.locations[{i}]");
            if !(f > 0.0 && f < 1.0) {
                return Err(bad(&key, format!("{f} is not strictly between 0 and 1")));
            }
            if out.locations[..i].contains(&f) {
                return Err(bad(&key, format!("{f} is listed twice")));
            }
            // On an interior support the deflection is zero at all times: every DAF is 0/0.
            let x = f * self.bridge.span;
            if let Some(s) =
                self.bridge.supports.iter().find(|&&s| (s - x).abs() <= 1e-9 * self.bridge.span)
            {
                return Err(bad(
                    &key,
                    format!(
                        "{f} × span = {x} m is on the support at {s} m (bridge.supports), where \
                         the deflection is always zero"
                    ),
                ));
            }
        }
        if out.measures.is_empty() {
            return Err(bad("output.measures", "needs at least one of \"daf\", \"daf_n\""));
        }
        let fit = &self.fit;
        let threshold = crate::fits::parse_threshold(&fit.threshold)
            .map_err(|e| bad("fit.threshold", evt_reason(&e)))?;
        if fit.min_exceedances < 3 {
            return Err(bad("fit.min_exceedances", "must be at least 3"));
        }
        if fit.chains == 0 {
            return Err(bad("fit.chains", "must be at least 1"));
        }
        if fit.iterations <= fit.burn_in {
            return Err(bad(
                "fit.iterations",
                format!("{} must exceed fit.burn_in = {}", fit.iterations, fit.burn_in),
            ));
        }
        if fit.thin == 0 {
            return Err(bad("fit.thin", "must be at least 1"));
        }
        if !(fit.prior_scale > 0.0 && fit.prior_scale.is_finite()) {
            return Err(bad("fit.prior_scale", format!("{} must be positive", fit.prior_scale)));
        }
        if fit.periods.is_empty() {
            return Err(bad("fit.periods", "needs at least one return period"));
        }
        for (i, &t) in fit.periods.iter().enumerate() {
            if !(t > 1.0 && t.is_finite()) {
                return Err(bad(
                    &format!("fit.periods[{i}]"),
                    format!("{t} must be greater than 1"),
                ));
            }
        }
        if !(fit.per_period > 0.0 && fit.per_period.is_finite()) {
            return Err(bad("fit.per_period", format!("{} must be positive", fit.per_period)));
        }
        // The engine's own checks of the sampler settings (e.g. at least 8 draws kept per chain).
        crate::fits::pot_options(self, 0).mcmc.validate().map_err(|e| match &e {
            daf_evt::EvtError::InvalidParameter { param, .. } => {
                bad(&crate::fits::FitKeys.key(*param), evt_reason(&e))
            }
            _ => bad("fit", e.to_string()),
        })?;
        let draws = fit.chains as u128 * ((fit.iterations - fit.burn_in) / fit.thin) as u128;
        if draws > MAX_DRAWS as u128 {
            return Err(bad(
                "fit.chains",
                format!(
                    "fit.chains × (fit.iterations − fit.burn_in) / fit.thin = {draws} posterior \
                     draws per fit, more than {MAX_DRAWS}"
                ),
            ));
        }
        // With a quantile threshold the exceedance rate is known before the data: λ_u ≈ 1 − q,
        // and a T-period level needs T·per_period·λ_u > 1 (else it lies below the threshold).
        if let daf_evt::ThresholdSpec::Quantile(q) = threshold {
            for (i, &t) in fit.periods.iter().enumerate() {
                let ml = t * fit.per_period * (1.0 - q);
                if ml <= 1.0 {
                    return Err(bad(
                        &format!("fit.periods[{i}]"),
                        format!(
                            "T·fit.per_period·(1 − q) = {t}·{}·{} = {ml} ≤ 1 with fit.threshold = \
                             \"{}\": the level would lie below the threshold (raise the period or \
                             fit.per_period, or lower the quantile)",
                            fit.per_period,
                            1.0 - q,
                            fit.threshold
                        ),
                    ));
                }
            }
        }
        if let Some(n) = self.codes.csa_axles
            && !(1..=20).contains(&n)
        {
            return Err(bad("codes.csa_axles", format!("{n} is not between 1 and 20")));
        }
        Ok(())
    }
}

/// The reason of an engine error without its `invalid `name`:` prefix, naming parameters as
/// this file's keys (`fit.iterations`).
fn evt_reason(e: &daf_evt::EvtError) -> String {
    match e {
        daf_evt::EvtError::InvalidParameter { reason, .. } => reason.render(&crate::fits::FitKeys),
        other => other.to_string(),
    }
}

/// A TOML error as one line naming the key (`table.key`, arrays of tables indexed:
/// `traffic.class[1].share`) and the line number — `daf pass`'s reader
/// ([`crate::pass::toml_error`]) — with a hint for keys of `daf pass`'s scenario that a study
/// sets elsewhere.
fn toml_error(text: &str, e: &toml::de::Error) -> StudyError {
    let err = crate::pass::toml_error(text, e);
    let StudyError::Scenario { key, reason } = err else { return err };
    let hint = match key.as_str() {
        "roughness.class" => "; a study takes its classes from `study.classes`",
        "roughness.seed" | "seed" => "; a study's seed is `study.seed`",
        "samples" | "classes" => "; put it under `[study]`",
        "roughness.profile" => "; a study generates a fresh profile per sample",
        _ => "",
    };
    StudyError::Scenario { key, reason: format!("{reason}{hint}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_and_validates() {
        let sc = Scenario::default();
        sc.validate().unwrap();
        let back = Scenario::from_toml_str(&sc.to_toml()).unwrap();
        assert_eq!(back, sc);
        assert_eq!(back.hash(), sc.hash());
        assert_eq!(sc.hash().len(), 64);
    }

    #[test]
    fn default_file_is_the_default() {
        let sc = Scenario::from_toml_str(DEFAULT_TOML).unwrap();
        assert_eq!(sc, Scenario::default());
        assert!(sc.is_paper_case());
    }

    /// Dotted key paths of every value in `v` (`traffic.class.name` for arrays of tables).
    fn key_paths(prefix: &str, v: &toml::Value, out: &mut Vec<(String, bool)>) {
        let walk = |t: &toml::Table, in_array: bool, out: &mut Vec<(String, bool)>| {
            for (k, v) in t {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                match v {
                    toml::Value::Table(_) => key_paths(&p, v, out),
                    toml::Value::Array(a)
                        if a.iter().all(toml::Value::is_table) && !a.is_empty() =>
                    {
                        for e in a {
                            let mut inner = Vec::new();
                            key_paths(&p, e, &mut inner);
                            out.extend(inner.into_iter().map(|(k, _)| (k, true)));
                        }
                    }
                    _ => out.push((p, in_array)),
                }
            }
        };
        if let toml::Value::Table(t) = v {
            walk(t, false, out);
        }
    }

    /// Every key of the resolved scenario is in `scenarios/default.toml` (so `daf config default`
    /// shows it) and documented in docs/scenario.md. Parsing alone cannot catch a missing key:
    /// serde fills it with its default.
    #[test]
    fn every_key_is_in_the_default_file_and_the_docs() {
        let resolved: toml::Value = toml::from_str(&Scenario::default().to_toml()).unwrap();
        let file: toml::Value = toml::from_str(DEFAULT_TOML).unwrap();
        let docs = include_str!("../../../docs/scenario.md");
        let (mut want, mut have) = (Vec::new(), Vec::new());
        key_paths("", &resolved, &mut want);
        key_paths("", &file, &mut have);
        assert!(want.len() > 60, "{} keys", want.len());
        for (k, in_array) in &want {
            assert!(have.iter().any(|(h, _)| h == k), "`{k}` is not in scenarios/default.toml");
            // Documented as `key` in its section's table (`gvw.cov` for a sub-table); keys of
            // an array of tables are listed in its row.
            let parts: Vec<&str> = k.split('.').collect();
            let name =
                if *in_array { parts[parts.len() - 1].to_string() } else { parts[1..].join(".") };
            assert!(docs.contains(&format!("`{name}`")), "`{k}` is not in docs/scenario.md");
        }
        // Keys that are absent by default are documented too.
        for k in ["patch_length", "csa_axles"] {
            assert!(docs.contains(&format!("`{k}`")), "`{k}` is not in docs/scenario.md");
            assert!(DEFAULT_TOML.contains(k), "`{k}` is not in scenarios/default.toml");
        }
    }

    /// Inside an array of tables the entry is indexed (B2's reader).
    #[test]
    fn error_in_a_traffic_class_names_the_entry() {
        let text = "[[traffic.class]]\nname = \"truck_2\"\nshare = 1.0\n[[traffic.class]]\nname = \"truck_5\"\nshare = \"x\"\n";
        let e = Scenario::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains("traffic.class[1].share") && e.contains("line 6"), "{e}");
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Scenario::from_toml_str("[study]\nsmaples = 3\n").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("study.smaples") && s.contains("line 2"), "{s}");
        assert!(e.is_bad_input());
    }

    #[test]
    fn wrong_type_is_named() {
        let e =
            Scenario::from_toml_str("[study]\nseed = 1\nsamples = -3\n").unwrap_err().to_string();
        assert!(e.contains("study.samples") && e.contains("line 3"), "{e}");
    }

    #[test]
    fn out_of_range_values_are_named() {
        for (text, key) in [
            ("[study]\nsamples = 0", "study.samples"),
            ("[study]\nclasses = [\"A\", \"Q\"]", "study.classes[1]"),
            ("[output]\nlocations = [0.5, 1.0]", "output.locations[1]"),
            ("[fit]\nperiods = [0.5]", "fit.periods[0]"),
            ("[fit]\nthreshold = \"banana\"", "fit.threshold"),
            ("[fit]\niterations = 10\nburn_in = 10", "fit.iterations"),
            ("[study]\nsamples = 10000000000", "study.samples"),
            ("[fit]\nchains = 200000", "fit.chains"),
            ("[fit]\nchains = 100000\niterations = 2\nburn_in = 1", "fit.chains"),
            ("[fit]\nchains = 4\niterations = 2\nburn_in = 1", "fit.iterations"),
            ("[fit]\nperiods = [1.5, 50]", "fit.periods[0]"),
            ("[fit]\nmin_exceedances = 2", "fit.min_exceedances"),
            ("[fit]\nthreshold = \"q1.5\"", "fit.threshold"),
            ("[fit]\nprior_scale = nan", "fit.prior_scale"),
            ("[simulation]\nmodes = 0", "simulation.modes"),
            ("[simulation]\nmodes = 1000", "simulation.modes"),
            ("[simulation]\ndt = 1e-9", "simulation.dt"),
            ("[simulation]\ndt = nan", "simulation.dt"),
            ("[simulation]\ntail_periods = -1.0", "simulation.tail_periods"),
            (
                "[bridge]\nsupports = [15.0]\n[output]\nlocations = [0.25, 0.5]",
                "output.locations[1]",
            ),
            ("[codes]\ncsa_axles = 0", "codes.csa_axles"),
        ] {
            let e = Scenario::from_toml_str(text).unwrap().validate().unwrap_err().to_string();
            assert!(e.contains(key), "{text}: {e}");
        }
    }
}
