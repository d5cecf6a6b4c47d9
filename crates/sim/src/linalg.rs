//! The small banded and dense linear algebra of the line beam (the grillage's sparse algebra is
//! in [`crate::sparse`], on faer):
//!
//! - [`SymBanded`]: a symmetric banded matrix (lower band stored), its matrix–vector product and
//!   an in-place Cholesky factorisation with forward/back substitution. The FE beam with Hermite
//!   elements has half-bandwidth 3, so a factorisation is `O(n)` and a solve about `8 n` flops.
//! - [`DenseSym`] and [`generalized_eigen`]: the generalised symmetric eigenproblem
//!   `K φ = λ M φ` for the modal analysis (≤ ~200 DOF), by Cholesky reduction of `M` to a standard
//!   problem and cyclic Jacobi rotations. Jacobi is slower than Householder + QL but simple, and
//!   accurate to round-off in every eigenvalue, small or large, which the modal tests rely on.

// Index loops over several parallel arrays (DOFs, modes, probes) read as the formulas do.
#![allow(clippy::needless_range_loop)]

/// A symmetric `n × n` matrix with half-bandwidth `b`: `a(i, j) = 0` when `|i − j| > b`.
///
/// Only the lower band is stored, row by row: entry `(i, j)`, `i − b ≤ j ≤ i`, at
/// `data[i * (b + 1) + (i − j)]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBanded {
    n: usize,
    b: usize,
    data: Vec<f64>,
}

impl SymBanded {
    /// A zero matrix of order `n` and half-bandwidth `b`.
    pub fn zeros(n: usize, b: usize) -> Self {
        Self { n, b, data: vec![0.0; n * (b + 1)] }
    }

    /// Order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Half-bandwidth.
    pub fn bandwidth(&self) -> usize {
        self.b
    }

    /// Entry `(i, j)` (either triangle); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.b { 0.0 } else { self.data[i * (self.b + 1) + (i - j)] }
    }

    /// Add `v` to entry `(i, j)` (and, by symmetry, `(j, i)`).
    ///
    /// # Panics
    /// When `(i, j)` lies outside the band.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(i - j <= self.b, "entry ({i}, {j}) outside the band {}", self.b);
        self.data[i * (self.b + 1) + (i - j)] += v;
    }

    /// `α A + β B` for two matrices of the same shape.
    pub fn combine(alpha: f64, a: &SymBanded, beta: f64, b: &SymBanded) -> SymBanded {
        assert_eq!((a.n, a.b), (b.n, b.b), "matrices of different shapes");
        let data = a.data.iter().zip(&b.data).map(|(x, y)| alpha * x + beta * y).collect();
        SymBanded { n: a.n, b: a.b, data }
    }

    /// `y = A x`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        debug_assert!(x.len() == n && y.len() == n);
        y.fill(0.0);
        for i in 0..n {
            let row = &self.data[i * (b + 1)..(i + 1) * (b + 1)];
            let j0 = i.saturating_sub(b);
            // Diagonal, then each off-diagonal entry contributes to rows i and j.
            let mut acc = row[0] * x[i];
            for j in j0..i {
                let a = row[i - j];
                acc += a * x[j];
                y[j] += a * x[i];
            }
            y[i] += acc;
        }
    }

    /// `y = A x + B z` for two matrices of the same shape, in one sweep (the Newmark history
    /// term `M y₁ + K y₂` of every time step).
    pub fn mul_vec_pair(a: &SymBanded, x: &[f64], b: &SymBanded, z: &[f64], y: &mut [f64]) {
        assert_eq!((a.n, a.b), (b.n, b.b), "matrices of different shapes");
        let (n, w) = (a.n, a.b + 1);
        assert!(x.len() == n && z.len() == n && y.len() == n, "vectors of the wrong length");
        y.fill(0.0);
        for i in 0..n {
            let ra = &a.data[i * w..(i + 1) * w];
            let rb = &b.data[i * w..(i + 1) * w];
            let mut acc = ra[0] * x[i] + rb[0] * z[i];
            for j in i.saturating_sub(a.b)..i {
                let (ea, eb) = (ra[i - j], rb[i - j]);
                acc += ea * x[j] + eb * z[j];
                y[j] += ea * x[i] + eb * z[i];
            }
            y[i] += acc;
        }
    }

    /// A dense copy (for the eigen-solver and tests).
    pub fn to_dense(&self) -> DenseSym {
        let mut d = DenseSym::zeros(self.n);
        for i in 0..self.n {
            for j in i.saturating_sub(self.b)..=i {
                d.set(i, j, self.get(i, j));
            }
        }
        d
    }

    /// The Cholesky factor `L` (`A = L Lᵀ`), same band. Errors when `A` is not positive definite,
    /// giving the pivot row.
    pub fn cholesky(&self) -> Result<BandedCholesky, usize> {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        let mut l = self.data.clone();
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            for j in j0..=i {
                // s = a(i,j) − Σ_k l(i,k) l(j,k) over the band shared by rows i and j.
                let mut s = l[i * w + (i - j)];
                for k in j0..j {
                    s -= l[i * w + (i - k)] * l[j * w + (j - k)];
                }
                if i == j {
                    if s <= 0.0 || !s.is_finite() {
                        return Err(i);
                    }
                    l[i * w] = s.sqrt();
                } else {
                    l[i * w + (i - j)] = s / l[j * w];
                }
            }
        }
        // Keep the inverted diagonal: the solves multiply instead of dividing.
        for i in 0..n {
            l[i * w] = 1.0 / l[i * w];
        }
        Ok(BandedCholesky { n, b, l })
    }
}

