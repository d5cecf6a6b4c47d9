//! A record as a rigid-body vehicle: the record gives the axle loads and spacings; the fleet
//! library gives everything else.
//!
//! The rule (documented in `docs/traffic.md`):
//!
//! 1. The fleet type is the library's type with the record's number of axles (`truck_n`); a
//!    record with more axles than the library's largest type is not represented.
//! 2. Axles closer than [`GROUP_SPACING_M`] to their neighbour form a group (tandem, tridem).
//!    The first group is the steer group, the second the drive group, every later group a
//!    trailer group; each axle takes the library's per-wheel unsprung mass, suspension and tyre
//!    of its group's kind, with the suspension damping set for the record's load by the
//!    library's damping ratio (`fleet::SUSPENSION_DAMPING_RATIO`). The rule gives every
//!    library type its own axle kinds back from its own geometry (tested).
//! 3. The body inertias are those of the library's uniform box of the vehicle's length: the
//!    recorded length when it holds the axles, else the record's wheelbase with the fleet
//!    type's front and rear overhangs.
//! 4. A zero axle load, or one that does not exceed the unsprung weight of its wheels, cannot be
//!    carried by the model's suspension and is not represented either.

use crate::fleet::{self, Kind};
use crate::vehicle::{G, RigidBodyParams};

use super::WimRecord;

/// Axles closer than this, m, belong to one group: above the 1.3–1.4 m of tandems and tridems
/// and the 1.9 m of a twin steer, below the ≥ 3 m from a steer axle to a drive axle of every
/// library type and the EU's 1.8–2.0 m limit for tandem spacings (Directive 96/53/EC, Annex I
/// 3.4: a tandem axle's spacing is at most 2.0 m). A project choice.
pub const GROUP_SPACING_M: f64 = 2.0;

/// Why a record cannot be represented by the fleet library.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Unrepresentable {
    /// More axles than the library's largest type.
    TooManyAxles,
    /// An axle load of zero.
    ZeroLoad,
    /// An axle load not above the unsprung weight of the axle's two wheels.
    LightAxle,
}

impl Unrepresentable {
    /// Key in the reports.
    pub fn name(self) -> &'static str {
        match self {
            Unrepresentable::TooManyAxles => "too_many_axles",
            Unrepresentable::ZeroLoad => "zero_load",
            Unrepresentable::LightAxle => "axle_lighter_than_its_wheels",
        }
    }
}

/// The group index (0-based) of each axle given its spacings (one fewer than the axles).
pub fn axle_groups(spacings: &[f64]) -> Vec<usize> {
    let mut g = Vec::with_capacity(spacings.len() + 1);
    g.push(0);
    for &s in spacings {
        let last = *g.last().expect("non-empty");
        g.push(if s < GROUP_SPACING_M { last } else { last + 1 });
    }
    g
}

fn kind_of(group: usize) -> Kind {
    match group {
        0 => Kind::Steer,
        1 => Kind::Drive,
        _ => Kind::Trailer,
    }
}

