//! The static screening of long traffic (`docs/screening.md`): the automaton runs a whole day
//! on the open road, the static effect of the traffic at every output is evaluated from exact
//! influence lines whenever a vehicle is on the deck, and each day's largest *events* are kept
//! with their vehicles, so that the coupled dynamics can re-run them.
//!
//! - An **event** is a stretch of time during which some axle is on the deck, from the deck
//!   being clear to its being clear again. Its static maximum at an output is the largest value
//!   over the event.
//! - **Time resolution.** Between two automaton updates every vehicle follows the monotone cubic
//!   trajectory the coupled solver uses ([`crate::Trajectory::Monotone`]); the effects are
//!   sampled so that no vehicle moves more than `dx` metres between samples, and each local
//!   maximum is refined by the vertex of the parabola through it and its neighbours. A peak of
//!   a smooth influence line is then found to a relative error of order `(dx/L)³`.
//! - **Pruning.** An update interval whose upper bound (every wheel at its line's largest value)
//!   cannot beat what the day has already kept is not evaluated: the kept events and the daily
//!   maxima are exactly those of the full evaluation (tested), at a fraction of its cost.

pub mod lines;

use rand::Rng;
use rand::rngs::ChaCha8Rng;

pub use lines::StaticLines;

use crate::SimError;
use crate::Vehicle;
use crate::error::{DeckParam, ScreeningParam, TrafficParam};
use crate::fleet::GvwVariation;
use crate::interface::monotone;
use crate::traffic::{RoadStream, Traffic};

/// A vehicle type as the screening sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenType {
    /// Per wheel: distance behind the front axle (m), lateral offset from the vehicle's
    /// centreline (m, + left), nominal static load (N).
    pub wheels: Vec<(f64, f64, f64)>,
    /// m: front axle to the last axle.
    pub rear: f64,
    /// m: front bumper to the front axle.
    pub front_overhang: f64,
}

impl ScreenType {
    /// N: the nominal gross weight.
    pub fn gvw(&self) -> f64 {
        self.wheels.iter().map(|w| w.2).sum()
    }

    /// The wheels of a built vehicle as the coupled solver loads the deck with them (offset
    /// behind the front axle, lateral offset, static load), `front_overhang` m ahead of its
    /// front axle.
    pub fn of_vehicle(v: &dyn Vehicle, front_overhang: f64) -> Self {
        ScreenType {
            wheels: (0..v.n_contacts())
                .map(|j| (v.contact_offset(j), v.contact_lateral(j), v.static_load(j)))
                .collect(),
            rear: v.rear_offset(),
            front_overhang,
        }
    }
}

/// A vehicle as a feed hands it to the screening at one update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedVehicle {
    /// Identity, increasing with entry into the feed.
    pub id: u64,
    /// Traffic class (its [`ScreenType`] in the screener) for a vehicle without wheels of its
    /// own; 0 otherwise.
    pub class: usize,
    /// Its own wheels: the index returned by [`Screener::add_own`] (a record's vehicle).
    pub own: Option<usize>,
    /// Lane (0 = slow lane).
    pub lane: usize,
    /// m: front-axle position (bridge coordinates).
    pub x: f64,
}

/// Where a screened day's vehicles come from, one update at a time: the cellular automaton
/// ([`screen_day`]) or a weigh-in-motion record's day
/// ([`crate::traffic::wim::WimSource::day_feed`]).
pub trait VehicleFeed {
    /// Advance one update.
    fn step(&mut self);
    /// The vehicles in the feed after the last update, by increasing id (they leave from
    /// anywhere, enter at the end), from before they reach the approach until their last axle
    /// has left the deck.
    fn vehicles(&self) -> &[FeedVehicle];
    /// s: time between updates.
    fn time_step(&self) -> f64;
    /// Updates before the day starts.
    fn warmup_steps(&self) -> u64;
    /// m: most a vehicle moves in one update.
    fn max_travel(&self) -> f64;
    /// Vehicles waiting to enter (a queue at the automaton's entry).
    fn queued(&self) -> usize {
        0
    }
    /// The error when the deck is still never clear an hour after the day's end (`None`: the
    /// feed ends by itself and is followed to the end).
    fn jammed(&self) -> Option<SimError>;
}

