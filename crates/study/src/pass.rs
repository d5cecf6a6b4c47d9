//! `daf pass`: one deterministic crossing. The scenario (`[bridge]`, `[[vehicle]]`,
//! `[simulation]`, `[output]`), its validation, and the run; the CLI writes the files.

use std::path::Path;

use serde::{Deserialize, Serialize};

use daf_sim::coupling::{Activation, SolverOptions};
use daf_sim::coupling::{exit_time, simulate};
use daf_sim::response::{DafMeasures, Response, SolverStats, daf_measures};
use daf_sim::roughness::{ProfileGenerator, RoadProfile};
use daf_sim::{Deck, LateralPath, Positioned, Road, SmoothRoad, Vehicle};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

use crate::StudyError;
use crate::deck::{BridgeSection, DeckModel};
use crate::roughness_config::RoughnessConfig;
use crate::simulation::SimulationConfig;
use crate::vehicle_config::VehicleConfig;

/// Most values (instants × columns) a `daf pass` history may hold: 1.6 GB of f64.
pub const MAX_HISTORY_VALUES: f64 = 2e8;

/// A `daf pass` scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassScenario {
    /// `[bridge]` (default: the paper's bridge as a line beam, see [`BridgeSection`]).
    #[serde(default)]
    pub bridge: BridgeSection,
    /// `[[vehicle]]` tables, at least one.
    #[serde(default, rename = "vehicle")]
    pub vehicles: Vec<VehicleConfig>,
    /// m: each vehicle's `lateral_position`, its centreline's `y` from the deck centreline
    /// (default 0; `+y` is the vehicle's left). Read with the vehicles.
    #[serde(skip)]
    pub lateral: Vec<f64>,
    /// `[simulation]`.
    #[serde(default)]
    pub simulation: SimulationConfig,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputConfig,
    /// `[roughness]` (default: a smooth deck and road; see `docs/roughness.md`).
    #[serde(default)]
    pub roughness: RoughnessConfig,
}

/// `[output]` of `daf pass`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputConfig {
    /// Output locations as fractions of the span (default `[0.5]`).
    pub locations: Vec<f64>,
    /// How many of the bridge's first natural frequencies `summary.json` lists (default 10).
    pub frequencies: usize,
    /// Girders whose histories `history.csv` holds beside the section's (grillage; default
    /// all).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub girders: Option<Vec<usize>>,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self { locations: vec![0.5], frequencies: 10, girders: None }
    }
}

impl PassScenario {
    /// Parse a scenario from TOML text; syntax errors, unknown keys and wrong types name the
    /// key (`bridge.spam`, `vehicle[1].mass`) and the line.
    ///
    /// `[[vehicle]]` is internally tagged by `model`: read whole, serde would report any error
    /// inside any vehicle against the whole array, without the field. So the document is parsed
    /// with its spans kept, the vehicles are taken out and each is read on its own
    /// ([`vehicles_from_toml`]).
    pub fn from_toml(text: &str) -> Result<Self, StudyError> {
        let mut root = toml::de::DeTable::parse(text).map_err(|e| toml_error(text, &e))?;
        let vehicles = root.get_mut().remove("vehicle");
        let rest = PassScenario::deserialize(toml::de::Deserializer::from(root))
            .map_err(|e| toml_error(text, &e))?;
        let (vehicles, lateral) = match vehicles {
            Some(mut v) => {
                let lateral = take_lateral(&mut v)?;
                (vehicles_from_toml(text, v, "vehicle")?, lateral)
            }
            None => (Vec::new(), Vec::new()),
        };
        Ok(PassScenario { vehicles, lateral, ..rest })
    }
}

/// Take each `[[vehicle]]` table's `lateral_position` (m, default 0) out of `value`.
fn take_lateral(value: &mut toml::Spanned<toml::de::DeValue<'_>>) -> Result<Vec<f64>, StudyError> {
    use toml::de::DeValue;
    let DeValue::Array(items) = value.get_mut() else { return Ok(Vec::new()) };
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.iter_mut().enumerate() {
        let key = format!("vehicle[{i}].lateral_position");
        let DeValue::Table(table) = item.get_mut() else {
            out.push(0.0);
            continue;
        };
        let y = match table.remove("lateral_position").map(|v| v.into_inner()) {
            None => 0.0,
            Some(DeValue::Float(f)) => f.as_str().parse::<f64>().unwrap_or(f64::NAN),
            Some(DeValue::Integer(n)) => n.as_str().parse::<f64>().unwrap_or(f64::NAN),
            Some(_) => return Err(scenario_error(&key, "must be a number (m)")),
        };
        if !y.is_finite() {
            return Err(scenario_error(&key, "must be a finite number (m)"));
        }
        out.push(y);
    }
    Ok(out)
}

