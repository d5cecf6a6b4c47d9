//! Speed of the POT fit: MCMC sweeps on 40 exceedances, and the whole `fit_pot` of 200 values
//! with 4 chains × 20 000 iterations (the goal: < 0.2 s wall). `cargo bench -p daf-evt`.

use daf_evt::{McmcOptions, PotOptions, ThresholdSpec, fit_pot, gpd};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

fn main() {
    divan::main();
}

/// 200 values shaped like the study's DAFs: 160 below the threshold, 40 GPD exceedances.
fn study_like() -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut v: Vec<f64> = (0..160).map(|_| 1.1 + 0.15 * rng.random::<f64>()).collect();
    v.extend((0..40).map(|_| 1.26 + gpd::quantile(rng.random::<f64>(), 0.05, -0.35)));
    v
}

fn opts(chains: usize, iterations: usize) -> PotOptions {
    PotOptions::default()
        .threshold(ThresholdSpec::Value(1.26))
        .mcmc(McmcOptions::default().chains(chains).iterations(iterations).burn_in(iterations / 4))
}

/// The goal: the whole fit, 4 chains × 20 000 iterations, 200 values (40 exceedances).
#[divan::bench(sample_count = 10)]
fn fit_pot_4x20000(b: divan::Bencher) {
    let data = study_like();
    let o = opts(4, 20_000);
    b.bench(|| fit_pot(divan::black_box(&data), &o).unwrap());
}

/// One chain of 20 000 sweeps (σ and ξ updates) on one thread: sweeps/s = 20 000 / time.
#[divan::bench(sample_count = 10)]
fn one_chain_20000_sweeps(b: divan::Bencher) {
    let data = study_like();
    let o = opts(1, 20_000);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    b.bench(|| pool.install(|| fit_pot(divan::black_box(&data), &o).unwrap()));
}

/// The sampler alone: one chain of 20 000 sweeps (σ and ξ updates, 2 likelihoods each) on 40
/// exceedances, one thread: sweeps/s = 20 000 / time.
#[divan::bench(sample_count = 20)]
fn mcmc_only_20000_sweeps(b: divan::Bencher) {
    let y: Vec<f64> = study_like().into_iter().filter(|&x| x > 1.26).map(|x| x - 1.26).collect();
    let mle = daf_evt::fit_gpd_mle(&y).unwrap();
    let prior = daf_evt::Prior::resolve(&daf_evt::PriorSpec::default(), &mle).unwrap();
    let start = daf_evt::mcmc::StartInfo {
        sigma: mle.sigma,
        xi: mle.xi,
        se_sigma: mle.se_sigma,
        se_xi: mle.se_xi,
    };
    let o = McmcOptions::default().chains(1).iterations(20_000).burn_in(5_000);
    b.bench(|| daf_evt::mcmc::sample(divan::black_box(&y), &prior, &start, &o).unwrap());
}

/// The log-likelihood of 40 exceedances, the MCMC's inner loop (two per sweep).
#[divan::bench]
fn log_likelihood_40(b: divan::Bencher) {
    let y: Vec<f64> = study_like().into_iter().filter(|&x| x > 1.26).map(|x| x - 1.26).collect();
    b.bench(|| gpd::log_likelihood(divan::black_box(&y), 0.05, -0.35));
}

/// The automatic threshold (ForwardStop with bootstrap AD tests) on 200 values.
#[divan::bench(sample_count = 3)]
fn fit_pot_auto_threshold(b: divan::Bencher) {
    let data = study_like();
    let o = opts(4, 20_000).threshold(ThresholdSpec::Auto);
    b.bench(|| fit_pot(divan::black_box(&data), &o).unwrap());
}

/// 100 annual-maxima-like values: GEV(3.9, 0.2, −0.05) at the quantiles of a Weyl sequence.
fn maxima_100() -> Vec<f64> {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    (1..=100).map(|i| daf_evt::gev::quantile((i as f64 * g) % 1.0, 3.9, 0.2, -0.05)).collect()
}

/// The issue-15 goal: the whole block-maxima fit (MLE, profile intervals, KS/AD, 4 chains ×
/// 20 000 MCMC iterations, four return levels with profile intervals) on 100 maxima ≤ 0.1 s.
#[divan::bench(sample_count = 10)]
fn fit_bm_4x20000_100_maxima(b: divan::Bencher) {
    let blocks = daf_evt::block_maxima(&maxima_100(), 1).unwrap();
    let o = daf_evt::BmOptions::default();
    b.bench(|| daf_evt::fit_bm(divan::black_box(&blocks), &o).unwrap());
}

/// The GEV MLE alone (with the profile interval of ξ) on 100 maxima.
#[divan::bench]
fn gev_mle_100(b: divan::Bencher) {
    let x = maxima_100();
    b.bench(|| daf_evt::fit_gev_mle(divan::black_box(&x)).unwrap());
}

/// The GEV log-likelihood of 100 maxima, the GEV sampler's inner loop (three per sweep).
#[divan::bench]
fn gev_log_likelihood_100(b: divan::Bencher) {
    let x = maxima_100();
    b.bench(|| daf_evt::gev::log_likelihood(divan::black_box(&x), 3.9, 0.2, -0.05));
}

/// 1 000 000 observations of a dependent series: a moving maximum of three uniforms (clusters
/// of up to three exceedances, θ = 1/3).
fn series_1m() -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let u: Vec<f64> = (0..1_000_002).map(|_| rng.random::<f64>()).collect();
    u.windows(3).map(|w| w[0].max(w[1]).max(w[2])).collect()
}

/// The issue-15 goal: declustering 1 M observations ≤ 0.2 s — runs declustering (r = 3) at
/// the 0.99 quantile and the Ferro–Segers extremal index.
#[divan::bench(sample_count = 20)]
fn decluster_1m(b: divan::Bencher) {
    let x = series_1m();
    let u = 0.99;
    b.bench(|| {
        let c = daf_evt::runs_decluster(
            divan::black_box(&x),
            None,
            u,
            &daf_evt::RunLength::Observations(3),
        )
        .unwrap();
        let idx = daf_evt::decluster::exceedance_indices(&x, u);
        (c.maxima.len(), daf_evt::extremal_index_intervals(&idx))
    });
}

/// 4 200 study-like values: 3 360 uniform below the tail and 840 GPD(0.05, −0.35) exceedances.
fn study_like_4200() -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut v: Vec<f64> = (0..3360).map(|_| 1.1 + 0.15 * rng.random::<f64>()).collect();
    v.extend((0..840).map(|_| 1.26 + gpd::quantile(rng.random::<f64>(), 0.05, -0.35)));
    v
}

/// Issue 13 §6: `--threshold auto` on 4 200 values (ForwardStop: 20 candidates × 199 bootstrap
/// refits) ≤ 2 s; was 15.7 s on one core.
#[divan::bench(sample_count = 3)]
fn auto_threshold_4200(b: divan::Bencher) {
    let mut s = study_like_4200();
    s.sort_by(f64::total_cmp);
    b.bench(|| daf_evt::threshold::auto_threshold(divan::black_box(&s), 20, 1).unwrap());
}
