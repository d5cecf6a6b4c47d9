//! Road roughness after ISO 8608: the displacement spectrum `G_d(n)`, random profiles generated
//! by inverse FFT with random phases on several coherent wheel tracks, profiles from given
//! samples, tyre-patch smoothing, and [`RoadProfile`], which implements [`Road`].
//!
//! Conventions (docs/model.md §3): elevation `h` in m, up positive; `x` in m from the bridge's left
//! support (negative on the approach); spatial frequency `n` in cycle/m.
//!
//! Tracks are numbered `2 · lane + side` (side 0 the left, 1 the right wheel path). A generated
//! profile has one track per wheel path of every lane; its lateral layout is a [`TrackLayout`].
//! A profile with fewer tracks than asked for maps track `t` onto `t mod n_tracks` (so a
//! two-track measured profile serves every lane).

use std::f64::consts::PI;

use rand::{Rng, RngExt};

use crate::SimError;
use crate::interface::Road;

/// ISO 8608 reference spatial frequency `n0`, cycle/m.
pub const N0: f64 = 0.1;
/// Default lower end of the generated band, cycle/m (docs/model.md §3; 91 m wavelength).
pub const DEFAULT_N_MIN: f64 = 0.011;
/// Default upper end of the generated band, cycle/m (docs/model.md §3; 0.35 m wavelength).
pub const DEFAULT_N_MAX: f64 = 2.83;
/// Most lanes a generated profile may have (as the traffic model): the coherence factors cost
/// `(2 · lanes)²` numbers per harmonic.
pub const MAX_LANES: usize = 8;
/// Largest `|x|` (m) a generated profile may reach: 10 000 km, beyond any road.
pub const MAX_ABS_X: f64 = 1e7;
/// Largest `G_d(n0)` accepted, m³: 4 000 times class H's; a larger value is a unit slip.
pub const MAX_GD_N0: f64 = 1.0;
/// A number for an error message: plain when of ordinary size, else in exponent form (so that
/// 1e300 does not print as 301 digits).
pub fn num(v: f64) -> String {
    if v == 0.0 || (1e-6..1e9).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

/// Most grid points of a generated period (2^26, 0.5 GB of complex f64 per track buffer).
const MAX_POINTS: usize = 1 << 26;
/// Fewest harmonics a generated band may hold.
const MIN_BINS: usize = 3;

/// A roughness class of ISO 8608 (A very good … H very poor).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoughnessClass {
    /// `G_d(n0)` = 16e-6 m³.
    A,
    /// 64e-6 m³.
    B,
    /// 256e-6 m³.
    C,
    /// 1024e-6 m³.
    D,
    /// 4096e-6 m³.
    E,
    /// 16 384e-6 m³.
    F,
    /// 65 536e-6 m³.
    G,
    /// 262 144e-6 m³.
    H,
}

impl RoughnessClass {
    /// Every class, best first.
    pub const ALL: [RoughnessClass; 8] = [
        RoughnessClass::A,
        RoughnessClass::B,
        RoughnessClass::C,
        RoughnessClass::D,
        RoughnessClass::E,
        RoughnessClass::F,
        RoughnessClass::G,
        RoughnessClass::H,
    ];

    /// The geometric mean of the class's `G_d(n0)` (m³): 16e-6 · 4^k for class index k.
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// Parse `"A"` … `"H"` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        let c = s.trim().to_ascii_uppercase();
        Self::ALL.iter().copied().find(|k| format!("{k:?}") == c)
    }
}

/// The one-sided displacement PSD `G_d(n) = G_d(n0) (n / n0)^(−w)` over a band `[n_min, n_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum {
    /// `G_d(n0)`, m³.
    pub gd_n0: f64,
    /// Waviness `w` (ISO 8608: 2).
    pub waviness: f64,
    /// Lower end of the band, cycle/m.
    pub n_min: f64,
    /// Upper end of the band, cycle/m.
    pub n_max: f64,
}

impl Spectrum {
    /// The class's spectrum with `w = 2` over the default band.
    pub fn iso(class: RoughnessClass) -> Self {
        Spectrum { gd_n0: class.gd_n0(), waviness: 2.0, n_min: DEFAULT_N_MIN, n_max: DEFAULT_N_MAX }
    }

    /// `G_d(n)`, m³ (0 outside the band).
    pub fn psd(&self, n: f64) -> f64 {
        if n < self.n_min || n > self.n_max {
            return 0.0;
        }
        self.gd_n0 * (n / N0).powf(-self.waviness)
    }

