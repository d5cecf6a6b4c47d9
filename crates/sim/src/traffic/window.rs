//! One traffic sample for the study: the automaton warms up, then a window of `duration`
//! seconds starts, and every vehicle that loads the bridge or its approach during the window
//! is returned with its trajectory in bridge coordinates.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use rand::rngs::ChaCha8Rng;
use rand::{Rng, RngExt};

use super::ca::{Automaton, CaVehicle};
use super::config::{Boundary, Traffic, WindowStart, road_cells};
use super::ring::place_on_ring;
use crate::error::{DeckParam, SolverParam, TrafficParam};
use crate::{SimError, Trajectory};

/// A vehicle of a sample.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowVehicle {
    /// Unique within the sample, increasing in order of entry onto the road.
    pub id: u64,
    /// Index into the traffic's classes (`Traffic::classes`).
    pub class: usize,
    /// Lane while it is on the bridge and its approach (0 = slow lane).
    pub lane: usize,
    /// Front-axle motion: `x` m from the left support (+x the direction of travel), `t` s from
    /// the window start; a [`Trajectory::Monotone`] through one knot per automaton update, from
    /// one update before the window to one after it (position and speed continuous).
    pub trajectory: Trajectory,
    /// Its lane changes over the trajectory's knots, in time order.
    pub lane_changes: Vec<LaneSwitch>,
}

/// A lane change of a [`WindowVehicle`]: the automaton moved it from lane `from` to lane `to`
/// in the update that starts at `t_start` (s from the window start).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneSwitch {
    /// s: start of the update in which it changed lane.
    pub t_start: f64,
    /// Lane left.
    pub from: usize,
    /// Lane entered.
    pub to: usize,
}

/// Counters of a sample, for diagnostics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrafficStats {
    /// Simulated time from the start of the automaton to the window start, s.
    pub start_time: f64,
    /// Updates after the warm-up spent waiting for a window that meets `window_start` and
    /// `min_vehicles`.
    pub waited_steps: u64,
    /// Candidate windows refused because fewer than `min_vehicles` vehicles reached the deck.
    pub windows_skipped: u64,
    /// Vehicles that entered the road (open) or were placed (ring).
    pub entered: u64,
    /// Vehicles that left an open road.
    pub exited: u64,
    /// Lane changes over the whole run.
    pub lane_changes: u64,
    /// Longest queue of arrivals waiting for room at the entry of a lane: a queue that keeps
    /// growing means the flow asked for exceeds what the lane can carry.
    pub max_queue: usize,
    /// Vehicles still waiting to enter when the window was taken.
    pub queued_at_end: usize,
    /// Returned vehicles that changed lane while on the bridge or its approach (only possible
    /// with `lane_change_on_bridge = true`; their `lane` is the one they entered it in).
    pub lane_changes_on_bridge: u64,
}

/// A traffic sample: the window's vehicles and its counters.
#[derive(Clone, Debug, PartialEq)]
pub struct TrafficSample {
    /// Length of the window, s (`duration` rounded up to whole updates).
    pub duration: f64,
    /// The vehicles, by increasing id.
    pub vehicles: Vec<WindowVehicle>,
    /// Counters.
    pub stats: TrafficStats,
}

/// Where the road lies relative to the bridge.
pub(super) struct Geometry {
    /// Road position of the left support, m from the start of cell 0.
    bridge_start: f64,
    /// Ring circumference, m (0 on an open road).
    ring: f64,
    cell: f64,
}

impl Geometry {
    /// Bridge coordinate of the front bumper of a vehicle whose front is in `front`.
    pub(super) fn front_x(&self, front: usize) -> f64 {
        let x = (front as f64 + 1.0) * self.cell - self.bridge_start;
        if self.ring > 0.0 {
            // Measured the short way round, so the bridge sits in the middle of the range.
            let half = 0.5 * self.ring;
            (x + half).rem_euclid(self.ring) - half
        } else {
            x
        }
    }
}

