//! Rings: random initial placement, and the flow–density relation (fundamental diagram) of the
//! automaton on a closed road, the classic check of a traffic cellular automaton.

use rand::rngs::ChaCha8Rng;
use rand::{Rng, RngExt};

use super::ca::Automaton;
use super::config::{max_speeds, probability};
use crate::SimError;
use crate::error::{RingParam, TrafficParam};

/// Most cells of a diagram's ring, all lanes together (10⁶; the diagram uses 2000):
/// each density point runs on its own ring, several at once.
pub const MAX_RING_CELLS: usize = 1_000_000;

/// Most updates of a diagram's warm-up or average (10⁹, hours of computing per point).
pub const MAX_RING_STEPS: u64 = 1_000_000_000;

/// Most points of a fundamental diagram.
pub const MAX_DIAGRAM_POINTS: usize = 10_000;

/// Place vehicles of the given lengths (cells, in order along the lane) on a ring lane, uniformly
/// at random among all arrangements that keep their order: the gaps are a uniformly random
/// composition of the free cells. Speeds start at 0. `classes[i]` is recorded as vehicle `i`'s
/// class. Errors if they do not fit.
pub fn place_on_ring<R: Rng + ?Sized>(
    ca: &mut Automaton,
    lane: usize,
    lengths: &[u32],
    classes: &[usize],
    rng: &mut R,
) -> Result<(), SimError> {
    let used: usize = lengths.iter().map(|&c| c as usize).sum();
    let cells = ca.cells();
    if used > cells {
        return Err(SimError::invalid(
            TrafficParam::Density,
            format!(
                "{} vehicles covering {used} cells do not fit a ring of {cells} cells",
                lengths.len()
            ),
        ));
    }
    let n = lengths.len();
    let slots = n + (cells - used);
    // Floyd's sampling of n of the slots: a slot taken is a vehicle, the others empty cells.
    let mut is_vehicle = vec![false; slots];
    for j in slots - n..slots {
        let t = rng.random_range(0..=j);
        if is_vehicle[t] {
            is_vehicle[j] = true;
        } else {
            is_vehicle[t] = true;
        }
    }
    let mut cell = 0usize;
    let mut k = 0usize;
    for taken in is_vehicle {
        if taken {
            let len = lengths[k] as usize;
            let front = cell + len - 1;
            ca.insert(lane, front, lengths[k], 0, classes[k])
                .expect("a free arrangement leaves room for every vehicle");
            cell += len;
            k += 1;
        } else {
            cell += 1;
        }
    }
    Ok(())
}

/// A ring road of one-cell vehicles for the fundamental diagram.
#[derive(Clone, Debug, PartialEq)]
pub struct RingRoad {
    /// Cells per lane.
    pub cells: usize,
    /// Maximum speed per lane, cells per step.
    pub max_speed: Vec<u32>,
    /// Slowdown probability `p`.
    pub slowdown: f64,
    /// Lane-change probability.
    pub lane_change: f64,
}

impl RingRoad {
    /// Check the parameters (errors name the command-line option).
    pub fn validate(&self) -> Result<(), SimError> {
        max_speeds(TrafficParam::MaxSpeed, &self.max_speed)?;
        let lanes = self.max_speed.len();
        if self.cells < 2 || self.cells > MAX_RING_CELLS / lanes {
            return Err(SimError::invalid(
                RingParam::Cells,
                format!(
                    "must be 2 to {} per lane with {lanes} lane(s), got {}",
                    MAX_RING_CELLS / lanes,
                    self.cells
                ),
            ));
        }
        probability(TrafficParam::Slowdown, self.slowdown)?;
        probability(TrafficParam::LaneChange, self.lane_change)
    }

    /// A ring holding `per_lane` one-cell vehicles in each lane, placed at random, at rest.
    pub fn populate<R: Rng + ?Sized>(
        &self,
        per_lane: usize,
        rng: &mut R,
    ) -> Result<Automaton, SimError> {
        self.populate_with(per_lane, rng)
    }