    /// `∫ G_d(n) dn` over `[a, b] ∩ band`, m², in closed form.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        let (a, b) = (a.max(self.n_min), b.min(self.n_max));
        if b <= a {
            return 0.0;
        }
        let w = self.waviness;
        let c = self.gd_n0 * N0.powf(w);
        if (w - 1.0).abs() < 1e-12 {
            c * (b / a).ln()
        } else {
            c * (b.powf(1.0 - w) - a.powf(1.0 - w)) / (1.0 - w)
        }
    }

    /// The band variance `σ²` (m²); for `w = 2`, `G_d(n0) n0² (1/n_min − 1/n_max)`.
    pub fn band_variance(&self) -> f64 {
        self.integral(self.n_min, self.n_max)
    }

    fn validate(&self) -> Result<(), SimError> {
        if !(self.gd_n0.is_finite() && self.gd_n0 > 0.0 && self.gd_n0 <= MAX_GD_N0) {
            return Err(SimError::invalid(
                "roughness.gd_n0",
                format!(
                    "{}: must be a positive number of m³, at most {MAX_GD_N0}",
                    num(self.gd_n0)
                ),
            ));
        }
        // Waviness above 10 is no road (ISO 8608 fits give 1.5–3.5) and would overflow
        // (n / n0)^−w at the band's ends.
        if !(self.waviness.is_finite() && self.waviness > 0.0 && self.waviness <= 10.0) {
            return Err(SimError::invalid("roughness.waviness", "must be in (0, 10]"));
        }
        if !(self.n_min.is_finite() && self.n_min > 0.0) {
            return Err(SimError::invalid("roughness.n_min", "must be positive (cycle/m)"));
        }
        if !(self.n_max.is_finite() && self.n_max > self.n_min) {
            return Err(SimError::invalid("roughness.n_max", "must exceed roughness.n_min"));
        }
        Ok(())
    }
}

/// How the wheel tracks relate to each other.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TrackModel {
    /// Every track carries the same profile (a 1-D road; no roll excitation).
    Identical,
    /// Every track is an independent realisation.
    Independent,
    /// Tracks correlated by the isotropic-surface coherence of Dodds & Robson (1973):
    /// `γ(n, b) = 2πnb · K1(2πnb)` for tracks `b` metres apart (see [`isotropic_coherence`]).
    #[default]
    Coherent,
}

impl TrackModel {
    /// Parse `"identical"`, `"independent"` or `"coherent"` (case-insensitive), the names the
    /// `[roughness] tracks` key takes.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "identical" => Some(TrackModel::Identical),
            "independent" => Some(TrackModel::Independent),
            "coherent" => Some(TrackModel::Coherent),
            _ => None,
        }
    }
}

/// Lateral positions of the wheel tracks: lane `l` is centred at `centres[l]` when given (the
/// deck's lane geometry), else at `l · lane_width`, and its two wheel paths lie
/// `± wheel_gauge / 2` from the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackLayout {
    /// Number of lanes (tracks = 2 · lanes).
    pub lanes: usize,
    /// m between lane centres (without `centres`).
    pub lane_width: f64,
    /// m between the two wheel paths of a lane.
    pub wheel_gauge: f64,
    /// m: the lane centres, the first `lanes` entries used.
    pub centres: Option<[f64; MAX_LANES]>,
}

impl Default for TrackLayout {
    /// Three 3.75 m lanes (a motorway carriageway, the paper's three lanes) and a 1.8 m wheel
    /// gauge (the fleet's wheel track).
    fn default() -> Self {
        TrackLayout { lanes: 3, lane_width: 3.75, wheel_gauge: 1.8, centres: None }
    }
}

impl TrackLayout {
    /// Number of tracks.
    pub fn n_tracks(&self) -> usize {
        2 * self.lanes
    }

    /// Lateral coordinate (m) of track `t`.
    pub fn lateral(&self, t: usize) -> f64 {
        let side = if t % 2 == 0 { 0.5 } else { -0.5 };
        let centre = match &self.centres {
            Some(c) => c[t / 2],
            None => (t / 2) as f64 * self.lane_width,
        };
        centre + side * self.wheel_gauge
    }
}

/// The modified Bessel function of the second kind `K1(x)`, `x > 0`, from its integral
/// representation `K1(x) = ∫₀^∞ exp(−x cosh t) cosh t dt`. The trapezoid rule converges
/// geometrically for this analytic, doubly exponentially decaying integrand: with a step of
/// 0.1 its error is far below 1e-14 relative (checked against tabulated values in the tests).
pub fn bessel_k1(x: f64) -> f64 {
    assert!(x > 0.0, "K1 needs x > 0");
    // The integrand is below e^-60 of its peak once x cosh t > x + 60.
    let t_max = ((x + 60.0) / x).acosh();
    let h = 0.1;
    let steps = (t_max / h).ceil() as usize;
    let mut sum = 0.5 * (-x).exp();
    for k in 1..=steps {
        let c = (k as f64 * h).cosh();
        sum += (-x * c).exp() * c;
    }
    sum * h
}

