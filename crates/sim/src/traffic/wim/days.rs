//! The record's calendar days as the screened study's days (`docs/traffic.md`, "WIM records in
//! the screened study"): day `d` is the record's `d`-th calendar day, midnight to midnight on
//! the record's own clock, counted from the day of its first vehicle (any direction) to the day
//! of its last, days without a vehicle included.
//!
//! Each day's vehicles are fed to the screening one update at a time
//! ([`crate::screening::VehicleFeed`]): every represented vehicle of the deck's direction at its
//! recorded lane, its front axle at the left support at the recorded time and at its recorded
//! speed throughout. A day is fed from before midnight (long enough for any vehicle on the deck
//! at midnight to be followed from the approach), so that an event under way at midnight is
//! seen as under way: it belongs to the day before, which follows it to its end past midnight.

use super::DAY_S;
use super::windows::WimSource;
use crate::SimError;
use crate::error::{ScreeningParam, TrafficParam};
use crate::interface::Trajectory;
use crate::screening::{FeedVehicle, VehicleFeed};

use super::WimWindowVehicle;

/// Updates a vehicle enters the feed before its front axle reaches the approach, and stays in
/// it after its last axle has left the deck: enough for the screening's four knots before the
/// deck and one past it.
const LEAD_UPDATES: f64 = 4.0;

/// One calendar day of a record, fed to the screening.
pub struct RecordDay<'a> {
    src: &'a WimSource,
    /// s on the record's clock at update 0.
    t0: f64,
    dt: f64,
    warm: u64,
    k: u64,
    /// Next vehicle (by `t_in`) to enter.
    next: usize,
    buf: Vec<FeedVehicle>,
}

impl WimSource {
    /// The record's calendar: its first day (days from 1970-01-01 of the record's clock) and
    /// the number of days from it to the day of the last vehicle (any direction), inclusive.
    pub fn calendar(&self) -> (i64, usize) {
        (self.first_day, (self.last_day - self.first_day + 1) as usize)
    }

    /// s on the record's clock: midnight at the start of the record's day `day` (0-based).
    pub fn day_start_s(&self, day: usize) -> f64 {
        (self.first_day + day as i64) as f64 * DAY_S
    }

    /// Represented vehicles of the deck's direction, in the order [`FeedVehicle::own`] and
    /// [`WimSource::vehicle`] index them (by when their front axle reaches the approach).
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// Whether no vehicle is represented.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Represented vehicle `i` (see [`WimSource::len`]), its trajectory's time from `t0_s` on
    /// the record's clock.
    pub fn vehicle(&self, i: usize, t0_s: f64) -> WimWindowVehicle {
        let v = &self.vehicles[i];
        WimWindowVehicle {
            line: v.line,
            lane: v.lane,
            trajectory: Trajectory::Constant { speed: v.speed, entry_time: v.arrival_s - t0_s },
            params: v.params.clone(),
            type_name: v.type_name,
            lateral_offset_m: v.lateral_offset_m,
        }
    }

    /// Day `day` of the record (0-based, `< calendar().1`) fed at updates of `dt` s.
    pub fn day_feed(&self, day: usize, dt: f64) -> Result<RecordDay<'_>, SimError> {
        let (_, days) = self.calendar();
        if day >= days {
            return Err(SimError::invalid(
                ScreeningParam::Days,
                format!("day {day}: the record holds {days} day(s)"),
            ));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::invalid(TrafficParam::TimeStep, "must be positive"));
        }
        // Long enough before midnight for a vehicle on the deck at midnight to have been
        // followed from before the approach.
        let warm = ((self.longest_zone_s + 2.0 * LEAD_UPDATES * dt) / dt).ceil() as u64 + 4;
        let t0 = self.day_start_s(day) - warm as f64 * dt;
        let lead = LEAD_UPDATES * dt;
        let next = self.vehicles.partition_point(|v| v.t_in + self.longest_zone_s + lead < t0);
        Ok(RecordDay { src: self, t0, dt, warm, k: 0, next, buf: Vec::new() })
    }
}

