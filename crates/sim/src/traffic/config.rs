//! The automaton's typed parameters ([`TrafficConfig`]), their defaults (the paper's case),
//! and their validation into the checked [`Traffic`] that the automaton runs on. The scenario's
//! `[traffic]` table (serde, `traffic.source`, `[traffic.wim]`) is read by `daf-study`
//! (`daf_study::traffic_config`); the errors here name the parameters by
//! [`Param`], which the callers render as their own keys.

use crate::error::{ClassField, Param, TrafficParam};
use crate::{SimError, fleet};

/// One class of vehicle in the traffic mix. The automaton only needs its length (how many cells
/// it covers) and its share; the dynamics look the vehicle up by `name` in the fleet, and its
/// length and front overhang default to that type's.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleClass {
    /// Fleet type name (see `daf_sim::fleet`).
    pub name: String,
    /// Bumper-to-bumper length, m (default: the fleet type's). The vehicle covers
    /// `ceil(length / cell_length)` cells; it must hold the type's axles
    /// (`length ≥ front_overhang + last axle position`).
    pub length: Option<f64>,
    /// Share of the mix (any non-negative weights; they are normalised).
    pub share: f64,
    /// Distance from the front bumper back to the front axle, m (default: the fleet type's).
    /// The trajectory handed to the dynamics is that of the front axle.
    pub front_overhang: Option<f64>,
}

/// Shares (%) of the default mix by axle count, 2 to 6 axles, in the order of
/// [`fleet::DEFAULT_NAMES`]: the BTLS example data for Auxerre (France), direction 1
/// (2/3/4/5 axles: 23.0/2.8/31.7/42.5 %), with 2 % moved from the 5-axle to the 6-axle type
/// because the fleet offers one and the paper's mix runs to six axles. Names, lengths and
/// overhangs come from the fleet library, so nothing here restates them.
pub const DEFAULT_SHARES: [f64; 5] = [23.0, 2.8, 31.7, 40.5, 2.0];

/// Longest vehicle a class may be, m: longer than any road vehicle (European road trains are
/// 25.25 m, Australian ones 53.5 m), short enough that its cells stay a small number.
pub const MAX_VEHICLE_LENGTH: f64 = 100.0;

/// Most automaton updates a warm-up, a window or the search for one may take (a window of
/// 10⁷ one-second updates is 116 days): keeps step counts far from integer overflow.
pub const MAX_STEPS: f64 = 1e7;

/// Most cells of the automaton, all lanes together (10⁷: 25 000 km of three-lane road at
/// 7.5 m): keeps the occupancy tables within a few tens of MB.
pub const MAX_CELLS: f64 = 1e7;

/// The default classes: the fleet's default types ([`fleet::DEFAULT_NAMES`]) with their
/// lengths and front overhangs, and the shares of [`DEFAULT_SHARES`].
pub fn default_classes() -> Vec<VehicleClass> {
    fleet::DEFAULT_NAMES
        .iter()
        .zip(DEFAULT_SHARES)
        .map(|(&name, share)| {
            let ty = fleet::find(name).expect("the fleet defines its default names");
            VehicleClass {
                name: name.to_string(),
                length: Some(ty.length),
                share,
                front_overhang: Some(ty.front_overhang),
            }
        })
        .collect()
}

/// Which road the automaton runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Boundary {
    /// An open road: vehicles arrive at the upstream end with the headway model and leave at
    /// the downstream end.
    #[default]
    Open,
    /// A ring of `ring_length` metres holding `density` vehicles per km in each lane.
    Ring,
}

/// When the window of a sample starts, once the warm-up is over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WindowStart {
    /// At the first update at which no vehicle has any part on the bridge or on its approach
    /// (`-approach_length ..= span`): the bridge starts at rest and unloaded, as the coupled
    /// solver assumes, and every vehicle meets the whole approach.
    #[default]
    Empty,
    /// At the first update at which no vehicle has any part on the bridge (vehicles may stand
    /// on the approach).
    EmptyBridge,
    /// Right after the warm-up, whatever is on the bridge.
    Immediate,
}

