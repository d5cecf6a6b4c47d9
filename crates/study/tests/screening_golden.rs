//! The screened days of the default scenario, bit for bit: a fingerprint of every field of
//! three days' [`DayScreen`](daf_sim::screening::DayScreen) (counts, kept events, peaks, their
//! vehicles' knots), recorded before the automaton and the screening loop were sped up
//! (issue 11). Any change to the random draws, the traffic rules or the screening's results
//! changes it; a deliberate change of the model must record it anew (the test prints it).

use daf_study::Scenario;
use daf_study::physics::StudyContext;
use daf_study::scenario::StudyMethod;
use daf_study::screen::ScreenSetup;

/// FNV-1a, 64 bits: a fixed hash (std's `DefaultHasher` may change between releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

#[test]
fn default_days_are_unchanged() {
    let mut sc = Scenario::default();
    sc.study.method = StudyMethod::Screened;
    let ctx = StudyContext::new(sc).expect("the default scenario is valid");
    let setup = ScreenSetup::new(&ctx).expect("screening setup");
    let mut got = Vec::new();
    for day in [0, 1, 7] {
        let ds = setup.screen(&ctx, day).expect("day screened");
        // `{:?}` prints every float exactly (shortest round-trip form).
        got.push((day, ds.events, fnv1a(format!("{ds:?}").as_bytes())));
    }
    eprintln!("{got:?}");
    let want: [(usize, u64, u64); 3] = [
        (0, 11908, 4072531317703957017),
        (1, 11909, 12061896139908811586),
        (7, 11929, 11766626310170435240),
    ];
    assert_eq!(got, want);
}