/// The rigid-body parameters of a record, and the fleet type they were taken from.
pub fn record_params(
    r: &WimRecord,
) -> Result<(RigidBodyParams, &'static fleet::VehicleType), Unrepresentable> {
    let n = r.axles();
    let ty =
        fleet::library().iter().find(|t| t.axles() == n).ok_or(Unrepresentable::TooManyAxles)?;
    let groups = axle_groups(&r.axle_spacings_m);
    let mut position = 0.0;
    let mut axles = Vec::with_capacity(n);
    for (i, (&load, &g)) in r.axle_loads_n.iter().zip(&groups).enumerate() {
        if i > 0 {
            position += r.axle_spacings_m[i - 1];
        }
        if load <= 0.0 {
            return Err(Unrepresentable::ZeroLoad);
        }
        let a = fleet::axle(kind_of(g), position, load / 1e3);
        if load <= 2.0 * a.wheel_mass * G {
            return Err(Unrepresentable::LightAxle);
        }
        axles.push(a);
    }
    let wheelbase = position;
    let type_wheelbase = ty.params.axles.last().map_or(0.0, |a| a.position);
    let length = match r.length_m {
        Some(l) if l >= wheelbase => l,
        _ => wheelbase + (ty.length - type_wheelbase),
    };
    Ok((fleet::with_box_inertias(axles, length), ty))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record_of(ty: &fleet::VehicleType) -> WimRecord {
        let p = &ty.params;
        WimRecord {
            line: 1,
            time_s: 0.0,
            direction: 1,
            lane: 0,
            speed_m_s: 20.0,
            axle_loads_n: p.axles.iter().map(|a| a.load).collect(),
            axle_spacings_m: p.axles.windows(2).map(|w| w[1].position - w[0].position).collect(),
            gvw_n: p.gvw(),
            length_m: Some(ty.length),
            transverse_m: None,
        }
    }

    #[test]
    fn each_library_type_comes_back_from_its_own_axles() {
        for ty in fleet::library() {
            let (p, t) = record_params(&record_of(ty)).unwrap();
            assert_eq!(t.name, ty.name);
            assert_eq!(p.axles.len(), ty.params.axles.len());
            let rel = |x: f64, y: f64| (x / y - 1.0).abs();
            for (a, b) in p.axles.iter().zip(&ty.params.axles) {
                // Positions are sums of spacings, loads went through N and back: equal to
                // rounding; the per-wheel parameters of the kind exactly.
                assert!((a.position - b.position).abs() < 1e-12, "{}", ty.name);
                assert!(rel(a.load, b.load) < 1e-12, "{}", ty.name);
                assert!(rel(a.suspension_damping, b.suspension_damping) < 1e-12, "{}", ty.name);
                let same = |x: &crate::vehicle::AxleParams| {
                    (x.wheel_mass, x.suspension_stiffness, x.tyre_stiffness, x.tyre_damping)
                };
                assert_eq!(same(a), same(b), "{}", ty.name);
                assert_eq!(a.half_track, b.half_track);
            }
            assert!(rel(p.pitch_inertia, ty.params.pitch_inertia) < 1e-12, "{}", ty.name);
            assert!(rel(p.roll_inertia, ty.params.roll_inertia) < 1e-12, "{}", ty.name);
            p.validate(&crate::error::VehicleRef::Type(ty.name.into())).unwrap();
            // Without a recorded length the type's overhangs give the same box.
            let r = WimRecord { length_m: None, ..record_of(ty) };
            let (q, _) = record_params(&r).unwrap();
            assert!(rel(q.pitch_inertia, ty.params.pitch_inertia) < 1e-12, "{}", ty.name);
        }
    }

    #[test]
    fn groups_follow_the_spacings() {
        assert_eq!(axle_groups(&[3.0, 1.3, 6.0, 1.3, 1.3]), vec![0, 1, 1, 2, 2, 2]);
        assert_eq!(axle_groups(&[1.9, 3.3, 1.35]), vec![0, 0, 1, 1]);
        assert_eq!(axle_groups(&[5.0]), vec![0, 1]);
    }

    #[test]
    fn what_the_fleet_cannot_carry_is_named() {
        let base = record_of(fleet::find("truck_3").unwrap());
        let seven = WimRecord {
            axle_loads_n: vec![60e3; 7],
            axle_spacings_m: vec![3.0, 1.3, 5.0, 1.3, 1.3, 1.3],
            ..base.clone()
        };
        assert_eq!(record_params(&seven).unwrap_err(), Unrepresentable::TooManyAxles);
        let zero = WimRecord { axle_loads_n: vec![60e3, 0.0, 90e3], ..base.clone() };
        assert_eq!(record_params(&zero).unwrap_err(), Unrepresentable::ZeroLoad);
        // A drive axle's two wheels weigh 2 · 550 kg · g = 10.8 kN.
        let light = WimRecord { axle_loads_n: vec![60e3, 10e3, 90e3], ..base };
        assert_eq!(record_params(&light).unwrap_err(), Unrepresentable::LightAxle);
    }
}
