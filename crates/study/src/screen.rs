//! The screened study (`study.method = "screened"`, `docs/screening.md`): days of traffic
//! screened statically, the critical events of each day re-run with the coupled dynamics on
//! every roughness class, and the daily maxima of the static and of the total effect.
//!
//! Day `d` draws its automaton and gross weights from its own streams, so a day is the same
//! whatever the thread or shard count; each re-run event draws its road from a stream keyed by
//! (class, day, event). With `traffic.source = "wim"` day `d` is the record's `d`-th calendar
//! day and its vehicles are the record's (`docs/traffic.md`, "WIM records in the screened
//! study"): nothing about the traffic is drawn.

use std::collections::BTreeSet;

use daf_sim::coupling::{CoupledSolver, SolverOptions};
use daf_sim::response::{DafMeasures, PeakRecorder};
use daf_sim::screening::{
    DayScreen, ScreenEvent, ScreenOptions, ScreenType, Screener, screen_day, screen_feed,
};
use daf_sim::{LateralPath, Road, SmoothRoad, Trajectory, Vehicle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::StudyError;
use crate::fits::Target;
use crate::physics::{StudyContext, last_exit};
use crate::samples::girder_text;
use crate::seeds::{Component, day_rng, event_rng};
use daf_sim::screening::Peak;
use daf_sim::traffic::wim::{self, WimSource};

/// `[screening]`: the static screening of the screened study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScreeningSection {
    /// Days of traffic screened. With `traffic.source = "wim"`: the record's first `days`
    /// calendar days, `0` (the default when the file of a screened study of a record leaves the
    /// key out) for all of them; the study context resolves it to the count.
    pub days: usize,
    /// Largest events kept per day for each location and fit target, and re-run dynamically.
    pub top_per_day: usize,
    /// s: length of a day of traffic at the scenario's flows.
    pub day_length: f64,
    /// m: most any vehicle travels between two evaluations of the static effects.
    pub dx: f64,
}

impl Default for ScreeningSection {
    fn default() -> Self {
        Self { days: 250, top_per_day: 3, day_length: 86_400.0, dx: 0.5 }
    }
}

/// Most days a scenario may screen (10⁶: 4 000 years of 250 days).
pub const MAX_DAYS: usize = 1_000_000;

impl ScreeningSection {
    /// Check the keys (errors name them). `record`: the traffic is a weigh-in-motion record,
    /// for which `days = 0` means every day of it.
    pub fn validate(&self, record: bool) -> Result<(), StudyError> {
        let bad = |key: &str, reason: String| StudyError::Scenario { key: key.into(), reason };
        if (self.days == 0 && !record) || self.days > MAX_DAYS {
            return Err(bad("screening.days", format!("{} is not in 1 ..= {MAX_DAYS}", self.days)));
        }
        if self.top_per_day == 0 || self.top_per_day > 100 {
            return Err(bad(
                "screening.top_per_day",
                format!("{} is not in 1 ..= 100", self.top_per_day),
            ));
        }
        if !(self.day_length.is_finite() && self.day_length >= 60.0 && self.day_length <= 86_400.0)
        {
            return Err(bad(
                "screening.day_length",
                format!("{} s is not in [60, 86400] s", self.day_length),
            ));
        }
        if !(self.dx.is_finite() && self.dx > 0.0 && self.dx <= 5.0) {
            return Err(bad("screening.dx", format!("{} m is not in (0, 5] m", self.dx)));
        }
        Ok(())
    }
}

/// One row of `daily_maxima.csv`: a day's largest static effect at one output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DailyRow {
    /// Day (0-based; with a record, its calendar day counted from the first).
    pub day: usize,
    /// Output index (the coupled solver's order; not written).
    #[serde(skip)]
    pub output: usize,
    /// Location, fraction of the span.
    pub fraction: f64,
    /// Girder `1 … n` or `section`.
    pub girder: String,
    /// m: the day's largest static effect (0 on a day no vehicle crossed).
    pub s_max_m: f64,
    /// s from the start of the day.
    pub t_s: f64,
    /// Vehicles with an axle on the deck then.
    pub vehicles_on_deck: usize,
    /// kN: their gross weight.
    pub gvw_on_deck_kn: f64,
}

