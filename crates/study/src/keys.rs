//! The scenario keys of `daf-sim`'s physical parameters: the one place that knows how a
//! scenario file names what the physics checks.
//!
//! `daf-sim` names a bad value by its [`Param`] (the time step, the load on axle 1 of
//! vehicle 2); a study reports it as the key the user wrote (`simulation.dt`,
//! `vehicle[2].axle[1].load`), here, so that messages name the scenario file's keys while the
//! physics takes typed parameters.

use daf_sim::error::{
    DeckParam, Names, Param, ProfileParam, TrafficParam, VehicleField, VehicleRef,
};

/// The scenario key of `p` (`simulation.dt`, `traffic.class[2].length`,
/// `vehicle[1].axle[0].position`).
pub fn key(p: &Param) -> String {
    match p {
        Param::Solver(s) => format!("simulation.{}", s.name()),
        Param::OutputLocation(k) => format!("output.locations[{k}]"),
        Param::Deck(DeckParam::Deck) => "bridge".into(),
        Param::Deck(DeckParam::LaneCentres) => "bridge.lanes".into(),
        Param::Deck(d) => format!("bridge.{}", d.name()),
        Param::Support(k) => format!("bridge.supports[{k}]"),
        Param::Diaphragm(k) => format!("bridge.diaphragms[{k}]"),
        Param::Traffic(t) => match t {
            TrafficParam::Classes => "traffic.class".into(),
            TrafficParam::Record => "traffic.wim.file".into(),
            TrafficParam::CentreTransverse => "traffic.wim.centre_transverse".into(),
            TrafficParam::WindowChoice => "traffic.wim.windows".into(),
            TrafficParam::Sample => "study.samples".into(),
            t => format!("traffic.{}", t.name()),
        },
        Param::Class { class, field } => format!("traffic.class[{class}].{}", field.name()),
        // The ring-road diagram has no scenario table (`daf traffic diagram` names its flags).
        Param::Ring(r) => r.name().into(),
        Param::Screening(s) => format!("screening.{}", s.name()),
        Param::Roughness(r) => format!("roughness.{}", r.name()),
        Param::Profile(ProfileParam::Profile) => "profile".into(),
        Param::Profile(ProfileParam::X) => "profile.x_m".into(),
        Param::Profile(ProfileParam::Dx) => "profile.dx".into(),
        Param::Vehicle { vehicle, axle, field } => {
            let field = match field {
                VehicleField::Type => "model",
                VehicleField::Axles => "axle",
                f => f.name(),
            };
            let field = match axle {
                Some(a) => format!("axle[{a}].{field}"),
                None => field.to_string(),
            };
            match vehicle_prefix(vehicle) {
                Some(prefix) => format!("{prefix}.{field}"),
                None => field,
            }
        }
        Param::Gvw(g) => format!("fleet.gvw.{}", g.name()),
        // A parameter added to `daf-sim` after this table: its physics words.
        other => other.describe(),
    }
}

/// The key under which a vehicle's parameters are written, if any: `vehicle[i]` for the
/// scenario's `[[vehicle]]` i, a fleet type's name, a record's line.
fn vehicle_prefix(v: &VehicleRef) -> Option<String> {
    match v {
        VehicleRef::Unnamed => None,
        VehicleRef::Listed(i) => Some(format!("vehicle[{i}]")),
        VehicleRef::Type(name) => Some(name.clone()),
        VehicleRef::RecordLine(line) => Some(format!("traffic.wim line {line}")),
        _ => None,
    }
}

/// `daf-sim`'s parameters named by their scenario keys, for [`daf_sim::SimError::message`]
/// and [`daf_sim::error::Reason::render`].
#[derive(Debug, Clone, Copy, Default)]
pub struct ScenarioKeys;

impl Names for ScenarioKeys {
    fn name(&self, p: &Param) -> String {
        key(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use daf_sim::error::{ClassField, GvwParam, RoughnessParam, ScreeningParam, SolverParam};

    #[test]
    fn parameters_map_to_the_keys_a_scenario_writes() {
        let cases: Vec<(Param, &str)> = vec![
            (SolverParam::Dt.into(), "simulation.dt"),
            (SolverParam::Modes.into(), "simulation.modes"),
            (SolverParam::MaxIterations.into(), "simulation.max_iterations"),
            (DeckParam::Span.into(), "bridge.span"),
            (DeckParam::Girders.into(), "bridge.girders"),
            (DeckParam::LaneCentres.into(), "bridge.lanes"),
            (Param::Diaphragm(1), "bridge.diaphragms[1]"),
            (TrafficParam::Flow.into(), "traffic.flow"),
            (TrafficParam::TimeStep.into(), "traffic.time_step"),
            (TrafficParam::Classes.into(), "traffic.class"),
            (Param::Class { class: 2, field: ClassField::Length }, "traffic.class[2].length"),
            (Param::Class { class: 0, field: ClassField::Type }, "traffic.class[0].name"),
            (ScreeningParam::Dx.into(), "screening.dx"),
            (RoughnessParam::NMin.into(), "roughness.n_min"),
            (GvwParam::MaxFactor.into(), "fleet.gvw.max_factor"),
            (
                Param::axle(VehicleRef::Listed(1), 0, VehicleField::Position),
                "vehicle[1].axle[0].position",
            ),
            (Param::vehicle(VehicleRef::Listed(3), VehicleField::Speed), "vehicle[3].speed"),
            (Param::vehicle(VehicleRef::Listed(0), VehicleField::Type), "vehicle[0].model"),
            (Param::vehicle(VehicleRef::Unnamed, VehicleField::Axles), "axle"),
        ];
        for (p, want) in cases {
            assert_eq!(key(&p), want, "{p:?}");
        }
    }

    #[test]
    fn a_physics_error_reads_as_one_about_the_scenario_key() {
        use crate::StudyError;
        use daf_sim::SimError;
        use daf_sim::error::Reason;
        let e = SimError::invalid(
            RoughnessParam::NMax,
            Reason::new(vec!["must exceed ".into(), Param::Roughness(RoughnessParam::NMin).into()]),
        );
        let e = StudyError::from(e);
        assert!(e.is_bad_input());
        assert_eq!(e.to_string(), "`roughness.n_max`: must exceed roughness.n_min");
        let p = Param::axle(VehicleRef::Listed(0), 1, VehicleField::Load);
        let e = StudyError::from(SimError::invalid(p, "must be positive"));
        assert_eq!(e.to_string(), "`vehicle[0].axle[1].load`: must be positive");
        // Other physics errors are kept as they are.
        let e = StudyError::from(SimError::Diverged { t: 1.0, step: 10 });
        assert!(matches!(e, StudyError::Sim(_)) && !e.is_bad_input());
    }
}