/// What to screen and how.
#[derive(Clone, Debug)]
pub struct ScreenOptions {
    /// s: length of the day (automaton time after the warm-up).
    pub day_length: f64,
    /// Events kept per day and ranking group.
    pub top: usize,
    /// Ranking groups: each a set of output indices whose largest value is an event's score
    /// (a location's governing girder, its section, one girder).
    pub groups: Vec<Vec<usize>>,
    /// m: most any vehicle moves between two samples of the effects.
    pub dx: f64,
    /// m: approach before the deck (the dynamic re-run starts when the first vehicle of an event
    /// reaches it).
    pub approach: f64,
    /// Per-vehicle variation of the gross weight (`None`: nominal weights).
    pub gvw: Option<GvwVariation>,
    /// Skip intervals that cannot change the result (`false` only to test that it changes
    /// nothing).
    pub prune: bool,
}

/// A vehicle of a kept event.
#[derive(Clone, Debug, PartialEq)]
pub struct EventVehicle {
    /// Id in the day's automaton run.
    pub id: u64,
    /// Traffic class index.
    pub class: usize,
    /// Lane on the deck (0 = slow lane).
    pub lane: usize,
    /// Gross weight as a multiple of its type's nominal one (1 for a record's vehicle).
    pub gvw_factor: f64,
    /// For a vehicle with wheels of its own (a weigh-in-motion record's), their index
    /// ([`FeedVehicle::own`]: the vehicle's index in the record's source); `class` is then 0.
    pub own: Option<usize>,
    /// s from the start of the day: knots of its front-axle trajectory, one per update, from
    /// before it reached the approach to after it left the deck.
    pub t: Vec<f64>,
    /// m: front-axle positions at the knots (bridge coordinates).
    pub x: Vec<f64>,
}

/// An event's static maximum at one output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// m: the static effect (`−∞` where the event was not evaluated because it could not rank).
    pub value: f64,
    /// s from the start of the day.
    pub t: f64,
    /// Vehicles with an axle on the deck then.
    pub vehicles: usize,
    /// N: their gross weight.
    pub gvw: f64,
}

/// Blocks of a chunk, a span bounded before its blocks (see [`screen_feed`]).
const BLOCKS_PER_CHUNK: usize = 4;

/// m: how far a span's sweeps are widened (far above the interpolation's round-off, far
/// below any element).
const WIDEN: f64 = 1e-6;

/// Knots reserved for a vehicle when it comes near the deck.
const KNOTS: usize = 32;

/// Samples bounded together before they are evaluated (see [`screen_day`]).
const SAMPLES_PER_BLOCK: usize = 6;

const NO_PEAK: Peak = Peak { value: f64::NEG_INFINITY, t: f64::NAN, vehicles: 0, gvw: 0.0 };

/// A kept event.
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenEvent {
    /// s from the start of the day: the first update interval with an axle on the deck.
    pub start: f64,
    /// s: the end of the last such interval.
    pub end: f64,
    /// Its number among all the day's events (0-based, kept or not): an identity that does
    /// not depend on how many events are kept, so that its re-run's road does not either.
    pub ordinal: usize,
    /// Per output.
    pub peaks: Vec<Peak>,
    /// Its vehicles, by id.
    pub vehicles: Vec<EventVehicle>,
}

impl ScreenEvent {
    /// Score of the event in a ranking group: its largest peak there.
    pub fn score(&self, group: &[usize]) -> f64 {
        group.iter().map(|&o| self.peaks[o].value).fold(f64::NEG_INFINITY, f64::max)
    }

    /// s: when the first of its vehicles reaches the approach, rounded down to an update.
    pub fn window_start(&self, approach: f64, time_step: f64) -> f64 {
        let t = self
            .vehicles
            .iter()
            .map(|v| {
                let k = v.x.iter().position(|&x| x >= -approach).unwrap_or(v.x.len() - 1);
                v.t[k.saturating_sub(1)]
            })
            .fold(f64::INFINITY, f64::min);
        (t / time_step).floor() * time_step
    }
}

/// A screened day.
#[derive(Clone, Debug, PartialEq)]
pub struct DayScreen {
    /// Vehicles whose front axle reached the deck during the day.
    pub crossings: u64,
    /// Events in the day.
    pub events: u64,
    /// The kept events, in time order.
    pub kept: Vec<ScreenEvent>,
    /// Per output: the index in `kept` of the day's largest static effect (`None`: no event).
    pub best: Vec<Option<usize>>,
    /// Per ranking group: indices in `kept` of its `top` largest events, largest first.
    pub top: Vec<Vec<usize>>,
    /// Update intervals with an axle on the deck, and those evaluated (a cost figure).
    pub occupied: u64,
    /// Intervals evaluated.
    pub evaluated: u64,
    /// Instants at which the effects were evaluated.
    pub samples: u64,
    /// Most vehicles waiting at the entry.
    pub max_queue: usize,
}

