//! The boundary between the study and the physics: the scenario sections that configure
//! `daf-sim`, the shared per-study context (bridge, traffic model and road generators built
//! once), and [`run_sample`].
//!
//! A sample of class `c`, index `i`: one traffic window from the cellular automaton (its own
//! stream), each vehicle a fleet type with its GVW varied (its own stream), one road profile of
//! class `c` over approach, bridge and exit (its own stream), and one coupled run recording the
//! maxima of D_dyn, D_sta and ΔD at every output location.

use std::time::Instant;

use daf_sim::coupling::{Activation, CoupledSolver, SolverOptions};
use daf_sim::fleet::VehicleType;
use daf_sim::integrate::Integrator;
use daf_sim::response::{DafMeasures, PeakRecorder, Recorder};
use daf_sim::roughness::{ProfileGenerator, TrackModel};
use daf_sim::traffic::wim::{self, WimSource, WimSourceOptions, WindowChoice};
use daf_sim::traffic::{Traffic, sample_window};
use daf_sim::{LaneChange, LateralPath, Road, SmoothRoad, Vehicle};
use rand::rngs::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::StudyError;
use crate::deck::{BuiltDeck, DeckModel};
pub use crate::fleet_config::FleetSection;
use crate::roughness_config::{RoughnessConfig, TrackModelDef};
use crate::scenario::Scenario;
use crate::seeds::{Component, sample_rng};
use crate::simulation::IntegratorName;

/// `[traffic]`: the cellular automaton and the sample window (`docs/traffic.md`).
pub use crate::traffic_config::TrafficSection;
use crate::traffic_config::TrafficSource;

/// `[roughness]`: profile options shared by every class; the class comes from
/// `study.classes`, the phases from the sample's own stream, the lanes from `traffic.lanes`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoughnessSection {
    /// Waviness `w` of `G_d(n) = G_d(n0) (n/n0)^-w`.
    pub waviness: f64,
    /// Lower end of the band, cycle/m.
    pub n_min: f64,
    /// Upper end of the band, cycle/m.
    pub n_max: f64,
    /// Grid spacing of the generated profile, m.
    pub dx: f64,
    /// Left and right wheel tracks: `"identical"`, `"independent"` or `"coherent"`.
    #[serde(with = "TrackModelDef")]
    pub tracks: TrackModel,
    /// Distance between lane centres, m, where `bridge.lanes` does not give them.
    pub lane_width: f64,
    /// Distance between a lane's two wheel paths, m.
    pub wheel_gauge: f64,
    /// Tyre-patch smoothing length, m (none if absent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub patch_length: Option<f64>,
}

impl Default for RoughnessSection {
    fn default() -> Self {
        let r = RoughnessConfig::default();
        Self {
            waviness: r.waviness,
            n_min: r.n_min,
            n_max: r.n_max,
            dx: r.dx,
            tracks: r.tracks,
            lane_width: r.lane_width,
            wheel_gauge: r.wheel_gauge,
            patch_length: r.patch_length,
        }
    }
}

/// `[simulation]`: the coupled solver of a study sample. Vehicles are always activated on the
/// approach (`approach_length` before the bridge) and dropped when they leave it. A sample is
/// simulated until the last vehicle of its window that reached the deck has left it, plus a
/// free-vibration tail of `tail_periods` periods of the first bending mode (see [`run_sample`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSection {
    /// Time step, s.
    pub dt: f64,
    /// `"newmark"` (full FE system) or `"modal"` (`modes` modes).
    pub integrator: IntegratorName,
    /// Modes kept by `integrator = "modal"`.
    pub modes: usize,
    /// Relative tolerance of the wheel–deck coupling iteration.
    pub tolerance: f64,
    /// Most coupling passes per step.
    pub max_iterations: usize,
    /// Rigid rough run-up before the bridge on which each vehicle settles, m (the paper: 25).
    pub approach_length: f64,
    /// Free vibration simulated after the last axle has left the deck, in periods of the first
    /// bending mode (`tail_periods / f1` seconds): the maxima of docs/model.md §5 are taken over the
    /// whole response, and once the deck is unloaded ΔD = D_dyn.
    pub tail_periods: f64,
    /// s: how long a vehicle takes to move across into its new lane, from the automaton
    /// update in which it changed lane (default 1, one update).
    pub lane_change_duration: f64,
}

