//! Random traffic: the multi-lane cellular automaton of the paper (§2.1.2; docs/model.md §4) and
//! the traffic samples it gives the coupled solver.
//!
//! - [`ca`]: the automaton (cells, multi-cell vehicles, symmetric STCA lane changes,
//!   Nagel–Schreckenberg with slowdown `p`), open road or ring.
//! - [`config`]: the automaton's typed parameters and their validation (the scenario's
//!   `[traffic]` table is read by `daf-study`).
//! - [`ring`]: random placement on a ring and the fundamental diagram.
//! - [`stream`]: the open road run continuously (the static screening of long traffic).
//! - [`window`]: one sample — warm-up, the window over the bridge, trajectories.
//! - [`wim`]: weigh-in-motion records (CASTOR, CSV) as the traffic instead of the automaton
//!   (the `traffic.source` and `[traffic.wim]` keys are read by `daf-study`).
//!
//! The study calls [`TrafficConfig::validate`] once and [`sample_window`] per sample with that
//! sample's own generator. `docs/traffic.md` documents the rules, the arrival model, the
//! window and every key.

pub mod ca;
#[cfg(test)]
mod ca_ref;
pub mod config;
pub mod ring;
pub mod stream;
pub mod wim;
pub mod window;

pub use ca::{Automaton, CaVehicle, StepReport};
pub use config::{
    Boundary, Class, DEFAULT_SHARES, MAX_CELLS, MAX_STEPS, MAX_VEHICLE_LENGTH, Traffic,
    TrafficConfig, VehicleClass, WindowStart, default_classes,
};
pub use ring::{
    FlowPoint, MAX_DIAGRAM_POINTS, MAX_RING_CELLS, MAX_RING_STEPS, RingRoad, density_grid,
    place_on_ring, vehicles_for_density,
};
/// The automaton's own generator, seeded with 32 bytes drawn from the caller's: the run is a
/// pure function of the caller's stream, and the hot loop is monomorphised here.
fn own_generator<R: rand::Rng + ?Sized>(rng: &mut R) -> rand::rngs::ChaCha8Rng {
    use rand::SeedableRng;
    let mut seed = [0u8; 32];
    rng.fill_bytes(&mut seed);
    rand::rngs::ChaCha8Rng::from_seed(seed)
}

pub use stream::RoadStream;
pub use window::{LaneSwitch, TrafficSample, TrafficStats, WindowVehicle, sample_window};
