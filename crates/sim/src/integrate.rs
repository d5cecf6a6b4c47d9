//! Time integration of the bridge, `M ü + C u̇ + K u = F(t)`, with Newmark's average
//! acceleration rule (γ = 1/2, β = 1/4: unconditionally stable, no numerical damping, second
//! order), either on the full FE system or on a chosen number of its modes.
//!
//! A [`BridgeStepper`] is driven by the coupled solver as a trial/commit stepper: every step,
//! [`BridgeStepper::begin_step`] once with the step's contact points, then any number of
//! [`BridgeStepper::trial`]s with the contact forces of a coupling iteration (each from the
//! committed state) and [`BridgeStepper::trial_point`] reads of the deck under contact `k`,
//! then [`BridgeStepper::commit`]. Nothing allocates after construction except when the number
//! of contacts grows past every earlier step's ([`BridgeStepper::reserve`] avoids even that).
//!
//! With Rayleigh damping the modes decouple exactly, and the same Newmark rule applied mode by
//! mode is the same linear map as on the full system; with all modes the two agree to round-off.

// Index loops over several parallel arrays (modes, DOFs) read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::SimError;
use crate::deck::{Deck, LinearSolve, Probe, ShapeEval};
use crate::error::SolverParam;

/// How the bridge is integrated in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Newmark average acceleration on the full FE system; the effective stiffness is factored
    /// once per `dt` (banded Cholesky).
    Newmark,
    /// Modal superposition of the lowest `modes` modes, each integrated with the same Newmark
    /// rule; outputs by the mode-acceleration method
    /// ([`BridgeStepper::output_deflection`]).
    Modal {
        /// Number of modes kept, at least 1; more than the bridge's DOF count means all.
        modes: usize,
    },
}

/// Newmark's average-acceleration rule (γ = 1/2, β = 1/4), shared by the bridge and the simple
/// vehicles; it lives in `daf-num`, the crate under both `daf-sim` and `daf-evt`.
pub use daf_num::Newmark;

/// A contact point that keeps its identity from step to step
/// ([`BridgeStepper::begin_step_tracked`]): its slot, a small index the caller keeps for the
/// contact (below the count given to [`BridgeStepper::reserve`], or the stepper grows to it),
/// and where it is, `(x, y)` in m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackedPoint {
    /// The contact's slot.
    pub slot: usize,
    /// m along the span.
    pub x: f64,
    /// m across the deck from its centreline.
    pub y: f64,
}

/// Deck state at a point at the end of a trial step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeckPoint {
    /// m: deflection (down positive).
    pub w: f64,
    /// m/s: deflection rate `∂w/∂t`.
    pub w_dot: f64,
    /// Slope `∂w/∂x`.
    pub w_slope: f64,
}

/// The bridge's time stepper (see the module docs).
#[derive(Debug)]
pub struct BridgeStepper<'b> {
    bridge: &'b dyn Deck,
    dt: f64,
    kind: Kind,
}

#[derive(Debug)]
enum Kind {
    Full(Full),
    Modal(Modal),
}

/// Newmark on the full system; vectors on the free DOFs.
#[derive(Debug)]
struct Full {
    k_eff: Box<dyn LinearSolve>,
    a0: f64,
    a1: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Right-hand side from the committed state (`F̂ − F`).
    hist: Vec<f64>,
    /// Trial displacements.
    u_new: Vec<f64>,
    y1: Vec<f64>,
    y2: Vec<f64>,
    /// The step's contact points.
    shapes: Vec<ShapeEval>,
}

