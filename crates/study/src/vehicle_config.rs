//! Vehicles as a `daf pass` scenario describes them (`[[vehicle]]`), internally tagged by
//! `model`, and their validation into `daf-sim`'s [`Vehicle`]s. Errors name the key:
//! `vehicle[2].mass: must be positive`. `daf-sim` takes the typed parameters
//! ([`RigidBodyParams`], a fleet [`daf_sim::fleet::VehicleType`] and a [`Trajectory`]).

use serde::{Deserialize, Serialize};

use daf_sim::error::{Param, VehicleField, VehicleRef};
use daf_sim::fleet::{MAX_GVW_FACTOR, MIN_GVW_FACTOR};
use daf_sim::loads::{MovingForce, SprungMass, Wheel};
use daf_sim::roughness::num;
use daf_sim::vehicle::{AxleParams, RigidBodyParams, constant_trajectory};
use daf_sim::{RigidBodyVehicle, Trajectory, Vehicle};

use crate::error::StudyError;

/// One `[[vehicle]]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum VehicleConfig {
    /// `model = "moving_force"`: a constant force.
    MovingForce(MovingForceConfig),
    /// `model = "sprung_mass"`: a body on a spring and damper, optionally on a wheel.
    SprungMass(SprungMassConfig),
    /// `model = "rigid_body"`: the multi-axle 3-D vehicle with explicit parameters.
    RigidBody(RigidBodyConfig),
    /// `model = "truck_2"`: the fleet library's 2-axle type.
    #[serde(rename = "truck_2")]
    Truck2(FleetVehicleConfig),
    /// `model = "truck_3"`: the fleet library's 3-axle type.
    #[serde(rename = "truck_3")]
    Truck3(FleetVehicleConfig),
    /// `model = "truck_4"`: the fleet library's 4-axle type.
    #[serde(rename = "truck_4")]
    Truck4(FleetVehicleConfig),
    /// `model = "truck_5"`: the fleet library's 5-axle type.
    #[serde(rename = "truck_5")]
    Truck5(FleetVehicleConfig),
    /// `model = "truck_6"`: the fleet library's 6-axle type.
    #[serde(rename = "truck_6")]
    Truck6(FleetVehicleConfig),
}

/// `model = "moving_force"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MovingForceConfig {
    /// N, down: the force.
    pub force: f64,
    /// m/s: constant speed.
    pub speed: f64,
    /// s: when it reaches the left support (default 0).
    #[serde(default)]
    pub entry_time: f64,
    /// Wheel track (`2·lane + side`, see `Road`; default 0).
    #[serde(default)]
    pub track: usize,
}

/// `model = "sprung_mass"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SprungMassConfig {
    /// kg: the sprung (body) mass.
    pub mass: f64,
    /// N/m: suspension stiffness.
    pub stiffness: f64,
    /// N·s/m: suspension damping (default 0).
    #[serde(default)]
    pub damping: f64,
    /// kg: optional wheel (unsprung) mass: on a tyre spring with `tyre_stiffness`, else in
    /// rigid contact with the deck (a moving mass, see [`SprungMass::with_rigid_wheel`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_mass: Option<f64>,
    /// N/m: tyre stiffness, with `wheel_mass` (absent: the wheel is in rigid contact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyre_stiffness: Option<f64>,
    /// N·s/m: tyre damping, with `wheel_mass` and `tyre_stiffness` (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyre_damping: Option<f64>,
    /// m/s: constant speed.
    pub speed: f64,
    /// s: when it reaches the left support (default 0).
    #[serde(default)]
    pub entry_time: f64,
    /// Wheel track (default 0).
    #[serde(default)]
    pub track: usize,
}

/// `[[vehicle]] model = "rigid_body"` of a scenario (docs/scenario.md): the parameters of
/// [`RigidBodyParams`] plus the motion and the lane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyConfig {
    /// m/s, constant.
    pub speed: f64,
    /// s: when the front axle reaches the left support (default 0).
    #[serde(default)]
    pub entry_time: f64,
    /// Lane (default 0): the wheels run on tracks `2·lane` (left) and `2·lane + 1` (right).
    #[serde(default)]
    pub lane: usize,
    /// Body pitch inertia, kg·m².
    pub pitch_inertia: f64,
    /// Body roll inertia, kg·m².
    pub roll_inertia: f64,
    /// `[[vehicle.axle]]`, front first.
    pub axle: Vec<AxleConfig>,
}

