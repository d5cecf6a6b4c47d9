//! Rough component timings of one fit, to see where the time goes (docs/performance.md).
//! `cargo run --release -p daf-evt --example timing`.
use daf_evt::*;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::time::Instant;

fn main() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut v: Vec<f64> = (0..160).map(|_| 1.1 + 0.15 * rng.random::<f64>()).collect();
    v.extend((0..40).map(|_| 1.26 + gpd::quantile(rng.random::<f64>(), 0.05, -0.35)));
    let y: Vec<f64> = v.iter().filter(|&&x| x > 1.26).map(|x| x - 1.26).collect();
    let t = Instant::now();
    let f = fit_gpd_mle(&y).unwrap();
    eprintln!("mle {:?}", t.elapsed());
    let t = Instant::now();
    let _ = profile_ci_return_level(&y, &f, 1.26, 100.0 * 0.2, 0.95);
    eprintln!("rl profile {:?}", t.elapsed());
    for t_p in [25.0, 50.0, 75.0, 100.0] {
        let t = Instant::now();
        let _ = profile_ci_return_level(&y, &f, 1.26, t_p * 0.2, 0.95);
        eprintln!("  rl profile T = {t_p}: {:?}", t.elapsed());
    }
    let mut s = v.clone();
    s.sort_by(f64::total_cmp);
    let g = threshold_grid(&s, 50);
    let t = Instant::now();
    let _ = parameter_stability(&s, &g);
    eprintln!("stability {:?}", t.elapsed());
    let chains: Vec<Vec<f64>> =
        (0..4).map(|c| (0..15000).map(|i| ((i * 7 + c) % 101) as f64).collect()).collect();
    let refs: Vec<&[f64]> = chains.iter().map(|c| c.as_slice()).collect();
    let t = Instant::now();
    let _ = diagnose(&refs);
    eprintln!("diagnose {:?}", t.elapsed());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let o = PotOptions::default().threshold(ThresholdSpec::Value(1.26));
    let t = Instant::now();
    pool.install(|| fit_pot(&v, &o).unwrap());
    eprintln!("fit_pot 1 thread {:?}", t.elapsed());
    let t = Instant::now();
    fit_pot(&v, &o).unwrap();
    eprintln!("fit_pot {:?}", t.elapsed());
    for chains in [1, 2, 4] {
        let o = PotOptions::default()
            .threshold(ThresholdSpec::Value(1.26))
            .mcmc(McmcOptions::default().chains(chains));
        let t = Instant::now();
        pool.install(|| fit_pot(&v, &o).unwrap());
        eprintln!("fit_pot 1 thread, {chains} chain(s): {:?}", t.elapsed());
    }
}
