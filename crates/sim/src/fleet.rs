//! The fleet library: default heavy-vehicle types of 2 to 6 axles as [`RigidBodyParams`], each
//! with a length (for the traffic automaton's cells), and a documented per-sample random
//! variation of the gross weight.
//!
//! Where each number comes from is tabulated in `docs/vehicles.md`. In short: the per-wheel
//! suspension and tyre parameters of steer, drive and trailer axles are half the per-axle values
//! of Cantero's VBI-2D 5-axle truck; the suspension damping gives every axle a damping ratio of
//! 20 % (the EU criterion for road-friendly suspensions, a project choice); the 5-axle type has
//! the JTG D60-2015 standard vehicle's geometry at the 41.2 t main mode of the Auxerre 5-axle GVW
//! mixture (BTLS data), with a 60 kN steer axle; the other layouts and loads are project choices
//! (European rigid trucks and articulated vehicles within the legal limits); inertias follow
//! from a uniform-box body of the vehicle's length.

use std::sync::OnceLock;

use rand::{Rng, RngExt};

use crate::SimError;
use crate::error::{GvwParam, Param, VehicleRef};
use crate::interface::Trajectory;
use crate::roughness::num;
use crate::vehicle::{AxleParams, G, RigidBodyParams, RigidBodyVehicle};

/// Names of the default types, by axle count 2 … 6 (the traffic mix refers to these).
pub const DEFAULT_NAMES: [&str; 5] = ["truck_2", "truck_3", "truck_4", "truck_5", "truck_6"];

/// Half the wheel track of every type, m: JTG's 1.8 m wheel track (recalled), so that the
/// wheels run on the road's wheel paths (`roughness::TrackLayout::default().wheel_gauge`).
pub const HALF_TRACK: f64 = 0.9;

/// Height of the uniform box used for the body inertias, m (a loaded truck body).
const BODY_HEIGHT: f64 = 2.5;
/// Width of that box, m.
const BODY_WIDTH: f64 = 2.5;

/// A vehicle type of the library.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleType {
    /// Name used in scenarios and traffic mixes.
    pub name: &'static str,
    /// One line for people.
    pub description: &'static str,
    /// Bumper-to-bumper length, m.
    pub length: f64,
    /// Front bumper to front axle, m (the trajectory follows the front axle).
    pub front_overhang: f64,
    /// The nominal parameters.
    pub params: RigidBodyParams,
}

impl VehicleType {
    /// Number of axles.
    pub fn axles(&self) -> usize {
        self.params.axles.len()
    }

    /// Number of DOFs, `3 + 2 · axles`.
    pub fn n_dof(&self) -> usize {
        self.params.n_dof()
    }

    /// The nominal vehicle on `trajectory` (front axle) in `lane`.
    pub fn build(&self, trajectory: Trajectory, lane: usize) -> Result<RigidBodyVehicle, SimError> {
        RigidBodyVehicle::new(&self.params, trajectory, lane)
    }

    /// A vehicle whose gross weight is the nominal one times a factor drawn by `variation`
    /// from `rng` (see [`RigidBodyParams::with_gvw_factor`]).
    pub fn build_varied<R: Rng + ?Sized>(
        &self,
        trajectory: Trajectory,
        lane: usize,
        variation: &GvwVariation,
        rng: &mut R,
    ) -> Result<RigidBodyVehicle, SimError> {
        let f = variation.draw(rng);
        RigidBodyVehicle::with_ref(
            &self.params.with_gvw_factor(f),
            trajectory,
            lane,
            VehicleRef::Type(self.name.to_string()),
        )
    }
}

/// Largest gross-weight factor accepted (`gvw_factor`, `max_factor`): three times the nominal
/// weight, beyond the heaviest overloads met in weigh-in-motion data (about twice the legal
/// limit), and small enough that every scaled parameter stays within the vehicle's bounds.
pub const MAX_GVW_FACTOR: f64 = 3.0;
/// Smallest gross-weight factor accepted: below ~0.35 the lightest steer axle would no longer
/// carry its own unsprung weight.
pub const MIN_GVW_FACTOR: f64 = 0.35;

