//! Block maxima and the GEV: the Port Pirie annual maxima (Coles 2001, §3.4.1), the MLE and its
//! intervals against scipy on deterministic sets, the exact Gumbel limit, the posterior against a
//! grid integration, and the coverage of the profile intervals over replications.

use daf_evt::gev;
use daf_evt::gev_mle::{profile_ci_return_level, return_level_se};
use daf_evt::{
    BmOptions, GevPriorSpec, McmcOptions, block_maxima, fit_bm, fit_gev_mle, gev_return_levels,
};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

/// Port Pirie annual maximum sea levels (m), 1923–1987 (`tests/data/portpirie.csv`).
fn port_pirie() -> Vec<f64> {
    include_str!("../data/portpirie.csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().trim().parse().unwrap())
        .collect()
}

#[test]
fn port_pirie_matches_coles_and_scipy() {
    let x = port_pirie();
    assert_eq!(x.len(), 65);
    let f = fit_gev_mle(&x).unwrap();
    // Coles (2001) §3.4.1 prints μ̂ = 3.87 (0.028), σ̂ = 0.198 (0.020), ξ̂ = −0.050 (0.098):
    // agreement within half a unit of the last printed digit.
    assert!((f.mu - 3.87).abs() < 5e-3, "{f:?}");
    assert!((f.sigma - 0.198).abs() < 5e-4, "{f:?}");
    assert!((f.xi + 0.050).abs() < 5e-4, "{f:?}");
    assert!((f.se_mu - 0.028).abs() < 5e-4, "se μ {}", f.se_mu);
    assert!((f.se_sigma - 0.020).abs() < 5e-4, "se σ {}", f.se_sigma);
    assert!((f.se_xi - 0.098).abs() < 5e-4, "se ξ {}", f.se_xi);
    // scipy (scripts/gev_reference.py: genextreme MLE polished by Nelder–Mead, numerical
    // Hessian): μ 3.87474986, σ 0.19804396, ξ −0.05010953, ℓ 4.33905847; se 0.027932,
    // 0.020249, 0.098256. Two optimisers agree to ~1e-7; the numerical Hessian to ~1e-5.
    assert!((f.mu - 3.87474986).abs() < 1e-6 && (f.sigma - 0.19804396).abs() < 1e-6);
    assert!((f.xi + 0.05010953).abs() < 1e-5 && (f.loglik - 4.33905847).abs() < 1e-7, "{f:?}");
    for (got, want) in [(f.se_mu, 0.027932), (f.se_sigma, 0.020249), (f.se_xi, 0.098256)] {
        assert!((got / want - 1.0).abs() < 1e-4, "se {got} vs {want}");
    }
    for (got, want) in
        [(f.cov[0][1], 0.00019705), (f.cov[0][2], -0.00107409), (f.cov[1][2], -0.0007775)]
    {
        assert!((got - want).abs() < 2e-8, "cov {:?}", f.cov);
    }
    // Return levels: Coles prints ẑ(10) = 4.30 [4.19, 4.41] and ẑ(100) = 4.69 [4.38, 5.00]
    // (delta method); scipy gives 4.296212 [4.188382, 4.404042] and 4.688404 [4.377121,
    // 4.999686], and profile intervals [4.204611, 4.445080] and [4.490437, 5.260705].
    let levels = gev_return_levels(&x, &f, &[], &[10.0, 100.0], 1.0).unwrap();
    let want = [
        (4.30, [4.19, 4.41], 4.296212, [4.188382, 4.404042], [4.204611, 4.445080]),
        (4.69, [4.38, 5.00], 4.688404, [4.377121, 4.999686], [4.490437, 5.260705]),
    ];
    for (r, (book, book_ci, z, ci, prof)) in levels.iter().zip(want) {
        // The book's intervals are its rounded level ± its rounded half-width (4.30 ± 0.11 for
        // 4.296 ± 0.108), so they are checked to one unit of the last digit, 0.01.
        assert!((r.mle - book).abs() < 5e-3, "{r:?}");
        assert!((r.mle_ci[0] - book_ci[0]).abs() < 1e-2 && (r.mle_ci[1] - book_ci[1]).abs() < 1e-2);
        assert!((r.mle - z).abs() < 2e-6, "{r:?}");
        assert!((r.mle_ci[0] - ci[0]).abs() < 2e-5 && (r.mle_ci[1] - ci[1]).abs() < 2e-5, "{r:?}");
        let [lo, hi] = r.mle_ci_profile;
        assert!(
            (lo.unwrap() - prof[0]).abs() < 2e-5 && (hi.unwrap() - prof[1]).abs() < 2e-5,
            "{r:?}"
        );
    }
    // scipy's profile interval of ξ: [−0.218157, 0.170406].
    let [lo, hi] = f.xi_ci_profile;
    assert!(
        (lo.unwrap() + 0.218157).abs() < 2e-5 && (hi.unwrap() - 0.170406).abs() < 2e-5,
        "{f:?}"
    );
}

/// Block maxima at GEV quantiles of the Weyl sequence `frac(seed/7 + i(√5 − 1)/2)`, the same
/// construction as `scripts/gev_reference.py` (no generator needs to agree between languages).
fn weyl_sample(n: usize, mu: f64, sigma: f64, xi: f64, seed: u64) -> Vec<f64> {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    (1..=n)
        .map(|i| gev::quantile((seed as f64 / 7.0 + i as f64 * g) % 1.0, mu, sigma, xi))
        .collect()
}

#[test]
fn mle_matches_scipy_genextreme() {
    // (n, μ, σ, ξ, seed) → scipy's (μ̂, σ̂, ξ̂, ℓ, se μ, se σ, se ξ), its ξ profile interval, and
    // the 50-block level with its delta and profile intervals (scripts/gev_reference.py;
    // scipy's shape is c = −ξ, the script converts). The last case's standard errors are the
    // square roots of the script's printed covariance (its 6-decimal se's keep 4 digits only).
    type Case = ((usize, f64, f64, f64, u64), [f64; 7], [f64; 2], [f64; 5]);
    let cases: [Case; 4] = [
        (
            (100, 10.0, 2.0, 0.2, 1),
            [10.02587030, 2.05737116, 0.19510592, -241.13312903, 0.231840, 0.183176, 0.078415],
            [0.0574360642, 0.3642273512],
            [22.058007, 17.560272, 26.555743, 18.8154496, 28.8986083],
        ),
        (
            (100, 3.9, 0.2, -0.1, 2),
            [3.90127265, 0.19760066, -0.04480215, 6.99545728, 0.022077, 0.015767, 0.068442],
            [-0.1609234378, 0.1068185264],
            [4.608666, 4.431966, 4.785366, 4.4777861, 4.8731796],
        ),
        (
            (60, 0.0, 1.0, 0.0, 3),
            [-0.00848232, 1.01094128, -0.03738457, -94.09076747, 0.146495, 0.105181, 0.092537],
            [-0.1917256053, 0.1708750606],
            [3.661936, 2.433270, 4.890602, 2.8190795, 5.7721564],
        ),
        (
            (300, 1.1, 0.05, -0.2, 4),
            [
                1.10002532,
                0.05044539,
                -0.21459464,
                459.68899186,
                0.0032073645,
                0.0022384485,
                0.035350211,
            ],
            [-0.2777156648, -0.1398681295],
            [1.233344, 1.220036, 1.246652, 1.2222259, 1.2499738],
        ),
    ];
    for ((n, mu, s, k, seed), want, prof, lv) in cases {
        let x = weyl_sample(n, mu, s, k, seed);
        let f = fit_gev_mle(&x).unwrap();
        let got = [f.mu, f.sigma, f.xi, f.loglik];
        for i in 0..4 {
            assert!((got[i] - want[i]).abs() < 2e-6 * (1.0 + want[i].abs()), "{seed}: {f:?}");
        }
        // The numerical Hessian of the script (step 1e-4) is good to ~1e-5 relative.
        for (i, se) in [f.se_mu, f.se_sigma, f.se_xi].iter().enumerate() {
            assert!((se / want[4 + i] - 1.0).abs() < 1e-4, "{seed}: se {i} {se}");
        }
        let [lo, hi] = f.xi_ci_profile;
        assert!((lo.unwrap() - prof[0]).abs() < 2e-5 && (hi.unwrap() - prof[1]).abs() < 2e-5);
        let r = &gev_return_levels(&x, &f, &[], &[50.0], 1.0).unwrap()[0];
        let tol = 2e-5 * (1.0 + lv[0].abs());
        assert!((r.mle - lv[0]).abs() < tol, "{seed}: {r:?}");
        assert!((r.mle_ci[0] - lv[1]).abs() < tol && (r.mle_ci[1] - lv[2]).abs() < tol, "{r:?}");
        let [lo, hi] = r.mle_ci_profile;
        assert!((lo.unwrap() - lv[3]).abs() < tol && (hi.unwrap() - lv[4]).abs() < tol, "{r:?}");
    }
}

#[test]
fn gumbel_limit_is_exact() {
    // ξ = 0 exactly: the return level is μ − σ ln(−ln(1 − 1/T)) and the fit's level is
    // continuous through 0 (|Δ| ≤ σ ξ l²/2 + O(ξ²) to first order).
    let (mu, s, t) = (3.0, 0.5, 100.0);
    let l = -(-(1.0f64 - 1.0 / t).ln()).ln();
    assert!((gev::return_level(mu, s, 0.0, t) - (mu + s * l)).abs() < 1e-14);
    for k in [1e-12, -1e-12, 1e-7, -1e-7] {
        let d = gev::return_level(mu, s, k, t) - (mu + s * l);
        assert!((d - s * k * l * l / 2.0).abs() < 1e-12, "{k}: {d}");
    }
    // Data from a Gumbel: the profile interval of ξ covers 0, and the level's delta se at ξ̂
    // equals the closed form of the gradient (1, h, σh') with h, h' from their series.
    let x = weyl_sample(400, mu, s, 0.0, 5);
    let f = fit_gev_mle(&x).unwrap();
    assert!(f.xi_ci_profile[0].unwrap() < 0.0 && 0.0 < f.xi_ci_profile[1].unwrap(), "{f:?}");
    let lt = -(-(-1.0f64 / t).ln_1p()).ln();
    let h = (f.xi * lt).exp_m1() / f.xi;
    let dh = (f.xi * lt * (f.xi * lt).exp() - (f.xi * lt).exp_m1()) / (f.xi * f.xi);
    let g = [1.0, h, f.sigma * dh];
    let v: f64 = (0..3)
        .flat_map(|r| (0..3).map(move |c| (r, c)))
        .map(|(r, c)| g[r] * f.cov[r][c] * g[c])
        .sum();
    assert!((return_level_se(&f, t) / v.sqrt() - 1.0).abs() < 1e-6);
}

/// Posterior moments of (μ, σ, ξ) by midpoint integration on a 3-D grid of the same
/// unnormalised density as the sampler's.
fn grid_moments(x: &[f64], prior: &daf_evt::GevPrior, c: [f64; 3], w: [f64; 3]) -> [[f64; 2]; 3] {
    let n = 90;
    let at = |k: usize, i: usize| c[k] - w[k] + 2.0 * w[k] * (i as f64 + 0.5) / n as f64;
    let mut lp = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = [at(0, i), at(1, j), at(2, k)];
                lp.push(prior.log_density(&p) + gev::log_likelihood(x, p[0], p[1], p[2]));
            }
        }
    }
    let best = lp.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (mut z, mut m1, mut m2) = (0.0, [0.0; 3], [0.0; 3]);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let wt = (lp[(i * n + j) * n + k] - best).exp();
                let p = [at(0, i), at(1, j), at(2, k)];
                z += wt;
                for d in 0..3 {
                    m1[d] += wt * p[d];
                    m2[d] += wt * p[d] * p[d];
                }
            }
        }
    }
    std::array::from_fn(|d| {
        let m = m1[d] / z;
        [m, (m2[d] / z - m * m).sqrt()]
    })
}

