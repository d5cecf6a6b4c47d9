//! Special functions the statistics need: the normal cdf and quantile (from `daf-num`, shared
//! with `daf-sim`), the χ²₁ quantile and the Kolmogorov distribution. Written here rather than
//! pulling in a statistics crate for four functions; each is tested against tabulated values.

use std::f64::consts::PI;

pub use daf_num::normal::{
    erf, erfc, normal_cdf, normal_pdf, normal_quantile, normal_quantile_approx,
};

/// The quantile of χ² with one degree of freedom: `Φ⁻¹((1 + p)/2)²` (3.841… at 0.95).
pub fn chi2_1_quantile(p: f64) -> f64 {
    let z = normal_quantile(0.5 * (1.0 + p));
    z * z
}

/// The Kolmogorov distribution's survival function `P(K > x) = 2 Σ (−1)^{k−1} e^{−2k²x²}`, the
/// asymptotic p-value of `√n·D`. For small `x` the alternating series converges slowly, so the
/// dual (Jacobi theta) form `1 − √(2π)/x Σ e^{−(2k−1)²π²/(8x²)}` is used there.
pub fn kolmogorov_survival(x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    if x < 1.0 {
        let mut s = 0.0;
        for k in 1..=20 {
            let j = (2 * k - 1) as f64;
            s += (-(j * j) * PI * PI / (8.0 * x * x)).exp();
        }
        (1.0 - (2.0 * PI).sqrt() / x * s).clamp(0.0, 1.0)
    } else {
        let mut s = 0.0;
        for k in 1..=100 {
            let kf = k as f64;
            let t = (-2.0 * kf * kf * x * x).exp();
            s += if k % 2 == 1 { t } else { -t };
            if t < 1e-18 {
                break;
            }
        }
        (2.0 * s).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_quantile_is_3_841() {
        assert!((chi2_1_quantile(0.95) - 3.841458820694124).abs() < 1e-12);
        assert!((chi2_1_quantile(0.99) - 6.634896601021214).abs() < 1e-11);
    }

    #[test]
    fn kolmogorov_matches_critical_values() {
        // Classical asymptotic critical values: P(K > 1.3581) = 0.05, P(K > 1.6276) = 0.01,
        // P(K > 1.2238) = 0.10 (4-digit tables, hence 1e-4).
        assert!((kolmogorov_survival(1.3581) - 0.05).abs() < 1e-4);
        assert!((kolmogorov_survival(1.6276) - 0.01).abs() < 1e-4);
        assert!((kolmogorov_survival(1.2238) - 0.10).abs() < 1e-4);
        // Both series agree where they meet.
        let a: f64 = 1.0
            - (2.0 * PI).sqrt()
                * [1.0f64, 9.0, 25.0].iter().map(|j| (-j * PI * PI / 8.0).exp()).sum::<f64>();
        assert!((kolmogorov_survival(1.0) - a).abs() < 1e-10);
        assert!((kolmogorov_survival(0.2) - 1.0).abs() < 1e-12);
    }
}
