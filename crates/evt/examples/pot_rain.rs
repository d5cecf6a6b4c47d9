//! A peaks-over-threshold analysis of a real data set, stage by stage: Coles (2001, §4.4.1),
//! daily rainfall in south-west England, 1914–1962, GPD above u = 30 mm (the data and their
//! licence: `tests/data/README.md`). Coles prints σ̂ = 7.44, ξ̂ = 0.184 and a 100-year level of
//! 106.3 mm.
//!
//! `cargo run --release -p daf-evt --example pot_rain`

use daf_evt::{PotOptions, ThresholdSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rain.csv");
    let text = std::fs::read_to_string(path)?;
    let rain: Vec<f64> =
        text.lines().skip(1).map(|l| l.trim().parse()).collect::<Result<_, _>>()?;

    // 365 observations per year, so the periods are years.
    let opts = PotOptions::default()
        .threshold(ThresholdSpec::Value(30.0))
        .per_period(365.0)
        .periods(vec![10.0, 100.0]);

    // Stage by stage: the MLE and its levels need no MCMC.
    let d = daf_evt::select_threshold(&rain, None, &opts, &|_, _| {})?;
    let mle = daf_evt::pot_mle(&d)?;
    println!(
        "{} days, {} exceedances of u = {} mm: σ̂ = {:.3} mm (se {:.3}), ξ̂ = {:.4} (se {:.4})",
        d.n(),
        d.exceedances.len(),
        d.threshold,
        mle.sigma,
        mle.se_sigma,
        mle.xi,
        mle.se_xi
    );
    let [ks, ad] = daf_evt::pot_gof(&d, &mle, 0, 1);
    println!(
        "KS D = {:.4} (p = {:.3}), AD A² = {:.3}",
        ks.statistic,
        ks.p_value.unwrap(),
        ad.statistic
    );
    for l in daf_evt::pot_mle_levels(&d, &mle, &opts.periods)? {
        println!(
            "{:>4}-year level {:.1} mm, delta 95 % [{:.1}, {:.1}], profile 95 % [{:.1}, {}]",
            l.period,
            l.mle,
            l.mle_ci[0],
            l.mle_ci[1],
            l.mle_ci_profile[0].unwrap_or(f64::NAN),
            l.mle_ci_profile[1].map_or("unbounded".into(), |v| format!("{v:.1}")),
        );
    }

    // The whole analysis adds the posterior (4 chains × 20 000 iterations).
    let fit = daf_evt::fit_pot(&rain, &opts)?;
    for l in &fit.return_levels {
        let p = &l.posterior;
        println!(
            "{:>4}-year level, posterior mean {:.1} mm, 95 % credible [{:.1}, {:.1}]",
            l.period, p.mean, p.q025, p.q975
        );
    }
    for w in &fit.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}