/// The `[[vehicle]]` array `value` (parsed from `text`, spans kept) as [`VehicleConfig`]s, each
/// read on its own: `model` selects the concrete table type, which is deserialized with its
/// spans, so an error names the vehicle and the field (`vehicle[1].speed`, or with `prefix`
/// instead of `vehicle`) and the line. A `model` not listed here falls back to
/// [`VehicleConfig`]'s own tagged deserialization (any variant added later still reads).
pub fn vehicles_from_toml(
    text: &str,
    value: toml::Spanned<toml::de::DeValue<'_>>,
    prefix: &str,
) -> Result<Vec<VehicleConfig>, StudyError> {
    use crate::vehicle_config::{
        FleetVehicleConfig, MovingForceConfig, RigidBodyConfig, SprungMassConfig,
    };
    use toml::de::{DeValue, ValueDeserializer};
    let toml::de::DeValue::Array(items) = value.into_inner() else {
        return Err(scenario_error(prefix, "must be an array of tables (`[[vehicle]]`)"));
    };
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.into_iter().enumerate() {
        let key = format!("{prefix}[{i}]");
        let span = item.span();
        let DeValue::Table(mut table) = item.into_inner() else {
            return Err(scenario_error(&key, "must be a table"));
        };
        let model = match table.get("model").map(|m| m.get_ref()) {
            Some(DeValue::String(s)) => s.to_string(),
            Some(_) => return Err(scenario_error(&format!("{key}.model"), "must be a string")),
            None => {
                return Err(scenario_error(&format!("{key}.model"), "missing (the vehicle kind)"));
            }
        };
        let err = |e: toml::de::Error| toml_error_in(text, &e, Some(&key));
        let tagged = match model.as_str() {
            "moving_force" | "sprung_mass" | "rigid_body" => {
                table.remove("model");
                let de = ValueDeserializer::from(toml::Spanned::new(span, DeValue::Table(table)));
                match model.as_str() {
                    "moving_force" => {
                        VehicleConfig::MovingForce(MovingForceConfig::deserialize(de).map_err(err)?)
                    }
                    "sprung_mass" => {
                        VehicleConfig::SprungMass(SprungMassConfig::deserialize(de).map_err(err)?)
                    }
                    _ => VehicleConfig::RigidBody(RigidBodyConfig::deserialize(de).map_err(err)?),
                }
            }
            m @ ("truck_2" | "truck_3" | "truck_4" | "truck_5" | "truck_6") => {
                table.remove("model");
                let de = ValueDeserializer::from(toml::Spanned::new(span, DeValue::Table(table)));
                let c = FleetVehicleConfig::deserialize(de).map_err(err)?;
                match m {
                    "truck_2" => VehicleConfig::Truck2(c),
                    "truck_3" => VehicleConfig::Truck3(c),
                    "truck_4" => VehicleConfig::Truck4(c),
                    "truck_5" => VehicleConfig::Truck5(c),
                    _ => VehicleConfig::Truck6(c),
                }
            }
            _ => {
                let de = ValueDeserializer::from(toml::Spanned::new(span, DeValue::Table(table)));
                VehicleConfig::deserialize(de).map_err(|e| {
                    if e.message().contains("unknown variant") {
                        StudyError::Scenario {
                            key: format!("{key}.model"),
                            reason: e.message().trim().replace('\n', " "),
                        }
                    } else {
                        toml_error_in(text, &e, Some(&key))
                    }
                })?
            }
        };
        out.push(tagged);
    }
    Ok(out)
}

/// The result of one crossing.
#[derive(Clone, Debug)]
pub struct PassResult {
    /// Hz: the bridge's first natural frequencies (as many as `output.frequencies`).
    pub frequencies_hz: Vec<f64>,
    /// The histories at the output locations.
    pub response: Response,
    /// The DAF measures per output location.
    pub measures: Vec<DafMeasures>,
    /// s: time step and simulated time.
    pub dt_s: f64,
    /// s: simulated time.
    pub duration_s: f64,
    /// Keys that were given but have no effect in this scenario (the CLI prints them).
    pub warnings: Vec<String>,
}

/// What `summary.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct PassSummary<'a> {
    /// Hz: the bridge's first natural frequencies.
    pub frequencies_hz: &'a [f64],
    /// Per output location: `fraction`, `x_m`, `d_max_m`, `s_max_m`, `dd_max_m`, `daf`, `daf_n`
    /// (`null` when no static load reached the location).
    pub locations: &'a [DafMeasures],
    /// s: the time step.
    pub dt_s: f64,
    /// s: the simulated time.
    pub duration_s: f64,
    /// The solver's counters (steps, coupling passes, contact losses).
    pub solver: SolverStats,
}

impl PassResult {
    /// The summary written to `summary.json`.
    pub fn summary(&self) -> PassSummary<'_> {
        PassSummary {
            frequencies_hz: &self.frequencies_hz,
            locations: &self.measures,
            dt_s: self.dt_s,
            duration_s: self.duration_s,
            solver: self.response.stats,
        }
    }
}

