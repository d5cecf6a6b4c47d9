//! The coupled vehicle–bridge solver: bridge and vehicles stepped in lockstep, the wheel–deck
//! interaction iterated to a stated tolerance in every step.
//!
//! Per step `tₙ → tₙ₊₁` (docs/model.md §1–2):
//! 1. vehicles due to enter are settled at rest where they stand; vehicles whose last axle has
//!    left the deck are dropped (with [`Activation::Approach`]);
//! 2. contact positions at `tₙ₊₁`; vehicles with no contact on the deck take one trial on the
//!    rigid road (`r = −h`, `ṙ = −v h'`) and are committed — they need no iteration;
//! 3. for the others, a fixed point on the contact forces `P`: bridge trial under `P` → deck
//!    `w, ẇ, w'` under each contact → road input `r = w − h`, `ṙ = ẇ + v (w' − h')` → vehicle
//!    trials → new forces. Converged when the largest change of a contact force is at most
//!    `tolerance ×` the largest static contact load on the deck; Aitken's dynamic relaxation
//!    speeds it up and keeps it convergent for strongly coupled cases;
//! 4. commit bridge and vehicles, record `D_dyn` (the bridge) and `D_sta` (static contact loads
//!    on the influence lines) at the output locations.

// Index loops over several parallel arrays (DOFs, modes, probes) read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::SimError;
use crate::deck::{Deck, Probe};
use crate::error::{DeckParam, Param, SolverParam};
use crate::integrate::{BridgeStepper, Integrator, PreparedProbe, TrackedPoint};
use crate::interface::{Road, Vehicle};
use crate::response::{HistoryRecorder, OutputPoint, Recorder, Response, SolverStats};

/// When a vehicle takes part in the simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Activation {
    /// Every vehicle from `t = 0`, settled where it stands, for the whole run (docs/scenario.md).
    AtStart,
    /// A vehicle is settled at rest when its front axle reaches `−length_m` (or at `t = 0` if it
    /// is already past that point) and dropped once its last axle has left the deck: it can
    /// no longer act on the bridge. Keeps a long traffic sample cheap.
    Approach {
        /// m: run-up on the rigid approach road (the paper: 25 m).
        length_m: f64,
    },
}

/// Options of the coupled solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// s: time step.
    pub dt: f64,
    /// s: simulated time; the run records `t = k·dt` for `k = 0 ..= round(duration/dt)`.
    pub duration: f64,
    /// How the bridge is integrated.
    pub integrator: Integrator,
    /// Relative tolerance of the coupling iteration (see the module docs).
    pub tolerance: f64,
    /// Most coupling passes per step before [`SimError::NotConverged`].
    pub max_iterations: usize,
    /// When vehicles enter and leave the simulation.
    pub activation: Activation,
}

impl Default for SolverOptions {
    /// dt = 1 ms, 1 s, modal superposition with 10 modes (see docs/bridge.md for why),
    /// tolerance 1e-6, at most 50 passes, all vehicles from the start.
    fn default() -> Self {
        Self {
            dt: 1e-3,
            duration: 1.0,
            integrator: Integrator::Modal { modes: 10 },
            tolerance: 1e-6,
            max_iterations: 50,
            activation: Activation::AtStart,
        }
    }
}

impl SolverOptions {
    /// Check the values; errors name the [`SolverParam`].
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SimError::invalid(
                SolverParam::Dt,
                format!("must be positive (got {})", self.dt),
            ));
        }
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            return Err(SimError::invalid(
                SolverParam::Duration,
                format!("must be non-negative (got {})", self.duration),
            ));
        }
        if self.duration > 0.0 && self.steps() == 0 {
            return Err(SimError::invalid(
                SolverParam::Dt,
                format!(
                    "{} s is longer than the whole simulated time ({} s): no step would be taken",
                    self.dt, self.duration
                ),
            ));
        }
        if self.duration / self.dt > 1e9 {
            return Err(SimError::invalid(SolverParam::Duration, "more than 1e9 time steps"));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(SimError::invalid(
                SolverParam::Tolerance,
                format!("must be positive (got {})", self.tolerance),
            ));
        }
        if self.max_iterations == 0 {
            return Err(SimError::invalid(SolverParam::MaxIterations, "must be at least 1"));
        }
        if let Activation::Approach { length_m } = self.activation
            && !(length_m.is_finite() && length_m >= 0.0)
        {
            return Err(SimError::invalid(
                SolverParam::ApproachLength,
                format!("must be non-negative (got {length_m})"),
            ));
        }
        Ok(())
    }

    /// Number of time steps: `duration / dt`, rounded up unless within 1e-6 of a step of a
    /// whole number (so the run reaches at least `duration`).
    pub fn steps(&self) -> usize {
        let n = self.duration / self.dt;
        let r = n.round();
        if (n - r).abs() <= 1e-6 { r as usize } else { n.ceil() as usize }
    }
}

