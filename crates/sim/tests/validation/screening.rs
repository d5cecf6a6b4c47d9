//! The static screening against closed forms: free-flowing trucks of one type that never share
//! the deck give daily maxima distributed as `F_gvw(x/S)^N`, with `S` the truck's static
//! maximum (from the closed-form influence line of a simply supported beam) and `N` the day's
//! truck count; the screening's peaks match a direct scan of the closed form.

use daf_sim::bridge::BridgeConfig;
use daf_sim::fleet::{self, GvwVariation};
use daf_sim::screening::{ScreenOptions, ScreenType, Screener, screen_day};
use daf_sim::traffic::{TrafficConfig, VehicleClass};
use daf_sim::{Trajectory, Vehicle};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

/// Deflection at `a` of a simply supported beam of span `l` and stiffness `ei` under a unit
/// load at `xi` (Timoshenko & Young's closed form).
fn beam_line(a: f64, xi: f64, l: f64, ei: f64) -> f64 {
    if !(xi > 0.0 && xi < l) {
        return 0.0;
    }
    let (a, b) = if xi <= a { (xi, a) } else { (l - xi, l - a) };
    // Load at distance `a` from its nearer end, point at distance `b` from that end (b ≥ a).
    a * (l - b) * (2.0 * l * b - b * b - a * a) / (6.0 * ei * l)
}

/// The truck type's wheels (offset behind the front axle, lateral offset, static load).
fn truck(name: &str) -> ScreenType {
    let ty = fleet::find(name).unwrap();
    let v = ty.build(Trajectory::Constant { speed: 1.0, entry_time: 0.0 }, 0).unwrap();
    ScreenType {
        wheels: (0..v.n_contacts())
            .map(|j| (v.contact_offset(j), v.contact_lateral(j), v.static_load(j)))
            .collect(),
        rear: v.rear_offset(),
        front_overhang: ty.front_overhang,
    }
}

/// Standard normal CDF from the Taylor series of erf (cancellation error below 1e-13 for
/// |z| < 4, the range used here).
fn phi(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let mut term = x;
    let mut sum = x;
    for n in 1..200 {
        term *= -x * x / n as f64;
        let add = term / (2 * n + 1) as f64;
        sum += add;
        if add.abs() < 1e-17 * sum.abs() {
            break;
        }
    }
    0.5 * (1.0 + 2.0 / std::f64::consts::PI.sqrt() * sum)
}