/// Newmark per mode. `phi[dof * n_modes + i]` are the kept mode shapes.
#[derive(Clone, Debug)]
struct Modal {
    n_modes: usize,
    phi: Vec<f64>,
    /// 2ζω and 1/ω² of each mode.
    c: Vec<f64>,
    inv_w2: Vec<f64>,
    k_eff: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    hist: Vec<f64>,
    q_new: Vec<f64>,
    qd_new: Vec<f64>,
    f: Vec<f64>,
    /// Mode values and slopes at the step's contact points, `[contact * n_modes + mode]`.
    phi_c: Vec<f64>,
    dphi_c: Vec<f64>,
    n_c: usize,
    /// Per slot of [`TrackedPoint`], the kept modes at the slot's lateral position over one
    /// element as cubics in `s = 3ξ` (Newton form on ξ = 0, ⅓, ⅔, 1: `[slot][term][mode]`),
    /// valid for element `cub_elem` at `cub_y` (`usize::MAX`: none yet).
    cub: Vec<f64>,
    cub_elem: Vec<usize>,
    cub_y: Vec<f64>,
}

impl<'b> BridgeStepper<'b> {
    /// A stepper at rest for `bridge` with step `dt` (s).
    pub fn new(bridge: &'b dyn Deck, integrator: Integrator, dt: f64) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::invalid(SolverParam::Dt, format!("must be positive (got {dt})")));
        }
        let n = bridge.n_dofs();
        let (a0, a1) = bridge.rayleigh();
        let Newmark { c0, c1, .. } = Newmark::new(dt);
        let kind = match integrator {
            Integrator::Newmark => {
                // K̂ = K + c1 C + c0 M with C = a0 M + a1 K.
                let k_eff = bridge.effective(1.0 + a1 * c1, c0 + a0 * c1)?;
                Kind::Full(Full {
                    k_eff,
                    a0,
                    a1,
                    u: vec![0.0; n],
                    v: vec![0.0; n],
                    a: vec![0.0; n],
                    hist: vec![0.0; n],
                    u_new: vec![0.0; n],
                    y1: vec![0.0; n],
                    y2: vec![0.0; n],
                    shapes: Vec::new(),
                })
            }
            Integrator::Modal { modes } => {
                if modes == 0 {
                    return Err(SimError::invalid(SolverParam::Modes, "must be at least 1"));
                }
                // Asking for more modes than the deck has computed means all of them.
                let modes = modes.min(bridge.n_modes());
                let mut phi = vec![0.0; n * modes];
                for d in 0..n {
                    phi[d * modes..(d + 1) * modes].copy_from_slice(&bridge.mode_row(d)[..modes]);
                }
                let w2: Vec<f64> = bridge.omegas()[..modes].iter().map(|w| w * w).collect();
                let c: Vec<f64> = w2.iter().map(|w2| a0 + a1 * w2).collect();
                let k_eff = w2.iter().zip(&c).map(|(w2, c)| w2 + c1 * c + c0).collect();
                let inv_w2 = w2.iter().map(|w2| 1.0 / w2).collect();
                Kind::Modal(Modal {
                    n_modes: modes,
                    phi,
                    c,
                    inv_w2,
                    k_eff,
                    q: vec![0.0; modes],
                    qd: vec![0.0; modes],
                    qdd: vec![0.0; modes],
                    hist: vec![0.0; modes],
                    q_new: vec![0.0; modes],
                    qd_new: vec![0.0; modes],
                    f: vec![0.0; modes],
                    phi_c: Vec::new(),
                    dphi_c: Vec::new(),
                    n_c: 0,
                    cub: Vec::new(),
                    cub_elem: Vec::new(),
                    cub_y: Vec::new(),
                })
            }
        };
        Ok(Self { bridge, dt, kind })
    }

    /// The deck.
    pub fn bridge(&self) -> &'b dyn Deck {
        self.bridge
    }

    /// s: the time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Back to rest, then set the initial acceleration that balances the loads acting at
    /// `t = 0` (`M ü₀ = F₀`; displacement and velocity zero), so a load already on the deck at
    /// the start is integrated consistently.
    pub fn reset(&mut self, shapes: &[ShapeEval], forces: &[f64]) {
        self.reset_with(shapes.iter().copied(), forces);
    }

    /// [`BridgeStepper::reset`] with the loads at tracked points.
    pub fn reset_tracked(&mut self, points: &[TrackedPoint], forces: &[f64]) {
        let bridge = self.bridge;
        self.reset_with(points.iter().map(|p| bridge.shape_at(p.x, p.y)), forces);
    }

    fn reset_with(&mut self, shapes: impl Iterator<Item = ShapeEval>, forces: &[f64]) {
        match &mut self.kind {
            Kind::Full(s) => {
                s.u.fill(0.0);
                s.v.fill(0.0);
                s.a.fill(0.0);
                for (sh, &p) in shapes.zip(forces) {
                    sh.scatter(p, &mut s.a);
                }
                self.bridge.solve_mass(&mut s.a);
                s.u_new.fill(0.0);
            }
            Kind::Modal(s) => {
                s.q.fill(0.0);
                s.qd.fill(0.0);
                project(s, shapes, forces);
                s.qdd.copy_from_slice(&s.f);
                s.q_new.fill(0.0);
            }
        }
    }

    /// Room for `n` contact points per step, so that no step allocates.
    pub fn reserve(&mut self, n: usize) {
        match &mut self.kind {
            Kind::Full(s) => with_capacity(&mut s.shapes, n),
            Kind::Modal(s) => {
                with_capacity(&mut s.phi_c, n * s.n_modes);
                with_capacity(&mut s.dphi_c, n * s.n_modes);
                s.grow_slots(n);
            }
        }
    }

    /// Prepare the step from the committed state (the history part of the right-hand side),
    /// with the contact points `shapes` of its end: the points the trials load and read.
    pub fn begin_step(&mut self, shapes: &[ShapeEval]) {
        self.history();
        match &mut self.kind {
            Kind::Full(s) => {
                s.shapes.clear();
                s.shapes.extend_from_slice(shapes);
            }
            Kind::Modal(s) => {
                s.start_contacts(shapes.len());
                for (c, sh) in shapes.iter().enumerate() {
                    s.contact_direct(c, sh);
                }
            }
        }
    }

    /// [`BridgeStepper::begin_step`] for contacts that keep their identity between steps
    /// (the same results to round-off). The modal stepper keeps, per slot, the kept modes
    /// over the contact's current element as cubics in the element coordinate (the
    /// interpolation weights are cubics there) and evaluates them by Horner's rule, refitting
    /// when the contact enters another element: `O(modes)` per contact and step instead of
    /// `O(modes × DOFs of the point)`. A contact that moves across the deck within an element
    /// (a lane change) is evaluated directly, not refitted every step.
    #[inline(always)]
    pub fn begin_step_tracked(&mut self, points: &[TrackedPoint]) {
        self.history();
        let bridge = self.bridge;
        match &mut self.kind {
            Kind::Full(s) => {
                s.shapes.clear();
                s.shapes.extend(points.iter().map(|p| bridge.shape_at(p.x, p.y)));
            }
            Kind::Modal(s) => {
                s.start_contacts(points.len());
                for (c, p) in points.iter().enumerate() {
                    s.contact_tracked(bridge, c, p);
                }
            }
        }
    }

    /// The committed state's share of the step's right-hand side.
    #[inline(always)]
    fn history(&mut self) {
        let rule = Newmark::new(self.dt);
        match &mut self.kind {
            Kind::Full(s) => {
                // F̂ − F = M (c0 u + c2 v + a) + C (c1 u + v),  C = a0 M + a1 K.
                for i in 0..s.u.len() {
                    let y2 = rule.damping_history(s.u[i], s.v[i]);
                    s.y2[i] = s.a1 * y2;
                    s.y1[i] = rule.inertia_history(s.u[i], s.v[i], s.a[i]) + s.a0 * y2;
                }
                self.bridge.mul_mass_stiffness(&s.y1, &s.y2, &mut s.hist);
            }
            Kind::Modal(s) => {
                for i in 0..s.n_modes {
                    s.hist[i] = rule.inertia_history(s.q[i], s.qd[i], s.qdd[i])
                        + s.c[i] * rule.damping_history(s.q[i], s.qd[i]);
                }
            }
        }
    }

    /// Trial end-of-step state under the contact forces `forces[k]` (N, down) at the step's
    /// contact points.
    #[inline(always)]
    pub fn trial(&mut self, forces: &[f64]) {
        let rule = Newmark::new(self.dt);
        match &mut self.kind {
            Kind::Full(s) => {
                debug_assert_eq!(forces.len(), s.shapes.len());
                s.u_new.copy_from_slice(&s.hist);
                for (sh, &p) in s.shapes.iter().zip(forces) {
                    sh.scatter(p, &mut s.u_new);
                }
                s.k_eff.solve_in_place(&mut s.u_new);
            }
            Kind::Modal(s) => {
                debug_assert_eq!(forces.len(), s.n_c);
                let nm = s.n_modes;
                s.f.fill(0.0);
                for (c, &p) in forces.iter().enumerate() {
                    let pc = &s.phi_c[c * nm..(c + 1) * nm];
                    for i in 0..nm {
                        s.f[i] += p * pc[i];
                    }
                }
                for i in 0..nm {
                    let q = (s.f[i] + s.hist[i]) / s.k_eff[i];
                    s.q_new[i] = q;
                    s.qd_new[i] = rule.velocity(q, s.q[i], s.qd[i]);
                }
            }
        }
    }

    /// Deck deflection, its rate and slope under the step's contact `k`, in the last trial.
    #[inline(always)]
    pub fn trial_point(&self, k: usize) -> DeckPoint {
        let rule = Newmark::new(self.dt);
        match &self.kind {
            Kind::Full(s) => {
                let at = &s.shapes[k];
                let mut p = DeckPoint::default();
                for a in 0..at.len {
                    let d = at.dofs[a];
                    let un = s.u_new[d];
                    let vn = rule.velocity(un, s.u[d], s.v[d]);
                    p.w += at.n[a] * un;
                    p.w_slope += at.dn[a] * un;
                    p.w_dot += at.n[a] * vn;
                }
                p
            }
            Kind::Modal(s) => {
                let nm = s.n_modes;
                let pc = &s.phi_c[k * nm..(k + 1) * nm];
                let dc = &s.dphi_c[k * nm..(k + 1) * nm];
                let mut p = DeckPoint::default();
                for i in 0..nm {
                    p.w += pc[i] * s.q_new[i];
                    p.w_dot += pc[i] * s.qd_new[i];
                    p.w_slope += dc[i] * s.q_new[i];
                }
                p
            }
        }
    }

    /// Accept the last trial as the new state.
    #[inline(always)]
    pub fn commit(&mut self) {
        let dt = self.dt;
        let rule = Newmark::new(dt);
        match &mut self.kind {
            Kind::Full(s) => {
                for i in 0..s.u.len() {
                    let a_new = rule.acceleration(s.u_new[i], s.u[i], s.v[i], s.a[i]);
                    s.v[i] += 0.5 * dt * (s.a[i] + a_new);
                    s.a[i] = a_new;
                    s.u[i] = s.u_new[i];
                }
            }
            Kind::Modal(s) => {
                for i in 0..s.n_modes {
                    let a_new = rule.acceleration(s.q_new[i], s.q[i], s.qd[i], s.qdd[i]);
                    s.qd[i] += 0.5 * dt * (s.qdd[i] + a_new);
                    s.qdd[i] = a_new;
                    s.q[i] = s.q_new[i];
                }
            }
        }
    }

    /// m: committed deflection at `at`.
    #[inline]
    pub fn deflection(&self, at: &ShapeEval) -> f64 {
        match &self.kind {
            Kind::Full(s) => at.value(&s.u),
            Kind::Modal(s) => s.at_point(at, |i| s.q[i]),
        }
    }

    /// m: committed deflection at an output point `at`, given `static_m`, the static
    /// deflection there under the deck loads of the step's last trial (`Σ P_j IL(x_j)`).
    ///
    /// Newmark on the full system: the deflection itself (`static_m` unused). Modal: the
    /// mode-acceleration method, `static_m + Σ_i φ_i(x) (q_i − f_i/ω_i²)`: the modes left out
    /// respond quasi-statically, so truncation loses only their dynamic part and the static
    /// response is exact. With all modes the correction vanishes identically.
    #[inline]
    pub fn output_deflection(&self, at: &ShapeEval, static_m: f64) -> f64 {
        match &self.kind {
            Kind::Full(s) => at.value(&s.u),
            Kind::Modal(s) => static_m + s.at_point(at, |i| s.q[i] - s.f[i] * s.inv_w2[i]),
        }
    }

    /// A probe made ready for this stepper: its modal row `Σ c φ_i(d)` when modal.
    pub fn prepare_probe(&self, probe: &Probe) -> PreparedProbe {
        let modal = match &self.kind {
            Kind::Full(_) => Vec::new(),
            Kind::Modal(s) => {
                let mut row = vec![0.0; s.n_modes];
                for &(d, c) in &probe.terms {
                    for (r, p) in row.iter_mut().zip(s.row(d)) {
                        *r += c * p;
                    }
                }
                row
            }
        };
        PreparedProbe { probe: probe.clone(), modal }
    }

    /// The mode-acceleration coefficients `q_i − f_i/ω_i²` of the committed state into `out`
    /// (one per kept mode), so that many probes are read as one product with their modal rows
    /// ([`PreparedProbe::modal_row`]); `false` (and `out` untouched) on the full system.
    #[inline(always)]
    pub fn output_coefficients(&self, out: &mut [f64]) -> bool {
        match &self.kind {
            Kind::Full(_) => false,
            Kind::Modal(s) => {
                for i in 0..s.n_modes {
                    out[i] = s.q[i] - s.f[i] * s.inv_w2[i];
                }
                true
            }
        }
    }

    /// Number of modes kept (0 on the full system).
    pub fn kept_modes(&self) -> usize {
        match &self.kind {
            Kind::Full(_) => 0,
            Kind::Modal(s) => s.n_modes,
        }
    }

    /// m: the committed value of a probe, with the mode-acceleration correction as in
    /// [`BridgeStepper::output_deflection`] (`static_m`: the probe's static value under the
    /// step's applied loads; unused by Newmark on the full system).
    #[inline]
    pub fn probe_output(&self, p: &PreparedProbe, static_m: f64) -> f64 {
        match &self.kind {
            Kind::Full(s) => p.probe.value(&s.u),
            Kind::Modal(s) => {
                let mut w = static_m;
                for i in 0..s.n_modes {
                    w += p.modal[i] * (s.q[i] - s.f[i] * s.inv_w2[i]);
                }
                w
            }
        }
    }

    /// Whether the output needs the static deflection under the current loads
    /// ([`BridgeStepper::output_deflection`]).
    pub fn needs_static_correction(&self) -> bool {
        matches!(self.kind, Kind::Modal(_))
    }

    /// Whether the committed state is finite (a cheap divergence check).
    pub fn is_finite(&self) -> bool {
        match &self.kind {
            Kind::Full(s) => s.u.iter().all(|x| x.is_finite()),
            Kind::Modal(s) => s.q.iter().all(|x| x.is_finite()),
        }
    }

    /// Committed nodal displacements on the free DOFs (modal: recombined), for tests and output.
    pub fn displacements(&self) -> Vec<f64> {
        match &self.kind {
            Kind::Full(s) => s.u.clone(),
            Kind::Modal(s) => {
                let n = self.bridge.n_dofs();
                (0..n).map(|d| s.row(d).iter().zip(&s.q).map(|(p, q)| p * q).sum()).collect()
            }
        }
    }
}

