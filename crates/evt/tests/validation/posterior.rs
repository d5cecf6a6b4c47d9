//! The MCMC posterior against a brute-force grid integration of the same posterior.

use daf_evt::gpd;
use daf_evt::{PotOptions, PriorSpec, ThresholdSpec, fit_pot};

use crate::common::gpd_sample;

/// Posterior means and sds of σ and ξ on a fine (σ, ξ) grid, the same unnormalised density as the
/// sampler's: likelihood × truncated-Normal(σ) × Normal(ξ) (or × 1 for a flat prior).
fn grid_moments(
    y: &[f64],
    prior: Option<[f64; 4]>,
    s_rng: (f64, f64),
    k_rng: (f64, f64),
) -> [f64; 4] {
    let n = 600;
    let mut lp = vec![0.0; n * n];
    let mut best = f64::NEG_INFINITY;
    for i in 0..n {
        let s = s_rng.0 + (s_rng.1 - s_rng.0) * (i as f64 + 0.5) / n as f64;
        for j in 0..n {
            let k = k_rng.0 + (k_rng.1 - k_rng.0) * (j as f64 + 0.5) / n as f64;
            let mut v = gpd::log_likelihood(y, s, k);
            if let Some([ms, ss, mk, sk]) = prior {
                v += -0.5 * ((s - ms) / ss).powi(2) - 0.5 * ((k - mk) / sk).powi(2);
            }
            lp[i * n + j] = v;
            best = best.max(v);
        }
    }
    let (mut z, mut ms, mut mk, mut ss, mut sk) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let s = s_rng.0 + (s_rng.1 - s_rng.0) * (i as f64 + 0.5) / n as f64;
        for j in 0..n {
            let k = k_rng.0 + (k_rng.1 - k_rng.0) * (j as f64 + 0.5) / n as f64;
            let w = (lp[i * n + j] - best).exp();
            z += w;
            ms += w * s;
            mk += w * k;
            ss += w * s * s;
            sk += w * k * k;
        }
    }
    let (ms, mk) = (ms / z, mk / z);
    [ms, (ss / z - ms * ms).sqrt(), mk, (sk / z - mk * mk).sqrt()]
}

fn check(prior: PriorSpec, data_seed: u64, xi: f64) {
    // 40 exceedances like the study's (σ ≈ 0.05–0.14, ξ ≈ −0.35).
    let y = gpd_sample(40, 0.1, xi, data_seed, 0);
    let opts =
        PotOptions::default().threshold(ThresholdSpec::Value(0.0)).min_exceedances(20).prior(prior);
    let fit = fit_pot(&y, &opts).unwrap();
    let pr = &fit.prior;
    let prior_arr = pr.sigma_mean.map(|_| {
        [pr.sigma_mean.unwrap(), pr.sigma_sd.unwrap(), pr.xi_mean.unwrap(), pr.xi_sd.unwrap()]
    });
    // The grid covers the posterior well beyond ±6 sd of both parameters.
    let p = &fit.posterior;
    let s_rng = ((p.sigma.mean - 7.0 * p.sigma.sd).max(1e-6), p.sigma.mean + 7.0 * p.sigma.sd);
    let mut k_rng = (p.xi.mean - 7.0 * p.xi.sd, p.xi.mean + 7.0 * p.xi.sd);
    if pr.kind == "flat" {
        // The flat-prior density is unbounded near σ = |ξ|·y_max for ξ < −1 (integrably, but
        // no grid resolves it, and the sampler does not go there): cut the grid at ξ = −0.9 and
        // require the cut to lie at least 4 posterior sds below the mean, where the omitted mass
        // (< 1e-4) moves the moments by far less than the tolerances below.
        k_rng.0 = k_rng.0.max(-0.9);
        let margin = (p.xi.mean - k_rng.0) / p.xi.sd;
        assert!(margin >= 4.0, "ξ cut only {margin} sd below the mean");
    }
    let [gs, gss, gk, gks] = grid_moments(&y, prior_arr, s_rng, k_rng);
    eprintln!(
        "{} grid σ {gs:.5}±{gss:.5} ξ {gk:.5}±{gks:.5}; mcmc σ {:.5}±{:.5} (mcse {:.1e}) ξ {:.5}±{:.5} (mcse {:.1e})",
        pr.kind, p.sigma.mean, p.sigma.sd, p.mcse_sigma, p.xi.mean, p.xi.sd, p.mcse_xi
    );
    // Means within 4 MCSE (plus the grid's midpoint-rule error, < 1e-4 sd at 600² points);
    // sds within 4 relative MC errors of an sd, ~1/√(2·ESS) (1 % at ESS 5000).
    assert!((p.sigma.mean - gs).abs() < 4.0 * p.mcse_sigma + 1e-4 * gss, "σ mean");
    assert!((p.xi.mean - gk).abs() < 4.0 * p.mcse_xi + 1e-4 * gks, "ξ mean");
    let tol = |ess: f64| 4.0 / (2.0 * ess).sqrt();
    assert!((p.sigma.sd / gss - 1.0).abs() < tol(p.ess_sigma), "σ sd, ESS {}", p.ess_sigma);
    assert!((p.xi.sd / gks - 1.0).abs() < tol(p.ess_xi), "ξ sd, ESS {}", p.ess_xi);
    assert!(p.rhat_sigma < 1.01 && p.rhat_xi < 1.01, "{p:?}");
}

#[test]
fn mle_informed_posterior_matches_grid() {
    check(PriorSpec::MleInformed { scale: 1.0 }, 3, -0.3);
}

#[test]
fn flat_prior_posterior_matches_grid() {
    // With a flat prior the posterior density is unbounded near σ = |ξ|·y_max for ξ < −1, so the
    // grid is cut at ξ = −0.9 (see `check`); data from ξ = 0.6 (posterior ξ ≈ 0.19 ± 0.26 for
    // this seed) put the cut more than 4 sd below the posterior mean.
    check(PriorSpec::Flat, 4, 0.6);
}

#[test]
fn same_seed_same_bytes_and_chains_differ_by_stream() {
    let y = gpd_sample(60, 0.1, -0.2, 9, 0);
    let opts = PotOptions::default().threshold(ThresholdSpec::Value(0.0));
    let a = serde_json::to_string(&fit_pot(&y, &opts).unwrap()).unwrap();
    let b = serde_json::to_string(&fit_pot(&y, &opts).unwrap()).unwrap();
    assert_eq!(a, b);
    // A one-thread pool gives the same result as the default pool.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = pool.install(|| serde_json::to_string(&fit_pot(&y, &opts).unwrap()).unwrap());
    assert_eq!(a, c);
    let fit = fit_pot(&y, &opts).unwrap();
    assert_ne!(fit.chains[0].sigma[..10], fit.chains[1].sigma[..10]);
    assert_ne!(fit.chains[0].start, fit.chains[1].start);
}
