//! Vehicles as a `daf pass` scenario describes them (`[[vehicle]]`), internally tagged by
//! `model`, and their validation into `daf-sim`'s [`Vehicle`]s. Errors name the key:
//! `vehicle[2].mass: must be positive`.

use serde::{Deserialize, Serialize};

use daf_sim::loads::{MovingForce, SprungMass, Wheel};
use daf_sim::vehicle::constant_trajectory;
use daf_sim::{SimError, Vehicle};

/// One `[[vehicle]]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum VehicleConfig {
    /// `model = "moving_force"`: a constant force.
    MovingForce(MovingForceConfig),
    /// `model = "sprung_mass"`: a body on a spring and damper, optionally on a wheel.
    SprungMass(SprungMassConfig),
    /// `model = "rigid_body"`: the multi-axle 3-D vehicle with explicit parameters.
    RigidBody(daf_sim::vehicle::RigidBodyConfig),
    /// `model = "truck_2"`: the fleet library's 2-axle type.
    #[serde(rename = "truck_2")]
    Truck2(daf_sim::fleet::FleetVehicleConfig),
    /// `model = "truck_3"`: the fleet library's 3-axle type.
    #[serde(rename = "truck_3")]
    Truck3(daf_sim::fleet::FleetVehicleConfig),
    /// `model = "truck_4"`: the fleet library's 4-axle type.
    #[serde(rename = "truck_4")]
    Truck4(daf_sim::fleet::FleetVehicleConfig),
    /// `model = "truck_5"`: the fleet library's 5-axle type.
    #[serde(rename = "truck_5")]
    Truck5(daf_sim::fleet::FleetVehicleConfig),
    /// `model = "truck_6"`: the fleet library's 6-axle type.
    #[serde(rename = "truck_6")]
    Truck6(daf_sim::fleet::FleetVehicleConfig),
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

impl VehicleConfig {
    /// Validate and build the vehicle; `key` prefixes error names (e.g. `vehicle[2]`).
    pub fn build(&self, key: &str) -> Result<Box<dyn Vehicle>, SimError> {
        match self {
            VehicleConfig::MovingForce(c) => {
                positive(key, "force", c.force)?;
                let tr = constant_trajectory(key, c.speed, c.entry_time)?;
                Ok(Box::new(MovingForce::new(c.force, tr, c.track)))
            }
            VehicleConfig::SprungMass(c) => {
                positive(key, "mass", c.mass)?;
                positive(key, "stiffness", c.stiffness)?;
                non_negative(key, "damping", c.damping)?;
                let tr = constant_trajectory(key, c.speed, c.entry_time)?;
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
                        Err(SimError::invalid(format!("{key}.{k}"), "tyre keys need `wheel_mass`"))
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
                    (Some(_), None, Some(_)) => Err(SimError::invalid(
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
            VehicleConfig::RigidBody(c) => Ok(Box::new(c.build(key)?)),
            _ => {
                let (name, c) = self.fleet().expect("every other variant is a fleet type");
                Ok(Box::new(c.build(name, key)?))
            }
        }
    }

    /// For a fleet type, its library name (the `model` tag) and its motion. The tags are
    /// written out per variant because serde's internally tagged enums need static names (a
    /// hand-written deserializer would lose the spans the scenario errors are named from);
    /// a test ties them to [`daf_sim::fleet::DEFAULT_NAMES`].
    pub fn fleet(&self) -> Option<(&'static str, &daf_sim::fleet::FleetVehicleConfig)> {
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

fn positive(key: &str, name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(format!("{key}.{name}"), format!("must be positive (got {v})")))
    }
}

fn non_negative(key: &str, name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(format!("{key}.{name}"), format!("must be non-negative (got {v})")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use daf_sim::fleet::{DEFAULT_NAMES, FleetVehicleConfig};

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
            c.build("vehicle[0]").unwrap();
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
