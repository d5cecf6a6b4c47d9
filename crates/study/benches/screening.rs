//! Speed of the screened study on one core (`docs/performance.md`): one day of the default
//! traffic screened statically on the paper's grillage (7 locations × 5 girders and the
//! section), the same with every interval evaluated (no pruning), and the coupled re-run of
//! one critical event.
//!
//! `cargo bench -p daf-study --bench screening`

use std::hint::black_box;

use daf_study::Scenario;
use daf_study::physics::StudyContext;
use daf_study::scenario::StudyMethod;
use daf_study::screen::{ScreenSetup, rerun_event, reruns};

fn main() {
    divan::main();
}

fn context() -> StudyContext {
    let mut sc = Scenario::default();
    sc.study.method = StudyMethod::Screened;
    StudyContext::new(sc).expect("the default scenario is valid")
}

/// One day (86 400 s) of the default traffic, screened with pruning.
#[divan::bench(sample_count = 5)]
fn one_day(bencher: divan::Bencher) {
    let ctx = context();
    let setup = ScreenSetup::new(&ctx).unwrap();
    let mut day = 0;
    bencher.bench_local(|| {
        day += 1;
        black_box(setup.screen(&ctx, day).unwrap())
    });
}

/// One day with every occupied interval evaluated: what the pruning saves.
#[divan::bench(sample_count = 2)]
fn one_day_unpruned(bencher: divan::Bencher) {
    let ctx = context();
    let mut setup = ScreenSetup::new(&ctx).unwrap();
    setup.options_mut().prune = false;
    bencher.bench_local(|| black_box(setup.screen(&ctx, 0).unwrap()));
}

/// The coupled re-run of day 0's first critical event on class B.
#[divan::bench(sample_count = 10)]
fn rerun_one_event(bencher: divan::Bencher) {
    let ctx = context();
    let setup = ScreenSetup::new(&ctx).unwrap();
    let ds = setup.screen(&ctx, 0).unwrap();
    let k = reruns(&ds)[0];
    bencher.bench_local(|| black_box(rerun_event(&ctx, "B", 0, &ds.kept[k]).unwrap()));
}

/// Counts of one day (printed once): occupied and evaluated intervals.
#[divan::bench(sample_count = 1)]
fn counts(bencher: divan::Bencher) {
    let ctx = context();
    let setup = ScreenSetup::new(&ctx).unwrap();
    let ds = setup.screen(&ctx, 3).unwrap();
    eprintln!(
        "crossings {} events {} occupied {} evaluated {} samples {} kept {} reruns {}",
        ds.crossings,
        ds.events,
        ds.occupied,
        ds.evaluated,
        ds.samples,
        ds.kept.len(),
        reruns(&ds).len()
    );
    bencher.bench_local(|| 1);
}

/// The automaton alone for one day (86 400 updates after the warm-up): the floor under
/// [`one_day`].
#[divan::bench(sample_count = 5)]
fn automaton_day(bencher: divan::Bencher) {
    let ctx = context();
    let mut day = 0;
    bencher.bench_local(|| {
        day += 1;
        let mut rng = daf_study::seeds::day_rng(1, day, daf_study::seeds::Component::Traffic);
        let mut road = daf_sim::traffic::RoadStream::new(&ctx.traffic, 30.0, 25.0, &mut rng)
            .expect("open road");
        for _ in 0..86_700 {
            road.step();
        }
        black_box(road.updates())
    });
}
