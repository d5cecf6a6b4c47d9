//! The generalized Pareto distribution of exceedances `y > 0`:
//! `F(y) = 1 − (1 + ξy/σ)^(−1/ξ)`, and `1 − e^(−y/σ)` at `ξ = 0`.
//!
//! Every function is continuous through `ξ = 0`: `ln(1 + ξa)/ξ` is evaluated with `ln_1p`, which
//! keeps full relative accuracy for small `ξa`, and the likelihood derivatives switch to their
//! Taylor series in `ξ` where the closed forms would cancel.

/// `ln(1 + ξa)/ξ`, with its limit `a` at `ξ = 0`.
#[inline]
pub(crate) fn log1p_over(xi: f64, a: f64) -> f64 {
    let x = xi * a;
    if x.abs() < 1e-12 { a * (1.0 - 0.5 * x) } else { x.ln_1p() / xi }
}

/// `(e^{ξl} − 1)/ξ`, with its limit `l` at `ξ = 0`.
#[inline]
pub(crate) fn expm1_over(xi: f64, l: f64) -> f64 {
    let x = xi * l;
    if x.abs() < 1e-12 { l * (1.0 + 0.5 * x) } else { x.exp_m1() / xi }
}

/// The density at `y` (0 outside the support).
pub fn pdf(y: f64, sigma: f64, xi: f64) -> f64 {
    log_pdf(y, sigma, xi).exp()
}

/// The log-density at `y` (−∞ outside the support).
pub fn log_pdf(y: f64, sigma: f64, xi: f64) -> f64 {
    if y < 0.0 || sigma <= 0.0 {
        return f64::NEG_INFINITY;
    }
    let a = y / sigma;
    if 1.0 + xi * a <= 0.0 {
        return f64::NEG_INFINITY;
    }
    -sigma.ln() - (1.0 + xi) * log1p_over(xi, a)
}

/// The cdf at `y`.
pub fn cdf(y: f64, sigma: f64, xi: f64) -> f64 {
    if y <= 0.0 {
        return 0.0;
    }
    let a = y / sigma;
    if 1.0 + xi * a <= 0.0 {
        return 1.0;
    }
    -(-log1p_over(xi, a)).exp_m1()
}

/// The survival function `1 − F(y)`, accurate in the far tail.
pub fn survival(y: f64, sigma: f64, xi: f64) -> f64 {
    if y <= 0.0 {
        return 1.0;
    }
    let a = y / sigma;
    if 1.0 + xi * a <= 0.0 {
        return 0.0;
    }
    (-log1p_over(xi, a)).exp()
}

/// The quantile `σ/ξ((1 − p)^(−ξ) − 1)` for `0 ≤ p < 1` (`−σ ln(1 − p)` at `ξ = 0`).
pub fn quantile(p: f64, sigma: f64, xi: f64) -> f64 {
    sigma * expm1_over(xi, -(-p).ln_1p())
}

/// The upper end point `−σ/ξ` of the support for `ξ < 0`; `None` (infinite) for `ξ ≥ 0`.
pub fn upper_end(sigma: f64, xi: f64) -> Option<f64> {
    (xi < 0.0).then(|| -sigma / xi)
}

/// The log-likelihood of exceedances `y` (−∞ when any is outside the support or `σ ≤ 0`).
///
/// This is the MCMC's inner loop: one `ln_1p` per exceedance and no allocation.
#[inline]
pub fn log_likelihood(y: &[f64], sigma: f64, xi: f64) -> f64 {
    if sigma <= 0.0 {
        return f64::NEG_INFINITY;
    }
    let inv = 1.0 / sigma;
    let mut s = 0.0;
    if xi.abs() < 1e-9 {
        for &yi in y {
            let a = yi * inv;
            s += a * (1.0 - 0.5 * xi * a);
        }
    } else if xi.abs() < 0.05 {
        let k = xi * inv;
        let mut lmin = f64::INFINITY;
        for &yi in y {
            let t = k * yi;
            lmin = lmin.min(t);
            s += t.ln_1p();
        }
        if lmin <= -1.0 {
            return f64::NEG_INFINITY;
        }
        s /= xi;
    } else {
        // One logarithm per eight exceedances, of the product of their `1 + ξy/σ`: the
        // logarithms were most of the MCMC's time. Rounding `1 + t` costs at most 1.1e-16
        // absolute per term in the sum, which the division by |ξ| ≥ 0.05 leaves below
        // 2.2e-15 per exceedance (smaller ξ take `ln_1p` above, exact to the last bit).
        let k = xi * inv;
        let mut lmin = f64::INFINITY;
        for chunk in y.chunks(8) {
            let mut prod = 1.0;
            for &yi in chunk {
                let t = k * yi;
                lmin = lmin.min(t);
                prod *= 1.0 + t;
            }
            if prod > 1e-250 && prod < 1e250 {
                s += prod.ln();
            } else {
                // Far out in the tail (or outside the support, found below): term by term.
                s += chunk.iter().map(|&yi| (k * yi).ln_1p()).sum::<f64>();
            }
        }
        if lmin <= -1.0 {
            return f64::NEG_INFINITY;
        }
        s /= xi;
    }
    -(y.len() as f64) * sigma.ln() - (1.0 + xi) * s
}

