//! The contracts between the stages of a crossing: how a vehicle moves along the road
//! ([`Trajectory`]), what the road surface looks like ([`Road`]), and how a vehicle exchanges
//! forces and displacements with the deck at its contact points ([`Vehicle`]).
//!
//! The coupled solver owns the bridge and the road; it asks each vehicle where its contacts are,
//! hands it the road input under each contact, and receives the contact forces back.

/// Longitudinal motion of a vehicle's front axle. `x = 0` is the left support of the bridge; a
/// vehicle moves in +x.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// Constant speed: `x = speed · (t − entry_time)`.
    Constant {
        /// m/s, positive.
        speed: f64,
        /// s: when the front axle reaches `x = 0`.
        entry_time: f64,
    },
    /// Positions sampled at increasing times (e.g. the cellular automaton's updates), linearly
    /// interpolated between samples and extrapolated at the end speeds outside them. Linear
    /// interpolation keeps the motion monotone, which a cubic through the CA's integer speeds
    /// would not.
    Sampled {
        /// s, strictly increasing, at least two.
        t: Vec<f64>,
        /// m, non-decreasing.
        x: Vec<f64>,
    },
    /// Positions sampled at increasing times joined by a monotone C¹ piecewise cubic Hermite
    /// interpolant: Fritsch & Carlson's (1980) construction with the harmonic-mean knot slopes
    /// of Fritsch & Butland (1984), the PCHIP rule. Position and speed are continuous, the
    /// position never decreases (each knot slope is at most three times either neighbouring
    /// secant, inside Fritsch & Carlson's monotone region), a vehicle standing between two
    /// knots stands still, and constant-speed data are reproduced exactly. Outside the knots it
    /// is extrapolated at the end segments' mean speeds (the end slopes), so the speed stays
    /// continuous there too.
    Monotone {
        /// s, strictly increasing, at least two.
        t: Vec<f64>,
        /// m, non-decreasing.
        x: Vec<f64>,
    },
}

impl Trajectory {
    /// Front-axle position (m) at time `t` (s).
    pub fn position(&self, t: f64) -> f64 {
        match self {
            Trajectory::Constant { speed, entry_time } => speed * (t - entry_time),
            Trajectory::Sampled { t: ts, x } => {
                let k = segment(ts, t);
                let s = (x[k + 1] - x[k]) / (ts[k + 1] - ts[k]);
                x[k] + s * (t - ts[k])
            }
            Trajectory::Monotone { t: ts, x } => monotone(ts, x, t).0,
        }
    }

    /// Speed (m/s) at time `t` (s); on a knot of a sampled trajectory, the speed after it.
    pub fn speed(&self, t: f64) -> f64 {
        match self {
            Trajectory::Constant { speed, .. } => *speed,
            Trajectory::Sampled { t: ts, x } => {
                let k = segment(ts, t);
                (x[k + 1] - x[k]) / (ts[k + 1] - ts[k])
            }
            Trajectory::Monotone { t: ts, x } => monotone(ts, x, t).1,
        }
    }

    /// Front-axle position (m) and speed (m/s) at `t` (s) in one evaluation: the same values
    /// as [`Trajectory::position`] and [`Trajectory::speed`].
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            Trajectory::Constant { speed, entry_time } => (speed * (t - entry_time), *speed),
            Trajectory::Sampled { t: ts, x } => {
                let k = segment(ts, t);
                let s = (x[k + 1] - x[k]) / (ts[k + 1] - ts[k]);
                (x[k] + s * (t - ts[k]), s)
            }
            Trajectory::Monotone { t: ts, x } => monotone(ts, x, t),
        }
    }

    /// The knots `(t, x)` of a sampled or monotone trajectory; `None` for a constant one.
    pub fn knots(&self) -> Option<(&[f64], &[f64])> {
        match self {
            Trajectory::Constant { .. } => None,
            Trajectory::Sampled { t, x } | Trajectory::Monotone { t, x } => Some((t, x)),
        }
    }
}

/// Mean speed over segment `k`.
#[inline]
fn secant(ts: &[f64], xs: &[f64], k: usize) -> f64 {
    (xs[k + 1] - xs[k]) / (ts[k + 1] - ts[k])
}