/// A [`Probe`] with what the stepper needs to read it quickly
/// ([`BridgeStepper::prepare_probe`]).
#[derive(Clone, Debug)]
pub struct PreparedProbe {
    probe: Probe,
    modal: Vec<f64>,
}

impl PreparedProbe {
    /// The probe's value in each kept mode (empty on the full system).
    pub fn modal_row(&self) -> &[f64] {
        &self.modal
    }
}

/// Capacity for `n` elements in all (`Vec::reserve` counts from the current length, so a
/// vector still holding the last step's contacts would grow on every run).
fn with_capacity<T>(v: &mut Vec<T>, n: usize) {
    if v.capacity() < n {
        v.reserve(n - v.len());
    }
}

/// Modal forces `f_i = Σ_j P_j φ_i(x_j)` into `s.f`.
fn project(s: &mut Modal, shapes: impl Iterator<Item = ShapeEval>, forces: &[f64]) {
    s.f.fill(0.0);
    for (sh, &p) in shapes.zip(forces) {
        for a in 0..sh.len {
            let w = sh.n[a] * p;
            if w == 0.0 {
                continue;
            }
            let row = &s.phi[sh.dofs[a] * s.n_modes..(sh.dofs[a] + 1) * s.n_modes];
            for (f, r) in s.f.iter_mut().zip(row) {
                *f += w * r;
            }
        }
    }
}

