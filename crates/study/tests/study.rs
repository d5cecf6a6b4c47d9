//! Library tests of a study: reproducibility across threads and shards, the physics' trend over
//! roughness classes, the fit path on data of known distribution, and merge refusals.

use daf_study::Scenario;
use daf_study::analysis::analyse;
use daf_study::manifest::{Manifest, Timings};
use daf_study::merge::{ShardInput, merge_shards};
use daf_study::physics::StudyContext;
use daf_study::runner::run_samples;
use daf_study::samples::{SampleRow, to_csv};
use daf_study::scenario::Measure;
use daf_study::shard::Shard;

fn small(samples: usize) -> Scenario {
    let mut sc = Scenario::default();
    sc.study.samples = samples;
    sc.study.examples = 1;
    sc.traffic.duration = 8.0;
    sc
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap()
}

fn rows(ctx: &StudyContext, shard: Shard, threads: usize) -> Vec<SampleRow> {
    pool(threads).install(|| run_samples(ctx, shard, &|| {})).unwrap().rows
}

#[test]
fn samples_do_not_depend_on_threads_or_shards() {
    let ctx = StudyContext::new(small(5)).unwrap();
    let one = rows(&ctx, Shard::WHOLE, 1);
    let two = rows(&ctx, Shard::WHOLE, 2);
    assert_eq!(to_csv(&one), to_csv(&two));
    let manifest = |k| {
        let shard = Shard { k, n: 2 };
        Manifest::new(&ctx.scenario, "b".into(), shard, shard.indices(5), 1, Timings::default())
    };
    let locations = ctx.scenario.output.locations.clone();
    let merge = |s: &[ShardInput]| merge_shards(s, &locations, ctx.outputs_per_location());
    let shards: Vec<ShardInput> = (1..=2)
        .map(|k| ShardInput {
            name: format!("s{k}"),
            manifest: manifest(k),
            rows: rows(&ctx, Shard { k, n: 2 }, 2),
        })
        .collect();
    let merged = merge(&shards).unwrap();
    assert_eq!(to_csv(&merged), to_csv(&one));

    // Refusals name the shard.
    let e = merge(&shards[..1]).unwrap_err().to_string();
    assert!(e.contains("missing: 2/2"), "{e}");
    let doubled = [&shards[0], &shards[0], &shards[1]]
        .iter()
        .map(|s| ShardInput {
            name: s.name.clone(),
            manifest: s.manifest.clone(),
            rows: s.rows.clone(),
        })
        .collect::<Vec<_>>();
    let e = merge(&doubled).unwrap_err().to_string();
    assert!(e.contains("more than once: 1/2"), "{e}");
    let mut other =
        ShardInput { name: "x".into(), manifest: manifest(2), rows: shards[1].rows.clone() };
    other.manifest.scenario_hash = "0".repeat(64);
    let e = merge(&[
        ShardInput { name: "s1".into(), manifest: manifest(1), rows: shards[0].rows.clone() },
        other,
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("scenario hash"), "{e}");
    // Shards written by two different builds of `daf` are refused (F's Slurm finding).
    let mut odd =
        ShardInput { name: "s2".into(), manifest: manifest(2), rows: shards[1].rows.clone() };
    odd.manifest.build = "c".into();
    let first =
        ShardInput { name: "s1".into(), manifest: manifest(1), rows: shards[0].rows.clone() };
    let e = merge(&[first, odd]).unwrap_err().to_string();
    assert!(e.contains("build"), "{e}");

    // A shard whose samples.csv is not exactly its rows is refused, naming the folder: a row
    // deleted, a row doubled, a row at a location the scenario does not have, and a manifest
    // whose indices are not the shard's share.
    let tampered = |f: &dyn Fn(&mut ShardInput)| {
        let mut s2 =
            ShardInput { name: "s2".into(), manifest: manifest(2), rows: shards[1].rows.clone() };
        f(&mut s2);
        let s1 =
            ShardInput { name: "s1".into(), manifest: manifest(1), rows: shards[0].rows.clone() };
        merge(&[s1, s2]).unwrap_err().to_string()
    };
    let e = tampered(&|s| {
        s.rows.remove(3);
    });
    assert!(e.contains("s2") && e.contains("rows"), "deleted row: {e}");
    let e = tampered(&|s| {
        let r = s.rows[3].clone();
        s.rows.push(r);
    });
    assert!(e.contains("s2") && e.contains("more than once"), "doubled row: {e}");
    let e = tampered(&|s| s.rows[0].fraction = 0.126);
    assert!(e.contains("0.126") && e.contains("output.locations"), "odd location: {e}");
    let e = tampered(&|s| s.manifest.sample_indices = vec![1]);
    assert!(e.contains("sample indices"), "odd indices: {e}");
    let e = tampered(&|s| s.rows[0].sample = 0);
    assert!(e.contains("does not list"), "foreign sample: {e}");
}

/// No crossing is cut short (docs/study.md): with a 2 s window a vehicle that has just reached the
/// deck at the window's end would, cut there, load it far less than its full crossing does. One
/// vehicle type at its nominal loads on a smooth road: every sample's largest static midspan
/// deflection must be the peak of the heaviest full crossing, Σ P_j δ(L/2; x_j) maximised over
/// the front axle's position (the deck's own static solution). Sampled every dt·v ≈ 2 cm, the
/// flat peak is missed by far less than the 0.1 % allowed; a cut crossing misses it by tens of
/// percent.
#[test]
fn samples_follow_every_crossing_to_its_end() {
    let sc = Scenario::from_toml_str(
        r#"
[study]
classes = ["none"]
samples = 4
examples = 0
[traffic]
duration = 2.0
flow = [300.0, 0.0, 0.0]
[[traffic.class]]
name = "truck_2"
share = 1.0
[fleet]
vary_gvw = false
[output]
locations = [0.5]
"#,
    )
    .unwrap();
    let ctx = StudyContext::new(sc).unwrap();
    let span = ctx.span();
    let truck = daf_sim::fleet::lookup("truck_2", "test")
        .unwrap()
        .build(daf_sim::Trajectory::Constant { speed: 20.0, entry_time: 0.0 }, 0)
        .unwrap();
    use daf_sim::Vehicle as _;
    let contacts: Vec<(f64, f64)> =
        (0..truck.n_contacts()).map(|j| (truck.contact_offset(j), truck.static_load(j))).collect();
    let rear = contacts.iter().map(|c| c.0).fold(0.0, f64::max);
    let peak = (0..=((span + rear) * 100.0) as usize)
        .map(|k| {
            let x = k as f64 / 100.0;
            let loads: Vec<(f64, f64, f64)> = contacts
                .iter()
                .map(|&(o, p)| (x - o, 0.0, p))
                .filter(|&(xa, _, _)| xa >= 0.0 && xa <= span)
                .collect();
            ctx.bridge.shape_at(0.5 * span, 0.0).value(&ctx.bridge.static_solution(&loads))
        })
        .fold(0.0, f64::max);
    assert!(peak > 0.0);
    let r = rows(&ctx, Shard::WHOLE, 2);
    assert_eq!(r.len(), 4);
    for row in &r {
        assert!(
            (row.s_max_m / peak - 1.0).abs() < 1e-3,
            "sample {}: s_max {} m against a full crossing's {peak} m",
            row.sample,
            row.s_max_m
        );
        // The free-vibration tail after the crossing leaves a positive dynamic increment.
        assert!(row.dd_max_m > 0.0 && row.daf_n > 1.0, "{row:?}");
    }
}

/// The trend the physics must show (the paper's Fig. 8 and Table 1): rougher roads, larger
/// dynamic increments. With 12 samples per class the class means of midspan DAF_N differ by
/// several standard errors in our runs (A ≈ 1.09, B ≈ 1.13, C ≈ 1.23, sd ≈ 0.03–0.08), so the
/// ordering is a real check, not luck.
#[test]
fn mean_daf_n_grows_from_a_to_c() {
    let ctx = StudyContext::new(small(12)).unwrap();
    let r = rows(&ctx, Shard::WHOLE, 2);
    let mean = |c: &str| {
        let v: Vec<f64> = r
            .iter()
            .filter(|r| r.class == c && r.fraction == 0.5 && r.governing)
            .map(|r| r.daf_n)
            .collect();
        assert_eq!(v.len(), 12);
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (a, b, c) = (mean("A"), mean("B"), mean("C"));
    assert!(a > 1.0 && a < b && b < c, "mean DAF_N A {a}, B {b}, C {c}");
    // Every sample loads the deck: at its governing girder and its section both measures are
    // finite. (A far girder under a single truck in the opposite lane can be lifted all along,
    // max D_sta = 0: its DAF is undefined, NaN, as on an unloaded beam.)
    for row in &r {
        if row.governing || row.girder.is_none() {
            assert!(row.s_max_m > 0.0 && row.daf.is_finite() && row.daf_n.is_finite(), "{row:?}");
        }
        assert!(row.vehicles >= 1 && row.heaviest_gvw_kn > 0.0);
    }
}

/// The fit path on rows whose DAF is a known GPD above 1.2 (σ = 0.05, ξ = −0.3, the shape of the
/// paper's Table 2): the fit is made, its seed depends on its identity, the JSON is the same
/// bytes twice, and the report numbers are the fit's own.
#[test]
fn fits_on_known_data_are_made_and_reproducible() {
    let mut sc = Scenario::default();
    sc.study.classes = vec!["A".into()];
    sc.study.samples = 200;
    sc.study.examples = 0;
    sc.output.locations = vec![0.5];
    sc.fit.iterations = 4000;
    sc.fit.burn_in = 1000;
    let ctx = StudyContext::new(sc).unwrap();
    // Deterministic GPD quantiles at plotting positions: x = u + σ/ξ((1 − p)^−ξ − 1).
    let (u, s, k) = (1.2, 0.05, -0.3);
    let rows: Vec<SampleRow> = (0..200)
        .map(|i| {
            let p = (i as f64 + 0.5) / 200.0;
            let x = u + s / k * ((1.0 - p).powf(-k) - 1.0);
            SampleRow {
                class: "A".into(),
                sample: i,
                fraction: 0.5,
                x_m: 15.0,
                girder: None,
                governing: true,
                d_max_m: x * 1e-3,
                s_max_m: 1e-3,
                dd_max_m: (x - 1.0) * 1e-3,
                daf: x,
                daf_n: x + 0.01,
                vehicles: 3,
                max_on_span: 1,
                heaviest_gvw_kn: 300.0,
                heaviest_lane: 0,
                contact_losses: 0,
            }
        })
        .collect();
    let a1 = analyse(&ctx, rows.clone()).unwrap();
    let a2 = analyse(&ctx, rows).unwrap();
    let j1 = daf_study::fits::fits_json(&a1.fits);
    assert_eq!(j1, daf_study::fits::fits_json(&a2.fits));
    assert_eq!(a1.fits.len(), 2);
    assert_ne!(a1.fits[0].seed, a1.fits[1].seed);
    for f in &a1.fits {
        let fs = f.summary().unwrap_or_else(|| panic!("skipped: {:?}", f.skipped()));
        // q0.8 of 200 values: 40 exceedances, λ_u = 0.2.
        assert_eq!(fs.n_exceed, 40);
        assert!((fs.rate - 0.2).abs() < 1e-12);
        // All of these data lie below the true end point u − σ/ξ = 1.3667 (+0.01 for daf_n);
        // the fitted ξ must be negative and the bound near it (within 0.03, a loose band for 40
        // exceedances).
        assert!(fs.xi < 0.0, "{}", fs.xi);
        let shift = if f.measure == Measure::DafN { 0.01 } else { 0.0 };
        let ub = fs.upper_bound_gpd.unwrap();
        assert!((ub - (u - s / k + shift)).abs() < 0.03, "{ub}");
        assert_eq!(fs.return_levels.len(), 4);
        for l in &fs.return_levels {
            assert!(l.gpd[1] <= l.gpd[0] && l.gpd[0] <= l.gpd[2]);
            assert!(!l.draws.is_empty() && l.draws.len() <= daf_study::fits::DRAWS_KEPT);
        }
    }
    assert!(j1.contains("\"status\": \"fitted\""));
}

#[test]
fn small_samples_skip_fits_with_a_reason() {
    let ctx = StudyContext::new(small(3)).unwrap();
    let r = rows(&ctx, Shard::WHOLE, 2);
    let an = analyse(&ctx, r).unwrap();
    // 3 classes × 7 locations × (governing girder, section) × 2 measures.
    assert_eq!(an.fits.len(), 3 * 7 * 2 * 2);
    for f in &an.fits {
        let why = f.skipped().expect("3 samples cannot be fitted");
        assert!(why.contains("exceed"), "{why}");
        assert!(why.contains("`study.samples`"), "{why}");
    }
    assert_eq!(an.examples.len(), 3);
    assert_eq!(an.summaries.len(), 3 * 7 * 2);
    assert!(an.codes.iter().any(|c| c.code.contains("JTG")));
}

/// A study on the hand-made weigh-in-motion record of `scripts/make_wim_sample.py`, each window
/// in turn on a smooth road.
fn wim_scenario(format: daf_sim::traffic::wim::WimFormat, file: &str) -> Scenario {
    use daf_sim::traffic::wim::WindowChoice;
    use daf_study::traffic_config::{TrafficSource, WimConfig};
    // The line beam: the reference below is the beam's closed-form influence line.
    let mut sc =
        Scenario { bridge: daf_study::deck::BridgeSection::default(), ..Default::default() };
    sc.simulation.modes = 10;
    sc.study.classes = vec!["none".into()];
    sc.study.samples = 4;
    sc.study.examples = 1;
    sc.traffic.source = TrafficSource::Wim;
    sc.traffic.wim = Some(WimConfig {
        file: format!("{}/../sim/tests/data/wim/{file}", env!("CARGO_MANIFEST_DIR")),
        format,
        windows: WindowChoice::Sequential,
        direction: 1,
        skip_bad: 0,
        centre_transverse: 1.8,
    });
    sc
}

/// Static maxima of the record's windows against an independent computation: the closed-form
/// deflection influence line of a simply supported beam (`δ(x; a) = P b x (L² − b² − x²) /
/// (6 EI L)` for `x ≤ a`, `b = L − a`, and its mirror), summed over the recorded axles at their
/// recorded arrival times and speeds (read from `truth.json`, not through the reader), maximised
/// over a 0.1 ms grid. The solver samples every 1 ms, so near a peak it can miss at most
/// `(v·0.5 ms)²` of curvature, a few 1e-7 relative (7e-7 measured): the bound 3e-6 is what the
/// FE beam (exact at its nodes for point loads) and the time grid together must meet.
#[test]
fn wim_static_maxima_match_the_influence_line() {
    use daf_sim::traffic::wim::WimFormat;
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!(
            "{}/../sim/tests/data/wim/truth.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    let vehicles = truth["castor"].as_array().unwrap();
    let (l, ei) = (30.0f64, 3.25e10 * 2.9);
    let delta = |x: f64, a: f64| {
        if !(0.0..=l).contains(&a) {
            return 0.0;
        }
        let (x, a) = if x <= a { (x, a) } else { (l - x, l - a) };
        let b = l - a;
        b * x * (l * l - b * b - x * x) / (6.0 * ei * l)
    };
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    for (format, file) in [(WimFormat::Castor, "sample.castor"), (WimFormat::Csv, "sample.csv")] {
        let ctx = StudyContext::new(wim_scenario(format, file)).unwrap();
        let counts = &ctx.wim.as_ref().unwrap().counts;
        assert_eq!((counts.windows, counts.other_direction, counts.unrepresented()), (4, 1, 2));
        for (k, window) in truth["windows"].as_array().unwrap().iter().enumerate() {
            let r = daf_study::physics::run_sample(&ctx, "none", k).unwrap();
            let ids: Vec<usize> =
                window.as_array().unwrap().iter().map(|i| i.as_u64().unwrap() as usize).collect();
            assert_eq!(r.vehicles, ids.len(), "window {k}");
            // Each axle: (arrival time of the front axle, speed, offset behind it, load).
            let mut axles = Vec::new();
            for &i in &ids {
                let v = &vehicles[i - 1];
                let mut offset = 0.0;
                let spacings = v["axle_spacings_m"].as_array().unwrap();
                for (j, p) in v["axle_loads_n"].as_array().unwrap().iter().enumerate() {
                    if j > 0 {
                        offset += num(&spacings[j - 1]);
                    }
                    axles.push((num(&v["time_s"]), num(&v["speed_m_s"]), offset, num(p)));
                }
            }
            let t0 = axles.iter().map(|a| a.0).fold(f64::INFINITY, f64::min);
            let t1 = axles.iter().map(|a| a.0 + (l + a.2) / a.1).fold(0.0, f64::max);
            for loc in &r.locations {
                let x = loc.x_m;
                let n = ((t1 - t0) / 1e-4).ceil() as usize;
                let reference = (0..=n)
                    .map(|s| {
                        let t = t0 + s as f64 * 1e-4;
                        axles.iter().map(|a| a.3 * delta(x, a.1 * (t - a.0) - a.2)).sum::<f64>()
                    })
                    .fold(0.0, f64::max);
                let rel = loc.s_max_m / reference - 1.0;
                assert!(
                    rel.abs() < 3e-6,
                    "{file} window {k} x = {x}: {} vs {reference}",
                    loc.s_max_m
                );
            }
        }
    }
}

#[test]
fn automaton_scenarios_resolve_as_before_and_wim_keys_round_trip() {
    // No `source` key and no [traffic.wim] table in a resolved automaton scenario: its hash
    // (shards, merges) is what it was before the keys existed.
    let text = Scenario::default().to_toml();
    assert!(!text.contains("source") && !text.contains("[traffic.wim]"), "{text}");
    let sc = wim_scenario(daf_sim::traffic::wim::WimFormat::Csv, "sample.csv");
    let back = Scenario::from_toml_str(&sc.to_toml()).unwrap();
    assert_eq!(back, sc);
    // Errors name the key.
    let mut bad = sc.clone();
    bad.study.samples = 5;
    let e = StudyContext::new(bad).err().unwrap().to_string();
    assert!(e.contains("study.samples") && e.contains("4 window"), "{e}");
    let mut bad = sc.clone();
    bad.traffic.wim.as_mut().unwrap().file = "/nonexistent/record.csv".into();
    let e = StudyContext::new(bad).err().unwrap();
    assert!(e.is_bad_input() && e.to_string().contains("traffic.wim.file"), "{e}");
    let mut bad = sc;
    bad.traffic.wim = None;
    let e = StudyContext::new(bad).err().unwrap().to_string();
    assert!(e.contains("traffic.wim"), "{e}");
    let e = Scenario::from_toml_str(
        "[traffic]\nsource = \"wim\"\n[traffic.wim]\nfile = \"x\"\nformat = \"bedit\"\n",
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("format") || e.contains("bedit"), "{e}");
}

/// The CSA S6 design vehicle of a WIM study comes from the record, not the unused automaton mix.
#[test]
fn wim_csa_axles_come_from_the_record() {
    let ctx =
        StudyContext::new(wim_scenario(daf_sim::traffic::wim::WimFormat::Castor, "sample.castor"))
            .unwrap();
    // Represented, direction 1: axle counts 5, 2, 3, 6, 4, 2: two 2-axle vehicles of six.
    let (n, why) = daf_study::analysis::csa_axles(&ctx);
    assert_eq!(n, 2);
    assert!(why.contains("WIM record, 33.3 %"), "{why}");
}

#[test]
fn example_histories_kept_by_the_sample_stage_are_the_re_simulated_ones() {
    // The report's example samples are taken from the sample stage where it ran them; a
    // shard holding none of them leaves them to be re-simulated. Both ways give the same
    // histories, class by class.
    let mut sc = small(3);
    sc.study.examples = 2;
    let ctx = StudyContext::new(sc).unwrap();
    let set = pool(2).install(|| run_samples(&ctx, Shard::WHOLE, &|| {})).unwrap();
    assert_eq!(set.examples.len(), 2 * ctx.scenario.study.classes.len());
    let again = daf_study::analysis::example_histories(&ctx).unwrap();
    let kept = daf_study::analysis::example_histories_with(&ctx, set.examples.clone()).unwrap();
    assert_eq!(kept, again);
    assert_eq!((kept[0].class.as_str(), kept[0].sample), ("A", 0));
    assert_eq!((kept[1].class.as_str(), kept[1].sample), ("A", 1));
    assert!(kept.iter().all(|h| !h.t_s.is_empty()));
    // A shard of the second sample alone keeps one example per class; the rest are re-run.
    let shard = Shard { k: 2, n: 3 };
    let part = pool(1).install(|| run_samples(&ctx, shard, &|| {})).unwrap();
    assert!(part.examples.iter().all(|h| h.sample == 1));
    assert_eq!(part.examples.len(), ctx.scenario.study.classes.len());
    let filled = daf_study::analysis::example_histories_with(&ctx, part.examples).unwrap();
    assert_eq!(filled, again);
}