/// Longest a sample is followed past its traffic window, s: a vehicle that stands still on the
/// deck when the window ends (a jam; its trajectory is extrapolated at speed 0) never leaves it.
pub const MAX_OVERRUN_S: f64 = 60.0;

/// Most time steps one sample may take (`(traffic.duration + MAX_OVERRUN_S) / simulation.dt`).
pub const MAX_STEPS: f64 = 1e8;

impl Default for SimulationSection {
    fn default() -> Self {
        // The solver's own defaults (chosen by measured accuracy and speed, docs/bridge.md).
        let o = SolverOptions::default();
        let (integrator, modes) = match o.integrator {
            Integrator::Newmark => (IntegratorName::Newmark, 10),
            Integrator::Modal { modes } => (IntegratorName::Modal, modes),
        };
        Self {
            dt: o.dt,
            integrator,
            modes,
            tolerance: o.tolerance,
            max_iterations: o.max_iterations,
            approach_length: 25.0,
            tail_periods: 2.0,
            lane_change_duration: 1.0,
        }
    }
}

impl SimulationSection {
    /// The time stepping of the built-in scenario on the paper's grillage: 30 modes (the
    /// convergence study in docs/bridge.md).
    pub fn paper_deck() -> Self {
        Self { modes: GRILLAGE_MODES, ..Self::default() }
    }
}

/// Modes the built-in scenario keeps on the grillage.
pub const GRILLAGE_MODES: usize = 30;

/// ISO 8608 class labels the study accepts.
pub const CLASSES: [&str; 9] = ["none", "A", "B", "C", "D", "E", "F", "G", "H"];

/// Whether `c` is a roughness class label.
pub fn is_known_class(c: &str) -> bool {
    CLASSES.contains(&c)
}

/// Range checks of the physics sections, by building them (errors name the key).
pub fn validate(sc: &Scenario) -> Result<(), StudyError> {
    StudyContext::build_parts(sc).map(|_| ())
}

/// A road generator per class (`None`: smooth).
type Generators = Vec<(String, Option<ProfileGenerator>)>;

/// What every sample of a study shares: the validated scenario, the bridge (built once), the
/// checked traffic model, the fleet type of each traffic class and a road generator per class.
pub struct StudyContext {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The deck (built once).
    pub bridge: BuiltDeck,
    /// m: lane centres across the deck, slow lane first.
    pub lanes: Vec<f64>,
    /// The checked traffic model.
    pub traffic: Traffic,
    /// Fleet type of each traffic class.
    pub types: Vec<&'static VehicleType>,
    /// The weigh-in-motion record, with `traffic.source = "wim"`.
    pub wim: Option<WimSource>,
    /// Road generator per roughness class.
    generators: Generators,
    /// Solver options of a sample (duration set per sample).
    pub solver: SolverOptions,
    /// One-line warnings on the physics (a time step that filters the highest retained mode
    /// or a wheel's hop), for the CLI to print.
    pub warnings: Vec<String>,
    /// First bending frequency of the bridge, Hz.
    pub f1_hz: f64,
}

struct Parts {
    warnings: Vec<String>,
    bridge: BuiltDeck,
    lanes: Vec<f64>,
    traffic: Traffic,
    types: Vec<&'static VehicleType>,
    wim: Option<WimSource>,
    generators: Generators,
    solver: SolverOptions,
}

impl StudyContext {
    /// Validate the scenario and build what the samples share.
    pub fn new(mut scenario: Scenario) -> Result<Self, StudyError> {
        scenario.validate_keys()?;
        let p = Self::build_parts(&scenario)?;
        // A screened record's days: `screening.days` resolved to the count of calendar days
        // used (0: all of them), so that shards and the manifest see the number.
        if let Some(w) = &p.wim
            && scenario.study.method == crate::scenario::StudyMethod::Screened
        {
            scenario.screening.days = crate::screen::record_days(scenario.screening.days, w)?;
        }
        let f1_hz = p.bridge.frequencies().first().copied().unwrap_or(f64::NAN);
        Ok(Self {
            scenario,
            bridge: p.bridge,
            lanes: p.lanes,
            traffic: p.traffic,
            types: p.types,
            wim: p.wim,
            generators: p.generators,
            solver: p.solver,
            warnings: p.warnings,
            f1_hz,
        })
    }