/// A vehicle followed on the road.
struct Tracked {
    id: u64,
    class: usize,
    own: Option<usize>,
    f: f64,
    /// m: front axle to its last axle (its shape's, the same in every lane).
    rear: f64,
    /// Front-axle positions at the last four updates (k−3 … k), and how many are known.
    xs: [f64; 4],
    known: usize,
    lane: usize,
    /// Knots while near the deck.
    t: Vec<f64>,
    x: Vec<f64>,
    /// Lane when it first came near the deck (its lane on it: no lane changes there).
    deck_lane: Option<usize>,
}

/// The open event.
struct Open {
    start: f64,
    end: f64,
    peaks: Vec<Peak>,
    members: Vec<u64>,
    /// Members that have left the road before the event closed.
    departed: Vec<EventVehicle>,
}

fn event_vehicle(t: &Tracked) -> EventVehicle {
    EventVehicle {
        id: t.id,
        class: t.class,
        lane: t.deck_lane.unwrap_or(t.lane),
        gvw_factor: t.f,
        own: t.own,
        t: t.t.clone(),
        x: t.x.clone(),
    }
}

/// Per output, the last two samples of an unbroken run of evaluations (for the refinement).
#[derive(Clone, Copy)]
struct Recent {
    t: [f64; 2],
    v: [f64; 2],
    n: [usize; 2],
    g: [f64; 2],
    len: usize,
}

const RECENT0: Recent = Recent { t: [0.0; 2], v: [0.0; 2], n: [0; 2], g: [0.0; 2], len: 0 };

/// The day's running bests.
struct Bests {
    kept: Vec<ScreenEvent>,
    best: Vec<Option<usize>>,
    top: Vec<Vec<usize>>,
}

impl Bests {
    fn threshold_output(&self, o: usize) -> f64 {
        self.best[o].map_or(f64::NEG_INFINITY, |i| self.kept[i].peaks[o].value)
    }

    fn threshold_group(&self, g: usize, group: &[usize], top: usize) -> f64 {
        if self.top[g].len() < top {
            f64::NEG_INFINITY
        } else {
            self.kept[*self.top[g].last().expect("full")].score(group)
        }
    }

    /// Offer a closed event; keep it if it ranks anywhere (and say whether it did).
    fn offer(&mut self, ev: ScreenEvent, groups: &[Vec<usize>], top: usize) -> bool {
        let idx = self.kept.len();
        let mut used = false;
        for o in 0..ev.peaks.len() {
            let v = ev.peaks[o].value;
            if v > self.threshold_output(o) && v.is_finite() {
                self.best[o] = Some(idx);
                used = true;
            }
        }
        for (g, group) in groups.iter().enumerate() {
            let s = ev.score(group);
            if !s.is_finite() || s <= self.threshold_group(g, group, top) {
                continue;
            }
            let list = &mut self.top[g];
            let kept = &self.kept;
            let pos = list.partition_point(|&i| kept[i].score(group) >= s);
            list.insert(pos, idx);
            list.truncate(top);
            used = true;
        }
        if used {
            self.kept.push(ev);
            if self.kept.len() > 8 * (top * groups.len() + self.best.len()) + 64 {
                self.collect();
            }
        }
        used
    }

    /// Drop the events nothing refers to any more.
    fn collect(&mut self) {
        let mut live = vec![false; self.kept.len()];
        for i in self.best.iter().flatten().chain(self.top.iter().flatten()) {
            live[*i] = true;
        }
        let mut map = vec![usize::MAX; self.kept.len()];
        let mut out = Vec::new();
        for (i, ev) in std::mem::take(&mut self.kept).into_iter().enumerate() {
            if live[i] {
                map[i] = out.len();
                out.push(ev);
            }
        }
        self.kept = out;
        for b in self.best.iter_mut().flatten() {
            *b = map[*b];
        }
        for l in &mut self.top {
            for i in l.iter_mut() {
                *i = map[*i];
            }
        }
    }
}

/// A vehicle's wheels on the deck's tracks: what the evaluation and its bound need.
struct Shape {
    /// Per wheel: distance behind the front axle (m) and nominal static load (N).
    wheels: Vec<(f64, f64)>,
    /// The track of each wheel.
    tracks: Vec<usize>,
    /// Per output: the bound of the nominal vehicle (every wheel at its line's largest value).
    bound: Vec<f64>,
    /// m: front axle to the last axle.
    rear: f64,
    /// N: nominal gross weight.
    gvw: f64,
}