/// Coherence of the elevations of two parallel tracks `separation` m apart at spatial frequency
/// `n` on an isotropic surface whose track spectrum falls as `n^−2` (Dodds & Robson 1973):
/// the 2-D spectrum is `S(κ) ∝ κ^−3`, and integrating it across the road gives the track
/// cross-spectrum `∝ (2πb/n) K1(2πbn)` against the auto-spectrum `∝ 1/n²`, so
/// `γ = 2πnb · K1(2πnb)` (1 at long wavelengths, → 0 for wavelengths short against `b`).
/// Used for every waviness as the documented model.
pub fn isotropic_coherence(n: f64, separation: f64) -> f64 {
    let x = 2.0 * PI * n * separation.abs();
    if x < 1e-12 {
        return 1.0;
    }
    if x > 700.0 {
        return 0.0;
    }
    x * bessel_k1(x)
}

/// Everything that defines a generated profile except its seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileSpec {
    /// The elevation spectrum.
    pub spectrum: Spectrum,
    /// Grid spacing, m.
    pub dx: f64,
    /// Relation between the tracks.
    pub tracks: TrackModel,
    /// Lateral positions of the tracks.
    pub layout: TrackLayout,
    /// Tyre-patch smoothing: moving average over this length (m); `None` for none.
    pub patch_length: Option<f64>,
}

impl ProfileSpec {
    /// Class `class`, `dx` = 0.05 m, coherent tracks, default layout, no smoothing.
    pub fn iso(class: RoughnessClass) -> Self {
        ProfileSpec {
            spectrum: Spectrum::iso(class),
            dx: 0.05,
            tracks: TrackModel::default(),
            layout: TrackLayout::default(),
            patch_length: None,
        }
    }
}

/// A profile generator for a fixed spec and x-range: the amplitudes and the coherence factors
/// are computed once, each [`ProfileGenerator::sample`] then costs only the phase draws and one
/// FFT per track (build it once per roughness class, draw one profile per sample).
#[derive(Clone, Debug)]
pub struct ProfileGenerator {
    spec: ProfileSpec,
    /// FFT size: the generated period is `n_fft · dx`.
    n_fft: usize,
    /// First grid point of the returned profile (m) and its number of points.
    x_start: f64,
    n_points: usize,
    /// Extra points generated on each side so that smoothing has no edge effect.
    pad: usize,
    /// Harmonics `k` (index into the FFT) with non-zero amplitude, and their amplitudes (m).
    bins: Vec<usize>,
    amp: Vec<f64>,
    /// Per harmonic, the lower-triangular factor of the track coherence matrix (row-major,
    /// `n_tracks²`), when tracks are coherent.
    mix: Vec<f64>,
    /// FFT twiddle factors for `n_fft`.
    tw: Vec<(f64, f64)>,
}