/// s: when the last axle of a constant-speed vehicle leaves the deck; `None` for other
/// trajectories.
pub fn exit_time(bridge: &dyn Deck, vehicle: &dyn Vehicle) -> Option<f64> {
    match vehicle.trajectory() {
        crate::Trajectory::Constant { speed, entry_time } if *speed > 0.0 => {
            Some(entry_time + (bridge.length() + vehicle.rear_offset()) / speed)
        }
        _ => None,
    }
}

/// Output locations: checked fractions of the deck length.
fn check_fractions(fractions: &[f64]) -> Result<(), SimError> {
    for (k, &f) in fractions.iter().enumerate() {
        if !(f.is_finite() && (0.0..=1.0).contains(&f)) {
            return Err(SimError::invalid(
                Param::OutputLocation(k),
                format!("must be a fraction of the span in [0, 1] (got {f})"),
            ));
        }
    }
    Ok(())
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Waiting,
    Active,
    Dropped,
}

/// The coupled solver for one bridge, time step and set of output locations; reusable across
/// runs (samples), and allocation-free inside a run's time loop.
pub struct CoupledSolver<'b> {
    bridge: &'b dyn Deck,
    opts: SolverOptions,
    stepper: BridgeStepper<'b>,
    outputs: Vec<OutputPoint>,
    /// The computed outputs: every girder at every location, or the section of a line beam.
    probes: Vec<PreparedProbe>,
    /// Influence vectors of the probes, by DOF: `il[dof * n_probes + probe]`.
    il: Vec<f64>,
    /// Girders per location on a grillage (0: a line beam, whose probe is the section).
    n_girders: usize,
    probe_dyn: Vec<f64>,
    probe_sta: Vec<f64>,
    probe_applied: Vec<f64>,
    /// The probes' modal rows by mode, `[mode * n_probes + probe]` (modal integration).
    probe_modes: Vec<f64>,
    /// The committed mode-acceleration coefficients (work array).
    modal_coef: Vec<f64>,
    dyn_buf: Vec<f64>,
    sta_buf: Vec<f64>,
    c: Contacts,
}

/// Per-contact work arrays, flat over all vehicles' contacts.
#[derive(Default)]
struct Contacts {
    base: Vec<usize>,
    state: Vec<State>,
    rear: Vec<f64>,
    offset: Vec<f64>,
    track: Vec<usize>,
    /// m: lateral offset from the vehicle's centreline.
    lateral: Vec<f64>,
    weight: Vec<f64>,
    x: Vec<f64>,
    on: Vec<bool>,
    /// m: lateral position of each contact at the step.
    y: Vec<f64>,
    /// Per contact, the cubic in the element coordinate of every probe's influence at the
    /// contact (Newton form on ξ = 0, ⅓, ⅔, 1: `[contact][term][probe]`), valid for the
    /// element `inf_elem` at lateral position `inf_y` (`usize::MAX`: none yet).
    inf: Vec<f64>,
    inf_elem: Vec<usize>,
    inf_y: Vec<f64>,
    /// Work array of [`fill_influence`], `4 × probes`.
    inf_work: Vec<f64>,
    /// Per load at the recorded step: its cubic's coordinate `s = 3ξ`, or NaN for a load read
    /// directly, whose shapes are `rec_shapes` in load order.
    rec_s: Vec<f64>,
    rec_shapes: Vec<crate::deck::ShapeEval>,
    h: Vec<f64>,
    hs: Vec<f64>,
    r: Vec<f64>,
    rdot: Vec<f64>,
    force: Vec<f64>,
    /// Committed forces and deck flags of the previous step (for the force predictor).
    force_last: Vec<f64>,
    on_last: Vec<bool>,
    /// Iterate of the forces applied to the deck, and residuals (indexed like `load_idx`).
    p: Vec<f64>,
    res: Vec<f64>,
    res_prev: Vec<f64>,
    load_idx: Vec<usize>,
    /// The loads' points for the stepper, their slot the contact's index.
    load_points: Vec<TrackedPoint>,
    coupled: Vec<usize>,
    /// Per vehicle, the front axle's position (m) and speed (m/s) at `motion_t` (s): one
    /// trajectory evaluation per vehicle and step serves every use in the step.
    front: Vec<f64>,
    speed: Vec<f64>,
    motion_t: f64,
    /// Whether any vehicle has been settled in this run: until then nothing has loaded the
    /// bridge, which is exactly at rest.
    any_settled: bool,
}

