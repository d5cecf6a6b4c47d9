//! The screened study end to end: a crawling truck on a smooth road has no dynamic increment
//! (ADR = 1), and keeping more events per day leaves the characteristic values unchanged.

use daf_study::Scenario;
use daf_study::physics::StudyContext;
use daf_study::scenario::StudyMethod;
use daf_study::screen::{ScreenSetup, run_days, targets};
use daf_study::screen_fits::{DailySeries, ScreenedFits, fit_screened};

fn screened(sc: Scenario) -> ScreenedFits {
    screened_with_series(sc).1
}

fn screened_with_series(sc: Scenario) -> (DailySeries, ScreenedFits) {
    let ctx = StudyContext::new(sc).expect("valid scenario");
    let setup = ScreenSetup::new(&ctx).expect("screening setup");
    let days: Vec<usize> = (0..ctx.scenario.screening.days).collect();
    let results = run_days(&ctx, &setup, &days, &|| {}).expect("days run");
    let mut series = DailySeries::new(setup.outputs().len(), &ctx.scenario.study.classes);
    for d in &results {
        series.push(d);
    }
    let girders = ctx.bridge.girders().len();
    let fits = fit_screened(&ctx.scenario, &targets(&ctx), girders, &series).expect("fits");
    (series, fits)
}

/// A small screened study on the line beam: one class, short days, quick fits.
fn base() -> Scenario {
    let mut sc = Scenario { bridge: Default::default(), ..Scenario::default() };
    sc.simulation = Default::default();
    sc.study.method = StudyMethod::Screened;
    sc.study.examples = 0;
    sc.output.locations = vec![0.5];
    sc.fit.threshold = "q0.6".into();
    sc.fit.chains = 2;
    sc.fit.iterations = 6000;
    sc.fit.burn_in = 1000;
    sc.fit.return_periods_years = vec![2.0, 10.0];
    sc
}

#[test]
fn crawling_trucks_on_a_smooth_road_give_adr_one() {
    let mut sc = base();
    sc.study.classes = vec!["none".into()];
    sc.screening.days = 120;
    sc.screening.day_length = 3600.0;
    let t = &mut sc.traffic;
    // 1 m cells at one cell a second: trucks crawl at 1 m/s, 40 s apart at least, one lane.
    t.lanes = 1;
    t.cell_length = 1.0;
    t.max_speed = vec![1];
    t.slowdown = 0.0;
    t.flow = vec![30.0];
    t.min_headway = 40.0;
    t.upstream_length = 60.0;
    t.downstream_length = 30.0;
    t.warmup = 200.0;
    t.classes.truncate(1);
    sc.roughness.lane_width = 3.75;
    sc.simulation.approach_length = 5.0;
    sc.simulation.dt = 0.004;
    let f = screened(sc);
    assert_eq!(f.adr.len(), 2, "{:?}", f.fits.iter().map(|x| &x.outcome).collect::<Vec<_>>());
    for a in &f.adr {
        // The crawl's dynamic increment is O(v / (2 f1 L)) ≈ 0.4 %; the two fits' Monte Carlo
        // error is smaller still.
        assert!((a.adr - 1.0).abs() < 0.01, "ADR {} at {} years", a.adr, a.period_years);
        assert!(a.posterior.q025 < 1.0 && a.posterior.q975 > 1.0, "{:?}", a.posterior);
    }
}

#[test]
fn more_events_per_day_leave_the_characteristic_values_unchanged() {
    let mut sc = base();
    sc.study.classes = vec!["B".into()];
    sc.screening.days = 150;
    sc.screening.day_length = 2.0 * 3600.0;
    let run = |top: usize| {
        let mut s = sc.clone();
        s.screening.top_per_day = top;
        screened_with_series(s)
    };
    let ((sf, few), (sm, many)) = (run(2), run(5));
    // The static daily maxima are the same days' maxima whatever is kept.
    assert_eq!(sf.statics, sm.statics);
    let (tf, tm) = (&sf.totals["B"][0], &sm.totals["B"][0]);
    let mut raised = 0;
    let mut rise: f64 = 0.0;
    for (a, b) in tf.iter().zip(tm) {
        // The five events of a day hold its two: the day's total cannot fall.
        assert!(b >= a, "{b} < {a}");
        if b > a {
            raised += 1;
            rise = rise.max(b / a - 1.0);
        }
    }
    // Some days do gain from the extra events (else the test would show nothing), by a few %.
    assert!(raised > 0 && rise < 0.2, "{raised} days raised, by up to {rise}");
    for (a, b) in few.adr.iter().zip(&many.adr) {
        assert_eq!(a.period_years, b.period_years);
        // The days raised are not the days whose maxima govern the tail: the levels move by
        // far less than the ADR's posterior spread (sd ≈ 0.025 here).
        let rel = (a.total_m / b.total_m - 1.0).abs();
        assert!(rel < 0.002, "{} years: total {} vs {}", a.period_years, a.total_m, b.total_m);
        assert!((a.adr - b.adr).abs() < 0.002, "ADR {} vs {}", a.adr, b.adr);
    }
}
