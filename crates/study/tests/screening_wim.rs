//! The screened study on a weigh-in-motion record (`docs/traffic.md`, "WIM records in the
//! screened study"): a hand-made record over four calendar days (one of them without traffic,
//! one event under way at midnight) whose daily static maxima at midspan are computed here from
//! the closed-form influence line of a simply supported beam; the re-run of each event finds
//! the screening's static maximum again; and `screening.days` is checked against the record.

use std::path::PathBuf;

use daf_study::Scenario;
use daf_study::physics::StudyContext;
use daf_study::screen::{ScreenSetup, run_days};

const DAY: f64 = 86_400.0;

/// One recorded vehicle: time (s), direction, lane (1-based), speed (m/s), axle loads (kN),
/// spacings (m).
struct Rec {
    t: f64,
    dir: u8,
    lane: usize,
    v: f64,
    loads_kn: Vec<f64>,
    spacings: Vec<f64>,
}

fn rec(t: f64, dir: u8, lane: usize, v: f64, loads_kn: &[f64], spacings: &[f64]) -> Rec {
    Rec { t, dir, lane, v, loads_kn: loads_kn.to_vec(), spacings: spacings.to_vec() }
}

/// The record: day 0 a single truck, a side-by-side pair and a following pair; day 1 nothing;
/// day 2 a truck and, half a second before midnight, a heavy truck still on the deck when a car
/// enters it after midnight (one event, day 2's); day 3 a light truck, a vehicle of the other
/// direction and a seven-axle one the fleet cannot represent.
fn record() -> Vec<Rec> {
    let five = [58.86, 107.91, 107.91, 73.575, 73.575];
    let five_sp = [3.2, 1.3, 6.0, 1.3];
    vec![
        rec(3600.0, 1, 1, 20.0, &[60.0, 110.0, 110.0], &[4.5, 1.3]),
        rec(7200.0, 1, 1, 22.0, &five, &five_sp),
        rec(7200.0, 1, 2, 25.0, &[49.05, 88.29], &[5.0]),
        rec(10_000.0, 1, 1, 18.0, &[70.0, 120.0, 120.0, 90.0], &[3.5, 1.3, 6.0]),
        rec(10_000.75, 1, 1, 18.0, &[65.0, 100.0, 100.0, 80.0], &[3.5, 1.3, 6.0]),
        rec(2.0 * DAY + 50_000.0, 1, 2, 15.0, &[50.0, 90.0], &[4.0]),
        rec(3.0 * DAY - 0.5, 1, 1, 20.0, &[70.0, 130.0, 130.0, 100.0, 100.0], &five_sp),
        rec(3.0 * DAY + 1.5, 1, 2, 25.0, &[40.0, 70.0], &[4.5]),
        rec(3.0 * DAY + 3600.0, 1, 1, 20.0, &[30.0, 50.0], &[4.0]),
        rec(3.0 * DAY + 4000.0, 2, 1, 20.0, &[80.0, 150.0], &[4.0]),
        rec(3.0 * DAY + 5000.0, 1, 1, 20.0, &[50.0; 7], &[3.0, 1.3, 5.0, 1.3, 1.3, 1.3]),
    ]
}

/// The record in the CSV form (`time_s` from an arbitrary origin: day 0 is its first day).
fn write_record(name: &str) -> PathBuf {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(";");
    let mut s = String::from("time_s,direction,lane,speed_m_s,axle_loads_kn,axle_spacings_m\n");
    for r in record() {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            r.t,
            r.dir,
            r.lane,
            r.v,
            list(&r.loads_kn),
            list(&r.spacings)
        ));
    }
    let path = std::env::temp_dir().join(format!("daf-{}-{name}.csv", std::process::id()));
    std::fs::write(&path, s).unwrap();
    path
}

/// A screened study of the record on the paper's bridge as a line beam.
fn scenario(file: &std::path::Path, days: Option<usize>) -> Scenario {
    let days = days.map_or(String::new(), |d| format!("days = {d}\n"));
    let text = format!(
        "[study]\nmethod = \"screened\"\nclasses = [\"none\"]\nexamples = 0\n\n\
         [output]\nlocations = [0.5]\n\n\
         [traffic]\nsource = \"wim\"\n\n\
         [traffic.wim]\nfile = {file:?}\nformat = \"csv\"\n\n\
         [screening]\n{days}top_per_day = 3\ndx = 0.1\n",
        file = file.display().to_string()
    );
    let mut sc = Scenario::from_toml_str(&text).unwrap();
    sc.bridge = Default::default();
    sc.simulation = Default::default();
    sc.simulation.dt = 0.002;
    sc
}

/// Deflection at `a` of a simply supported beam of span `l` and stiffness `ei` under a unit
/// load at `xi` (the closed form of Timoshenko & Young).
fn beam_line(a: f64, xi: f64, l: f64, ei: f64) -> f64 {
    if !(xi > 0.0 && xi < l) {
        return 0.0;
    }
    let (a, b) = if xi <= a { (xi, a) } else { (l - xi, l - a) };
    a * (l - b) * (2.0 * l * b - b * b - a * a) / (6.0 * ei * l)
}