impl Modal {
    /// Zeroed mode values and slopes for `n` contacts (the step's mode values are sums).
    #[inline(always)]
    fn start_contacts(&mut self, n: usize) {
        let nm = self.n_modes;
        self.n_c = n;
        self.phi_c.clear();
        self.phi_c.resize(n * nm, 0.0);
        self.dphi_c.clear();
        self.dphi_c.resize(n * nm, 0.0);
    }

    /// Room for the cubics of `n` slots.
    fn grow_slots(&mut self, n: usize) {
        if self.cub_elem.len() < n {
            self.cub_elem.resize(n, usize::MAX);
            self.cub_y.resize(n, 0.0);
            self.cub.resize(n * 4 * self.n_modes, 0.0);
        }
    }

    /// Mode values and slopes of contact `c` from its interpolation.
    #[inline(always)]
    fn contact_direct(&mut self, c: usize, sh: &ShapeEval) {
        let nm = self.n_modes;
        let pc = &mut self.phi_c[c * nm..(c + 1) * nm];
        let dc = &mut self.dphi_c[c * nm..(c + 1) * nm];
        for a in 0..sh.len {
            let (n, dn) = (sh.n[a], sh.dn[a]);
            if n == 0.0 && dn == 0.0 {
                continue;
            }
            let row = &self.phi[sh.dofs[a] * nm..(sh.dofs[a] + 1) * nm];
            for i in 0..nm {
                pc[i] += n * row[i];
                dc[i] += dn * row[i];
            }
        }
    }