/// Validate the scenario and run the crossing. `base_dir` is the scenario file's directory
/// (for files a scenario refers to).
pub fn run_pass(scenario: &PassScenario, base_dir: &Path) -> Result<PassResult, StudyError> {
    let modes = scenario.simulation.modes.max(scenario.output.frequencies).max(2);
    let bridge = scenario.bridge.build(modes)?;
    let bridge: &dyn Deck = bridge.as_ref();
    if scenario.vehicles.is_empty() {
        return Err(scenario_error("vehicle", "at least one [[vehicle]] table is needed"));
    }
    if let Some(g) = &scenario.output.girders {
        let n = bridge.girders().len();
        for (k, &j) in g.iter().enumerate() {
            if scenario.bridge.model == DeckModel::Beam || j == 0 || j > n {
                return Err(scenario_error(
                    &format!("output.girders[{k}]"),
                    &format!("girder {j} does not exist (the deck has {n} girders)"),
                ));
            }
        }
    }
    let mut vehicles: Vec<Box<dyn Vehicle>> = scenario
        .vehicles
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let veh = v.build(i)?;
            let y = scenario.lateral.get(i).copied().unwrap_or(0.0);
            if y == 0.0 {
                return Ok(veh);
            }
            if scenario.bridge.model == DeckModel::Grillage && y.abs() > bridge.half_width() {
                return Err(scenario_error(
                    &format!("vehicle[{i}].lateral_position"),
                    &format!("{y} m is off the deck (half-width {} m)", bridge.half_width()),
                ));
            }
            Ok(Box::new(Positioned::new(veh, LateralPath::fixed(y))) as Box<dyn Vehicle>)
        })
        .collect::<Result<_, StudyError>>()?;
    if scenario.output.locations.is_empty() {
        return Err(scenario_error("output.locations", "at least one location is needed"));
    }
    check_labels(&scenario.output.locations)?;
    // Without a `duration`: until the last vehicle's last axle has left the deck, plus a
    // free-vibration tail (the maximum is over the whole history, docs/model.md §5).
    let auto = vehicles
        .iter()
        .map(|v| exit_time(bridge, v.as_ref()))
        .try_fold(0.0, |m, t| t.map(|t| f64::max(m, t)));
    let duration = match (scenario.simulation.duration, auto) {
        (Some(d), _) => d,
        (None, Some(exit)) => auto_duration(exit, bridge.frequencies()[0], scenario.simulation.dt),
        (None, None) => {
            return Err(scenario_error(
                "simulation.duration",
                "required when a vehicle has no constant speed",
            ));
        }
    };
    let opts = scenario.simulation.options(duration)?;
    let modes = match opts.integrator {
        daf_sim::integrate::Integrator::Modal { modes } => Some(modes),
        daf_sim::integrate::Integrator::Newmark => None,
    };
    let mut warnings = crate::resolution::check_deck(bridge, opts.dt, modes)?;
    for (i, v) in vehicles.iter().enumerate() {
        if let daf_sim::Trajectory::Constant { speed, .. } = v.trajectory() {
            crate::resolution::check_crossing(
                &format!("vehicle[{i}].speed"),
                *speed,
                bridge.length(),
                opts.dt,
            )?;
        }
    }
    for (i, v) in scenario.vehicles.iter().enumerate() {
        if let Some(p) = rigid_params(v) {
            warnings.extend(crate::resolution::check_wheels(&p, opts.dt, &format!("vehicle[{i}]")));
        }
    }
    if let Some(d) = scenario.simulation.duration {
        let end = opts.steps() as f64 * opts.dt;
        if (end - d).abs() > 1e-9 * d.max(1.0) {
            warnings.push(format!(
                "simulation.duration: {d} s is not a whole number of {} s steps; the run ends at \
                 {end} s",
                opts.dt
            ));
        }
    }
    // `daf pass` keeps every instant for history.csv: refuse what cannot fit in memory.
    let outputs = scenario.output.locations.len() * (bridge.girders().len() + 1);
    let values = (opts.steps() as f64 + 1.0) * (1.0 + 2.0 * outputs as f64);
    if values > MAX_HISTORY_VALUES {
        return Err(scenario_error(
            "simulation.duration",
            &format!(
                "{} steps × {} locations is too long a history for `daf pass` (at most {} values)",
                opts.steps(),
                scenario.output.locations.len(),
                MAX_HISTORY_VALUES
            ),
        ));
    }
    let road = road(scenario, base_dir, &vehicles, &opts)?;
    let response =
        simulate(bridge, &mut vehicles, road.as_ref(), &opts, &scenario.output.locations).map_err(
            |e| match e {
                // Newmark's average acceleration is unconditionally stable on this linear
                // model: a diverging run comes from values outside any physical range.
                daf_sim::SimError::Diverged { t, step } => scenario_error(
                    "scenario",
                    &format!(
                        "the solver diverged at t = {t} s (step {step}): check the magnitudes \
                         of the bridge and vehicle values (e.g. mass_per_length, stiffness)"
                    ),
                ),
                e => e.into(),
            },
        )?;
    let measures = daf_measures(&response);
    let n_freq = scenario.output.frequencies.min(bridge.frequencies().len());
    Ok(PassResult {
        frequencies_hz: bridge.frequencies()[..n_freq].to_vec(),
        response,
        measures,
        dt_s: opts.dt,
        duration_s: opts.steps() as f64 * opts.dt,
        warnings: {
            warnings.extend(ignored_keys(&scenario.simulation));
            warnings
        },
    })
}

