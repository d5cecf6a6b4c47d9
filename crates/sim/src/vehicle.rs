//! The multi-axle rigid-body vehicle of docs/model.md §2: one body (bounce, pitch, roll) on 2 to 6
//! axles, each with a left and a right wheel (unsprung mass, suspension spring and damper,
//! tyre spring and damper): `3 + 2 n_a` DOF, 7 to 15.
//!
//! Integration: Newmark's average-acceleration rule (unconditionally stable, second order, no
//! numerical damping) on the vehicle's own linear equations. Its effective stiffness is
//! condensed onto the three body DOFs (every wheel couples only to the body), so a trial step
//! costs O(n_wheels) plus a 3×3 solve and allocates nothing; the condensed matrix is factored
//! once per `dt` (and again only for a step in which a wheel is off the ground).
//!
//! Contact loss: the tyre cannot pull. A wheel whose force on the deck `P = W − F_t` would
//! become negative is *lifted* for that step: its tyre spring and damper are removed and the
//! wheel carries its static load `W` as a free body (so `P = 0`), which is the exact solution of
//! the piecewise-linear contact `P = max(0, W − F_t)` within the step, found by an active-set
//! iteration. [`RigidBodyVehicle::contact_losses`] counts lift-offs (a wheel in contact at the
//! previous step and lifted at this one); [`RigidBodyVehicle::lifted_steps`] counts wheel-steps
//! spent in the air.

use crate::SimError;
use crate::error::{Param, VehicleField, VehicleRef};
use crate::interface::{LateralPath, Trajectory, Vehicle};
use crate::roughness::num;

/// Gravity, m/s² (docs/scenario.md).
pub const G: f64 = 9.81;

// Upper bounds on the parameters: orders of magnitude beyond any road vehicle (an axle load of
// 1e7 N is 1000 t), they keep the step matrices (`4/Δt² · M + K`) far from overflow, so that a
// typing slip such as `load = 1e15` is refused by name instead of failing inside a step.
/// Largest axle load accepted, N.
pub const MAX_LOAD: f64 = 1e7;
/// Largest wheel (unsprung) mass accepted, kg.
pub const MAX_WHEEL_MASS: f64 = 1e5;
/// Largest body pitch or roll inertia accepted, kg·m².
pub const MAX_INERTIA: f64 = 1e10;
/// Largest suspension or tyre stiffness accepted, N/m.
pub const MAX_STIFFNESS: f64 = 1e12;
/// Largest suspension or tyre damping accepted, N·s/m.
pub const MAX_DAMPING: f64 = 1e10;
/// Largest axle position behind the front axle, and half-track, accepted, m.
pub const MAX_LENGTH: f64 = 100.0;

/// `v` finite, positive (or ≥ 0 with `zero_ok`) and at most `max`; else an error naming `key`.
fn in_range(key: Param, v: f64, zero_ok: bool, max: f64) -> Result<(), SimError> {
    let low_ok = if zero_ok { v >= 0.0 } else { v > 0.0 };
    if v.is_finite() && low_ok && v <= max {
        return Ok(());
    }
    let low = if zero_ok { "≥ 0" } else { "positive" };
    Err(SimError::invalid(key, format!("must be {low} and at most {max:e}, got {}", num(v))))
}

/// One axle (both wheels). (A scenario's `[[vehicle.axle]]` table is read by `daf-study`.)
#[derive(Clone, Debug, PartialEq)]
pub struct AxleParams {
    /// m behind the front axle (the front axle has 0).
    pub position: f64,
    /// Static axle load, N (both wheels, unsprung weight included).
    pub load: f64,
    /// Unsprung mass of one wheel, kg.
    pub wheel_mass: f64,
    /// Per wheel, N/m.
    pub suspension_stiffness: f64,
    /// Per wheel, N·s/m.
    pub suspension_damping: f64,
    /// Per wheel, N/m.
    pub tyre_stiffness: f64,
    /// Per wheel, N·s/m.
    pub tyre_damping: f64,
    /// m from the vehicle's centre line to each wheel.
    pub half_track: f64,
}