    /// Mode values and slopes of contact `c` at the tracked point `p`, from the slot's cubic
    /// (refitted when the point has entered another element).
    #[inline(always)]
    fn contact_tracked(&mut self, deck: &dyn Deck, c: usize, p: &TrackedPoint) {
        let (e, x0, h) = deck.element_at(p.x);
        let slot = p.slot;
        self.grow_slots(slot + 1);
        if self.cub_elem[slot] != e {
            self.fit_cubic(deck, slot, e, x0, h, p.y);
        } else if self.cub_y[slot] != p.y {
            self.contact_direct(c, &deck.shape_at(p.x, p.y));
            return;
        }
        let nm = self.n_modes;
        // p(s) = a0 + s a1 + s(s−1) a2 + s(s−1)(s−2) a3 with s = 3ξ, and ∂/∂x = (3/h) ∂/∂s.
        let s = 3.0 * (p.x.clamp(x0, x0 + h) - x0) / h;
        let (s1, s2) = (s - 1.0, s - 2.0);
        let (b2, b3, k) = (2.0 * s - 1.0, 3.0 * s * s2 + 2.0, 3.0 / h);
        let base = slot * 4 * nm;
        let (a0, rest) = self.cub[base..base + 4 * nm].split_at(nm);
        let (a1, rest) = rest.split_at(nm);
        let (a2, a3) = rest.split_at(nm);
        let pc = &mut self.phi_c[c * nm..(c + 1) * nm];
        let dc = &mut self.dphi_c[c * nm..(c + 1) * nm];
        for i in 0..nm {
            pc[i] = a0[i] + s * (a1[i] + s1 * (a2[i] + s2 * a3[i]));
            dc[i] = k * (a1[i] + b2 * a2[i] + b3 * a3[i]);
        }
    }