impl Shape {
    fn new(lines: &mut StaticLines, deck: &dyn crate::Deck, ty: &ScreenType, yc: f64) -> Self {
        let tracks: Vec<usize> = ty.wheels.iter().map(|w| lines.track(deck, yc + w.1)).collect();
        let mut bound = vec![0.0; lines.outputs()];
        for (w, &t) in ty.wheels.iter().zip(&tracks) {
            for (bo, m) in bound.iter_mut().zip(lines.max(t)) {
                *bo += w.2 * m;
            }
        }
        Shape {
            wheels: ty.wheels.iter().map(|w| (w.0, w.2)).collect(),
            tracks,
            bound,
            rear: ty.rear,
            gvw: ty.gvw(),
        }
    }
}

/// The deck's static lines and each traffic class's wheel tracks and bounds, built once and
/// shared by every screened day; and the wheels of vehicles that bring their own (a record's).
pub struct Screener {
    lines: StaticLines,
    span: f64,
    types: Vec<ScreenType>,
    /// `[class][lane]`: the class's nominal vehicle in each lane.
    shapes: Vec<Vec<Shape>>,
    /// Vehicles with wheels of their own ([`Screener::add_own`]).
    own: Vec<Shape>,
    /// m: the longest front-to-last-axle distance of any type or own vehicle.
    max_rear: f64,
}

impl Screener {
    /// The screener of `deck`'s outputs at `fractions` for vehicle types `types` (one per
    /// traffic class) in lanes centred at `lanes` (m).
    pub fn new(
        deck: &dyn crate::Deck,
        fractions: &[f64],
        types: Vec<ScreenType>,
        lanes: &[f64],
    ) -> Self {
        let mut lines = StaticLines::new(deck, fractions);
        let shapes = types
            .iter()
            .map(|ty| lanes.iter().map(|&yc| Shape::new(&mut lines, deck, ty, yc)).collect())
            .collect();
        let max_rear = types.iter().map(|t| t.rear).fold(0.0, f64::max);
        Self { lines, span: deck.length(), types, shapes, own: Vec::new(), max_rear }
    }

    /// Register a vehicle with wheels of its own, `ty`, its centre line at `y` m across
    /// `deck` (the deck the screener was built on): its index for [`FeedVehicle::own`].
    /// Lateral positions share a track when equal, so a record whose transverse positions are
    /// written to a few decimals builds few tracks.
    pub fn add_own(&mut self, deck: &dyn crate::Deck, ty: &ScreenType, y: f64) -> usize {
        self.max_rear = self.max_rear.max(ty.rear);
        self.own.push(Shape::new(&mut self.lines, deck, ty, y));
        self.own.len() - 1
    }

    /// Number of outputs (as the coupled solver orders them for the same fractions).
    pub fn outputs(&self) -> usize {
        self.lines.outputs()
    }

    /// Lanes the class types are placed in.
    fn lanes(&self) -> usize {
        self.shapes.first().map_or(0, Vec::len)
    }

    /// Add to `bound` (outputs `live`) the bound of a vehicle of `class` in `lane` whose front
    /// axle sweeps `[x0, x1]` m, its loads scaled by `factor`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_sweep_bound(
        &self,
        class: usize,
        lane: usize,
        x0: f64,
        x1: f64,
        factor: f64,
        live: &[usize],
        bound: &mut [f64],
    ) {
        self.sweep_bound(&self.shapes[class][lane], x0, x1, factor, live, bound);
    }

    fn sweep_bound(
        &self,
        shape: &Shape,
        x0: f64,
        x1: f64,
        factor: f64,
        live: &[usize],
        bound: &mut [f64],
    ) {
        for (w, &track) in shape.wheels.iter().zip(&shape.tracks) {
            self.lines.add_bound(track, x0 - w.0, x1 - w.0, factor * w.1, live, bound);
        }
    }

    /// m: the static effect at the outputs `live` of the wheels of a vehicle of `class` in
    /// `lane` with its front axle at `x_front` m, its loads scaled by `factor`, added to `out`.
    pub fn add_vehicle(
        &self,
        class: usize,
        lane: usize,
        x_front: f64,
        factor: f64,
        live: &[usize],
        out: &mut [f64],
    ) {
        self.add_shape(&self.shapes[class][lane], x_front, factor, live, out);
    }

    fn add_shape(&self, shape: &Shape, x_front: f64, factor: f64, live: &[usize], out: &mut [f64]) {
        let all = live.len() == out.len();
        debug_assert!(live.len() <= out.len());
        for (w, &track) in shape.wheels.iter().zip(&shape.tracks) {
            if all {
                self.lines.add(track, x_front - w.0, factor * w.1, out);
            } else {
                self.lines.add_some(track, x_front - w.0, factor * w.1, live, out);
            }
        }
    }

    /// m: front axle to the last axle of a class's vehicle or of own vehicle `own`.
    fn rear_of(&self, class: usize, own: Option<usize>) -> f64 {
        match own {
            Some(i) => self.own[i].rear,
            None => self.types[class].rear,
        }
    }

    fn shape_of(&self, tr: &Tracked) -> &Shape {
        match tr.own {
            Some(i) => &self.own[i],
            None => {
                let lane = tr.deck_lane.unwrap_or(tr.lane).min(self.lanes() - 1);
                &self.shapes[tr.class][lane]
            }
        }
    }
}