/// A rigid-body vehicle's parameters (docs/scenario.md `model = "rigid_body"`).
#[derive(Clone, Debug, PartialEq)]
pub struct RigidBodyParams {
    /// Body pitch inertia about its centre of gravity, kg·m².
    pub pitch_inertia: f64,
    /// Body roll inertia, kg·m².
    pub roll_inertia: f64,
    /// The axles, front first.
    pub axles: Vec<AxleParams>,
}

impl RigidBodyParams {
    /// Gross vehicle weight, N.
    pub fn gvw(&self) -> f64 {
        self.axles.iter().map(|a| a.load).sum()
    }

    /// Sprung share of axle `i`, `S_i = W_i − 2 m_wi g` (N).
    pub fn sprung_load(&self, i: usize) -> f64 {
        let a = &self.axles[i];
        a.load - 2.0 * a.wheel_mass * G
    }

    /// Body (sprung) mass `Σ S_i / g`, kg.
    pub fn body_mass(&self) -> f64 {
        (0..self.axles.len()).map(|i| self.sprung_load(i)).sum::<f64>() / G
    }

    /// Centre of gravity of the body, m behind the front axle (where `Σ S_i a_i = 0`).
    pub fn cg_behind_front(&self) -> f64 {
        let s: f64 = (0..self.axles.len()).map(|i| self.sprung_load(i)).sum();
        (0..self.axles.len()).map(|i| self.sprung_load(i) * self.axles[i].position).sum::<f64>() / s
    }

    /// Number of DOFs, `3 + 2 n_a`.
    pub fn n_dof(&self) -> usize {
        3 + 2 * self.axles.len()
    }

    /// Every load scaled by `factor`, the body inertias scaled with the body mass (same
    /// geometry), the unsprung masses, springs and dampers unchanged: a lighter or heavier
    /// load on the same truck.
    pub fn with_gvw_factor(&self, factor: f64) -> RigidBodyParams {
        let mut p = self.clone();
        let mb = self.body_mass();
        for a in &mut p.axles {
            a.load *= factor;
        }
        let ratio = p.body_mass() / mb;
        p.pitch_inertia *= ratio;
        p.roll_inertia *= ratio;
        p
    }

    /// Check every value; errors name the parameter of `vehicle` ([`Param::Vehicle`]).
    pub fn validate(&self, vehicle: &VehicleRef) -> Result<(), SimError> {
        use VehicleField as F;
        let key = |f| Param::vehicle(vehicle.clone(), f);
        let n = self.axles.len();
        if !(2..=6).contains(&n) {
            return Err(SimError::invalid(key(F::Axles), format!("needs 2 to 6 axles, got {n}")));
        }
        for (f, v) in [(F::PitchInertia, self.pitch_inertia), (F::RollInertia, self.roll_inertia)] {
            in_range(key(f), v, false, MAX_INERTIA)?;
        }
        for (i, a) in self.axles.iter().enumerate() {
            let k = |f| Param::axle(vehicle.clone(), i, f);
            let positive = [
                (F::Load, a.load, MAX_LOAD),
                (F::WheelMass, a.wheel_mass, MAX_WHEEL_MASS),
                (F::SuspensionStiffness, a.suspension_stiffness, MAX_STIFFNESS),
                (F::TyreStiffness, a.tyre_stiffness, MAX_STIFFNESS),
                (F::HalfTrack, a.half_track, MAX_LENGTH),
            ];
            for (f, v, max) in positive {
                in_range(k(f), v, false, max)?;
            }
            for (f, v) in
                [(F::SuspensionDamping, a.suspension_damping), (F::TyreDamping, a.tyre_damping)]
            {
                in_range(k(f), v, true, MAX_DAMPING)?;
            }
            if !(a.position.is_finite() && a.position >= 0.0 && a.position <= MAX_LENGTH) {
                return Err(SimError::invalid(
                    k(F::Position),
                    format!(
                        "{} m: must be 0 to {MAX_LENGTH} m behind the front axle",
                        num(a.position)
                    ),
                ));
            }
            if i == 0 && a.position != 0.0 {
                return Err(SimError::invalid(k(F::Position), "the front axle has position 0"));
            }
            if i > 0 && a.position < self.axles[i - 1].position {
                return Err(SimError::invalid(k(F::Position), "axles must be listed front first"));
            }
            if self.sprung_load(i) <= 0.0 {
                return Err(SimError::invalid(
                    k(F::Load),
                    format!(
                        "{} N does not exceed the unsprung weight 2 · wheel_mass · g = {} N",
                        a.load,
                        2.0 * a.wheel_mass * G
                    ),
                ));
            }
        }
        if self.axles.last().map(|a| a.position) == Some(0.0) {
            return Err(SimError::invalid(key(F::Axles), "axles must not all sit at position 0"));
        }
        Ok(())
    }
}

