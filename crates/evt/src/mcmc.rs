//! Metropolis-within-Gibbs sampling of the GPD posterior `p(σ, ξ | y) ∝ L(σ, ξ) π(σ) π(ξ)`.
//!
//! Each iteration updates `σ` then `ξ` by a Normal random walk. The proposal scales are tuned
//! during burn-in only (batches of 50 iterations, scale raised or lowered towards an acceptance of
//! 0.44, the optimum for one-dimensional updates; Roberts & Rosenthal 2009), then frozen, so the
//! kept draws come from a fixed Markov kernel. Chains start from over-dispersed points and each
//! draws from its own ChaCha8 stream (`seed`, stream = chain index), so the result does not depend
//! on how chains are scheduled on threads.

use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::error::{EvtError, Param, Reason, reason};
use crate::gpd;
use crate::prior::Prior;

/// The most kept draws over all chains: two f64 per draw, 1.6 GB at the limit, plus the same
/// again for the summaries.
pub const MAX_KEPT_DRAWS: usize = 100_000_000;
/// The most chains (each runs a burn-in of its own and is a rayon task).
pub const MAX_CHAINS: usize = 10_000;

/// MCMC settings. `Default` is `daf fit`'s; change fields with the setters
/// (`McmcOptions::default().chains(8)`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct McmcOptions {
    /// Number of chains (`--chains`, default 4).
    pub chains: usize,
    /// Iterations per chain, burn-in included (`--iterations`, default 20 000).
    pub iterations: usize,
    /// Iterations discarded at the start of each chain (`--burn-in`, default 5 000).
    pub burn_in: usize,
    /// Keep every `thin`-th draw after burn-in (`--thin`, default 1).
    pub thin: usize,
    /// Master seed (`--seed`, default 1).
    pub seed: u64,
}

crate::error::setters!(McmcOptions {
    chains: usize,
    iterations: usize,
    burn_in: usize,
    thin: usize,
    seed: u64,
});

impl Default for McmcOptions {
    fn default() -> Self {
        McmcOptions { chains: 4, iterations: 20_000, burn_in: 5_000, thin: 1, seed: 1 }
    }
}

impl McmcOptions {
    /// Check the settings; errors name the option.
    pub fn validate(&self) -> Result<(), EvtError> {
        if self.chains == 0 {
            return Err(EvtError::invalid(Param::Chains, "must be at least 1"));
        }
        if self.thin == 0 {
            return Err(EvtError::invalid(Param::Thin, "must be at least 1"));
        }
        if self.burn_in >= self.iterations {
            return Err(EvtError::invalid(
                Param::BurnIn,
                reason!(
                    format!("{} is not below ", self.burn_in),
                    Param::Iterations,
                    format!(" {}", self.iterations)
                ),
            ));
        }
        let kept = (self.iterations - self.burn_in) / self.thin;
        if kept.saturating_mul(self.chains) > MAX_KEPT_DRAWS {
            return Err(EvtError::invalid(
                Param::Iterations,
                reason!(
                    Param::Chains,
                    format!(" {} × ((", self.chains),
                    Param::Iterations,
                    format!(" {} − ", self.iterations),
                    Param::BurnIn,
                    format!(" {}) / ", self.burn_in),
                    Param::Thin,
                    format!(
                        " {}) = {} kept draws; at most {MAX_KEPT_DRAWS} fit in memory (raise ",
                        self.thin,
                        (kept as u128) * (self.chains as u128)
                    ),
                    Param::Thin,
                    " or lower ",
                    Param::Iterations,
                    " or ",
                    Param::Chains,
                    ")"
                ),
            ));
        }
        if self.chains > MAX_CHAINS {
            return Err(EvtError::invalid(
                Param::Chains,
                format!("{} is more than {MAX_CHAINS}", self.chains),
            ));
        }
        if kept < 8 {
            return Err(EvtError::invalid(
                Param::Iterations,
                "fewer than 8 draws per chain would be kept after burn-in and thinning",
            ));
        }
        Ok(())
    }
}

/// One chain's kept draws and its sampler statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Kept draws of σ.
    pub sigma: Vec<f64>,
    /// Kept draws of ξ.
    pub xi: Vec<f64>,
    /// Acceptance rate of the σ updates after burn-in.
    pub acceptance_sigma: f64,
    /// Acceptance rate of the ξ updates after burn-in.
    pub acceptance_xi: f64,
    /// Starting point `(σ, ξ)`.
    pub start: (f64, f64),
    /// Proposal standard deviations after burn-in `(σ, ξ)`.
    pub proposal_sd: (f64, f64),
}

/// Where the sampler starts and how wide it first proposes: the MLE and its standard errors.
#[derive(Debug, Clone, Copy)]
pub struct StartInfo {
    /// MLE of σ.
    pub sigma: f64,
    /// MLE of ξ.
    pub xi: f64,
    /// Standard error of σ (initial proposal scale and start dispersion).
    pub se_sigma: f64,
    /// Standard error of ξ.
    pub se_xi: f64,
}

