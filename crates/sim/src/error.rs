//! The crate's one error type, and the physical parameters its messages are about.
//!
//! `daf-sim` is a physics library: an error about a value names it by [`Param`], the physical
//! parameter (the time step, a girder's inertia, the load on axle 2 of a vehicle), never by the
//! key of a scenario file or a command-line flag. Each caller names the parameters its own way
//! through [`Names`] (`daf-study` as the scenario key `simulation.dt`, `daf roughness` as the
//! flag `--n-min`); the [`fmt::Display`] form uses the physics words of [`Param::describe`].

use std::fmt;

use thiserror::Error;

/// One enum of parameters of a component: each variant with its snake-case name (the field of
/// the typed parameters that holds it) and its description in physics words.
macro_rules! params {
    ($(#[$m:meta])* $name:ident { $($v:ident => $field:literal, $words:literal;)* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum $name {
            $(#[doc = concat!("The ", $words, ".")] $v,)*
        }

        impl $name {
            /// The parameter's name in snake case, as the typed parameters' field spells it.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$v => $field,)*
                }
            }

            /// The parameter in physics words (`time step dt`).
            pub fn describe(self) -> &'static str {
                match self {
                    $($name::$v => $words,)*
                }
            }
        }
    };
}

params! {
    /// A parameter of the coupled solver ([`crate::SolverOptions`], [`crate::Integrator`]).
    SolverParam {
        Dt => "dt", "time step dt";
        Duration => "duration", "simulated duration";
        Tolerance => "tolerance", "tolerance of the wheel–deck iteration";
        MaxIterations => "max_iterations", "maximum number of wheel–deck iterations";
        ApproachLength => "approach_length", "approach length before the deck";
        Modes => "modes", "number of modes";
    }
}

params! {
    /// A parameter of a deck ([`crate::BridgeConfig`], [`crate::GrillageParams`]).
    DeckParam {
        Deck => "deck", "deck as a whole (its matrices)";
        Span => "span", "span";
        YoungsModulus => "youngs_modulus", "Young's modulus";
        Inertia => "inertia", "second moment of area of the beam";
        MassPerLength => "mass_per_length", "mass per unit length";
        Elements => "elements", "number of finite elements along the span";
        DampingRatio => "damping_ratio", "damping ratio";
        GirderInertia => "girder_inertia", "second moment of area of a girder";
        GirderTorsion => "girder_torsion", "torsion constant of a girder";
        GirderPolarMass => "girder_polar_mass", "polar mass moment of a girder per unit length";
        SlabThickness => "slab_thickness", "slab thickness";
        DiaphragmInertia => "diaphragm_inertia", "second moment of area of a diaphragm";
        DiaphragmTorsion => "diaphragm_torsion", "torsion constant of a diaphragm";
        TransverseInertia => "transverse_inertia", "transverse bending inertia of the slab";
        TransverseTorsion => "transverse_torsion", "transverse torsion constant of the slab";
        PoissonRatio => "poisson_ratio", "Poisson's ratio";
        Girders => "girders", "number of girders";
        GirderSpacing => "girder_spacing", "girder spacing";
        Width => "width", "deck width";
        LaneCentres => "lane_centres", "transverse positions of the lane centres";
    }
}

params! {
    /// A parameter of the traffic automaton ([`crate::traffic::TrafficConfig`]) or of a
    /// record's traffic.
    TrafficParam {
        Lanes => "lanes", "number of traffic lanes";
        CellLength => "cell_length", "automaton cell length";
        TimeStep => "time_step", "automaton update interval";
        MaxSpeed => "max_speed", "maximum speed per lane (cells per update)";
        Slowdown => "slowdown", "random slowdown probability";
        LaneChange => "lane_change", "lane-change probability";
        KeepSlow => "keep_slow", "probability of returning to the slower lane";
        Boundary => "boundary", "road boundary (open road or ring)";
        Flow => "flow", "traffic flow per lane";
        MinHeadway => "min_headway", "minimum headway";
        UpstreamLength => "upstream_length", "road length upstream of the deck";
        DownstreamLength => "downstream_length", "road length downstream of the deck";
        Density => "density", "traffic density per lane";
        RingLength => "ring_length", "ring circumference";
        Warmup => "warmup", "warm-up time";
        Duration => "duration", "window duration";
        WindowStart => "window_start", "rule for the start of a window";
        MaxWait => "max_wait", "longest wait for a window";
        Classes => "classes", "vehicle classes of the traffic mix";
        Record => "record", "weigh-in-motion record";
        CentreTransverse => "centre_transverse", "transverse position of the record's lane centre";
        WindowChoice => "window_choice", "rule for choosing a window of the record";
        Sample => "sample", "sample index";
    }
}