/// A constant-speed trajectory of `vehicle`, checked: `speed > 0`, `entry_time` finite.
pub fn constant_trajectory(
    vehicle: &VehicleRef,
    speed: f64,
    entry_time: f64,
) -> Result<Trajectory, SimError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(SimError::invalid(
            Param::vehicle(vehicle.clone(), VehicleField::Speed),
            format!("must be positive (got {})", num(speed)),
        ));
    }
    if !entry_time.is_finite() {
        return Err(SimError::invalid(
            Param::vehicle(vehicle.clone(), VehicleField::EntryTime),
            "must be finite",
        ));
    }
    Ok(Trajectory::Constant { speed, entry_time })
}

/// Per-wheel data, fixed at construction.
#[derive(Clone, Debug)]
struct Wheel {
    /// Body displacement above the wheel is `g · (z_b, θ, φ)`.
    g: [f64; 3],
    ks: f64,
    cs: f64,
    kt: f64,
    ct: f64,
    mw: f64,
    /// Static wheel load, N.
    w: f64,
    offset: f64,
    track: usize,
}

/// Coefficients that depend on `dt` only.
#[derive(Clone, Debug, Default)]
struct StepCache {
    dt: f64,
    a0: f64,
    a1: f64,
    a2: f64,
    /// `K̂_bb` without the condensation (symmetric 3×3).
    kbb: [[f64; 3]; 3],
    /// Inverse of the condensed matrix with every wheel in contact.
    s_inv_all: [[f64; 3]; 3],
    /// Per wheel: `k̂_s = k_s + a1 c_s`, the condensation diagonal with the tyre on and off,
    /// and `k̂_s / d_on`.
    ksh: Vec<f64>,
    d_on: Vec<f64>,
    d_off: Vec<f64>,
    kd_on: Vec<f64>,
}

/// Right-hand-side parts that depend only on the committed state: computed by the first trial
/// of a step and reused by the solver's further trials of that step.
#[derive(Clone, Debug, Default)]
struct Base {
    ready: bool,
    /// Body right-hand side without the wheels' condensed contributions.
    rhs_b: [f64; 3],
    /// `rhs_b` plus every wheel's condensed committed part with its tyre on.
    rb_on: [f64; 3],
    /// Wheel right-hand sides without the road input, tyre on and tyre off.
    rw_on: Vec<f64>,
    rw_off: Vec<f64>,
}

/// Committed or trial state: displacements, velocities, accelerations of every DOF, and which
/// wheels touch the road.
#[derive(Clone, Debug)]
struct State {
    /// `[z_b, θ, φ]`.
    qb: [f64; 3],
    vb: [f64; 3],
    ab: [f64; 3],
    uw: Vec<f64>,
    vw: Vec<f64>,
    aw: Vec<f64>,
    contact: Vec<bool>,
}

impl State {
    fn rest(n: usize) -> Self {
        State {
            qb: [0.0; 3],
            vb: [0.0; 3],
            ab: [0.0; 3],
            uw: vec![0.0; n],
            vw: vec![0.0; n],
            aw: vec![0.0; n],
            contact: vec![true; n],
        }
    }