/// Per-sample variation of a type's gross weight: a factor `f ~ N(1, cov²)` truncated to
/// `[min_factor, max_factor]` (by inverse-CDF sampling), applied to every axle load, with the body
/// inertias scaled with the body mass; unsprung masses, springs and dampers unchanged.
///
/// Default `cov = 0.133`: the spread of the main mode of the Auxerre 5-axle GVW mixture,
/// N(41.2 t, 5.5 t) (BTLS example data, seen), 5.5 / 41.2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GvwVariation {
    /// Coefficient of variation of the factor.
    pub cov: f64,
    /// Lowest factor.
    pub min_factor: f64,
    /// Highest factor.
    pub max_factor: f64,
}

impl Default for GvwVariation {
    fn default() -> Self {
        GvwVariation { cov: 0.133, min_factor: 0.5, max_factor: 1.5 }
    }
}

impl GvwVariation {
    /// Check the values; errors name the [`GvwParam`].
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.cov.is_finite() && self.cov >= 0.0) {
            return Err(SimError::invalid(GvwParam::Cov, "must be ≥ 0"));
        }
        if !(self.min_factor.is_finite()
            && self.min_factor >= MIN_GVW_FACTOR
            && self.min_factor <= 1.0)
        {
            return Err(SimError::invalid(
                GvwParam::MinFactor,
                format!("{}: must be in [{MIN_GVW_FACTOR}, 1]", num(self.min_factor)),
            ));
        }
        if !(self.max_factor.is_finite()
            && self.max_factor >= 1.0
            && self.max_factor <= MAX_GVW_FACTOR)
        {
            return Err(SimError::invalid(
                GvwParam::MaxFactor,
                format!("{}: must be in [1, {MAX_GVW_FACTOR}]", num(self.max_factor)),
            ));
        }
        Ok(())
    }

    /// Draw a factor by inverse-CDF sampling of the truncated normal: one uniform `u` from
    /// `rng`, `f = 1 + cov · Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a)))` with `a, b` the bounds in standard
    /// units. Exact in distribution (to the ~1e-7 accuracy of `Φ`), whatever the bounds, and it
    /// consumes exactly one draw, so the caller's stream decides the value.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let u: f64 = rng.random();
        if self.cov == 0.0 {
            return 1.0;
        }
        let (pa, pb) = (
            normal_cdf((self.min_factor - 1.0) / self.cov),
            normal_cdf((self.max_factor - 1.0) / self.cov),
        );
        let p = (pa + u * (pb - pa)).clamp(1e-300, 1.0 - 1e-16);
        (1.0 + self.cov * normal_quantile(p)).clamp(self.min_factor, self.max_factor)
    }
}

/// The library, in axle order.
pub fn library() -> &'static [VehicleType] {
    static LIB: OnceLock<Vec<VehicleType>> = OnceLock::new();
    LIB.get_or_init(build_library)
}

/// The type called `name`.
pub fn find(name: &str) -> Option<&'static VehicleType> {
    library().iter().find(|t| t.name == name)
}

/// The type called `name`, or an error naming `param` (where the name was given) and listing
/// the known names.
pub fn lookup(name: &str, param: Param) -> Result<&'static VehicleType, SimError> {
    find(name).ok_or_else(|| {
        SimError::invalid(
            param,
            format!("unknown vehicle type `{name}` (known: {})", DEFAULT_NAMES.join(", ")),
        )
    })
}

// The truncation bounds use Numerical Recipes' `erfcc` (1.2e-7) and the draws Acklam's
// quantile (1.15e-9): cheap, accurate far beyond a fleet's spread, and pinned by the results.
use daf_num::{normal_cdf_approx as normal_cdf, normal_quantile_approx as normal_quantile};

/// Axle kinds: per-wheel dynamic parameters.
#[derive(Clone, Copy)]
pub(crate) enum Kind {
    Steer,
    Drive,
    Trailer,
}

/// Damping ratio of every axle's suspension, `c_s / (2 √(k_s m_s))` with `m_s` the sprung mass
/// above the wheel at the nominal load: the 20 % that Council Directive 96/53/EC requires of a
/// suspension "equivalent to air suspension" (mean damping ratio above 20 % of critical, sprung
/// mass frequency at most 2.0 Hz; seen), air suspension being the norm on highway trucks. A
/// project choice: no source gives dampers for these exact springs and loads.
pub const SUSPENSION_DAMPING_RATIO: f64 = 0.2;