fn posterior_against_grid(prior: GevPriorSpec) {
    let x = port_pirie();
    let blocks = block_maxima(&x, 1).unwrap();
    let opts = BmOptions::default().prior(prior);
    let fit = fit_bm(&blocks, &opts).unwrap();
    let p = &fit.posterior;
    let sums = [&p.mu, &p.sigma, &p.xi];
    let c = sums.map(|s| s.mean);
    let w = sums.map(|s| 7.0 * s.sd);
    let g = grid_moments(&x, &fit.prior, c, w);
    let mcse = [p.mcse_mu, p.mcse_sigma, p.mcse_xi];
    let ess = [p.ess_mu, p.ess_sigma, p.ess_xi];
    eprintln!(
        "{}: grid {g:?}; mcmc μ {:.5}±{:.5} σ {:.5}±{:.5} ξ {:.5}±{:.5}, ESS {ess:?}",
        fit.prior.kind, p.mu.mean, p.mu.sd, p.sigma.mean, p.sigma.sd, p.xi.mean, p.xi.sd
    );
    for d in 0..3 {
        // Means within 4 MCSE plus the grid's midpoint error (90 points over ±7 sd: 1e-3 sd);
        // sds within 4 relative Monte-Carlo errors of an sd, 1/√(2 ESS), plus 1 % for the grid.
        assert!((sums[d].mean - g[d][0]).abs() < 4.0 * mcse[d] + 1e-3 * g[d][1], "mean {d}");
        let tol = 4.0 / (2.0 * ess[d]).sqrt() + 0.01;
        assert!((sums[d].sd / g[d][1] - 1.0).abs() < tol, "sd {d}: ESS {}", ess[d]);
    }
    assert!(p.rhat_mu < 1.01 && p.rhat_sigma < 1.01 && p.rhat_xi < 1.01, "{p:?}");
}