/// The Cholesky factor of a [`SymBanded`] matrix (stored with its diagonal inverted); solves
/// `A x = y` in place.
#[derive(Clone, Debug)]
pub struct BandedCholesky {
    n: usize,
    b: usize,
    l: Vec<f64>,
}

impl BandedCholesky {
    /// Order of the factored matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Overwrite `x` (holding `y`) with the solution of `A x = y`.
    ///
    /// The substitutions are latency-bound (each unknown waits for the previous one), so the
    /// diagonal is stored inverted (no division in the chain) and the beam's bandwidth 3 has
    /// an unrolled path: this solve runs once per coupling pass in the time loop.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        assert_eq!(x.len(), n, "right-hand side of the wrong length");
        let l = &self.l[..n * w];
        if b == 3 && n >= 3 {
            // L z = y
            x[0] *= l[0];
            x[1] = (x[1] - l[w + 1] * x[0]) * l[w];
            x[2] = (x[2] - l[2 * w + 1] * x[1] - l[2 * w + 2] * x[0]) * l[2 * w];
            for (i, row) in l.chunks_exact(4).enumerate().skip(3) {
                x[i] = (x[i] - row[1] * x[i - 1] - row[2] * x[i - 2] - row[3] * x[i - 3]) * row[0];
            }
            // Lᵀ x = z, column-oriented so the stored rows are read contiguously.
            for (i, row) in l.chunks_exact(4).enumerate().skip(3).rev() {
                let xi = x[i] * row[0];
                x[i] = xi;
                x[i - 1] -= row[1] * xi;
                x[i - 2] -= row[2] * xi;
                x[i - 3] -= row[3] * xi;
            }
            for i in (0..3).rev() {
                let xi = x[i] * l[i * w];
                x[i] = xi;
                for k in 0..i {
                    x[k] -= l[i * w + (i - k)] * xi;
                }
            }
            return;
        }
        for i in 0..n {
            let mut s = x[i];
            for k in i.saturating_sub(b)..i {
                s -= l[i * w + (i - k)] * x[k];
            }
            x[i] = s * l[i * w];
        }
        for i in (0..n).rev() {
            let xi = x[i] * l[i * w];
            x[i] = xi;
            for k in i.saturating_sub(b)..i {
                x[k] -= l[i * w + (i - k)] * xi;
            }
        }
    }
}