    fn populate_with<R: Rng + ?Sized>(
        &self,
        per_lane: usize,
        rng: &mut R,
    ) -> Result<Automaton, SimError> {
        self.validate()?;
        let mut ca =
            Automaton::new(self.cells, true, &self.max_speed, self.slowdown, self.lane_change);
        let lengths = vec![1; per_lane];
        let classes = vec![0; per_lane];
        for lane in 0..self.max_speed.len() {
            place_on_ring(&mut ca, lane, &lengths, &classes, rng)?;
        }
        Ok(ca)
    }

    /// Mean flow per lane, vehicles per cell per step (the number of cells moved per step
    /// divided by the cells of a lane: on a ring that is the flow through any cross-section),
    /// over `steps` updates after `warmup` updates, with `per_lane` vehicles in each lane.
    pub fn flow<R: Rng + ?Sized>(
        &self,
        per_lane: usize,
        warmup: u64,
        steps: u64,
        rng: &mut R,
    ) -> Result<f64, SimError> {
        // Its own generator, seeded from `rng`, so the loop is compiled (optimised) here rather
        // than in the caller (see `sample_window`).
        let mut inner = super::own_generator(rng);
        self.flow_with(per_lane, warmup, steps, &mut inner)
    }

    fn flow_with(
        &self,
        per_lane: usize,
        warmup: u64,
        steps: u64,
        rng: &mut ChaCha8Rng,
    ) -> Result<f64, SimError> {
        if steps == 0 || steps > MAX_RING_STEPS {
            return Err(SimError::invalid(
                RingParam::Steps,
                format!("must be 1 to {MAX_RING_STEPS}, got {steps}"),
            ));
        }
        if warmup > MAX_RING_STEPS {
            return Err(SimError::invalid(
                RingParam::Warmup,
                format!("must be at most {MAX_RING_STEPS}, got {warmup}"),
            ));
        }
        let mut ca = self.populate_with(per_lane, rng)?;
        for _ in 0..warmup {
            ca.step(rng);
        }
        let mut moved = 0u64;
        for _ in 0..steps {
            moved += ca.step(rng).moved;
        }
        Ok(moved as f64 / (steps as f64 * self.cells as f64 * self.max_speed.len() as f64))
    }
}

/// One point of a fundamental diagram.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowPoint {
    /// Vehicles per cell (per lane).
    pub density: f64,
    /// Vehicles per step passing a cross-section of a lane (veh/cell/step: the mean speed times
    /// the density).
    pub flow: f64,
}

/// Densities of a diagram: `from`, `from + step`, … up to `to` (inclusive, to rounding), at
/// most [`MAX_DIAGRAM_POINTS`] of them (errors name `step`).
pub fn density_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, SimError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(SimError::invalid(
            RingParam::DensityStep,
            format!("must be positive, got {step}"),
        ));
    }
    let n = ((to - from) / step + 1e-9).floor();
    if !(n >= 0.0 && n < MAX_DIAGRAM_POINTS as f64) {
        return Err(SimError::invalid(
            RingParam::DensityStep,
            format!(
                "{step} from {from} to {to} gives {} points; at most {MAX_DIAGRAM_POINTS}",
                n + 1.0
            ),
        ));
    }
    // Recompute each point from its index so the grid prints as 0.02, 0.04, … exactly.
    Ok((0..=n as usize).map(|i| ((from + step * i as f64) * 1e9).round() / 1e9).collect())
}

/// Vehicles per lane for a density on a ring of `cells` cells (rounded to the nearest whole
/// vehicle), and the density that count really gives.
pub fn vehicles_for_density(density: f64, cells: usize) -> (usize, f64) {
    let n = (density * cells as f64).round().clamp(0.0, cells as f64) as usize;
    (n, n as f64 / cells as f64)
}