impl WindowStart {
    /// The key's value as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            WindowStart::Empty => "empty",
            WindowStart::EmptyBridge => "empty_bridge",
            WindowStart::Immediate => "immediate",
        }
    }
}

/// The automaton's parameters, one per key of the scenario's `[traffic]` table (the defaults
/// are the case documented in `docs/traffic.md`).
#[derive(Clone, Debug, PartialEq)]
pub struct TrafficConfig {
    /// Number of lanes, all in +x; lane 0 is the slow lane.
    pub lanes: usize,
    /// Cell length, m (the paper: 7.5).
    pub cell_length: f64,
    /// Update interval, s (the paper: 1).
    pub time_step: f64,
    /// Maximum speed per lane, cells per step, slow lane first (the paper: 3, 4, 5).
    pub max_speed: Vec<u32>,
    /// Nagel–Schreckenberg random slowdown probability `p`.
    pub slowdown: f64,
    /// Probability that a vehicle which may and wants to change lane does so in a step.
    pub lane_change: f64,
    /// Probability per update that a vehicle which is not blocked returns to the slower
    /// neighbour lane when it would not be blocked there (a keep-right rule; 0 keeps the
    /// paper's symmetric rules).
    pub keep_slow: f64,
    /// Whether vehicles may change lane on the bridge and its approach. Off by default: the
    /// coupled model gives each vehicle one pair of wheel tracks.
    pub lane_change_on_bridge: bool,
    /// Open road or ring.
    pub boundary: Boundary,
    /// Open road: arrival flow per lane, vehicles per hour.
    pub flow: Vec<f64>,
    /// Open road: minimum headway of the shifted-exponential arrivals, s.
    pub min_headway: f64,
    /// Open road: length of road upstream of the left support, m (vehicles enter there).
    pub upstream_length: f64,
    /// Open road: length of road downstream of the right support, m (vehicles leave there).
    pub downstream_length: f64,
    /// Ring: vehicles per km in each lane.
    pub density: Vec<f64>,
    /// Ring: circumference, m.
    pub ring_length: f64,
    /// Simulated time before a window may start, s.
    pub warmup: f64,
    /// Length of a sample's window, s.
    pub duration: f64,
    /// When the window starts after the warm-up.
    pub window_start: WindowStart,
    /// Longest time, s, the automaton runs past the warm-up looking for a window that meets
    /// `window_start` and `min_vehicles` before it gives up with an error.
    pub max_wait: f64,
    /// Fewest vehicles that must reach the deck in a window (front axle past the left support
    /// by its end); a window with fewer is skipped and the search goes on.
    pub min_vehicles: usize,
    /// The vehicle classes and their shares (`[[traffic.class]]`).
    pub classes: Vec<VehicleClass>,
}

impl Default for TrafficConfig {
    /// The paper's automaton (three lanes, 7.5 m cells, 1 s steps, 3/4/5 cells per step) with
    /// the project's choices where the paper is silent (see `docs/traffic.md`).
    fn default() -> Self {
        Self {
            lanes: 3,
            cell_length: 7.5,
            time_step: 1.0,
            max_speed: vec![3, 4, 5],
            slowdown: 0.25,
            lane_change: 0.5,
            keep_slow: 0.0,
            lane_change_on_bridge: false,
            boundary: Boundary::Open,
            flow: vec![600.0, 300.0, 100.0],
            min_headway: 1.0,
            upstream_length: 1500.0,
            downstream_length: 500.0,
            density: vec![20.0, 10.0, 5.0],
            ring_length: 3000.0,
            warmup: 300.0,
            duration: 12.0,
            window_start: WindowStart::Empty,
            max_wait: 600.0,
            min_vehicles: 1,
            classes: default_classes(),
        }
    }
}