impl ProfileGenerator {
    /// A generator for profiles covering `[x_start, x_start + length]` (m).
    ///
    /// The period of the underlying periodic profile is at least `4 / n_min` so that the
    /// spectrum is resolved at the band's start (bin width ≤ n_min / 4), and at least the length.
    /// Each harmonic `k` carries the band power of its bin `[(k−½)Δn, (k+½)Δn]`, integrated in
    /// closed form, so that the band variance of a realisation equals `σ²` exactly for
    /// identical and independent tracks (amplitudes deterministic, phases random).
    pub fn new(spec: &ProfileSpec, x_start: f64, length: f64) -> Result<Self, SimError> {
        spec.spectrum.validate()?;
        let dx = spec.dx;
        if !(dx.is_finite() && dx > 0.0) {
            return Err(SimError::invalid("roughness.dx", "must be a positive length in m"));
        }
        if spec.spectrum.n_max > 0.5 / dx {
            return Err(SimError::invalid(
                "roughness.dx",
                format!(
                    "{dx} m resolves spatial frequencies up to {} cycle/m only, the band reaches \
                     {} cycle/m: use dx ≤ {} m",
                    0.5 / dx,
                    spec.spectrum.n_max,
                    0.5 / spec.spectrum.n_max
                ),
            ));
        }
        // Bounds keep every grid index far from usize and f64 limits, and x_start + i·dx
        // distinct for every i (at |x| = 1e7 m the spacing of f64 is 2e-9 m).
        if !(x_start.is_finite() && x_start.abs() <= MAX_ABS_X) {
            return Err(SimError::invalid(
                "roughness.x_start",
                format!("{} m: the profile must start within ±{MAX_ABS_X} m", num(x_start)),
            ));
        }
        if !(length.is_finite() && length > 0.0 && length <= MAX_ABS_X) {
            return Err(SimError::invalid(
                "roughness.length",
                format!("{} m: must be a positive length of at most {MAX_ABS_X} m", num(length)),
            ));
        }
        if !(1..=MAX_LANES).contains(&spec.layout.lanes) {
            return Err(SimError::invalid(
                "roughness.lanes",
                format!("{}: must be 1 to {MAX_LANES}", spec.layout.lanes),
            ));
        }
        // Every count is checked as a float before it is converted, so that no conversion
        // saturates and no addition overflows.
        let max = MAX_POINTS as f64;
        let pad = match spec.patch_length {
            Some(p) if !(p.is_finite() && p >= 0.0) => {
                return Err(SimError::invalid("roughness.patch_length", "must be ≥ 0 m"));
            }
            Some(p) if 0.5 * p / dx + 1.0 > 0.25 * max => {
                return Err(SimError::invalid(
                    "roughness.patch_length",
                    format!(
                        "{} m is {} grid spacings of {} m: too long",
                        num(p),
                        num(p / dx),
                        num(dx)
                    ),
                ));
            }
            Some(p) => (0.5 * p / dx).ceil() as usize + 1,
            None => 0,
        };
        let along = length / dx;
        if along + 1.0 > 0.5 * max {
            return Err(SimError::invalid(
                "roughness.dx",
                format!(
                    "{} m gives {} grid points over {} m, too many (at most {}): use a coarser \
                     dx or a shorter road",
                    num(dx),
                    num(along.ceil() + 1.0),
                    num(length),
                    MAX_POINTS / 2
                ),
            ));
        }
        // The period 4 / n_min is bounded on its own (so that n_min is blamed only when it is
        // itself absurd), then its number of grid points (which is dx's to keep in bounds).
        let period = 4.0 / spec.spectrum.n_min;
        if period > MAX_ABS_X {
            return Err(SimError::invalid(
                "roughness.n_min",
                format!(
                    "{} cycle/m needs a period of {} m (at most {MAX_ABS_X} m): raise n_min",
                    num(spec.spectrum.n_min),
                    num(period)
                ),
            ));
        }
        let period_points = period / dx;
        if period_points > max {
            return Err(SimError::invalid(
                "roughness.dx",
                format!(
                    "{} m gives {} grid points over the {} m period that n_min = {} cycle/m needs \
                     (at most {MAX_POINTS}): use a coarser dx or raise n_min",
                    num(dx),
                    num(period_points.ceil()),
                    num(period),
                    num(spec.spectrum.n_min)
                ),
            ));
        }
        // The 1e-9 forgives round-off in `length / dx` so that a length of exactly k·dx gives
        // k + 1 points.
        let n_points = (along - 1e-9).ceil() as usize + 1;
        let needed = (n_points + 2 * pad).max(period_points.ceil() as usize);
        if needed > MAX_POINTS {
            return Err(SimError::invalid(
                "roughness.dx",
                format!(
                    "{needed} grid points (road plus tyre-patch margins) is too many (at most \
                     {MAX_POINTS}): use a coarser dx, a shorter road or a shorter patch"
                ),
            ));
        }
        let n_fft = needed.next_power_of_two();
        let dn = 1.0 / (n_fft as f64 * dx);
        let mut bins = Vec::new();
        let mut amp = Vec::new();
        for k in 1..n_fft / 2 {
            let nk = k as f64 * dn;
            let p = spec.spectrum.integral(nk - 0.5 * dn, nk + 0.5 * dn);
            if p > 0.0 {
                bins.push(k);
                amp.push((2.0 * p).sqrt());
            }
        }
        // A band narrower than a few bins would give a profile of one or two sinusoids (or,
        // between two bins, none at all: an all-zero road).
        if amp.iter().any(|a| !a.is_finite()) {
            return Err(SimError::invalid(
                "roughness.gd_n0",
                "with this waviness and band the spectrum's power is not a finite number",
            ));
        }
        if bins.len() < MIN_BINS {
            return Err(SimError::invalid(
                "roughness.n_max",
                format!(
                    "the band {} … {} cycle/m holds {} harmonics of the {dn} cycle/m grid (at \
                     least {MIN_BINS} needed): widen the band",
                    spec.spectrum.n_min,
                    spec.spectrum.n_max,
                    bins.len()
                ),
            ));
        }
        let nt = spec.layout.n_tracks();
        let mut mix = Vec::new();
        if spec.tracks == TrackModel::Coherent {
            mix.reserve(bins.len() * nt * nt);
            // The coherence depends on a pair's separation alone, and lanes repeat the same
            // few separations: each distinct one is evaluated once per harmonic (the Bessel
            // function is most of the generator's set-up).
            let mut seps: Vec<f64> = Vec::new();
            let mut pair_sep = vec![0; nt * nt];
            for i in 0..nt {
                for j in 0..nt {
                    let b = (spec.layout.lateral(i) - spec.layout.lateral(j)).abs();
                    pair_sep[i * nt + j] = match seps.iter().position(|&s| s == b) {
                        Some(q) => q,
                        None => {
                            seps.push(b);
                            seps.len() - 1
                        }
                    };
                }
            }
            let mut gamma = vec![0.0; seps.len()];
            let mut c = vec![0.0; nt * nt];
            for &k in &bins {
                let nk = k as f64 * dn;
                for (g, &b) in gamma.iter_mut().zip(&seps) {
                    *g = isotropic_coherence(nk, b);
                }
                for (cij, &q) in c.iter_mut().zip(&pair_sep) {
                    *cij = gamma[q];
                }
                daf_num::cholesky_psd(&mut c, nt);
                mix.extend_from_slice(&c);
            }
        }
        let tw = twiddles(n_fft);
        Ok(ProfileGenerator { spec: *spec, n_fft, x_start, n_points, pad, bins, amp, mix, tw })
    }