params! {
    /// A field of one vehicle class of the traffic mix.
    ClassField {
        Share => "share", "share in the mix";
        Type => "name", "vehicle type";
        Length => "length", "vehicle length";
        FrontOverhang => "front_overhang", "front overhang";
    }
}

params! {
    /// A parameter of the ring-road diagram ([`crate::traffic::ring::RingRoad`]).
    RingParam {
        Cells => "cells", "number of ring cells";
        Steps => "steps", "number of measured updates";
        Warmup => "warmup", "number of warm-up updates";
        DensityStep => "step", "density step of the diagram";
    }
}

params! {
    /// A parameter of the static screening ([`crate::screening`]).
    ScreeningParam {
        Dx => "dx", "screening sample spacing";
        Days => "days", "screened days";
    }
}

params! {
    /// A parameter of a random road profile ([`crate::ProfileSpec`], [`crate::Spectrum`]).
    RoughnessParam {
        GdN0 => "gd_n0", "roughness coefficient Gd(n0)";
        Waviness => "waviness", "waviness exponent";
        NMin => "n_min", "lowest spatial frequency n_min";
        NMax => "n_max", "highest spatial frequency n_max";
        Dx => "dx", "profile grid spacing";
        XStart => "x_start", "start of the profile";
        Length => "length", "profile length";
        Lanes => "lanes", "number of lanes of the profile";
        PatchLength => "patch_length", "tyre-patch length";
    }
}

params! {
    /// A part of a prescribed road profile ([`crate::RoadProfile`]).
    ProfileParam {
        Profile => "profile", "prescribed road profile";
        X => "x", "positions of the prescribed profile";
        Dx => "dx", "spacing of the prescribed profile";
    }
}

params! {
    /// A parameter of a vehicle ([`crate::vehicle::RigidBodyParams`], its motion).
    VehicleField {
        Type => "type", "vehicle type";
        Axles => "axles", "axle layout";
        PitchInertia => "pitch_inertia", "pitch inertia of the body";
        RollInertia => "roll_inertia", "roll inertia of the body";
        Load => "load", "static load";
        WheelMass => "wheel_mass", "wheel (unsprung) mass";
        SuspensionStiffness => "suspension_stiffness", "suspension stiffness";
        SuspensionDamping => "suspension_damping", "suspension damping";
        TyreStiffness => "tyre_stiffness", "tyre stiffness";
        TyreDamping => "tyre_damping", "tyre damping";
        HalfTrack => "half_track", "half-track";
        Position => "position", "position behind the front axle";
        Speed => "speed", "speed";
        EntryTime => "entry_time", "entry time";
    }
}

params! {
    /// A parameter of the random gross weight of the fleet's vehicles ([`crate::fleet::GvwVariation`]).
    GvwParam {
        Cov => "cov", "coefficient of variation of the gross weight";
        MinFactor => "min_factor", "smallest gross-weight factor";
        MaxFactor => "max_factor", "largest gross-weight factor";
    }
}

/// Which vehicle a [`Param::Vehicle`] is about: the context a caller gives when it builds one.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum VehicleRef {
    /// The vehicle in hand, without context.
    #[default]
    Unnamed,
    /// Vehicle `i` (from 0) of the caller's list.
    Listed(usize),
    /// A vehicle of the fleet type of this name.
    Type(String),
    /// The vehicle of this line of a weigh-in-motion record.
    RecordLine(usize),
}

impl fmt::Display for VehicleRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VehicleRef::Unnamed => f.write_str("the vehicle"),
            VehicleRef::Listed(i) => write!(f, "vehicle {i}"),
            VehicleRef::Type(name) => write!(f, "the `{name}`"),
            VehicleRef::RecordLine(line) => write!(f, "the vehicle of record line {line}"),
        }
    }
}

