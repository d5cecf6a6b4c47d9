//! `[roughness]` as a scenario writes it: the table of a `daf pass` scenario
//! ([`RoughnessConfig`]) and the names of `tracks` ([`TrackModelDef`], also read by
//! `daf run`'s [`crate::physics::RoughnessSection`]). `daf-sim` takes the typed
//! [`ProfileSpec`] that [`RoughnessConfig::spec`] checks and builds.

use serde::{Deserialize, Serialize};

use crate::error::StudyError;
use daf_sim::roughness::{
    DEFAULT_N_MAX, DEFAULT_N_MIN, MAX_LANES, ProfileGenerator, ProfileSpec, RoughnessClass,
    Spectrum, TrackLayout, TrackModel,
};

/// The names `[roughness] tracks` takes, for `#[serde(with = "TrackModelDef")]` on a
/// [`TrackModel`] field: `"identical"`, `"independent"`, `"coherent"`.
#[derive(Serialize, Deserialize)]
#[serde(remote = "TrackModel", rename = "TrackModel", rename_all = "lowercase")]
pub enum TrackModelDef {
    /// [`TrackModel::Identical`].
    Identical,
    /// [`TrackModel::Independent`].
    Independent,
    /// [`TrackModel::Coherent`].
    Coherent,
}

/// The `[roughness]` table of a `daf pass` scenario (docs/scenario.md). Absent or
/// `class = "none"`: smooth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoughnessConfig {
    /// `"none"`, `"A"` … `"H"`, or `"custom"` (then `gd_n0` and `waviness` apply).
    pub class: String,
    /// `G_d(n0)`, m³, for `class = "custom"`.
    pub gd_n0: Option<f64>,
    /// Waviness `w` (default 2).
    pub waviness: f64,
    /// Band, cycle/m.
    pub n_min: f64,
    /// Band, cycle/m.
    pub n_max: f64,
    /// Grid spacing, m.
    pub dx: f64,
    /// Seed of the phases (`daf pass`; the study derives its own per sample).
    pub seed: u64,
    /// `"identical"`, `"independent"` or `"coherent"`.
    #[serde(with = "TrackModelDef")]
    pub tracks: TrackModel,
    /// Number of lanes for which tracks are generated.
    pub lanes: usize,
    /// m between lane centres.
    pub lane_width: f64,
    /// m between a lane's two wheel paths.
    pub wheel_gauge: f64,
    /// Tyre-patch smoothing length, m (none if absent).
    pub patch_length: Option<f64>,
    /// m: lane centres from the deck's lane geometry (set by the study, not a key).
    #[serde(skip)]
    pub lane_centres: Option<Vec<f64>>,
    /// A measured profile file `x_m,left_m,right_m` instead of a generated one (read by the
    /// caller: `daf-sim` does no I/O).
    pub profile: Option<String>,
}

impl Default for RoughnessConfig {
    fn default() -> Self {
        let l = TrackLayout::default();
        RoughnessConfig {
            class: "none".into(),
            gd_n0: None,
            waviness: 2.0,
            n_min: DEFAULT_N_MIN,
            n_max: DEFAULT_N_MAX,
            dx: 0.05,
            seed: 1,
            tracks: TrackModel::default(),
            lanes: l.lanes,
            lane_width: l.lane_width,
            wheel_gauge: l.wheel_gauge,
            patch_length: None,
            lane_centres: None,
            profile: None,
        }
    }
}

impl RoughnessConfig {
    /// True when the road is smooth (`class = "none"` and no profile file).
    pub fn is_smooth(&self) -> bool {
        self.profile.is_none() && self.class.trim().eq_ignore_ascii_case("none")
    }

    /// The generation spec, or `None` for a smooth road or a profile file. Errors name the key.
    pub fn spec(&self) -> Result<Option<ProfileSpec>, StudyError> {
        if self.profile.is_some() {
            if !self.class.trim().eq_ignore_ascii_case("none") {
                return Err(StudyError::scenario(
                    "roughness.profile",
                    "give either `profile` or `class`, not both",
                ));
            }
            return Ok(None);
        }
        let c = self.class.trim();
        if c.eq_ignore_ascii_case("none") {
            return Ok(None);
        }
        let gd_n0 = if c.eq_ignore_ascii_case("custom") {
            self.gd_n0.ok_or_else(|| {
                StudyError::scenario("roughness.gd_n0", "is required with class = \"custom\" (m³)")
            })?
        } else {
            let class = RoughnessClass::parse(c).ok_or_else(|| {
                StudyError::scenario(
                    "roughness.class",
                    format!("`{c}` is not one of none, A … H, custom"),
                )
            })?;
            if self.gd_n0.is_some() {
                return Err(StudyError::scenario(
                    "roughness.gd_n0",
                    "applies only with class = \"custom\"",
                ));
            }
            class.gd_n0()
        };
        if !(self.lane_width.is_finite() && self.lane_width > 0.0) {
            return Err(StudyError::scenario("roughness.lane_width", "must be positive (m)"));
        }
        if !(self.wheel_gauge.is_finite() && self.wheel_gauge > 0.0) {
            return Err(StudyError::scenario("roughness.wheel_gauge", "must be positive (m)"));
        }
        let spec = ProfileSpec {
            spectrum: Spectrum {
                gd_n0,
                waviness: self.waviness,
                n_min: self.n_min,
                n_max: self.n_max,
            },
            dx: self.dx,
            tracks: self.tracks,
            layout: TrackLayout {
                lanes: self.lanes,
                lane_width: self.lane_width,
                wheel_gauge: self.wheel_gauge,
                centres: self.lane_centres.as_ref().map(|c| {
                    let mut a = [0.0; MAX_LANES];
                    for (x, y) in a.iter_mut().zip(c) {
                        *x = *y;
                    }
                    a
                }),
            },
            patch_length: self.patch_length,
        };
        // Validate now so that a bad key fails before anything runs.
        ProfileGenerator::new(&spec, 0.0, 1.0)?;
        Ok(Some(spec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_read_and_write_their_names() {
        // The scenario names of the track models, both ways, and the default when absent.
        for (name, m) in [
            ("identical", TrackModel::Identical),
            ("independent", TrackModel::Independent),
            ("coherent", TrackModel::Coherent),
        ] {
            let c: RoughnessConfig = toml::from_str(&format!("tracks = \"{name}\"")).unwrap();
            assert_eq!(c.tracks, m);
            assert!(toml::to_string(&c).unwrap().contains(&format!("tracks = \"{name}\"")));
        }
        let c: RoughnessConfig = toml::from_str("class = \"B\"").unwrap();
        assert_eq!(c, RoughnessConfig { class: "B".into(), ..RoughnessConfig::default() });
        assert!(toml::from_str::<RoughnessConfig>("tracks = \"same\"").is_err());
        assert!(toml::from_str::<RoughnessConfig>("bogus = 1").is_err());
    }
}