    /// The spec this generator draws from.
    pub fn spec(&self) -> &ProfileSpec {
        &self.spec
    }

    /// Period of the underlying periodic profile, m.
    pub fn period(&self) -> f64 {
        self.n_fft as f64 * self.spec.dx
    }

    /// Number of grid points in one period (a power of two).
    pub fn n_fft(&self) -> usize {
        self.n_fft
    }

    /// Spatial frequencies (cycle/m) of the harmonics with non-zero amplitude, and those
    /// amplitudes (m): `h(x) = Σ A_k cos(2π n_k x + φ_k)` for one track.
    pub fn harmonics(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let dn = 1.0 / self.period();
        self.bins.iter().zip(&self.amp).map(move |(&k, &a)| (k as f64 * dn, a))
    }

    /// Draw one profile. Phases are drawn track by track, harmonic by harmonic (lowest first),
    /// uniform on `[0, 2π)`: one set for identical tracks, one per track otherwise.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> RoadProfile {
        let nt = self.spec.layout.n_tracks();
        let nb = self.bins.len();
        let draws = if self.spec.tracks == TrackModel::Identical { 1 } else { nt };
        let mut phase = vec![(0.0, 0.0); draws * nb];
        for p in phase.iter_mut() {
            let a = 2.0 * PI * rng.random::<f64>();
            *p = (a.cos(), a.sin());
        }
        let n_used = self.n_points + 2 * self.pad;
        let mut tracks: Vec<Vec<f64>> = Vec::with_capacity(nt);
        let mut buf = vec![(0.0, 0.0); self.n_fft];
        for t in 0..draws {
            buf.iter_mut().for_each(|z| *z = (0.0, 0.0));
            for (b, &k) in self.bins.iter().enumerate() {
                let (re, im) = if self.spec.tracks == TrackModel::Coherent {
                    let l = &self.mix[b * nt * nt + t * nt..b * nt * nt + t * nt + t + 1];
                    l.iter().enumerate().fold((0.0, 0.0), |(re, im), (s, &w)| {
                        let (c, si) = phase[s * nb + b];
                        (re + w * c, im + w * si)
                    })
                } else {
                    phase[t * nb + b]
                };
                buf[k] = (self.amp[b] * re, self.amp[b] * im);
            }
            fft_inverse(&mut buf, &self.tw);
            tracks.push(buf[..n_used].iter().map(|z| z.0).collect());
        }
        while tracks.len() < nt {
            tracks.push(tracks[0].clone());
        }
        let x0 = self.x_start - self.pad as f64 * self.spec.dx;
        let mut profile = RoadProfile {
            grid: Grid::Uniform { x0, dx: self.spec.dx, n: n_used },
            tracks,
            wrap: false,
        };
        if let Some(p) = self.spec.patch_length {
            profile = profile.smoothed(p);
        }
        if self.pad > 0 {
            profile = profile.trimmed(self.pad, self.n_points);
        }
        profile
    }
}

/// Generate one profile over `[x_start, x_start + length]`: shorthand for
/// [`ProfileGenerator::new`] then [`ProfileGenerator::sample`].
pub fn generate<R: Rng + ?Sized>(
    spec: &ProfileSpec,
    x_start: f64,
    length: f64,
    rng: &mut R,
) -> Result<RoadProfile, SimError> {
    Ok(ProfileGenerator::new(spec, x_start, length)?.sample(rng))
}

/// Twiddle factors `e^{+2πik/N}`, `k < N/2`, each from a direct cos/sin (not a running
/// product) to keep round-off at O(ε log N) for long profiles.
fn twiddles(n: usize) -> Vec<(f64, f64)> {
    (0..n / 2)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            (a.cos(), a.sin())
        })
        .collect()
}

/// In-place inverse DFT without normalisation, `x_j = Σ_k X_k e^{+2πi jk/N}`, radix 2
/// (`N` a power of two), complex numbers as `(re, im)`; `tw` from [`twiddles`]`(N)`.
fn fft_inverse(a: &mut [(f64, f64)], tw: &[(f64, f64)]) {
    let n = a.len();
    debug_assert!(n.is_power_of_two() && tw.len() == n / 2);
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            a.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let half = len / 2;
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..half {
                let (wr, wi) = tw[k * stride];
                let (ur, ui) = a[start + k];
                let (vr, vi) = a[start + k + half];
                let (tr, ti) = (vr * wr - vi * wi, vr * wi + vi * wr);
                a[start + k] = (ur + tr, ui + ti);
                a[start + k + half] = (ur - tr, ui - ti);
            }
        }
        len <<= 1;
    }
}

/// Where the samples of a profile lie.
#[derive(Clone, Debug, PartialEq)]
enum Grid {
    /// `x_i = x0 + i · dx`, `i < n`.
    Uniform { x0: f64, dx: f64, n: usize },
    /// Strictly increasing abscissae.
    Points(Vec<f64>),
}