/// A checked vehicle class.
#[derive(Clone, Debug, PartialEq)]
pub struct Class {
    /// Fleet type name.
    pub name: String,
    /// Length, m.
    pub length: f64,
    /// Cells covered.
    pub cells: u32,
    /// Front bumper to front axle, m.
    pub front_overhang: f64,
    /// Cumulative normalised share (the last class has 1).
    pub(crate) cumulative: f64,
}

/// A validated `[traffic]` table, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Traffic {
    /// The configuration as given (checked).
    pub config: TrafficConfig,
    /// The classes with their cell counts.
    pub classes: Vec<Class>,
    /// Steps of warm-up.
    pub warmup_steps: u64,
    /// Steps of a window (`duration / time_step`, rounded up).
    pub window_steps: u64,
    /// Steps the search for a window may last.
    pub max_wait_steps: u64,
}

impl Traffic {
    /// Draw a class index from the mix with a uniform number `u` in `[0, 1)`.
    pub fn class_for(&self, u: f64) -> usize {
        self.classes.iter().position(|c| u < c.cumulative).unwrap_or(self.classes.len() - 1)
    }

    /// Longest class, cells.
    pub fn max_cells(&self) -> u32 {
        self.classes.iter().map(|c| c.cells).max().unwrap_or(1)
    }
}

/// `x` must be a finite positive number; the error names `name`.
pub(crate) fn positive(name: impl Into<Param>, x: f64) -> Result<(), SimError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(name, format!("must be a positive number, got {x}")))
    }
}

/// `x` must be a finite non-negative number; the error names `name`.
pub(crate) fn non_negative(name: impl Into<Param>, x: f64) -> Result<(), SimError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(name, format!("must be a non-negative number, got {x}")))
    }
}

/// `x` must be a probability; the error names `name`.
pub(crate) fn probability(name: impl Into<Param>, x: f64) -> Result<(), SimError> {
    if (0.0..=1.0).contains(&x) {
        Ok(())
    } else {
        Err(SimError::invalid(name, format!("must lie in [0, 1], got {x}")))
    }
}

/// Maximum speeds, cells per step: 1 to 20 each, at least one lane; the error names `name`.
pub(crate) fn max_speeds(name: impl Into<Param>, v: &[u32]) -> Result<(), SimError> {
    let name = name.into();
    if v.is_empty() {
        return Err(SimError::invalid(name, "needs a value for each lane"));
    }
    match v.iter().find(|&&v| v == 0 || v > 20) {
        Some(v) => Err(SimError::invalid(name, format!("cells per step must be 1 to 20, got {v}"))),
        None => Ok(()),
    }
}

/// Updates in `seconds` of updates of `dt` s, rounded up, at most [`MAX_STEPS`]; the error
/// names `name`.
fn steps(name: TrafficParam, seconds: f64, dt: f64) -> Result<u64, SimError> {
    // A hair of tolerance so that 12 s / 1 s is 12 steps, not 13, after rounding noise.
    let n = (seconds / dt - 1e-9).ceil().max(0.0);
    if n <= MAX_STEPS {
        Ok(n as u64)
    } else {
        Err(SimError::invalid(
            name,
            format!("{seconds} s is {n} updates of time_step = {dt} s, more than {MAX_STEPS}"),
        ))
    }
}

/// A road of `length` m must hold at most [`MAX_CELLS`] cells over all `lanes`; the error
/// names `name`.
pub(crate) fn road_cells(
    name: impl Into<Param>,
    length: f64,
    cell_length: f64,
    lanes: usize,
) -> Result<(), SimError> {
    let cells = (length / cell_length).ceil() * lanes as f64;
    if cells <= MAX_CELLS {
        Ok(())
    } else {
        Err(SimError::invalid(
            name,
            format!(
                "{length} m is {cells} cells of {cell_length} m over {lanes} lane(s), more than \
                 {MAX_CELLS}"
            ),
        ))
    }
}

