//! `[simulation]` of a `daf pass` scenario and the names its keys take: the file format of
//! the coupled solver's options, read here so that the solver takes typed
//! [`SolverOptions`] (`daf run` reads the same keys through
//! [`crate::physics::SimulationSection`]).

use serde::{Deserialize, Serialize};

use daf_sim::SimError;
use daf_sim::coupling::{Activation, SolverOptions};
use daf_sim::integrate::Integrator;

/// Name of the bridge integrator in a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// [`Integrator::Newmark`].
    Newmark,
    /// [`Integrator::Modal`] with `modes` modes.
    Modal,
}

/// Name of the activation rule in a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActivationName {
    /// [`Activation::AtStart`].
    AtStart,
    /// [`Activation::Approach`] with `approach_length`.
    Approach,
}

/// The `[simulation]` table of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// s: time step (default 0.001).
    pub dt: f64,
    /// s: simulated time, a whole number of steps `dt`. Absent (`daf pass`): until the last
    /// vehicle's last axle leaves the deck plus two periods of free vibration of the first mode
    /// (constant-speed vehicles only; `daf_study::pass::auto_duration`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// `"modal"` (default) or `"newmark"`.
    pub integrator: IntegratorName,
    /// Modes kept by `integrator = "modal"` (default 10; more than the bridge has means all).
    pub modes: usize,
    /// Relative tolerance of the coupling iteration (default 1e-6).
    pub tolerance: f64,
    /// Most coupling passes per step (default 50).
    pub max_iterations: usize,
    /// `"at_start"` (default) or `"approach"`.
    pub activation: ActivationName,
    /// m: run-up for `activation = "approach"` (default 25, the paper's).
    pub approach_length: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        let o = SolverOptions::default();
        Self {
            dt: o.dt,
            duration: None,
            integrator: IntegratorName::Modal,
            modes: 10,
            tolerance: o.tolerance,
            max_iterations: o.max_iterations,
            activation: ActivationName::AtStart,
            approach_length: 25.0,
        }
    }
}

impl SimulationConfig {
    /// The solver options, with `duration` standing in for an absent `duration` key.
    pub fn options(&self, duration: f64) -> Result<SolverOptions, SimError> {
        let o = SolverOptions {
            dt: self.dt,
            duration: self.duration.unwrap_or(duration),
            integrator: match self.integrator {
                IntegratorName::Newmark => Integrator::Newmark,
                IntegratorName::Modal => Integrator::Modal { modes: self.modes },
            },
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            activation: match self.activation {
                ActivationName::AtStart => Activation::AtStart,
                ActivationName::Approach => Activation::Approach { length_m: self.approach_length },
            },
        };
        o.validate()?;
        // A duration that is not a whole number of steps is accepted: the run rounds the step
        // count up (`SolverOptions::steps`) and says where it ends.
        Ok(o)
    }
}
