//! The record as the study's traffic. Every vehicle keeps its recorded lane, its arrival time
//! (its front axle reaches the left support, `x = 0`, at the recorded time: BTLS's datum is the
//! bridge entry) and its speed, constant over the crossing (BTLS's convention).
//!
//! A window starts when a vehicle's front axle reaches the start of the approach
//! (`approach_length` before the deck) at an instant that meets `traffic.window_start` (with
//! `"empty"`, no other vehicle is on the approach or the deck; with `"empty_bridge"`, none is
//! on the deck; with `"immediate"`, any such instant), lasts `traffic.duration` seconds, and
//! holds every vehicle whose axles are on the approach or the deck at some time in it. Windows
//! in which fewer than `traffic.min_vehicles` vehicles reach the deck are not offered. A study
//! sample takes one window: drawn at random from its own stream, or the sample index's window
//! in the record's order.

use std::collections::BTreeMap;

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::vehicles::record_params;
use super::{Rejected, WimRecord, WimSet};
use crate::SimError;
use crate::error::{DeckParam, Param, Reason, SolverParam, TrafficParam, VehicleRef};
use crate::interface::Trajectory;
use crate::traffic::config::WindowStart;
use crate::vehicle::{RigidBodyParams, RigidBodyVehicle};

/// How a study sample picks its window of the record (`traffic.wim.windows`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindowChoice {
    /// Uniformly at random among the record's windows, from the sample's own stream.
    #[default]
    Random,
    /// Sample `i` takes the record's window `i` (in time order): every window in turn.
    Sequential,
}

impl WindowChoice {
    /// The value as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            WindowChoice::Random => "random",
            WindowChoice::Sequential => "sequential",
        }
    }
}

/// What the source needs of the scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct WimSourceOptions {
    /// The direction of the record that crosses the deck (1 or 2); the other is counted.
    pub direction: u8,
    /// Lanes of the deck: a record's lane must be one of them.
    pub lanes: usize,
    /// Deck length, m.
    pub span: f64,
    /// Approach before the deck, m.
    pub approach: f64,
    /// Window length, s.
    pub duration: f64,
    /// When a window may start.
    pub window_start: WindowStart,
    /// Fewest vehicles that must reach the deck in a window.
    pub min_vehicles: usize,
    /// The record's transverse position of a vehicle centred in its lane, m: a vehicle's
    /// lateral offset from its lane centre is its transverse position minus this.
    pub centre_transverse_m: f64,
}

/// One represented vehicle of the record.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SourceVehicle {
    pub(super) line: usize,
    pub(super) lane: usize,
    pub(super) arrival_s: f64,
    pub(super) speed: f64,
    pub(super) params: RigidBodyParams,
    pub(super) type_name: &'static str,
    pub(super) lateral_offset_m: Option<f64>,
    /// Front axle at `-approach`.
    pub(super) t_in: f64,
    /// Last axle past the deck's end.
    pub(super) t_out: f64,
}

/// Counts of what the record holds, for the reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SourceCounts {
    /// Vehicles read.
    pub records: usize,
    /// Vehicles of the other direction (not on this deck).
    pub other_direction: usize,
    /// Vehicles that cross the deck as rigid bodies.
    pub represented: usize,
    /// Vehicles the fleet cannot represent, by reason (`too_many_axles`, `zero_load`,
    /// `axle_lighter_than_its_wheels`), with the first line of each.
    pub unrepresentable: BTreeMap<String, Unrepresented>,
    /// Windows a sample may take.
    pub windows: usize,
    /// Malformed lines skipped while reading (`skip_bad`).
    pub rejected: Vec<Rejected>,
}

/// Records not represented for one reason.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Unrepresented {
    /// How many.
    pub count: usize,
    /// The first one's line.
    pub first_line: usize,
}

impl SourceCounts {
    /// All the records the fleet could not represent.
    pub fn unrepresented(&self) -> usize {
        self.unrepresentable.values().map(|u| u.count).sum()
    }
}

/// The record, ready to hand out windows.
#[derive(Clone, Debug, PartialEq)]
pub struct WimSource {
    /// Represented vehicles by `t_in`.
    pub(super) vehicles: Vec<SourceVehicle>,
    starts: Vec<f64>,
    duration: f64,
    /// s: longest a vehicle spends from the approach until its last axle has left the deck.
    pub(super) longest_zone_s: f64,
    /// m/s: the fastest represented vehicle.
    pub(super) max_speed: f64,
    /// The record's first and last calendar days (all directions; see [`super::days`]).
    pub(super) first_day: i64,
    pub(super) last_day: i64,
    /// What the record holds.
    pub counts: SourceCounts,
}

