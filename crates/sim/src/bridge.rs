//! The bridge: an Euler–Bernoulli beam of Hermite cubic elements with consistent mass
//! (docs/model.md §1), its modes, Rayleigh damping and static influence lines.
//!
//! DOFs are ordered node by node, `[w₀, θ₀, w₁, θ₁, …]` (deflection down positive, rotation
//! `dw/dx`). Supports are imposed by eliminating their deflection DOF, so a continuous beam is
//! the same model with a longer list of eliminated DOFs; the half-bandwidth stays 3.

use crate::SimError;
use crate::deck::{Deck, LinearSolve};
use crate::error::{DeckParam, Param, SolverParam};
use crate::linalg::{BandedCholesky, SymBanded, generalized_eigen};

/// Longest span accepted, m: beyond it the values are a unit slip, and the stiffness of a
/// span of astronomical length underflows.
pub const MAX_SPAN: f64 = 10_000.0;

/// Largest number of elements accepted: the modal analysis is a dense `O(n³)` eigen-solve.
pub const MAX_ELEMENTS: usize = 200;

/// The line beam's parameters (typed; the scenario's `[bridge]` table is
/// `daf_study::deck::BridgeSection`, which builds this for `model = "beam"`).
///
/// `Default` is the paper's 30 m simply supported T-girder bridge, with the deck mass the paper
/// does not give chosen as 15 000 kg/m (docs/model.md §1, first frequency ≈ 4.4 Hz) and `ζ = 0.02`.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeConfig {
    /// m: length between the end supports (the whole beam for a continuous one).
    pub span: f64,
    /// Number of equal beam elements.
    pub elements: usize,
    /// Pa: Young's modulus `E`.
    pub youngs_modulus: f64,
    /// m⁴: second moment of area `I`.
    pub inertia: f64,
    /// kg/m: mass per unit length `m`.
    pub mass_per_length: f64,
    /// Rayleigh damping ratio `ζ`, fitted at the first two modes.
    pub damping_ratio: f64,
    /// m from the left support: intermediate supports of a continuous beam, each on an element
    /// node. Empty (the default): simply supported.
    pub supports: Vec<f64>,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            span: 30.0,
            elements: 40,
            youngs_modulus: 3.25e10,
            inertia: 2.9,
            mass_per_length: 15_000.0,
            damping_ratio: 0.02,
            supports: Vec::new(),
        }
    }
}

impl BridgeConfig {
    /// Check every value (errors name the [`crate::error::DeckParam`]) and assemble the FE model.
    pub fn build(&self) -> Result<Bridge, SimError> {
        self.validate()?;
        Bridge::assemble(self)
    }

    fn validate(&self) -> Result<(), SimError> {
        positive(DeckParam::Span, self.span)?;
        if self.span > MAX_SPAN {
            return Err(SimError::invalid(
                DeckParam::Span,
                format!("{} m is longer than any bridge (at most {MAX_SPAN} m)", self.span),
            ));
        }
        positive(DeckParam::YoungsModulus, self.youngs_modulus)?;
        positive(DeckParam::Inertia, self.inertia)?;
        positive(DeckParam::MassPerLength, self.mass_per_length)?;
        if self.elements == 0 || self.elements > MAX_ELEMENTS {
            return Err(SimError::invalid(
                DeckParam::Elements,
                format!("must be between 1 and {MAX_ELEMENTS} (got {})", self.elements),
            ));
        }
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err(SimError::invalid(
                DeckParam::DampingRatio,
                format!("must be in [0, 1) (got {})", self.damping_ratio),
            ));
        }
        let h = self.span / self.elements as f64;
        let mut last = 0.0;
        for (k, &s) in self.supports.iter().enumerate() {
            let key = Param::Support(k);
            if !(s.is_finite() && s > last && s < self.span) {
                return Err(SimError::invalid(
                    key.clone(),
                    format!("must increase strictly inside (0, span = {}) (got {s})", self.span),
                ));
            }
            let nodes = s / h;
            if (nodes - nodes.round()).abs() > 1e-9 * self.elements as f64 {
                return Err(SimError::invalid(
                    key,
                    format!("{s} m is not on an element node (element length {h} m)"),
                ));
            }
            last = s;
        }
        Ok(())
    }
}

fn positive(key: DeckParam, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(key, format!("must be positive (got {v})")))
    }
}

pub use crate::deck::ShapeEval;

/// The static deflection at one location under a unit load anywhere: by Maxwell's reciprocity
/// it is the deflection everywhere under a unit load at the location, `u = K⁻¹ N(x_k)`, read
/// with the shape functions. Hermite elements are nodally exact for point loads.
#[derive(Clone, Debug)]
pub struct InfluenceLine {
    u: Vec<f64>,
}