    /// The cubics of `slot` over element `e` (start `x0`, length `h`, m) at `y` (m): the mode
    /// values at ξ = 0, ⅓, ⅔, 1 in Newton's forward-difference form.
    #[inline(always)]
    fn fit_cubic(&mut self, deck: &dyn Deck, slot: usize, e: usize, x0: f64, h: f64, y: f64) {
        debug_assert!(h > 0.0);
        let nm = self.n_modes;
        let base = slot * 4 * nm;
        let f = &mut self.cub[base..base + 4 * nm];
        f.fill(0.0);
        for q in 0..4 {
            let sh = deck.shape_at(x0 + h * q as f64 / 3.0, y);
            let fq = &mut f[q * nm..(q + 1) * nm];
            for a in 0..sh.len {
                let n = sh.n[a];
                if n == 0.0 {
                    continue;
                }
                let row = &self.phi[sh.dofs[a] * nm..(sh.dofs[a] + 1) * nm];
                for (v, r) in fq.iter_mut().zip(row) {
                    *v += n * r;
                }
            }
        }
        for i in 0..nm {
            let (f0, f1, f2, f3) = (f[i], f[nm + i], f[2 * nm + i], f[3 * nm + i]);
            f[nm + i] = f1 - f0;
            f[2 * nm + i] = (f2 - 2.0 * f1 + f0) / 2.0;
            f[3 * nm + i] = (f3 - 3.0 * f2 + 3.0 * f1 - f0) / 6.0;
        }
        self.cub_elem[slot] = e;
        self.cub_y[slot] = y;
    }

