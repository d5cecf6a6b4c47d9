//! Declustering: runs declustering and the Ferro–Segers extremal index on Coles' (2001) Wooster
//! temperatures and Dow Jones returns, against an independent implementation
//! (`scripts/decluster_reference.py`: the runs rule, the intervals estimator and scipy's
//! `genpareto` MLE) and against a direct implementation of the estimator here.

use daf_evt::{PotOptions, RunLength, ThresholdSpec, extremal_index_intervals, fit_pot_series};

fn column(text: &str, col: usize) -> Vec<String> {
    text.lines().skip(1).map(|l| l.split(',').nth(col).unwrap().trim().to_string()).collect()
}

/// Negated daily minimum temperatures (°F) at Wooster, 1983–1987, with their times.
fn wooster() -> (Vec<f64>, Vec<f64>) {
    let t = include_str!("../data/wooster.csv");
    let x = column(t, 1).iter().map(|v| -v.parse::<f64>().unwrap()).collect();
    let times = column(t, 0).iter().map(|d| daf_evt::time::parse_iso(d).unwrap()).collect();
    (x, times)
}

/// The intervals estimator written out directly from Ferro & Segers (2003), eq. (4): a loop
/// over the exceedances keeping the sums of the gaps, their squares and their shifted products.
fn theta_direct(x: &[f64], u: f64) -> f64 {
    let (mut last, mut n, mut s1, mut s2, mut s1m, mut s2m, mut tmax) =
        (None, 0usize, 0.0, 0.0, 0.0, 0.0, 0.0f64);
    for (i, &v) in x.iter().enumerate() {
        if v > u {
            n += 1;
            if let Some(j) = last {
                let t = (i - j) as f64;
                s1 += t;
                s2 += t * t;
                s1m += t - 1.0;
                s2m += (t - 1.0) * (t - 2.0);
                tmax = tmax.max(t);
            }
            last = Some(i);
        }
    }
    let m = (n - 1) as f64;
    let th = if tmax <= 2.0 { 2.0 * s1 * s1 / (m * s2) } else { 2.0 * s1m * s1m / (m * s2m) };
    th.min(1.0)
}

#[test]
fn wooster_declustered_fits_match_the_reference() {
    let (x, t) = wooster();
    assert_eq!(x.len(), 1826);
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i] > -10.0).collect();
    assert_eq!(idx.len(), 85);
    let theta = extremal_index_intervals(&idx).unwrap();
    // scripts/decluster_reference.py: θ̂ = 0.1304853895 (the series is seasonal: the gaps
    // between winters make θ̂ small).
    assert!((theta - 0.1304853895).abs() < 1e-10, "θ {theta}");
    assert!((theta - theta_direct(&x, -10.0)).abs() < 1e-14);
    // (r, n_c, σ̂, ξ̂, ℓ, 100-year level) from the reference (scipy on the cluster excesses;
    // level u + σ/ξ((T·M·λ_u·θ̂)^ξ − 1) with M = 365.25 days a year).
    let want = [
        (1, 33, 13.59753908, -0.39357307, -106.13842005, 20.427177),
        (2, 29, 14.99218204, -0.45210886, -94.40717995, 20.276907),
        (4, 19, 16.07437693, -0.47990461, -62.64911578, 20.988317),
    ];
    for (r, nc, s, k, ll, x100) in want {
        let opts = PotOptions::default()
            .threshold(ThresholdSpec::Value(-10.0))
            .min_exceedances(10)
            .decluster(Some(RunLength::Observations(r)))
            .periods(vec![100.0]);
        let f = fit_pot_series(&x, Some(&t), &opts).unwrap();
        let d = f.decluster.as_ref().unwrap();
        assert_eq!((d.n_clusters, d.n_exceedances), (nc, 85), "r = {r}");
        assert!((d.extremal_index - theta).abs() < 1e-15);
        // One record of 1826 days without gaps: 365.25 observations a year.
        assert!((f.per_period - 365.25).abs() < 1e-9, "M {}", f.per_period);
        assert!((f.mle.sigma / s - 1.0).abs() < 1e-6 && (f.mle.xi - k).abs() < 1e-6, "{:?}", f.mle);
        assert!((f.mle.loglik - ll).abs() < 1e-6);
        assert!((f.return_levels[0].mle - x100).abs() < 1e-5, "r {r}: {}", f.return_levels[0].mle);
        // The same run length as a duration of r days gives the same clusters.
        let opts_d = opts.decluster(Some(RunLength::Duration {
            seconds: r as f64 * 86_400.0,
            label: format!("{r}d"),
        }));
        let g = fit_pot_series(&x, Some(&t), &opts_d).unwrap();
        assert_eq!(g.decluster.as_ref().unwrap().n_clusters, nc);
        assert_eq!(g.mle, f.mle);
    }
}

#[test]
fn dow_jones_returns_extremal_index_and_declustered_fit() {
    let t = include_str!("../data/dowjones.csv");
    let v: Vec<f64> = column(t, 1).iter().map(|s| s.parse().unwrap()).collect();
    let x: Vec<f64> = v.windows(2).map(|w| 100.0 * (w[1] / w[0]).ln()).collect();
    assert_eq!(x.len(), 1303);
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i] > 2.0).collect();
    let theta = extremal_index_intervals(&idx).unwrap();
    assert!((theta - 0.4959427339).abs() < 1e-10, "θ {theta}");
    assert!((theta - theta_direct(&x, 2.0)).abs() < 1e-14);
    for (r, nc, s, k) in [(1, 35, 0.49502068, 0.29026048), (3, 32, 0.53823973, 0.27014645)] {
        let opts = PotOptions::default()
            .threshold(ThresholdSpec::Value(2.0))
            .decluster(Some(RunLength::Observations(r)))
            .per_period(252.0)
            .periods(vec![100.0]);
        let f = fit_pot_series(&x, None, &opts).unwrap();
        assert_eq!(f.decluster.as_ref().unwrap().n_clusters, nc);
        assert!((f.mle.sigma / s - 1.0).abs() < 1e-6 && (f.mle.xi - k).abs() < 1e-6, "{:?}", f.mle);
    }
}

#[test]
fn independent_series_have_theta_near_one() {
    // Exceedances of an i.i.d. series: θ = 1 in the limit; the intervals estimator on 20 000
    // uniform values above the 0.95 quantile (≈ 1000 exceedances) stays within 0.07 of 1
    // (its sd is ≈ 1/√1000 ≈ 0.03 there).
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
    let x: Vec<f64> = (0..20_000).map(|_| rng.random::<f64>()).collect();
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i] > 0.95).collect();
    let th = extremal_index_intervals(&idx).unwrap();
    assert!(th > 0.93, "θ {th}");
    // A series where every exceedance comes in a pair (a moving maximum of two): θ ≈ 1/2.
    let y: Vec<f64> = x.windows(2).map(|w| w[0].max(w[1])).collect();
    let idy: Vec<usize> = (0..y.len()).filter(|&i| y[i] > 0.95).collect();
    let th2 = extremal_index_intervals(&idy).unwrap();
    assert!((th2 - 0.5).abs() < 0.07, "θ {th2}");
}
