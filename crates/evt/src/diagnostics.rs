//! MCMC convergence diagnostics after Vehtari, Gelman, Simpson, Carpenter & Bürkner (2021),
//! *Rank-normalization, folding, and localization: an improved R̂ for assessing convergence of
//! MCMC*, Bayesian Analysis 16(2): split chains, rank-normalised R̂ (the larger of the bulk and the
//! folded, tail-sensitive one), bulk ESS, tail ESS (from the 5 % and 95 % quantile indicators) and
//! the Monte-Carlo standard error of the mean. ESS uses Geyer's initial monotone sequence on the
//! multi-chain autocorrelation, as in Stan.

use serde::Serialize;

use crate::special::normal_quantile_approx;

/// Diagnostics of one scalar quantity over several chains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Diagnostics {
    /// Rank-normalised split-R̂: max of bulk and folded.
    pub rhat: f64,
    /// Bulk effective sample size (rank-normalised split chains).
    pub ess_bulk: f64,
    /// Tail effective sample size: the smaller of the 5 % and 95 % quantile ESS.
    pub ess_tail: f64,
    /// Monte-Carlo standard error of the posterior mean, `sd/√ESS_mean`.
    pub mcse_mean: f64,
}

/// Split each chain into halves (the middle draw dropped when odd).
fn split(chains: &[&[f64]]) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(2 * chains.len());
    for c in chains {
        let h = c.len() / 2;
        out.push(c[..h].to_vec());
        out.push(c[c.len() - h..].to_vec());
    }
    out
}