/// Check the geometry and build the automaton in its initial state.
pub(super) fn build<R: Rng + ?Sized>(
    traffic: &Traffic,
    span: f64,
    approach: f64,
    rng: &mut R,
) -> Result<(Automaton, Geometry), SimError> {
    let c = &traffic.config;
    if !(span.is_finite() && span > 0.0) {
        return Err(SimError::invalid(DeckParam::Span, format!("must be positive, got {span}")));
    }
    if !(approach.is_finite() && approach >= 0.0) {
        return Err(SimError::invalid(
            SolverParam::ApproachLength,
            format!("must be non-negative, got {approach}"),
        ));
    }
    let lc = c.cell_length;
    let vmax = *c.max_speed.iter().max().expect("validated") as f64;
    let vmin = *c.max_speed.iter().min().expect("validated") as f64;
    let longest = traffic.classes.iter().map(|k| k.length).fold(0.0, f64::max);
    // A vehicle may travel vmax cells per update: the buffer of updates around the window.
    let reach = (traffic.window_steps as f64 + 2.0) * vmax * lc;
    let (mut ca, geo) = match c.boundary {
        Boundary::Open => {
            let need_up = approach + 2.0 * vmax * lc + longest;
            if c.upstream_length < need_up {
                return Err(SimError::invalid(
                    TrafficParam::UpstreamLength,
                    format!("must be at least {need_up} m (approach, two updates and a vehicle)"),
                ));
            }
            let need_down = 2.0 * vmax * lc + longest;
            if c.downstream_length < need_down {
                return Err(SimError::invalid(
                    TrafficParam::DownstreamLength,
                    format!("must be at least {need_down} m (two updates and a vehicle)"),
                ));
            }
            let length = c.upstream_length + span + c.downstream_length;
            road_cells(DeckParam::Span, span, lc, c.lanes)?;
            road_cells(TrafficParam::UpstreamLength, length, lc, c.lanes)?;
            let cells = (length / lc).ceil() as usize;
            // The road must fill before a window can be steady: one crossing at the slowest
            // lane's top speed is the least warm-up.
            let fill = cells as f64 * lc / (vmin * lc / c.time_step);
            if c.warmup < fill {
                return Err(SimError::invalid(
                    TrafficParam::Warmup,
                    format!("must be at least {fill} s, the time to drive the {length} m road"),
                ));
            }
            let mut ca = Automaton::new(cells, false, &c.max_speed, c.slowdown, c.lane_change);
            ca.set_keep_slow(c.keep_slow);
            (ca, Geometry { bridge_start: c.upstream_length, ring: 0.0, cell: lc })
        }
        Boundary::Ring => {
            let cells = (c.ring_length / lc).floor() as usize;
            let ring = cells as f64 * lc;
            let need = 2.0 * (approach + span + longest + reach);
            if ring < need {
                return Err(SimError::invalid(
                    TrafficParam::RingLength,
                    format!(
                        "must be at least {need} m so that no vehicle meets the bridge twice in a \
                         window"
                    ),
                ));
            }
            let mut ca = Automaton::new(cells, true, &c.max_speed, c.slowdown, c.lane_change);
            ca.set_keep_slow(c.keep_slow);
            (ca, Geometry { bridge_start: 0.0, ring, cell: lc })
        }
    };
    if !c.lane_change_on_bridge {
        // Cells that overlap the approach or the bridge.
        let frozen: Vec<usize> = (0..ca.cells())
            .filter(|&cell| {
                let hi = geo.front_x(cell);
                let lo = hi - lc;
                hi > -approach && lo < span
            })
            .collect();
        ca.freeze_cells(frozen);
    }
    if c.boundary == Boundary::Ring {
        for (lane, &k) in c.density.iter().enumerate() {
            let n = (k * geo.ring / 1000.0).round() as usize;
            let classes: Vec<usize> = (0..n).map(|_| traffic.class_for(rng.random())).collect();
            let lengths: Vec<u32> = classes.iter().map(|&k| traffic.classes[k].cells).collect();
            place_on_ring(&mut ca, lane, &lengths, &classes, rng)?;
        }
    }
    Ok((ca, geo))
}

