//! `daf roughness`: write one ISO 8608 road profile (one lane's left and right wheel paths) as
//! CSV `x_m,left_m,right_m`, metres, elevation up.

use std::path::PathBuf;

use anyhow::Result;
use daf_sim::roughness::{DEFAULT_N_MAX, DEFAULT_N_MIN, ProfileGenerator, TrackLayout, TrackModel};
use daf_study::StudyError;
use daf_study::roughness_config::RoughnessConfig;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

use crate::exit::bad_input;
use crate::output::AtomicFile;

/// Options of `daf roughness`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// ISO 8608 class `A` … `H`, or `custom` (then give --gd-n0).
    #[arg(long)]
    class: String,
    /// G_d(n0) in m³ for `--class custom`.
    #[arg(long, allow_negative_numbers = true)]
    gd_n0: Option<f64>,
    /// Waviness w.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    waviness: f64,
    /// Length of the profile, m.
    #[arg(long, allow_negative_numbers = true)]
    length: f64,
    /// Grid spacing, m.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    dx: f64,
    /// First x, m (negative on the approach).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    x_start: f64,
    /// Seed of the random phases.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Left and right tracks: identical, independent or coherent.
    #[arg(long, default_value = "coherent")]
    tracks: String,
    /// Distance between the two wheel paths, m (for the coherence).
    #[arg(long, default_value_t = TrackLayout::default().wheel_gauge, allow_negative_numbers = true)]
    wheel_gauge: f64,
    /// Lower end of the band, cycle/m.
    #[arg(long, default_value_t = DEFAULT_N_MIN, allow_negative_numbers = true)]
    n_min: f64,
    /// Upper end of the band, cycle/m.
    #[arg(long, default_value_t = DEFAULT_N_MAX, allow_negative_numbers = true)]
    n_max: f64,
    /// Tyre-patch smoothing length, m (none by default).
    #[arg(long, allow_negative_numbers = true)]
    patch_length: Option<f64>,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
    /// Overwrite an existing --out file.
    #[arg(long)]
    force: bool,
    /// Print a JSON summary (target and realised standard deviations) on stdout.
    #[arg(long)]
    json: bool,
}

/// An error about key `roughness.<name>` (the scenario's checks, or a physical parameter
/// named by its key, [`daf_study::keys`]) as one naming the flag `--<name>` the user typed.
fn flag_error(e: impl Into<StudyError>) -> anyhow::Error {
    match e.into() {
        StudyError::Scenario { key, reason } => bad_input(format!(
            "--{}: {reason}",
            key.trim_start_matches("roughness.").replace('_', "-")
        )),
        other => other.into(),
    }
}

/// Run `daf roughness`.
pub fn run(a: Args) -> Result<()> {
    let tracks = TrackModel::parse(&a.tracks).ok_or_else(|| {
        bad_input(format!("--tracks {}: expected identical, independent or coherent", a.tracks))
    })?;
    // The same checks as a scenario's `[roughness]` table, for one lane.
    let cfg = RoughnessConfig {
        class: a.class.clone(),
        gd_n0: a.gd_n0,
        waviness: a.waviness,
        n_min: a.n_min,
        n_max: a.n_max,
        dx: a.dx,
        tracks,
        lanes: 1,
        wheel_gauge: a.wheel_gauge,
        patch_length: a.patch_length,
        ..RoughnessConfig::default()
    };
    let spec = cfg
        .spec()
        .map_err(flag_error)?
        .ok_or_else(|| bad_input("--class: a smooth road has no profile to write"))?;
    let generator = ProfileGenerator::new(&spec, a.x_start, a.length).map_err(flag_error)?;
    if a.out.exists() && !a.force {
        return Err(bad_input(format!(
            "--out {}: file exists (use --force to overwrite)",
            a.out.display()
        )));
    }
    let profile = generator.sample(&mut ChaCha8Rng::seed_from_u64(a.seed));
    let (left, right) = (profile.track(0), profile.track(1));
    let mut f = AtomicFile::create(&a.out)?;
    {
        use daf_study::csv_io::{Num, csv_writer};
        let mut w = csv_writer(&mut f, &["x_m", "left_m", "right_m"])?;
        for i in 0..profile.len() {
            w.serialize((Num(profile.x(i)), Num(left[i]), Num(right[i])))?;
        }
        w.flush()?;
    }
    f.finish()?;
    let rms = |h: &[f64]| (h.iter().map(|v| v * v).sum::<f64>() / h.len() as f64).sqrt();
    let sigma = spec.spectrum.band_variance().sqrt();
    let gd_n0 = spec.spectrum.gd_n0;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "out": a.out.display().to_string(),
                "points": profile.len(),
                "x_min_m": profile.x(0),
                "x_max_m": profile.x(profile.len() - 1),
                "gd_n0_m3": gd_n0,
                "band_sigma_m": sigma,
                "left_rms_m": rms(left),
                "right_rms_m": rms(right),
            })
        );
    } else {
        eprintln!(
            "wrote {} ({} points, x = {} .. {} m); band σ = {:.3} mm, realised rms {:.3} / {:.3} mm",
            a.out.display(),
            profile.len(),
            profile.x(0),
            profile.x(profile.len() - 1),
            sigma * 1e3,
            rms(left) * 1e3,
            rms(right) * 1e3
        );
    }
    Ok(())
}