impl BandedCholesky {
    /// `y = L x` with the factor `L` (`A = L Lᵀ`): with [`BandedCholesky::mul_lt`] and
    /// [`BandedCholesky::solve_lt_in_place`], what the reduction of `K φ = λ M φ` to a
    /// standard symmetric problem needs.
    pub fn mul_l(&self, x: &[f64], y: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for i in 0..n {
            let mut s = x[i] / self.l[i * w];
            for k in i.saturating_sub(b)..i {
                s += self.l[i * w + (i - k)] * x[k];
            }
            y[i] = s;
        }
    }

    /// `y = Lᵀ x`.
    pub fn mul_lt(&self, x: &[f64], y: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for j in 0..n {
            y[j] = x[j] / self.l[j * w];
        }
        for i in 0..n {
            for k in i.saturating_sub(b)..i {
                y[k] += self.l[i * w + (i - k)] * x[i];
            }
        }
    }

    /// Overwrite `x` with `L⁻ᵀ x`.
    pub fn solve_lt_in_place(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.b);
        let w = b + 1;
        for i in (0..n).rev() {
            let xi = x[i] * self.l[i * w];
            x[i] = xi;
            for k in i.saturating_sub(b)..i {
                x[k] -= self.l[i * w + (i - k)] * xi;
            }
        }
    }
}

/// A dense square matrix, row-major (used symmetric).
#[derive(Clone, Debug, PartialEq)]
pub struct DenseSym {
    n: usize,
    a: Vec<f64>,
}

impl DenseSym {
    /// A zero matrix of order `n`.
    pub fn zeros(n: usize) -> Self {
        Self { n, a: vec![0.0; n * n] }
    }

    /// Order.
    pub fn order(&self) -> usize {
        self.n
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n + j]
    }

    /// Set entries `(i, j)` and `(j, i)` to `v`.
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.a[i * self.n + j] = v;
        self.a[j * self.n + i] = v;
    }
}

/// Eigenpairs of `K φ = λ M φ`, `K` symmetric, `M` symmetric positive definite.
#[derive(Clone, Debug)]
pub struct Eigen {
    /// Eigenvalues, ascending.
    pub values: Vec<f64>,
    /// Eigenvectors, `M`-orthonormal (`φᵢᵀ M φⱼ = δᵢⱼ`): vector `k` is
    /// `vectors[i * n + k]`, `i = 0..n` (row `i` holds component `i` of every vector).
    pub vectors: Vec<f64>,
}

/// Solve `K φ = λ M φ`. Errors when `M` is not positive definite or the Jacobi iteration does
/// not converge.
///
/// With `M = L Lᵀ`, `A = L⁻¹ K L⁻ᵀ` is symmetric with the same eigenvalues, and `φ = L⁻ᵀ y`
/// for its eigenvectors `y`, which comes out `M`-orthonormal when `y` is orthonormal.
pub fn generalized_eigen(k: &DenseSym, m: &DenseSym) -> Result<Eigen, &'static str> {
    let n = k.n;
    assert_eq!(m.n, n, "K and M of different orders");
    let l = daf_num::cholesky_row_major(&m.a, m.n).ok_or("mass matrix is not positive definite")?;
    // A = L⁻¹ K L⁻ᵀ: first B = L⁻¹ K (forward substitution per column), then A = L⁻¹ Bᵀ.
    let mut b = k.a.clone();
    forward_columns(&l, n, &mut b);
    let mut bt = transpose(&b, n);
    forward_columns(&l, n, &mut bt);
    let mut a = bt;
    symmetrize(&mut a, n);
    let (values, y) = jacobi_eigen(&mut a, n)?;
    // φ = L⁻ᵀ y, column by column.
    let mut phi = y;
    back_columns_transposed(&l, n, &mut phi);
    // Sort ascending, columns with them.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let sorted_values = order.iter().map(|&i| values[i]).collect();
    let mut vectors = vec![0.0; n * n];
    for (new, &old) in order.iter().enumerate() {
        for i in 0..n {
            vectors[i * n + new] = phi[i * n + old];
        }
    }
    Ok(Eigen { values: sorted_values, vectors })
}