/// Arrivals at the upstream end of an open road: per lane, shifted-exponential headways
/// `h = min_headway + Exp(mean − min_headway)` with `mean = 3600 / flow`; each arrival waits in
/// a queue until its lane's entry cells are free.
pub(super) struct Arrivals {
    next: Vec<f64>,
    queue: Vec<VecDeque<usize>>,
    max_queue: usize,
}

impl Arrivals {
    pub(super) fn new<R: Rng + ?Sized>(traffic: &Traffic, rng: &mut R) -> Self {
        let c = &traffic.config;
        let next = c.flow.iter().map(|&q| headway(q, c.min_headway, rng)).collect();
        Self { next, queue: vec![VecDeque::new(); c.lanes], max_queue: 0 }
    }

    /// Queue every arrival up to time `t`, then let the head of each lane's queue in if there
    /// is room.
    pub(super) fn admit<R: Rng + ?Sized>(
        &mut self,
        traffic: &Traffic,
        ca: &mut Automaton,
        t: f64,
        rng: &mut R,
    ) {
        let c = &traffic.config;
        for lane in 0..c.lanes {
            while self.next[lane] <= t {
                self.queue[lane].push_back(traffic.class_for(rng.random()));
                self.next[lane] += headway(c.flow[lane], c.min_headway, rng);
            }
            if let Some(&class) = self.queue[lane].front() {
                let cells = traffic.classes[class].cells;
                // Enter at the lane's top speed, capped by the gap ahead.
                let vmax = ca.max_speed(lane);
                if ca.insert(lane, cells as usize - 1, cells, vmax, class).is_some() {
                    self.queue[lane].pop_front();
                }
            }
            self.max_queue = self.max_queue.max(self.queue[lane].len());
        }
    }

    pub(super) fn queued(&self) -> usize {
        self.queue.iter().map(VecDeque::len).sum()
    }
}

/// A headway, s, for a flow of `q` veh/h (infinite when the lane is empty).
fn headway<R: Rng + ?Sized>(q: f64, min: f64, rng: &mut R) -> f64 {
    if q <= 0.0 {
        return f64::INFINITY;
    }
    let mean = 3600.0 / q;
    let u: f64 = rng.random();
    // Inverse transform of the exponential; 1 − u lies in (0, 1], so the log is finite.
    min - (mean - min) * (1.0 - u).ln()
}

/// Most vehicle positions (one vehicle at one update) a window may hold: 10⁷ of 48 bytes,
/// about half a gigabyte. The default window holds a few thousand.
const MAX_HELD: usize = 10_000_000;

/// Does a vehicle's body (front bumper at `front`, `length` m long) meet `[lo, hi]`?
fn meets(front: f64, length: f64, lo: f64, hi: f64) -> bool {
    front > lo && front - length < hi
}

/// One traffic sample: warm up, find the window start (`window_start`, `min_vehicles`), and
/// return every vehicle whose body is on the bridge (`0 ..= span`) or on the `approach_length`
/// metres before it at some time in the window, with its front-axle trajectory in bridge
/// coordinates and window time. All random numbers come from `rng`, in a fixed order.
///
/// The automaton takes a 256-bit seed from `rng` (32 bytes, the only draw from it) and runs its
/// own ChaCha8 generator: the sample is a pure function of the caller's stream, and the
/// automaton's loop is compiled (optimised) in this crate whatever crate calls it — generic
/// code would be compiled, unoptimised in a debug build, in the caller's.
pub fn sample_window<R: Rng + ?Sized>(
    traffic: &Traffic,
    span: f64,
    approach_length: f64,
    rng: &mut R,
) -> Result<TrafficSample, SimError> {
    let mut inner = super::own_generator(rng);
    sample_window_with(traffic, span, approach_length, &mut inner)
}