/// Speed of the monotone interpolant at knot `k`: the end segments' secants at the ends, else
/// the weighted harmonic mean of the two neighbouring secants (0 when either is 0).
fn knot_slope(ts: &[f64], xs: &[f64], k: usize) -> f64 {
    let n = ts.len();
    if k == 0 {
        return secant(ts, xs, 0);
    }
    if k + 1 >= n {
        return secant(ts, xs, n - 2);
    }
    let (d0, d1) = (secant(ts, xs, k - 1), secant(ts, xs, k));
    if d0 == d1 {
        // Constant speed across the knot: exactly that speed (the mean below could round).
        return d1;
    }
    if d0 * d1 <= 0.0 {
        // A stop on either side (or a reversal, which non-decreasing data do not have).
        return 0.0;
    }
    let (h0, h1) = (ts[k] - ts[k - 1], ts[k + 1] - ts[k]);
    let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
    (w0 + w1) / (w0 / d0 + w1 / d1)
}

/// Position and speed of the monotone interpolant at `t`.
pub(crate) fn monotone(ts: &[f64], xs: &[f64], t: f64) -> (f64, f64) {
    let n = ts.len();
    debug_assert!(n >= 2 && xs.len() == n, "a monotone trajectory needs two samples");
    let k = segment(ts, t);
    let d = secant(ts, xs, k);
    let chord = xs[k] + d * (t - ts[k]);
    if t <= ts[0] || t >= ts[n - 1] {
        // Straight on at the end slope (the end segment's secant).
        return (chord, d);
    }
    // Hermite form written as the chord plus two corrections proportional to each end
    // slope's departure from the chord: equal slopes give the chord itself, bit for bit.
    let (e0, e1) = (knot_slope(ts, xs, k) - d, knot_slope(ts, xs, k + 1) - d);
    if e0 == 0.0 && e1 == 0.0 {
        return (chord, d);
    }
    let h = ts[k + 1] - ts[k];
    let s = (t - ts[k]) / h;
    let r = 1.0 - s;
    let x = chord + h * s * r * (e0 * r - e1 * s);
    let v = d + e0 * r * (1.0 - 3.0 * s) + e1 * s * (3.0 * s - 2.0);
    // The exact cubic stays within the segment's end positions; clamping removes rounding.
    (x.clamp(xs[k], xs[k + 1]), v.max(0.0))
}

/// Index `k` of the segment `[ts[k], ts[k+1]]` used for time `t` (the first or last segment
/// outside the sampled range).
fn segment(ts: &[f64], t: f64) -> usize {
    let n = ts.len();
    debug_assert!(n >= 2, "a sampled trajectory needs two samples");
    match ts.partition_point(|&tk| tk <= t) {
        0 => 0,
        p if p >= n => n - 2,
        p => p - 1,
    }
}

/// A vehicle's lateral motion: the `y` of its centreline (m from the deck centreline, `+y` the
/// vehicle's left) and its lane, in time. Between lane changes it stays put; a change moves it
/// across in `duration` seconds along the smooth step `3s² − 2s³` (position and lateral speed
/// continuous), and its wheels' road input blends the two lanes' wheel tracks with the same
/// weight, so a lane change is felt as a continuous move across the road.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LateralPath {
    /// m: centreline `y` before the first change.
    pub y0: f64,
    /// Lane before the first change; `None`: the lane of each contact's own track.
    pub lane0: Option<usize>,
    /// The lane changes, in time order.
    pub changes: Vec<LaneChange>,
}

/// One lane change of a [`LateralPath`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneChange {
    /// s: when the move across starts.
    pub t_start: f64,
    /// s: how long it takes (> 0).
    pub duration: f64,
    /// The lane moved into.
    pub lane: usize,
    /// m: that lane's centre.
    pub y: f64,
}

/// Where a vehicle is across the road at one instant ([`LateralPath::at`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralState {
    /// m: centreline `y`.
    pub y: f64,
    /// Lane left (or held); `None`: each contact's own track's lane.
    pub from: Option<usize>,
    /// Lane being entered (the same as `from` outside a change).
    pub to: Option<usize>,
    /// Weight of `to` in the road input, in `[0, 1]`.
    pub blend: f64,
}

/// A path that never moves: the centreline of the deck, each contact on its own track.
pub static CENTRELINE: LateralPath = LateralPath { y0: 0.0, lane0: None, changes: Vec::new() };

impl LateralPath {
    /// Fixed at `y` (m) in `lane`.
    pub fn in_lane(lane: usize, y: f64) -> Self {
        Self { y0: y, lane0: Some(lane), changes: Vec::new() }
    }