    fn build_parts(sc: &Scenario) -> Result<Parts, StudyError> {
        let s = &sc.simulation;
        let bridge = sc.bridge.build(s.modes.max(2))?;
        let traffic = sc.traffic.validate()?;
        let types = traffic
            .classes
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let field = daf_sim::error::ClassField::Type;
                daf_sim::fleet::lookup(&c.name, daf_sim::error::Param::Class { class: i, field })
            })
            .collect::<Result<Vec<_>, _>>()?;
        sc.fleet.gvw.validate()?;
        let wim = match sc.traffic.source {
            TrafficSource::Wim => Some(wim_source(sc, bridge.length())?),
            TrafficSource::Automaton => None,
        };
        if let Some(w) = &wim
            && sc.study.method == crate::scenario::StudyMethod::Screened
        {
            crate::screen::record_days(sc.screening.days, w)?;
        }
        let bad = |key: &str, reason: String| StudyError::Scenario { key: key.into(), reason };
        let half_track = types
            .iter()
            .flat_map(|t| t.params.axles.iter().map(|a| a.half_track))
            .fold(0.0, f64::max);
        let lanes =
            sc.bridge.lane_centres(sc.traffic.lanes, sc.roughness.lane_width, half_track)?;
        if !(s.lane_change_duration.is_finite()
            && s.lane_change_duration > 0.0
            && s.lane_change_duration <= 60.0)
        {
            return Err(bad(
                "simulation.lane_change_duration",
                format!("{} s is not in (0, 60]", s.lane_change_duration),
            ));
        }
        let girders = bridge.girders().len();
        for (i, t) in sc.fit.targets.iter().enumerate() {
            if let Some(crate::fits::Target::Girder(j)) = crate::fits::Target::parse(t)
                && (sc.bridge.model == DeckModel::Beam || j > girders)
            {
                return Err(bad(
                    &format!("fit.targets[{i}]"),
                    format!("girder {j} does not exist (the deck has {girders} girders)"),
                ));
            }
        }
        let integrator = match s.integrator {
            IntegratorName::Newmark => Integrator::Newmark,
            IntegratorName::Modal => {
                let dofs = bridge.n_modes();
                if s.modes == 0 || s.modes > dofs {
                    return Err(bad(
                        "simulation.modes",
                        format!("{} is not between 1 and the bridge's {dofs} DOFs", s.modes),
                    ));
                }
                Integrator::Modal { modes: s.modes }
            }
        };
        if !(s.tail_periods.is_finite() && (0.0..=1000.0).contains(&s.tail_periods)) {
            return Err(bad(
                "simulation.tail_periods",
                format!("{} is not between 0 and 1000", s.tail_periods),
            ));
        }
        // The longest a sample can run: the window, the overrun cap and the tail.
        let f1 = bridge.frequencies().first().copied().unwrap_or(f64::NAN);
        let longest = sc.traffic.duration + MAX_OVERRUN_S + s.tail_periods / f1;
        if s.dt.is_finite() && s.dt > 0.0 && longest / s.dt > MAX_STEPS {
            return Err(bad(
                "simulation.dt",
                format!(
                    "{} s is too small: a sample of up to {longest:.1} s would take more than \
                     {MAX_STEPS:e} steps",
                    s.dt
                ),
            ));
        }
        let solver = SolverOptions {
            dt: s.dt,
            duration: sc.traffic.duration,
            integrator,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            activation: Activation::Approach { length_m: s.approach_length },
        };
        solver.validate()?;
        // The road covers the rearmost wheel at activation to the front wheel when the last
        // axle leaves the deck, with 5 m to spare at each end.
        let wheelbase = types
            .iter()
            .map(|t| t.params.axles.last().map_or(0.0, |a| a.position))
            .fold(wim.as_ref().map_or(0.0, WimSource::max_wheelbase), f64::max);
        let x_start = -(s.approach_length + wheelbase + 5.0);
        let length = bridge.length() + wheelbase + 5.0 - x_start;
        let r = &sc.roughness;
        let generators = sc
            .study
            .classes
            .iter()
            .map(|c| {
                let cfg = RoughnessConfig {
                    class: c.clone(),
                    waviness: r.waviness,
                    n_min: r.n_min,
                    n_max: r.n_max,
                    dx: r.dx,
                    tracks: r.tracks,
                    lanes: sc.traffic.lanes,
                    lane_width: r.lane_width,
                    lane_centres: Some(lanes.clone()),
                    wheel_gauge: r.wheel_gauge,
                    patch_length: r.patch_length,
                    ..RoughnessConfig::default()
                };
                let g = match cfg.spec()? {
                    None => None,
                    Some(spec) => Some(ProfileGenerator::new(&spec, x_start, length)?),
                };
                Ok((c.clone(), g))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let modes = match solver.integrator {
            Integrator::Modal { modes } => Some(modes),
            Integrator::Newmark => None,
        };
        let mut warnings = crate::resolution::check_deck(bridge.as_ref(), s.dt, modes)?;
        for t in &types {
            warnings.extend(crate::resolution::check_wheels(&t.params, s.dt, t.name));
        }
        Ok(Parts { warnings, bridge, lanes, traffic, types, wim, generators, solver })
    }

    /// Rows of `samples.csv` per sample and location: each girder and the section on a
    /// grillage, the section alone on a line beam.
    pub fn outputs_per_location(&self) -> usize {
        match self.bridge.girders().len() {
            0 => 1,
            n => n + 1,
        }
    }

    /// The bridge's span, m.
    pub fn span(&self) -> f64 {
        self.bridge.length()
    }

    /// The bridge's bending frequencies, Hz (ascending).
    pub fn frequencies(&self) -> Vec<f64> {
        self.bridge.frequencies().to_vec()
    }

    pub(crate) fn generator(&self, class: &str) -> Option<&ProfileGenerator> {
        self.generators.iter().find(|(c, _)| c == class).and_then(|(_, g)| g.as_ref())
    }
}