/// One row of `events.csv`: a re-run event at one output on one roughness class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventRow {
    /// Roughness class.
    pub class: String,
    /// Output index (the coupled solver's order; not written).
    #[serde(skip)]
    pub output: usize,
    /// Day (0-based).
    pub day: usize,
    /// Rank of the event among the day's re-run events by its static effect at this output
    /// (1: the largest).
    pub rank: usize,
    /// The event within the day (0-based, in time order of the re-run events).
    pub event: usize,
    /// s from the start of the day: when its first axle reached the deck.
    pub start_s: f64,
    /// Location, fraction of the span.
    pub fraction: f64,
    /// Girder `1 … n` or `section`.
    pub girder: String,
    /// m: largest static effect (the coupled solver's).
    pub s_max_m: f64,
    /// m: largest total (dynamic) effect.
    pub d_max_m: f64,
    /// `d_max / s_max`.
    pub daf: f64,
    /// `1 + max(D_dyn − D_sta) / s_max`.
    pub daf_n: f64,
    /// m: the screening's static maximum of the event at this output (influence lines).
    pub s_screen_m: f64,
    /// Vehicles of the event.
    pub vehicles: usize,
}

/// A screened day: its rows and counts.
#[derive(Clone, Debug, PartialEq)]
pub struct DayResult {
    /// Day.
    pub day: usize,
    /// Vehicles that reached the deck.
    pub crossings: u64,
    /// Events (deck occupied spells).
    pub events: u64,
    /// Events re-run.
    pub reruns: usize,
    /// Per output, the day's static maximum (`daily_maxima.csv`).
    pub statics: Vec<DailyRow>,
    /// The re-run events' rows.
    pub rows: Vec<EventRow>,
    /// Intervals with an axle on the deck, and those evaluated.
    pub occupied: u64,
    /// Intervals evaluated.
    pub evaluated: u64,
}

/// What the screened days share: the screener and the ranking groups.
pub struct ScreenSetup {
    screener: Screener,
    opts: ScreenOptions,
    /// Per output: (fraction, girder) as the coupled solver orders them.
    outputs: Vec<(f64, Option<usize>)>,
    /// Days screened (with a record, `screening.days` resolved against its calendar).
    days: usize,
}

impl ScreenSetup {
    /// Build from the study's context (its deck, lanes, traffic classes and fit targets).
    pub fn new(ctx: &StudyContext) -> Result<Self, StudyError> {
        let sc = &ctx.scenario;
        sc.screening.validate(ctx.wim.is_some())?;
        let days = match &ctx.wim {
            Some(w) => record_days(sc.screening.days, w)?,
            None => sc.screening.days,
        };
        if sc.traffic.lane_change_on_bridge {
            return Err(StudyError::Scenario {
                key: "traffic.lane_change_on_bridge".into(),
                reason: "the screening follows each vehicle in one lane on the deck; set it to \
                         false"
                    .into(),
            });
        }
        let mut types = Vec::with_capacity(ctx.types.len());
        for (i, ty) in ctx.types.iter().enumerate() {
            let v = ty.build(Trajectory::Constant { speed: 1.0, entry_time: 0.0 }, 0)?;
            let wheels = (0..v.n_contacts())
                .map(|j| (v.contact_offset(j), v.contact_lateral(j), v.static_load(j)))
                .collect();
            types.push(ScreenType {
                wheels,
                rear: v.rear_offset(),
                front_overhang: ctx.traffic.classes[i].front_overhang,
            });
        }
        let fractions = &sc.output.locations;
        let mut screener = Screener::new(ctx.bridge.as_ref(), fractions, types, &ctx.lanes);
        if let Some(w) = &ctx.wim {
            // Each represented vehicle of the record brings its own wheels, registered in the
            // record's order (the index its feed and its re-run use), at its lane's centre
            // moved across by its recorded transverse position.
            for i in 0..w.len() {
                let v = w.vehicle(i, 0.0);
                let built = v.build()?;
                let y = ctx.lanes[v.lane] + v.lateral_offset_m.unwrap_or(0.0);
                let own =
                    screener.add_own(ctx.bridge.as_ref(), &ScreenType::of_vehicle(&built, 0.0), y);
                debug_assert_eq!(own, i);
            }
        }
        let girders = ctx.bridge.girders().len();
        let per = if girders == 0 { 1 } else { girders + 1 };
        let mut outputs = Vec::new();
        for &f in fractions {
            for g in 0..girders {
                outputs.push((f, Some(g + 1)));
            }
            outputs.push((f, None));
        }
        let mut groups = Vec::new();
        for (l, _) in fractions.iter().enumerate() {
            for t in targets(ctx) {
                let base = l * per;
                groups.push(match t {
                    Target::Governing if girders > 0 => (base..base + girders).collect(),
                    Target::Girder(j) if girders > 0 => vec![base + j - 1],
                    _ => vec![base + per - 1],
                });
            }
        }
        groups.dedup();
        let opts = ScreenOptions {
            day_length: sc.screening.day_length,
            top: sc.screening.top_per_day,
            groups,
            dx: sc.screening.dx,
            approach: sc.simulation.approach_length,
            gvw: sc.fleet.vary_gvw.then_some(sc.fleet.gvw),
            prune: true,
        };
        Ok(Self { screener, opts, outputs, days })
    }

