//! `daf-sim`: the physics of a vehicle–bridge crossing.
//!
//! Road roughness (ISO 8608), vehicle models and the fleet, the traffic cellular automaton, the
//! finite-element bridge and its time integration, the wheel–deck coupling and the DAF measures.
//! No I/O: every stage is a function or a stepper; callers record what they need.
//!
//! Sign conventions (docs/model.md): SI units; vertical displacements and forces positive downward;
//! roughness elevation positive upward.
//!
//! The entry points are re-exported here: a [`BridgeConfig`] builds a [`Bridge`] (or a
//! [`Grillage`]), vehicles ([`MovingForce`], [`SprungMass`], [`RigidBodyVehicle`]) follow a
//! [`Trajectory`] over a [`Road`] ([`SmoothRoad`], or a [`RoadProfile`] drawn by a
//! [`ProfileGenerator`] for an ISO 8608 [`RoughnessClass`]), [`simulate`] runs one crossing with
//! [`SolverOptions`] and returns the [`Response`], whose [`daf_measures`] are the DAFs.
//!
//! One crossing of Yang & Yau's (1997) 25 m beam by a sprung mass at 100 km/h; their midspan
//! deflection is 2.407 mm against 2.206 mm static:
//!
//! ```
//! use daf_sim::{BridgeConfig, SmoothRoad, SolverOptions, SprungMass, Trajectory, Vehicle};
//!
//! let beam = BridgeConfig {
//!     span: 25.0,
//!     elements: 20,
//!     youngs_modulus: 2.87e9,
//!     inertia: 2.9,
//!     mass_per_length: 2303.0,
//!     damping_ratio: 0.0,
//!     supports: vec![],
//! }
//! .build()?;
//! let v = 100.0 / 3.6;
//! let car = SprungMass::new(5750.0, 1.595e6, 0.0, None, Trajectory::Constant { speed: v, entry_time: 0.0 }, 0);
//! let mut vehicles: Vec<Box<dyn Vehicle>> = vec![Box::new(car)];
//! let opts = SolverOptions { dt: 1e-3, duration: 25.0 / v, ..SolverOptions::default() };
//! let response = daf_sim::simulate(&beam, &mut vehicles, &SmoothRoad, &opts, &[0.5])?;
//! let m = daf_sim::daf_measures(&response)[0];
//! assert!((m.d_max_m * 1e3 - 2.407).abs() < 0.01, "{} mm", m.d_max_m * 1e3);
//! assert!((m.s_max_m * 1e3 - 2.206).abs() < 0.001, "{} mm", m.s_max_m * 1e3);
//! # Ok::<(), daf_sim::SimError>(())
//! ```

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

// Vehicles, the fleet and the road.
pub mod fleet;
pub mod roughness;
pub mod vehicle;

// Random traffic.
pub mod screening;
mod simd;
pub mod traffic;

pub use bridge::{Bridge, BridgeConfig};
pub use coupling::{CoupledSolver, SolverOptions, simulate};
pub use deck::{Deck, Probe, ShapeEval};
pub use error::SimError;
pub use grillage::{Grillage, GrillageParams};
pub use integrate::Integrator;
pub use interface::{
    LaneChange, LateralPath, LateralState, Positioned, Road, SmoothRoad, Trajectory, Vehicle,
};
pub use loads::{G, MovingForce, SprungMass};
pub use response::{DafMeasures, Response, daf_measures};
pub use roughness::{ProfileGenerator, ProfileSpec, RoadProfile, RoughnessClass, Spectrum};
pub use vehicle::RigidBodyVehicle;