/// One sample's results.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleResult {
    /// Roughness class label.
    pub class: String,
    /// Sample index within the class.
    pub sample: usize,
    /// One entry per output location, in the scenario's order (the solver's own measures).
    pub locations: Vec<DafMeasures>,
    /// Vehicles that acted on the bridge in the window.
    pub vehicles: usize,
    /// Most vehicles on the span at once.
    pub max_on_span: usize,
    /// Heaviest gross vehicle weight in the sample, N.
    pub heaviest_gvw_n: f64,
    /// Lane (0 = slow) in which the heaviest vehicle crossed.
    pub heaviest_lane: usize,
    /// Wheel contact-loss events.
    pub contact_losses: u64,
    /// Coupled-solver time steps (a cost figure).
    pub steps: usize,
    /// Wall time generating traffic, fleet and road, s (not written to `samples.csv`).
    pub traffic_s: f64,
    /// Wall time of the coupled dynamics, s (not written to `samples.csv`).
    pub dynamics_s: f64,
}

/// A sample's ΔD history at every output location, for Fig. 7.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleHistory {
    /// Roughness class label.
    pub class: String,
    /// Sample index.
    pub sample: usize,
    /// Output fractions.
    pub fractions: Vec<f64>,
    /// Times, s.
    pub t_s: Vec<f64>,
    /// `dd_m[k][n]`: D_dyn − D_sta at location k and time n, m.
    pub dd_m: Vec<Vec<f64>>,
}

/// Run sample `index` of roughness class `class`.
///
/// The sample holds the vehicles of its traffic window whose front axle reaches the deck within
/// the window (`traffic.duration`); it is simulated from the window's start until the last of
/// them has left the deck ([`last_exit`]), plus `simulation.tail_periods / f1` of free vibration,
/// so no crossing is cut short.
pub fn run_sample(
    ctx: &StudyContext,
    class: &str,
    index: usize,
) -> Result<SampleResult, StudyError> {
    run(ctx, class, index, false).map(|(r, _)| r)
}

/// Run sample `index` of `class` and keep its ΔD history (the report's example samples).
pub fn run_sample_with_history(
    ctx: &StudyContext,
    class: &str,
    index: usize,
) -> Result<(SampleResult, SampleHistory), StudyError> {
    run(ctx, class, index, true).map(|(r, h)| (r, h.expect("history requested")))
}

/// Records the peaks and, every `every` steps, ΔD at each location (the example histories).
struct ExampleRecorder {
    peaks: PeakRecorder,
    every: usize,
    n: usize,
    t_s: Vec<f64>,
    dd_m: Vec<Vec<f64>>,
}

