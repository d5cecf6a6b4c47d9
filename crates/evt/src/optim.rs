//! Small dense maximisation: Levenberg–Marquardt-damped Newton steps on an exact gradient and
//! Hessian ([`Jet`]s), for the GEV likelihood and its profiles.
//!
//! Each step solves `(−H + λ D) δ = g` with `D` the diagonal of `|H|`; a step that does not
//! raise the objective (or leaves the support, where the objective is `None`) is refused and
//! `λ` raised tenfold, an accepted one lowers it. Far from the optimum this is gradient ascent,
//! near it Newton's method with its quadratic convergence.

// `!(x > 0.0)` is meant where it appears: NaN must fail the test too. Dense small-matrix and lane arithmetic reads best with explicit indices.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![allow(clippy::needless_range_loop)]

use crate::jet::Jet;

/// Solve `a x = b` by Gaussian elimination with partial pivoting; `None` when singular.
pub(crate) fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0) || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for c in (0..N).rev() {
        let s: f64 = (c + 1..N).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The inverse of a symmetric positive-definite matrix by Gauss–Jordan; `None` when it is not
/// positive definite (a non-positive pivot).
pub(crate) fn inverse_spd<const N: usize>(a: [[f64; N]; N]) -> Option<[[f64; N]; N]> {
    // Positive definiteness by Cholesky first (a Gauss–Jordan pivot can be positive on an
    // indefinite matrix after row swaps).
    // (An infinite pivot, which only this check refuses, would make `solve` fail anyway.)
    daf_num::cholesky(&a)?;
    let mut inv = [[0.0; N]; N];
    for c in 0..N {
        let mut e = [0.0; N];
        e[c] = 1.0;
        let col = solve(a, e)?;
        for r in 0..N {
            inv[r][c] = col[r];
        }
    }
    // Symmetrise the rounding.
    for i in 0..N {
        for j in 0..i {
            let m = 0.5 * (inv[i][j] + inv[j][i]);
            inv[i][j] = m;
            inv[j][i] = m;
        }
    }
    Some(inv)
}

/// The result of [`maximize`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Optimum<const N: usize> {
    /// The maximiser.
    pub x: [f64; N],
    /// The objective there, with gradient and Hessian.
    pub f: Jet<N>,
    /// True when the gradient test was met (not only the iteration limit).
    pub converged: bool,
}

/// Maximise `f` from `x0` (where `f` must be defined). `f` returns `None` outside its domain.
pub(crate) fn maximize<const N: usize>(
    f: &dyn Fn(&[f64; N]) -> Option<Jet<N>>,
    x0: [f64; N],
    max_iter: usize,
) -> Option<Optimum<N>> {
    let mut x = x0;
    let mut fx = f(&x)?;
    if !fx.v.is_finite() {
        return None;
    }
    let mut lambda = 1e-3;
    let mut converged = false;
    for _ in 0..max_iter {
        let mut a = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                a[i][j] = -fx.h[i][j];
            }
        }
        // Newton's decrement-like test: the predicted gain of a full Newton step.
        if let Some(d) = solve(a, fx.g) {
            let gain: f64 = (0..N).map(|i| fx.g[i] * d[i]).sum();
            let pd = (0..N).all(|i| a[i][i] > 0.0);
            if pd && gain >= 0.0 && gain < 1e-20 * (1.0 + fx.v.abs()) {
                converged = true;
                break;
            }
        }
        let mut stepped = false;
        for _ in 0..30 {
            let mut m = a;
            for i in 0..N {
                m[i][i] += lambda * a[i][i].abs().max(1e-12);
            }
            let Some(d) = solve(m, fx.g) else {
                lambda *= 10.0;
                continue;
            };
            let mut x1 = x;
            for i in 0..N {
                x1[i] += d[i];
            }
            match f(&x1) {
                Some(f1) if f1.v.is_finite() && f1.v >= fx.v => {
                    let small = (0..N).all(|i| d[i].abs() <= 1e-13 * (1.0 + x[i].abs()));
                    x = x1;
                    fx = f1;
                    lambda = (lambda * 0.1).max(1e-12);
                    stepped = true;
                    if small {
                        converged = true;
                    }
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !stepped || converged {
            // No step raises f: a (numerical) optimum when the gradient is tiny.
            let gmax = fx.g.iter().fold(0.0f64, |m, g| m.max(g.abs()));
            converged |= gmax < 1e-6 * (1.0 + fx.v.abs());
            break;
        }
    }
    Some(Optimum { x, f: fx, converged })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::jet::Real;

    #[test]
    fn finds_the_maximum_of_a_skewed_function() {
        // f(x, y) = −(x − 1)⁴ − (x − 1)² − 3(y + 2 − x/2)² + ln(1 + x²): maximum by a 1-D scan
        // of g(x) = −(x−1)⁴ − (x−1)² + ln(1 + x²) at y = x/2 − 2.
        let f = |p: &[f64; 2]| -> Option<Jet<2>> {
            let x = Jet::<2>::var(p[0], 0);
            let y = Jet::<2>::var(p[1], 1);
            let a = x + -1.0;
            let b = y + 2.0 - x * 0.5;
            Some(-(a * a * a * a) - a * a - b * b * 3.0 + (x * x).ln_1p())
        };
        let o = maximize(&f, [-3.0, 5.0], 200).unwrap();
        assert!(o.converged);
        let g = |x: f64| -(x - 1.0).powi(4) - (x - 1.0).powi(2) + (1.0 + x * x).ln();
        let best = (0..200_001).map(|i| i as f64 * 1e-5).max_by(|a, b| g(*a).total_cmp(&g(*b)));
        let xb = best.unwrap();
        assert!((o.x[0] - xb).abs() < 2e-5, "{:?} vs {xb}", o.x);
        assert!((o.x[1] - (xb / 2.0 - 2.0)).abs() < 2e-5);
        let _ = Jet::<2>::cst(0.0).val();
    }

    #[test]
    fn inverse_of_a_known_matrix() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let inv = inverse_spd(a).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        assert!(inverse_spd([[1.0, 2.0], [2.0, 1.0]]).is_none());
    }
}