/// Replace every column `x` of the row-major `n × n` matrix `x` by `L⁻¹ x`.
fn forward_columns(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        for k in 0..i {
            let lik = l[i * n + k];
            if lik != 0.0 {
                for c in 0..n {
                    x[i * n + c] -= lik * x[k * n + c];
                }
            }
        }
        let d = l[i * n + i];
        for c in 0..n {
            x[i * n + c] /= d;
        }
    }
}

/// Replace every column `x` of `x` by `L⁻ᵀ x`.
fn back_columns_transposed(l: &[f64], n: usize, x: &mut [f64]) {
    for i in (0..n).rev() {
        for k in i + 1..n {
            let lki = l[k * n + i];
            if lki != 0.0 {
                for c in 0..n {
                    x[i * n + c] -= lki * x[k * n + c];
                }
            }
        }
        let d = l[i * n + i];
        for c in 0..n {
            x[i * n + c] /= d;
        }
    }
}

fn transpose(a: &[f64], n: usize) -> Vec<f64> {
    let mut t = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = a[i * n + j];
        }
    }
    t
}

/// Average the two triangles: removes the round-off asymmetry of the reduction.
fn symmetrize(a: &mut [f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            let v = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = v;
            a[j * n + i] = v;
        }
    }
}

/// Cyclic Jacobi on the symmetric row-major `a` (destroyed): eigenvalues (unsorted) and the
/// orthonormal eigenvectors as columns of a row-major matrix. Errors when 100 sweeps leave an
/// entry to rotate (a symmetric matrix converges quadratically in well under 20; non-finite
/// entries never do).
fn jacobi_eigen(a: &mut [f64], n: usize) -> Result<(Vec<f64>, Vec<f64>), &'static str> {
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    // Rotate while an off-diagonal entry is large against its diagonal pair (a relative rule, so
    // the smallest eigenvalues converge as well as the largest, whose scale is 1e8 times theirs
    // in an FE beam). Stop after a sweep without rotation.
    let mut converged = false;
    for _sweep in 0..100 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                let (app, aqq) = (a[p * n + p], a[q * n + q]);
                if apq.abs() <= f64::EPSILON * (app * aqq).abs().sqrt() || apq == 0.0 {
                    continue;
                }
                rotated = true;
                // Rotation angle that zeroes a(p,q), the smaller root for stability.
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let akp = a[k * n + p];
                    let akq = a[k * n + q];
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let apk = a[p * n + k];
                    let aqk = a[q * n + k];
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let vkp = v[k * n + p];
                    let vkq = v[k * n + q];
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(
            "the eigen-solver did not converge in 100 Jacobi sweeps (non-finite or absurd \
                    matrix entries?)",
        );
    }
    let values = (0..n).map(|i| a[i * n + i]).collect();
    Ok((values, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tridiagonal matrix 2, −1 (second difference): eigenvalues `2 − 2 cos(kπ/(n+1))`.
    fn second_difference(n: usize) -> SymBanded {
        let mut a = SymBanded::zeros(n, 1);
        for i in 0..n {
            a.add(i, i, 2.0);
            if i > 0 {
                a.add(i, i - 1, -1.0);
            }
        }
        a
    }

    #[test]
    fn banded_cholesky_solves_the_second_difference() {
        // A x = e with x known in closed form: x_i = (i+1)(n−i)/2 for the unit load vector.
        let n = 9;
        let a = second_difference(n);
        let f = a.cholesky().unwrap();
        let mut x = vec![1.0; n];
        f.solve_in_place(&mut x);
        for (i, xi) in x.iter().enumerate() {
            let exact = (i + 1) as f64 * (n - i) as f64 / 2.0;
            assert!((xi - exact).abs() < 1e-12 * exact, "x[{i}] = {xi}, exact {exact}");
        }
    }

    #[test]
    fn banded_mul_and_solve_round_trip_on_a_wider_band() {
        // A random-ish SPD matrix of bandwidth 3 (diagonally dominant): solve(A x) = x.
        let n = 12;
        let mut a = SymBanded::zeros(n, 3);
        for i in 0..n {
            a.add(i, i, 10.0 + i as f64);
            for d in 1..=3.min(i) {
                a.add(i, i - d, ((i * 7 + d * 3) % 5) as f64 * 0.4 - 0.8);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut y = vec![0.0; n];
        a.mul_vec(&x, &mut y);
        // Check mul_vec against the dense product.
        let d = a.to_dense();
        for (i, yi) in y.iter().enumerate() {
            let dense: f64 = (0..n).map(|j| d.get(i, j) * x[j]).sum();
            assert!((yi - dense).abs() < 1e-13);
        }
        // The fused pair product equals two products added.
        let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.91).cos()).collect();
        let mut y2 = vec![0.0; n];
        let mut pair = vec![0.0; n];
        a.mul_vec(&z, &mut y2);
        let a2 = SymBanded::combine(2.0, &a, 0.0, &a);
        SymBanded::mul_vec_pair(&a, &x, &a2, &z, &mut pair);
        for i in 0..n {
            assert!((pair[i] - (y[i] + 2.0 * y2[i])).abs() < 1e-12);
        }
        a.cholesky().unwrap().solve_in_place(&mut y);
        for i in 0..n {
            assert!((y[i] - x[i]).abs() < 1e-13, "{} vs {}", y[i], x[i]);
        }
    }

    #[test]
    fn cholesky_rejects_an_indefinite_matrix() {
        let mut a = SymBanded::zeros(2, 1);
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        a.add(1, 0, 2.0);
        assert_eq!(a.cholesky().unwrap_err(), 1);
    }

    #[test]
    fn jacobi_matches_the_second_difference_spectrum() {
        let n = 20;
        let k = second_difference(n).to_dense();
        let mut m = DenseSym::zeros(n);
        for i in 0..n {
            m.set(i, i, 1.0);
        }
        let e = generalized_eigen(&k, &m).unwrap();
        for (j, lam) in e.values.iter().enumerate() {
            let exact = 2.0 - 2.0 * ((j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((lam - exact).abs() < 1e-13, "λ{j} = {lam}, exact {exact}");
        }
    }

    #[test]
    fn a_non_finite_matrix_is_an_error_not_a_silent_result() {
        let mut k = DenseSym::zeros(3);
        let mut m = DenseSym::zeros(3);
        for i in 0..3 {
            k.set(i, i, 2.0);
            m.set(i, i, 1.0);
        }
        k.set(0, 1, f64::NAN);
        k.set(1, 0, f64::NAN);
        assert!(generalized_eigen(&k, &m).is_err());
    }

    #[test]
    fn generalized_eigenvectors_are_mass_orthonormal() {
        // K = second difference, M = diag(1..n): check K φ = λ M φ and φᵀ M φ = I.
        let n = 8;
        let k = second_difference(n).to_dense();
        let mut m = DenseSym::zeros(n);
        for i in 0..n {
            m.set(i, i, 1.0 + i as f64);
        }
        let e = generalized_eigen(&k, &m).unwrap();
        for a in 0..n {
            for i in 0..n {
                let kphi: f64 = (0..n).map(|j| k.get(i, j) * e.vectors[j * n + a]).sum();
                let mphi = m.get(i, i) * e.vectors[i * n + a];
                assert!((kphi - e.values[a] * mphi).abs() < 1e-12);
            }
            for b in 0..n {
                let p: f64 =
                    (0..n).map(|i| e.vectors[i * n + a] * m.get(i, i) * e.vectors[i * n + b]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-12);
            }
        }
    }
}