impl Recorder for ExampleRecorder {
    fn start(&mut self, outputs: &[daf_sim::response::OutputPoint]) {
        self.peaks.start(outputs);
        self.dd_m = vec![Vec::new(); outputs.len()];
    }
    fn record(&mut self, t: f64, dynamic_m: &[f64], static_m: &[f64]) {
        self.peaks.record(t, dynamic_m, static_m);
        if self.n % self.every == 0 {
            self.t_s.push(t);
            for (k, (d, s)) in dynamic_m.iter().zip(static_m).enumerate() {
                self.dd_m[k].push(d - s);
            }
        }
        self.n += 1;
    }
}

/// A window vehicle's lateral path: at its first lane's centre, moving across over
/// `duration` seconds from the start of each automaton update in which it changed lane.
fn lateral_path(v: &daf_sim::traffic::WindowVehicle, lanes: &[f64], duration: f64) -> LateralPath {
    let lane0 = v.lane_changes.first().map_or(v.lane, |c| c.from);
    let mut path = LateralPath::in_lane(lane0, lanes[lane0]);
    path.changes = v
        .lane_changes
        .iter()
        .map(|c| LaneChange { t_start: c.t_start, duration, lane: c.to, y: lanes[c.to] })
        .collect();
    path
}

/// When the last axle of the last of `vehicles` has left a deck of length `span`, s: for each
/// vehicle the first `t` with `x(t) − rear offset ≥ span`, by bisection on its (non-decreasing)
/// trajectory; at most `window + MAX_OVERRUN_S` for a vehicle that stands still on the deck.
pub fn last_exit(vehicles: &[Box<dyn Vehicle>], span: f64, window: f64) -> f64 {
    let limit = window + MAX_OVERRUN_S;
    vehicles
        .iter()
        .map(|v| {
            let target = span + v.rear_offset();
            let tr = v.trajectory();
            if tr.position(limit) < target {
                return limit;
            }
            let (mut lo, mut hi) = (0.0, limit);
            if tr.position(lo) >= target {
                return lo;
            }
            // 60 halvings of ≤ 72 s: far below the time step.
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if tr.position(mid) >= target {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        })
        .fold(0.0, f64::max)
}

/// Most vehicles with any axle on the deck at once, checked every 0.05 s of the simulated time.
fn max_on_span(vehicles: &[Box<dyn Vehicle>], span: f64, duration: f64) -> usize {
    let spans: Vec<f64> = vehicles.iter().map(|v| v.rear_offset()).collect();
    let n = (duration / 0.05).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * 0.05;
            vehicles
                .iter()
                .zip(&spans)
                .filter(|(v, w)| {
                    let x = v.trajectory().position(t);
                    x > 0.0 && x - **w < span
                })
                .count()
        })
        .max()
        .unwrap_or(0)
}

/// Most redraws of a traffic window that loads no part of the deck.
const MAX_REDRAWS: usize = 20;