/// A physical parameter `daf-sim` checks: what an error is about.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Param {
    /// A parameter of the coupled solver.
    Solver(SolverParam),
    /// Response location `k` (from 0), a fraction of the span.
    OutputLocation(usize),
    /// A parameter of the deck.
    Deck(DeckParam),
    /// Intermediate support `k` (from 0) of a continuous beam.
    Support(usize),
    /// Diaphragm `k` (from 0) of a grillage.
    Diaphragm(usize),
    /// A parameter of the traffic.
    Traffic(TrafficParam),
    /// A field of vehicle class `class` (from 0) of the traffic mix.
    Class {
        /// The class.
        class: usize,
        /// The field.
        field: ClassField,
    },
    /// A parameter of the ring-road diagram.
    Ring(RingParam),
    /// A parameter of the static screening.
    Screening(ScreeningParam),
    /// A parameter of a random road profile.
    Roughness(RoughnessParam),
    /// A part of a prescribed road profile.
    Profile(ProfileParam),
    /// A parameter of a vehicle: of the whole vehicle (`axle: None`) or of one axle.
    Vehicle {
        /// Which vehicle.
        vehicle: VehicleRef,
        /// The axle (from 0, front first), for a per-axle field.
        axle: Option<usize>,
        /// The field.
        field: VehicleField,
    },
    /// A parameter of the random gross weight.
    Gvw(GvwParam),
}

impl Param {
    /// A field of a vehicle as a whole.
    pub fn vehicle(vehicle: VehicleRef, field: VehicleField) -> Param {
        Param::Vehicle { vehicle, axle: None, field }
    }

    /// A field of one axle of a vehicle.
    pub fn axle(vehicle: VehicleRef, axle: usize, field: VehicleField) -> Param {
        Param::Vehicle { vehicle, axle: Some(axle), field }
    }

    /// The parameter in physics words (`time step dt`, `static load of axle 1 of vehicle 2`).
    pub fn describe(&self) -> String {
        match self {
            Param::Solver(p) => p.describe().to_string(),
            Param::OutputLocation(k) => format!("response location {k}"),
            Param::Deck(p) => p.describe().to_string(),
            Param::Support(k) => format!("position of intermediate support {k}"),
            Param::Diaphragm(k) => format!("position of diaphragm {k}"),
            Param::Traffic(p) => p.describe().to_string(),
            Param::Class { class, field } => {
                format!("{} of vehicle class {class}", field.describe())
            }
            Param::Ring(p) => p.describe().to_string(),
            Param::Screening(p) => p.describe().to_string(),
            Param::Roughness(p) => p.describe().to_string(),
            Param::Profile(p) => p.describe().to_string(),
            Param::Vehicle { vehicle, axle: None, field } => {
                format!("{} of {vehicle}", field.describe())
            }
            Param::Vehicle { vehicle, axle: Some(a), field } => {
                format!("{} of axle {a} of {vehicle}", field.describe())
            }
            Param::Gvw(p) => p.describe().to_string(),
        }
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

impl From<SolverParam> for Param {
    fn from(p: SolverParam) -> Self {
        Param::Solver(p)
    }
}

impl From<DeckParam> for Param {
    fn from(p: DeckParam) -> Self {
        Param::Deck(p)
    }
}

impl From<TrafficParam> for Param {
    fn from(p: TrafficParam) -> Self {
        Param::Traffic(p)
    }
}

impl From<RingParam> for Param {
    fn from(p: RingParam) -> Self {
        Param::Ring(p)
    }
}

impl From<ScreeningParam> for Param {
    fn from(p: ScreeningParam) -> Self {
        Param::Screening(p)
    }
}

impl From<RoughnessParam> for Param {
    fn from(p: RoughnessParam) -> Self {
        Param::Roughness(p)
    }
}

impl From<ProfileParam> for Param {
    fn from(p: ProfileParam) -> Self {
        Param::Profile(p)
    }
}

impl From<GvwParam> for Param {
    fn from(p: GvwParam) -> Self {
        Param::Gvw(p)
    }
}

/// How a caller names parameters in messages.
pub trait Names {
    /// The name of `p` (`simulation.dt`, `--n-min`).
    fn name(&self, p: &Param) -> String;
}

/// The library's own names: the physics words of [`Param::describe`].
#[derive(Debug, Clone, Copy, Default)]
pub struct PhysicsNames;

impl Names for PhysicsNames {
    fn name(&self, p: &Param) -> String {
        p.describe()
    }
}

/// One piece of a [`Reason`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Piece {
    /// Plain text.
    Text(String),
    /// A parameter, named by the caller.
    Param(Param),
}

impl From<&str> for Piece {
    fn from(s: &str) -> Self {
        Piece::Text(s.to_string())
    }
}

impl From<String> for Piece {
    fn from(s: String) -> Self {
        Piece::Text(s)
    }
}

impl From<Param> for Piece {
    fn from(p: Param) -> Self {
        Piece::Param(p)
    }
}

/// What is wrong with a parameter: text that may name other parameters (`must exceed n_min`),
/// which each caller names its own way.
#[derive(Debug, Clone, PartialEq)]
pub struct Reason(Vec<Piece>);

impl Reason {
    /// A reason from its pieces.
    pub fn new(pieces: Vec<Piece>) -> Self {
        Reason(pieces)
    }