    /// The kept mode shapes' components at free DOF `dof`.
    #[inline]
    fn row(&self, dof: usize) -> &[f64] {
        &self.phi[dof * self.n_modes..(dof + 1) * self.n_modes]
    }

    /// `Σ_a N_a(x) Σ_i φ_i(dof_a) g_i`: a field at the point `at` from modal coefficients
    /// `g(i)` (the modal recombination, written once).
    #[inline]
    fn at_point(&self, at: &ShapeEval, g: impl Fn(usize) -> f64) -> f64 {
        let mut w = 0.0;
        for a in 0..at.len {
            if at.n[a] == 0.0 {
                continue;
            }
            let ua: f64 = self.row(at.dofs[a]).iter().enumerate().map(|(i, p)| p * g(i)).sum();
            w += at.n[a] * ua;
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bridge::BridgeConfig;

    /// A constant load applied suddenly at midspan of an undamped beam: the deflection
    /// oscillates between 0 and twice the static value (exact for a step load, every mode
    /// starting from rest), so the time maximum is 2× static up to the discretisation.
    #[test]
    fn suddenly_applied_load_doubles_the_static_deflection() {
        let cfg = BridgeConfig { damping_ratio: 0.0, ..Default::default() };
        let b = cfg.build().unwrap();
        let mid = b.shape(15.0);
        let p = 1.0e5;
        let stat = b.static_deflection(15.0, &[(15.0, p)]);
        let mut st = BridgeStepper::new(&b, Integrator::Newmark, 1e-4).unwrap();
        st.reset(&[], &[]);
        let mut max: f64 = 0.0;
        for _ in 0..3000 {
            st.begin_step(&[mid]);
            st.trial(&[p]);
            st.commit();
            max = max.max(st.deflection(&mid));
        }
        // The higher modes add to the peak only where they are in phase; 1 % allows that.
        assert!((max / stat - 2.0).abs() < 0.01, "max/static = {}", max / stat);
    }
}