    /// Days the study screens (`screening.days`, with a record resolved against its calendar).
    pub fn days(&self) -> usize {
        self.days
    }

    /// The outputs, (fraction, girder), in order.
    pub fn outputs(&self) -> &[(f64, Option<usize>)] {
        &self.outputs
    }

    /// The screening options (tests switch the pruning off).
    pub fn options_mut(&mut self) -> &mut ScreenOptions {
        &mut self.opts
    }

    /// Screen day `day` statically (no dynamics): a day of the automaton, or the record's
    /// calendar day `day`.
    pub fn screen(&self, ctx: &StudyContext, day: usize) -> Result<DayScreen, StudyError> {
        let seed = ctx.scenario.study.seed;
        let mut fleet = day_rng(seed, day, Component::Fleet);
        if let Some(w) = &ctx.wim {
            if day >= self.days {
                return Err(StudyError::Scenario {
                    key: "screening.days".into(),
                    reason: format!("day {day}: the study screens {} day(s)", self.days),
                });
            }
            // The record's day: its own midnight-to-midnight length whatever day_length says.
            let opts = ScreenOptions { day_length: wim::DAY_S, ..self.opts.clone() };
            let mut feed = w.day_feed(day, ctx.traffic.config.time_step)?;
            return Ok(screen_feed(&mut feed, &self.screener, &opts, &mut fleet)?);
        }
        let mut rng = day_rng(seed, day, Component::Traffic);
        Ok(screen_day(&ctx.traffic, &self.screener, &self.opts, &mut rng, &mut fleet)?)
    }
}

/// `screening.days` against a record's calendar: 0 for all its days, else at most as many as
/// it holds.
pub fn record_days(days: usize, w: &WimSource) -> Result<usize, StudyError> {
    let (_, held) = w.calendar();
    match days {
        0 => Ok(held),
        d if d <= held => Ok(d),
        d => Err(StudyError::Scenario {
            key: "screening.days".into(),
            reason: format!(
                "{d} days asked, but the record holds {held} calendar day(s) (leave the key out \
                 or set 0 for all of them)"
            ),
        }),
    }
}

/// The fit targets of the study on its deck (a beam's section alone).
pub fn targets(ctx: &StudyContext) -> Vec<Target> {
    if ctx.bridge.girders().is_empty() {
        return vec![Target::Section];
    }
    let mut t: Vec<Target> =
        ctx.scenario.fit.targets.iter().filter_map(|s| Target::parse(s)).collect();
    t.dedup();
    t
}

/// The events of a screened day that are re-run: every event in a top list, in time order.
pub fn reruns(ds: &DayScreen) -> Vec<usize> {
    let set: BTreeSet<usize> = ds.top.iter().flatten().copied().collect();
    set.into_iter().collect()
}