    fn copy_from(&mut self, o: &State) {
        self.qb = o.qb;
        self.vb = o.vb;
        self.ab = o.ab;
        self.uw.copy_from_slice(&o.uw);
        self.vw.copy_from_slice(&o.vw);
        self.aw.copy_from_slice(&o.aw);
        self.contact.copy_from_slice(&o.contact);
    }
}

/// A multi-axle rigid-body vehicle implementing [`Vehicle`]. Contacts are numbered
/// `j = 2 · axle + side` (side 0 left, 1 right) and run on tracks `2 · lane + side`.
#[derive(Clone, Debug)]
pub struct RigidBodyVehicle {
    params: RigidBodyParams,
    trajectory: Trajectory,
    lane: usize,
    lateral: LateralPath,
    /// `[m_b, I_y, I_x]`.
    mb: [f64; 3],
    wheels: Vec<Wheel>,
    /// Inverse of the condensed static stiffness (for `settle`).
    s_static_inv: [[f64; 3]; 3],
    cache: StepCache,
    committed: State,
    trial: State,
    base: Base,
    losses: u64,
    lifted_steps: u64,
}

impl RigidBodyVehicle {
    /// Build a vehicle from validated parameters, moving along `trajectory` in `lane`.
    pub fn new(
        params: &RigidBodyParams,
        trajectory: Trajectory,
        lane: usize,
    ) -> Result<Self, SimError> {
        RigidBodyVehicle::with_ref(params, trajectory, lane, VehicleRef::Unnamed)
    }