/// The rigid-body parameters of a `[[vehicle]]`, when it is one (explicit or from the fleet).
fn rigid_params(v: &VehicleConfig) -> Option<daf_sim::vehicle::RigidBodyParams> {
    let fleet = |n: &str| daf_sim::fleet::find(n).map(|t| t.params.clone());
    match v {
        VehicleConfig::RigidBody(c) => Some(c.params()),
        VehicleConfig::Truck2(_) => fleet("truck_2"),
        VehicleConfig::Truck3(_) => fleet("truck_3"),
        VehicleConfig::Truck4(_) => fleet("truck_4"),
        VehicleConfig::Truck5(_) => fleet("truck_5"),
        VehicleConfig::Truck6(_) => fleet("truck_6"),
        _ => None,
    }
}

/// `[simulation]` keys set away from their defaults where they have no effect.
fn ignored_keys(s: &SimulationConfig) -> Vec<String> {
    use crate::simulation::{ActivationName, IntegratorName};
    let d = SimulationConfig::default();
    let mut w = Vec::new();
    if s.integrator == IntegratorName::Newmark && s.modes != d.modes {
        w.push("simulation.modes has no effect with integrator = \"newmark\"".to_string());
    }
    if s.activation == ActivationName::AtStart && s.approach_length != d.approach_length {
        w.push(
            "simulation.approach_length has no effect with activation = \"at_start\"".to_string(),
        );
    }
    w
}

/// Free vibration kept after the last axle leaves when `duration` is absent, in periods of
/// the first mode: the first mode's free response reaches its peak within one period, the
/// second covers its beating with the higher modes (see docs/bridge.md §6).
pub const FREE_VIBRATION_PERIODS: f64 = 2.0;

/// s: the default simulated time, `exit + FREE_VIBRATION_PERIODS / f1`, rounded up to a whole
/// number of steps `dt` (`exit` in s, `f1` in Hz; `dt` not checked here).
pub fn auto_duration(exit: f64, f1_hz: f64, dt: f64) -> f64 {
    let d = exit.max(0.0) + FREE_VIBRATION_PERIODS / f1_hz;
    if dt.is_finite() && dt > 0.0 { (d / dt - 1e-9).ceil() * dt } else { d }
}

/// The columns of history.csv are labelled by the fraction with three decimals: two locations
/// with the same label would give two columns of the same name.
fn check_labels(locations: &[f64]) -> Result<(), StudyError> {
    for (k, f) in locations.iter().enumerate() {
        let label = format!("{f:.3}");
        if let Some(j) = locations[..k].iter().position(|g| format!("{g:.3}") == label) {
            return Err(scenario_error(
                &format!("output.locations[{k}]"),
                &format!(
                    "{f} has the same column label `{label}` as output.locations[{j}] ({}); \
                     locations must differ in their first three decimals",
                    locations[j]
                ),
            ));
        }
    }
    Ok(())
}

/// The road of the scenario: smooth, a generated profile covering every wheel's path, or the
/// `profile` file (relative to the scenario's directory).
fn road(
    scenario: &PassScenario,
    base_dir: &Path,
    vehicles: &[Box<dyn Vehicle>],
    opts: &SolverOptions,
) -> Result<Box<dyn Road>, StudyError> {
    let (x_min, x_max) = wheel_range(vehicles, opts);
    build_road(&scenario.roughness, base_dir, x_min, x_max, scenario.roughness.seed)
}

/// The x-range (m) the wheels of `vehicles` can reach during a run with `opts`, 1 m margin on
/// each side: from each vehicle's rearmost wheel where it is settled (at t = 0, or on reaching
/// the approach with [`Activation::Approach`]) to its front axle at the end.
pub fn wheel_range(vehicles: &[Box<dyn Vehicle>], opts: &SolverOptions) -> (f64, f64) {
    let t_end = opts.steps() as f64 * opts.dt;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vehicles {
        let rear = v.rear_offset();
        let mut start = v.trajectory().position(0.0);
        if let Activation::Approach { length_m } = opts.activation {
            start = start.max(-length_m);
        }
        lo = lo.min(start - rear);
        hi = hi.max(v.trajectory().position(t_end));
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    (lo - 1.0, hi.max(lo) + 1.0)
}

/// The road a `[roughness]` table describes over `[x_min, x_max]` (m): smooth, a generated
/// ISO 8608 profile (phases from `seed`), or the `profile` CSV file (`x_m,left_m,right_m`,
/// relative to `base_dir`; it must itself cover the wheels' paths, which the solver checks).
/// `patch_length` smooths either profile.
pub fn build_road(
    cfg: &RoughnessConfig,
    base_dir: &Path,
    x_min: f64,
    x_max: f64,
    seed: u64,
) -> Result<Box<dyn Road>, StudyError> {
    if let Some(file) = &cfg.profile {
        cfg.spec()?; // rejects `profile` together with a class
        let mut p = read_profile_csv(&base_dir.join(file))?;
        if let Some(l) = cfg.patch_length {
            if !(l.is_finite() && l >= 0.0) {
                return Err(scenario_error("roughness.patch_length", "must be ≥ 0 m"));
            }
            p = p.smoothed(l);
        }
        return Ok(Box::new(p));
    }
    match cfg.spec()? {
        None => Ok(Box::new(SmoothRoad)),
        Some(spec) => {
            let g = ProfileGenerator::new(&spec, x_min, (x_max - x_min).max(spec.dx))?;
            Ok(Box::new(g.sample(&mut ChaCha8Rng::seed_from_u64(seed))))
        }
    }
}

/// Read a measured profile `x_m,left_m,right_m` (a header row naming those columns, in any
/// order; other columns ignored; `#` comment lines and blank lines skipped). Errors name the
/// file, the line and the column.
pub fn read_profile_csv(path: &Path) -> Result<RoadProfile, StudyError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| StudyError::Scenario {
        key: "roughness.profile".into(),
        reason: format!("cannot read {origin}: {e}"),
    })?;
    parse_profile_csv(&text, &origin)
}