/// The log-likelihood of exceedances `y` for any [`Real`](crate::jet::Real) (plain or with
/// exact derivatives); `None` outside the support. `ln(1 + ξy/σ)/ξ` comes from its series near
/// `ξy/σ = 0`, so the derivatives are exact through `ξ = 0`.
pub fn log_likelihood_r<T: crate::jet::Real>(y: &[f64], sigma: T, xi: T) -> Option<T> {
    // Written so that NaN fails the tests too.
    if sigma.val().is_nan() || sigma.val() <= 0.0 {
        return None;
    }
    let inv = T::cst(1.0) / sigma;
    let mut acc = T::cst(0.0);
    for &v in y {
        let a = inv * v;
        let w = 1.0 + xi.val() * a.val();
        if w.is_nan() || w <= 0.0 {
            return None;
        }
        acc = acc + crate::gev::log1p_over_r(xi, a);
    }
    Some(-(sigma.ln() * y.len() as f64) - (xi + 1.0) * acc)
}

/// Gradient and Hessian of the log-likelihood in `(σ, ξ)`: `(ℓ, [ℓ_σ, ℓ_ξ], [[ℓ_σσ, ℓ_σξ],
/// [ℓ_σξ, ℓ_ξξ]])`. `None` outside the support.
pub fn log_likelihood_derivatives(
    y: &[f64],
    sigma: f64,
    xi: f64,
) -> Option<(f64, [f64; 2], [[f64; 2]; 2])> {
    if sigma <= 0.0 {
        return None;
    }
    let s = sigma;
    let k = xi;
    let (mut l, mut gs, mut gk, mut hss, mut hsk, mut hkk) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &yi in y {
        let a = yi / s;
        let x = k * a;
        if x <= -1.0 {
            return None;
        }
        let d = s + k * yi; // σ(1 + ξa) > 0
        l += -s.ln() - (1.0 + k) * log1p_over(k, a);
        gs += -1.0 / s + (1.0 + k) * yi / (s * d);
        hss += 1.0 / (s * s) - (1.0 + k) * yi * (d + s) / (s * s * d * d);
        hsk += yi * (s - yi) / (s * d * d);
        if x.abs() < 0.1 {
            // ℓ = −ln σ − Σₙ cₙ ξⁿ with cₙ = (−1)ⁿ aⁿ⁺¹/(n+1) + (−1)ⁿ⁺¹ aⁿ/n (n ≥ 1);
            // the closed forms below lose ~ε/x² to cancellation, so sum the series instead
            // (|x| < 0.1: 20 terms leave a truncation below 1e-20).
            let mut g = 0.0;
            let mut h = 0.0;
            let mut an = a; // aⁿ
            let mut kpow_g = 1.0; // ξⁿ⁻¹
            let mut kpow_h = 1.0; // ξⁿ⁻²
            for n in 1..=22 {
                let nf = n as f64;
                let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
                let c = sign * (an * a / (nf + 1.0) - an / nf);
                g -= nf * c * kpow_g;
                if n >= 2 {
                    h -= nf * (nf - 1.0) * c * kpow_h;
                    kpow_h *= k;
                }
                kpow_g *= k;
                an *= a;
            }
            gk += g;
            hkk += h;
        } else {
            let lt = x.ln_1p();
            gk += lt / (k * k) - (1.0 + k) * yi / (k * d);
            hkk += -2.0 * lt / (k * k * k)
                + 2.0 * yi / (k * k * d)
                + (1.0 + k) * yi * yi / (k * d * d);
        }
    }
    Some((l, [gs, gk], [[hss, hsk], [hsk, hkk]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_limit_is_continuous() {
        // At ξ = 0 the GPD is the exponential distribution; a ξ of 1e-10 differs from it by
        // O(ξ) = 1e-10 relative, so 1e-8 is a meaningful bound.
        for &y in &[0.1, 1.0, 3.0] {
            let e = 1.0 - (-y / 2.0f64).exp();
            assert!((cdf(y, 2.0, 0.0) - e).abs() < 1e-15);
            assert!((cdf(y, 2.0, 1e-10) - e).abs() < 1e-8);
            assert!((pdf(y, 2.0, -1e-10) - (-y / 2.0f64).exp() / 2.0).abs() < 1e-8);
        }
        assert!((quantile(0.5, 1.0, 0.0) - 2f64.ln()).abs() < 1e-15);
    }

    #[test]
    fn quantile_inverts_cdf() {
        for &xi in &[-0.9, -0.3, 0.0, 1e-7, 0.2, 0.9] {
            for &p in &[0.01, 0.5, 0.99] {
                let q = quantile(p, 1.3, xi);
                assert!((cdf(q, 1.3, xi) - p).abs() < 1e-12, "xi {xi} p {p}");
            }
        }
    }

    #[test]
    fn likelihood_equals_the_sum_of_log_densities() {
        // The likelihood multiplies eight `1 + ξy/σ` before one logarithm; the sum of the
        // log-densities takes one `ln_1p` each. Rounding bounds the difference by
        // ~n·1e-16/|ξ| absolute, so 1e-12 relative is tight for these sizes.
        for &xi in &[-0.45, -0.051, -1e-4, 1e-10, 0.0012, 0.052, 0.3, 1.5] {
            for &n in &[1usize, 3, 8, 13, 40, 1000] {
                let y: Vec<f64> =
                    (0..n).map(|i| 0.05 + 1.9 * (i as f64 + 0.5) / n as f64).collect();
                let direct: f64 = y.iter().map(|&v| log_pdf(v, 0.9, xi)).sum();
                let l = log_likelihood(&y, 0.9, xi);
                assert!(
                    (l - direct).abs() <= 1e-12 * direct.abs().max(1.0),
                    "ξ {xi} n {n}: {l} vs {direct}"
                );
            }
        }
        // Products out of range fall back to one logarithm each.
        let y = [1e40, 2e40, 3e40, 1e41, 5e40, 1e40, 7e40, 9e40, 1e40];
        let direct: f64 = y.iter().map(|&v| log_pdf(v, 1.0, 1.5)).sum();
        assert!((log_likelihood(&y, 1.0, 1.5) / direct - 1.0).abs() < 1e-13);
        let y = [0.999, 0.9999, 0.99999, 0.999_999, 0.999, 0.9999, 0.99999, 0.999_999];
        let direct: f64 = y.iter().map(|&v| log_pdf(v, 1.0, -1.0 + 1e-12)).sum();
        assert!((log_likelihood(&y, 1.0, -1.0 + 1e-12) / direct - 1.0).abs() < 1e-12);
    }

    #[test]
    fn likelihood_outside_support_is_minus_infinity() {
        assert_eq!(log_likelihood(&[1.0, 2.0], 1.0, -0.6), f64::NEG_INFINITY);
        assert!(log_likelihood(&[1.0, 1.9], 1.0, -0.5).is_finite());
        assert_eq!(log_likelihood(&[1.0], -1.0, 0.1), f64::NEG_INFINITY);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        // Central differences of the (independently coded) log-likelihood with h = 1e-5 have
        // error O(h²)·ℓ''' ≈ 1e-9, plus rounding ~1e-16/1e-5·|ℓ|; 1e-5 relative is safe and
        // still catches any wrong term. ξ = 1e-3 and 0.05 exercise the series branch.
        let y = [0.05, 0.3, 0.7, 1.1, 1.6, 2.4, 0.9, 0.2];
        for &(s, k) in &[(1.0, 0.3), (1.2, -0.25), (0.9, 1e-3), (1.0, 0.05), (1.5, 0.0), (2.0, 0.8)]
        {
            let (l, g, h) = log_likelihood_derivatives(&y, s, k).unwrap();
            assert!((l - log_likelihood(&y, s, k)).abs() < 1e-12);
            let e = 1e-5;
            let f = |s: f64, k: f64| log_likelihood(&y, s, k);
            let gs = (f(s + e, k) - f(s - e, k)) / (2.0 * e);
            let gk = (f(s, k + e) - f(s, k - e)) / (2.0 * e);
            let hss = (f(s + e, k) - 2.0 * l + f(s - e, k)) / (e * e);
            let hkk = (f(s, k + e) - 2.0 * l + f(s, k - e)) / (e * e);
            let hsk = (f(s + e, k + e) - f(s + e, k - e) - f(s - e, k + e) + f(s - e, k - e))
                / (4.0 * e * e);
            let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * (1.0 + b.abs());
            assert!(close(g[0], gs, 1e-7), "gs {s} {k}: {} vs {gs}", g[0]);
            assert!(close(g[1], gk, 1e-7), "gk {s} {k}: {} vs {gk}", g[1]);
            assert!(close(h[0][0], hss, 1e-4), "hss {s} {k}: {} vs {hss}", h[0][0]);
            assert!(close(h[0][1], hsk, 1e-4), "hsk {s} {k}: {} vs {hsk}", h[0][1]);
            assert!(close(h[1][1], hkk, 1e-4), "hkk {s} {k}: {} vs {hkk}", h[1][1]);
        }
    }
}