/// A road profile sampled on a grid, interpolated linearly along each track. Implements
/// [`Road`] over its x-range; outside it, [`SimError::ProfileTooShort`] names the x.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadProfile {
    grid: Grid,
    tracks: Vec<Vec<f64>>,
    /// True for a profile from given samples, whose tracks serve every lane in turn
    /// (`track mod n_tracks`); false for a generated one, whose tracks are the lanes' own, so a
    /// track beyond them is an error rather than another lane's road.
    wrap: bool,
}

impl RoadProfile {
    /// A profile from given samples (e.g. a measured `x_m,left_m,right_m` file): `x` strictly
    /// increasing (m), one elevation vector (m, up) per track, each as long as `x`.
    pub fn from_samples(x: Vec<f64>, tracks: Vec<Vec<f64>>) -> Result<Self, SimError> {
        if x.len() < 2 {
            return Err(SimError::invalid("profile", "needs at least two rows"));
        }
        if tracks.is_empty() {
            return Err(SimError::invalid("profile", "needs at least one track"));
        }
        for (i, w) in x.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(SimError::invalid(
                    "profile.x_m",
                    format!("must increase strictly: row {} has {} after {}", i + 2, w[1], w[0]),
                ));
            }
        }
        for (t, h) in tracks.iter().enumerate() {
            if h.len() != x.len() {
                return Err(SimError::invalid(
                    "profile",
                    format!("track {t} has {} values for {} x values", h.len(), x.len()),
                ));
            }
            if let Some(i) = h.iter().position(|v| !v.is_finite()) {
                return Err(SimError::invalid(
                    "profile",
                    format!("track {t} row {} is not a finite number", i + 1),
                ));
            }
        }
        Ok(RoadProfile { grid: Grid::Points(x), tracks, wrap: true })
    }

    /// A profile on the uniform grid `x0 + i · dx`.
    pub fn uniform(x0: f64, dx: f64, tracks: Vec<Vec<f64>>) -> Result<Self, SimError> {
        if !(dx.is_finite() && dx > 0.0 && x0.is_finite()) {
            return Err(SimError::invalid("profile.dx", "must be positive"));
        }
        let n = tracks.first().map_or(0, Vec::len);
        if n < 2 || tracks.iter().any(|t| t.len() != n) {
            return Err(SimError::invalid("profile", "tracks need the same length, at least 2"));
        }
        Ok(RoadProfile { grid: Grid::Uniform { x0, dx, n }, tracks, wrap: true })
    }

    /// A flat profile of `n_tracks` tracks over `[x_min, x_max]`.
    pub fn flat(x_min: f64, x_max: f64, n_tracks: usize) -> Result<Self, SimError> {
        RoadProfile::from_samples(vec![x_min, x_max], vec![vec![0.0, 0.0]; n_tracks.max(1)])
    }

    /// Number of tracks stored.
    pub fn n_tracks(&self) -> usize {
        self.tracks.len()
    }

    /// Number of samples per track.
    pub fn len(&self) -> usize {
        match &self.grid {
            Grid::Uniform { n, .. } => *n,
            Grid::Points(x) => x.len(),
        }
    }

    /// Always false: a profile has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Abscissa (m) of sample `i`.
    pub fn x(&self, i: usize) -> f64 {
        match &self.grid {
            Grid::Uniform { x0, dx, .. } => x0 + i as f64 * dx,
            Grid::Points(x) => x[i],
        }
    }

    /// `(x_min, x_max)` covered, m.
    pub fn x_range(&self) -> (f64, f64) {
        (self.x(0), self.x(self.len() - 1))
    }

    /// The samples of stored track `t` (m).
    pub fn track(&self, t: usize) -> &[f64] {
        &self.tracks[t]
    }

    /// The stored track that serves road track `track`: `track mod n_tracks` for a profile
    /// from given samples, `track` itself for a generated one (`None` beyond its tracks).
    pub fn stored_track(&self, track: usize) -> Option<usize> {
        if self.wrap {
            Some(track % self.tracks.len())
        } else {
            (track < self.tracks.len()).then_some(track)
        }
    }

    /// Tyre-patch smoothing: each sample replaced by the mean of the piecewise-linear profile
    /// over `[x − p/2, x + p/2]` (integrated exactly), the window clipped at the ends.
    /// A tyre contact patch of length `p` averages the road under it; this removes wavelengths
    /// shorter than `p` (the moving average's first zero is at wavelength `p`).
    pub fn smoothed(&self, patch_length: f64) -> RoadProfile {
        if patch_length <= 0.0 {
            return self.clone();
        }
        let n = self.len();
        let xs: Vec<f64> = (0..n).map(|i| self.x(i)).collect();
        let half = 0.5 * patch_length;
        let tracks = self
            .tracks
            .iter()
            .map(|h| {
                // Cumulative integral at the knots (trapezoid: exact for piecewise-linear h).
                let mut cum = vec![0.0; n];
                for i in 1..n {
                    cum[i] = cum[i - 1] + 0.5 * (h[i] + h[i - 1]) * (xs[i] - xs[i - 1]);
                }
                let integral = |x: f64| -> f64 {
                    let k = xs.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
                    let s = (h[k + 1] - h[k]) / (xs[k + 1] - xs[k]);
                    let u = x - xs[k];
                    cum[k] + h[k] * u + 0.5 * s * u * u
                };
                (0..n)
                    .map(|i| {
                        let a = (xs[i] - half).max(xs[0]);
                        let b = (xs[i] + half).min(xs[n - 1]);
                        (integral(b) - integral(a)) / (b - a)
                    })
                    .collect()
            })
            .collect();
        RoadProfile { grid: self.grid.clone(), tracks, wrap: self.wrap }
    }

    /// Samples `start .. start + count` only.
    fn trimmed(&self, start: usize, count: usize) -> RoadProfile {
        let grid = match &self.grid {
            Grid::Uniform { x0, dx, .. } => {
                Grid::Uniform { x0: x0 + start as f64 * dx, dx: *dx, n: count }
            }
            Grid::Points(x) => Grid::Points(x[start..start + count].to_vec()),
        };
        let tracks = self.tracks.iter().map(|t| t[start..start + count].to_vec()).collect();
        RoadProfile { grid, tracks, wrap: self.wrap }
    }

    /// Segment `k` (between samples k and k+1) containing `x`, or the error naming `x`.
    fn segment(&self, x: f64) -> Result<usize, SimError> {
        let (x_min, x_max) = self.x_range();
        // A relative slack of 1e-12 forgives the round-off of x = x0 + n·dx at the far end.
        let slack = 1e-12 * (x_max - x_min).max(1.0);
        if !(x >= x_min - slack && x <= x_max + slack) {
            return Err(SimError::ProfileTooShort { x, x_min, x_max });
        }
        let n = self.len();
        Ok(match &self.grid {
            Grid::Uniform { x0, dx, .. } => (((x - x0) / dx).floor().max(0.0) as usize).min(n - 2),
            Grid::Points(xs) => xs.partition_point(|&v| v <= x).clamp(1, n - 1) - 1,
        })
    }
}