impl<'b> CoupledSolver<'b> {
    /// A solver for `bridge` with `opts`, recording at `fractions` of the deck length: on a
    /// line beam the deflection there; on a grillage each girder's, then the section's (the
    /// mean over the girders), location by location ([`CoupledSolver::outputs`]).
    pub fn new(
        bridge: &'b dyn Deck,
        opts: &SolverOptions,
        fractions: &[f64],
    ) -> Result<Self, SimError> {
        opts.validate()?;
        check_fractions(fractions)?;
        let stepper = BridgeStepper::new(bridge, opts.integrator, opts.dt)?;
        let girders = bridge.girders().to_vec();
        let mut outputs = Vec::new();
        let mut probes = Vec::new();
        for &f in fractions {
            let x = f * bridge.length();
            if girders.is_empty() {
                probes.push(Probe::combine(&[(bridge.shape_at(x, 0.0), 1.0)]));
            } else {
                for (j, &y) in girders.iter().enumerate() {
                    probes.push(Probe::combine(&[(bridge.shape_at(x, y), 1.0)]));
                    outputs.push(OutputPoint { fraction: f, x_m: x, girder: Some(j + 1) });
                }
            }
            outputs.push(OutputPoint { fraction: f, x_m: x, girder: None });
        }
        let n_probes = probes.len();
        let mut il = vec![0.0; bridge.n_dofs() * n_probes];
        for (p, probe) in probes.iter().enumerate() {
            for (d, v) in bridge.influence(probe).into_iter().enumerate() {
                il[d * n_probes + p] = v;
            }
        }
        let probes: Vec<PreparedProbe> = probes.iter().map(|p| stepper.prepare_probe(p)).collect();
        let nm = stepper.kept_modes();
        let mut probe_modes = vec![0.0; nm * n_probes];
        for (k, p) in probes.iter().enumerate() {
            for (i, v) in p.modal_row().iter().enumerate() {
                probe_modes[i * n_probes + k] = *v;
            }
        }
        Ok(Self {
            bridge,
            opts: *opts,
            stepper,
            dyn_buf: vec![0.0; outputs.len()],
            sta_buf: vec![0.0; outputs.len()],
            outputs,
            probes,
            il,
            n_girders: girders.len(),
            probe_dyn: vec![0.0; n_probes],
            probe_sta: vec![0.0; n_probes],
            probe_applied: vec![0.0; n_probes],
            probe_modes,
            modal_coef: vec![0.0; nm],
            c: Contacts::default(),
        })
    }

    /// The outputs recorded, in order.
    pub fn outputs(&self) -> &[OutputPoint] {
        &self.outputs
    }

    /// The options.
    pub fn options(&self) -> &SolverOptions {
        &self.opts
    }

    /// Run one crossing from rest: every recorded instant goes to `recorder`.
    ///
    /// On a CPU with AVX2 the time loop runs as code compiled for it (four doubles per vector
    /// instruction instead of two): the same IEEE operations in the same order, so the same
    /// numbers bit for bit (tested), in less time.
    pub fn run(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        road: &dyn Road,
        recorder: &mut dyn Recorder,
    ) -> Result<SolverStats, SimError> {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::avx2() {
            // SAFETY: the CPU has AVX2 (checked by `avx2`).
            return unsafe { self.run_avx2(vehicles, road, recorder) };
        }
        self.run_portable(vehicles, road, recorder)
    }

