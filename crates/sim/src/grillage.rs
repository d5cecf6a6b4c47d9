//! The grillage deck (Hambly, *Bridge Deck Behaviour*, ch. 3): `n` longitudinal girders joined
//! by transverse members at every node line, with optional diaphragms.
//!
//! - Girder `j = 1 … n` lies at `y_j = (j − (n+1)/2) s` across the deck (`y` from the
//!   centreline), split into `elements` equal elements along the span.
//! - Each node has three DOFs, all kinematic: `w` (down), `θx = ∂w/∂y` (the girder's twist, the
//!   transverse member's bending slope) and `θy = ∂w/∂x` (the girder's bending slope, the
//!   transverse member's twist). Using slopes rather than right-hand rotations keeps one sign
//!   convention for every member: bending is Hermite on `(w, slope along the member)`, torsion
//!   linear on the slope across it (`G = E / (2 (1 + ν))`).
//! - Transverse members at node line `e` carry the slab of tributary length `b` (`h`, or
//!   `h/2` at the supports): `I = b t³/12`, `J = b t³/6` (Hambly's slab convention), plus a
//!   diaphragm's own `I` and `J` where there is one.
//! - Mass: each girder `m/n` per metre, consistent in bending, and a polar mass per metre `I_p`
//!   consistent in torsion; transverse members are massless.
//! - Supports: `w = 0` at both ends of every girder. With two or more girders the transverse
//!   members restrain the twist there; a single girder has its twist held at the supports
//!   (otherwise it turns as a mechanism).
//!
//! **Interpolation at a point** (used both for the deck's displacement under a wheel and for
//! the distribution of the wheel's force, so the coupling is consistent by virtual work). On
//! element `e` along `x` (`ξ = (x − x_e)/h`), each girder line carries the Hermite deflection
//! `w_j(x)` of its bending DOFs and the linear twist `θx_j(x)` of its torsion DOFs. Between
//! girders `j` and `j+1` (`η = (y − y_j)/s`), `w(x, y) = H1(η) w_j(x) + s H2(η) θx_j(x) +
//! H3(η) w_{j+1}(x) + s H4(η) θx_{j+1}(x)` with the transverse Hermite cubics `H`. On a girder
//! line this is the girder's Hermite shape; on a node line, the transverse member's. Beyond the
//! outer girders (the cantilevers) the section turns rigidly with the outer girder:
//! `w = w_j(x) + (y − y_j) θx_j(x)`.

// Index loops over several parallel arrays (DOFs, modes, probes) read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::SimError;
use crate::bridge::{element_mass, element_stiffness, hermite, rayleigh};
use crate::deck::{Deck, LinearSolve, ShapeEval};
use crate::error::{DeckParam, Param, SolverParam};
use crate::linalg::{BandedCholesky, SymBanded};
use crate::sparse::{SparseBuilder, SparseCholesky, SparseSym, lowest_modes};

/// Largest grillage accepted (girders × elements): beyond it the modal analysis and the
/// memory of the time loop grow past a study's budget.
pub const MAX_CELLS: usize = 20_000;

/// The grillage as typed parameters (SI units). `Default` is the paper's deck: five T-girders
/// 2.3 m apart (11.5 m wide), 30 m span, the section's `I = 2.9 m⁴` shared by the girders,
/// `E = 3.25e10 Pa`, 15 000 kg/m; the values the paper does not give are project choices
/// (docs/bridge.md).
#[derive(Clone, Debug, PartialEq)]
pub struct GrillageParams {
    /// m: span between the end supports.
    pub span: f64,
    /// Elements along each girder.
    pub elements: usize,
    /// Number of girders `n ≥ 1`.
    pub girders: usize,
    /// m: distance between neighbouring girders.
    pub girder_spacing: f64,
    /// m: deck width (wheels farther than half of it from the centreline are off the deck).
    pub width: f64,
    /// Pa: Young's modulus.
    pub youngs_modulus: f64,
    /// Poisson's ratio `ν` (`G = E / (2 (1 + ν))`).
    pub poisson_ratio: f64,
    /// m⁴: bending inertia of each girder.
    pub girder_inertia: f64,
    /// m⁴: St Venant torsion constant of each girder.
    pub girder_torsion: f64,
    /// kg/m: mass per metre of the whole section (shared equally by the girders).
    pub mass_per_length: f64,
    /// kg·m²/m: polar mass per metre of each girder; `None`: `(m/n) s² / 12`.
    pub girder_polar_mass: Option<f64>,
    /// m: slab thickness `t` of the transverse members.
    pub slab_thickness: f64,
    /// m⁴/m: transverse bending inertia per metre of span; `None`: `t³/12`.
    pub transverse_inertia: Option<f64>,
    /// m⁴/m: transverse torsion constant per metre of span; `None`: `t³/6`.
    pub transverse_torsion: Option<f64>,
    /// Fractions of the span where diaphragms stand (each on the nearest node line).
    pub diaphragms: Vec<f64>,
    /// m⁴: bending inertia of a diaphragm.
    pub diaphragm_inertia: f64,
    /// m⁴: torsion constant of a diaphragm.
    pub diaphragm_torsion: f64,
    /// Rayleigh damping ratio, fitted at the two lowest modes.
    pub damping_ratio: f64,
    /// Number of lowest modes to compute (at least 2).
    pub modes: usize,
}