/// The arithmetic mean (shared by the summaries and the MRL table).
pub(crate) fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The sample variance (divisor `n − 1`).
pub(crate) fn var(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

/// The classical R̂ of (already split) chains of equal length.
pub fn rhat_basic(chains: &[Vec<f64>]) -> f64 {
    let n = chains[0].len() as f64;
    let means: Vec<f64> = chains.iter().map(|c| mean(c)).collect();
    let w = chains.iter().map(|c| var(c)).sum::<f64>() / chains.len() as f64;
    let b = n * var(&means);
    let var_plus = (n - 1.0) / n * w + b / n;
    (var_plus / w).sqrt()
}

/// Effective sample size of (already split) chains of equal length.
pub fn ess_basic(chains: &[Vec<f64>]) -> f64 {
    let m = chains.len();
    let n = chains[0].len();
    if n < 4 {
        return f64::NAN;
    }
    let nf = n as f64;
    let means: Vec<f64> = chains.iter().map(|c| mean(c)).collect();
    let centred: Vec<Vec<f64>> =
        chains.iter().zip(&means).map(|(c, &mu)| c.iter().map(|v| v - mu).collect()).collect();
    // Biased autocovariance (divisor n), lazily per lag: the truncation needs only the first
    // few lags, so direct sums beat an FFT here; four partial sums let the loop pipeline.
    let acov = |t: usize| -> f64 {
        let mut s = 0.0;
        for c in &centred {
            let (a, b) = (&c[..n - t], &c[t..]);
            let mut acc = [0.0f64; 4];
            let mut ca = a.chunks_exact(4);
            let mut cb = b.chunks_exact(4);
            for (x, y) in (&mut ca).zip(&mut cb) {
                for j in 0..4 {
                    acc[j] += x[j] * y[j];
                }
            }
            let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
            s += (acc[0] + acc[1] + acc[2] + acc[3] + tail) / nf;
        }
        s / m as f64
    };
    ess_geyer(n, &means, acov)
}

/// ESS from the chains' means and the lazily computed multi-chain autocovariance `acov(t)`
/// (biased, divisor `n`) of chains of `n` draws: Geyer's initial monotone sequence.
fn ess_geyer(n: usize, means: &[f64], acov: impl Fn(usize) -> f64) -> f64 {
    let m = means.len();
    let nf = n as f64;
    let acov0 = acov(0);
    let mean_var = acov0 * nf / (nf - 1.0);
    let mut var_plus = mean_var * (nf - 1.0) / nf;
    if m > 1 {
        var_plus += var(means);
    }
    if var_plus.is_nan() || var_plus <= 0.0 {
        return f64::NAN;
    }
    let mut rho = vec![0.0; n + 2];
    rho[0] = 1.0;
    let mut rho_even = 1.0;
    let mut rho_odd = 1.0 - (mean_var - acov(1)) / var_plus;
    rho[1] = rho_odd;
    let mut s = 1;
    while s < n - 4 && rho_even + rho_odd > 0.0 {
        rho_even = 1.0 - (mean_var - acov(s + 1)) / var_plus;
        rho_odd = 1.0 - (mean_var - acov(s + 2)) / var_plus;
        if rho_even + rho_odd >= 0.0 {
            rho[s + 1] = rho_even;
            rho[s + 2] = rho_odd;
        }
        s += 2;
    }
    let max_s = s;
    if rho_even > 0.0 {
        rho[max_s + 1] = rho_even;
    }
    // Geyer's initial monotone sequence.
    let mut t = 1;
    while t + 3 <= max_s {
        if rho[t + 1] + rho[t + 2] > rho[t - 1] + rho[t] {
            rho[t + 1] = (rho[t - 1] + rho[t]) / 2.0;
            rho[t + 2] = rho[t + 1];
        }
        t += 2;
    }
    let total = (m * n) as f64;
    let tau = -1.0 + 2.0 * rho[..max_s].iter().sum::<f64>() + rho[max_s + 1];
    (total / tau).min(total * total.log10())
}

/// [`ess_basic`] of the indicator chains `v ≤ q` of (already split) `chains`, from bit sets:
/// a lag's autocovariance is a count of coincident ones (popcounts of shifted words) and the
/// chain's partial sums, `Σ (b_i − μ)(b_{i+t} − μ) = C_t − μ (S_head + S_tail) + (n − t) μ²`,
/// so the tail ESS costs a few words per lag instead of a pass over every draw.
fn ess_indicator(chains: &[Vec<f64>], q: f64) -> f64 {
    let n = chains[0].len();
    if n < 4 {
        return f64::NAN;
    }
    let words = n.div_ceil(64);
    let bits: Vec<Vec<u64>> = chains
        .iter()
        .map(|c| {
            let mut b = vec![0u64; words + 1];
            for (i, &v) in c.iter().enumerate() {
                if v <= q {
                    b[i / 64] |= 1 << (i % 64);
                }
            }
            b
        })
        .collect();
    // prefix[c][w]: ones among the first 64·w draws.
    let prefix: Vec<Vec<u64>> = bits
        .iter()
        .map(|b| {
            let mut p = vec![0u64; words + 2];
            for w in 0..=words {
                p[w + 1] = p[w] + u64::from(b[w].count_ones());
            }
            p
        })
        .collect();
    // Ones among draws [0, k).
    let ones_below = |c: usize, k: usize| -> u64 {
        let (w, r) = (k / 64, k % 64);
        let part = if r == 0 { 0 } else { (bits[c][w] & ((1u64 << r) - 1)).count_ones() };
        prefix[c][w] + u64::from(part)
    };
    let nf = n as f64;
    let means: Vec<f64> = (0..chains.len()).map(|c| ones_below(c, n) as f64 / nf).collect();
    let acov = |t: usize| -> f64 {
        let mut s = 0.0;
        for (c, b) in bits.iter().enumerate() {
            // C_t: i < n − t with bits i and i + t set; word w of the shifted set holds
            // bits w·64 + t … w·64 + t + 63.
            let len = n - t;
            let (ws, r) = (t / 64, t % 64);
            let mut coincident = 0u64;
            for w in 0..len.div_ceil(64) {
                let lo = b[w + ws] >> r;
                let hi = if r == 0 { 0 } else { b.get(w + ws + 1).map_or(0, |x| x << (64 - r)) };
                let mut both = b[w] & (lo | hi);
                let left = len - 64 * w;
                if left < 64 {
                    both &= (1u64 << left) - 1;
                }
                coincident += u64::from(both.count_ones());
            }
            let mu = means[c];
            let head = ones_below(c, len) as f64;
            let tail = (ones_below(c, n) - ones_below(c, t)) as f64;
            s += (coincident as f64 - mu * (head + tail) + len as f64 * mu * mu) / nf;
        }
        s / chains.len() as f64
    };
    ess_geyer(n, &means, acov)
}

/// A draw in pooled order: its value, chain and index in the chain.
type Ranked = (f64, u32, u32);

/// Every draw of `chains`, sorted by value (`total_cmp`).
fn sorted_draws(chains: &[Vec<f64>]) -> Vec<Ranked> {
    let mut all: Vec<Ranked> = Vec::with_capacity(chains.iter().map(Vec::len).sum());
    for (c, ch) in chains.iter().enumerate() {
        for (i, &v) in ch.iter().enumerate() {
            all.push((v, c as u32, i as u32));
        }
    }
    all.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    all
}

/// Pooled ranks (average ranks for ties) mapped to normal scores `Φ⁻¹((r − 3/8)/(S + 1/4))`.
fn rank_normalize(chains: &[Vec<f64>]) -> Vec<Vec<f64>> {
    normal_scores(chains, &sorted_draws(chains))
}

/// [`rank_normalize`] given the draws of `chains` in sorted order (ties in any order).
fn normal_scores(chains: &[Vec<f64>], all: &[Ranked]) -> Vec<Vec<f64>> {
    let s = all.len() as f64;
    let mut out: Vec<Vec<f64>> = chains.iter().map(|c| vec![0.0; c.len()]).collect();
    let mut i = 0;
    while i < all.len() {
        let mut j = i;
        while j + 1 < all.len() && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        let z = normal_quantile_approx((r - 0.375) / (s + 0.25));
        for k in i..=j {
            out[all[k].1 as usize][all[k].2 as usize] = z;
        }
        i = j + 1;
    }
    out
}

/// The folded draws `|v − med|` in sorted order, from the draws sorted by value: those below
/// the median, walked down, and those above it, walked up, are each already in order, so one
/// merge replaces a sort. `None` unless every value is finite (NaN has no place in the walk).
fn folded_sorted(all: &[Ranked], med: f64) -> Option<Vec<Ranked>> {
    if !med.is_finite() || all.iter().any(|a| !a.0.is_finite()) {
        return None;
    }
    let p = all.partition_point(|a| a.0 < med);
    let fold = |a: &Ranked| ((a.0 - med).abs(), a.1, a.2);
    let mut out = Vec::with_capacity(all.len());
    let (mut lo, mut hi) = (p, p);
    while lo > 0 || hi < all.len() {
        let take_low = match (lo > 0, hi < all.len()) {
            (true, true) => fold(&all[lo - 1]).0 <= fold(&all[hi]).0,
            (low, _) => low,
        };
        if take_low {
            lo -= 1;
            out.push(fold(&all[lo]));
        } else {
            out.push(fold(&all[hi]));
            hi += 1;
        }
    }
    Some(out)
}

/// All diagnostics of one quantity from its chains (equal lengths, ≥ 8 draws each).
pub fn diagnose(chains: &[&[f64]]) -> Diagnostics {
    let sp = split(chains);
    let all = sorted_draws(&sp);
    let bulk = normal_scores(&sp, &all);
    // With even chains the split chains hold every draw, so their sorted draws are the pooled
    // ones in order; an odd chain's dropped middle draw needs the pooled set sorted anew.
    let even = chains.iter().all(|c| c.len() % 2 == 0);
    let pooled: Vec<f64> = if even {
        all.iter().map(|a| a.0).collect()
    } else {
        let mut p: Vec<f64> = chains.iter().flat_map(|c| c.iter().cloned()).collect();
        p.sort_unstable_by(f64::total_cmp);
        p
    };
    let q = |p: f64| crate::threshold::quantile_sorted(&pooled, p);
    let med = q(0.5);
    let folded = match folded_sorted(&all, med) {
        Some(f) => normal_scores(&sp, &f),
        None => {
            let f: Vec<Vec<f64>> =
                sp.iter().map(|c| c.iter().map(|v| (v - med).abs()).collect()).collect();
            rank_normalize(&f)
        }
    };
    let rhat = rhat_basic(&bulk).max(rhat_basic(&folded));
    let ess_bulk = ess_basic(&bulk);
    let (q05, q95) = (q(0.05), q(0.95));
    let ess_tail = ess_indicator(&sp, q05).min(ess_indicator(&sp, q95));
    let sd = var(&pooled).sqrt();
    let ess_mean = ess_basic(&sp);
    Diagnostics { rhat, ess_bulk, ess_tail, mcse_mean: sd / ess_mean.sqrt() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn ar1(phi: f64, n: usize, stream: u64, shift: f64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        rng.set_stream(stream);
        let e = Normal::new(0.0, 1.0).unwrap();
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = phi * x + e.sample(&mut rng);
                x + shift
            })
            .collect()
    }

    /// The diagnostics as first written: three sorts (bulk ranks, pooled draws, folded ranks)
    /// and the tail ESS from the indicator draws as floats.
    fn diagnose_by_sorting(chains: &[&[f64]]) -> Diagnostics {
        let sp = split(chains);
        let bulk = rank_normalize(&sp);
        let mut pooled: Vec<f64> = chains.iter().flat_map(|c| c.iter().cloned()).collect();
        pooled.sort_unstable_by(f64::total_cmp);
        let q = |p: f64| crate::threshold::quantile_sorted(&pooled, p);
        let med = q(0.5);
        let folded: Vec<Vec<f64>> =
            sp.iter().map(|c| c.iter().map(|v| (v - med).abs()).collect()).collect();
        let folded = rank_normalize(&folded);
        let rhat = rhat_basic(&bulk).max(rhat_basic(&folded));
        let ess_bulk = ess_basic(&bulk);
        let (q05, q95) = (q(0.05), q(0.95));
        let ind = |q: f64| -> Vec<Vec<f64>> {
            sp.iter().map(|c| c.iter().map(|&v| if v <= q { 1.0 } else { 0.0 }).collect()).collect()
        };
        let ess_tail = ess_basic(&ind(q05)).min(ess_basic(&ind(q95)));
        let sd = var(&pooled).sqrt();
        let ess_mean = ess_basic(&sp);
        Diagnostics { rhat, ess_bulk, ess_tail, mcse_mean: sd / ess_mean.sqrt() }
    }

    #[test]
    fn one_sort_and_counts_give_the_diagnostics_of_three_sorts() {
        // Continuous draws, draws with many ties (rounded, symmetric about the median), odd
        // chains and a shifted chain: bit for bit the three-sort computation.
        let round = |v: Vec<f64>| v.into_iter().map(|x| (x * 2.0).round() / 2.0).collect();
        let sets: Vec<Vec<Vec<f64>>> = vec![
            (0..4).map(|c| ar1(0.7, 2_000, 30 + c, 0.0)).collect(),
            (0..4).map(|c| round(ar1(0.3, 1_000, 40 + c, 0.0))).collect(),
            (0..3).map(|c| ar1(0.5, 999, 50 + c, 0.0)).collect(),
            (0..4).map(|c| ar1(0.5, 500, 60 + c, if c == 2 { 1.5 } else { 0.0 })).collect(),
            // Strongly correlated: the sequence runs to lags past a 64-bit word.
            (0..4).map(|c| ar1(0.98, 3_001, 70 + c, 0.0)).collect(),
        ];
        for (k, chains) in sets.iter().enumerate() {
            let refs: Vec<&[f64]> = chains.iter().map(|c| c.as_slice()).collect();
            let (a, b) = (diagnose(&refs), diagnose_by_sorting(&refs));
            for (x, y) in [(a.rhat, b.rhat), (a.ess_bulk, b.ess_bulk), (a.mcse_mean, b.mcse_mean)] {
                assert_eq!(x.to_bits(), y.to_bits(), "set {k}: {a:?} against {b:?}");
            }
            // The tail ESS from counts: the same sums in another order (round-off only).
            assert!((a.ess_tail / b.ess_tail - 1.0).abs() < 1e-9, "set {k}: {a:?} against {b:?}");
        }
    }

    #[test]
    fn ess_of_ar1_matches_theory() {
        // For AR(1) with coefficient φ the integrated autocorrelation time is (1+φ)/(1−φ):
        // φ = 0.5 gives τ = 3, so 4 × 10 000 draws have ESS ≈ 13 333. The estimator's sampling
        // error at this length is a few per cent; 10 % is a meaningful bound.
        let chains: Vec<Vec<f64>> = (0..4).map(|c| ar1(0.5, 10_000, c, 0.0)).collect();
        let refs: Vec<&[f64]> = chains.iter().map(|c| c.as_slice()).collect();
        let d = diagnose(&refs);
        assert!((d.ess_bulk / 13_333.0 - 1.0).abs() < 0.1, "{d:?}");
        assert!(d.rhat < 1.01, "{d:?}");
        // MCSE of the mean ≈ sd_stationary/√ESS with sd = 1/√(1−φ²).
        let want = (1.0f64 / 0.75).sqrt() / 13_333f64.sqrt();
        assert!((d.mcse_mean / want - 1.0).abs() < 0.1, "{d:?}");
        // Independent draws: ESS ≈ number of draws.
        let iid: Vec<Vec<f64>> = (0..4).map(|c| ar1(0.0, 5_000, 10 + c, 0.0)).collect();
        let refs: Vec<&[f64]> = iid.iter().map(|c| c.as_slice()).collect();
        let d = diagnose(&refs);
        assert!((d.ess_bulk / 20_000.0 - 1.0).abs() < 0.1, "{d:?}");
        assert!((d.ess_tail / 20_000.0 - 1.0).abs() < 0.15, "{d:?}");
    }

    #[test]
    fn rhat_flags_a_shifted_chain() {
        // One chain offset by 1 sd of the stationary law: R̂ far above 1.01.
        let mut chains: Vec<Vec<f64>> = (0..3).map(|c| ar1(0.3, 2_000, c, 0.0)).collect();
        chains.push(ar1(0.3, 2_000, 3, 1.0));
        let refs: Vec<&[f64]> = chains.iter().map(|c| c.as_slice()).collect();
        assert!(diagnose(&refs).rhat > 1.05);
    }
}