fn run(
    ctx: &StudyContext,
    class: &str,
    index: usize,
    keep: bool,
) -> Result<(SampleResult, Option<SampleHistory>), StudyError> {
    let sc = &ctx.scenario;
    let seed = sc.study.seed;
    let t0 = Instant::now();
    let mut rng = sample_rng(seed, class, index, Component::Traffic);
    let approach = sc.simulation.approach_length;
    let (mut vehicles, duration) = match &ctx.wim {
        Some(wim) => wim_vehicles(ctx, wim, index, &mut rng)?,
        None => automaton_vehicles(ctx, class, index, approach, &mut rng)?,
    };
    // The window's vehicles that never reach the deck in it only stand on the approach, where
    // they do not load the bridge; their crossings belong to a later window. The others are
    // followed until they have left the deck (their trajectories extrapolate at the last speed).
    vehicles.retain(|v| v.trajectory().position(duration) > 0.0);
    let end = last_exit(&vehicles, ctx.span(), duration) + sc.simulation.tail_periods / ctx.f1_hz;
    let gvw = |v: &dyn Vehicle| (0..v.n_contacts()).map(|j| v.static_load(j)).sum::<f64>();
    let heaviest_gvw_n = vehicles.iter().map(|v| gvw(v.as_ref())).fold(0.0, f64::max);
    // The lane the heaviest vehicle enters the deck in (the first of equals).
    let heaviest_lane = vehicles
        .iter()
        .find(|v| gvw(v.as_ref()) == heaviest_gvw_n)
        .map_or(0, |v| v.lateral_path().lane0.unwrap_or(v.contact_track(0) / 2));
    let road: Box<dyn Road> = match ctx.generator(class) {
        None => Box::new(SmoothRoad),
        Some(g) => {
            let mut rrng = sample_rng(seed, class, index, Component::Roughness);
            Box::new(g.sample(&mut rrng))
        }
    };
    let traffic_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let opts = SolverOptions { duration: end, ..ctx.solver };
    let fr = &sc.output.locations;
    let mut solver = CoupledSolver::new(ctx.bridge.as_ref(), &opts, fr)?;
    let every = ((0.01 / opts.dt).round() as usize).max(1);
    let mut rec = ExampleRecorder {
        peaks: PeakRecorder::default(),
        every,
        n: 0,
        t_s: Vec::new(),
        dd_m: Vec::new(),
    };
    let stats = if keep {
        solver.run(&mut vehicles, road.as_ref(), &mut rec)?
    } else {
        solver.run(&mut vehicles, road.as_ref(), &mut rec.peaks)?
    };
    let dynamics_s = t1.elapsed().as_secs_f64();
    let locations = rec.peaks.measures();
    let result = SampleResult {
        class: class.to_string(),
        sample: index,
        locations,
        vehicles: vehicles.len(),
        max_on_span: max_on_span(&vehicles, ctx.span(), end),
        heaviest_gvw_n,
        heaviest_lane,
        contact_losses: stats.contact_losses,
        steps: stats.steps as usize,
        traffic_s,
        dynamics_s,
    };
    // The example histories are the sections' (a beam's only output).
    let sections: Vec<usize> =
        (0..solver.outputs().len()).filter(|&k| solver.outputs()[k].girder.is_none()).collect();
    let history = keep.then(|| SampleHistory {
        class: class.to_string(),
        sample: index,
        fractions: fr.clone(),
        t_s: rec.t_s,
        dd_m: sections.iter().map(|&k| std::mem::take(&mut rec.dd_m[k])).collect(),
    });
    Ok((result, history))
}

/// The vehicles of an automaton window, their GVW varied from the sample's fleet stream, and
/// the window's length, s.
fn automaton_vehicles(
    ctx: &StudyContext,
    class: &str,
    index: usize,
    approach: f64,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Box<dyn Vehicle>>, f64), StudyError> {
    let sc = &ctx.scenario;
    let seed = sc.study.seed;
    let mut window = sample_window(&ctx.traffic, ctx.span(), approach, rng)?;
    // A window whose vehicles all stay on the approach puts no load on the deck, and its DAF is
    // undefined (0/0). Such a window is redrawn from the continuing traffic stream (a fresh
    // automaton run), so the sample stays a function of its own stream alone.
    let mut redraws = 0;
    while !window.vehicles.iter().any(|v| v.trajectory.position(window.duration) > 0.0) {
        redraws += 1;
        if redraws > MAX_REDRAWS {
            return Err(StudyError::Scenario {
                key: "traffic.flow".into(),
                reason: format!(
                    "class {class} sample {index}: {MAX_REDRAWS} traffic windows in a row put no \
                     vehicle on the bridge; raise the flow or traffic.duration"
                ),
            });
        }
        window = sample_window(&ctx.traffic, ctx.span(), approach, rng)?;
    }
    let mut frng = sample_rng(seed, class, index, Component::Fleet);
    let mut vehicles: Vec<Box<dyn Vehicle>> = Vec::with_capacity(window.vehicles.len());
    for v in &window.vehicles {
        let ty = ctx.types[v.class];
        let veh = if sc.fleet.vary_gvw {
            ty.build_varied(v.trajectory.clone(), v.lane, &sc.fleet.gvw, &mut frng)?
        } else {
            ty.build(v.trajectory.clone(), v.lane)?
        };
        let path = lateral_path(v, &ctx.lanes, sc.simulation.lane_change_duration);
        vehicles.push(Box::new(veh.with_lateral(path)));
    }
    Ok((vehicles, window.duration))
}