fn sample_window_with(
    traffic: &Traffic,
    span: f64,
    approach_length: f64,
    rng: &mut ChaCha8Rng,
) -> Result<TrafficSample, SimError> {
    let c = &traffic.config;
    let (mut ca, geo) = build(traffic, span, approach_length, rng)?;
    let mut arrivals = match c.boundary {
        Boundary::Open => Some(Arrivals::new(traffic, rng)),
        Boundary::Ring => None,
    };
    let w = traffic.window_steps as usize;
    let first_start = traffic.warmup_steps.max(1);
    let last_start = first_start + traffic.max_wait_steps;
    // Snapshots of updates k0 .. k0 + w + 2: a window starting at k0 + 1 needs one knot before
    // it and one after it.
    let mut buffer: VecDeque<(u64, Vec<CaVehicle>)> = VecDeque::with_capacity((w + 3).min(4096));
    // Vehicle positions held in `buffer`, bounded so that a long window on a crowded road is
    // an error rather than an out-of-memory abort.
    let mut held = 0usize;
    let mut spare: Vec<Vec<CaVehicle>> = Vec::new();
    let mut windows_skipped = 0;
    let mut k: u64 = 0;
    loop {
        if k + 1 >= first_start {
            let mut snap = spare.pop().unwrap_or_default();
            snap.clear();
            snap.extend_from_slice(ca.vehicles());
            held += snap.len();
            buffer.push_back((k, snap));
        }
        if buffer.len() > w + 3 {
            let (_, old) = buffer.pop_front().expect("non-empty");
            held -= old.len();
            spare.push(old);
        }
        if held > MAX_HELD {
            return Err(SimError::invalid(
                TrafficParam::Duration,
                format!(
                    "a window of {} updates holds more than {MAX_HELD} vehicle positions; \
                     shorten the window or lighten the traffic",
                    w
                ),
            ));
        }
        if buffer.len() == w + 3 {
            let t0 = buffer[1].0;
            if t0 > last_start {
                return Err(SimError::invalid(
                    TrafficParam::WindowStart,
                    format!(
                        "no window met window_start = \"{}\" with min_vehicles = {} within \
                         max_wait = {} s after the warm-up (traffic too dense or too sparse)",
                        c.window_start.name(),
                        c.min_vehicles,
                        c.max_wait
                    ),
                ));
            }
            if starts_clear(traffic, &geo, &buffer[1].1, span, approach_length) {
                let vehicles = window_vehicles(traffic, &geo, &buffer, span, approach_length);
                // Count the vehicles that load the deck: front axle past the left support by
                // the end of the window (the others only drive onto the approach).
                let end = w as f64 * c.time_step;
                let loading =
                    vehicles.0.iter().filter(|v| v.trajectory.position(end) > 0.0).count();
                if loading >= c.min_vehicles {
                    let stats = TrafficStats {
                        start_time: t0 as f64 * c.time_step,
                        waited_steps: t0 - first_start,
                        windows_skipped,
                        entered: ca.entered(),
                        exited: ca.exited(),
                        lane_changes: ca.lane_changes(),
                        max_queue: arrivals.as_ref().map_or(0, |a| a.max_queue),
                        queued_at_end: arrivals.as_ref().map_or(0, Arrivals::queued),
                        lane_changes_on_bridge: vehicles.1,
                    };
                    return Ok(TrafficSample {
                        duration: w as f64 * c.time_step,
                        vehicles: vehicles.0,
                        stats,
                    });
                }
                windows_skipped += 1;
            }
        }
        ca.step(rng);
        k += 1;
        if let Some(a) = arrivals.as_mut() {
            a.admit(traffic, &mut ca, k as f64 * c.time_step, rng);
        }
    }
}

/// Is the bridge (and, for [`WindowStart::Empty`], its approach) clear at the window start?
fn starts_clear(
    traffic: &Traffic,
    geo: &Geometry,
    snap: &[CaVehicle],
    span: f64,
    approach: f64,
) -> bool {
    let lo = match traffic.config.window_start {
        WindowStart::Immediate => return true,
        WindowStart::Empty => -approach,
        WindowStart::EmptyBridge => 0.0,
    };
    snap.iter().all(|v| !meets(geo.front_x(v.front), traffic.classes[v.class].length, lo, span))
}