    /// The pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.0
    }

    /// The reason as text, with parameters named by `names`.
    pub fn render(&self, names: &dyn Names) -> String {
        let mut s = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => s.push_str(t),
                Piece::Param(p) => s.push_str(&names.name(p)),
            }
        }
        s
    }
}

impl From<&str> for Reason {
    fn from(s: &str) -> Self {
        Reason(vec![s.into()])
    }
}

impl From<String> for Reason {
    fn from(s: String) -> Self {
        Reason(vec![s.into()])
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(&PhysicsNames))
    }
}

/// Everything that can go wrong in `daf-sim`.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter is out of its admissible range.
    #[error("invalid {param}: {reason}")]
    InvalidParameter {
        /// The parameter.
        param: Param,
        /// What is wrong with it.
        reason: Reason,
    },
    /// The time integration produced a non-finite state.
    #[error("solver diverged at t = {t} s (step {step})")]
    Diverged { t: f64, step: usize },
    /// The wheel–deck fixed-point iteration did not reach its tolerance.
    #[error("coupling did not converge at t = {t} s after {iterations} iterations")]
    NotConverged { t: f64, iterations: usize },
    /// A prescribed road profile does not cover a wheel's path.
    #[error("road profile covers x = {x_min} .. {x_max} m but a wheel reaches x = {x} m")]
    ProfileTooShort { x: f64, x_min: f64, x_max: f64 },
    /// A line of a weigh-in-motion record is malformed; `origin` names the file, `field` the
    /// field of the line that is wrong.
    #[error("{origin}: line {line}: field `{field}`: {reason}")]
    BadRecord { origin: String, line: usize, field: String, reason: String },
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
    pub fn invalid(param: impl Into<Param>, reason: impl Into<Reason>) -> Self {
        SimError::InvalidParameter { param: param.into(), reason: reason.into() }
    }

    /// The parameter the error is about, if any.
    pub fn param(&self) -> Option<&Param> {
        match self {
            SimError::InvalidParameter { param, .. } => Some(param),
            _ => None,
        }
    }

    /// The one-line message with parameters named by `names` (the [`fmt::Display`] form uses
    /// [`PhysicsNames`]).
    pub fn message(&self, names: &dyn Names) -> String {
        match self {
            SimError::InvalidParameter { param, reason } => {
                format!("`{}`: {}", names.name(param), reason.render(names))
            }
            other => other.to_string(),
        }
    }

    /// True when the error is the user's input (exit code 2), false for a failure of the run.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SimError::InvalidParameter { .. }
                | SimError::ProfileTooShort { .. }
                | SimError::BadRecord { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A caller's names: here a scenario-like key, to check that reasons use them too.
    struct Keys;
    impl Names for Keys {
        fn name(&self, p: &Param) -> String {
            match p {
                Param::Roughness(r) => format!("roughness.{}", r.name()),
                other => format!("{other:?}"),
            }
        }
    }

    #[test]
    fn errors_name_physical_parameters_and_callers_rename_them() {
        let e = SimError::invalid(
            RoughnessParam::NMax,
            Reason::new(vec!["must exceed ".into(), Param::Roughness(RoughnessParam::NMin).into()]),
        );
        assert_eq!(e.param(), Some(&Param::Roughness(RoughnessParam::NMax)));
        assert_eq!(
            e.to_string(),
            "invalid highest spatial frequency n_max: must exceed lowest spatial frequency n_min"
        );
        assert_eq!(e.message(&Keys), "`roughness.n_max`: must exceed roughness.n_min");
        let e = SimError::invalid(
            Param::axle(VehicleRef::Listed(2), 1, VehicleField::Load),
            "must be positive",
        );
        assert_eq!(e.to_string(), "invalid static load of axle 1 of vehicle 2: must be positive");
        assert!(e.is_bad_input());
    }
}