#[inline]
fn log_post(y: &[f64], prior: &Prior, sigma: f64, xi: f64) -> f64 {
    let lp = prior.log_sigma(sigma) + prior.log_xi(xi);
    if !lp.is_finite() {
        return f64::NEG_INFINITY;
    }
    lp + gpd::log_likelihood(y, sigma, xi)
}

/// The Metropolis test `ln U < Δ`; an uphill move is accepted without drawing `U`.
#[inline]
fn accept(rng: &mut ChaCha8Rng, delta: f64) -> bool {
    if delta >= 0.0 {
        return true;
    }
    if delta.is_nan() || delta == f64::NEG_INFINITY {
        return false;
    }
    rng.random::<f64>().ln() < delta
}

/// Run all chains (in parallel; each on its own random stream).
pub fn sample(
    y: &[f64],
    prior: &Prior,
    start: &StartInfo,
    opts: &McmcOptions,
) -> Result<Vec<Chain>, EvtError> {
    opts.validate()?;
    let target = |p: &[f64; 2]| log_post(y, prior, p[0], p[1]);
    let fallback = match (prior.sigma_mean, prior.xi_mean) {
        (Some(ms), Some(mx)) => Some([ms, mx]),
        _ => None,
    };
    let st = [start.sigma, start.xi];
    // Unusable standard errors: a tenth of σ̂, and 0.1 for ξ.
    let ok = |v: f64| v.is_finite() && v > 0.0;
    let se = [
        if ok(start.se_sigma) { start.se_sigma } else { 0.1 * start.sigma },
        if ok(start.se_xi) { start.se_xi } else { 0.1 },
    ];
    let chains = sample_target(&target, st, se, fallback, None, opts).map_err(|_| {
        EvtError::invalid(
            Param::Prior,
            Reason::listing(
                format!(
                    "the posterior is zero at the MLE (σ = {}, ξ = {}) and at the prior mean: \
                     the prior ({}, σ ~ N({:?}, {:?}²), ξ ~ N({:?}, {:?}²)) does not overlap the \
                     likelihood; check ",
                    start.sigma,
                    start.xi,
                    prior.kind,
                    prior.sigma_mean.unwrap_or(f64::NAN),
                    prior.sigma_sd.unwrap_or(f64::NAN),
                    prior.xi_mean.unwrap_or(f64::NAN),
                    prior.xi_sd.unwrap_or(f64::NAN)
                ),
                &[
                    Param::PriorSigmaMean,
                    Param::PriorSigmaSd,
                    Param::PriorXiMean,
                    Param::PriorXiSd,
                    Param::PriorScale,
                ],
            ),
        )
    })?;
    Ok(chains
        .into_iter()
        .map(|c| {
            let [sigma, xi] = c.draws;
            Chain {
                sigma,
                xi,
                acceptance_sigma: c.acceptance[0],
                acceptance_xi: c.acceptance[1],
                start: (c.start[0], c.start[1]),
                proposal_sd: (c.proposal_sd[0], c.proposal_sd[1]),
            }
        })
        .collect())
}

/// [`sample_target`]'s error: the target density is zero at the start and at the fallback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZeroDensity;

/// One chain of [`sample_target`]: the kept draws of each of the `K` parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainK<const K: usize> {
    /// Kept draws, per parameter.
    pub draws: [Vec<f64>; K],
    /// Acceptance rate of each parameter's updates after burn-in.
    pub acceptance: [f64; K],
    /// Starting point.
    pub start: [f64; K],
    /// Proposal standard deviations after burn-in.
    pub proposal_sd: [f64; K],
}

/// The sampler on any target: Metropolis-within-Gibbs over the `K` coordinates of `log_post`
/// (an unnormalised log density, −∞ outside its support), in order, each by a Normal random
/// walk tuned during burn-in (see the module docs). Chains start at `start` (chain 0) or
/// over-dispersed around it by twice `se` (the others), falling back to `fallback` when the
/// density is zero at `start`. The GPD posterior and the GEV posterior both run on it.
/// [`ZeroDensity`] when the density is zero at both points.
///
/// With `joint = Some(L)` (the lower Cholesky factor of a covariance, e.g. the MLE's inverse
/// information) every iteration instead makes one joint random-walk proposal `p + s·L·z`,
/// `z ~ N(0, I)`, with the scalar `s` tuned during burn-in towards an acceptance of 0.234, the
/// optimum for a random walk in several dimensions (Roberts, Gelman & Gilks 1997), from
/// `2.38/√K` (Gelman, Roberts & Gilks 1996). For strongly correlated parameters (the GEV's μ, σ
/// and ξ) this mixes better per likelihood evaluation, and costs one evaluation per iteration
/// instead of `K`; the acceptance rate is then the same for every coordinate.
pub fn sample_target<const K: usize>(
    log_post: &(dyn Fn(&[f64; K]) -> f64 + Sync),
    start: [f64; K],
    se: [f64; K],
    fallback: Option<[f64; K]>,
    joint: Option<[[f64; K]; K]>,
    opts: &McmcOptions,
) -> Result<Vec<ChainK<K>>, ZeroDensity> {
    (0..opts.chains)
        .into_par_iter()
        .map(|c| run_chain(log_post, start, se, fallback, joint.as_ref(), opts, c as u64))
        .collect()
}