/// One `[[vehicle.axle]]` table: the keys of [`AxleParams`]. (Serde names it `AxleParams`, as
/// its messages did when the physics read it.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "AxleParams", deny_unknown_fields)]
pub struct AxleConfig {
    /// m behind the front axle (the front axle has 0).
    pub position: f64,
    /// Static axle load, N (both wheels, unsprung weight included).
    pub load: f64,
    /// Unsprung mass of one wheel, kg.
    pub wheel_mass: f64,
    /// Per wheel, N/m.
    pub suspension_stiffness: f64,
    /// Per wheel, N·s/m.
    pub suspension_damping: f64,
    /// Per wheel, N/m.
    pub tyre_stiffness: f64,
    /// Per wheel, N·s/m.
    pub tyre_damping: f64,
    /// m from the vehicle's centre line to each wheel.
    pub half_track: f64,
}

impl From<&AxleConfig> for AxleParams {
    fn from(a: &AxleConfig) -> Self {
        AxleParams {
            position: a.position,
            load: a.load,
            wheel_mass: a.wheel_mass,
            suspension_stiffness: a.suspension_stiffness,
            suspension_damping: a.suspension_damping,
            tyre_stiffness: a.tyre_stiffness,
            tyre_damping: a.tyre_damping,
            half_track: a.half_track,
        }
    }
}

impl RigidBodyConfig {
    /// The vehicle's parameters.
    pub fn params(&self) -> RigidBodyParams {
        RigidBodyParams {
            pitch_inertia: self.pitch_inertia,
            roll_inertia: self.roll_inertia,
            axles: self.axle.iter().map(AxleParams::from).collect(),
        }
    }

    /// Validate and build `[[vehicle]]` number `index` (errors name its keys, e.g.
    /// `vehicle[1].axle[0].load`).
    pub fn build(&self, index: usize) -> Result<RigidBodyVehicle, StudyError> {
        let v = VehicleRef::Listed(index);
        let tr = constant_trajectory(&v, self.speed, self.entry_time)?;
        Ok(RigidBodyVehicle::with_ref(&self.params(), tr, self.lane, v)?)
    }
}

/// `[[vehicle]] model = "<type name>"` of a scenario: a library vehicle with its motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetVehicleConfig {
    /// m/s, constant (absent when `trajectory` gives the motion).
    #[serde(default = "nan", skip_serializing_if = "is_nan")]
    pub speed: f64,
    /// s: when the front axle reaches the left support (default 0).
    #[serde(default)]
    pub entry_time: f64,
    /// Lane (default 0).
    #[serde(default)]
    pub lane: usize,
    /// Gross weight as a multiple of the type's nominal one (default 1; see
    /// [`RigidBodyParams::with_gvw_factor`]).
    #[serde(default = "one")]
    pub gvw_factor: f64,
    /// The front axle's motion as knots instead of `speed` and `entry_time`: times (s) and
    /// positions (m from the left support) joined by the monotone cubic the automaton's
    /// vehicles follow (how a screened event is re-run by `daf pass`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<KnotsConfig>,
}

/// `trajectory = { t_s = [...], x_m = [...] }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnotsConfig {
    /// s, strictly increasing, at least two.
    pub t_s: Vec<f64>,
    /// m, non-decreasing, one per time.
    pub x_m: Vec<f64>,
}

fn one() -> f64 {
    1.0
}

fn nan() -> f64 {
    f64::NAN
}

fn is_nan(v: &f64) -> bool {
    v.is_nan()
}