    /// Fixed at `y` (m), each contact on its own track.
    pub fn fixed(y: f64) -> Self {
        Self { y0: y, lane0: None, changes: Vec::new() }
    }

    /// The state at `t` (s).
    pub fn at(&self, t: f64) -> LateralState {
        let (mut y, mut lane) = (self.y0, self.lane0);
        for c in &self.changes {
            if t < c.t_start {
                break;
            }
            if t < c.t_start + c.duration {
                let s = (t - c.t_start) / c.duration;
                let b = s * s * (3.0 - 2.0 * s);
                return LateralState {
                    y: y + b * (c.y - y),
                    from: lane,
                    to: Some(c.lane),
                    blend: b,
                };
            }
            y = c.y;
            lane = Some(c.lane);
        }
        LateralState { y, from: lane, to: lane, blend: 0.0 }
    }
}

/// The road surface seen by the wheels: elevation (m, up positive) and slope `dh/dx` along a
/// wheel track, on the bridge and on the rigid approach and exit roads alike.
///
/// Tracks are numbered `2 · lane + side` with side 0 the left and 1 the right wheel path; a road
/// that models fewer tracks maps the others onto its own (documented by the implementation).
pub trait Road: Sync {
    /// `(h, dh/dx)` of track `track` at `x` (m). Errors when `x` lies outside a finite profile.
    fn elevation(&self, track: usize, x: f64) -> Result<(f64, f64), crate::SimError>;
}

/// A perfectly smooth deck and road.
#[derive(Clone, Copy, Debug, Default)]
pub struct SmoothRoad;

impl Road for SmoothRoad {
    fn elevation(&self, _track: usize, _x: f64) -> Result<(f64, f64), crate::SimError> {
        Ok((0.0, 0.0))
    }
}

/// A vehicle (or any moving load) as the coupled solver sees it.
///
/// Contact `j` sits `contact_offset(j)` metres behind the front axle on track `contact_track(j)`.
/// The *road input* under a contact is `r = w − h`: deck deflection (down, 0 off the bridge) minus
/// road elevation (up), so positive `r` moves the contact down; its rate `ṙ` includes the
/// convective part `v ∂(w − h)/∂x`. The vehicle's own DOFs are measured from its static
/// equilibrium on a flat rigid road, so gravity does not enter its dynamics.
///
/// One time step is a sequence of `trial` calls (the solver iterates the wheel–deck coupling
/// to convergence) followed by one `commit`. A trial always starts from the committed state.
pub trait Vehicle: Send {
    /// Number of contact points (wheels).
    fn n_contacts(&self) -> usize;
    /// Distance (m, ≥ 0) of contact `j` behind the front axle.
    fn contact_offset(&self, j: usize) -> f64;
    /// Wheel track of contact `j` (see [`Road`]).
    fn contact_track(&self, j: usize) -> usize;
    /// Static load (N, down positive) of contact `j`: what it exerts at rest on a flat road.
    fn static_load(&self, j: usize) -> f64;
    /// The vehicle's longitudinal motion.
    fn trajectory(&self) -> &Trajectory;
    /// Put the vehicle at rest in static equilibrium with road inputs `r` (m, one per contact),
    /// and write the resulting contact forces (N, down) into `force`.
    fn settle(&mut self, r: &[f64], force: &mut [f64]);
    /// Advance from the committed state by `dt` (s) to the given road inputs at the end of the
    /// step, `r` (m) and `rdot` (m/s), one per contact; write the contact forces on the deck at the
    /// end of the step (N, down, static load included) into `force`. Does not commit.
    fn trial(&mut self, dt: f64, r: &[f64], rdot: &[f64], force: &mut [f64]);
    /// Accept the last trial as the new committed state.
    fn commit(&mut self);
    /// Number of contact-loss events so far (a contact whose force would have become a pull).
    fn contact_losses(&self) -> u64 {
        0
    }
    /// m: lateral offset of contact `j` from the vehicle's centreline (`+y` the left).
    /// Required, like [`Vehicle::lateral_path`], so that a wrapper cannot silently move the
    /// vehicle it wraps onto the centreline.
    fn contact_lateral(&self, j: usize) -> f64;
    /// The vehicle's lateral motion ([`CENTRELINE`] for one that stays on the deck's
    /// centreline).
    fn lateral_path(&self) -> &LateralPath;
    /// Distance (m, ≥ 0) of the rearmost contact behind the front axle: the vehicle has left
    /// the deck once its front is this far past the far end.
    fn rear_offset(&self) -> f64 {
        (0..self.n_contacts()).map(|j| self.contact_offset(j)).fold(0.0, f64::max)
    }
}

