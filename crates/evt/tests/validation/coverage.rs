//! Known parameters recovered from simulated GPD samples; coverage of 95 % intervals.

use daf_evt::{PotOptions, ThresholdSpec, fit_gpd_mle, fit_pot, pot_return_level};

use crate::common::gpd_sample;

/// Replications of the return level's profile interval (the costly part).
const RL_REPS: u64 = 400;

/// Coverage of the profile intervals of ξ and of a return level, and the standard errors
/// behind the Wald and delta intervals, over `reps` replications.
///
/// With R = 1000 the Monte-Carlo sd of an estimated 95 % coverage is √(0.95·0.05/1000) = 0.0069,
/// so [0.929, 0.971] is a ±3 sd band: a correct interval fails it with probability 0.003, while
/// an interval 30 % too wide (coverage 0.989) or too narrow (0.87) fails; the return level's profile interval runs
/// on 400 of them (band below). The Wald and delta
/// intervals are known to under-cover at n = 200 (ξ̂'s sampling distribution is skewed; Coles
/// 2001 §4.3.3), so their coverage is not the test: their standard errors are, against the
/// empirical sd of the estimates over the replications (see the tolerance below).
fn coverage(sigma: f64, xi: f64, n: usize, reps: u64) {
    let (mut wald, mut prof, mut rl_prof, mut rl_delta) = (0, 0, 0, 0);
    let (mut ks, mut se_k, mut xs, mut se_x) = (vec![], vec![], vec![], vec![]);
    let mut ss = vec![];
    // Return level with m·λ = 50 in exceedance units (u = 0, λ = 1).
    let truth_rl = pot_return_level(0.0, sigma, xi, 50.0);
    for r in 0..reps {
        let y = gpd_sample(n, sigma, xi, 2026, r);
        let f = fit_gpd_mle(&y).unwrap();
        ss.push(f.sigma);
        ks.push(f.xi);
        se_k.push(f.se_xi);
        if f.xi_ci_delta[0] <= xi && xi <= f.xi_ci_delta[1] {
            wald += 1;
        }
        let [lo, hi] = f.xi_ci_profile;
        if lo.unwrap_or(-1.0) <= xi && xi <= hi.unwrap_or(f64::INFINITY) {
            prof += 1;
        }
        // The return level's profile costs ~20 fits: it runs on the first RL_REPS samples only.
        if r < RL_REPS {
            let [lo, hi] = daf_evt::profile_ci_return_level(&y, &f, 0.0, 50.0, 0.95);
            if lo.unwrap_or(0.0) <= truth_rl && truth_rl <= hi.unwrap_or(f64::INFINITY) {
                rl_prof += 1;
            }
        }
        let x = pot_return_level(0.0, f.sigma, f.xi, 50.0);
        let sd = {
            // Delta method by a numerical gradient here, independent of the library's analytic one.
            let e = 1e-6;
            let gs = (pot_return_level(0.0, f.sigma + e, f.xi, 50.0)
                - pot_return_level(0.0, f.sigma - e, f.xi, 50.0))
                / (2.0 * e);
            let gk = (pot_return_level(0.0, f.sigma, f.xi + e, 50.0)
                - pot_return_level(0.0, f.sigma, f.xi - e, 50.0))
                / (2.0 * e);
            (gs * gs * f.cov[0][0] + 2.0 * gs * gk * f.cov[0][1] + gk * gk * f.cov[1][1]).sqrt()
        };
        xs.push(x);
        se_x.push(sd);
        if (x - 1.959964 * sd..=x + 1.959964 * sd).contains(&truth_rl) {
            rl_delta += 1;
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
    };
    let c = |k: i32| k as f64 / reps as f64;
    let (mean_s, mean_k) = (mean(&ss), mean(&ks));
    let ratio_k = mean(&se_k) / sd(&ks);
    let ratio_x = mean(&se_x) / sd(&xs);
    eprintln!(
        "σ={sigma} ξ={xi} n={n}: mean σ̂ {mean_s:.4} ξ̂ {mean_k:.4}; coverage wald {} profile {} \
         rl-profile {} rl-delta {}; mean se / sd: ξ̂ {ratio_k:.3}, x̂ {ratio_x:.3}",
        c(wald),
        c(prof),
        rl_prof as f64 / RL_REPS as f64,
        c(rl_delta)
    );
    // The MLE's bias is O(1/n), ≈ −0.02 for ξ̂ at n = 200 in these runs (ξ̂ is biased low), and
    // the Monte-Carlo sd of the mean of ξ̂ is ≈ (1+ξ)/√n/√1000 ≈ 0.003; 0.035 and 4 % bound both,
    // while a wrong likelihood term shifts ξ̂ by ~0.1 or more.
    assert!((mean_k - xi).abs() < 0.035, "mean ξ̂ {mean_k}");
    assert!((mean_s / sigma - 1.0).abs() < 0.04, "mean σ̂ {mean_s}");
    assert!((0.929..=0.971).contains(&c(prof)), "profile coverage {}", c(prof));
    // Over 400 replications the band is ±3·√(0.95·0.05/400) = ±0.033: still failed by an
    // interval 30 % too wide (0.989) or too narrow (0.87).
    let c_rl = rl_prof as f64 / RL_REPS as f64;
    assert!((0.917..=0.983).contains(&c_rl), "rl-profile coverage {c_rl}");
    // The empirical sd over 1000 replications has a relative Monte-Carlo error of 1/√2000 =
    // 2.2 %, the mean se far less; the asymptotic se differs from the n = 200 sampling sd by a
    // few % more. ±10 % allows both and still fails a variance off by 20 % (se off by 10 %);
    // the far return level's skewed x̂ gets ±15 %.
    assert!((ratio_k - 1.0).abs() < 0.10, "se(ξ̂)/sd(ξ̂) {ratio_k}");
    assert!((ratio_x - 1.0).abs() < 0.15, "se(x̂)/sd(x̂) {ratio_x}");
}

#[test]
fn recovers_heavy_tail_and_covers() {
    coverage(1.0, 0.2, 200, 1000);
}

#[test]
fn recovers_bounded_tail_and_covers() {
    coverage(0.05, -0.3, 200, 1000);
}

#[test]
fn exponential_limit() {
    // ξ = 0: the GPD is exponential and the return level is u + σ ln(mλ). The fitted ξ's
    // interval covers 0 (this sample), the level is continuous through ξ = 0 (|Δ| ≤ σ·|ξ|·ln²(mλ)
    // to first order), and the ML σ at ξ = 0 is the sample mean.
    let y = crate::common::gpd_sample(2000, 2.0, 0.0, 11, 0);
    let f = fit_gpd_mle(&y).unwrap();
    assert!(f.xi_ci_profile[0].unwrap() < 0.0 && 0.0 < f.xi_ci_profile[1].unwrap(), "{f:?}");
    assert!((f.sigma / 2.0 - 1.0).abs() < 0.08, "σ̂ {}", f.sigma);
    let at0 = pot_return_level(1.0, 2.0, 0.0, 100.0);
    assert!((at0 - (1.0 + 2.0 * 100f64.ln())).abs() < 1e-14);
    for k in [1e-13, -1e-13, 1e-8, -1e-8] {
        let d = (pot_return_level(1.0, 2.0, k, 100.0) - at0).abs();
        assert!(d <= 2.0 * k.abs() * 100f64.ln().powi(2), "ξ {k}: {d}");
    }
}

#[test]
fn fit_pot_recovers_parameters_above_a_threshold() {
    // Data: 1000 values, 20 % of them above u = 1 following GPD(0.5, −0.2) (the rest below u).
    // The POT fit at u = 1 sees exactly the simulated exceedances and its rate is 0.2.
    let mut data = crate::common::gpd_sample(200, 0.5, -0.2, 5, 1);
    for v in data.iter_mut() {
        *v += 1.0;
    }
    data.extend((0..800).map(|i| i as f64 / 800.0));
    let opts = PotOptions::default().threshold(ThresholdSpec::Value(1.0));
    let fit = fit_pot(&data, &opts).unwrap();
    assert_eq!(fit.n_exceed, 200);
    assert!((fit.rate - 0.2).abs() < 1e-15);
    // σ̂ and ξ̂ within 3 standard errors of the truth.
    assert!((fit.mle.sigma - 0.5).abs() < 3.0 * fit.mle.se_sigma, "{:?}", fit.mle);
    assert!((fit.mle.xi + 0.2).abs() < 3.0 * fit.mle.se_xi, "{:?}", fit.mle);
    // Posterior and MLE agree to well within a posterior sd at n_u = 200.
    assert!((fit.posterior.xi.mean - fit.mle.xi).abs() < 0.5 * fit.posterior.xi.sd);
    assert!(fit.warnings.is_empty(), "{:?}", fit.warnings);
}

#[test]
fn auto_threshold_finds_the_tail() {
    // A body of 400 values at the quantiles of N(0.5, 0.05²) and 100 GPD(0.5, 0.1) values above
    // 1. Above a threshold inside the body the exceedances are bimodal (body, gap, tail), which
    // no GPD density (monotone for ξ > −1) fits, so AD rejects; above 1 the GPD holds exactly.
    // ForwardStop must reject the body and keep at most the 100 tail values (plus the few body
    // points above the gap's start, hence 110).
    let mut data: Vec<f64> = (0..400)
        .map(|i| 0.5 + 0.05 * daf_evt::special::normal_quantile((i as f64 + 0.5) / 400.0))
        .collect();
    data.extend(crate::common::gpd_sample(100, 0.5, 0.1, 8, 0).iter().map(|y| 1.0 + y));
    let fit = fit_pot(&data, &PotOptions::default()).unwrap();
    let a = fit.auto_threshold.as_ref().unwrap();
    eprintln!(
        "auto: u = {} n_u = {} rejected {} p = {:?}",
        fit.threshold, fit.n_exceed, a.rejected, a.p_values
    );
    assert!((20..=110).contains(&fit.n_exceed), "n_u {}", fit.n_exceed);
    assert!(a.rejected > 0, "the body must be rejected");
    // Same seed, same choice, and the same on one thread as on the pool (candidates and
    // replicates run in parallel, each on its own stream).
    assert_eq!(fit_pot(&data, &PotOptions::default()).unwrap().threshold, fit.threshold);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let one = pool.install(|| fit_pot(&data, &PotOptions::default()).unwrap());
    assert_eq!(one.auto_threshold, fit.auto_threshold);
}