/// Screen day `day` and re-run its critical events on every roughness class.
pub fn run_day(
    ctx: &StudyContext,
    setup: &ScreenSetup,
    day: usize,
) -> Result<DayResult, StudyError> {
    let ds = setup.screen(ctx, day)?;
    let statics = setup
        .outputs
        .iter()
        .enumerate()
        .map(|(o, &(fraction, girder))| {
            // A day on which no vehicle crossed the deck has a static maximum of 0.
            let p = ds.best[o].map_or(Peak { value: 0.0, t: 0.0, vehicles: 0, gvw: 0.0 }, |b| {
                ds.kept[b].peaks[o]
            });
            DailyRow {
                day,
                output: o,
                fraction,
                girder: girder_text(girder),
                s_max_m: p.value,
                t_s: p.t,
                vehicles_on_deck: p.vehicles,
                gvw_on_deck_kn: p.gvw / 1000.0,
            }
        })
        .collect();
    let events = reruns(&ds);
    let mut rows = Vec::new();
    for class in &ctx.scenario.study.classes {
        let mut per_event = Vec::with_capacity(events.len());
        for &k in &events {
            per_event.push(rerun_event(ctx, class, day, &ds.kept[k])?);
        }
        for (o, &(fraction, girder)) in setup.outputs.iter().enumerate() {
            let mut order: Vec<usize> = (0..events.len()).collect();
            order.sort_by(|&a, &b| per_event[b][o].s_max_m.total_cmp(&per_event[a][o].s_max_m));
            for (rank, &e) in order.iter().enumerate() {
                let m = &per_event[e][o];
                let ev = &ds.kept[events[e]];
                rows.push(EventRow {
                    class: class.clone(),
                    output: o,
                    day,
                    rank: rank + 1,
                    event: e,
                    start_s: ev.start,
                    fraction,
                    girder: girder_text(girder),
                    s_max_m: m.s_max_m,
                    d_max_m: m.d_max_m,
                    daf: m.daf,
                    daf_n: m.daf_n,
                    s_screen_m: ev.peaks[o].value,
                    vehicles: ev.vehicles.len(),
                });
            }
        }
    }
    Ok(DayResult {
        day,
        crossings: ds.crossings,
        events: ds.events,
        reruns: events.len(),
        statics,
        rows,
        occupied: ds.occupied,
        evaluated: ds.evaluated,
    })
}

/// The vehicles of event `ev` of day `day` as the coupled solver takes them, in a window
/// starting at `t0` (s of the day): each its fleet type with its gross-weight factor, its knots
/// shifted to the window, at its lane's centre; a record's vehicle with its recorded axles,
/// speed, arrival and transverse position.
pub fn event_vehicles(
    ctx: &StudyContext,
    day: usize,
    ev: &ScreenEvent,
    t0: f64,
) -> Result<Vec<Box<dyn Vehicle>>, StudyError> {
    let day_start = ctx.wim.as_ref().map_or(0.0, |w| w.day_start_s(day));
    let mut out: Vec<Box<dyn Vehicle>> = Vec::with_capacity(ev.vehicles.len());
    for v in &ev.vehicles {
        if let (Some(i), Some(w)) = (v.own, &ctx.wim) {
            // A record's vehicle: rebuilt as the windows path builds it, at its recorded speed
            // from its recorded time (`day_start` is the day's midnight on the record's clock).
            let wv = w.vehicle(i, day_start + t0);
            let y = ctx.lanes[wv.lane] + wv.lateral_offset_m.unwrap_or(0.0);
            out.push(Box::new(wv.build()?.with_lateral(LateralPath::in_lane(wv.lane, y))));
            continue;
        }
        let ty = ctx.types[v.class];
        let t: Vec<f64> = v.t.iter().map(|t| t - t0).collect();
        let tr = Trajectory::Monotone { t, x: v.x.clone() };
        let params = ty.params.with_gvw_factor(v.gvw_factor);
        let vref = daf_sim::error::VehicleRef::Type(ty.name.to_string());
        let veh = daf_sim::vehicle::RigidBodyVehicle::with_ref(&params, tr, v.lane, vref)?;
        out.push(Box::new(veh.with_lateral(LateralPath::in_lane(v.lane, ctx.lanes[v.lane]))));
    }
    Ok(out)
}