impl TrafficConfig {
    /// Check every parameter (errors name it as a [`TrafficParam`] or [`Param::Class`]) and build
    /// the checked model.
    /// Each class is resolved in the fleet library; the counts of updates and cells are
    /// bounded ([`MAX_STEPS`], [`MAX_CELLS`]) so that no input overflows or exhausts memory.
    pub fn validate(&self) -> Result<Traffic, SimError> {
        let c = self;
        if c.lanes == 0 || c.lanes > 8 {
            return Err(SimError::invalid(
                TrafficParam::Lanes,
                format!("must be 1 to 8, got {}", c.lanes),
            ));
        }
        positive(TrafficParam::CellLength, c.cell_length)?;
        positive(TrafficParam::TimeStep, c.time_step)?;
        if c.max_speed.len() != c.lanes {
            return Err(SimError::invalid(
                TrafficParam::MaxSpeed,
                format!("needs one value per lane ({}), got {}", c.lanes, c.max_speed.len()),
            ));
        }
        max_speeds(TrafficParam::MaxSpeed, &c.max_speed)?;
        probability(TrafficParam::Slowdown, c.slowdown)?;
        probability(TrafficParam::LaneChange, c.lane_change)?;
        probability(TrafficParam::KeepSlow, c.keep_slow)?;
        match c.boundary {
            Boundary::Open => {
                if c.flow.len() != c.lanes {
                    return Err(SimError::invalid(
                        TrafficParam::Flow,
                        format!("needs one value per lane ({}), got {}", c.lanes, c.flow.len()),
                    ));
                }
                non_negative(TrafficParam::MinHeadway, c.min_headway)?;
                // The entry admits at most one vehicle per lane and update: a larger flow only
                // grows the queue (without bound, with a small enough min_headway).
                let capacity = 3600.0 / c.time_step;
                for &q in &c.flow {
                    non_negative(TrafficParam::Flow, q)?;
                    if q > capacity {
                        return Err(SimError::invalid(
                            TrafficParam::Flow,
                            format!(
                                "{q} veh/h is more than one vehicle per update of {} s \
                                 ({capacity} veh/h), what a lane's entry admits",
                                c.time_step
                            ),
                        ));
                    }
                    if q > 0.0 && 3600.0 / q <= c.min_headway {
                        return Err(SimError::invalid(
                            TrafficParam::Flow,
                            format!(
                                "{q} veh/h means a mean headway of {} s, not above min_headway = {} s",
                                3600.0 / q,
                                c.min_headway
                            ),
                        ));
                    }
                }
                if c.flow.iter().all(|&q| q == 0.0) {
                    return Err(SimError::invalid(TrafficParam::Flow, "all lanes are empty"));
                }
                positive(TrafficParam::UpstreamLength, c.upstream_length)?;
                positive(TrafficParam::DownstreamLength, c.downstream_length)?;
                road_cells(
                    TrafficParam::UpstreamLength,
                    c.upstream_length,
                    c.cell_length,
                    c.lanes,
                )?;
                road_cells(
                    TrafficParam::DownstreamLength,
                    c.downstream_length,
                    c.cell_length,
                    c.lanes,
                )?;
            }
            Boundary::Ring => {
                if c.density.len() != c.lanes {
                    return Err(SimError::invalid(
                        TrafficParam::Density,
                        format!("needs one value per lane ({}), got {}", c.lanes, c.density.len()),
                    ));
                }
                for &k in &c.density {
                    non_negative(TrafficParam::Density, k)?;
                }
                positive(TrafficParam::RingLength, c.ring_length)?;
                road_cells(TrafficParam::RingLength, c.ring_length, c.cell_length, c.lanes)?;
                if c.ring_length < c.cell_length {
                    return Err(SimError::invalid(
                        TrafficParam::RingLength,
                        format!("must hold at least one cell of {} m", c.cell_length),
                    ));
                }
            }
        }
        non_negative(TrafficParam::Warmup, c.warmup)?;
        positive(TrafficParam::Duration, c.duration)?;
        non_negative(TrafficParam::MaxWait, c.max_wait)?;
        let warmup_steps = steps(TrafficParam::Warmup, c.warmup, c.time_step)?;
        let window_steps = steps(TrafficParam::Duration, c.duration, c.time_step)?.max(1);
        let max_wait_steps = steps(TrafficParam::MaxWait, c.max_wait, c.time_step)?;
        let classes = self.classes()?;
        let traffic =
            Traffic { config: c.clone(), warmup_steps, window_steps, max_wait_steps, classes };
        if c.boundary == Boundary::Ring {
            let cells = (c.ring_length / c.cell_length).floor();
            for (lane, &k) in c.density.iter().enumerate() {
                let n = (k * c.ring_length / 1000.0).round();
                // Every vehicle could be the longest: the ring must hold them all. (In floating
                // point: a huge density must give an error, not an overflow.)
                if n * f64::from(traffic.max_cells()) > cells {
                    return Err(SimError::invalid(
                        TrafficParam::Density,
                        format!(
                            "lane {lane}: {k} veh/km of vehicles up to {} cells does not fit \
                             a ring of {cells} cells",
                            traffic.max_cells()
                        ),
                    ));
                }
            }
        }
        Ok(traffic)
    }

