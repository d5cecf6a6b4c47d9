//! The standard normal distribution: cdf, density and quantile, each tested against tabulated
//! values. Written here rather than pulling in a statistics crate for a handful of functions.

use std::f64::consts::{FRAC_2_SQRT_PI, PI, SQRT_2};

/// The complementary error function, accurate to a few ulps in relative terms for `x ≥ 0`.
///
/// Below 2.5 the everywhere-positive series `erf x = 2/√π e^{−x²} Σ 2ⁿ x^{2n+1}/(2n+1)!!` has no
/// cancellation; above it the continued fraction of Laplace converges quickly and keeps the
/// relative accuracy of the tiny tail.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.5 { 1.0 - erf_series(x) } else { erfc_continued_fraction(x) }
}

/// The error function.
pub fn erf(x: f64) -> f64 {
    if x.abs() < 2.5 { erf_series(x) } else { 1.0 - erfc(x) }
}

fn erf_series(x: f64) -> f64 {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    let mut k = 0.0;
    loop {
        k += 1.0;
        term *= 2.0 * x2 / (2.0 * k + 1.0);
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
    }
    FRAC_2_SQRT_PI * (-x2).exp() * sum
}

/// erfc(x) = e^{−x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …)))), evaluated by modified Lentz.
fn erfc_continued_fraction(x: f64) -> f64 {
    let tiny = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut d = 0.0;
    for k in 1..500 {
        let a = k as f64 / 2.0;
        d = x + a * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = x + a / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        let delta = c * d;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / (f * PI.sqrt())
}

/// The standard normal cdf Φ(x).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / SQRT_2)
}

/// The standard normal density φ(x).
pub fn normal_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// The standard normal quantile Φ⁻¹(p) for `0 < p < 1` (±∞ at 0 and 1, NaN outside).
///
/// Acklam's rational approximation (relative error 1.15e-9) followed by two Halley steps on the
/// accurate [`erfc`], which brings it to machine precision.
pub fn normal_quantile(p: f64) -> f64 {
    let mut x = normal_quantile_approx(p);
    if !x.is_finite() {
        return x;
    }
    for _ in 0..2 {
        // Work in the smaller tail so that the residual keeps its relative accuracy.
        let e =
            if x < 0.0 { 0.5 * erfc(-x / SQRT_2) - p } else { (1.0 - p) - 0.5 * erfc(x / SQRT_2) };
        let u = e * (2.0 * PI).sqrt() * (x * x / 2.0).exp();
        x -= u / (1.0 + x * u / 2.0);
    }
    x
}

/// Acklam's approximation of Φ⁻¹(p) alone: relative error below 1.15e-9, about twenty times
/// cheaper than [`normal_quantile`]. Enough for rank normalisation, where only order matters
/// to within the Monte-Carlo error.
pub fn normal_quantile_approx(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] =
        [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let p_low = 0.02425;
    if p < p_low {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - p_low {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

/// The standard normal cdf `Φ(x) = ½ erfc(−x/√2)` with the Chebyshev-fitted `erfc` of
/// Numerical Recipes (`erfcc`, fractional error below 1.2e-7 everywhere): cheap, and what
/// `daf-sim`'s truncated-normal fleet factors are drawn with (changing it would change every
/// study's numbers). Use [`normal_cdf`] for accuracy.
pub fn normal_cdf_approx(x: f64) -> f64 {
    let z = -x / SQRT_2;
    let a = z.abs();
    let t = 1.0 / (1.0 + 0.5 * a);
    let poly = [
        -1.26551223,
        1.00002368,
        0.37409196,
        0.09678418,
        -0.18628806,
        0.27886807,
        -1.13520398,
        1.48851587,
        -0.82215223,
        0.17087277,
    ]
    .iter()
    .rev()
    .fold(0.0, |acc, c| c + t * acc);
    let erfc = t * (-a * a + poly).exp();
    0.5 * if z >= 0.0 { erfc } else { 2.0 - erfc }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference values: Abramowitz & Stegun Table 26.1 / 7.1 and their standard high-precision
    // extensions (e.g. Φ⁻¹(0.975) = 1.959963984540054). Tolerances are near machine precision
    // because the functions are meant to be exact to ~1e-14 relative.
    #[test]
    fn erfc_matches_tables() {
        let cases = [
            (0.0, 1.0),
            (0.5, 0.4795001221869535),
            (1.0, 0.15729920705028513),
            (2.0, 0.004677734981047266),
            (3.0, 2.209049699858544e-5),
            (5.0, 1.537_459_794_428_035e-12),
            (10.0, 2.088487583762545e-45),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!(((got - want) / want).abs() < 1e-13, "erfc({x}) = {got}, want {want}");
        }
        assert!((erfc(-1.0) - 1.8427007929497148).abs() < 1e-15);
    }

    #[test]
    fn normal_cdf_and_quantile_match_tables() {
        assert!((normal_cdf(1.959963984540054) - 0.975).abs() < 1e-15);
        assert!((normal_cdf(-3.0) - 0.0013498980316301).abs() < 1e-16);
        let cases = [
            (0.5, 0.0),
            (0.975, 1.959963984540054),
            (0.95, 1.6448536269514722),
            (0.995, 2.5758293035489004),
            (0.001, -3.090232306167813),
            (1e-10, -6.361340902404056),
            (0.9999999, 5.199337582290661), // mpmath, at the f64 nearest 0.9999999
        ];
        for (p, want) in cases {
            let got = normal_quantile(p);
            assert!((got - want).abs() < 1e-12 * want.abs().max(1.0), "Φ⁻¹({p}) = {got}");
        }
    }

    #[test]
    fn the_approximations_match_tables_to_their_stated_accuracy() {
        // Abramowitz & Stegun Table 26.1 (10 digits): Φ(1), Φ(−3), Φ(2.5); quantiles 0.975,
        // 0.999, 0.01. Tolerances: NR's erfcc is good to 1.2e-7 relative, Acklam's to 1.15e-9.
        for (x, p) in [(1.0, 0.8413447461), (-3.0, 0.0013498980), (2.5, 0.9937903347)] {
            let got = normal_cdf_approx(x);
            assert!((got / p - 1.0).abs() < 2e-7, "Φ({x}) = {got}");
        }
        for (p, x) in [(0.975, 1.959963985), (0.999, 3.090232306), (0.01, -2.326347874)] {
            assert!((normal_quantile_approx(p) / x - 1.0).abs() < 2e-9, "Φ⁻¹({p})");
        }
        assert_eq!(normal_quantile_approx(0.5), 0.0);
        assert_eq!(normal_quantile_approx(0.0), f64::NEG_INFINITY);
        assert!(normal_quantile_approx(1.5).is_nan());
    }
}