impl FleetVehicleConfig {
    /// Build the library type `name` as `[[vehicle]]` number `index` (errors name its keys,
    /// e.g. `vehicle[0].speed`).
    pub fn build(&self, name: &str, index: usize) -> Result<RigidBodyVehicle, StudyError> {
        let key = format!("vehicle[{index}]");
        let v = VehicleRef::Listed(index);
        let t = daf_sim::fleet::lookup(name, Param::vehicle(v.clone(), VehicleField::Type))?;
        let f = self.gvw_factor;
        if !(f.is_finite() && (MIN_GVW_FACTOR..=MAX_GVW_FACTOR).contains(&f)) {
            return Err(StudyError::scenario(
                format!("{key}.gvw_factor"),
                format!("must be in [{MIN_GVW_FACTOR}, {MAX_GVW_FACTOR}] (got {})", num(f)),
            ));
        }
        let tr = match &self.trajectory {
            None if self.speed.is_nan() => {
                return Err(StudyError::scenario(
                    format!("{key}.speed"),
                    "needs `speed` (m/s) or `trajectory`",
                ));
            }
            None => constant_trajectory(&v, self.speed, self.entry_time)?,
            Some(k) => {
                let ok = k.t_s.len() >= 2
                    && k.t_s.len() == k.x_m.len()
                    && k.t_s.iter().chain(&k.x_m).all(|v| v.is_finite())
                    && k.t_s.windows(2).all(|w| w[1] > w[0])
                    && k.x_m.windows(2).all(|w| w[1] >= w[0]);
                if !ok {
                    return Err(StudyError::scenario(
                        format!("{key}.trajectory"),
                        "needs t_s strictly increasing and x_m non-decreasing, as many of each, \
                         at least two, all finite",
                    ));
                }
                Trajectory::Monotone { t: k.t_s.clone(), x: k.x_m.clone() }
            }
        };
        Ok(RigidBodyVehicle::with_ref(&t.params.with_gvw_factor(f), tr, self.lane, v)?)
    }
}

impl VehicleConfig {
    /// Validate and build `[[vehicle]]` number `index`; errors name its keys (e.g.
    /// `vehicle[2].mass`).
    pub fn build(&self, index: usize) -> Result<Box<dyn Vehicle>, StudyError> {
        let key = &format!("vehicle[{index}]");
        let v = VehicleRef::Listed(index);
        match self {
            VehicleConfig::MovingForce(c) => {
                positive(key, "force", c.force)?;
                let tr = constant_trajectory(&v, c.speed, c.entry_time)?;
                Ok(Box::new(MovingForce::new(c.force, tr, c.track)))
            }
            VehicleConfig::SprungMass(c) => {
                positive(key, "mass", c.mass)?;
                positive(key, "stiffness", c.stiffness)?;
                non_negative(key, "damping", c.damping)?;
                let tr = constant_trajectory(&v, c.speed, c.entry_time)?;
                match (c.wheel_mass, c.tyre_stiffness, c.tyre_damping) {
                    (None, None, None) => Ok(Box::new(SprungMass::new(
                        c.mass,
                        c.stiffness,
                        c.damping,
                        None,
                        tr,
                        c.track,
                    ))),
                    (None, Some(_), _) | (None, None, Some(_)) => {
                        let k = if c.tyre_stiffness.is_some() {
                            "tyre_stiffness"
                        } else {
                            "tyre_damping"
                        };
                        Err(StudyError::scenario(
                            format!("{key}.{k}"),
                            "tyre keys need `wheel_mass`",
                        ))
                    }
                    // A wheel without a tyre spring rides on the deck in rigid contact.
                    (Some(m), None, None) => {
                        positive(key, "wheel_mass", m)?;
                        Ok(Box::new(SprungMass::with_rigid_wheel(
                            c.mass,
                            c.stiffness,
                            c.damping,
                            m,
                            tr,
                            c.track,
                        )))
                    }
                    (Some(_), None, Some(_)) => Err(StudyError::scenario(
                        format!("{key}.tyre_damping"),
                        "needs `tyre_stiffness` (without a tyre the wheel is in rigid contact)",
                    )),
                    (Some(m), Some(k), cd) => {
                        positive(key, "wheel_mass", m)?;
                        positive(key, "tyre_stiffness", k)?;
                        let cd = cd.unwrap_or(0.0);
                        non_negative(key, "tyre_damping", cd)?;
                        let wheel = Some(Wheel { mass: m, tyre_stiffness: k, tyre_damping: cd });
                        Ok(Box::new(SprungMass::new(
                            c.mass,
                            c.stiffness,
                            c.damping,
                            wheel,
                            tr,
                            c.track,
                        )))
                    }
                }
            }
            VehicleConfig::RigidBody(c) => Ok(Box::new(c.build(index)?)),
            _ => {
                let (name, c) = self.fleet().expect("every other variant is a fleet type");
                Ok(Box::new(c.build(name, index)?))
            }
        }
    }