impl Road for RoadProfile {
    fn elevation(&self, track: usize, x: f64) -> Result<(f64, f64), SimError> {
        let k = self.segment(x)?;
        let t = self.stored_track(track).ok_or_else(|| {
            SimError::invalid(
                "roughness.lanes",
                format!(
                    "a wheel runs on track {track} (lane {}) but the generated road has {} \
                     lanes: raise roughness.lanes",
                    track / 2,
                    self.tracks.len() / 2
                ),
            )
        })?;
        let h = &self.tracks[t];
        let (xa, xb) = (self.x(k), self.x(k + 1));
        let s = (h[k + 1] - h[k]) / (xb - xa);
        Ok((h[k] + s * (x - xa), s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_values_and_band_sigma() {
        // docs/model.md §3: σ = 3.81, 7.61, 15.23 mm for A, B, C over 0.011–2.83 cycle/m.
        let s: Vec<f64> = [RoughnessClass::A, RoughnessClass::B, RoughnessClass::C]
            .iter()
            .map(|&c| Spectrum::iso(c).band_variance().sqrt() * 1e3)
            .collect();
        assert!((s[0] - 3.81).abs() < 0.005 && (s[1] - 7.61).abs() < 0.005, "{s:?}");
        assert!((s[2] - 15.23).abs() < 0.005, "{s:?}");
        assert_eq!(RoughnessClass::H.gd_n0(), 262144e-6);
        assert_eq!(RoughnessClass::parse("c"), Some(RoughnessClass::C));
    }

    #[test]
    fn fft_matches_direct_sum() {
        let n = 16;
        let input: Vec<(f64, f64)> =
            (0..n).map(|k| ((k as f64 * 0.37).sin(), (k as f64 * 1.3).cos())).collect();
        let mut a = input.clone();
        fft_inverse(&mut a, &twiddles(n));
        for (j, z) in a.iter().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, x) in input.iter().enumerate() {
                let t = 2.0 * PI * (j * k) as f64 / n as f64;
                re += x.0 * t.cos() - x.1 * t.sin();
                im += x.0 * t.sin() + x.1 * t.cos();
            }
            assert!((z.0 - re).abs() < 1e-12 && (z.1 - im).abs() < 1e-12);
        }
    }

    /// The error a generator built from `spec` over `[x_start, x_start + length]` gives, as
    /// text; it must name `key`.
    fn refused(spec: &ProfileSpec, x_start: f64, length: f64, key: &str) -> String {
        let e = ProfileGenerator::new(spec, x_start, length).unwrap_err();
        assert!(e.is_bad_input());
        let text = e.to_string();
        assert!(text.contains(&format!("`{key}`")), "expected {key}: {text}");
        text
    }

    #[test]
    fn extreme_sizes_are_refused_naming_the_key() {
        // Each of these once overflowed a usize conversion (panic) or asked for n_tracks² per
        // harmonic of memory (abort).
        let b = ProfileSpec::iso(RoughnessClass::B);
        refused(&ProfileSpec { dx: 1e-300, ..b }, 0.0, 10.0, "roughness.dx");
        refused(&b, 0.0, 1e300, "roughness.length");
        refused(&b, 0.0, 9e6, "roughness.dx");
        refused(
            &ProfileSpec { patch_length: Some(1e300), ..b },
            0.0,
            10.0,
            "roughness.patch_length",
        );
        let mut many = b;
        many.layout.lanes = 100_000;
        refused(&many, 0.0, 10.0, "roughness.lanes");
        many.layout.lanes = MAX_LANES;
        ProfileGenerator::new(&many, 0.0, 10.0).unwrap();
        let tiny = Spectrum { n_min: 1e-300, ..b.spectrum };
        let t = refused(&ProfileSpec { spectrum: tiny, ..b }, 0.0, 10.0, "roughness.n_min");
        assert!(!t.contains("18446744073709551615") && t.contains("e300 m"), "{t}");
        // A sensible n_min whose period is too fine a grid at this dx: dx is blamed.
        let long = Spectrum { n_min: 1e-3, ..b.spectrum };
        refused(&ProfileSpec { spectrum: long, dx: 5e-5, ..b }, 0.0, 10.0, "roughness.dx");
    }

    #[test]
    fn silent_nonsense_is_refused_naming_the_key() {
        let b = ProfileSpec::iso(RoughnessClass::B);
        // A band inside one bin gave an all-zero profile.
        let narrow = Spectrum { n_min: 1.0, n_max: 1.0000001, ..b.spectrum };
        refused(&ProfileSpec { spectrum: narrow, ..b }, 0.0, 10.0, "roughness.n_max");
        // G_d(n0) = 1e308 wrote `inf`.
        let huge = Spectrum { gd_n0: 1e308, ..b.spectrum };
        refused(&ProfileSpec { spectrum: huge, ..b }, 0.0, 10.0, "roughness.gd_n0");
        let steep = Spectrum { waviness: 1e3, ..b.spectrum };
        refused(&ProfileSpec { spectrum: steep, ..b }, 0.0, 10.0, "roughness.waviness");
        // x_start = 1e308 gave a constant x column.
        refused(&b, 1e308, 10.0, "roughness.x_start");
        refused(&b, -2e7, 10.0, "roughness.x_start");
        // The largest accepted start still has distinct abscissae.
        let p = ProfileGenerator::new(&b, -MAX_ABS_X, 1.0).unwrap().sample(&mut rng());
        assert!((1..p.len()).all(|i| p.x(i) > p.x(i - 1)));
    }

    fn rng() -> rand::rngs::ChaCha8Rng {
        use rand::SeedableRng;
        rand::rngs::ChaCha8Rng::seed_from_u64(1)
    }

    #[test]
    fn generated_tracks_do_not_wrap_but_measured_ones_do() {
        let mut spec = ProfileSpec::iso(RoughnessClass::B);
        spec.layout.lanes = 2;
        let p = ProfileGenerator::new(&spec, 0.0, 10.0).unwrap().sample(&mut rng());
        assert!(p.elevation(3, 5.0).is_ok());
        let e = p.elevation(4, 5.0).unwrap_err();
        assert!(e.is_bad_input() && e.to_string().contains("`roughness.lanes`"), "{e}");
        assert!(e.to_string().contains("lane 2"), "{e}");
        // Smoothing keeps the rule.
        assert!(p.smoothed(0.2).elevation(4, 5.0).is_err());
        let m = RoadProfile::from_samples(vec![0.0, 10.0], vec![vec![0.0, 1.0], vec![0.0, 2.0]])
            .unwrap();
        assert_eq!(m.elevation(5, 5.0).unwrap(), m.elevation(1, 5.0).unwrap());
    }

    #[test]
    fn track_model_names() {
        assert_eq!(TrackModel::parse(" Coherent"), Some(TrackModel::Coherent));
        assert_eq!(TrackModel::parse("identical"), Some(TrackModel::Identical));
        assert_eq!(TrackModel::parse("independent"), Some(TrackModel::Independent));
        assert_eq!(TrackModel::parse("twin"), None);
    }

    #[test]
    fn interpolation_and_bounds() {
        let p = RoadProfile::from_samples(vec![0.0, 1.0, 3.0], vec![vec![0.0, 1.0, 0.0]]).unwrap();
        assert_eq!(p.elevation(0, 0.5).unwrap(), (0.5, 1.0));
        assert_eq!(p.elevation(5, 2.0).unwrap(), (0.5, -0.5));
        assert!(
            matches!(p.elevation(0, 3.5), Err(SimError::ProfileTooShort { x, .. }) if x == 3.5)
        );
        assert!(RoadProfile::from_samples(vec![0.0, 0.0], vec![vec![0.0, 0.0]]).is_err());
    }
}