pub(crate) fn axle(kind: Kind, position: f64, load_kn: f64) -> AxleParams {
    // Per wheel = half of Cantero's per-axle values (VBI-2D, seen): axle masses 700 / 1100 / 750
    // kg, suspension 400 / 1000 / 750 kN/m, tyres 1750 / 3500 / 3500 kN/m, tyre damping
    // 10 kN·s/m. The suspension damping follows from SUSPENSION_DAMPING_RATIO (VBI-2D's
    // 1 kN·s/m per axle would leave the bodies with ζ < 1 %).
    let (wheel_mass, ks, kt) = match kind {
        Kind::Steer => (350.0, 200e3, 875e3),
        Kind::Drive => (550.0, 500e3, 1750e3),
        Kind::Trailer => (375.0, 375e3, 1750e3),
    };
    let load = load_kn * 1e3;
    let sprung_per_wheel = (load - 2.0 * wheel_mass * G) / (2.0 * G);
    let cs = 2.0 * SUSPENSION_DAMPING_RATIO * (ks * sprung_per_wheel).sqrt();
    AxleParams {
        position,
        load,
        wheel_mass,
        suspension_stiffness: ks,
        suspension_damping: cs,
        tyre_stiffness: kt,
        tyre_damping: 5e3,
        half_track: HALF_TRACK,
    }
}

/// Body inertias of a uniform box `length × BODY_WIDTH × BODY_HEIGHT` of the body mass.
pub(crate) fn with_box_inertias(axles: Vec<AxleParams>, length: f64) -> RigidBodyParams {
    let mut p = RigidBodyParams { pitch_inertia: 1.0, roll_inertia: 1.0, axles };
    let mb = p.body_mass();
    p.pitch_inertia = mb * (length * length + BODY_HEIGHT * BODY_HEIGHT) / 12.0;
    p.roll_inertia = mb * (BODY_WIDTH * BODY_WIDTH + BODY_HEIGHT * BODY_HEIGHT) / 12.0;
    p
}