    /// For a fleet type, its library name (the `model` tag) and its motion. The tags are
    /// written out per variant because serde's internally tagged enums need static names (a
    /// hand-written deserializer would lose the spans the scenario errors are named from);
    /// a test ties them to [`daf_sim::fleet::DEFAULT_NAMES`].
    pub fn fleet(&self) -> Option<(&'static str, &FleetVehicleConfig)> {
        let [n2, n3, n4, n5, n6] = daf_sim::fleet::DEFAULT_NAMES;
        match self {
            VehicleConfig::Truck2(c) => Some((n2, c)),
            VehicleConfig::Truck3(c) => Some((n3, c)),
            VehicleConfig::Truck4(c) => Some((n4, c)),
            VehicleConfig::Truck5(c) => Some((n5, c)),
            VehicleConfig::Truck6(c) => Some((n6, c)),
            _ => None,
        }
    }
}

fn positive(key: &str, name: &str, v: f64) -> Result<(), StudyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(StudyError::scenario(format!("{key}.{name}"), format!("must be positive (got {v})")))
    }
}

fn non_negative(key: &str, name: &str, v: f64) -> Result<(), StudyError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(StudyError::scenario(
            format!("{key}.{name}"),
            format!("must be non-negative (got {v})"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use daf_sim::fleet::DEFAULT_NAMES;

    #[test]
    fn fleet_tags_are_the_library_names() {
        // The serde tag of each variant (what a scenario writes as `model`) must be the name
        // `fleet()` reports and the library's, so that no type is reachable under two names.
        for name in DEFAULT_NAMES {
            let c: VehicleConfig = from_tag(name);
            let (n, f) = c.fleet().unwrap();
            assert_eq!(n, name);
            assert_eq!(f.speed, 20.0);
            assert!(daf_sim::fleet::find(n).is_some());
            c.build(0).unwrap();
        }
        let fc = FleetVehicleConfig {
            speed: 20.0,
            entry_time: 0.0,
            lane: 0,
            gvw_factor: 1.0,
            trajectory: None,
        };
        assert!(VehicleConfig::Truck2(fc).fleet().is_some());
    }

    #[test]
    fn extreme_gvw_factors_are_refused_naming_the_key() {
        let c = FleetVehicleConfig {
            speed: 20.0,
            entry_time: 0.0,
            lane: 0,
            gvw_factor: 1e300,
            trajectory: None,
        };
        let e = c.build("truck_3", 2).unwrap_err().to_string();
        assert!(e.contains("`vehicle[2].gvw_factor`") && e.contains("1e300"), "{e}");
        // The extremes accepted build for every type.
        for t in daf_sim::fleet::library() {
            for f in [MIN_GVW_FACTOR, MAX_GVW_FACTOR] {
                let c = FleetVehicleConfig { gvw_factor: f, ..c.clone() };
                c.build(t.name, 0).unwrap();
            }
        }
    }

    /// A fleet `VehicleConfig` deserialized from its tag, through serde's own value type.
    fn from_tag(model: &str) -> VehicleConfig {
        use serde::de::IntoDeserializer;
        use serde::de::value::{Error, MapDeserializer};
        let entries = [("model", model.to_string()), ("speed", "20".to_string())];
        // `speed` must arrive as a number: deserialize through a small map of enum values.
        #[derive(Clone)]
        enum V {
            S(String),
            F(f64),
        }
        impl<'de> IntoDeserializer<'de, Error> for V {
            type Deserializer = VDe;
            fn into_deserializer(self) -> VDe {
                VDe(self)
            }
        }
        struct VDe(V);
        impl<'de> serde::Deserializer<'de> for VDe {
            type Error = Error;
            fn deserialize_any<W: serde::de::Visitor<'de>>(self, v: W) -> Result<W::Value, Error> {
                match self.0 {
                    V::S(s) => v.visit_string(s),
                    V::F(f) => v.visit_f64(f),
                }
            }
            serde::forward_to_deserialize_any! {
                bool i8 i16 i32 i64 u8 u16 u32 u64 f32 f64 char str string bytes byte_buf
                option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
                identifier ignored_any
            }
        }
        let map = entries
            .into_iter()
            .map(|(k, v)| (k, if k == "speed" { V::F(v.parse().unwrap()) } else { V::S(v) }));
        VehicleConfig::deserialize(MapDeserializer::<_, Error>::new(map)).unwrap()
    }
}
