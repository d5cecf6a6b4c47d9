//! Bad inputs give structured errors naming the option or value, never a panic.

use daf_evt::{EvtError, McmcOptions, Param, PotOptions, PriorSpec, ThresholdSpec, fit_pot};

fn data() -> Vec<f64> {
    crate::common::gpd_sample(200, 1.0, 0.1, 1, 0)
}

#[test]
fn too_few_exceedances() {
    let d = data();
    let opts = PotOptions::default().threshold(ThresholdSpec::Quantile(0.95));
    match fit_pot(&d, &opts) {
        Err(EvtError::TooFewExceedances { found: 10, required: 20, .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn nan_and_short_data() {
    let mut d = data();
    d[17] = f64::NAN;
    let e = fit_pot(&d, &PotOptions::default()).unwrap_err();
    assert!(matches!(e, EvtError::InvalidData { index: 17, .. }), "{e:?}");
    assert!(fit_pot(&[1.0, 2.0], &PotOptions::default()).is_err());
}

#[test]
fn bad_options_name_the_option() {
    let d = data();
    let q = ThresholdSpec::Quantile(0.8);
    let cases: Vec<(PotOptions, Param)> = vec![
        (PotOptions::default().threshold(q).periods(vec![2.0]), Param::Periods),
        (PotOptions::default().threshold(q).per_period(0.0), Param::PerPeriod),
        (
            PotOptions::default().threshold(q).mcmc(McmcOptions::default().burn_in(30_000)),
            Param::BurnIn,
        ),
        (PotOptions::default().threshold(q).mcmc(McmcOptions::default().chains(0)), Param::Chains),
        (
            PotOptions::default().threshold(q).prior(PriorSpec::MleInformed { scale: -1.0 }),
            Param::PriorScale,
        ),
    ];
    for (opts, name) in cases {
        let e = fit_pot(&d, &opts).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
        assert_eq!(e.param(), Some(name), "{name}: {e}");
        assert!(e.to_string().contains(&format!("`{}`", name.name())), "{name}: {e}");
    }
}