impl Default for GrillageParams {
    fn default() -> Self {
        Self {
            span: 30.0,
            elements: 40,
            girders: 5,
            girder_spacing: 2.3,
            width: 11.5,
            youngs_modulus: 3.25e10,
            poisson_ratio: 0.2,
            girder_inertia: 2.9 / 5.0,
            girder_torsion: 0.012,
            mass_per_length: 15_000.0,
            girder_polar_mass: None,
            slab_thickness: 0.2,
            transverse_inertia: None,
            transverse_torsion: None,
            diaphragms: vec![0.0, 0.5, 1.0],
            diaphragm_inertia: 0.06,
            diaphragm_torsion: 0.006,
            damping_ratio: 0.02,
            modes: 40,
        }
    }
}

fn positive(key: DeckParam, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(key, format!("must be positive (got {v})")))
    }
}

fn non_negative(key: DeckParam, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(key, format!("must be zero or positive (got {v})")))
    }
}

impl GrillageParams {
    /// Check every value (errors name the [`crate::error::DeckParam`]).
    pub fn validate(&self) -> Result<(), SimError> {
        positive(DeckParam::Span, self.span)?;
        if self.span > crate::bridge::MAX_SPAN {
            return Err(SimError::invalid(
                DeckParam::Span,
                format!(
                    "{} m is longer than any bridge (at most {} m)",
                    self.span,
                    crate::bridge::MAX_SPAN
                ),
            ));
        }
        positive(DeckParam::YoungsModulus, self.youngs_modulus)?;
        positive(DeckParam::GirderInertia, self.girder_inertia)?;
        non_negative(DeckParam::GirderTorsion, self.girder_torsion)?;
        positive(DeckParam::MassPerLength, self.mass_per_length)?;
        positive(DeckParam::SlabThickness, self.slab_thickness)?;
        non_negative(DeckParam::DiaphragmInertia, self.diaphragm_inertia)?;
        non_negative(DeckParam::DiaphragmTorsion, self.diaphragm_torsion)?;
        if let Some(v) = self.girder_polar_mass {
            positive(DeckParam::GirderPolarMass, v)?;
        }
        if let Some(v) = self.transverse_inertia {
            non_negative(DeckParam::TransverseInertia, v)?;
        }
        if let Some(v) = self.transverse_torsion {
            non_negative(DeckParam::TransverseTorsion, v)?;
        }
        if !(self.poisson_ratio.is_finite() && (-1.0..0.5).contains(&self.poisson_ratio)) {
            return Err(SimError::invalid(
                DeckParam::PoissonRatio,
                format!("must be in (-1, 0.5) (got {})", self.poisson_ratio),
            ));
        }
        if self.girders == 0 {
            return Err(SimError::invalid(DeckParam::Girders, "must be at least 1 (got 0)"));
        }
        if self.girders > 1 {
            positive(DeckParam::GirderSpacing, self.girder_spacing)?;
        }
        // After the spacing: the width's default is girders × spacing.
        positive(DeckParam::Width, self.width)?;
        if self.elements < 2 || self.elements * self.girders > MAX_CELLS {
            return Err(SimError::invalid(
                DeckParam::Elements,
                format!(
                    "must be at least 2, with girders × elements at most {MAX_CELLS} (got {} × {})",
                    self.girders, self.elements
                ),
            ));
        }
        let outer = 0.5 * (self.girders - 1) as f64 * self.girder_spacing;
        if self.width < 2.0 * outer {
            return Err(SimError::invalid(
                DeckParam::Width,
                format!("{} m is narrower than the outer girders' {} m", self.width, 2.0 * outer),
            ));
        }
        for (k, &f) in self.diaphragms.iter().enumerate() {
            if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
                return Err(SimError::invalid(
                    Param::Diaphragm(k),
                    format!("must be a fraction of the span in [0, 1] (got {f})"),
                ));
            }
        }
        if !(self.damping_ratio.is_finite() && (0.0..1.0).contains(&self.damping_ratio)) {
            return Err(SimError::invalid(
                DeckParam::DampingRatio,
                format!("must be in [0, 1) (got {})", self.damping_ratio),
            ));
        }
        if self.modes < 2 {
            return Err(SimError::invalid(SolverParam::Modes, "must be at least 2"));
        }
        Ok(())
    }

    /// Shear modulus `E / (2 (1 + ν))`, Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// kg·m²/m: the polar mass per metre of one girder.
    pub fn polar_mass(&self) -> f64 {
        self.girder_polar_mass.unwrap_or_else(|| {
            let mg = self.mass_per_length / self.girders as f64;
            mg * self.girder_spacing * self.girder_spacing / 12.0
        })
    }

    /// Check and assemble.
    pub fn build(&self) -> Result<Grillage, SimError> {
        self.validate()?;
        Grillage::assemble(self)
    }
}

