//! A published result on a public data set: Coles (2001) §4.4.1, daily rainfall in south-west
//! England (17 531 days, 1914–1962), GPD above u = 30 mm. The data file and its licence are in
//! `tests/data/README.md`.

use daf_evt::{PotOptions, ThresholdSpec, fit_gpd_mle, fit_pot, pot_return_level};

fn rain() -> Vec<f64> {
    let text = include_str!("../data/rain.csv");
    text.lines().skip(1).map(|l| l.trim().parse::<f64>().unwrap()).collect()
}

#[test]
fn coles_rainfall_at_u_30() {
    let x = rain();
    assert_eq!(x.len(), 17_531);
    let y: Vec<f64> = x.iter().filter(|&&v| v > 30.0).map(|v| v - 30.0).collect();
    // Coles: 152 exceedances of u = 30.
    assert_eq!(y.len(), 152);
    let f = fit_gpd_mle(&y).unwrap();
    // Coles prints σ̂ = 7.44, ξ̂ = 0.184 and a negative log-likelihood of 485.1: agreement is
    // within half a unit of the last printed digit (5e-3 for σ̂, 5e-4 for ξ̂, 0.05 for ℓ). ξ̂ sits at 0.18450 (scipy
    // Nelder–Mead on the same data: σ̂ = 7.440269, ξ̂ = 0.184499, −ℓ = 485.0937), right at the
    // rounding edge, so ξ̂ gets 1e-5 more than the half unit and is pinned to the independent
    // optimiser to 1e-5 as well.
    assert!((f.sigma - 7.44).abs() < 5e-3, "σ̂ {}", f.sigma);
    assert!((f.xi - 0.184).abs() < 5e-4 + 1e-5, "ξ̂ {}", f.xi);
    assert!((f.sigma - 7.440269).abs() < 1e-4 && (f.xi - 0.184499).abs() < 1e-5, "{f:?}");
    // The standard errors: Coles prints 0.958 and 0.101, from the variance–covariance matrix
    // he prints to 4 decimals, [[0.9188, −0.0655], [−0.0655, 0.0102]]. √0.9188 = 0.95854, so
    // the book's 0.958 is truncated, not rounded: the se's are checked to one unit of the last
    // printed digit (1e-3) and the matrix to half a unit of its 4th decimal (5e-5).
    assert!((f.se_sigma - 0.958).abs() < 1e-3, "se σ {}", f.se_sigma);
    assert!((f.se_xi - 0.101).abs() < 1e-3, "se ξ {}", f.se_xi);
    for (got, want) in [(f.cov[0][0], 0.9188), (f.cov[0][1], -0.0655), (f.cov[1][1], 0.0102)] {
        assert!((got - want).abs() < 5e-5, "cov {:?}", f.cov);
    }
    assert!((-f.loglik - 485.1).abs() < 0.05, "ℓ {}", f.loglik);
    assert_eq!(f.se_method, daf_evt::SeMethod::ObservedInformation);

    // The 100-year return level with 365 observations a year: Coles prints 106.3.
    let rate = 152.0 / 17_531.0;
    let x100 = pot_return_level(30.0, f.sigma, f.xi, 100.0 * 365.0 * rate);
    assert!((x100 - 106.3).abs() < 0.05, "x_100 {x100}");

    // The whole analysis gives the same MLE and level (M = 365 per year).
    let opts = PotOptions::default()
        .threshold(ThresholdSpec::Value(30.0))
        .per_period(365.0)
        .periods(vec![100.0]);
    let fit = fit_pot(&x, &opts).unwrap();
    assert_eq!(fit.n_exceed, 152);
    assert!((fit.return_levels[0].mle - x100).abs() < 1e-9);
}