/// Any vehicle, moved across the deck along a given lateral path (`daf pass`'s
/// `lateral_position`): every other behaviour is the wrapped vehicle's.
pub struct Positioned {
    vehicle: Box<dyn Vehicle>,
    path: LateralPath,
}

impl Positioned {
    /// `vehicle` moving along `path`.
    pub fn new(vehicle: Box<dyn Vehicle>, path: LateralPath) -> Self {
        Self { vehicle, path }
    }
}

impl Vehicle for Positioned {
    fn n_contacts(&self) -> usize {
        self.vehicle.n_contacts()
    }
    fn contact_offset(&self, j: usize) -> f64 {
        self.vehicle.contact_offset(j)
    }
    fn contact_track(&self, j: usize) -> usize {
        self.vehicle.contact_track(j)
    }
    fn static_load(&self, j: usize) -> f64 {
        self.vehicle.static_load(j)
    }
    fn trajectory(&self) -> &Trajectory {
        self.vehicle.trajectory()
    }
    fn settle(&mut self, r: &[f64], force: &mut [f64]) {
        self.vehicle.settle(r, force)
    }
    fn trial(&mut self, dt: f64, r: &[f64], rdot: &[f64], force: &mut [f64]) {
        self.vehicle.trial(dt, r, rdot, force)
    }
    fn commit(&mut self) {
        self.vehicle.commit()
    }
    fn contact_losses(&self) -> u64 {
        self.vehicle.contact_losses()
    }
    fn contact_lateral(&self, j: usize) -> f64 {
        self.vehicle.contact_lateral(j)
    }
    fn lateral_path(&self) -> &LateralPath {
        &self.path
    }
    fn rear_offset(&self) -> f64 {
        self.vehicle.rear_offset()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lane change moves smoothly: at rest before, halfway at mid-change with the blend ½,
    /// in the new lane after; lateral speed continuous (zero at both ends of the move).
    #[test]
    fn lane_change_moves_across_smoothly() {
        let mut p = LateralPath::in_lane(0, -3.75);
        p.changes.push(LaneChange { t_start: 2.0, duration: 1.0, lane: 1, y: 0.0 });
        assert_eq!(p.at(1.9), LateralState { y: -3.75, from: Some(0), to: Some(0), blend: 0.0 });
        let mid = p.at(2.5);
        assert!((mid.y + 1.875).abs() < 1e-12 && (mid.blend - 0.5).abs() < 1e-12);
        assert_eq!((mid.from, mid.to), (Some(0), Some(1)));
        assert_eq!(p.at(3.0), LateralState { y: 0.0, from: Some(1), to: Some(1), blend: 0.0 });
        let speed = |t: f64| (p.at(t + 1e-7).y - p.at(t - 1e-7).y) / 2e-7;
        assert!(speed(2.0 + 1e-6).abs() < 1e-3 && speed(3.0 - 1e-6).abs() < 1e-3);
        assert!((speed(2.5) - 1.5 * 3.75).abs() < 1e-5, "peak lateral speed 1.5 Δy/T");
    }

    #[test]
    fn sampled_trajectory_interpolates_and_extrapolates() {
        let tr = Trajectory::Sampled { t: vec![0.0, 1.0, 2.0], x: vec![0.0, 10.0, 30.0] };
        assert_eq!(tr.position(0.5), 5.0);
        assert_eq!(tr.speed(0.5), 10.0);
        assert_eq!(tr.position(1.5), 20.0);
        assert_eq!(tr.speed(1.0), 20.0);
        assert_eq!(tr.position(3.0), 50.0);
        assert_eq!(tr.position(-1.0), -10.0);
    }

    /// Knots of a CA-like motion: whole cells of 7.5 m per 1 s update, with a stop, a jump
    /// from 0 to 5 cells and uneven steps in time.
    fn ca_knots() -> (Vec<f64>, Vec<f64>) {
        let t = vec![-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.5, 7.0, 8.0];
        let cells = [0.0, 3.0, 7.0, 7.0, 7.0, 12.0, 16.0, 17.0, 21.0, 25.0];
        (t, cells.iter().map(|c| 7.5 * c - 100.0).collect())
    }

    #[test]
    fn monotone_trajectory_reproduces_its_knots() {
        let (t, x) = ca_knots();
        let tr = Trajectory::Monotone { t: t.clone(), x: x.clone() };
        for (&tk, &xk) in t.iter().zip(&x) {
            assert_eq!(tr.position(tk), xk, "t = {tk}");
        }
    }

    /// Speed continuous at every knot: the speeds ε = 1e-9 s either side agree within 1e-5 m/s
    /// (the cubics' accelerations here stay below ~300 m/s², so ε moves the speed by < 3e-7;
    /// the linear interpolant jumps by 7.5 to 37.5 m/s at these knots).
    #[test]
    fn monotone_trajectory_speed_is_continuous_at_knots() {
        let (t, x) = ca_knots();
        let tr = Trajectory::Monotone { t: t.clone(), x };
        let eps = 1e-9;
        for &tk in &t {
            let (before, at, after) = (tr.speed(tk - eps), tr.speed(tk), tr.speed(tk + eps));
            assert!((before - after).abs() < 1e-5, "t = {tk}: {before} vs {after}");
            assert!((at - after).abs() < 1e-5, "t = {tk}: {at} vs {after}");
            // The position's difference quotient agrees with the speed (C¹, not just a
            // continuous speed function beside the position).
            let fd = (tr.position(tk + 1e-6) - tr.position(tk - 1e-6)) / 2e-6;
            assert!((fd - at).abs() < 1e-3, "t = {tk}: slope {fd}, speed {at}");
        }
        // The linear interpolant, for contrast, jumps (4 − 3 cells per update = 7.5 m/s).
        let (t, x) = ca_knots();
        let lin = Trajectory::Sampled { t, x };
        assert!((lin.speed(-eps) - lin.speed(eps)).abs() > 7.0);
    }

    #[test]
    fn monotone_trajectory_never_goes_back_and_stops_where_the_ca_stops() {
        let (t, x) = ca_knots();
        let tr = Trajectory::Monotone { t: t.clone(), x: x.clone() };
        let mut last = f64::NEG_INFINITY;
        for i in 0..=10_000 {
            let ti = -2.0 + 11.0 * i as f64 / 10_000.0;
            let p = tr.position(ti);
            assert!(p >= last, "t = {ti}: {p} after {last}");
            assert!(tr.speed(ti) >= 0.0);
            last = p;
        }
        // Knots 2, 3 and 4 (t = 1 … 3 s) hold the same position: the vehicle stands still.
        for s in [1.0, 1.5, 2.0, 2.7, 3.0] {
            assert_eq!(tr.position(s), x[3], "t = {s}");
            assert_eq!(tr.speed(s), 0.0, "t = {s}");
        }
    }

    #[test]
    fn monotone_trajectory_reproduces_constant_speed_exactly() {
        let t: Vec<f64> = (0..12).map(|k| -1.0 + k as f64).collect();
        let x: Vec<f64> = t.iter().map(|&t| 30.0 * t - 40.0).collect();
        let cubic = Trajectory::Monotone { t: t.clone(), x: x.clone() };
        let linear = Trajectory::Sampled { t, x };
        for i in 0..=1000 {
            let ti = -3.0 + 16.0 * i as f64 / 1000.0;
            assert_eq!(cubic.position(ti), linear.position(ti), "t = {ti}");
            assert_eq!(cubic.speed(ti), 30.0, "t = {ti}");
        }
    }

    /// `at` gives `position` and `speed` bit for bit, for every kind of trajectory.
    #[test]
    fn at_is_position_and_speed() {
        let (t, x) = ca_knots();
        let kinds = [
            Trajectory::Constant { speed: 23.5, entry_time: 0.7 },
            Trajectory::Sampled { t: t.clone(), x: x.clone() },
            Trajectory::Monotone { t, x },
        ];
        for tr in &kinds {
            for i in 0..=2000 {
                let ti = -2.0 + 11.0 * i as f64 / 2000.0;
                assert_eq!(tr.at(ti), (tr.position(ti), tr.speed(ti)), "{tr:?} at {ti}");
            }
        }
    }

    #[test]
    fn constant_trajectory() {
        let tr = Trajectory::Constant { speed: 20.0, entry_time: 1.0 };
        assert_eq!(tr.position(0.0), -20.0);
        assert_eq!(tr.position(2.5), 30.0);
    }
}