#[test]
fn mle_informed_posterior_matches_grid() {
    posterior_against_grid(GevPriorSpec::MleInformed { scale: 1.0 });
}

#[test]
fn flat_prior_posterior_matches_grid() {
    posterior_against_grid(GevPriorSpec::Flat);
}

#[test]
fn same_seed_same_bytes_on_any_thread_count() {
    let x = port_pirie();
    let b = block_maxima(&x, 1).unwrap();
    let o = BmOptions::default()
        .mcmc(McmcOptions::default().iterations(4000).burn_in(1000))
        .bootstrap(19);
    let a = serde_json::to_string(&fit_bm(&b, &o).unwrap()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = pool.install(|| serde_json::to_string(&fit_bm(&b, &o).unwrap()).unwrap());
    assert_eq!(a, c);
}

/// GEV(μ, σ, ξ) draws by inversion from stream `r` of a fixed seed.
fn gev_sample(n: usize, mu: f64, sigma: f64, xi: f64, r: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(2027);
    rng.set_stream(r);
    (0..n).map(|_| gev::quantile(rng.random::<f64>().max(1e-300), mu, sigma, xi)).collect()
}

#[test]
fn profile_intervals_cover() {
    // 600 replications of 50 maxima from GEV(3.9, 0.2, −0.1): the 95 % profile interval of ξ
    // and of the 50-block level must cover at 0.95 ± 3·√(0.95·0.05/600) = [0.923, 0.977]; an
    // interval 30 % too wide (0.989) or too narrow (0.87) fails. (The delta interval of the
    // level is known to under-cover at n = 50, as in Coles 2001 §3.3.3; it is not the test.)
    let (mu, s, k, n, reps) = (3.9, 0.2, -0.1, 50, 600u64);
    let truth = gev::return_level(mu, s, k, 50.0);
    let (mut cx, mut cz) = (0, 0);
    for r in 0..reps {
        let x = gev_sample(n, mu, s, k, r);
        let f = fit_gev_mle(&x).unwrap();
        let [lo, hi] = f.xi_ci_profile;
        if lo.unwrap_or(-1.0) <= k && k <= hi.unwrap_or(f64::INFINITY) {
            cx += 1;
        }
        let [lo, hi] = profile_ci_return_level(&x, &f, 50.0, 0.95).unwrap();
        if lo.unwrap_or(f64::NEG_INFINITY) <= truth && truth <= hi.unwrap_or(f64::INFINITY) {
            cz += 1;
        }
    }
    let (px, pz) = (cx as f64 / reps as f64, cz as f64 / reps as f64);
    eprintln!("GEV profile coverage: ξ {px}, z_50 {pz}");
    assert!((0.923..=0.977).contains(&px), "ξ coverage {px}");
    assert!((0.923..=0.977).contains(&pz), "z_50 coverage {pz}");
}