/// The automaton's open road as a [`VehicleFeed`].
struct AutomatonFeed<'a> {
    road: RoadStream<'a>,
    traffic: &'a Traffic,
    /// m: per class, front bumper to front axle.
    overhang: Vec<f64>,
    buf: Vec<FeedVehicle>,
}

impl VehicleFeed for AutomatonFeed<'_> {
    fn step(&mut self) {
        self.road.step();
        self.buf.clear();
        for v in self.road.vehicles() {
            self.buf.push(FeedVehicle {
                id: v.id,
                class: v.class,
                own: None,
                lane: v.lane,
                x: self.road.front_x(v.front) - self.overhang[v.class],
            });
        }
    }
    fn vehicles(&self) -> &[FeedVehicle] {
        &self.buf
    }
    fn time_step(&self) -> f64 {
        self.traffic.config.time_step
    }
    fn warmup_steps(&self) -> u64 {
        self.traffic.warmup_steps
    }
    fn max_travel(&self) -> f64 {
        let c = &self.traffic.config;
        *c.max_speed.iter().max().expect("validated") as f64 * c.cell_length
    }
    fn queued(&self) -> usize {
        self.road.queued()
    }
    fn jammed(&self) -> Option<SimError> {
        Some(SimError::invalid(
            TrafficParam::Flow,
            "the deck was never clear in the hour after the day's end: the traffic is jammed on \
             it (lower the flow)",
        ))
    }
}

/// Screen one day of `traffic` with `screener`. `rng` drives the automaton (32 bytes are
/// drawn), `fleet` the gross-weight factors (one draw per vehicle, in order of entry, when
/// `opts.gvw` is set).
pub fn screen_day<R: Rng + ?Sized>(
    traffic: &Traffic,
    screener: &Screener,
    opts: &ScreenOptions,
    rng: &mut R,
    fleet: &mut ChaCha8Rng,
) -> Result<DayScreen, SimError> {
    let c = &traffic.config;
    if screener.types.len() != traffic.classes.len() {
        return Err(SimError::invalid(TrafficParam::Classes, "one screening type per class"));
    }
    if screener.lanes() < c.lanes {
        return Err(SimError::invalid(DeckParam::LaneCentres, "a centre per lane"));
    }
    check_options(opts)?;
    let road = RoadStream::new(traffic, screener.span, opts.approach, rng)?;
    let overhang = screener.types.iter().map(|t| t.front_overhang).collect();
    let mut feed = AutomatonFeed { road, traffic, overhang, buf: Vec::new() };
    screen_feed(&mut feed, screener, opts, fleet)
}

fn check_options(opts: &ScreenOptions) -> Result<(), SimError> {
    if !(opts.dx.is_finite() && opts.dx > 0.0) {
        return Err(SimError::invalid(ScreeningParam::Dx, "must be positive"));
    }
    Ok(())
}