    /// [`RigidBodyVehicle::new`], its errors naming the parameters of `vehicle` (e.g. the
    /// caller's vehicle 2).
    pub fn with_ref(
        params: &RigidBodyParams,
        trajectory: Trajectory,
        lane: usize,
        vehicle: VehicleRef,
    ) -> Result<Self, SimError> {
        params.validate(&vehicle)?;
        let cg = params.cg_behind_front();
        let mut wheels = Vec::with_capacity(2 * params.axles.len());
        for a in &params.axles {
            for side in 0..2 {
                let e = if side == 0 { 1.0 } else { -1.0 };
                wheels.push(Wheel {
                    g: [1.0, cg - a.position, e * a.half_track],
                    ks: a.suspension_stiffness,
                    cs: a.suspension_damping,
                    kt: a.tyre_stiffness,
                    ct: a.tyre_damping,
                    mw: a.wheel_mass,
                    w: 0.5 * a.load,
                    offset: a.position,
                    track: 2 * lane + side,
                });
            }
        }
        let mut s = [[0.0; 3]; 3];
        for w in &wheels {
            add_outer(&mut s, w.ks * w.kt / (w.ks + w.kt), &w.g);
        }
        // The dynamic matrices of `prepare` exceed this one in the Loewner order (their wheel
        // terms are larger and a0·M is added), so when it is regular so are they.
        let s_static_inv = inv3(&s).ok_or_else(|| {
            SimError::invalid(
                Param::vehicle(vehicle, VehicleField::Axles),
                "the axle layout cannot carry the body in bounce, pitch and roll (singular)",
            )
        })?;
        let n = wheels.len();
        Ok(RigidBodyVehicle {
            mb: [params.body_mass(), params.pitch_inertia, params.roll_inertia],
            params: params.clone(),
            trajectory,
            lane,
            lateral: LateralPath::default(),
            wheels,
            s_static_inv,
            cache: StepCache::default(),
            committed: State::rest(n),
            trial: State::rest(n),
            base: Base { rw_on: vec![0.0; n], rw_off: vec![0.0; n], ..Base::default() },
            losses: 0,
            lifted_steps: 0,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &RigidBodyParams {
        &self.params
    }

    /// The same vehicle moving across the deck along `path` (see [`LateralPath`]).
    pub fn with_lateral(mut self, path: LateralPath) -> Self {
        self.lateral = path;
        self
    }

    /// Its lane.
    pub fn lane(&self) -> usize {
        self.lane
    }

    /// Committed body displacements `[z_b (m, down), θ (rad, front down), φ (rad, left down)]`.
    pub fn body(&self) -> [f64; 3] {
        self.committed.qb
    }

    /// Committed body velocities `[ż_b, θ̇, φ̇]`.
    pub fn body_velocity(&self) -> [f64; 3] {
        self.committed.vb
    }

    /// Committed wheel displacements (m, down), in contact order.
    pub fn wheel_displacements(&self) -> &[f64] {
        &self.committed.uw
    }

    /// Committed wheel velocities (m/s, down), in contact order.
    pub fn wheel_velocities(&self) -> &[f64] {
        &self.committed.vw
    }

    /// Body mass and inertias `[m_b, I_y, I_x]` (kg, kg·m², kg·m²).
    pub fn body_inertia(&self) -> [f64; 3] {
        self.mb
    }

    /// Whether each wheel touched the road at the last committed step.
    pub fn in_contact(&self) -> &[bool] {
        &self.committed.contact
    }

    /// Wheel-steps spent off the ground so far.
    pub fn lifted_steps(&self) -> u64 {
        self.lifted_steps
    }

    fn prepare(&mut self, dt: f64) {
        if self.cache.dt == dt {
            return;
        }
        let daf_num::Newmark { c0: a0, c1: a1, c2: a2 } = daf_num::Newmark::new(dt);
        let mut kbb = [[0.0; 3]; 3];
        for (i, row) in kbb.iter_mut().enumerate() {
            row[i] = a0 * self.mb[i];
        }
        let n = self.wheels.len();
        let (mut ksh, mut d_on, mut d_off, mut kd_on) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for w in &self.wheels {
            let k = w.ks + a1 * w.cs;
            add_outer(&mut kbb, k, &w.g);
            let off = a0 * w.mw + k;
            let on = off + w.kt + a1 * w.ct;
            ksh.push(k);
            d_off.push(off);
            d_on.push(on);
            kd_on.push(k / on);
        }
        let mut s = kbb;
        for (j, w) in self.wheels.iter().enumerate() {
            add_outer(&mut s, -ksh[j] * kd_on[j], &w.g);
        }
        // The condensed matrix exceeds the static one (regular, checked in `new`) plus a0·M, so
        // it is positive definite for any dt > 0. Should round-off still defeat the inverse,
        // NaN makes the step's forces non-finite, which the solver reports as divergence.
        let s_inv_all = inv3(&s).unwrap_or([[f64::NAN; 3]; 3]);
        self.cache = StepCache { dt, a0, a1, a2, kbb, s_inv_all, ksh, d_on, d_off, kd_on };
        self.base.ready = false;
    }

    /// The committed state's share of the right-hand sides, Newmark γ = 1/2, β = 1/4:
    /// `M (a0 u + a2 v + a) + C (a1 u + v)`, with the tyre's damper (on) or the static wheel
    /// load as a free force (off).
    fn build_base(&mut self) {
        let StepCache { a0, a1, a2, .. } = self.cache;
        let c = &self.committed;
        let yb = [0, 1, 2].map(|i| a1 * c.qb[i] + c.vb[i]);
        let mut rhs_b = [0, 1, 2].map(|i| self.mb[i] * (a0 * c.qb[i] + a2 * c.vb[i] + c.ab[i]));
        let b = &mut self.base;
        for (j, w) in self.wheels.iter().enumerate() {
            let yw = a1 * c.uw[j] + c.vw[j];
            let zw = a0 * c.uw[j] + a2 * c.vw[j] + c.aw[j];
            let delta = yw - dot3(&w.g, &yb);
            axpy3(&mut rhs_b, -(w.cs * delta), &w.g);
            let common = w.mw * zw + w.cs * delta;
            b.rw_on[j] = common + w.ct * yw;
            b.rw_off[j] = common + w.w;
        }
        let mut rb_on = rhs_b;
        for (j, w) in self.wheels.iter().enumerate() {
            let k = self.cache.kd_on[j] * b.rw_on[j];
            axpy3(&mut rb_on, k, &w.g);
        }
        b.rhs_b = rhs_b;
        b.rb_on = rb_on;
        b.ready = true;
    }
}

/// Wheel `j`'s own equation `d · u_w = rw + k̂_s g·q_b` for this trial: its diagonal and its
/// right-hand side, with the tyre and its road input (`on`) or the static load as a free force.
// Inlined by force: as a call it made `trial` of an 11-DOF truck 110 ns instead of 85 ns.
#[inline(always)]
fn wheel_system(
    k: &StepCache,
    b: &Base,
    w: &Wheel,
    j: usize,
    on: bool,
    r: f64,
    rdot: f64,
) -> (f64, f64) {
    if on { (k.d_on[j], b.rw_on[j] + w.kt * r + w.ct * rdot) } else { (k.d_off[j], b.rw_off[j]) }
}

/// `v += c · g`.
fn axpy3(v: &mut [f64; 3], c: f64, g: &[f64; 3]) {
    for (x, gi) in v.iter_mut().zip(g) {
        *x += c * gi;
    }
}

/// `m += c · g gᵀ`.
fn add_outer(m: &mut [[f64; 3]; 3], c: f64, g: &[f64; 3]) {
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] += c * g[i] * g[j];
        }
    }
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn mat_vec(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [dot3(&m[0], v), dot3(&m[1], v), dot3(&m[2], v)]
}

/// Inverse of a symmetric 3×3 matrix with a positive diagonal by cofactors, `None` if
/// (numerically) singular. The test is scale-invariant: the matrix is first scaled to a unit
/// diagonal, `C = D^−½ M D^−½` (so bounce, pitch and roll, in different units, weigh alike), and
/// `C` is refused when `det C ≤ 1e-12` (for a positive definite `C`, `0 < det C ≤ 1`: its
/// condition number is then above ~1e12). `M^−1 = D^−½ C^−1 D^−½`.
fn inv3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    if !m.iter().flatten().all(|v| v.is_finite()) || !(0..3).all(|i| m[i][i] > 0.0) {
        return None;
    }
    let d = [0, 1, 2].map(|i| m[i][i].sqrt());
    let c: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[i][j] / d[i] / d[j]));
    let cof = |i: usize, j: usize| {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
        c[i1][j1] * c[i2][j2] - c[i1][j2] * c[i2][j1]
    };
    let det = c[0][0] * cof(0, 0) + c[0][1] * cof(0, 1) + c[0][2] * cof(0, 2);
    if !(det.is_finite() && det > 1e-12) {
        return None;
    }
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = cof(j, i) / det / d[i] / d[j];
        }
    }
    Some(r)
}

