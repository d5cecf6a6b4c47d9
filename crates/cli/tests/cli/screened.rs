//! The screened study from the command line: its files, shards merged to the unsharded run,
//! an event re-run by `daf pass` from `daf config event`, and its bad input.

use std::fs;
use std::path::Path;
use std::process::Output;

use crate::common::{run, temp_dir};

/// Forty one-hour days on the line beam, two classes; fits short enough for a test.
const STUDY: &str = r#"
[study]
method = "screened"
classes = ["A", "B"]
examples = 0
[bridge]
model = "beam"
[output]
locations = [0.5]
[screening]
days = 40
day_length = 3600.0
top_per_day = 2
[fit]
threshold = "q0.5"
min_exceedances = 10
chains = 2
iterations = 3000
burn_in = 1000
return_periods_years = [2.0, 10.0]
"#;

/// The files that must be byte-identical between one run and its merged shards.
const SAME: [&str; 5] =
    ["daily_maxima.csv", "events.csv", "fits.json", "report.md", "scenario.toml"];

fn write_cfg(dir: &Path, extra: &str) -> String {
    let p = dir.join("screened.toml");
    fs::write(&p, format!("{STUDY}{extra}")).unwrap();
    p.display().to_string()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn text(p: impl AsRef<Path>) -> String {
    fs::read_to_string(p.as_ref()).unwrap_or_else(|e| panic!("{}: {e}", p.as_ref().display()))
}

#[test]
fn a_screened_study_writes_its_files_and_its_shards_merge_to_it() {
    let dir = temp_dir("screened-run");
    let cfg = write_cfg(&dir, "");
    let whole = dir.join("whole");
    ok(&run(&["run", "--config", &cfg, "--out", whole.to_str().unwrap()]));
    let daily = text(whole.join("daily_maxima.csv"));
    let mut lines = daily.lines();
    assert_eq!(
        lines.next(),
        Some("day,fraction,girder,s_max_m,t_s,vehicles_on_deck,gvw_on_deck_kn")
    );
    // One row a day at the one output (every hour of this traffic has a truck).
    assert_eq!(lines.count(), 40, "{daily}");
    let events = text(whole.join("events.csv"));
    assert!(
        events
            .starts_with("class,day,rank,event,start_s,fraction,girder,s_max_m,d_max_m,daf,daf_n")
    );
    let fits: serde_json::Value = serde_json::from_str(&text(whole.join("fits.json"))).unwrap();
    assert_eq!(fits["method"], "screened");
    let adr = fits["adr"].as_array().expect("adr");
    // Two classes × two return periods at the section of the beam.
    assert_eq!(adr.len(), 4, "{adr:?}");
    for a in adr {
        let r = a["adr"].as_f64().unwrap();
        assert!((0.95..1.5).contains(&r), "{a}");
    }
    let m: serde_json::Value = serde_json::from_str(&text(whole.join("manifest.json"))).unwrap();
    assert!(m["screening"]["crossings"].as_u64().unwrap() > 40);

    let mut args = vec!["merge".to_string()];
    for k in [2, 1] {
        let s = dir.join(format!("shard-{k}"));
        ok(&run(&[
            "run",
            "--config",
            &cfg,
            "--out",
            s.to_str().unwrap(),
            "--shard",
            &format!("{k}/2"),
        ]));
        assert!(!s.join("fits.json").exists(), "a shard makes no fits");
        args.push(s.display().to_string());
    }
    let merged = dir.join("merged");
    args.extend(["--out".into(), merged.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&run(&args));
    for f in SAME {
        assert!(
            text(whole.join(f)) == text(merged.join(f)),
            "{f} differs between 1 shard and 2 merged"
        );
    }
    let mm: serde_json::Value = serde_json::from_str(&text(merged.join("manifest.json"))).unwrap();
    assert_eq!(mm["screening"], m["screening"]);

    // A shard whose events.csv was cut is refused, naming the file: through a record, by the
    // line; at a line's end (every record whole), by its checksum.
    let s1 = dir.join("shard-1");
    let s2 = dir.join("shard-2");
    let ev = text(s1.join("events.csv"));
    let half = ev.len() / 2;
    let at_line = ev[..half].rfind('\n').unwrap() + 1;
    let again = dir.join("again");
    for (cut, needle) in [(half, "line"), (at_line, "SHA-256")] {
        fs::write(s1.join("events.csv"), &ev[..cut]).unwrap();
        let o = run(&[
            "merge",
            s1.to_str().unwrap(),
            s2.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
            "--force",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("events.csv") && err.contains(needle), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!again.join("events.csv").exists(), "a failed merge left events.csv");
    }
    // And a shard missing is named.
    let o = run(&["merge", s2.to_str().unwrap(), "--out", again.to_str().unwrap(), "--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("missing: 1/2"), "{err}");
}

#[test]
fn an_event_rerun_by_daf_pass_has_the_static_effect_of_events_csv() {
    let dir = temp_dir("screened-event");
    let cfg = write_cfg(&dir, "");
    let cfg = {
        // Eight days are enough to find events; no fits needed.
        let t = text(&cfg).replace("days = 40", "days = 8");
        fs::write(&cfg, t).unwrap();
        cfg
    };
    let out = dir.join("run");
    ok(&run(&["run", "--config", &cfg, "--out", out.to_str().unwrap()]));
    let events = text(out.join("events.csv"));
    let mut rdr = csv::Reader::from_reader(events.as_bytes());
    let header = rdr.headers().unwrap().clone();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    let mut checked = 0;
    for r in rows.iter().filter(|r| &r[col("class")] == "A").take(3) {
        let (day, event) = (&r[col("day")], &r[col("event")]);
        let o = run(&["config", "event", "--day", day, "--event", event, &cfg]);
        ok(&o);
        let pass_cfg = dir.join(format!("pass-{day}-{event}.toml"));
        fs::write(&pass_cfg, &o.stdout).unwrap();
        let pass_out = dir.join(format!("pass-{day}-{event}"));
        ok(&run(&[
            "pass",
            "--config",
            pass_cfg.to_str().unwrap(),
            "--out",
            pass_out.to_str().unwrap(),
        ]));
        let s: serde_json::Value =
            serde_json::from_str(&text(pass_out.join("summary.json"))).unwrap();
        let s_pass = s["locations"][0]["s_max_m"].as_f64().unwrap();
        let s_event: f64 = r[col("s_max_m")].parse().unwrap();
        let s_screen: f64 = r[col("s_screen_m")].parse().unwrap();
        // The same vehicles on the same deck: the same static solution, to round-off.
        assert!(
            (s_pass / s_event - 1.0).abs() < 1e-9,
            "day {day} event {event}: {s_pass} vs {s_event}"
        );
        // The screen's influence lines sample the event every 0.5 m or less: within 0.1 %.
        assert!((s_screen / s_event - 1.0).abs() < 1e-3, "screen {s_screen} vs {s_event}");
        checked += 1;
    }
    assert_eq!(checked, 3);
    let o = run(&["config", "event", "--day", "3", "--event", "99", &cfg]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--event 99"), "{err}");
}

#[test]
fn bad_screening_keys_exit_2_naming_the_key() {
    let dir = temp_dir("screened-bad");
    let cases = [
        ("days = 40", "days = 0", "screening.days"),
        ("top_per_day = 2", "top_per_day = 0", "screening.top_per_day"),
        (
            "return_periods_years = [2.0, 10.0]",
            "return_periods_years = [0.5]",
            "fit.return_periods_years[0]",
        ),
        (
            "return_periods_years = [2.0, 10.0]",
            "return_periods_years = [10.0, -1.0]",
            "fit.return_periods_years[1]",
        ),
        (
            "model = \"beam\"",
            "model = \"beam\"\n[traffic]\nboundary = \"ring\"",
            "traffic.boundary",
        ),
    ];
    for (from, to, key) in cases {
        let p = dir.join("bad.toml");
        fs::write(&p, STUDY.replace(from, to)).unwrap();
        let out = dir.join("out");
        let o = run(&["run", "--config", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(key), "{to}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!out.join("daily_maxima.csv").exists(), "{to}: a file was written");
    }
}