/// Screen one day of the vehicles of `feed` with `screener` (the automaton's in
/// [`screen_day`], a record's day from [`crate::traffic::wim::WimSource::day_feed`]). `fleet`
/// draws the gross-weight factors of the vehicles without wheels of their own (one draw per
/// vehicle, in order of entry, when `opts.gvw` is set); a vehicle with its own wheels keeps
/// their loads.
pub fn screen_feed<F: VehicleFeed + ?Sized>(
    feed: &mut F,
    screener: &Screener,
    opts: &ScreenOptions,
    fleet: &mut ChaCha8Rng,
) -> Result<DayScreen, SimError> {
    check_options(opts)?;
    let span = screener.span;
    let dt = feed.time_step();
    let no = screener.outputs();
    let margin = 3.0 * feed.max_travel();
    let zone = (-opts.approach - margin, span + screener.max_rear + margin);
    let warm = feed.warmup_steps();
    // A deck never clear for this long after the day's end: traffic jammed on it for good.
    let overrun = opts.day_length + 3600.0;
    let mut tracked: Vec<Tracked> = Vec::new();
    let mut bests =
        Bests { kept: Vec::new(), best: vec![None; no], top: vec![Vec::new(); opts.groups.len()] };
    let mut open: Option<Open> = None;
    let mut prev_clear = false;
    let mut recent = vec![RECENT0; no];
    let mut out = vec![0.0; no];
    let mut ub = vec![0.0; no];
    let mut on_deck: Vec<usize> = Vec::new();
    let mut live: Vec<usize> = Vec::with_capacity(no);
    let mut sub = vec![0.0; no];
    let mut thr = vec![f64::NEG_INFINITY; no];
    let mut thr_group = vec![f64::NEG_INFINITY; opts.groups.len()];
    let mut block_live = true;
    let mut groups_of: Vec<Vec<usize>> = vec![Vec::new(); no];
    for (g, group) in opts.groups.iter().enumerate() {
        for &o in group {
            groups_of[o].push(g);
        }
    }
    let (mut crossings, mut events, mut occupied, mut evaluated, mut max_queue) = (0, 0, 0, 0, 0);
    let mut samples = 0;
    let ts4 = [-3.0 * dt, -2.0 * dt, -dt, 0.0];
    let mut k: u64 = 0;
    loop {
        feed.step();
        k += 1;
        max_queue = max_queue.max(feed.queued());
        // Follow the feed's vehicles in place: both lists by increasing id; vehicles leave
        // from anywhere, enter at the end.
        let vs = feed.vehicles();
        // The interval [k−2, k−1] in day time (the day starts after the warm-up).
        let ta = (k as f64 - 2.0 - warm as f64) * dt;
        on_deck.clear();
        let (mut w, mut r) = (0, 0);
        let n_old = tracked.len();
        for v in vs {
            while r < n_old && tracked[r].id < v.id {
                r += 1;
            }
            let x = v.x;
            if r < n_old && tracked[r].id == v.id {
                if w != r {
                    tracked.swap(w, r);
                }
                r += 1;
            } else {
                // A vehicle with wheels of its own carries its own (recorded) loads.
                let f = match &opts.gvw {
                    Some(g) if v.own.is_none() => g.draw(fleet),
                    _ => 1.0,
                };
                tracked.push(Tracked {
                    id: v.id,
                    class: v.class,
                    own: v.own,
                    f,
                    rear: screener.rear_of(v.class, v.own),
                    xs: [x; 4],
                    known: 0,
                    lane: v.lane,
                    t: Vec::new(),
                    x: Vec::new(),
                    deck_lane: None,
                });
                let last = tracked.len() - 1;
                tracked.swap(w, last);
            }
            let tr = &mut tracked[w];
            w += 1;
            tr.xs = [tr.xs[1], tr.xs[2], tr.xs[3], x];
            tr.known = (tr.known + 1).min(4);
            tr.lane = v.lane;
            if x >= zone.0 && x - tr.rear <= zone.1 {
                tr.deck_lane.get_or_insert(v.lane);
                if tr.t.capacity() == 0 {
                    // Room for the knots of a crossing of the zone: no regrowth on the way.
                    tr.t.reserve(KNOTS);
                    tr.x.reserve(KNOTS);
                }
                tr.t.push((k as f64 - warm as f64) * dt);
                tr.x.push(x);
            }
            // On the deck during the interval [k−2, k−1] (four positions known: from the
            // fourth update on).
            if tr.known >= 4 && tr.xs[2] > 0.0 && tr.xs[1] - tr.rear < span {
                on_deck.push(w - 1);
                if tr.xs[1] <= 0.0 && ta >= 0.0 && ta < opts.day_length {
                    crossings += 1;
                }
            }
        }
        // Those past `w` have left the road; a vehicle of the open event keeps its place in it.
        for o in tracked.drain(w..) {
            if let Some(ev) = open.as_mut()
                && ev.members.contains(&o.id)
            {
                ev.departed.push(event_vehicle(&o));
            }
        }
        if k < 3 {
            continue;
        }
        if on_deck.is_empty() {
            if let Some(ev) = open.take() {
                let mut vehicles: Vec<EventVehicle> = ev
                    .members
                    .iter()
                    .filter_map(|id| tracked.iter().find(|t| t.id == *id))
                    .map(event_vehicle)
                    .chain(ev.departed)
                    .collect();
                vehicles.sort_by_key(|v| v.id);
                let ev = ScreenEvent {
                    start: ev.start,
                    end: ev.end,
                    ordinal: events as usize,
                    peaks: ev.peaks,
                    vehicles,
                };
                events += 1;
                // What an interval must beat at each output: the day's best there, or the
                // entry to a top list the output belongs to, whichever is lower (they only
                // change when an event is kept).
                if bests.offer(ev, &opts.groups, opts.top) {
                    for (g, group) in opts.groups.iter().enumerate() {
                        thr_group[g] = bests.threshold_group(g, group, opts.top);
                    }
                    for o in 0..no {
                        let g = groups_of[o]
                            .iter()
                            .map(|&g| thr_group[g])
                            .fold(f64::INFINITY, f64::min);
                        thr[o] = bests.threshold_output(o).min(g);
                    }
                }
            }
            prev_clear = true;
            recent.fill(RECENT0);
            if ta >= opts.day_length {
                break;
            }
            // Forget the knots of vehicles that have left the zone.
            for tr in &mut tracked {
                if !tr.t.is_empty() && tr.xs[3] - tr.rear > zone.1 {
                    tr.t = Vec::new();
                    tr.x = Vec::new();
                }
            }
            continue;
        }
        if ta > overrun
            && let Some(e) = feed.jammed()
        {
            return Err(e);
        }
        let starts = std::mem::replace(&mut prev_clear, false);
        // An event starts on a clear deck within the day (one under way when the day starts
        // belongs to the day before).
        if open.is_none() && !(starts && ta >= 0.0 && ta < opts.day_length) {
            continue;
        }
        occupied += 1;
        let ev = open.get_or_insert_with(|| Open {
            start: ta,
            end: ta,
            peaks: vec![NO_PEAK; no],
            members: Vec::new(),
            departed: Vec::new(),
        });
        ev.end = ta + dt;
        for &i in &on_deck {
            if !ev.members.contains(&tracked[i].id) {
                ev.members.push(tracked[i].id);
            }
        }
        // The bound: every wheel at its line's largest value.
        ub.fill(0.0);
        for &i in &on_deck {
            let tr = &tracked[i];
            for (u, b) in ub.iter_mut().zip(&screener.shape_of(tr).bound) {
                *u += tr.f * b;
            }
        }
        // The outputs this interval can still matter for: their bound beats the event's own
        // peak there and the day's best, or the threshold of a group they belong to.
        live.clear();
        for o in 0..no {
            let keep = !opts.prune || (ub[o] > ev.peaks[o].value && ub[o] > thr[o]);
            if keep {
                live.push(o);
            } else {
                recent[o] = RECENT0;
            }
        }
        if live.is_empty() {
            continue;
        }
        evaluated += 1;
        let travel =
            on_deck.iter().map(|&i| tracked[i].xs[2] - tracked[i].xs[1]).fold(0.0, f64::max);
        let m = ((travel / opts.dx).ceil() as usize).max(1);
        // Blocks of samples, each bounded by the elements its wheels sweep: only blocks whose
        // bound can still rank are sampled.
        let block = SAMPLES_PER_BLOCK.min(m);
        let tau_of = |s: usize| -2.0 * dt + dt * s as f64 / m as f64;
        // Coarser spans bounded first, so that the blocks of a span that cannot rank are not
        // bounded one by one (most of an evaluated interval cannot): the whole interval, then
        // chunks of blocks. Their sweeps are widened a hair against the round-off of the
        // interpolation: a block's bound never exceeds its span's and the event's peaks only
        // grow, so a span that cannot rank holds no block that could, and skipping it is what
        // its blocks would have done.
        let spans = [m, BLOCKS_PER_CHUNK * block];
        let mut s = 0;
        'samples: while s < m {
            if opts.prune {
                for (level, &z) in spans.iter().enumerate() {
                    if z <= block || s % z != 0 || (level > 0 && z >= m) {
                        continue;
                    }
                    let s1 = (s + z).min(m);
                    for &o in &live {
                        sub[o] = 0.0;
                    }
                    for &i in &on_deck {
                        let tr = &tracked[i];
                        let x0 = monotone(&ts4, &tr.xs, tau_of(s)).0 - WIDEN;
                        let x1 = monotone(&ts4, &tr.xs, tau_of(s1)).0 + WIDEN;
                        screener.sweep_bound(screener.shape_of(tr), x0, x1, tr.f, &live, &mut sub);
                    }
                    if !live.iter().any(|&o| sub[o] > ev.peaks[o].value && sub[o] > thr[o]) {
                        for &o in &live {
                            recent[o] = RECENT0;
                        }
                        block_live = false;
                        s = s1;
                        continue 'samples;
                    }
                }
            }
            let cur = s;
            s += 1;
            if opts.prune && cur % block == 0 {
                let s1 = (cur + block).min(m);
                let (tau0, tau1) = (tau_of(cur), tau_of(s1));
                for &o in &live {
                    sub[o] = 0.0;
                }
                for &i in &on_deck {
                    let tr = &tracked[i];
                    let x0 = monotone(&ts4, &tr.xs, tau0).0;
                    let x1 = monotone(&ts4, &tr.xs, tau1).0;
                    screener.sweep_bound(screener.shape_of(tr), x0, x1, tr.f, &live, &mut sub);
                }
                block_live = live.iter().any(|&o| sub[o] > ev.peaks[o].value && sub[o] > thr[o]);
                if !block_live {
                    for &o in &live {
                        recent[o] = RECENT0;
                    }
                }
            }
            if opts.prune && !block_live {
                continue;
            }
            let s = cur;
            let tau = -2.0 * dt + dt * s as f64 / m as f64;
            samples += 1;
            for &o in &live {
                out[o] = 0.0;
            }
            let (mut n_on, mut gvw_on) = (0, 0.0);
            for &i in &on_deck {
                let tr = &tracked[i];
                let shape = screener.shape_of(tr);
                let xf = monotone(&ts4, &tr.xs, tau).0;
                if xf > 0.0 && xf - shape.rear < span {
                    n_on += 1;
                    gvw_on += tr.f * shape.gvw;
                }
                screener.add_shape(shape, xf, tr.f, &live, &mut out);
            }
            let t = ta + dt * s as f64 / m as f64;
            for &o in &live {
                let r = &mut recent[o];
                let v = out[o];
                let p = &mut ev.peaks[o];
                if v > p.value {
                    *p = Peak { value: v, t, vehicles: n_on, gvw: gvw_on };
                }
                if r.len == 2 && r.v[1] >= r.v[0] && r.v[1] >= v && r.v[1] >= p.value {
                    if let Some((tv, vv)) = vertex((r.t[0], r.v[0]), (r.t[1], r.v[1]), (t, v)) {
                        if vv > p.value {
                            *p = Peak { value: vv, t: tv, vehicles: r.n[1], gvw: r.g[1] };
                        }
                    }
                }
                if r.len == 2 {
                    r.t[0] = r.t[1];
                    r.v[0] = r.v[1];
                    r.n[0] = r.n[1];
                    r.g[0] = r.g[1];
                }
                let j = r.len.min(1);
                r.t[j] = t;
                r.v[j] = v;
                r.n[j] = n_on;
                r.g[j] = gvw_on;
                r.len = (r.len + 1).min(2);
            }
        }
    }
    bests.collect();
    // Kept events in time order, the lists re-pointed.
    let mut order: Vec<usize> = (0..bests.kept.len()).collect();
    order.sort_by(|&a, &b| bests.kept[a].start.total_cmp(&bests.kept[b].start));
    let mut map = vec![0; order.len()];
    for (new, &old) in order.iter().enumerate() {
        map[old] = new;
    }
    let mut kept: Vec<Option<ScreenEvent>> = bests.kept.into_iter().map(Some).collect();
    let kept: Vec<ScreenEvent> = order.iter().map(|&i| kept[i].take().expect("once")).collect();
    Ok(DayScreen {
        crossings,
        events,
        kept,
        best: bests.best.iter().map(|b| b.map(|i| map[i])).collect(),
        top: bests.top.iter().map(|l| l.iter().map(|&i| map[i]).collect()).collect(),
        occupied,
        evaluated,
        samples,
        max_queue,
    })
}