/// Per calendar day, the largest midspan deflection of the events that start in it, from the
/// record alone: events are the spells during which some axle is on the deck (front axle at
/// `x = 0` at the recorded time, constant speed), each event's maximum found by a scan of
/// 0.1 ms and a ternary search about the best sample.
fn reference(l: f64, ei: f64, days: usize) -> Vec<f64> {
    let recs: Vec<Rec> =
        record().into_iter().filter(|r| r.dir == 1 && r.loads_kn.len() <= 6).collect();
    let wb = |r: &Rec| r.spacings.iter().sum::<f64>();
    let defl = |t: f64| -> f64 {
        let mut s = 0.0;
        for r in &recs {
            let xf = r.v * (t - r.t);
            let mut off = 0.0;
            for (i, p) in r.loads_kn.iter().enumerate() {
                if i > 0 {
                    off += r.spacings[i - 1];
                }
                s += p * 1e3 * beam_line(l / 2.0, xf - off, l, ei);
            }
        }
        s
    };
    let mut spells: Vec<(f64, f64)> = recs.iter().map(|r| (r.t, r.t + (l + wb(r)) / r.v)).collect();
    spells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut events: Vec<(f64, f64)> = Vec::new();
    for s in spells {
        match events.last_mut() {
            Some(e) if s.0 < e.1 => e.1 = e.1.max(s.1),
            _ => events.push(s),
        }
    }
    let mut out = vec![0.0f64; days];
    for (a, b) in events {
        let h = 1e-4;
        let n = ((b - a) / h).ceil() as usize;
        let (mut tb, mut vb) = (a, 0.0);
        for k in 0..=n {
            let t = a + k as f64 * h;
            let v = defl(t);
            if v > vb {
                (tb, vb) = (t, v);
            }
        }
        let (mut lo, mut hi) = (tb - h, tb + h);
        for _ in 0..100 {
            let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
            if defl(m1) < defl(m2) {
                lo = m1;
            } else {
                hi = m2;
            }
        }
        let v = vb.max(defl(0.5 * (lo + hi)));
        let d = (a / DAY).floor() as usize;
        out[d] = out[d].max(v);
    }
    out
}

#[test]
fn daily_static_maxima_of_a_record_match_the_closed_form() {
    let file = write_record("maxima");
    let ctx = StudyContext::new(scenario(&file, None)).expect("valid scenario");
    // `screening.days` left out: every calendar day of the record, the empty one included.
    assert_eq!(ctx.scenario.screening.days, 4);
    let setup = ScreenSetup::new(&ctx).expect("screening setup");
    assert_eq!(setup.days(), 4);
    let w = ctx.wim.as_ref().unwrap();
    assert_eq!(w.counts.other_direction, 1);
    assert_eq!(w.counts.unrepresented(), 1);
    let days: Vec<usize> = (0..4).collect();
    let results = run_days(&ctx, &setup, &days, &|| {}).expect("days run");
    let b = &ctx.scenario.bridge;
    let want = reference(b.span, b.youngs_modulus * b.inertia, 4);
    assert!(want[0] > 0.0 && want[1] == 0.0 && want[2] > 0.0 && want[3] > 0.0, "{want:?}");
    for (d, r) in results.iter().enumerate() {
        assert_eq!(r.day, d);
        // One output (a beam's midspan section), one row per day, the empty day's too.
        assert_eq!(r.statics.len(), 1, "day {d}");
        let got = r.statics[0].s_max_m;
        if want[d] == 0.0 {
            assert_eq!(got, 0.0, "day {d}");
            assert_eq!((r.crossings, r.events), (0, 0), "day {d}");
        } else {
            let rel = (got / want[d] - 1.0).abs();
            assert!(rel < 1e-6, "day {d}: {got} vs {} (rel {rel:e})", want[d]);
        }
    }
    // (Crossings, events): day 0 five vehicles in three events; day 2 the truck and the heavy
    // truck, each starting an event; day 3 the car (a crossing counts on the day its front axle
    // reaches the deck) and the light truck, but one event: the car's belongs to the heavy
    // truck's, which started on day 2.
    let counts: Vec<(u64, u64)> = results.iter().map(|r| (r.crossings, r.events)).collect();
    assert_eq!(counts, vec![(5, 3), (0, 0), (2, 2), (2, 1)]);
    // The events re-run on a smooth road find the screening's static maxima again.
    let mut worst = 0.0f64;
    for r in &results {
        for e in &r.rows {
            worst = worst.max((e.s_max_m / e.s_screen_m - 1.0).abs());
        }
    }
    // Day 0 re-runs its three events, two of them pairs; day 2 its two, the one across
    // midnight with the car in it.
    let sizes = |d: usize| {
        let mut v: Vec<usize> = results[d].rows.iter().map(|e| e.vehicles).collect();
        v.sort();
        v
    };
    assert_eq!(sizes(0), vec![1, 2, 2]);
    assert_eq!(sizes(2), vec![1, 2]);
    assert_eq!(sizes(3), vec![1]);
    eprintln!("daily maxima {want:?}; re-run vs screen: rel {worst:e}");
    assert!(worst < 1e-5, "re-run static vs screen: rel {worst:e}");
    std::fs::remove_file(file).ok();
}

#[test]
fn screening_days_are_checked_against_the_record() {
    let file = write_record("days");
    // Fewer days than the record holds: the first ones.
    let ctx = StudyContext::new(scenario(&file, Some(2))).expect("valid scenario");
    assert_eq!(ctx.scenario.screening.days, 2);
    assert_eq!(ScreenSetup::new(&ctx).unwrap().days(), 2);
    // More: refused, naming the key.
    let e = StudyContext::new(scenario(&file, Some(5))).err().expect("refused").to_string();
    assert!(e.contains("screening.days") && e.contains("4 calendar day"), "{e}");
    std::fs::remove_file(file).ok();
}