/// The sparse `K⁻¹` of the deck, as a solve.
impl LinearSolve for SparseCholesky {
    fn solve_in_place(&self, x: &mut [f64]) {
        SparseCholesky::solve_in_place(self, x)
    }
}

/// The assembled grillage: immutable, `Send + Sync`; build it once per study.
#[derive(Debug)]
pub struct Grillage {
    params: GrillageParams,
    h: f64,
    n_nodes: usize,
    girder_y: Vec<f64>,
    /// Full DOF `3 (j n_nodes + e) + c` → free index, or `usize::MAX` when fixed.
    free: Vec<usize>,
    k: SparseSym,
    m: SymBanded,
    k_factor: SparseCholesky,
    m_factor: BandedCholesky,
    omega: Vec<f64>,
    freq_hz: Vec<f64>,
    /// `modes[dof * n_modes + mode]`, mass-normalised.
    modes: Vec<f64>,
    n_modes: usize,
    a0: f64,
    a1: f64,
}

/// DOF components of a node.
const W: usize = 0;
const TX: usize = 1;
const TY: usize = 2;

impl Grillage {
    fn assemble(p: &GrillageParams) -> Result<Self, SimError> {
        let (n_g, n_el) = (p.girders, p.elements);
        let n_nodes = n_el + 1;
        let h = p.span / n_el as f64;
        let s = p.girder_spacing;
        let girder_y: Vec<f64> =
            (0..n_g).map(|j| (j as f64 - 0.5 * (n_g - 1) as f64) * s).collect();
        let full = |j: usize, e: usize, c: usize| 3 * (j * n_nodes + e) + c;
        let mut fixed = vec![false; 3 * n_g * n_nodes];
        for j in 0..n_g {
            for e in [0, n_el] {
                fixed[full(j, e, W)] = true;
                if n_g == 1 {
                    fixed[full(j, e, TX)] = true;
                }
            }
        }
        let mut free = vec![usize::MAX; fixed.len()];
        let mut n_free = 0;
        for (d, f) in free.iter_mut().enumerate() {
            if !fixed[d] {
                *f = n_free;
                n_free += 1;
            }
        }
        let mut kb = SparseBuilder::new(n_free);
        let mut m = SymBanded::zeros(n_free, 5);
        let add_k = |kb: &mut SparseBuilder, dofs: &[usize], ke: &[&[f64]]| {
            for (a, &da) in dofs.iter().enumerate() {
                for (b, &db) in dofs.iter().enumerate().take(a + 1) {
                    let (fa, fb) = (free[da], free[db]);
                    if fa != usize::MAX && fb != usize::MAX && ke[a][b] != 0.0 {
                        kb.add(fa, fb, ke[a][b]);
                    }
                }
            }
        };
        let g_mod = p.shear_modulus();
        let e_mod = p.youngs_modulus;
        let mg = p.mass_per_length / n_g as f64;
        let ip = p.polar_mass();
        // Girders: Hermite bending on (w, θy), linear torsion on θx.
        let kb_e = element_stiffness(e_mod * p.girder_inertia, h);
        let mb_e = element_mass(mg, h);
        let kt = g_mod * p.girder_torsion / h;
        let mt = ip * h / 6.0;
        for j in 0..n_g {
            for e in 0..n_el {
                let bend = [full(j, e, W), full(j, e, TY), full(j, e + 1, W), full(j, e + 1, TY)];
                let rows: Vec<&[f64]> = kb_e.iter().map(|r| &r[..]).collect();
                add_k(&mut kb, &bend, &rows);
                for a in 0..4 {
                    for b in 0..=a {
                        let (fa, fb) = (free[bend[a]], free[bend[b]]);
                        if fa != usize::MAX && fb != usize::MAX {
                            m.add(fa, fb, mb_e[a][b]);
                        }
                    }
                }
                let tw = [full(j, e, TX), full(j, e + 1, TX)];
                add_k(&mut kb, &tw, &[&[kt, -kt], &[-kt, kt]]);
                for (a, b, v) in [(0, 0, 2.0 * mt), (1, 1, 2.0 * mt), (1, 0, mt)] {
                    let (fa, fb) = (free[tw[a]], free[tw[b]]);
                    if fa != usize::MAX && fb != usize::MAX {
                        m.add(fa, fb, v);
                    }
                }
            }
        }
        // Transverse members at every node line (massless).
        let t3 = p.slab_thickness.powi(3);
        let i_slab = p.transverse_inertia.unwrap_or(t3 / 12.0);
        let j_slab = p.transverse_torsion.unwrap_or(t3 / 6.0);
        let mut diaphragm = vec![false; n_nodes];
        for &f in &p.diaphragms {
            diaphragm[(f * n_el as f64).round() as usize] = true;
        }
        if n_g > 1 {
            for e in 0..n_nodes {
                let b = if e == 0 || e == n_el { 0.5 * h } else { h };
                let (mut it, mut jt) = (b * i_slab, b * j_slab);
                if diaphragm[e] {
                    it += p.diaphragm_inertia;
                    jt += p.diaphragm_torsion;
                }
                let ke = element_stiffness(e_mod * it, s);
                let rows: Vec<&[f64]> = ke.iter().map(|r| &r[..]).collect();
                let kt = g_mod * jt / s;
                for j in 0..n_g - 1 {
                    let bend =
                        [full(j, e, W), full(j, e, TX), full(j + 1, e, W), full(j + 1, e, TX)];
                    add_k(&mut kb, &bend, &rows);
                    let tw = [full(j, e, TY), full(j + 1, e, TY)];
                    add_k(&mut kb, &tw, &[&[kt, -kt], &[-kt, kt]]);
                }
            }
        }
        let k = kb.build();
        let k_factor = k.cholesky().ok_or_else(|| {
            SimError::invalid(
                DeckParam::Deck,
                "the grillage's stiffness matrix is not positive definite (a stiffness of zero \
                 leaves a mechanism: check girder_torsion, slab_thickness and the diaphragms)",
            )
        })?;
        let m_factor = m.cholesky().map_err(|_| {
            SimError::invalid(
                DeckParam::GirderPolarMass,
                "the mass matrix is not positive definite",
            )
        })?;
        let count = p.modes.min(n_free);
        let (values, modes) = lowest_modes(&k_factor, &m_factor, count)
            .map_err(|e| SimError::invalid(DeckParam::Deck, e))?;
        let omega: Vec<f64> = values.iter().map(|l| l.max(0.0).sqrt()).collect();
        let freq_hz = omega.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect();
        let (a0, a1) = if count >= 2 {
            rayleigh(p.damping_ratio, omega[0], omega[1])
        } else {
            (2.0 * p.damping_ratio * omega[0], 0.0)
        };
        Ok(Self {
            params: p.clone(),
            h,
            n_nodes,
            girder_y,
            free,
            k,
            m,
            k_factor,
            m_factor,
            omega,
            freq_hz,
            modes,
            n_modes: count,
            a0,
            a1,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &GrillageParams {
        &self.params
    }

    /// The stiffness matrix on the free DOFs.
    pub fn stiffness(&self) -> &SparseSym {
        &self.k
    }

    /// The mass matrix on the free DOFs (banded: girder-major numbering).
    pub fn mass(&self) -> &SymBanded {
        &self.m
    }

    /// Free index of DOF `c` (0 `w`, 1 `θx`, 2 `θy`) of node `e` of girder `j` (0-based), or
    /// `None` when a support fixes it.
    pub fn dof(&self, girder: usize, node: usize, c: usize) -> Option<usize> {
        let f = self.free[3 * (girder * self.n_nodes + node) + c];
        (f != usize::MAX).then_some(f)
    }

    /// Add girder `j`'s line functions at element `e`, `ξ`, times `wt` (its `w_j(x)`) and
    /// `wr` (its `θx_j(x)`), into `s`.
    fn push_girder(&self, s: &mut ShapeEval, j: usize, e: usize, xi: f64, wt: f64, wr: f64) {
        let (n, dn) = hermite(self.h, xi);
        if wt != 0.0 {
            let dofs = [(e, W, 0), (e, TY, 1), (e + 1, W, 2), (e + 1, TY, 3)];
            for (node, c, a) in dofs {
                if let Some(d) = self.dof(j, node, c) {
                    s.push(d, wt * n[a], wt * dn[a]);
                }
            }
        }
        if wr != 0.0 {
            if let Some(d) = self.dof(j, e, TX) {
                s.push(d, wr * (1.0 - xi), -wr / self.h);
            }
            if let Some(d) = self.dof(j, e + 1, TX) {
                s.push(d, wr * xi, wr / self.h);
            }
        }
    }
}

impl Deck for Grillage {
    fn length(&self) -> f64 {
        self.params.span
    }
    fn half_width(&self) -> f64 {
        0.5 * self.params.width
    }
    fn girders(&self) -> &[f64] {
        &self.girder_y
    }
    fn element_at(&self, x: f64) -> (usize, f64, f64) {
        let x = x.clamp(0.0, self.params.span);
        let e = ((x / self.h) as usize).min(self.params.elements - 1);
        (e, e as f64 * self.h, self.h)
    }
    fn shape_at(&self, x: f64, y: f64) -> ShapeEval {
        let n_el = self.params.elements;
        let x = x.clamp(0.0, self.params.span);
        let e = ((x / self.h) as usize).min(n_el - 1);
        let xi = (x - e as f64 * self.h) / self.h;
        let mut s = ShapeEval::default();
        let gy = &self.girder_y;
        let n = gy.len();
        if n == 1 || y <= gy[0] || y >= gy[n - 1] {
            // On or beyond an outer girder: the section turns rigidly with it.
            let j = if n == 1 || y <= gy[0] { 0 } else { n - 1 };
            self.push_girder(&mut s, j, e, xi, 1.0, y - gy[j]);
            return s;
        }
        let sp = self.params.girder_spacing;
        let j = (((y - gy[0]) / sp) as usize).min(n - 2);
        let eta = ((y - gy[j]) / sp).clamp(0.0, 1.0);
        let (hy, _) = hermite(sp, eta);
        self.push_girder(&mut s, j, e, xi, hy[0], hy[1]);
        self.push_girder(&mut s, j + 1, e, xi, hy[2], hy[3]);
        s
    }
    fn n_dofs(&self) -> usize {
        self.k.order()
    }
    fn n_modes(&self) -> usize {
        self.n_modes
    }
    fn omegas(&self) -> &[f64] {
        &self.omega
    }
    fn frequencies(&self) -> &[f64] {
        &self.freq_hz
    }
    fn mode_row(&self, dof: usize) -> &[f64] {
        &self.modes[dof * self.n_modes..(dof + 1) * self.n_modes]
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
        self.m.mul_vec(y_m, out);
        self.k.mul_vec_add(y_k, out);
    }
    fn effective(&self, c_k: f64, c_m: f64) -> Result<Box<dyn LinearSolve>, SimError> {
        let mut m_sparse = SparseBuilder::new(self.n_dofs());
        let n = self.n_dofs();
        let bw = self.m.bandwidth();
        for i in 0..n {
            for j in i.saturating_sub(bw)..=i {
                let v = self.m.get(i, j);
                if v != 0.0 {
                    m_sparse.add(i, j, v);
                }
            }
        }
        let k_hat = SparseSym::combine(c_k, &self.k, c_m, &m_sparse.build());
        let f = k_hat.cholesky().ok_or_else(|| {
            SimError::invalid(SolverParam::Dt, "effective stiffness is not positive")
        })?;
        Ok(Box::new(f))
    }
}
