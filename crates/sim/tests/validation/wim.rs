//! Weigh-in-motion records: both readers against the truth written by
//! `scripts/make_wim_sample.py` (field decoding and units), the windows and arrival times of the
//! hand-made record, the accounting of what the fleet cannot represent, and the error messages.

use std::path::PathBuf;

use daf_sim::Trajectory;
use daf_sim::error::TrafficParam;
use daf_sim::traffic::WindowStart;
use daf_sim::traffic::wim::{
    ReadOptions, WimFormat, WimSet, WimSource, WimSourceOptions, WindowChoice, castor, parse,
};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde_json::Value;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/wim").join(name)
}

fn read(name: &str, format: WimFormat, skip_bad: usize) -> WimSet {
    let bytes = std::fs::read(data(name)).unwrap();
    parse(&bytes, format, &ReadOptions { origin: name.into(), skip_bad }).unwrap()
}

fn truth() -> Value {
    serde_json::from_str(&std::fs::read_to_string(data("truth.json")).unwrap()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

fn list(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// The deck of the default scenario: 30 m, 3 lanes, 25 m approach, 12 s windows.
fn options() -> WimSourceOptions {
    WimSourceOptions {
        direction: 1,
        lanes: 3,
        span: 30.0,
        approach: 25.0,
        duration: 12.0,
        window_start: WindowStart::Empty,
        min_vehicles: 1,
        centre_transverse_m: 1.8,
    }
}

#[test]
fn both_formats_decode_to_the_truth_in_si() {
    let t = truth();
    for (file, format, key) in
        [("sample.castor", WimFormat::Castor, "castor"), ("sample.csv", WimFormat::Csv, "csv")]
    {
        let set = read(file, format, 0);
        let want = t[key].as_array().unwrap();
        assert_eq!(set.records.len(), want.len(), "{file}");
        for (r, w) in set.records.iter().zip(want) {
            let ctx = format!("{file} line {}", r.line);
            assert_eq!(r.line as u64, w["line"].as_u64().unwrap(), "{ctx}");
            assert!(close(r.time_s, w["time_s"].as_f64().unwrap()), "{ctx}: {}", r.time_s);
            assert_eq!(r.direction as u64, w["direction"].as_u64().unwrap(), "{ctx}");
            assert_eq!(r.lane as u64, w["lane"].as_u64().unwrap(), "{ctx}");
            assert!(close(r.speed_m_s, w["speed_m_s"].as_f64().unwrap()), "{ctx}");
            let (loads, spacings) = (list(&w["axle_loads_n"]), list(&w["axle_spacings_m"]));
            assert_eq!(r.axle_loads_n.len(), loads.len(), "{ctx}");
            assert!(r.axle_loads_n.iter().zip(&loads).all(|(a, b)| close(*a, *b)), "{ctx}");
            assert_eq!(r.axle_spacings_m.len(), spacings.len(), "{ctx}");
            assert!(r.axle_spacings_m.iter().zip(&spacings).all(|(a, b)| close(*a, *b)), "{ctx}");
            assert!(close(r.gvw_n, w["gvw_n"].as_f64().unwrap()), "{ctx}");
            assert_eq!(r.length_m.is_some(), !w["length_m"].is_null(), "{ctx}");
            if let Some(l) = r.length_m {
                assert!(close(l, w["length_m"].as_f64().unwrap()), "{ctx}");
            }
            assert!(close(r.transverse_m.unwrap(), w["transverse_m"].as_f64().unwrap()), "{ctx}");
        }
        assert_eq!(set.days().count() as u64, t["days"].as_u64().unwrap());
        // The days iterate in order and partition the record.
        let days: Vec<(i64, usize)> = set.days().map(|(d, r)| (d, r.len())).collect();
        assert_eq!(days.iter().map(|d| d.1).sum::<usize>(), set.records.len());
        assert_eq!(days[1].0, days[0].0 + 1);
        // Written back to CASTOR, a record reads as itself (the format's resolution).
        for r in &set.records {
            let line = castor::format_line(r, 1);
            let back = parse(
                line.as_bytes(),
                WimFormat::Castor,
                &ReadOptions { origin: "-".into(), skip_bad: 0 },
            )
            .unwrap();
            let b = &back.records[0];
            assert!(close(b.time_s, r.time_s) && b.axle_spacings_m == r.axle_spacings_m);
            assert!(b.axle_loads_n.iter().zip(&r.axle_loads_n).all(|(a, c)| close(*a, *c)));
        }
    }
}

#[test]
fn windows_hold_the_recorded_vehicles_and_count_the_rest() {
    let t = truth();
    let want: Vec<Vec<u64>> = t["windows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect())
        .collect();
    for (file, format, first_line) in
        [("sample.castor", WimFormat::Castor, 1), ("sample.csv", WimFormat::Csv, 2)]
    {
        let set = read(file, format, 0);
        let src = WimSource::new(&set, &options()).unwrap();
        assert_eq!(src.windows(), want.len(), "{file}");
        for (k, w) in want.iter().enumerate() {
            let lines: Vec<u64> =
                src.window_at(k).vehicles.iter().map(|v| v.line as u64 - first_line + 1).collect();
            assert_eq!(&lines, w, "{file} window {k}");
        }
        let c = &src.counts;
        assert_eq!(c.records, 9);
        assert_eq!(c.other_direction as u64, t["other_direction"].as_u64().unwrap());
        for (reason, n) in t["unrepresentable"].as_object().unwrap() {
            assert_eq!(c.unrepresentable[reason].count as u64, n.as_u64().unwrap(), "{reason}");
        }
        // Nothing disappears: represented + other direction + not representable = read.
        assert_eq!(c.represented + c.other_direction + c.unrepresented(), c.records);
        assert_eq!(c.unrepresentable["too_many_axles"].first_line as u64, 5 + first_line);
    }
}

/// Two trucks recorded at the same instant in lanes 1 and 2 reach the left support together,
/// at the recorded time, whatever their speeds; a following truck 0.75 s behind reaches it
/// 0.75 s later.
#[test]
fn trucks_arrive_as_recorded() {
    let set = read("sample.castor", WimFormat::Castor, 0);
    let src = WimSource::new(&set, &options()).unwrap();
    let w = src.window_at(0);
    let (a, b) = (&w.vehicles[0], &w.vehicles[1]);
    assert_eq!((a.lane, b.lane), (0, 1));
    let arrival = |v: &daf_sim::traffic::wim::WimWindowVehicle| match v.trajectory {
        Trajectory::Constant { speed, entry_time } => (speed, entry_time),
        _ => panic!("constant speed"),
    };
    let ((va, ta), (vb, tb)) = (arrival(a), arrival(b));
    assert_eq!((va, vb), (22.0, 25.0));
    assert_eq!(ta, tb);
    // The window opens when the first of them reaches the approach (the slower truck, 25 m
    // before the deck at 22 m/s); both front axles are at x = 0 at the record's time.
    // (Times since 1970 carry ~1e-7 s of rounding: far below the record's 0.01 s.)
    assert!((ta - 25.0 / 22.0).abs() < 1e-6, "{ta}");
    assert!((w.start_s + ta - set.records[0].time_s).abs() < 1e-6);
    assert!(a.trajectory.position(ta).abs() < 1e-12 && b.trajectory.position(tb).abs() < 1e-12);
    // Lateral offsets carried from the record: 1.8 and 2.1 m with the centre at 1.8 m.
    assert!(a.lateral_offset_m.unwrap().abs() < 1e-12);
    assert!((b.lateral_offset_m.unwrap() - 0.3).abs() < 1e-12);
    let w = src.window_at(1);
    let (_, t3) = arrival(&w.vehicles[0]);
    let (_, t4) = arrival(&w.vehicles[1]);
    assert!((t4 - t3 - 0.75).abs() < 1e-6, "{t3} {t4}");
    // Every vehicle builds, with the record's own axle loads.
    for v in &w.vehicles {
        let veh = v.build().unwrap();
        let rec = set.records.iter().find(|r| r.line == v.line).unwrap();
        let loads: Vec<f64> = veh.params().axles.iter().map(|a| a.load).collect();
        assert_eq!(loads, rec.axle_loads_n);
    }
}

#[test]
fn windows_are_drawn_by_seed_or_taken_in_turn() {
    let set = read("sample.castor", WimFormat::Castor, 0);
    let src = WimSource::new(&set, &options()).unwrap();
    let pick = |seed: u64, choice, sample| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        src.window(choice, sample, &mut rng).unwrap().index
    };
    // The same stream gives the same window; over many streams every window is drawn.
    assert_eq!(pick(3, WindowChoice::Random, 0), pick(3, WindowChoice::Random, 0));
    let mut seen = [0usize; 4];
    for s in 0..400 {
        seen[pick(s, WindowChoice::Random, 0)] += 1;
    }
    // Binomial(400, 1/4): mean 100, sd 8.7; 5 sd either side.
    assert!(seen.iter().all(|&n| (57..=143).contains(&n)), "{seen:?}");
    for k in 0..4 {
        assert_eq!(pick(0, WindowChoice::Sequential, k), k);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let e = src.window(WindowChoice::Sequential, 4, &mut rng).unwrap_err();
    assert_eq!(e.param(), Some(&TrafficParam::Sample.into()), "{e}");
    assert!(e.to_string().contains("4 window"), "{e}");
    // "immediate" windows may start with vehicles already on the approach: one per arrival.
    let o = WimSourceOptions { window_start: WindowStart::Immediate, ..options() };
    assert_eq!(WimSource::new(&set, &o).unwrap().windows(), 6);
    // Windows too short for the leader to reach the deck (25 m at ≥ 19 m/s: ≥ 1 s) are not
    // offered; two vehicles on the deck are asked of only the first two windows.
    let o = WimSourceOptions { duration: 0.5, ..options() };
    let e = WimSource::new(&set, &o).unwrap_err();
    assert_eq!(e.param(), Some(&TrafficParam::Record.into()), "{e}");
    let o = WimSourceOptions { min_vehicles: 2, ..options() };
    assert_eq!(WimSource::new(&set, &o).unwrap().windows(), 2);
    // A lane the deck does not have is refused, naming the parameter and the line.
    let o = WimSourceOptions { lanes: 2, ..options() };
    let e = WimSource::new(&set, &o).unwrap_err();
    assert_eq!(e.param(), Some(&TrafficParam::Lanes.into()), "{e}");
    let e = e.to_string();
    assert!(e.contains("line 8") && e.contains("lane 3"), "{e}");
}

#[test]
fn malformed_lines_name_file_line_and_field_and_may_be_skipped() {
    let text = std::fs::read_to_string(data("sample.castor")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[2].replace_range(18..21, " x5"); // speed of line 3
    lines[6].truncate(40); // line 7 ends inside axle 2's weight
    let bad = lines.join("\n");
    let opts = |skip_bad| ReadOptions { origin: "w.castor".into(), skip_bad };
    let e = parse(bad.as_bytes(), WimFormat::Castor, &opts(0)).unwrap_err();
    assert!(e.is_bad_input());
    let e = e.to_string();
    assert!(e.starts_with("w.castor: line 3: field `speed`:"), "{e}");
    let set = parse(bad.as_bytes(), WimFormat::Castor, &opts(2)).unwrap();
    assert_eq!(set.records.len(), 7);
    let r: Vec<_> = set.rejected.iter().map(|r| (r.line, r.field.as_str())).collect();
    assert_eq!(r, vec![(3, "speed"), (7, "weight of axle 2")]);
    let e = parse(bad.as_bytes(), WimFormat::Castor, &opts(1)).unwrap_err().to_string();
    assert!(e.contains("line 7") && e.contains("weight of axle 2"), "{e}");
    // An empty file holds no vehicle.
    let e = parse(b"\n\n", WimFormat::Castor, &opts(0)).unwrap_err().to_string();
    assert!(e.contains("no vehicle"), "{e}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

    /// Any bytes, in either format, read as a record or as an error that names a line: never a
    /// panic. Lines are built from the sample's characters and a few hostile ones, mutated.
    #[test]
    fn any_bytes_read_or_fail_cleanly(
        cuts in proptest::collection::vec((0usize..90, 0usize..12, 0u8..8), 0..12),
        csv in proptest::bool::ANY,
    ) {
        let name = if csv { "sample.csv" } else { "sample.castor" };
        let mut bytes = std::fs::read(data(name)).unwrap();
        for (at, len, what) in cuts {
            let at = at.min(bytes.len());
            let end = (at + len).min(bytes.len());
            let junk: &[u8] = match what {
                0 => b"",
                1 => b" ",
                2 => b"9",
                3 => b";",
                4 => b",",
                5 => b"\n",
                6 => "é".as_bytes(),
                _ => b"-1e999",
            };
            bytes.splice(at..end, junk.iter().copied());
        }
        let format = if csv { WimFormat::Csv } else { WimFormat::Castor };
        let opts = ReadOptions { origin: "p".into(), skip_bad: 3 };
        match parse(&bytes, format, &opts) {
            Ok(set) => {
                proptest::prop_assert!(!set.records.is_empty());
                proptest::prop_assert!(set.rejected.len() <= 3);
                proptest::prop_assert!(set.records.windows(2).all(|w| w[0].time_s <= w[1].time_s));
                for r in &set.records {
                    proptest::prop_assert!(r.axles() >= 2 && r.axle_spacings_m.len() + 1 == r.axles());
                    proptest::prop_assert!(r.speed_m_s > 0.0 && r.time_s.is_finite());
                }
                // The summary and the source take whatever was read.
                let _ = daf_sim::traffic::wim::summarise(&set, 50.0);
                let _ = WimSource::new(&set, &options());
            }
            Err(e) => {
                proptest::prop_assert!(e.is_bad_input());
                proptest::prop_assert!(e.to_string().starts_with("p: line "), "{}", e);
            }
        }
    }
}