/// The vehicles of the window held in `buffer` (updates `t0 - 1 ..= t0 + w + 1`), and how many
/// of them changed lane in the zone.
fn window_vehicles(
    traffic: &Traffic,
    geo: &Geometry,
    buffer: &VecDeque<(u64, Vec<CaVehicle>)>,
    span: f64,
    approach: f64,
) -> (Vec<WindowVehicle>, u64) {
    let c = &traffic.config;
    let t0 = buffer[1].0;
    let n = buffer.len();
    // id → (class, lane, anchor snapshot) of every vehicle in the zone during an update; a
    // BTreeMap so the output is ordered by id.
    let mut found: BTreeMap<u64, (usize, usize, usize)> = BTreeMap::new();
    let mut changed_in_zone: BTreeSet<u64> = BTreeSet::new();
    for s in 1..n - 2 {
        let (now, next) = (&buffer[s].1, &buffer[s + 1].1);
        // Both snapshots list vehicles by increasing id: walk them together.
        let mut j = 0;
        for a in now {
            while j < next.len() && next[j].id < a.id {
                j += 1;
            }
            let Some(b) = next.get(j).filter(|b| b.id == a.id) else { continue };
            let length = traffic.classes[a.class].length;
            // The motion is monotone: over the update the body sweeps from the rear at the
            // start to the front at the end (measured along the odometer, so a ring's seam
            // does not matter).
            let x_start = geo.front_x(a.front);
            let x_end = x_start + (b.odometer - a.odometer) as f64 * geo.cell;
            if !meets(x_end, length + (x_end - x_start), -approach, span) {
                continue;
            }
            let entry = found.entry(a.id).or_insert((a.class, b.lane, s + 1));
            if entry.1 != b.lane {
                changed_in_zone.insert(a.id);
            }
        }
    }
    // Anchor each trajectory at a snapshot where the vehicle is near the bridge, and follow
    // its odometer from there.
    struct Track {
        id: u64,
        class: usize,
        lane: usize,
        x_anchor: f64,
        odometer: u64,
        t: Vec<f64>,
        x: Vec<f64>,
        lane_now: Option<usize>,
        switches: Vec<LaneSwitch>,
    }
    let mut out: Vec<Track> = found
        .iter()
        .map(|(&id, &(class, lane, anchor))| {
            let a = buffer[anchor].1.iter().find(|v| v.id == id).expect("anchored");
            Track {
                id,
                class,
                lane,
                x_anchor: geo.front_x(a.front) - traffic.classes[class].front_overhang,
                odometer: a.odometer,
                t: Vec::new(),
                x: Vec::new(),
                lane_now: None,
                switches: Vec::new(),
            }
        })
        .collect();
    for (k, snap) in buffer {
        let t = (*k as f64 - t0 as f64) * c.time_step;
        for v in snap {
            if let Ok(i) = out.binary_search_by_key(&v.id, |o| o.id) {
                let o = &mut out[i];
                if let Some(l) = o.lane_now
                    && l != v.lane
                {
                    let t_start = o.t.last().copied().unwrap_or(t - c.time_step);
                    o.switches.push(LaneSwitch { t_start, from: l, to: v.lane });
                }
                o.lane_now = Some(v.lane);
                o.t.push(t);
                o.x.push(o.x_anchor + (v.odometer as f64 - o.odometer as f64) * geo.cell);
            }
        }
    }
    let vehicles = out
        .into_iter()
        .map(|mut o| {
            if o.t.len() == 1 {
                // Cannot happen with validated road lengths; keep the contract (two knots).
                o.t.push(o.t[0] + c.time_step);
                o.x.push(o.x[0]);
            }
            WindowVehicle {
                id: o.id,
                class: o.class,
                lane: o.lane,
                trajectory: Trajectory::Monotone { t: o.t, x: o.x },
                lane_changes: o.switches,
            }
        })
        .collect();
    (vehicles, changed_in_zone.len() as u64)
}
