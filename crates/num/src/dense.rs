//! Small dense Cholesky factorisations: fixed-size covariance matrices (`daf-evt`'s MCMC and
//! optimiser) and row-major `n × n` matrices (`daf-sim`'s mass matrix and road-profile
//! coherence). Each keeps the summation order its callers' pinned results were computed with.

/// The lower Cholesky factor of a `K × K` symmetric matrix; `None` unless it is positive
/// definite (a pivot `≤ 0`, NaN or infinite).
pub fn cholesky<const K: usize>(a: &[[f64; K]; K]) -> Option<[[f64; K]; K]> {
    let mut l = [[0.0; K]; K];
    for i in 0..K {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(l)
}

/// The lower Cholesky factor (row-major, upper part zero) of the symmetric `n × n` row-major
/// matrix `a`; `None` unless it is positive definite.
pub fn cholesky_row_major(a: &[f64], n: usize) -> Option<Vec<f64>> {
    assert_eq!(a.len(), n * n, "an n × n matrix");
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    Some(l)
}

/// In-place lower Cholesky factor of a symmetric positive semi-definite matrix (row-major,
/// upper part zeroed). A pivot that round-off makes ≤ 1e-14 gives a zero column: the factor of
/// the nearest PSD matrix, as a nearly singular coherence matrix needs.
pub fn cholesky_psd(a: &mut [f64], n: usize) {
    assert_eq!(a.len(), n * n, "an n × n matrix");
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        let ljj = if d > 1e-14 { d.sqrt() } else { 0.0 };
        a[j * n + j] = ljj;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = if ljj > 0.0 { s / ljj } else { 0.0 };
        }
        for k in j + 1..n {
            a[j * n + k] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // [[4, 2], [2, 3]] = L Lᵀ with L = [[2, 0], [1, √2]] (by hand).
    #[test]
    fn factors_a_known_matrix() {
        let l = cholesky(&[[4.0, 2.0], [2.0, 3.0]]).unwrap();
        assert_eq!(l, [[2.0, 0.0], [1.0, 2f64.sqrt()]]);
        let r = cholesky_row_major(&[4.0, 2.0, 2.0, 3.0], 2).unwrap();
        assert_eq!(r, vec![2.0, 0.0, 1.0, 2f64.sqrt()]);
        let mut p = [4.0, 2.0, 2.0, 3.0];
        cholesky_psd(&mut p, 2);
        assert_eq!(p, [2.0, 0.0, 1.0, 2f64.sqrt()]);
    }

    #[test]
    fn refuses_indefinite_and_zeroes_singular_columns() {
        assert!(cholesky(&[[1.0, 2.0], [2.0, 1.0]]).is_none());
        assert!(cholesky(&[[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
        assert!(cholesky_row_major(&[1.0, 2.0, 2.0, 1.0], 2).is_none());
        // Rank one: [[1, 1], [1, 1]] = v vᵀ with v = (1, 1); the second pivot is 0.
        let mut p = [1.0, 1.0, 1.0, 1.0];
        cholesky_psd(&mut p, 2);
        assert_eq!(p, [1.0, 0.0, 1.0, 0.0]);
    }
}