impl Vehicle for RigidBodyVehicle {
    fn n_contacts(&self) -> usize {
        self.wheels.len()
    }

    fn contact_offset(&self, j: usize) -> f64 {
        self.wheels[j].offset
    }

    fn contact_track(&self, j: usize) -> usize {
        self.wheels[j].track
    }

    fn contact_lateral(&self, j: usize) -> f64 {
        // The roll lever arm e·s of the wheel: + for the left wheel.
        self.wheels[j].g[2]
    }

    fn lateral_path(&self) -> &LateralPath {
        &self.lateral
    }

    fn static_load(&self, j: usize) -> f64 {
        self.wheels[j].w
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    fn settle(&mut self, r: &[f64], force: &mut [f64]) {
        // Static equilibrium K u = f with f_w = k_t r, condensed onto the body.
        let mut rb = [0.0; 3];
        for (w, &rj) in self.wheels.iter().zip(r) {
            let c = w.ks * w.kt * rj / (w.ks + w.kt);
            axpy3(&mut rb, c, &w.g);
        }
        let q = mat_vec(&self.s_static_inv, &rb);
        let st = &mut self.committed;
        st.qb = q;
        st.vb = [0.0; 3];
        st.ab = [0.0; 3];
        for (j, w) in self.wheels.iter().enumerate() {
            let u = (w.kt * r[j] + w.ks * dot3(&w.g, &q)) / (w.ks + w.kt);
            st.uw[j] = u;
            st.vw[j] = 0.0;
            st.aw[j] = 0.0;
            st.contact[j] = true;
            force[j] = w.w - w.kt * (r[j] - u);
        }
        self.trial.copy_from(&self.committed);
        self.base.ready = false;
    }

    fn trial(&mut self, dt: f64, r: &[f64], rdot: &[f64], force: &mut [f64]) {
        self.prepare(dt);
        if !self.base.ready {
            self.build_base();
        }
        let k = &self.cache;
        let (a0, a1, a2) = (k.a0, k.a1, k.a2);
        let b = &self.base;
        let c = &self.committed;
        let t = &mut self.trial;
        t.contact.copy_from_slice(&c.contact);
        // Active-set iteration on the contact states: each pass is exact for its set, and a
        // wheel changes state only when its force has the wrong sign, so it settles in a few
        // passes (one when every wheel stays on the road); the cap guards against cycling on a
        // force that is zero to round-off.
        for _pass in 0..(2 * self.wheels.len() + 2) {
            let all = t.contact.iter().all(|&on| on);
            let (rb, s_inv) = if all {
                let mut rb = b.rb_on;
                for (j, w) in self.wheels.iter().enumerate() {
                    let e = k.kd_on[j] * (w.kt * r[j] + w.ct * rdot[j]);
                    axpy3(&mut rb, e, &w.g);
                }
                (rb, k.s_inv_all)
            } else {
                let mut s = k.kbb;
                let mut rb = b.rhs_b;
                for (j, w) in self.wheels.iter().enumerate() {
                    let (d, rw) = wheel_system(k, b, w, j, t.contact[j], r[j], rdot[j]);
                    add_outer(&mut s, -k.ksh[j] * k.ksh[j] / d, &w.g);
                    let e = k.ksh[j] / d * rw;
                    axpy3(&mut rb, e, &w.g);
                }
                (rb, inv3(&s).unwrap_or(k.s_inv_all))
            };
            t.qb = mat_vec(&s_inv, &rb);
            let mut changed = false;
            for (j, w) in self.wheels.iter().enumerate() {
                let (d, rw) = wheel_system(k, b, w, j, t.contact[j], r[j], rdot[j]);
                let u = (rw + k.ksh[j] * dot3(&w.g, &t.qb)) / d;
                let du = u - c.uw[j];
                t.uw[j] = u;
                t.vw[j] = a1 * du - c.vw[j];
                t.aw[j] = a0 * du - a2 * c.vw[j] - c.aw[j];
                let p = w.w - (w.kt * (r[j] - u) + w.ct * (rdot[j] - t.vw[j]));
                if t.contact[j] && p < 0.0 {
                    t.contact[j] = false;
                    changed = true;
                } else if !t.contact[j] && p > 0.0 {
                    t.contact[j] = true;
                    changed = true;
                }
                force[j] = if t.contact[j] { p.max(0.0) } else { 0.0 };
            }
            if !changed {
                break;
            }
        }
        for i in 0..3 {
            let dq = t.qb[i] - c.qb[i];
            t.vb[i] = a1 * dq - c.vb[i];
            t.ab[i] = a0 * dq - a2 * c.vb[i] - c.ab[i];
        }
    }

    fn commit(&mut self) {
        for (now, before) in self.trial.contact.iter().zip(&self.committed.contact) {
            if !now {
                self.lifted_steps += 1;
                if *before {
                    self.losses += 1;
                }
            }
        }
        self.committed.copy_from(&self.trial);
        self.base.ready = false;
    }

    fn contact_losses(&self) -> u64 {
        self.losses
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_axle() -> RigidBodyParams {
        let axle = |position: f64, load: f64| AxleParams {
            position,
            load,
            wheel_mass: 400.0,
            suspension_stiffness: 3e5,
            suspension_damping: 5e3,
            tyre_stiffness: 1e6,
            tyre_damping: 2e3,
            half_track: 0.9,
        };
        RigidBodyParams {
            pitch_inertia: 4e4,
            roll_inertia: 1e4,
            axles: vec![axle(0.0, 60e3), axle(4.0, 100e3)],
        }
    }

    #[test]
    fn static_properties() {
        let p = two_axle();
        let mb = (160e3 - 4.0 * 400.0 * G) / G;
        assert!((p.body_mass() - mb).abs() < 1e-9);
        // Σ S_i a_i = 0: S_0 (cg − 0) = S_1 (4 − cg).
        let cg = p.cg_behind_front();
        let (s0, s1) = (p.sprung_load(0), p.sprung_load(1));
        assert!((s0 * cg - s1 * (4.0 - cg)).abs() < 1e-6);
        assert_eq!(p.n_dof(), 7);
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut p = two_axle();
        p.axles[1].tyre_stiffness = -1.0;
        let e = p.validate(&VehicleRef::Listed(3)).unwrap_err();
        let want = Param::axle(VehicleRef::Listed(3), 1, VehicleField::TyreStiffness);
        assert_eq!(e.param(), Some(&want));
        assert!(
            e.to_string().starts_with("invalid tyre stiffness of axle 1 of vehicle 3: "),
            "{e}"
        );
        p.axles.truncate(1);
        assert!(p.validate(&VehicleRef::Unnamed).unwrap_err().to_string().contains("2 to 6"));
    }

    #[test]
    fn extreme_parameters_are_refused_naming_the_parameter() {
        // Each of these once reached `prepare` and panicked on a "singular" condensed matrix.
        let tr = Trajectory::Constant { speed: 20.0, entry_time: 0.0 };
        let check = |p: RigidBodyParams, axle: Option<usize>, field: VehicleField| {
            let e = RigidBodyVehicle::with_ref(&p, tr.clone(), 0, VehicleRef::Listed(1));
            let e = e.unwrap_err();
            let want = Param::Vehicle { vehicle: VehicleRef::Listed(1), axle, field };
            assert!(e.is_bad_input() && e.param() == Some(&want), "{e}");
        };
        let mut p = two_axle();
        p.axles[0].load = 1e15;
        check(p, Some(0), VehicleField::Load);
        let mut p = two_axle();
        p.pitch_inertia = 1e300;
        p.roll_inertia = 1e300;
        check(p, None, VehicleField::PitchInertia);
        let mut p = two_axle();
        p.axles[1].tyre_damping = 1e300;
        check(p, Some(1), VehicleField::TyreDamping);
        // A rear suspension 1e-300 N/m: the body is held in bounce, pitch and roll by the front
        // axle alone, a singular layout; the error names the vehicle's axle layout.
        let mut p = two_axle();
        p.axles[1].suspension_stiffness = 1e-300;
        check(p, None, VehicleField::Axles);
        // The largest accepted values build and step.
        let mut p = two_axle();
        p.pitch_inertia = MAX_INERTIA;
        p.roll_inertia = MAX_INERTIA;
        p.axles[0].tyre_stiffness = MAX_STIFFNESS;
        let mut v = RigidBodyVehicle::new(&p, tr.clone(), 0).unwrap();
        let mut f = vec![0.0; 4];
        v.settle(&[0.0; 4], &mut f);
        v.trial(1e-3, &[1e-3; 4], &[0.0; 4], &mut f);
        assert!(f.iter().all(|x| x.is_finite()), "{f:?}");
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn inv3_is_scale_invariant() {
        // Bounce, pitch and roll rows in wildly different units: the unit-diagonal test accepts
        // the matrix and the inverse is accurate to round-off.
        let base = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let d = [1e-150, 1.0, 1e150];
        let m: [[f64; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| base[i][j] * d[i] * d[j]));
        let inv = inv3(&m).unwrap();
        let bi = inv3(&base).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((inv[i][j] * d[i] * d[j] / bi[i][j] - 1.0).abs() < 1e-13);
            }
        }
        // Rank 2: refused whatever the scale.
        let r2 = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [3.0, 6.0, 10.0]];
        assert!(inv3(&r2).is_none());
        assert!(inv3(&r2.map(|r| r.map(|v| v * 1e200))).is_none());
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn inv3_inverts() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let i = inv3(&m).unwrap();
        for (a, row) in m.iter().enumerate() {
            for b in 0..3 {
                let s: f64 = (0..3).map(|k| row[k] * i[k][b]).sum();
                assert!((s - if a == b { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
    }
}