/// [`read_profile_csv`] of the file's text; `origin` names it in errors.
pub fn parse_profile_csv(text: &str, origin: &str) -> Result<RoadProfile, StudyError> {
    let origin = origin.to_string();
    let data_err =
        |line: usize, reason: String| StudyError::Data { origin: origin.clone(), line, reason };
    let records =
        crate::csv_io::csv_records_with(text, Some(b'#')).map_err(|(line, e)| data_err(line, e))?;
    let mut rows = records.into_iter().filter(|(_, r)| !r.iter().all(str::is_empty));
    let (hline, header) = rows.next().ok_or_else(|| data_err(1, "empty profile file".into()))?;
    let names: Vec<&str> = header.iter().collect();
    let col = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            data_err(hline, format!("missing column `{name}` (need x_m,left_m,right_m)"))
        })
    };
    let idx = [col("x_m")?, col("left_m")?, col("right_m")?];
    let (mut x, mut left, mut right) = (Vec::new(), Vec::new(), Vec::new());
    for (line, l) in rows {
        let fields: Vec<&str> = l.iter().collect();
        let mut v = [0.0; 3];
        for (k, &c) in idx.iter().enumerate() {
            let f = fields
                .get(c)
                .ok_or_else(|| data_err(line, format!("column `{}` is missing", names[c])))?;
            v[k] = f.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                data_err(line, format!("column `{}`: `{f}` is not a number", names[c]))
            })?;
        }
        if let Some(&prev) = x.last()
            && v[0] <= prev
        {
            return Err(data_err(
                line,
                format!("x_m must increase strictly: {} after {prev}", v[0]),
            ));
        }
        x.push(v[0]);
        left.push(v[1]);
        right.push(v[2]);
    }
    if x.len() < 2 {
        return Err(data_err(hline, "a profile needs at least two rows".into()));
    }
    Ok(RoadProfile::from_samples(x, vec![left, right])?)
}

fn scenario_error(key: &str, reason: &str) -> StudyError {
    StudyError::Scenario { key: key.into(), reason: reason.into() }
}

/// A TOML or serde error as a [`StudyError::Scenario`] naming the key: the table around the
/// error's line (`vehicle[1]` for the second `[[vehicle]]`) and the field in the message.
pub fn toml_error(text: &str, err: &toml::de::Error) -> StudyError {
    toml_error_in(text, err, None)
}

/// [`toml_error`] for an error inside the table `scope` (e.g. `vehicle[1]`): the key is put
/// under `scope` when the line's table does not already lie inside it (an inline table).
pub fn toml_error_in(text: &str, err: &toml::de::Error, scope: Option<&str>) -> StudyError {
    let msg = err.message().trim().replace('\n', " ");
    let start = err.span().map(|s| s.start).unwrap_or(0).min(text.len());
    let line = text[..start].matches('\n').count() + 1;
    let inside = |t: &String, s: &str| {
        t == s || t.starts_with(&format!("{s}.")) || t.starts_with(&format!("{s}["))
    };
    let table = match (table_at(text, line), scope) {
        (Some(t), Some(s)) if !inside(&t, s) => Some(s.to_string()),
        (None, Some(s)) => Some(s.to_string()),
        (t, _) => t,
    };
    let on_header = text.lines().nth(line - 1).is_some_and(|l| l.trim_start().starts_with('['));
    // An unknown table (`[foo]`, `[bridge.foo]`) is reported on its own header: its name is
    // the key, not `foo.foo`.
    if on_header
        && msg.contains("unknown field `")
        && let Some(t) = table_at(text, line)
    {
        return StudyError::Scenario { key: t, reason: format!("{msg} (line {line})") };
    }
    let field = ["unknown field `", "missing field `", "duplicate key `"]
        .iter()
        .find_map(|p| msg.split_once(p).and_then(|(_, rest)| rest.split_once('`')))
        .map(|(f, _)| f.to_string())
        // A wrong value: the key is the one assigned on the error's line.
        .or_else(|| {
            let l = text.lines().nth(line - 1)?.trim();
            let (k, _) = l.split_once('=').filter(|_| !l.starts_with('['))?;
            Some(k.trim().trim_matches('"').to_string())
        });
    let key = match (table, field) {
        (Some(t), Some(f)) => format!("{t}.{f}"),
        (None, Some(f)) => f,
        (Some(t), None) => t,
        (None, None) => format!("line {line}"),
    };
    StudyError::Scenario { key, reason: format!("{msg} (line {line})") }
}

