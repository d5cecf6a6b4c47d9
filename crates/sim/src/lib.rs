//! `daf-sim`: the physics of a vehicle–bridge crossing.
//!
//! Road roughness (ISO 8608), vehicle models and the fleet, the traffic cellular automaton, the
//! finite-element bridge and its time integration, the wheel–deck coupling and the DAF measures.
//! No I/O: every stage is a function or a stepper; callers record what they need.
//!
//! Sign conventions (docs/model.md): SI units; vertical displacements and forces positive downward;
//! roughness elevation positive upward.

pub mod error;
pub mod interface;

// The bridge and the coupled solver.
pub mod bridge;
pub mod coupling;
pub mod deck;
pub mod grillage;
pub mod integrate;
pub mod linalg;
pub mod loads;
pub mod response;
pub mod sparse;
pub mod vehicle_config;

// Vehicles, the fleet and the road.
pub mod fleet;
pub mod roughness;
pub mod vehicle;

// Random traffic.
pub mod screening;
pub mod traffic;

pub use deck::{Deck, Probe, ShapeEval};
pub use error::SimError;
pub use grillage::{Grillage, GrillageParams};
pub use interface::{
    LaneChange, LateralPath, LateralState, Positioned, Road, SmoothRoad, Trajectory, Vehicle,
};