impl VehicleFeed for RecordDay<'_> {
    fn step(&mut self) {
        self.k += 1;
        let t = self.t0 + self.k as f64 * self.dt;
        let lead = LEAD_UPDATES * self.dt;
        let vs = &self.src.vehicles;
        self.buf.retain(|f| t <= vs[f.id as usize].t_out + lead);
        while self.next < vs.len() && vs[self.next].t_in - lead <= t {
            let i = self.next;
            self.next += 1;
            if t <= vs[i].t_out + lead {
                self.buf.push(FeedVehicle {
                    id: i as u64,
                    class: 0,
                    own: Some(i),
                    lane: vs[i].lane,
                    x: 0.0,
                });
            }
        }
        for f in &mut self.buf {
            let v = &vs[f.id as usize];
            f.x = v.speed * (t - v.arrival_s);
        }
    }
    fn vehicles(&self) -> &[FeedVehicle] {
        &self.buf
    }
    fn time_step(&self) -> f64 {
        self.dt
    }
    fn warmup_steps(&self) -> u64 {
        self.warm
    }
    fn max_travel(&self) -> f64 {
        self.src.max_speed * self.dt
    }
    fn jammed(&self) -> Option<SimError> {
        // A record ends: its deck is clear after its last vehicle.
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traffic::WindowStart;
    use crate::traffic::wim::{ReadOptions, WimFormat, WimSourceOptions, parse};

    fn source(csv: &str) -> WimSource {
        let set = parse(
            csv.as_bytes(),
            WimFormat::Csv,
            &ReadOptions { origin: "test.csv".into(), skip_bad: 0 },
        )
        .unwrap();
        let o = WimSourceOptions {
            direction: 1,
            lanes: 2,
            span: 30.0,
            approach: 25.0,
            duration: 12.0,
            window_start: WindowStart::Empty,
            min_vehicles: 1,
            centre_transverse_m: 1.8,
        };
        WimSource::new(&set, &o).unwrap()
    }

    #[test]
    fn a_day_feeds_its_vehicles_on_their_recorded_lines() {
        // Unix days 1 (at 10 s) and 3 (at 100.5 s), day 2 empty; a vehicle of direction 2 on
        // day 4 extends the calendar: study days 0 … 3 are Unix days 1 … 4.
        let src = source(
            "time_s,direction,lane,speed_m_s,axle_loads_kn,axle_spacings_m\n\
             86410,1,2,20,60;100,4\n\
             259300.5,1,1,25,60;100,4\n\
             345700,2,1,25,60;100,4\n",
        );
        assert_eq!(src.calendar(), (1, 4));
        assert_eq!(src.len(), 2);
        assert_eq!(src.day_start_s(2), 3.0 * DAY_S);
        let e = src.day_feed(4, 1.0).err().unwrap();
        assert_eq!(e.param(), Some(&ScreeningParam::Days.into()), "{e}");
        // Study day 2: the second vehicle, its front axle at the left support
        // 100.5 s after midnight, seen at every update from before the approach to after the
        // deck at x = v (t − t_arrival).
        let mut f = src.day_feed(2, 1.0).unwrap();
        let warm = f.warmup_steps() as f64;
        let mut seen = Vec::new();
        for _ in 0..(warm as usize + 200) {
            f.step();
            let t = (f.k as f64 - warm) * f.time_step();
            for v in f.vehicles() {
                assert_eq!((v.id, v.own, v.lane), (1, Some(1), 0));
                assert!((v.x - 25.0 * (t - 100.5)).abs() < 1e-9, "{t} {}", v.x);
                seen.push(v.x);
            }
        }
        assert!(seen.first().unwrap() < &-25.0 && seen.last().unwrap() - 4.0 > 30.0, "{seen:?}");
        // Study day 1 (empty): no vehicle in the whole day.
        let mut f = src.day_feed(1, 1.0).unwrap();
        for _ in 0..(f.warmup_steps() + 86_400) {
            f.step();
            assert!(f.vehicles().is_empty());
        }
    }
}