pub use daf_num::cholesky;

fn run_chain<const K: usize>(
    log_post: &(dyn Fn(&[f64; K]) -> f64 + Sync),
    st: [f64; K],
    se: [f64; K],
    fallback: Option<[f64; K]>,
    joint: Option<&[[f64; K]; K]>,
    opts: &McmcOptions,
    chain: u64,
) -> Result<ChainK<K>, ZeroDensity> {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(chain);
    // The callers pass usable scales; 0.1 guards a NaN or zero.
    let step0 = se.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.1 });
    let mut step = step0;
    // Over-dispersed start: the point plus twice its standard errors times a Normal draw,
    // shrunk towards it until the density is positive. Chain 0 starts at the point itself.
    let mut p = st;
    if chain > 0 {
        let mut z = [0.0; K];
        for v in z.iter_mut() {
            *v = StandardNormal.sample(&mut rng);
        }
        let mut f = 2.0;
        for _ in 0..60 {
            let mut p1 = st;
            for i in 0..K {
                p1[i] += f * step0[i] * z[i];
            }
            if log_post(&p1).is_finite() {
                p = p1;
                break;
            }
            f *= 0.7;
        }
    }
    let mut lp = log_post(&p);
    if !lp.is_finite()
        && let Some(fb) = fallback
    {
        // The prior excludes the MLE (e.g. a prior sd of 1e-200 away from it): try its mean.
        p = fb;
        lp = log_post(&p);
    }
    if !lp.is_finite() {
        return Err(ZeroDensity);
    }
    let start = p;
    let keep = (opts.iterations - opts.burn_in) / opts.thin;
    let mut out: [Vec<f64>; K] = std::array::from_fn(|_| Vec::with_capacity(keep));
    let mut acc = [0usize; K];
    let mut batch_acc = [0usize; K];
    let batch = 50;
    let mut n_batches = 0.0f64;
    // Joint proposals: one scale, tuned towards 0.234.
    let mut scale = 2.38 / (K as f64).sqrt();
    for it in 0..opts.iterations {
        if let Some(l) = joint {
            let mut z = [0.0; K];
            for v in z.iter_mut() {
                *v = StandardNormal.sample(&mut rng);
            }
            let mut p1 = p;
            for i in 0..K {
                for j in 0..=i {
                    p1[i] += scale * l[i][j] * z[j];
                }
            }
            let lp1 = log_post(&p1);
            if accept(&mut rng, lp1 - lp) {
                p = p1;
                lp = lp1;
                if it < opts.burn_in { batch_acc[0] += 1 } else { acc[0] += 1 }
            }
        } else {
            for i in 0..K {
                let z: f64 = StandardNormal.sample(&mut rng);
                let mut p1 = p;
                p1[i] += step[i] * z;
                let lp1 = log_post(&p1);
                if accept(&mut rng, lp1 - lp) {
                    p = p1;
                    lp = lp1;
                    if it < opts.burn_in { batch_acc[i] += 1 } else { acc[i] += 1 }
                }
            }
        }
        if it < opts.burn_in {
            if (it + 1) % batch == 0 {
                n_batches += 1.0;
                let d = (1.0 / n_batches.sqrt()).min(0.3);
                if joint.is_some() {
                    let rate = batch_acc[0] as f64 / batch as f64;
                    scale *= if rate > 0.234 { d.exp() } else { (-d).exp() };
                    batch_acc[0] = 0;
                } else {
                    for i in 0..K {
                        let rate = batch_acc[i] as f64 / batch as f64;
                        step[i] *= if rate > 0.44 { d.exp() } else { (-d).exp() };
                        batch_acc[i] = 0;
                    }
                }
            }
        } else if (it - opts.burn_in) % opts.thin == 0 {
            for i in 0..K {
                out[i].push(p[i]);
            }
        }
    }
    if let Some(l) = joint {
        acc = [acc[0]; K];
        for i in 0..K {
            step[i] = scale * (0..=i).map(|j| l[i][j] * l[i][j]).sum::<f64>().sqrt();
        }
    }
    let kept_iters = (opts.iterations - opts.burn_in) as f64;
    Ok(ChainK {
        draws: out,
        acceptance: acc.map(|a| a as f64 / kept_iters),
        start,
        proposal_sd: step,
    })
}