impl InfluenceLine {
    /// m/N: deflection at the location per newton at the point `s` (from [`Bridge::shape`]).
    #[inline]
    pub fn at(&self, s: &ShapeEval) -> f64 {
        s.value(&self.u)
    }
}

/// The assembled FE bridge. Immutable once built, `Send + Sync`: build it once and share it.
#[derive(Clone, Debug)]
pub struct Bridge {
    config: BridgeConfig,
    length: f64,
    h: f64,
    n_el: usize,
    /// Full DOF `2·node + {0, 1}` → free index, or `usize::MAX` when eliminated.
    free: Vec<usize>,
    k: SymBanded,
    m: SymBanded,
    k_factor: BandedCholesky,
    m_factor: BandedCholesky,
    omega: Vec<f64>,
    freq_hz: Vec<f64>,
    /// Mass-normalised mode shapes, `modes[dof * n_free + mode]`.
    modes: Vec<f64>,
    a0: f64,
    a1: f64,
}

impl Bridge {
    fn assemble(cfg: &BridgeConfig) -> Result<Self, SimError> {
        let n_el = cfg.elements;
        let length = cfg.span;
        let h = length / n_el as f64;
        let n_nodes = n_el + 1;
        // Eliminated DOFs: the deflection at each support node.
        let mut fixed = vec![false; 2 * n_nodes];
        fixed[0] = true;
        fixed[2 * n_el] = true;
        for &s in &cfg.supports {
            fixed[2 * (s / h).round() as usize] = true;
        }
        let mut free = vec![usize::MAX; 2 * n_nodes];
        let mut n_free = 0;
        for (d, f) in free.iter_mut().enumerate() {
            if !fixed[d] {
                *f = n_free;
                n_free += 1;
            }
        }
        let ei = cfg.youngs_modulus * cfg.inertia;
        let ke = element_stiffness(ei, h);
        let me = element_mass(cfg.mass_per_length, h);
        let mut k = SymBanded::zeros(n_free, 3);
        let mut m = SymBanded::zeros(n_free, 3);
        for e in 0..n_el {
            let dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
            for a in 0..4 {
                for b in 0..=a {
                    let (fa, fb) = (free[dofs[a]], free[dofs[b]]);
                    if fa != usize::MAX && fb != usize::MAX {
                        k.add(fa, fb, ke[a][b]);
                        m.add(fa, fb, me[a][b]);
                    }
                }
            }
        }
        let k_factor = k.cholesky().map_err(|_| {
            SimError::invalid(DeckParam::Deck, "stiffness matrix is singular (check the supports)")
        })?;
        let m_factor = m
            .cholesky()
            .map_err(|_| SimError::invalid(DeckParam::Deck, "mass matrix is singular"))?;
        let eig = generalized_eigen(&k.to_dense(), &m.to_dense())
            .map_err(|e| SimError::invalid(DeckParam::Deck, e))?;
        let omega: Vec<f64> = eig.values.iter().map(|l| l.max(0.0).sqrt()).collect();
        let freq_hz = omega.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
        let (a0, a1) = if n_free >= 2 {
            rayleigh(cfg.damping_ratio, omega[0], omega[1])
        } else {
            (2.0 * cfg.damping_ratio * omega[0], 0.0)
        };
        Ok(Self {
            config: cfg.clone(),
            length,
            h,
            n_el,
            free,
            k,
            m,
            k_factor,
            m_factor,
            omega,
            freq_hz,
            modes: eig.vectors,
            a0,
            a1,
        })
    }

    /// The configuration it was built from.
    pub fn config(&self) -> &BridgeConfig {
        &self.config
    }

    /// m: length between the end supports.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// m: length of one element.
    pub fn element_length(&self) -> f64 {
        self.h
    }

    /// Number of free DOFs (the order of `K` and `M`).
    pub fn n_dofs(&self) -> usize {
        self.k.order()
    }

    /// Natural frequencies (Hz), ascending, all `n_dofs()` of them.
    pub fn frequencies(&self) -> &[f64] {
        &self.freq_hz
    }

    /// Circular natural frequencies (rad/s), ascending.
    pub fn omegas(&self) -> &[f64] {
        &self.omega
    }

    /// Rayleigh coefficients `(a0, a1)` of `C = a0 M + a1 K`.
    pub fn rayleigh(&self) -> (f64, f64) {
        (self.a0, self.a1)
    }