    /// The checked classes: each name resolved in the fleet, its length and overhang taken
    /// from the type unless given, and checked to hold the type's axles.
    fn classes(&self) -> Result<Vec<Class>, SimError> {
        let c = self;
        if c.classes.is_empty() {
            return Err(SimError::invalid(
                TrafficParam::Classes,
                "needs at least one vehicle class",
            ));
        }
        let mut total = 0.0;
        for (i, k) in c.classes.iter().enumerate() {
            non_negative(Param::Class { class: i, field: ClassField::Share }, k.share)?;
            total += k.share;
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(SimError::invalid(
                TrafficParam::Classes,
                format!("the shares must add up to a positive finite number, got {total}"),
            ));
        }
        let mut classes = Vec::with_capacity(c.classes.len());
        let mut acc = 0.0;
        for (i, k) in c.classes.iter().enumerate() {
            let ty = fleet::lookup(&k.name, Param::Class { class: i, field: ClassField::Type })?;
            let length = k.length.unwrap_or(ty.length);
            let front_overhang = k.front_overhang.unwrap_or(ty.front_overhang);
            let key = |field| Param::Class { class: i, field };
            positive(key(ClassField::Length), length)?;
            if length > MAX_VEHICLE_LENGTH {
                return Err(SimError::invalid(
                    key(ClassField::Length),
                    format!("{length} m is longer than {MAX_VEHICLE_LENGTH} m"),
                ));
            }
            non_negative(key(ClassField::FrontOverhang), front_overhang)?;
            // The body must hold the axles: else the automaton would let the next vehicle
            // stand on axles that stick out behind this one's cells.
            let wheelbase = ty.params.axles.iter().map(|a| a.position).fold(0.0, f64::max);
            if length < front_overhang + wheelbase {
                return Err(SimError::invalid(
                    key(ClassField::Length),
                    format!(
                        "{length} m does not hold a `{}`: its front overhang {front_overhang} m \
                         and axles over {wheelbase} m need at least {} m",
                        k.name,
                        front_overhang + wheelbase
                    ),
                ));
            }
            acc += k.share;
            let cells = (length / c.cell_length - 1e-9).ceil().max(1.0) as u32;
            classes.push(Class {
                name: k.name.clone(),
                length,
                cells,
                front_overhang,
                cumulative: acc / total,
            });
        }
        if let Some(last) = classes.last_mut() {
            last.cumulative = 1.0;
        }
        Ok(classes)
    }
}