/// Vertex of the parabola through three samples (time, value) with the middle one the largest:
/// its time (within the outer two) and value; `None` when the three are collinear.
fn vertex(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<(f64, f64)> {
    let (d0, d2) = (a.0 - b.0, c.0 - b.0);
    if !(d0 < 0.0 && d2 > 0.0) {
        return None;
    }
    let (s0, s2) = ((a.1 - b.1) / d0, (c.1 - b.1) / d2);
    let curv = (s2 - s0) / (d2 - d0);
    if curv >= 0.0 || curv.is_nan() {
        return None;
    }
    let slope = s2 - curv * d2;
    let tau = (-slope / (2.0 * curv)).clamp(d0, d2);
    Some((b.0 + tau, b.1 + slope * tau + curv * tau * tau))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertex_of_a_parabola_is_exact() {
        let p = |t: f64| 2.0 - 3.0 * (t - 0.37).powi(2);
        let (tv, vv) = vertex((0.1, p(0.1)), (0.3, p(0.3)), (0.6, p(0.6))).unwrap();
        assert!((tv - 0.37).abs() < 1e-12 && (vv - 2.0).abs() < 1e-12, "{tv} {vv}");
        assert!(vertex((0.0, 1.0), (1.0, 2.0), (2.0, 3.0)).is_none());
    }
}