/// A vehicle of a window.
#[derive(Clone, Debug, PartialEq)]
pub struct WimWindowVehicle {
    /// Line of the record it comes from.
    pub line: usize,
    /// Lane, 0-based (0 = slow lane).
    pub lane: usize,
    /// Front axle at constant speed, `t` from the window's start: `x = 0` at the recorded time.
    pub trajectory: Trajectory,
    /// The rigid body.
    pub params: RigidBodyParams,
    /// The fleet type its dynamics come from.
    pub type_name: &'static str,
    /// Offset of its centre line from its lane's centre, m, when the record gives a transverse
    /// position: what a deck with a width (the grillage) places its wheels by; a line beam has
    /// no use for it.
    pub lateral_offset_m: Option<f64>,
}

impl WimWindowVehicle {
    /// The vehicle, at rest on its trajectory.
    pub fn build(&self) -> Result<RigidBodyVehicle, SimError> {
        let vehicle = VehicleRef::RecordLine(self.line);
        RigidBodyVehicle::with_ref(&self.params, self.trajectory.clone(), self.lane, vehicle)
    }
}

/// One window of the record.
#[derive(Clone, Debug, PartialEq)]
pub struct WimWindow {
    /// Its index among the record's windows (time order).
    pub index: usize,
    /// Start, s on the record's clock.
    pub start_s: f64,
    /// Length, s.
    pub duration: f64,
    /// Its vehicles, by arrival.
    pub vehicles: Vec<WimWindowVehicle>,
}