/// The vehicles of a window of the record (`traffic.source = "wim"`): each with its recorded
/// axle loads (no GVW variation), lane, arrival time and speed; the window drawn from the
/// sample's traffic stream or taken in turn (`traffic.wim.windows`).
fn wim_vehicles(
    ctx: &StudyContext,
    wim: &WimSource,
    index: usize,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<Box<dyn Vehicle>>, f64), StudyError> {
    let choice = ctx.scenario.traffic.wim.as_ref().map(|w| w.windows).unwrap_or_default();
    let window = wim.window(choice, index, rng)?;
    let mut vehicles: Vec<Box<dyn Vehicle>> = Vec::with_capacity(window.vehicles.len());
    for v in &window.vehicles {
        // At its lane's centre, moved across by its recorded transverse position (a line beam
        // has no use for either).
        let y = ctx.lanes[v.lane] + v.lateral_offset_m.unwrap_or(0.0);
        vehicles.push(Box::new(v.build()?.with_lateral(LateralPath::in_lane(v.lane, y))));
    }
    Ok((vehicles, window.duration))
}

/// Read and check the record of `[traffic.wim]` for the deck of `span` m.
fn wim_source(sc: &Scenario, span: f64) -> Result<WimSource, StudyError> {
    let bad = |key: &str, reason: String| StudyError::Scenario { key: key.into(), reason };
    let Some(w) = sc.traffic.wim.as_ref() else {
        return Err(bad("traffic.wim", "source = \"wim\" needs a [traffic.wim] table".into()));
    };
    let bytes = std::fs::read(&w.file)
        .map_err(|e| bad("traffic.wim.file", format!("cannot read {}: {e}", w.file)))?;
    let set = wim::parse(
        &bytes,
        w.format,
        &wim::ReadOptions { origin: w.file.clone(), skip_bad: w.skip_bad },
    )?;
    let opts = WimSourceOptions {
        direction: w.direction,
        lanes: sc.traffic.lanes,
        span,
        approach: sc.simulation.approach_length,
        duration: sc.traffic.duration,
        window_start: sc.traffic.window_start,
        min_vehicles: sc.traffic.min_vehicles,
        centre_transverse_m: w.centre_transverse,
    };
    let src = WimSource::new(&set, &opts)?;
    if w.windows == WindowChoice::Sequential && sc.study.samples > src.windows() {
        return Err(bad(
            "study.samples",
            format!(
                "{} samples, but {} holds {} window(s) and traffic.wim.windows = \"sequential\" \
                 takes each once",
                sc.study.samples,
                w.file,
                src.windows()
            ),
        ));
    }
    Ok(src)
}

#[cfg(test)]
mod tests {
    use super::*;
    use daf_sim::Trajectory;

    fn truck(name: &str, speed: f64, entry_time: f64) -> Box<dyn Vehicle> {
        let t = Trajectory::Constant { speed, entry_time };
        Box::new(daf_sim::fleet::find(name).unwrap().build(t, 0).unwrap())
    }

    /// At constant speed the last axle leaves a deck of length L at `entry + (L + rear)/v`
    /// (closed form); the bisection must find it to well below a time step.
    #[test]
    fn last_exit_is_the_closed_form_crossing_time() {
        let a = truck("truck_2", 20.0, 1.0);
        let b = truck("truck_5", 15.0, 3.0);
        let rear = |v: &dyn Vehicle| v.rear_offset();
        let (ra, rb) = (rear(a.as_ref()), rear(b.as_ref()));
        assert!(ra > 2.0 && rb > ra, "{ra} {rb}");
        let want = (1.0 + (30.0 + ra) / 20.0f64).max(3.0 + (30.0 + rb) / 15.0);
        let got = last_exit(&[a, b], 30.0, 12.0);
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        // A vehicle that stands still on the deck is followed at most MAX_OVERRUN_S past the
        // window.
        let stopped = Box::new(
            daf_sim::fleet::find("truck_2")
                .unwrap()
                .build(Trajectory::Sampled { t: vec![0.0, 1.0], x: vec![10.0, 10.0] }, 0)
                .unwrap(),
        ) as Box<dyn Vehicle>;
        assert_eq!(last_exit(&[stopped], 30.0, 12.0), 12.0 + MAX_OVERRUN_S);
    }
}