/// Re-run event `ev` of day `day` on roughness class `class` (its road drawn from its ordinal): from when its
/// first vehicle reaches the approach until its last has left the deck, plus the tail of free
/// vibration a sample has.
pub fn rerun_event(
    ctx: &StudyContext,
    class: &str,
    day: usize,
    ev: &ScreenEvent,
) -> Result<Vec<DafMeasures>, StudyError> {
    let sc = &ctx.scenario;
    let dt_ca = ctx.traffic.config.time_step;
    let t0 = ev.window_start(sc.simulation.approach_length, dt_ca);
    let mut vehicles = event_vehicles(ctx, day, ev, t0)?;
    let end =
        last_exit(&vehicles, ctx.span(), ev.end - t0) + sc.simulation.tail_periods / ctx.f1_hz;
    let road: Box<dyn Road> = match ctx.generator(class) {
        None => Box::new(SmoothRoad),
        Some(g) => Box::new(g.sample(&mut event_rng(sc.study.seed, class, day, ev.ordinal))),
    };
    let opts = SolverOptions { duration: end, ..ctx.solver };
    let mut solver = CoupledSolver::new(ctx.bridge.as_ref(), &opts, &sc.output.locations)?;
    let mut rec = PeakRecorder::default();
    solver.run(&mut vehicles, road.as_ref(), &mut rec)?;
    Ok(rec.measures())
}

/// Screen and re-run `days` (in parallel), calling `on_done` after each.
pub fn run_days(
    ctx: &StudyContext,
    setup: &ScreenSetup,
    days: &[usize],
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<DayResult>, StudyError> {
    days.par_iter()
        .map(|&d| {
            let r = run_day(ctx, setup, d);
            on_done();
            r
        })
        .collect()
}

/// A `daf pass` scenario that re-runs event `e` of day `day` (its index among the day's re-run
/// events, as in `events.csv`) on a smooth road: the study's deck and time stepping, the event's
/// vehicles with their knots, lanes and gross-weight factors, its window and duration. Its
/// static maxima are those of the event's rows of `events.csv`.
pub fn event_pass_toml(
    ctx: &StudyContext,
    setup: &ScreenSetup,
    day: usize,
    e: usize,
) -> Result<String, StudyError> {
    let sc = &ctx.scenario;
    if ctx.wim.is_some() {
        // A pass scenario names fleet types; a record's vehicles carry their own axles.
        return Err(StudyError::Scenario {
            key: "traffic.source".into(),
            reason: "a re-run event of a weigh-in-motion record is not written as a pass \
                     scenario (its vehicles are the record's, not fleet types)"
                .into(),
        });
    }
    let ds = setup.screen(ctx, day)?;
    let events = reruns(&ds);
    let Some(&k) = events.get(e) else {
        return Err(StudyError::Scenario {
            key: "event".into(),
            reason: format!(
                "day {day} has {} re-run event(s); there is no event {e}",
                events.len()
            ),
        });
    };
    let ev = &ds.kept[k];
    let t0 = ev.window_start(sc.simulation.approach_length, ctx.traffic.config.time_step);
    let vehicles = event_vehicles(ctx, day, ev, t0)?;
    let end =
        last_exit(&vehicles, ctx.span(), ev.end - t0) + sc.simulation.tail_periods / ctx.f1_hz;
    let steps = (end / sc.simulation.dt).ceil();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let mut s = format!(
        "# daf pass: day {day}, re-run event {e} of the screened study (scenario {}), on a smooth \
         road\n\n",
        sc.hash()
    );
    let bridge = toml::to_string(&sc.bridge).expect("a bridge serializes");
    s.push_str(&format!("[bridge]\n{bridge}\n"));
    let sim = &sc.simulation;
    s.push_str(&format!(
        "[simulation]\ndt = {:?}\nduration = {:?}\nintegrator = \"{}\"\nmodes = {}\ntolerance = \
         {:?}\nmax_iterations = {}\nactivation = \"approach\"\napproach_length = {:?}\n\n",
        sim.dt,
        steps * sim.dt,
        match sim.integrator {
            crate::simulation::IntegratorName::Modal => "modal",
            crate::simulation::IntegratorName::Newmark => "newmark",
        },
        sim.modes,
        sim.tolerance,
        sim.max_iterations,
        sim.approach_length
    ));
    s.push_str(&format!("[output]\nlocations = [{}]\n\n", list(&sc.output.locations)));
    for v in &ev.vehicles {
        let t: Vec<f64> = v.t.iter().map(|t| t - t0).collect();
        s.push_str(&format!(
            "[[vehicle]]\nmodel = \"{}\"\nlane = {}\nlateral_position = {:?}\ngvw_factor = {:?}\n\
             trajectory = {{ t_s = [{}], x_m = [{}] }}\n\n",
            ctx.types[v.class].name,
            v.lane,
            ctx.lanes[v.lane],
            v.gvw_factor,
            list(&t),
            list(&v.x)
        ));
    }
    Ok(s)
}