    /// Damping ratio of mode `i` under the Rayleigh damping: `a0/(2ω) + a1 ω/2`.
    pub fn modal_damping(&self, i: usize) -> f64 {
        Deck::modal_damping(self, i)
    }

    /// The stiffness matrix on the free DOFs.
    pub fn stiffness(&self) -> &SymBanded {
        &self.k
    }

    /// The consistent mass matrix on the free DOFs.
    pub fn mass(&self) -> &SymBanded {
        &self.m
    }

    /// Component `dof` of the mass-normalised mode `mode`.
    #[inline]
    pub fn mode_component(&self, dof: usize, mode: usize) -> f64 {
        self.modes[dof * self.n_dofs() + mode]
    }

    /// Row `dof` of the mode matrix: that DOF's component in every mode.
    #[inline]
    pub(crate) fn mode_row(&self, dof: usize) -> &[f64] {
        let n = self.n_dofs();
        &self.modes[dof * n..(dof + 1) * n]
    }

    /// Value at `x` (m) of the mass-normalised mode `mode`.
    pub fn mode_shape(&self, mode: usize, x: f64) -> f64 {
        let s = self.shape(x);
        (0..s.len).map(|a| s.n[a] * self.mode_component(s.dofs[a], mode)).sum()
    }

    /// Whether a point at `x` (m) is on the deck.
    #[inline]
    pub fn contains(&self, x: f64) -> bool {
        (0.0..=self.length).contains(&x)
    }

    /// Shape-function data at `x` (m), clamped to the deck `[0, length]`: the four Hermite
    /// functions of the element holding `x` (DOFs eliminated by a support left out).
    pub fn shape(&self, x: f64) -> ShapeEval {
        let x = x.clamp(0.0, self.length);
        let e = ((x / self.h) as usize).min(self.n_el - 1);
        let (n, dn) = hermite(self.h, (x - e as f64 * self.h) / self.h);
        let mut s = ShapeEval::default();
        for a in 0..4 {
            let f = self.free[2 * e + a];
            if f != usize::MAX {
                s.push(f, n[a], dn[a]);
            }
        }
        s
    }

    /// The static influence line of the deflection at `x` (m).
    pub fn influence_line(&self, x: f64) -> InfluenceLine {
        let mut u = vec![0.0; self.n_dofs()];
        self.shape(x).scatter(1.0, &mut u);
        self.k_factor.solve_in_place(&mut u);
        InfluenceLine { u }
    }

    /// Static nodal displacements under point loads `(x m, P N)` (loads off the deck ignored).
    pub fn static_solution(&self, loads: &[(f64, f64)]) -> Vec<f64> {
        let mut u = vec![0.0; self.n_dofs()];
        for &(x, p) in loads {
            if self.contains(x) {
                self.shape(x).scatter(p, &mut u);
            }
        }
        self.k_factor.solve_in_place(&mut u);
        u
    }

    /// m: static deflection at `x` under point loads `(x m, P N)`.
    pub fn static_deflection(&self, x: f64, loads: &[(f64, f64)]) -> f64 {
        self.shape(x).value(&self.static_solution(loads))
    }
}

impl LinearSolve for BandedCholesky {
    fn solve_in_place(&self, x: &mut [f64]) {
        BandedCholesky::solve_in_place(self, x)
    }
}

impl Deck for Bridge {
    fn length(&self) -> f64 {
        self.length
    }
    fn shape_at(&self, x: f64, _y: f64) -> ShapeEval {
        self.shape(x)
    }
    fn element_at(&self, x: f64) -> (usize, f64, f64) {
        let x = x.clamp(0.0, self.length);
        let e = ((x / self.h) as usize).min(self.n_el - 1);
        (e, e as f64 * self.h, self.h)
    }
    fn n_dofs(&self) -> usize {
        self.k.order()
    }
    fn n_modes(&self) -> usize {
        self.k.order()
    }
    fn omegas(&self) -> &[f64] {
        &self.omega
    }
    fn frequencies(&self) -> &[f64] {
        &self.freq_hz
    }
    fn mode_row(&self, dof: usize) -> &[f64] {
        Bridge::mode_row(self, dof)
    }
    fn rayleigh(&self) -> (f64, f64) {
        (self.a0, self.a1)
    }
    fn solve_stiffness(&self, x: &mut [f64]) {
        self.k_factor.solve_in_place(x)
    }
    fn solve_mass(&self, x: &mut [f64]) {
        self.m_factor.solve_in_place(x)
    }
    fn mul_mass_stiffness(&self, y_m: &[f64], y_k: &[f64], out: &mut [f64]) {
        SymBanded::mul_vec_pair(&self.m, y_m, &self.k, y_k, out)
    }
    fn effective(&self, c_k: f64, c_m: f64) -> Result<Box<dyn LinearSolve>, SimError> {
        let k_hat = SymBanded::combine(c_k, &self.k, c_m, &self.m);
        let f = k_hat.cholesky().map_err(|_| {
            SimError::invalid(SolverParam::Dt, "effective stiffness is not positive")
        })?;
        Ok(Box::new(f))
    }
}