fn build_library() -> Vec<VehicleType> {
    use Kind::*;
    let ty = |name, description, length, front_overhang, axles| VehicleType {
        name,
        description,
        length,
        front_overhang,
        params: with_box_inertias(axles, length),
    };
    // JTG D60-2015 standard vehicle (seen): 30 / 120 / 120 / 140 / 140 kN at 3.0 / 1.4 / 7.0 /
    // 1.4 m. Its 30 kN steer axle is a design figure (scaled to 41.2 t it would be 22 kN, less
    // than a tractor's front end weighs empty): the steer axle carries 60 kN as on the other
    // types (a project choice), the other four the rest of 41.2 t in JTG's 120 : 120 : 140 : 140.
    let steer = 60.0;
    let jtg = (41.2e3 * G / 1e3 - steer) / 520.0;
    vec![
        ty(
            "truck_2",
            "2-axle rigid truck, 16.3 t",
            8.5,
            1.3,
            vec![axle(Steer, 0.0, 60.0), axle(Drive, 5.0, 100.0)],
        ),
        ty(
            "truck_3",
            "3-axle rigid truck (steer + tandem), 25.5 t",
            10.5,
            1.4,
            vec![axle(Steer, 0.0, 70.0), axle(Drive, 4.5, 90.0), axle(Drive, 5.85, 90.0)],
        ),
        ty(
            "truck_4",
            "4-axle rigid truck (twin steer + tandem), 32.6 t",
            10.2,
            1.4,
            vec![
                axle(Steer, 0.0, 65.0),
                axle(Steer, 1.9, 65.0),
                axle(Drive, 5.2, 95.0),
                axle(Drive, 6.55, 95.0),
            ],
        ),
        ty(
            "truck_5",
            "5-axle articulated, JTG D60-2015 layout at 41.2 t",
            15.5,
            1.2,
            vec![
                axle(Steer, 0.0, steer),
                axle(Drive, 3.0, 120.0 * jtg),
                axle(Drive, 4.4, 120.0 * jtg),
                axle(Trailer, 11.4, 140.0 * jtg),
                axle(Trailer, 12.8, 140.0 * jtg),
            ],
        ),
        ty(
            "truck_6",
            "6-axle articulated (steer + tandem + tridem), 43.8 t",
            16.5,
            1.4,
            vec![
                axle(Steer, 0.0, 65.0),
                axle(Drive, 3.6, 85.0),
                axle(Drive, 4.95, 85.0),
                axle(Trailer, 10.5, 65.0),
                axle(Trailer, 11.81, 65.0),
                axle(Trailer, 13.12, 65.0),
            ],
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::VehicleField;

    #[test]
    fn library_covers_two_to_six_axles_and_validates() {
        let lib = library();
        for (k, t) in lib.iter().enumerate() {
            assert_eq!(t.name, DEFAULT_NAMES[k]);
            assert_eq!(t.axles(), k + 2);
            t.params.validate(&VehicleRef::Type(t.name.into())).unwrap();
            let span = t.params.axles.last().unwrap().position;
            assert!(t.length > span + t.front_overhang, "{}", t.name);
        }
        assert!((find("truck_5").unwrap().params.gvw() - 41.2e3 * G).abs() < 1e-6);
        let e = lookup("truck_9", Param::vehicle(VehicleRef::Listed(0), VehicleField::Type));
        assert_eq!(
            e.unwrap_err().param(),
            Some(&Param::vehicle(VehicleRef::Listed(0), VehicleField::Type))
        );
    }

    #[test]
    fn gvw_draws_follow_the_truncated_normal() {
        // Mean and variance of N(1, 0.5²) truncated to [0.6, 1.3], closed forms with
        // α = −0.8, β = 0.6: mean 1 + σ(φ(α) − φ(β))/Z; 40 000 draws: 4 standard errors.
        use rand::SeedableRng;
        let v = GvwVariation { cov: 0.5, min_factor: 0.6, max_factor: 1.3 };
        let (a, b) = (-0.8f64, 0.6f64);
        let phi = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let z = normal_cdf(b) - normal_cdf(a);
        let mean = 1.0 + 0.5 * (phi(a) - phi(b)) / z;
        let var = 0.25 * (1.0 + (a * phi(a) - b * phi(b)) / z - ((phi(a) - phi(b)) / z).powi(2));
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let n = 40_000;
        let draws: Vec<f64> = (0..n).map(|_| v.draw(&mut rng)).collect();
        let m = draws.iter().sum::<f64>() / n as f64;
        let s2 = draws.iter().map(|f| (f - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        let se = (var / n as f64).sqrt();
        assert!((m - mean).abs() < 4.0 * se, "mean {m} vs {mean} (se {se})");
        // Variance of the sample variance ≈ 2σ⁴/n for this short-tailed law (upper bound).
        assert!((s2 - var).abs() < 4.0 * var * (2.0 / n as f64).sqrt(), "var {s2} vs {var}");
        // A window of 1e-9 around 1: no rejection loop to exhaust, the draws stay inside.
        let tight = GvwVariation { cov: 0.133, min_factor: 1.0, max_factor: 1.0 + 1e-9 };
        for _ in 0..100 {
            let f = tight.draw(&mut rng);
            assert!((1.0..=1.0 + 1e-9).contains(&f), "{f}");
        }
    }

    #[test]
    fn extreme_gvw_bounds_are_refused_naming_the_parameter() {
        let v = GvwVariation { max_factor: 1e300, ..GvwVariation::default() };
        let e = v.validate().unwrap_err();
        assert_eq!(e.param(), Some(&Param::Gvw(GvwParam::MaxFactor)));
        assert!(e.to_string().starts_with("invalid largest gross-weight factor: "), "{e}");
    }

    #[test]
    fn gvw_variation_scales_loads_and_stays_in_bounds() {
        use rand::SeedableRng;
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(7);
        let v = GvwVariation { cov: 0.5, min_factor: 0.6, max_factor: 1.3 };
        for _ in 0..200 {
            let f = v.draw(&mut rng);
            assert!((0.6..=1.3).contains(&f));
        }
        let p = &find("truck_4").unwrap().params;
        let q = p.with_gvw_factor(1.2);
        assert!((q.gvw() - 1.2 * p.gvw()).abs() < 1e-6);
        assert_eq!(q.axles[0].wheel_mass, p.axles[0].wheel_mass);
        let ratio = q.body_mass() / p.body_mass();
        assert!((q.pitch_inertia / p.pitch_inertia - ratio).abs() < 1e-12);
    }
}
