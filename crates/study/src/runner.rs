//! Running a study's samples in parallel (rayon, in the caller's thread pool).
//!
//! Each sample draws only from its own streams (see [`crate::seeds`]) and results are sorted
//! after collection, so the rows do not depend on thread count, shard count or scheduling.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::StudyError;
use crate::physics::{
    SampleHistory, SampleResult, StudyContext, run_sample, run_sample_with_history,
};
use crate::samples::{SampleRow, rows_of, sort_rows};
use crate::shard::Shard;

/// Where the time of the sample stage went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SampleTimings {
    /// Wall time of the whole sample stage, s.
    pub wall_s: f64,
    /// Traffic, fleet and road generation summed over samples (thread time), s.
    pub traffic_cpu_s: f64,
    /// Coupled dynamics summed over samples (thread time), s.
    pub dynamics_cpu_s: f64,
    /// Samples run.
    pub samples: usize,
    /// Coupled-solver time steps summed over samples.
    pub steps: u64,
}

/// The samples of one run (or one shard).
#[derive(Clone, Debug)]
pub struct SampleSet {
    /// Rows sorted (class, sample, fraction).
    pub rows: Vec<SampleRow>,
    /// Sample indices run, per class (the same for every class).
    pub indices: Vec<usize>,
    /// Timings.
    pub timings: SampleTimings,
    /// The ΔD histories of the report's example samples run in this set (the first
    /// `study.examples` of each class), kept as they ran so the report need not re-simulate
    /// them; those of samples resumed from a checkpoint are not here.
    pub examples: Vec<SampleHistory>,
}

/// Run sample `index` of `class`, keeping its ΔD history when it is one of the report's
/// example samples (the first `study.examples` of its class): the same result either way.
pub fn run_sample_keeping_example(
    ctx: &StudyContext,
    class: &str,
    index: usize,
) -> Result<(SampleResult, Option<SampleHistory>), StudyError> {
    if index < ctx.scenario.study.examples {
        run_sample_with_history(ctx, class, index).map(|(r, h)| (r, Some(h)))
    } else {
        run_sample(ctx, class, index).map(|r| (r, None))
    }
}

/// The (class, index) pairs a shard runs, class-major.
pub fn jobs(ctx: &StudyContext, shard: Shard) -> Vec<(String, usize)> {
    let st = &ctx.scenario.study;
    let idx = shard.indices(st.samples);
    st.classes.iter().flat_map(|c| idx.iter().map(move |&i| (c.clone(), i))).collect()
}

/// Run every sample of `shard`; `on_done` is called once per finished sample (from any thread).
pub fn run_samples(
    ctx: &StudyContext,
    shard: Shard,
    on_done: &(dyn Fn() + Sync),
) -> Result<SampleSet, StudyError> {
    let t0 = Instant::now();
    let work = jobs(ctx, shard);
    let results: Vec<_> = work
        .par_iter()
        .map(|(c, i)| {
            let r = run_sample_keeping_example(ctx, c, *i);
            on_done();
            r
        })
        .collect::<Result<_, _>>()?;
    let (results, examples): (Vec<SampleResult>, Vec<Option<SampleHistory>>) =
        results.into_iter().unzip();
    let mut timings = SampleTimings { samples: results.len(), ..Default::default() };
    let span = ctx.span();
    let mut rows = Vec::with_capacity(results.len() * ctx.scenario.output.locations.len());
    for r in &results {
        timings.traffic_cpu_s += r.traffic_s;
        timings.dynamics_cpu_s += r.dynamics_s;
        timings.steps += r.steps as u64;
        rows.extend(rows_of(r, span));
    }
    sort_rows(&mut rows, &ctx.scenario.study.classes);
    timings.wall_s = t0.elapsed().as_secs_f64();
    Ok(SampleSet {
        rows,
        indices: shard.indices(ctx.scenario.study.samples),
        timings,
        examples: examples.into_iter().flatten().collect(),
    })
}
