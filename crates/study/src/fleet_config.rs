//! `[fleet]` of a study scenario: whether and how each vehicle's gross weight varies from
//! sample to sample. The keys of `[fleet.gvw]` are those of `daf-sim`'s typed
//! [`GvwVariation`], read here through [`GvwVariationDef`].

use serde::{Deserialize, Serialize};

use daf_sim::fleet::GvwVariation;

/// `[fleet]`: the vehicle types come from `[[traffic.class]]` by name; this sets their
/// per-sample variation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FleetSection {
    /// Scale each vehicle's axle loads by a random GVW factor (`[fleet.gvw]`).
    pub vary_gvw: bool,
    /// The GVW factor's distribution: N(1, cov²) truncated to `[min_factor, max_factor]`.
    #[serde(with = "GvwVariationDef")]
    pub gvw: GvwVariation,
}

impl Default for FleetSection {
    fn default() -> Self {
        Self { vary_gvw: true, gvw: GvwVariation::default() }
    }
}

/// `[fleet.gvw]`, for `#[serde(with = "GvwVariationDef")]` on a [`GvwVariation`]: every key
/// optional, a missing one from [`GvwVariation::default`]; unknown keys refused. (Serde names
/// it `GvwVariation` in its messages.)
#[derive(Serialize, Deserialize)]
#[serde(remote = "GvwVariation", rename = "GvwVariation", deny_unknown_fields)]
pub struct GvwVariationDef {
    /// Coefficient of variation of the factor.
    #[serde(default = "default_cov")]
    pub cov: f64,
    /// Lowest factor.
    #[serde(default = "default_min_factor")]
    pub min_factor: f64,
    /// Highest factor.
    #[serde(default = "default_max_factor")]
    pub max_factor: f64,
}

// A remote derive fills missing fields one at a time (its container `default` would need a
// `Default` of its own): each from the physics' default.
fn default_cov() -> f64 {
    GvwVariation::default().cov
}

fn default_min_factor() -> f64 {
    GvwVariation::default().min_factor
}

fn default_max_factor() -> f64 {
    GvwVariation::default().max_factor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_gvw_keys_take_the_physics_defaults() {
        let d = GvwVariation::default();
        let f: FleetSection = toml::from_str("[gvw]\ncov = 0.2\n").unwrap();
        assert_eq!(f.gvw, GvwVariation { cov: 0.2, ..d });
        assert!(f.vary_gvw);
        let f: FleetSection = toml::from_str("").unwrap();
        assert_eq!(f, FleetSection::default());
        let e = toml::from_str::<FleetSection>("[gvw]\nspread = 0.2\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `spread`"), "{e}");
        let text = toml::to_string(&FleetSection::default()).unwrap();
        assert!(text.contains("[gvw]\ncov = 0.133\nmin_factor = 0.5\nmax_factor = 1.5"), "{text}");
    }
}
