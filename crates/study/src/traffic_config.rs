//! `[traffic]` as a scenario writes it ([`TrafficSection`], with `[[traffic.class]]` as
//! [`ClassConfig`]), where the traffic comes from (`traffic.source`, [`TrafficSource`]) and the
//! weigh-in-motion record (`[traffic.wim]`, [`WimConfig`]). Read by `daf run`, `daf config`
//! and `daf traffic run`; [`TrafficSection::validate`] checks the keys and gives `daf-sim`'s
//! checked [`Traffic`] (errors name the key, `traffic.flow`: [`crate::keys`] names the
//! physics' parameters).

use serde::{Deserialize, Serialize};

use crate::error::StudyError;
use daf_sim::traffic::wim::{WimFormat, WindowChoice};
use daf_sim::traffic::{Boundary, Traffic, TrafficConfig, VehicleClass, WindowStart};

/// The names of `traffic.boundary`, for `#[serde(with = "BoundaryDef")]` (serde calls it
/// `Boundary` in its messages, as when the physics type was read directly).
#[derive(Serialize, Deserialize)]
#[serde(remote = "Boundary", rename = "Boundary", rename_all = "snake_case")]
pub enum BoundaryDef {
    /// [`Boundary::Open`].
    Open,
    /// [`Boundary::Ring`].
    Ring,
}

/// The names of `traffic.window_start`, for `#[serde(with = "WindowStartDef")]` (the same as
/// [`WindowStart::name`]).
#[derive(Serialize, Deserialize)]
#[serde(remote = "WindowStart", rename = "WindowStart", rename_all = "snake_case")]
pub enum WindowStartDef {
    /// [`WindowStart::Empty`].
    Empty,
    /// [`WindowStart::EmptyBridge`].
    EmptyBridge,
    /// [`WindowStart::Immediate`].
    Immediate,
}

/// One `[[traffic.class]]` table: a fleet type and its share of the mix (the keys of
/// [`VehicleClass`]; serde names it `VehicleClass` in its messages).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "VehicleClass", deny_unknown_fields)]
pub struct ClassConfig {
    /// Fleet type name (see `daf_sim::fleet`).
    pub name: String,
    /// Bumper-to-bumper length, m (default: the fleet type's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Share of the mix (any non-negative weights; they are normalised).
    pub share: f64,
    /// Distance from the front bumper back to the front axle, m (default: the fleet type's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front_overhang: Option<f64>,
}

impl From<&ClassConfig> for VehicleClass {
    fn from(c: &ClassConfig) -> Self {
        VehicleClass {
            name: c.name.clone(),
            length: c.length,
            share: c.share,
            front_overhang: c.front_overhang,
        }
    }
}

impl From<&VehicleClass> for ClassConfig {
    fn from(c: &VehicleClass) -> Self {
        ClassConfig {
            name: c.name.clone(),
            length: c.length,
            share: c.share,
            front_overhang: c.front_overhang,
        }
    }
}

/// The `[traffic]` table: one key per parameter of `daf-sim`'s [`TrafficConfig`] (every key
/// has its default, the case documented in `docs/traffic.md`), plus where the traffic comes
/// from; unknown keys are refused. (Serde names it `TrafficConfig` in its messages.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "TrafficConfig", default, deny_unknown_fields)]
pub struct TrafficSection {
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
    /// Probability per update of a return to the slower neighbour lane (a keep-right rule).
    pub keep_slow: f64,
    /// Whether vehicles may change lane on the bridge and its approach.
    pub lane_change_on_bridge: bool,
    /// `"open"` road or `"ring"`.
    #[serde(with = "BoundaryDef")]
    pub boundary: Boundary,
    /// Open road: arrival flow per lane, vehicles per hour.
    pub flow: Vec<f64>,
    /// Open road: minimum headway of the shifted-exponential arrivals, s.
    pub min_headway: f64,
    /// Open road: length of road upstream of the left support, m.
    pub upstream_length: f64,
    /// Open road: length of road downstream of the right support, m.
    pub downstream_length: f64,
    /// Ring: vehicles per km in each lane.
    pub density: Vec<f64>,
    /// Ring: circumference, m.
    pub ring_length: f64,
    /// Simulated time before a window may start, s.
    pub warmup: f64,
    /// Length of a sample's window, s.
    pub duration: f64,
    /// `"empty"`, `"empty_bridge"` or `"immediate"`: when the window starts after the warm-up.
    #[serde(with = "WindowStartDef")]
    pub window_start: WindowStart,
    /// Longest time, s, the automaton runs past the warm-up looking for a window.
    pub max_wait: f64,
    /// Fewest vehicles that must reach the deck in a window.
    pub min_vehicles: usize,
    /// The vehicle classes and their shares (`[[traffic.class]]`).
    #[serde(rename = "class")]
    pub classes: Vec<ClassConfig>,
    /// `"automaton"` (default) or `"wim"`: the study's vehicles come from the record of
    /// `[traffic.wim]` instead of the automaton.
    #[serde(skip_serializing_if = "TrafficSource::is_automaton")]
    pub source: TrafficSource,
    /// `[traffic.wim]`: the weigh-in-motion record (read with `source = "wim"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wim: Option<WimConfig>,
}

impl Default for TrafficSection {
    /// The automaton's defaults (the paper's case), traffic from the automaton.
    fn default() -> Self {
        Self::from_params(&TrafficConfig::default())
    }
}