impl WimSource {
    /// Build the source: every record of `options.direction` becomes a vehicle or is counted as
    /// one the fleet cannot represent; the windows are found (errors name the
    /// [`crate::error::Param`]).
    pub fn new(set: &WimSet, o: &WimSourceOptions) -> Result<Self, SimError> {
        let positive = |name: Param, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(SimError::invalid(name, format!("must be positive, got {x}")))
            }
        };
        positive(DeckParam::Span.into(), o.span)?;
        positive(TrafficParam::Duration.into(), o.duration)?;
        if !(o.approach.is_finite() && o.approach >= 0.0) {
            return Err(SimError::invalid(SolverParam::ApproachLength, "must be non-negative"));
        }
        if !o.centre_transverse_m.is_finite() {
            return Err(SimError::invalid(TrafficParam::CentreTransverse, "must be finite"));
        }
        let mut counts = SourceCounts {
            records: set.records.len(),
            rejected: set.rejected.clone(),
            ..Default::default()
        };
        let mut vehicles = Vec::with_capacity(set.records.len());
        for r in &set.records {
            if r.direction != o.direction {
                counts.other_direction += 1;
                continue;
            }
            if r.lane >= o.lanes {
                return Err(SimError::invalid(
                    TrafficParam::Lanes,
                    format!(
                        "{} line {}: a vehicle in lane {} of direction {}, but the deck has {} \
                         lane(s)",
                        set.origin,
                        r.line,
                        r.lane + 1,
                        r.direction,
                        o.lanes
                    ),
                ));
            }
            match record_params(r) {
                Ok((params, ty)) => vehicles.push(source_vehicle(r, params, ty.name, o)),
                Err(u) => {
                    let e = counts.unrepresentable.entry(u.name().to_string()).or_default();
                    if e.count == 0 {
                        e.first_line = r.line;
                    }
                    e.count += 1;
                }
            }
        }
        counts.represented = vehicles.len();
        vehicles.sort_by(|a, b| a.t_in.total_cmp(&b.t_in));
        let longest_zone_s = vehicles.iter().map(|v| v.t_out - v.t_in).fold(0.0, f64::max);
        let max_speed = vehicles.iter().map(|v| v.speed).fold(0.0, f64::max);
        // `finish` sorted the records by time and refuses an empty record.
        let first_day = set.records.first().map_or(0, WimRecord::day);
        let last_day = set.records.last().map_or(0, WimRecord::day);
        let mut src = WimSource {
            vehicles,
            starts: Vec::new(),
            duration: o.duration,
            longest_zone_s,
            max_speed,
            first_day,
            last_day,
            counts,
        };
        let candidates = src.candidates(o.window_start);
        src.starts = candidates.into_iter().filter(|&s| src.loading(s) >= o.min_vehicles).collect();
        src.counts.windows = src.starts.len();
        if src.starts.is_empty() {
            return Err(SimError::invalid(
                TrafficParam::Record,
                format!(
                    "{}: no window of {} s puts {} vehicle(s) of direction {} on the deck \
                     (window_start = \"{}\"; {} vehicles represented)",
                    set.origin,
                    o.duration,
                    o.min_vehicles.max(1),
                    o.direction,
                    o.window_start.name(),
                    src.counts.represented
                ),
            ));
        }
        Ok(src)
    }

    /// Number of windows.
    pub fn windows(&self) -> usize {
        self.starts.len()
    }

    /// Represented vehicles by number of axles.
    pub fn by_axles(&self) -> BTreeMap<usize, usize> {
        let mut m = BTreeMap::new();
        for v in &self.vehicles {
            *m.entry(v.params.axles.len()).or_default() += 1;
        }
        m
    }

    /// Longest wheelbase of a represented vehicle, m.
    pub fn max_wheelbase(&self) -> f64 {
        self.vehicles
            .iter()
            .map(|v| v.params.axles.last().map_or(0.0, |a| a.position))
            .fold(0.0, f64::max)
    }

    /// Window `k` (time order).
    pub fn window_at(&self, k: usize) -> WimWindow {
        let s = self.starts[k];
        let lo = self.vehicles.partition_point(|v| v.t_in <= s - self.longest_zone_s);
        let hi = self.vehicles.partition_point(|v| v.t_in < s + self.duration);
        let mut vehicles: Vec<&SourceVehicle> =
            self.vehicles[lo..hi].iter().filter(|v| v.t_out > s).collect();
        vehicles.sort_by(|a, b| a.arrival_s.total_cmp(&b.arrival_s).then(a.line.cmp(&b.line)));
        WimWindow {
            index: k,
            start_s: s,
            duration: self.duration,
            vehicles: vehicles
                .into_iter()
                .map(|v| WimWindowVehicle {
                    line: v.line,
                    lane: v.lane,
                    trajectory: Trajectory::Constant {
                        speed: v.speed,
                        entry_time: v.arrival_s - s,
                    },
                    params: v.params.clone(),
                    type_name: v.type_name,
                    lateral_offset_m: v.lateral_offset_m,
                })
                .collect(),
        }
    }

    /// The window of study sample `sample`: one draw from `rng` for [`WindowChoice::Random`]
    /// (none for [`WindowChoice::Sequential`], which needs `sample < windows()`).
    pub fn window<R: Rng + ?Sized>(
        &self,
        choice: WindowChoice,
        sample: usize,
        rng: &mut R,
    ) -> Result<WimWindow, SimError> {
        let n = self.starts.len();
        let k = match choice {
            WindowChoice::Random => rng.random_range(0..n),
            WindowChoice::Sequential if sample < n => sample,
            WindowChoice::Sequential => {
                return Err(SimError::invalid(
                    TrafficParam::Sample,
                    Reason::new(vec![
                        format!("sample {sample}: the record has {n} window(s) and ").into(),
                        Param::Traffic(TrafficParam::WindowChoice).into(),
                        " = \"sequential\" takes each once".into(),
                    ]),
                ));
            }
        };
        Ok(self.window_at(k))
    }

    /// Candidate starts: each distinct instant a front axle reaches the approach and
    /// `window_start` holds.
    fn candidates(&self, rule: WindowStart) -> Vec<f64> {
        let v = &self.vehicles;
        let mut out = Vec::new();
        // Deck occupancy for "empty_bridge": vehicles by arrival, swept with the starts.
        let mut by_arrival: Vec<usize> = (0..v.len()).collect();
        by_arrival.sort_by(|&a, &b| v[a].arrival_s.total_cmp(&v[b].arrival_s));
        let mut next_on_deck = 0;
        let mut deck_until = f64::NEG_INFINITY;
        let mut zone_until = f64::NEG_INFINITY;
        let mut i = 0;
        while i < v.len() {
            let t = v[i].t_in;
            let j = i + v[i..].iter().take_while(|w| w.t_in == t).count();
            let ok = match rule {
                WindowStart::Immediate => true,
                // Every vehicle that entered the zone before `t` has left it.
                WindowStart::Empty => zone_until <= t,
                WindowStart::EmptyBridge => {
                    while next_on_deck < by_arrival.len()
                        && v[by_arrival[next_on_deck]].arrival_s < t
                    {
                        deck_until = deck_until.max(v[by_arrival[next_on_deck]].t_out);
                        next_on_deck += 1;
                    }
                    deck_until <= t
                }
            };
            if ok {
                out.push(t);
            }
            zone_until = v[i..j].iter().map(|w| w.t_out).fold(zone_until, f64::max);
            i = j;
        }
        out
    }

    /// Vehicles whose front axle is past the left support by the end of the window starting at
    /// `s` and that have not left the deck before it starts.
    fn loading(&self, s: f64) -> usize {
        let lo = self.vehicles.partition_point(|v| v.t_in <= s - self.longest_zone_s);
        let hi = self.vehicles.partition_point(|v| v.t_in < s + self.duration);
        self.vehicles[lo..hi]
            .iter()
            .filter(|v| v.t_out > s && v.arrival_s < s + self.duration)
            .count()
    }
}

fn source_vehicle(
    r: &WimRecord,
    params: RigidBodyParams,
    type_name: &'static str,
    o: &WimSourceOptions,
) -> SourceVehicle {
    let wheelbase = params.axles.last().map_or(0.0, |a| a.position);
    SourceVehicle {
        line: r.line,
        lane: r.lane,
        arrival_s: r.time_s,
        speed: r.speed_m_s,
        params,
        type_name,
        lateral_offset_m: r.transverse_m.map(|t| t - o.centre_transverse_m),
        t_in: r.time_s - o.approach / r.speed_m_s,
        t_out: r.time_s + (o.span + wheelbase) / r.speed_m_s,
    }
}