/// The dotted name of the table that line `line` (1-based) belongs to, arrays of tables
/// indexed (`vehicle[2]`, `vehicle[2].axle[0]`); `None` before the first header.
pub fn table_at(text: &str, line: usize) -> Option<String> {
    use std::collections::HashMap;
    // Entries seen per array path ("vehicle", "vehicle[1].axle"), and each array's current
    // entry label, so that a nested name resolves under its parent's current entry.
    let mut counts: HashMap<String, usize> = HashMap::new();
    let mut last: HashMap<String, String> = HashMap::new();
    let resolve = |name: &str, last: &HashMap<String, String>| -> String {
        match name.rsplit_once('.') {
            Some((parent, child)) => match last.get(parent) {
                Some(p) => format!("{p}.{child}"),
                None => name.to_string(),
            },
            None => name.to_string(),
        }
    };
    let mut current = None;
    for l in text.lines().take(line) {
        let t = l.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split_once("]]")).map(|p| p.0) {
            let name = name.trim();
            let path = resolve(name, &last);
            let n = counts.entry(path.clone()).or_insert(0);
            let label = format!("{path}[{n}]");
            *n += 1;
            last.insert(name.to_string(), label.clone());
            current = Some(label);
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split_once(']')).map(|p| p.0)
        {
            current = Some(resolve(name.trim(), &last));
        }
    }
    current
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The issue's example file, shared with the CLI's `daf pass` tests.
    pub(crate) const ISSUE_EXAMPLE: &str = include_str!("../../../scenarios/pass-yang-yau.toml");

    #[test]
    fn the_issue_example_runs_and_gives_yang_and_yau() {
        let s = PassScenario::from_toml(ISSUE_EXAMPLE).unwrap();
        let r = run_pass(&s, Path::new(".")).unwrap();
        let m = r.measures[0];
        // Yang & Yau: 2.407 mm dynamic against 2.206 mm static; at dt = 1 ms within 0.5 %.
        assert!((m.d_max_m * 1e3 / 2.407 - 1.0).abs() < 0.005, "{}", m.d_max_m);
        // Observed 2.40692 mm (−3.3e-5); 5e-4: the published value's rounding is ±2.1e-4.
        assert!((m.d_max_m * 1e3 / 2.407 - 1.0).abs() < 5e-4, "{}", m.d_max_m);
        assert!((m.s_max_m * 1e3 / 2.206 - 1.0).abs() < 0.001);
        assert_eq!(r.response.t_s.len(), 901);
        assert_eq!(r.frequencies_hz.len(), 10);
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_key() {
        let bad = ISSUE_EXAMPLE.replace("inertia = 2.9", "inertia = 2.9\nspam = 1");
        let e = PassScenario::from_toml(&bad).unwrap_err().to_string();
        assert!(e.contains("bridge.spam"), "{e}");
        let bad = ISSUE_EXAMPLE.replace("mass = 5750.0", "mass = 5750.0\nwheels = 2");
        let e = PassScenario::from_toml(&bad).unwrap_err().to_string();
        assert!(e.contains("vehicle[0].wheels"), "{e}");
        let bad = ISSUE_EXAMPLE.replace("mass = 5750.0", "mass = -5750.0");
        let s = PassScenario::from_toml(&bad).unwrap();
        let e = run_pass(&s, Path::new(".")).unwrap_err();
        assert!(e.is_bad_input());
        assert!(e.to_string().contains("vehicle[0].mass"), "{e}");
        let bad = ISSUE_EXAMPLE.replace("dt = 0.001", "dt = 0.0");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("simulation.dt"), "{e}");
        let bad = ISSUE_EXAMPLE.replace("duration = 0.9", "duration = 1.0e6");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("simulation.duration"), "{e}");
        let bad = ISSUE_EXAMPLE.replace("span = 25.0", "span = 0.0");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("bridge.span"), "{e}");
        // A step longer than the whole run is refused.
        let bad = ISSUE_EXAMPLE.replace("dt = 0.001", "dt = 100.0");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("simulation.dt"), "{e}");
        // A duration that is not a whole number of steps is accepted: the step count rounds
        // up (0.9005 s at 1 ms: 901 steps, ending at 0.901 s) and a warning says where it ends.
        let odd = ISSUE_EXAMPLE.replace("duration = 0.9", "duration = 0.9005");
        let r = run_pass(&PassScenario::from_toml(&odd).unwrap(), Path::new(".")).unwrap();
        assert_eq!(r.response.t_s.len(), 902);
        assert!((r.duration_s - 0.901).abs() < 1e-12, "{}", r.duration_s);
        assert!(
            r.warnings.iter().any(|w| w.starts_with("simulation.duration") && w.contains("0.901")),
            "{:?}",
            r.warnings
        );
        // Physically meaningless input: a vehicle that crosses in a fraction of a step, a deck
        // whose first mode the step cannot follow, a span beyond any bridge.
        let fast = ISSUE_EXAMPLE.replace("speed = 27.7778", "speed = 1e9");
        assert_ne!(fast, ISSUE_EXAMPLE, "the example's speed line");
        let e = run_pass(&PassScenario::from_toml(&fast).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("vehicle[0].speed"), "{e}");
        let light = ISSUE_EXAMPLE.replace("mass_per_length = 2303.0", "mass_per_length = 1e-9");
        assert_ne!(light, ISSUE_EXAMPLE, "the example's mass line");
        let e = run_pass(&PassScenario::from_toml(&light).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("first mode"), "{e}");
        let huge = ISSUE_EXAMPLE.replace("span = 25.0", "span = 1e300");
        let e = run_pass(&PassScenario::from_toml(&huge).unwrap(), Path::new(".")).unwrap_err();
        assert!(
            e.is_bad_input()
                && e.to_string().contains("bridge.span")
                && !e.to_string().contains("singular"),
            "{e}"
        );
        // 0.9 s at 0.1 ms is 9000.000000000002 steps in floating point: accepted.
        let fine = ISSUE_EXAMPLE.replace("dt = 0.001", "dt = 0.0001");
        let r = run_pass(&PassScenario::from_toml(&fine).unwrap(), Path::new(".")).unwrap();
        assert_eq!(r.response.t_s.len(), 9001);
        // Two locations whose history.csv columns would have the same name.
        let bad = ISSUE_EXAMPLE.replace("locations = [0.5]", "locations = [0.5, 0.1234, 0.1235]");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("output.locations[2]"), "{e}");
        let ok = ISSUE_EXAMPLE.replace("locations = [0.5]", "locations = [0.5, 0.123, 0.124]");
        run_pass(&PassScenario::from_toml(&ok).unwrap(), Path::new(".")).unwrap();
        // Absurd magnitudes are bad input too (the run diverges or the modes do not resolve).
        let bad = ISSUE_EXAMPLE.replace("mass_per_length = 2303.0", "mass_per_length = 1e-300");
        let e = run_pass(&PassScenario::from_toml(&bad).unwrap(), Path::new(".")).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
    }

    #[test]
    fn keys_without_effect_are_warned_about() {
        let r = run_pass(&PassScenario::from_toml(ISSUE_EXAMPLE).unwrap(), Path::new(".")).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        let text = ISSUE_EXAMPLE.replace(
            "[simulation]",
            "[simulation]\nintegrator = \"newmark\"\nmodes = 4\napproach_length = 10.0",
        );
        let r = run_pass(&PassScenario::from_toml(&text).unwrap(), Path::new(".")).unwrap();
        assert_eq!(r.warnings.len(), 2, "{:?}", r.warnings);
        assert!(r.warnings[0].contains("simulation.modes"));
        assert!(r.warnings[1].contains("simulation.approach_length"));
    }

    /// Three vehicles; errors planted in the second must name `vehicle[1]` and the field.
    const THREE: &str = r#"