impl TrafficSection {
    /// The table that gives `p` (traffic from the automaton).
    pub fn from_params(p: &TrafficConfig) -> Self {
        Self {
            lanes: p.lanes,
            cell_length: p.cell_length,
            time_step: p.time_step,
            max_speed: p.max_speed.clone(),
            slowdown: p.slowdown,
            lane_change: p.lane_change,
            keep_slow: p.keep_slow,
            lane_change_on_bridge: p.lane_change_on_bridge,
            boundary: p.boundary,
            flow: p.flow.clone(),
            min_headway: p.min_headway,
            upstream_length: p.upstream_length,
            downstream_length: p.downstream_length,
            density: p.density.clone(),
            ring_length: p.ring_length,
            warmup: p.warmup,
            duration: p.duration,
            window_start: p.window_start,
            max_wait: p.max_wait,
            min_vehicles: p.min_vehicles,
            classes: p.classes.iter().map(ClassConfig::from).collect(),
            source: TrafficSource::Automaton,
            wim: None,
        }
    }

    /// The automaton's parameters (unchecked).
    pub fn params(&self) -> TrafficConfig {
        TrafficConfig {
            lanes: self.lanes,
            cell_length: self.cell_length,
            time_step: self.time_step,
            max_speed: self.max_speed.clone(),
            slowdown: self.slowdown,
            lane_change: self.lane_change,
            keep_slow: self.keep_slow,
            lane_change_on_bridge: self.lane_change_on_bridge,
            boundary: self.boundary,
            flow: self.flow.clone(),
            min_headway: self.min_headway,
            upstream_length: self.upstream_length,
            downstream_length: self.downstream_length,
            density: self.density.clone(),
            ring_length: self.ring_length,
            warmup: self.warmup,
            duration: self.duration,
            window_start: self.window_start,
            max_wait: self.max_wait,
            min_vehicles: self.min_vehicles,
            classes: self.classes.iter().map(VehicleClass::from).collect(),
        }
    }

    /// Check every key (errors name the key as `traffic.<key>`) and build the checked model:
    /// the automaton's parameters ([`TrafficConfig::validate`]), then the traffic source.
    pub fn validate(&self) -> Result<Traffic, StudyError> {
        let traffic = self.params().validate()?;
        match (self.source, &self.wim) {
            (TrafficSource::Wim, None) => {
                return Err(StudyError::scenario(
                    "traffic.wim",
                    "source = \"wim\" needs a [traffic.wim] table with `file` and `format`",
                ));
            }
            (_, Some(w)) => w.validate()?,
            _ => {}
        }
        Ok(traffic)
    }
}

/// Where a study's traffic comes from (`traffic.source`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrafficSource {
    /// The cellular automaton (the default: every existing scenario).
    #[default]
    Automaton,
    /// A weigh-in-motion record (`[traffic.wim]`).
    Wim,
}

impl TrafficSource {
    /// Whether this is the default, for `skip_serializing_if`: a scenario that does not use a
    /// record resolves (and hashes) as it did before the key existed.
    pub fn is_automaton(&self) -> bool {
        *self == TrafficSource::Automaton
    }
}

/// `[traffic.wim]`: the record and how its windows are drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WimConfig {
    /// The record's file (relative paths from the working directory).
    pub file: String,
    /// `"castor"` or `"csv"`.
    pub format: WimFormat,
    /// `"random"` (default): each sample draws a window from its own stream; `"sequential"`:
    /// sample `i` takes the record's window `i`.
    #[serde(default)]
    pub windows: WindowChoice,
    /// The direction of the record that crosses the deck, 1 (default) or 2; the other
    /// direction's vehicles are counted and left out.
    #[serde(default = "one")]
    pub direction: u8,
    /// Most malformed lines skipped (and reported) before the record is refused (default 0).
    #[serde(default)]
    pub skip_bad: usize,
    /// The record's transverse position of a vehicle centred in its lane, m (default 1.8, what
    /// BTLS writes for a vehicle on its lane's centre line): lateral offset = transverse
    /// position − this.
    #[serde(default = "centre")]
    pub centre_transverse: f64,
}

fn one() -> u8 {
    1
}

fn centre() -> f64 {
    1.8
}

impl WimConfig {
    /// Check the keys (errors name them as `traffic.wim.<key>`).
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.file.trim().is_empty() {
            return Err(StudyError::scenario("traffic.wim.file", "must name the record's file"));
        }
        if !(1..=2).contains(&self.direction) {
            return Err(StudyError::scenario(
                "traffic.wim.direction",
                format!("must be 1 or 2, got {}", self.direction),
            ));
        }
        if !self.centre_transverse.is_finite() {
            return Err(StudyError::scenario("traffic.wim.centre_transverse", "must be finite"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_round_trips_and_gives_the_automatons_defaults() {
        let d = TrafficSection::default();
        assert_eq!(d.params(), TrafficConfig::default());
        let text = toml::to_string(&d).unwrap();
        assert!(!text.contains("source") && !text.contains("wim"), "{text}");
        assert!(text.contains("boundary = \"open\"") && text.contains("window_start = \"empty\""));
        let back: TrafficSection = toml::from_str(&text).unwrap();
        assert_eq!(back, d);
        let ring: TrafficSection =
            toml::from_str("boundary = \"ring\"\nwindow_start = \"empty_bridge\"").unwrap();
        assert_eq!((ring.boundary, ring.window_start), (Boundary::Ring, WindowStart::EmptyBridge));
        let e =
            toml::from_str::<TrafficSection>("[[class]]\nname = \"truck_2\"\nshare = 1.0\nx = 2")
                .unwrap_err();
        assert!(e.to_string().contains("unknown field `x`"), "{e}");
    }

    #[test]
    fn a_wim_source_needs_its_table() {
        let t = TrafficSection { source: TrafficSource::Wim, ..TrafficSection::default() };
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains("`traffic.wim`"), "{e}");
    }
}