#[test]
fn daily_maxima_of_single_trucks_follow_the_gvw_law_to_the_power_n() {
    let bridge = BridgeConfig::default().build().unwrap();
    let (l, ei) = (bridge.length(), BridgeConfig::default().youngs_modulus * 2.9);
    assert_eq!(BridgeConfig::default().inertia, 2.9);
    // One lane, one type, 120 veh/h with at least 8 s between arrivals: ≥ 180 m between
    // trucks at 22.5 m/s, so no two share the 30 m deck.
    let cfg = TrafficConfig {
        lanes: 1,
        max_speed: vec![3],
        flow: vec![120.0],
        min_headway: 8.0,
        slowdown: 0.0,
        classes: vec![VehicleClass {
            name: "truck_5".into(),
            length: None,
            share: 1.0,
            front_overhang: None,
        }],
        ..TrafficConfig::default()
    };
    let traffic = cfg.validate().unwrap();
    let ty = truck("truck_5");
    // S: the nominal truck's largest midspan deflection, by a fine scan of the closed form.
    let s_truck = (0..=200_000)
        .map(|i| {
            let xf = i as f64 * (l + ty.rear) / 200_000.0;
            ty.wheels.iter().map(|w| w.2 * beam_line(l / 2.0, xf - w.0, l, ei)).sum::<f64>()
        })
        .fold(0.0, f64::max);
    let screener = Screener::new(&bridge, &[0.5], vec![ty], &[0.0]);
    let gvw = GvwVariation::default();
    let opts = ScreenOptions {
        day_length: 3600.0,
        top: 1,
        groups: vec![vec![0]],
        dx: 0.5,
        approach: 25.0,
        gvw: Some(gvw),
        prune: true,
    };
    // F(f): the truncated normal law of the gross-weight factor.
    let (pa, pb) = (phi((gvw.min_factor - 1.0) / gvw.cov), phi((gvw.max_factor - 1.0) / gvw.cov));
    let cdf = |f: f64| ((phi((f - 1.0) / gvw.cov) - pa) / (pb - pa)).clamp(0.0, 1.0);
    let days = 300;
    let mut u = Vec::with_capacity(days);
    let mut worst_peak = 0.0f64;
    for d in 0..days {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        rng.set_stream(d as u64);
        let mut fleet_rng = ChaCha8Rng::seed_from_u64(8);
        fleet_rng.set_stream(d as u64);
        let ds = screen_day(&traffic, &screener, &opts, &mut rng, &mut fleet_rng).unwrap();
        let best = &ds.kept[ds.best[0].unwrap()];
        let x = best.peaks[0].value;
        // The kept event is one truck: its peak is its factor times S.
        assert_eq!(best.vehicles.len(), 1, "day {d}: trucks shared the deck");
        let f = best.vehicles[0].gvw_factor;
        worst_peak = worst_peak.max((x / (f * s_truck) - 1.0).abs());
        assert!(ds.crossings > 50, "day {d}: {} trucks", ds.crossings);
        u.push(cdf(x / s_truck).powf(ds.crossings as f64));
    }
    // The screening finds each truck's peak to well within the GVW law's resolution.
    assert!(worst_peak < 1e-6, "peak error {worst_peak:e}");
    // Kolmogorov–Smirnov against U(0, 1): the 1 % critical value is 1.63/√n.
    u.sort_by(f64::total_cmp);
    let n = u.len() as f64;
    let d_ks = u
        .iter()
        .enumerate()
        .map(|(i, &v)| (v - i as f64 / n).abs().max(((i + 1) as f64 / n - v).abs()))
        .fold(0.0, f64::max);
    assert!(d_ks < 1.63 / n.sqrt(), "KS D = {d_ks} over {n} days");
}

#[test]
fn pruning_changes_no_daily_maximum() {
    let bridge = BridgeConfig::default().build().unwrap();
    let traffic = TrafficConfig::default().validate().unwrap();
    let types: Vec<ScreenType> = traffic.classes.iter().map(|c| truck(&c.name)).collect();
    let fr = [0.25, 0.5];
    let screener = Screener::new(&bridge, &fr, types, &[-3.75, 0.0, 3.75]);
    let base = ScreenOptions {
        day_length: 4.0 * 3600.0,
        top: 3,
        groups: vec![vec![0], vec![1]],
        dx: 0.5,
        approach: 25.0,
        gvw: Some(GvwVariation::default()),
        prune: true,
    };
    let run = |prune: bool| {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut fleet_rng = ChaCha8Rng::seed_from_u64(12);
        let opts = ScreenOptions { prune, ..base.clone() };
        screen_day(&traffic, &screener, &opts, &mut rng, &mut fleet_rng).unwrap()
    };
    let (a, b) = (run(true), run(false));
    assert!(a.samples * 10 < b.samples, "pruning saved little: {} vs {}", a.samples, b.samples);
    for o in 0..2 {
        let (ea, eb) = (&a.kept[a.best[o].unwrap()], &b.kept[b.best[o].unwrap()]);
        assert_eq!(ea.start, eb.start);
        let (va, vb) = (ea.peaks[o].value, eb.peaks[o].value);
        assert!((va / vb - 1.0).abs() < 1e-9, "output {o}: {va} vs {vb}");
        let starts = |d: &daf_sim::screening::DayScreen| {
            d.top[o].iter().map(|&i| d.kept[i].start).collect::<Vec<_>>()
        };
        assert_eq!(starts(&a), starts(&b), "top events of output {o}");
    }
}