/// Hermite cubics on an element of length `h` at `xi = (x − x_i)/h`: values and `d/dx` of
/// `[w_i, θ_i, w_j, θ_j]`.
pub(crate) fn hermite(h: f64, xi: f64) -> ([f64; 4], [f64; 4]) {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let n =
        [1.0 - 3.0 * x2 + 2.0 * x3, h * (xi - 2.0 * x2 + x3), 3.0 * x2 - 2.0 * x3, h * (x3 - x2)];
    let dn = [
        (6.0 * x2 - 6.0 * xi) / h,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / h,
        3.0 * x2 - 2.0 * xi,
    ];
    (n, dn)
}

/// `(a0, a1)` giving damping ratio `zeta` at `w1` and `w2` (rad/s).
pub fn rayleigh(zeta: f64, w1: f64, w2: f64) -> (f64, f64) {
    (2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2))
}

/// Hermite beam element stiffness, DOFs `[w_i, θ_i, w_j, θ_j]`.
pub(crate) fn element_stiffness(ei: f64, h: f64) -> [[f64; 4]; 4] {
    let c = ei / (h * h * h);
    let (h2, h1) = (h * h, h);
    [
        [12.0 * c, 6.0 * h1 * c, -12.0 * c, 6.0 * h1 * c],
        [6.0 * h1 * c, 4.0 * h2 * c, -6.0 * h1 * c, 2.0 * h2 * c],
        [-12.0 * c, -6.0 * h1 * c, 12.0 * c, -6.0 * h1 * c],
        [6.0 * h1 * c, 2.0 * h2 * c, -6.0 * h1 * c, 4.0 * h2 * c],
    ]
}

/// Consistent mass of the Hermite beam element.
pub(crate) fn element_mass(m: f64, h: f64) -> [[f64; 4]; 4] {
    let c = m * h / 420.0;
    let h2 = h * h;
    [
        [156.0 * c, 22.0 * h * c, 54.0 * c, -13.0 * h * c],
        [22.0 * h * c, 4.0 * h2 * c, 13.0 * h * c, -3.0 * h2 * c],
        [54.0 * c, 13.0 * h * c, 156.0 * c, -22.0 * h * c],
        [-13.0 * h * c, -3.0 * h2 * c, -22.0 * h * c, 4.0 * h2 * c],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_first_frequency_is_the_documented_4_4_hz() {
        // docs/model.md: the deck mass 15 000 kg/m was chosen to give f1 ≈ 4.4 Hz; the analytic value
        // (π/2L²)√(EI/m) is 4.3749 Hz and 40 Hermite elements agree to better than 1e-6.
        let b = BridgeConfig::default().build().unwrap();
        let exact = std::f64::consts::PI / (2.0 * 900.0) * (3.25e10 * 2.9 / 15_000.0f64).sqrt();
        assert!((b.frequencies()[0] / exact - 1.0).abs() < 1e-6);
        assert!((exact - 4.3749).abs() < 1e-4);
    }

    #[test]
    fn invalid_values_name_their_parameter() {
        let param = |b: BridgeConfig| b.build().unwrap_err().param().cloned();
        let bad = BridgeConfig { span: 0.0, ..Default::default() };
        assert_eq!(param(bad), Some(Param::Deck(DeckParam::Span)));
        let bad = BridgeConfig { supports: vec![10.3], ..Default::default() };
        assert_eq!(param(bad), Some(Param::Support(0)));
        let bad = BridgeConfig { elements: 0, ..Default::default() };
        assert_eq!(param(bad), Some(Param::Deck(DeckParam::Elements)));
        let bad = BridgeConfig { damping_ratio: -0.1, ..Default::default() };
        let e = bad.build().unwrap_err().to_string();
        assert!(e.starts_with("invalid damping ratio: must be in [0, 1)"), "{e}");
    }

    #[test]
    fn rayleigh_damping_hits_zeta_at_the_first_two_modes() {
        let b = BridgeConfig::default().build().unwrap();
        assert!((b.modal_damping(0) - 0.02).abs() < 1e-12);
        assert!((b.modal_damping(1) - 0.02).abs() < 1e-12);
        assert!(b.modal_damping(5) > 0.02);
    }
}
