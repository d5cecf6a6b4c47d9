//! The automaton run continuously on the open road, update after update, for the static
//! screening of long traffic (`docs/screening.md`): the same road, arrivals and rules as a
//! sample's window ([`super::sample_window`]), without a window.

use rand::Rng;
use rand::rngs::ChaCha8Rng;

use super::ca::{Automaton, CaVehicle};
use super::config::{Boundary, Traffic};
use super::window::{Arrivals, Geometry, build};
use crate::SimError;
use crate::error::TrafficParam;

/// The open road of a [`Traffic`] model, advanced one update at a time.
pub struct RoadStream<'a> {
    traffic: &'a Traffic,
    ca: Automaton,
    geo: Geometry,
    arrivals: Arrivals,
    rng: ChaCha8Rng,
    k: u64,
}

impl<'a> RoadStream<'a> {
    /// An empty open road for a deck of `span` m with `approach` m of approach, its own
    /// generator seeded from `rng` (32 bytes, the only draw). A ring road is refused: a
    /// ring's traffic repeats itself and has no arrivals to count days by.
    pub fn new<R: Rng + ?Sized>(
        traffic: &'a Traffic,
        span: f64,
        approach: f64,
        rng: &mut R,
    ) -> Result<Self, SimError> {
        if traffic.config.boundary != Boundary::Open {
            return Err(SimError::invalid(
                TrafficParam::Boundary,
                "the static screening runs on the open road, not the ring (set boundary = \
                 \"open\")",
            ));
        }
        let mut rng = super::own_generator(rng);
        let (ca, geo) = build(traffic, span, approach, &mut rng)?;
        let arrivals = Arrivals::new(traffic, &mut rng);
        Ok(Self { traffic, ca, geo, arrivals, rng, k: 0 })
    }

    /// One update: the automaton's rules, then the arrivals up to the new time.
    pub fn step(&mut self) {
        self.ca.step(&mut self.rng);
        self.k += 1;
        let t = self.k as f64 * self.traffic.config.time_step;
        self.arrivals.admit(self.traffic, &mut self.ca, t, &mut self.rng);
    }

    /// Updates made so far.
    pub fn updates(&self) -> u64 {
        self.k
    }

    /// The vehicles on the road, by increasing id.
    pub fn vehicles(&self) -> &[CaVehicle] {
        self.ca.vehicles()
    }

    /// m: bridge coordinate of the front bumper of a vehicle whose front is in cell `front`.
    pub fn front_x(&self, front: usize) -> f64 {
        self.geo.front_x(front)
    }

    /// Vehicles waiting at the entry for room (a queue that keeps growing means the flow
    /// asked for exceeds what the lanes carry).
    pub fn queued(&self) -> usize {
        self.arrivals.queued()
    }
}