[[vehicle]]
model = "moving_force"
force = 1.0e5
speed = 20.0

[[vehicle]]
model = "sprung_mass"
mass = 5750.0
stiffness = 1.595e6
speed = 27.0

[[vehicle]]
model = "moving_force"
force = 2.0e5
speed = 25.0
"#;

    fn key_of(text: &str) -> String {
        match PassScenario::from_toml(text).unwrap_err() {
            StudyError::Scenario { key, reason } => format!("{key}: {reason}"),
            e => panic!("not a scenario error: {e}"),
        }
    }

    #[test]
    fn errors_inside_a_vehicle_name_that_vehicle_and_the_field() {
        let s = PassScenario::from_toml(THREE).unwrap();
        assert_eq!(s.vehicles.len(), 3);
        assert!(matches!(s.vehicles[1], VehicleConfig::SprungMass(_)));
        let e = key_of(&THREE.replace("speed = 27.0", "speeed = 27.0"));
        assert!(e.starts_with("vehicle[1].speeed:") && e.contains("(line 11)"), "{e}");
        let e = key_of(&THREE.replace("speed = 27.0", "speed = \"x\""));
        assert!(e.starts_with("vehicle[1].speed:") && e.contains("(line 11)"), "{e}");
        let e = key_of(&THREE.replace("stiffness = 1.595e6\n", ""));
        assert!(e.starts_with("vehicle[1].stiffness:"), "{e}");
        let e = key_of(&THREE.replace("force = 2.0e5", "force = true"));
        assert!(e.starts_with("vehicle[2].force:") && e.contains("(line 15)"), "{e}");
        let e = key_of(&THREE.replace("\"sprung_mass\"", "\"hovercraft\""));
        assert!(e.starts_with("vehicle[1].model:") && e.contains("hovercraft"), "{e}");
        let e = key_of(&THREE.replace("model = \"sprung_mass\"\n", ""));
        assert!(e.starts_with("vehicle[1].model:"), "{e}");
    }

    #[test]
    fn errors_inside_a_nested_axle_name_the_axle() {
        let text = r#"
[[vehicle]]
model = "moving_force"
force = 1.0e5
speed = 20.0

[[vehicle]]
model = "rigid_body"
speed = 20.0
pitch_inertia = 1.0e5
roll_inertia = 2.0e4

[[vehicle.axle]]
position = 0.0
load = 6.0e4
wheel_mass = 400.0
suspension_stiffness = 5.0e5
suspension_damping = 5.0e3
tyre_stiffness = 1.75e6
tyre_damping = 1.0e3
half_track = 0.9

[[vehicle.axle]]
position = 4.0
load = 1.0e5
wheel_mass = 400.0
suspension_stiffness = 5.0e5
suspension_damping = 5.0e3
tyre_stiffness = 1.75e6
tyre_damping = 1.0e3
half_track = 0.9
"#;
        PassScenario::from_toml(text).unwrap();
        let e = key_of(&text.replace("load = 1.0e5", "load = \"heavy\""));
        assert!(e.starts_with("vehicle[1].axle[1].load:") && e.contains("(line 25)"), "{e}");
        let e = key_of(&text.replace("position = 4.0", "position = 4.0\nspam = 1"));
        assert!(e.starts_with("vehicle[1].axle[1].spam:"), "{e}");
    }

    #[test]
    fn reading_vehicles_one_by_one_gives_what_serde_reads_whole() {
        // Every model through the per-vehicle path equals serde's own tagged reading.
        let mut text = String::from(THREE);
        for m in ["truck_2", "truck_3", "truck_4", "truck_5", "truck_6"] {
            text.push_str(&format!("\n[[vehicle]]\nmodel = \"{m}\"\nspeed = 22.0\nlane = 1\n"));
        }
        let ours = PassScenario::from_toml(&text).unwrap();
        let serde: PassScenario = toml::from_str(&text).unwrap();
        // `lateral_position` is read with the vehicles (here every vehicle's default, 0).
        assert_eq!(ours.lateral, vec![0.0; 8]);
        assert_eq!(PassScenario { lateral: Vec::new(), ..ours.clone() }, serde);
        assert_eq!(ours.vehicles.len(), 8);
    }

    #[test]
    fn an_unknown_table_is_named_once() {
        let e = key_of(&format!("{ISSUE_EXAMPLE}\n[foo]\nx = 1\n"));
        assert!(e.starts_with("foo: "), "{e}");
        let e = key_of(&ISSUE_EXAMPLE.replace("[simulation]", "[bridge.extra]\n[simulation]"));
        assert!(e.starts_with("bridge.extra: "), "{e}");
    }

    /// The reviewer's case: 100 kN on the issue's bridge, fast enough that the peak comes in
    /// free vibration after the force has left.
    fn force_run(speed: f64, duration: Option<f64>) -> PassResult {
        let mut s = PassScenario::from_toml(ISSUE_EXAMPLE).unwrap();
        s.vehicles = vec![VehicleConfig::MovingForce(crate::vehicle_config::MovingForceConfig {
            force: 1.0e5,
            speed,
            entry_time: 0.0,
            track: 0,
        })];
        s.simulation.duration = duration;
        s.simulation.dt = 1e-4;
        run_pass(&s, Path::new(".")).unwrap()
    }

    #[test]
    fn the_default_duration_keeps_the_free_vibration_peak() {
        // Without the tail (the run ending when the force leaves) DAF_N was 1.693, 2.213 and
        // DAF 1.028 at 100, 150, 358 m/s (dt 1 ms); with it the maxima are those of a 2 s run
        // to 2e-5, 6e-5, 1.9e-4 (printed: the undamped higher modes beat with the first over
        // the longer run); 5e-4 asserted, and at least 5 % above the run without the tail
        // (observed 7 %, 16 %, 14 %).
        for speed in [100.0f64, 150.0, 358.0] {
            let auto = force_run(speed, None);
            let long = force_run(speed, Some(2.0));
            let exit_only = force_run(speed, Some((25.0 / speed / 1e-4).ceil() * 1e-4));
            let (a, l, e) = (auto.measures[0], long.measures[0], exit_only.measures[0]);
            println!(
                "v {speed}: auto {} s DAF {} DAF_N {}; 2 s: {} {}; exit only: {} {}",
                auto.duration_s, a.daf, a.daf_n, l.daf, l.daf_n, e.daf, e.daf_n
            );
            let (got, want, short) =
                if speed > 300.0 { (a.daf, l.daf, e.daf) } else { (a.daf_n, l.daf_n, e.daf_n) };
            assert!((got / want - 1.0).abs() < 5e-4, "v {speed}: {got} vs {want}");
            assert!(got > 1.05 * short, "v {speed}: {got} vs {short} without the tail");
            // The tail is two periods of the first mode, on whole steps.
            let f1 = auto.frequencies_hz[0];
            let tail = auto.duration_s - 25.0 / speed;
            assert!(tail >= 2.0 / f1 - 1e-12 && tail < 2.0 / f1 + 1e-4, "tail {tail}");
        }
    }

    #[test]
    fn table_names_count_arrays_of_tables() {
        let text = "[bridge]\nspan = 1\n[[vehicle]]\na = 1\n[[vehicle]]\n[[vehicle.axle]]\nx = 1\n";
        assert_eq!(table_at(text, 2).as_deref(), Some("bridge"));
        assert_eq!(table_at(text, 4).as_deref(), Some("vehicle[0]"));
        assert_eq!(table_at(text, 5).as_deref(), Some("vehicle[1]"));
        assert_eq!(table_at(text, 7).as_deref(), Some("vehicle[1].axle[0]"));
    }
}