    /// [`CoupledSolver::run`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        road: &dyn Road,
        recorder: &mut dyn Recorder,
    ) -> Result<SolverStats, SimError> {
        self.run_any(vehicles, road, recorder)
    }

    /// [`CoupledSolver::run`] for the baseline CPU, whatever this one has (the tests compare
    /// the two).
    pub fn run_portable(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        road: &dyn Road,
        recorder: &mut dyn Recorder,
    ) -> Result<SolverStats, SimError> {
        self.run_any(vehicles, road, recorder)
    }

    /// The time loop, inlined into each of the two builds above with the methods it calls.
    #[inline(always)]
    fn run_any(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        road: &dyn Road,
        recorder: &mut dyn Recorder,
    ) -> Result<SolverStats, SimError> {
        self.prepare(vehicles);
        let dt = self.opts.dt;
        let n_steps = self.opts.steps();
        let mut stats = SolverStats::default();
        recorder.start(&self.outputs);

        // t = 0: bridge at rest, vehicles settled where they stand.
        self.stepper.reset(&[], &[]);
        self.update_states(vehicles, road, 0.0)?;
        self.positions(vehicles, road, 0.0)?;
        self.gather_loads_forces();
        self.stepper.reset_tracked(&self.c.load_points, &self.c.p);
        self.record(recorder, 0.0);

        for step in 1..=n_steps {
            let t_prev = (step - 1) as f64 * dt;
            let t = step as f64 * dt;
            self.update_states(vehicles, road, t_prev)?;
            if !self.c.any_settled {
                // No vehicle yet: the bridge stays exactly at rest and every output is zero
                // (what a full step would compute, bit for bit), so the step is only recorded.
                // A window's first vehicle may take seconds to reach the approach.
                stats.steps += 1;
                stats.iterations_total += 1;
                self.dyn_buf.fill(0.0);
                self.sta_buf.fill(0.0);
                recorder.record(t, &self.dyn_buf, &self.sta_buf);
                continue;
            }
            self.positions(vehicles, road, t)?;
            let passes = self.step(vehicles, t, step)?;
            stats.steps += 1;
            stats.iterations_total += passes;
            stats.iterations_max = stats.iterations_max.max(passes);
            if !self.c.load_idx.is_empty() {
                stats.coupled_steps += 1;
            }
            if step % 64 == 0 && !self.stepper.is_finite() {
                return Err(SimError::Diverged { t, step });
            }
            self.record(recorder, t);
        }
        if !self.stepper.is_finite() {
            return Err(SimError::Diverged { t: n_steps as f64 * dt, step: n_steps });
        }
        stats.contact_losses = vehicles.iter().map(|v| v.contact_losses()).sum();
        Ok(stats)
    }

    /// Size the per-contact arrays for these vehicles (allocates only when they grow).
    fn prepare(&mut self, vehicles: &[Box<dyn Vehicle>]) {
        let c = &mut self.c;
        c.base.clear();
        c.offset.clear();
        c.track.clear();
        c.lateral.clear();
        c.weight.clear();
        c.rear.clear();
        c.state.clear();
        let mut n = 0;
        for v in vehicles {
            c.base.push(n);
            for j in 0..v.n_contacts() {
                c.offset.push(v.contact_offset(j));
                c.track.push(v.contact_track(j));
                c.lateral.push(v.contact_lateral(j));
                c.weight.push(v.static_load(j));
            }
            c.rear.push(v.rear_offset());
            c.state.push(State::Waiting);
            n += v.n_contacts();
        }
        c.base.push(n);
        for buf in
            [&mut c.x, &mut c.h, &mut c.hs, &mut c.r, &mut c.rdot, &mut c.force, &mut c.force_last]
        {
            buf.clear();
            buf.resize(n, 0.0);
        }
        for buf in [&mut c.on, &mut c.on_last] {
            buf.clear();
            buf.resize(n, false);
        }
        let np = self.probes.len();
        c.inf.clear();
        c.inf.resize(n * 4 * np, 0.0);
        c.inf_elem.clear();
        c.inf_elem.resize(n, usize::MAX);
        c.inf_work.clear();
        c.inf_work.resize(4 * np, 0.0);
        c.rec_s.reserve(n);
        c.rec_shapes.reserve(n);
        for buf in [&mut c.y, &mut c.inf_y] {
            buf.clear();
            buf.resize(n, 0.0);
        }
        for buf in [&mut c.p, &mut c.res, &mut c.res_prev] {
            buf.clear();
            buf.reserve(n);
        }
        c.load_idx.clear();
        c.load_idx.reserve(n);
        c.load_points.clear();
        c.load_points.reserve(n);
        c.coupled.clear();
        c.coupled.reserve(vehicles.len());
        for buf in [&mut c.front, &mut c.speed] {
            buf.clear();
            buf.resize(vehicles.len(), 0.0);
        }
        c.motion_t = f64::NAN;
        c.any_settled = false;
        self.stepper.reserve(n);
    }

    /// Every vehicle's front position and speed at `t` into `front` and `speed` (those
    /// dropped keep their last values), unless they already hold for `t`.
    #[inline(always)]
    fn motion(&mut self, vehicles: &[Box<dyn Vehicle>], t: f64) {
        let c = &mut self.c;
        if c.motion_t == t {
            return;
        }
        for (i, v) in vehicles.iter().enumerate() {
            if c.state[i] != State::Dropped {
                (c.front[i], c.speed[i]) = v.trajectory().at(t);
            }
        }
        c.motion_t = t;
    }

    /// Settle vehicles that enter at `t`, drop those that have left.
    #[inline(always)]
    fn update_states(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        road: &dyn Road,
        t: f64,
    ) -> Result<(), SimError> {
        let length = self.bridge.length();
        self.motion(vehicles, t);
        for (i, v) in vehicles.iter_mut().enumerate() {
            let front = self.c.front[i];
            let gone = front - self.c.rear[i] > length;
            match (self.c.state[i], self.opts.activation) {
                (State::Waiting, Activation::AtStart) => {
                    self.settle(i, v.as_mut(), road, t)?;
                }
                (State::Waiting, Activation::Approach { length_m }) => {
                    if gone {
                        self.c.state[i] = State::Dropped;
                    } else if front >= -length_m {
                        self.settle(i, v.as_mut(), road, t)?;
                    }
                }
                (State::Active, Activation::Approach { .. }) if gone => {
                    self.c.state[i] = State::Dropped;
                }
                _ => {}
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn settle(
        &mut self,
        i: usize,
        v: &mut dyn Vehicle,
        road: &dyn Road,
        t: f64,
    ) -> Result<(), SimError> {
        let front = self.c.front[i];
        let lat = v.lateral_path().at(t);
        let (b0, b1) = (self.c.base[i], self.c.base[i + 1]);
        for j in b0..b1 {
            let x = front - self.c.offset[j];
            let (h, _, y) = contact_road(&self.c, j, &lat, road, x)?;
            let w = if self.bridge.contains(x) {
                check_lateral(self.bridge, y)?;
                self.stepper.deflection(&self.bridge.shape_at(x, y))
            } else {
                0.0
            };
            self.c.r[j] = w - h;
        }
        let c = &mut self.c;
        v.settle(&c.r[b0..b1], &mut c.force[b0..b1]);
        c.state[i] = State::Active;
        c.any_settled = true;
        Ok(())
    }

    /// Contact positions, deck flags, shapes and road at `t` for the active vehicles.
    #[inline(always)]
    fn positions(
        &mut self,
        vehicles: &[Box<dyn Vehicle>],
        road: &dyn Road,
        t: f64,
    ) -> Result<(), SimError> {
        self.motion(vehicles, t);
        for (i, v) in vehicles.iter().enumerate() {
            let (b0, b1) = (self.c.base[i], self.c.base[i + 1]);
            if self.c.state[i] != State::Active {
                self.c.on[b0..b1].fill(false);
                continue;
            }
            let front = self.c.front[i];
            let lat = v.lateral_path().at(t);
            for j in b0..b1 {
                let x = front - self.c.offset[j];
                let (h, hs, y) = contact_road(&self.c, j, &lat, road, x)?;
                let c = &mut self.c;
                c.x[j] = x;
                c.h[j] = h;
                c.hs[j] = hs;
                let on = self.bridge.contains(x);
                c.on[j] = on;
                if on {
                    check_lateral(self.bridge, y)?;
                    c.y[j] = y;
                }
            }
        }
        Ok(())
    }

    /// Deck loads from the contacts on the deck, with a first guess of their forces as `p`:
    /// the last committed force, extrapolated linearly from the step before when the contact
    /// was on the deck then too (it saves about one coupling pass per step). Then shifts the
    /// committed forces into `force_last`.
    #[inline(always)]
    fn gather_loads_forces(&mut self) {
        let c = &mut self.c;
        c.load_idx.clear();
        c.load_points.clear();
        c.p.clear();
        for j in 0..c.on.len() {
            if c.on[j] {
                c.load_idx.push(j);
                c.load_points.push(TrackedPoint { slot: j, x: c.x[j], y: c.y[j] });
                let guess =
                    if c.on_last[j] { 2.0 * c.force[j] - c.force_last[j] } else { c.force[j] };
                c.p.push(guess);
            }
        }
        c.force_last.copy_from_slice(&c.force);
        c.on_last.copy_from_slice(&c.on);
    }

    /// One time step to `t`; returns the number of coupling passes.
    #[inline(always)]
    fn step(
        &mut self,
        vehicles: &mut [Box<dyn Vehicle>],
        t: f64,
        step: usize,
    ) -> Result<u64, SimError> {
        let dt = self.opts.dt;
        // Which vehicles touch the deck; the others run on the rigid road.
        self.c.coupled.clear();
        for (i, v) in vehicles.iter_mut().enumerate() {
            if self.c.state[i] != State::Active {
                continue;
            }
            let (b0, b1) = (self.c.base[i], self.c.base[i + 1]);
            if self.c.on[b0..b1].iter().any(|&o| o) {
                self.c.coupled.push(i);
                continue;
            }
            let speed = self.c.speed[i];
            let c = &mut self.c;
            for j in b0..b1 {
                c.r[j] = -c.h[j];
                c.rdot[j] = -speed * c.hs[j];
            }
            v.trial(dt, &c.r[b0..b1], &c.rdot[b0..b1], &mut c.force[b0..b1]);
            v.commit();
        }
        self.gather_loads_forces();
        self.stepper.begin_step_tracked(&self.c.load_points);
        if self.c.load_idx.is_empty() {
            self.stepper.trial(&[]);
            self.stepper.commit();
            return Ok(1);
        }
        let scale = self.c.load_idx.iter().map(|&j| self.c.weight[j].abs()).fold(1.0, f64::max);
        let tol = self.opts.tolerance * scale;
        let n_loads = self.c.load_idx.len();
        self.c.res.clear();
        self.c.res.resize(n_loads, 0.0);
        self.c.res_prev.clear();
        self.c.res_prev.resize(n_loads, 0.0);
        let mut omega = 1.0;
        for pass in 1..=self.opts.max_iterations as u64 {
            self.stepper.trial(&self.c.p);
            // The coupled vehicles' contacts on the deck are the loads, in the same order.
            let mut k = 0;
            // Road inputs under every contact of the coupled vehicles, then their trials.
            for ci in 0..self.c.coupled.len() {
                let i = self.c.coupled[ci];
                let v = &mut vehicles[i];
                let c = &mut self.c;
                let speed = c.speed[i];
                let (b0, b1) = (c.base[i], c.base[i + 1]);
                for j in b0..b1 {
                    if c.on[j] {
                        let d = self.stepper.trial_point(k);
                        k += 1;
                        c.r[j] = d.w - c.h[j];
                        c.rdot[j] = d.w_dot + speed * (d.w_slope - c.hs[j]);
                    } else {
                        c.r[j] = -c.h[j];
                        c.rdot[j] = -speed * c.hs[j];
                    }
                }
                v.trial(dt, &c.r[b0..b1], &c.rdot[b0..b1], &mut c.force[b0..b1]);
            }
            // Residual of the fixed point on the deck forces.
            let c = &mut self.c;
            let mut norm: f64 = 0.0;
            for (k, &j) in c.load_idx.iter().enumerate() {
                let r = c.force[j] - c.p[k];
                c.res[k] = r;
                norm = norm.max(r.abs());
            }
            if !norm.is_finite() {
                return Err(SimError::Diverged { t, step });
            }
            if norm <= tol {
                self.stepper.commit();
                for &i in &c.coupled {
                    vehicles[i].commit();
                }
                return Ok(pass);
            }
            // Aitken's dynamic relaxation (Irons–Tuck) on the force vector.
            if pass > 1 {
                let (mut num, mut den) = (0.0, 0.0);
                for k in 0..n_loads {
                    let d = c.res[k] - c.res_prev[k];
                    num += c.res_prev[k] * d;
                    den += d * d;
                }
                if den > 0.0 {
                    omega = -omega * num / den;
                }
            }
            for k in 0..n_loads {
                c.p[k] += omega * c.res[k];
            }
            std::mem::swap(&mut c.res, &mut c.res_prev);
        }
        Err(SimError::NotConverged { t, iterations: self.opts.max_iterations })
    }

    #[inline(always)]
    fn record(&mut self, recorder: &mut dyn Recorder, t: f64) {
        let correct = self.stepper.needs_static_correction();
        let np = self.probes.len();
        // D_sta from the static loads; the modal output's correction from the applied ones:
        // each load's interpolation of the probes' influence vectors (Maxwell–Betti). First
        // each load's cubic (refitted on entering an element) and coordinate, then the sums
        // in blocks of probes held in registers over all loads: the same additions in the same
        // order as a load-by-load sweep, without its stores and reloads of every sum.
        self.c.rec_s.clear();
        self.c.rec_shapes.clear();
        for m in 0..self.c.load_idx.len() {
            let j = self.c.load_idx[m];
            let (e, x0, h) = self.bridge.element_at(self.c.x[j]);
            let c = &mut self.c;
            if c.inf_elem[j] != e {
                fill_influence(self.bridge, &self.il, np, c, j, e, x0, h);
            } else if c.inf_y[j] != c.y[j] {
                // Moving across within the element (a lane change): read the influence
                // directly rather than refit the cubic at every step of the move.
                c.rec_s.push(f64::NAN);
                c.rec_shapes.push(self.bridge.shape_at(c.x[j], c.y[j]));
                continue;
            }
            // Newton form of the cubic in s = 3ξ: a0 + s (a1 + (s − 1)(a2 + (s − 2) a3)).
            c.rec_s.push(3.0 * (c.x[j].clamp(x0, x0 + h) - x0) / h);
        }
        for (k0, b) in probe_blocks(np) {
            let (c, il) = (&self.c, &self.il[..]);
            let (sta, app) = (&mut self.probe_sta[..], &mut self.probe_applied[..]);
            match b {
                8 => static_block::<8>(c, il, np, k0, sta, app),
                4 => static_block::<4>(c, il, np, k0, sta, app),
                _ => static_block::<1>(c, il, np, k0, sta, app),
            }
        }
        if correct && self.stepper.output_coefficients(&mut self.modal_coef) {
            // Mode by mode over every probe at once: independent multiply-adds, where a dot
            // product per probe would be one long chain of dependent additions.
            for (k0, b) in probe_blocks(np) {
                match b {
                    8 => modal_block::<8>(self, np, k0),
                    4 => modal_block::<4>(self, np, k0),
                    _ => modal_block::<1>(self, np, k0),
                }
            }
        } else {
            for k in 0..np {
                self.probe_dyn[k] = self.stepper.probe_output(&self.probes[k], 0.0);
            }
        }
        if self.n_girders == 0 {
            self.dyn_buf.copy_from_slice(&self.probe_dyn);
            self.sta_buf.copy_from_slice(&self.probe_sta);
        } else {
            // Per location: each girder, then the section as their mean.
            let ng = self.n_girders;
            let inv = 1.0 / ng as f64;
            for (loc, (d, s)) in
                self.probe_dyn.chunks_exact(ng).zip(self.probe_sta.chunks_exact(ng)).enumerate()
            {
                let o = loc * (ng + 1);
                self.dyn_buf[o..o + ng].copy_from_slice(d);
                self.sta_buf[o..o + ng].copy_from_slice(s);
                self.dyn_buf[o + ng] = d.iter().sum::<f64>() * inv;
                self.sta_buf[o + ng] = s.iter().sum::<f64>() * inv;
            }
        }
        recorder.record(t, &self.dyn_buf, &self.sta_buf);
    }
}

/// The blocks `(first probe, size)` in which [`CoupledSolver::record`] sums `np` probes: of 8
/// (or 4, or 1 when fewer), the last one ending at `np` and overlapping the one before it
/// rather than leaving a short scalar tail. An overlapped probe is computed twice by the same
/// operations, so it is the same number either way.
fn probe_blocks(np: usize) -> impl Iterator<Item = (usize, usize)> {
    let b = if np >= 8 {
        8
    } else if np >= 4 {
        4
    } else {
        1
    };
    let n = np.div_ceil(b);
    (0..n).map(move |i| ((i * b).min(np - b), b))
}

/// Probes `k0 .. k0 + B` of the static and applied sums over the step's loads (see
/// [`CoupledSolver::record`]): `Σ_m w_m g_m` and `Σ_m p_m g_m`, `g_m` load `m`'s influence.
#[inline(always)]
fn static_block<const B: usize>(
    c: &Contacts,
    il: &[f64],
    np: usize,
    k0: usize,
    sta: &mut [f64],
    applied: &mut [f64],
) {
    let (mut st, mut ap) = ([0.0; B], [0.0; B]);
    let mut direct = 0;
    for (m, &j) in c.load_idx.iter().enumerate() {
        let (wt, p) = (c.weight[j], c.p[m]);
        let s = c.rec_s[m];
        if s.is_nan() {
            let sh = &c.rec_shapes[direct];
            direct += 1;
            for a in 0..sh.len {
                let n = sh.n[a];
                let row: &[f64; B] = il[sh.dofs[a] * np + k0..][..B].try_into().expect("B");
                for b in 0..B {
                    let g = n * row[b];
                    st[b] += wt * g;
                    ap[b] += p * g;
                }
            }
            continue;
        }
        let (s1, s2) = (s - 1.0, s - 2.0);
        let base = j * 4 * np + k0;
        let a0: &[f64; B] = c.inf[base..][..B].try_into().expect("B");
        let a1: &[f64; B] = c.inf[base + np..][..B].try_into().expect("B");
        let a2: &[f64; B] = c.inf[base + 2 * np..][..B].try_into().expect("B");
        let a3: &[f64; B] = c.inf[base + 3 * np..][..B].try_into().expect("B");
        for b in 0..B {
            let g = a0[b] + s * (a1[b] + s1 * (a2[b] + s2 * a3[b]));
            st[b] += wt * g;
            ap[b] += p * g;
        }
    }
    sta[k0..k0 + B].copy_from_slice(&st);
    applied[k0..k0 + B].copy_from_slice(&ap);
}

/// Probes `k0 .. k0 + B` of the mode-acceleration output: the applied loads' static part plus
/// every kept mode's correction, summed mode by mode in registers.
#[inline(always)]
fn modal_block<const B: usize>(sv: &mut CoupledSolver<'_>, np: usize, k0: usize) {
    let mut d: [f64; B] = sv.probe_applied[k0..k0 + B].try_into().expect("B");
    for (i, &r) in sv.modal_coef.iter().enumerate() {
        let row: &[f64; B] = sv.probe_modes[i * np + k0..][..B].try_into().expect("B");
        for b in 0..B {
            d[b] += r * row[b];
        }
    }
    sv.probe_dyn[k0..k0 + B].copy_from_slice(&d);
}

/// Contact `j`'s cubic of every probe's influence over element `e` (start `x0`, length `h`) at
/// its lateral position: the interpolated influence vectors at ξ = 0, ⅓, ⅔, 1 in Newton's
/// forward-difference form. The interpolation weights are cubics in ξ (Hermite bending, linear
/// twist), so the cubic reproduces the direct evaluation to round-off anywhere in the element.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fill_influence(
    deck: &dyn Deck,
    il: &[f64],
    np: usize,
    c: &mut Contacts,
    j: usize,
    e: usize,
    x0: f64,
    h: f64,
) {
    debug_assert!(h > 0.0);
    let y = c.y[j];
    let f = &mut c.inf_work;
    f.fill(0.0);
    for q in 0..4 {
        let sh = deck.shape_at(x0 + h * q as f64 / 3.0, y);
        let fq = &mut f[q * np..(q + 1) * np];
        for a in 0..sh.len {
            let row = &il[sh.dofs[a] * np..(sh.dofs[a] + 1) * np];
            for (v, r) in fq.iter_mut().zip(row) {
                *v += sh.n[a] * r;
            }
        }
    }
    let base = j * 4 * np;
    for k in 0..np {
        let (f0, f1, f2, f3) = (f[k], f[np + k], f[2 * np + k], f[3 * np + k]);
        let d1 = f1 - f0;
        let d2 = f2 - 2.0 * f1 + f0;
        let d3 = f3 - 3.0 * f2 + 3.0 * f1 - f0;
        c.inf[base + k] = f0;
        c.inf[base + np + k] = d1;
        c.inf[base + 2 * np + k] = d2 / 2.0;
        c.inf[base + 3 * np + k] = d3 / 6.0;
    }
    c.inf_elem[j] = e;
    c.inf_y[j] = y;
}

/// Road elevation, slope and lateral position `y` of contact `j` at `x`, with the lateral state
/// `lat` of its vehicle: on its lane's track, or blended between two lanes' tracks during a
/// lane change.
#[inline(always)]
fn contact_road(
    c: &Contacts,
    j: usize,
    lat: &crate::interface::LateralState,
    road: &dyn Road,
    x: f64,
) -> Result<(f64, f64, f64), SimError> {
    let own = c.track[j];
    let side = own % 2;
    let track = |lane: Option<usize>| lane.map_or(own, |l| 2 * l + side);
    let (mut h, mut hs) = road.elevation(track(lat.from), x)?;
    if lat.blend > 0.0 {
        let (h2, hs2) = road.elevation(track(lat.to), x)?;
        h += lat.blend * (h2 - h);
        hs += lat.blend * (hs2 - hs);
    }
    Ok((h, hs, lat.y + c.lateral[j]))
}

/// A wheel on the span must be on the deck's width.
fn check_lateral(deck: &dyn Deck, y: f64) -> Result<(), SimError> {
    let hw = deck.half_width();
    if y.abs() > hw + 1e-9 {
        return Err(SimError::invalid(
            DeckParam::LaneCentres,
            format!("a wheel at y = {y} m is off the deck (half-width {hw} m)"),
        ));
    }
    Ok(())
}

/// One crossing with full histories: the simple way to call the solver.
pub fn simulate(
    bridge: &dyn Deck,
    vehicles: &mut [Box<dyn Vehicle>],
    road: &dyn Road,
    opts: &SolverOptions,
    fractions: &[f64],
) -> Result<Response, SimError> {
    let mut solver = CoupledSolver::new(bridge, opts, fractions)?;
    let mut rec = HistoryRecorder::default();
    let stats = solver.run(vehicles, road, &mut rec)?;
    let mut r = rec.response;
    r.stats = stats;
    Ok(r)
}
